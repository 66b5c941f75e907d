#pragma once
/// Seeded random inputs and small checks shared by the modifier tests.

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "dyntraj/error.hpp"

namespace dyntraj::test {

/// Each coordinate uniform in [−half_range, half_range].
inline Eigen::Vector3d random_vector(std::mt19937& rng, double half_range) {
  std::uniform_real_distribution<double> u(-half_range, half_range);
  return {u(rng), u(rng), u(rng)};
}

/// Log-uniform in [lo, hi] (σ or window widths over decades).
inline double log_uniform(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  return std::exp(u(rng));
}

/// Whether `call` returns rather than throwing InvalidInput.
template <class Call>
bool accepts(Call&& call) {
  try {
    call();
    return true;
  } catch (const InvalidInput&) {
    return false;
  }
}

}  // namespace dyntraj::test
