// The quadrotor's flat map (docs/flat-outputs.md): attitude from the thrust constraints and the
// heading, rates and angular accelerations from the first and second time derivatives of the same
// three constraints, one 3×3 linear system each.

#include "dyntraj/flat_outputs.hpp"

#include <cmath>
#include <string>

#include "dyntraj/error.hpp"

namespace dyntraj {
namespace {

/// ‖α‖ or ‖β‖ below this fraction of g counts as zero thrust (free fall).
constexpr double kDegenerateThrust = 1e-6;
/// A cross product below this fraction of its factors' norms is too ill-conditioned to normalise.
constexpr double kMinSine = 1e-3;

/// A body axis (0: x, 1: y) that stays orthogonal to a world vector w(t): e_kᵀ Rᵀ w = 0.
struct Constraint {
  int axis;
  Eigen::Vector3d w, w_dot, w_ddot;  ///< w and its first two time derivatives, world frame
};

struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  FlatRegime regime = FlatRegime::thrust_degenerate;
};

/// The heading's unit vectors x_c = (cos ψ, sin ψ, 0), y_c = (−sin ψ, cos ψ, 0).
struct Heading {
  explicit Heading(double yaw) : x(std::cos(yaw), std::sin(yaw), 0.0), y(-x.y(), x.x(), 0.0) {}
  Eigen::Vector3d x, y;
};

/// out = (a × b)/‖a × b‖, when ‖a × b‖ ≥ kMinSine·scale (scale: the norms of the factors).
bool unit_cross(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double scale,
                Eigen::Vector3d& out) {
  out = a.cross(b);
  const double n = out.norm();
  if (!(n >= kMinSine * scale)) return false;
  out /= n;
  return true;
}

/// The attitude with x_b ⊥ α, y_b ⊥ β and the heading constraint (x_b ⊥ y_c, else y_b ⊥ x_c);
/// Rz(ψ) when ‖α‖ or ‖β‖ is below min_norm or neither construction is well conditioned.
Frame build_frame(const Eigen::Vector3d& alpha, const Eigen::Vector3d& beta, const Heading& c,
                  double min_norm) {
  const Eigen::Vector3d &xc = c.x, &yc = c.y;
  const double na = alpha.norm(), nb = beta.norm();
  Frame f;
  Eigen::Vector3d xb, yb;
  if (na >= min_norm && nb >= min_norm) {
    // Regular: x_b = y_c × α / ‖·‖, y_b = β × x_b / ‖·‖ (R = Rz Ry Rx with |roll| < π/2).
    if (unit_cross(yc, alpha, na, xb) && unit_cross(beta, xb, nb, yb))
      f.regime = FlatRegime::regular;
    // Fallback near roll ±π/2: y_b = β × x_c / ‖·‖, x_b = y_b × α / ‖·‖.
    else if (unit_cross(beta, xc, nb, yb) && unit_cross(yb, alpha, na, xb))
      f.regime = FlatRegime::heading_fallback;
  }
  if (f.regime == FlatRegime::thrust_degenerate) {  // Rz(ψ)
    xb = xc;
    yb = yc;
  }
  f.R.col(0) = xb;
  f.R.col(1) = yb;
  f.R.col(2) = xb.cross(yb);
  return f;
}

void require_finite(const Eigen::Vector3d& v, const char* field) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(v[i]))
      throw InvalidInput(std::string(field) + "[" + std::to_string(i) + "] is not finite");
}

void require_finite(double x, const char* field) {
  if (!std::isfinite(x)) throw InvalidInput(std::string(field) + " is not finite");
}

void validate(const State& s, const VehicleModel& m) {
  require_finite(s.position, "state.position");
  require_finite(s.velocity, "state.velocity");
  require_finite(s.acceleration, "state.acceleration");
  require_finite(s.jerk, "state.jerk");
  require_finite(s.snap, "state.snap");
  require_finite(s.yaw, "state.yaw");
  require_finite(s.yaw_rate, "state.yaw_rate");
  require_finite(s.yaw_acceleration, "state.yaw_acceleration");
  if (!(std::isfinite(m.gravity) && m.gravity > 0.0))
    throw InvalidInput("model.gravity must be finite and > 0, got " + std::to_string(m.gravity));
  for (int i = 0; i < 3; ++i)
    if (!(std::isfinite(m.rotor_drag[i]) && m.rotor_drag[i] >= 0.0))
      throw InvalidInput("model.rotor_drag[" + std::to_string(i) +
                         "] must be finite and >= 0, got " + std::to_string(m.rotor_drag[i]));
}

}  // namespace

FlatOutputs flat_outputs(const State& s, const VehicleModel& model) {
  validate(s, model);
  const Eigen::Vector3d e3 = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d& d = model.rotor_drag;
  const Eigen::Vector3d lift = s.acceleration + model.gravity * e3;  // a + g e3
  // The three thrust-axis projections of a + g e3 + R D Rᵀ v = c z_b: x_bᵀ α = 0, y_bᵀ β = 0,
  // c = z_bᵀ γ, with α, β, γ = a + g e3 + d_{x,y,z} v.
  const Eigen::Vector3d alpha = lift + d.x() * s.velocity, beta = lift + d.y() * s.velocity,
                        gamma = lift + d.z() * s.velocity;
  const Heading heading(s.yaw);
  const Frame frame = build_frame(alpha, beta, heading, kDegenerateThrust * model.gravity);
  const Eigen::Matrix3d& R = frame.R;
  const Eigen::Matrix3d Rt = R.transpose();

  FlatOutputs out;
  out.attitude = Eigen::Quaterniond(R).normalized();
  out.regime = frame.regime;
  const Eigen::Vector3d gamma_dot = s.jerk + d.z() * s.acceleration;
  if (frame.regime == FlatRegime::thrust_degenerate) {
    out.body_rate = {0.0, 0.0, s.yaw_rate};
    out.body_angular_acceleration = {0.0, 0.0, s.yaw_acceleration};
    out.collective_thrust = gamma.z();
    out.collective_thrust_rate = gamma_dot.z();
    return out;
  }

  const Eigen::Vector3d &xc = heading.x, &yc = heading.y;
  const double r = s.yaw_rate, r_dot = s.yaw_acceleration;
  const Constraint heading_constraint =
      frame.regime == FlatRegime::regular
          ? Constraint{0, yc, -r * xc, -r_dot * xc - r * r * yc}  // x_b ⊥ y_c
          : Constraint{1, xc, r * yc, r_dot * yc - r * r * xc};   // y_b ⊥ x_c
  const Constraint constraints[3] = {
      {0, alpha, s.jerk + d.x() * s.acceleration, s.snap + d.x() * s.jerk},
      {1, beta, s.jerk + d.y() * s.acceleration, s.snap + d.y() * s.jerk},
      heading_constraint};

  // f = e_kᵀ Rᵀ w = 0. With Ṙ = R Ω̂:  ḟ = (Ω × e_k)ᵀ w_b + e_kᵀ ẇ_b = Ω ᵀ(e_k × w_b) + e_kᵀ ẇ_b,
  // f̈ = Ω̇ ᵀ(e_k × w_b) + (Ω × (Ω × e_k))ᵀ w_b + 2 (Ω × e_k)ᵀ ẇ_b + e_kᵀ ẅ_b  (body-frame b).
  Eigen::Matrix3d A;
  Eigen::Vector3d rate_rhs;
  Eigen::Vector3d w_b[3], w_dot_b[3];
  double w_ddot_axis[3];  // e_kᵀ ẅ_b = (R e_k)ᵀ ẅ
  for (int i = 0; i < 3; ++i) {
    const Constraint& k = constraints[i];
    w_b[i] = Rt * k.w;
    w_dot_b[i] = Rt * k.w_dot;
    w_ddot_axis[i] = R.col(k.axis).dot(k.w_ddot);
    A.row(i) = Eigen::Vector3d::Unit(k.axis).cross(w_b[i]).transpose();
    rate_rhs[i] = -w_dot_b[i][k.axis];
  }
  // |det A| is the product of the norms of build_frame's two cross products: ≥ (1e-9 g)².
  const Eigen::Matrix3d A_inv = A.inverse();
  const Eigen::Vector3d omega = A_inv * rate_rhs;
  Eigen::Vector3d acceleration_rhs;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(constraints[i].axis);
    const Eigen::Vector3d omega_e = omega.cross(e);
    acceleration_rhs[i] =
        -(omega.cross(omega_e).dot(w_b[i]) + 2.0 * omega_e.dot(w_dot_b[i]) + w_ddot_axis[i]);
  }
  out.body_rate = omega;
  out.body_angular_acceleration = A_inv * acceleration_rhs;
  // c = z_bᵀ γ,  ċ = (Ω × e3)ᵀ γ_b + z_bᵀ γ̇.
  out.collective_thrust = R.col(2).dot(gamma);
  out.collective_thrust_rate = omega.cross(e3).dot(Rt * gamma) + R.col(2).dot(gamma_dot);
  return out;
}

Eigen::Matrix3d heading_attitude(const Eigen::Vector3d& thrust_axis, double yaw) noexcept {
  const double n = thrust_axis.norm();
  const Heading heading(std::isfinite(yaw) ? yaw : 0.0);
  if (!(n > 0.0 && std::isfinite(n)))
    return build_frame(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), heading, 0.5).R;
  const Eigen::Vector3d axis = thrust_axis / n;
  return build_frame(axis, axis, heading, 0.5).R;
}

}  // namespace dyntraj
