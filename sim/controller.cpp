#include "controller.hpp"

#include <algorithm>
#include <cmath>

namespace dyntraj::race {

Eigen::Matrix3d hat(const Eigen::Vector3d& x) {
  Eigen::Matrix3d m;
  m << 0.0, -x.z(), x.y(), x.z(), 0.0, -x.x(), -x.y(), x.x(), 0.0;
  return m;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

GeometricController::GeometricController(QuadrotorParams params, ControllerGains gains)
    : params_(params), gains_(gains) {
  const double wp = gains_.position_frequency, wr = gains_.attitude_frequency;
  k_x_ = params_.mass * wp * wp;
  k_v_ = 2.0 * gains_.position_damping * params_.mass * wp;
  k_R_ = params_.inertia * (wr * wr);
  k_Omega_ = params_.inertia * (2.0 * gains_.attitude_damping * wr);
  max_angular_acceleration_ = params_.max_moment.cwiseQuotient(params_.inertia);
  model_.gravity = params_.gravity;
  // The vehicle's drag −drag·v is rotor drag with d_x = d_y = d_z = drag.
  if (gains_.drag_compensation) model_.rotor_drag.setConstant(params_.drag);
}

ControlOutput GeometricController::compute(const VehicleState& state,
                                           const ControlReference& ref) const {
  const double m = params_.mass;
  const Eigen::Vector3d e3 = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d R = state.attitude.normalized().toRotationMatrix();

  ControlOutput out;
  const Eigen::Vector3d e_x = state.position - ref.position;
  const Eigen::Vector3d e_v = state.velocity - ref.velocity;
  out.position_error = e_x;

  // Desired force (the paper's −k_x e_x − k_v e_v − m g e3 + m ẍ_d with z down, here z up).
  Eigen::Vector3d force =
      -k_x_ * e_x - k_v_ * e_v + m * params_.gravity * e3 + m * ref.acceleration;
  if (gains_.drag_compensation) force += m * params_.drag * state.velocity;
  // Keep the desired axis within max_tilt of vertical (and pointing up): scale the horizontal part.
  const double vertical = std::max(force.z(), 0.1 * m * params_.gravity);
  const double horizontal = force.head<2>().norm();
  const double max_horizontal = vertical * std::tan(gains_.max_tilt);
  force.z() = vertical;
  if (horizontal > max_horizontal) force.head<2>() *= max_horizontal / horizontal;

  const Eigen::Matrix3d Rd = heading_attitude(force, ref.yaw);
  out.desired_attitude = Rd;

  // Ω_d, Ω̇_d: the reference's own body rates and angular accelerations (differential flatness),
  // each axis within what the vehicle can do (max_body_rate, max_moment/J).
  const FlatOutputs feed_forward = flat_outputs(ref, model_);
  const Eigen::Vector3d omega_d =
      feed_forward.body_rate.cwiseMax(-params_.max_body_rate).cwiseMin(params_.max_body_rate);
  const Eigen::Vector3d omega_dot_d =
      feed_forward.body_angular_acceleration.cwiseMax(-max_angular_acceleration_)
          .cwiseMin(max_angular_acceleration_);

  const Eigen::Matrix3d RtRd = R.transpose() * Rd;
  const Eigen::Vector3d e_R = 0.5 * vee(Rd.transpose() * R - RtRd);
  const Eigen::Vector3d omega = state.body_rate;
  const Eigen::Vector3d omega_d_body = RtRd * omega_d;
  const Eigen::Vector3d e_Omega = omega - omega_d_body;
  out.attitude_error = e_R;

  const Eigen::Vector3d J = params_.inertia;
  const Eigen::Vector3d moment = -k_R_.cwiseProduct(e_R) - k_Omega_.cwiseProduct(e_Omega) +
                                 omega.cross(J.cwiseProduct(omega)) -
                                 J.cwiseProduct(hat(omega) * omega_d_body - RtRd * omega_dot_d);
  out.command.thrust = force.dot(R * e3);
  out.command.moment = moment;
  return out;
}

}  // namespace dyntraj::race
