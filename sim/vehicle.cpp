#include "vehicle.hpp"

#include <algorithm>

namespace dyntraj::race {
namespace {

/// The time derivative of the state, as a plain vector type so RK4 can combine stages.
struct Derivative {
  Eigen::Vector3d position;
  Eigen::Vector3d velocity;
  Eigen::Vector4d attitude;  ///< (w, x, y, z)
  Eigen::Vector3d body_rate;
  double thrust;
};

Eigen::Vector4d coefficients(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

VehicleState advance(const VehicleState& s, const Derivative& d, double h) {
  VehicleState out;
  out.position = s.position + h * d.position;
  out.velocity = s.velocity + h * d.velocity;
  const Eigen::Vector4d q = coefficients(s.attitude) + h * d.attitude;
  out.attitude = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  out.body_rate = s.body_rate + h * d.body_rate;
  out.thrust = s.thrust + h * d.thrust;
  return out;
}

}  // namespace

VehicleState Quadrotor::hover_state(const Eigen::Vector3d& position) const {
  VehicleState s;
  s.position = position;
  s.thrust = params_.mass * params_.gravity;
  return s;
}

VehicleCommand Quadrotor::saturate(const VehicleCommand& command) const {
  VehicleCommand out;
  out.thrust = std::clamp(command.thrust, params_.min_thrust(), params_.max_thrust());
  out.moment = command.moment.cwiseMax(-params_.max_moment).cwiseMin(params_.max_moment);
  return out;
}

Eigen::Vector3d Quadrotor::acceleration(const VehicleState& s) const {
  const Eigen::Vector3d body_z = s.attitude.normalized() * Eigen::Vector3d::UnitZ();
  return s.thrust / params_.mass * body_z - params_.gravity * Eigen::Vector3d::UnitZ() -
         params_.drag * s.velocity;
}

VehicleState Quadrotor::step(const VehicleState& state, const VehicleCommand& command,
                             double dt) const {
  const VehicleCommand u = saturate(command);
  const Eigen::Vector3d inertia = params_.inertia;
  const auto derivative = [&](const VehicleState& s) {
    Derivative d;
    d.position = s.velocity;
    d.velocity = acceleration(s);
    // q̇ = ½ q ⊗ (0, Ω), written out for q = (w, x, y, z), Ω = (p, q, r).
    const double w = s.attitude.w(), x = s.attitude.x(), y = s.attitude.y(), z = s.attitude.z();
    const double p = s.body_rate.x(), q = s.body_rate.y(), r = s.body_rate.z();
    d.attitude = 0.5 * Eigen::Vector4d(-x * p - y * q - z * r, w * p + y * r - z * q,
                                       w * q + z * p - x * r, w * r + x * q - y * p);
    const Eigen::Vector3d momentum = inertia.cwiseProduct(s.body_rate);
    d.body_rate = (u.moment - s.body_rate.cross(momentum)).cwiseQuotient(inertia);
    d.thrust = (u.thrust - s.thrust) / params_.thrust_time_constant;
    return d;
  };
  const Derivative k1 = derivative(state);
  const Derivative k2 = derivative(advance(state, k1, 0.5 * dt));
  const Derivative k3 = derivative(advance(state, k2, 0.5 * dt));
  const Derivative k4 = derivative(advance(state, k3, dt));
  Derivative sum;
  sum.position = (k1.position + 2.0 * k2.position + 2.0 * k3.position + k4.position) / 6.0;
  sum.velocity = (k1.velocity + 2.0 * k2.velocity + 2.0 * k3.velocity + k4.velocity) / 6.0;
  sum.attitude = (k1.attitude + 2.0 * k2.attitude + 2.0 * k3.attitude + k4.attitude) / 6.0;
  sum.body_rate = (k1.body_rate + 2.0 * k2.body_rate + 2.0 * k3.body_rate + k4.body_rate) / 6.0;
  sum.thrust = (k1.thrust + 2.0 * k2.thrust + 2.0 * k3.thrust + k4.thrust) / 6.0;
  VehicleState next = advance(state, sum, dt);
  next.attitude.normalize();
  next.body_rate = next.body_rate.cwiseMax(-params_.max_body_rate).cwiseMin(params_.max_body_rate);
  return next;
}

}  // namespace dyntraj::race
