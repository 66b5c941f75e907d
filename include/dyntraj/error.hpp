#pragma once
/// Errors of setup-time calls: a contract violation names the offending field.

#include <stdexcept>
#include <string>

namespace dyntraj {

/// Thrown by setup-time calls (solve, allocate, set waypoints) when an input breaks the contract.
/// The message names the field, e.g. "waypoints[3].velocity[1] is NaN". The object the call was
/// made on is left unchanged.
class InvalidInput : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace dyntraj
