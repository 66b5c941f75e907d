#pragma once
/// Umbrella header: everything a flight stack needs from dyntraj.

#include "dyntraj/computation_time_estimator.hpp"
#include "dyntraj/dynamic_trajectory.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/gaussian_modifier.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/modifier_set.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/polynomial.hpp"
#include "dyntraj/state.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/version.hpp"
#include "dyntraj/waypoint.hpp"
