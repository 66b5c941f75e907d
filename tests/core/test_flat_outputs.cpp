// The quadrotor's flat map against its definition (thrust along body z, ZYX heading), against
// finite differences along smooth trajectories (rates, angular accelerations, thrust rate), at the
// singular inputs, and flown open loop on the race's rigid-body model.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "dyntraj/flat_outputs.hpp"
#include "dyntraj/time_allocation.hpp"
#include "expect_invalid_input.hpp"

#if DYNTRAJ_TEST_WITH_SIM
#include "vehicle.hpp"
#endif

namespace dyntraj {
namespace {

constexpr double kG = 9.81;
const Eigen::Vector3d kE3 = Eigen::Vector3d::UnitZ();

VehicleModel model_with_drag(const Eigen::Vector3d& drag) {
  VehicleModel m;
  m.rotor_drag = drag;
  return m;
}

/// Angle of the horizontal projection of v, in (−π, π].
double heading_of(const Eigen::Vector3d& v) { return std::atan2(v.y(), v.x()); }

/// a − b wrapped to (−π, π].
double angle_difference(double a, double b) {
  return std::remainder(a - b, 2.0 * std::numbers::pi);
}

/// A random state with a + g e3 of norm ≥ 1 m/s² (far from free fall).
State random_state(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto vec = [&](double scale) {  // one draw per statement: the same states on every compiler
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = scale * u(rng);
    return v;
  };
  State s;
  s.position = vec(20.0);
  s.velocity = vec(12.0);
  do s.acceleration = vec(25.0);
  while ((s.acceleration + kG * kE3).norm() < 1.0);
  s.jerk = vec(60.0);
  s.snap = vec(300.0);
  s.yaw = 10.0 * u(rng);
  s.yaw_rate = 3.0 * u(rng);
  s.yaw_acceleration = 10.0 * u(rng);
  return s;
}

/// What the definition requires of any output: R orthonormal and c R e3 = a + g e3 + R D Rᵀ v.
void expect_meets_thrust_definition(const State& s, const VehicleModel& m, const FlatOutputs& f) {
  EXPECT_NEAR(f.attitude.norm(), 1.0, 1e-12);
  const Eigen::Matrix3d R = f.attitude.toRotationMatrix();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  const Eigen::Vector3d demanded =
      s.acceleration + m.gravity * kE3 + R * m.rotor_drag.asDiagonal() * R.transpose() * s.velocity;
  EXPECT_LT((f.collective_thrust * R.col(2) - demanded).norm(), 1e-11 * (1.0 + demanded.norm()))
      << "thrust " << f.collective_thrust << " axis " << R.col(2).transpose() << " demanded "
      << demanded.transpose();
}

TEST(FlatOutputs, ThrustAndHeadingMeetTheDefinitionOnRandomStates) {
  std::mt19937_64 rng(7);
  const VehicleModel models[] = {VehicleModel{}, model_with_drag({0.4, 0.25, 0.05}),
                                 model_with_drag({0.3, 0.3, 0.3})};
  int upright = 0, inverted = 0;
  for (const VehicleModel& m : models) {
    for (int i = 0; i < 2000; ++i) {
      const State s = random_state(rng);
      const FlatOutputs f = flat_outputs(s, m);
      ASSERT_EQ(f.regime, FlatRegime::regular) << i;
      expect_meets_thrust_definition(s, m, f);
      const Eigen::Matrix3d R = f.attitude.toRotationMatrix();
      const Eigen::Vector3d yc(-std::sin(s.yaw), std::cos(s.yaw), 0.0);
      // ZYX: x_b ⊥ y_c; the thrust axis on the side of β (z_b·β > 0). With equal drag in x and y
      // (α = β) that is |roll| < π/2: y_b·y_c = cos(roll) > 0.
      EXPECT_LT(std::abs(R.col(0).dot(yc)), 1e-12);
      const Eigen::Vector3d beta = s.acceleration + m.gravity * kE3 + m.rotor_drag.y() * s.velocity;
      EXPECT_GT(R.col(2).dot(beta), 0.0) << i;
      if (m.rotor_drag.x() == m.rotor_drag.y()) EXPECT_GT(R.col(1).dot(yc), 0.0) << i;
      // The projection of x_b points at ψ when α = a + g e3 + d_x v points up (α_z > 0), at ψ + π
      // when it points down.
      const double alpha_z = s.acceleration.z() + m.gravity + m.rotor_drag.x() * s.velocity.z();
      if (R.col(0).head<2>().norm() < 1e-6) continue;
      const double expected = alpha_z > 0.0 ? s.yaw : s.yaw + std::numbers::pi;
      EXPECT_NEAR(angle_difference(heading_of(R.col(0)), expected), 0.0, 1e-9) << i;
      ++(alpha_z > 0.0 ? upright : inverted);
      if (m.rotor_drag.isZero()) EXPECT_GT(f.collective_thrust, 0.0);
    }
  }
  EXPECT_GT(upright, 3000);
  EXPECT_GT(inverted, 200);
}

TEST(FlatOutputs, HoverIsLevelAtTheHeading) {
  State s;
  s.yaw = 0.7;
  s.yaw_rate = 0.3;
  const FlatOutputs f = flat_outputs(s);
  EXPECT_EQ(f.regime, FlatRegime::regular);
  EXPECT_NEAR(f.collective_thrust, kG, 1e-12);
  EXPECT_LT(f.attitude.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, kE3))), 1e-14);
  EXPECT_LT((f.body_rate - Eigen::Vector3d(0.0, 0.0, 0.3)).norm(), 1e-14);
  EXPECT_LT(f.body_angular_acceleration.norm(), 1e-14);
}

TEST(FlatOutputs, HeadingAttitudeIsTheDragFreeAttitude) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 200; ++i) {
    const State s = random_state(rng);
    const Eigen::Matrix3d R = heading_attitude(s.acceleration + kG * kE3, s.yaw);
    EXPECT_LT((R - flat_outputs(s).attitude.toRotationMatrix()).norm(), 1e-12);
  }
  const Eigen::Matrix3d level = Eigen::AngleAxisd(1.2, kE3).toRotationMatrix();
  EXPECT_LT((heading_attitude(Eigen::Vector3d::Zero(), 1.2) - level).norm(), 1e-15);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_LT((heading_attitude(Eigen::Vector3d(nan, 0.0, 1.0), 1.2) - level).norm(), 1e-15);
  EXPECT_TRUE(heading_attitude(kE3, nan).isIdentity(1e-15));
}

// ---- Finite differences along smooth trajectories ----

using StateAt = std::function<State(double)>;

/// Rotation vector of R (log map).
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

struct Deviations {
  double rate = 0.0, angular_acceleration = 0.0, thrust_rate = 0.0;
  double rate_scale = 0.0, angular_acceleration_scale = 0.0;
};

/// Largest differences between the analytic Ω, Ω̇, ċ and central differences (step h) of R, Ω, c.
Deviations finite_difference_deviations(const StateAt& at, const VehicleModel& m, double t0,
                                        double t1, FlatRegime regime) {
  constexpr int samples = 1000;
  constexpr double h = 1e-4;
  Deviations d;
  for (int i = 0; i <= samples; ++i) {
    const double t = t0 + (t1 - t0) * i / samples;
    const FlatOutputs f = flat_outputs(at(t), m), before = flat_outputs(at(t - h), m),
                      after = flat_outputs(at(t + h), m);
    EXPECT_EQ(f.regime, regime) << "t = " << t;
    const Eigen::Matrix3d R0 = before.attitude.toRotationMatrix(),
                          R1 = after.attitude.toRotationMatrix();
    // R(t+h) = R(t−h) exp(2h Ω̂) to O(h³): the rates, body frame, at t.
    const Eigen::Vector3d rate_fd = rotation_vector(R0.transpose() * R1) / (2.0 * h);
    const Eigen::Vector3d acceleration_fd = (after.body_rate - before.body_rate) / (2.0 * h);
    const double thrust_rate_fd = (after.collective_thrust - before.collective_thrust) / (2.0 * h);
    d.rate = std::max(d.rate, (rate_fd - f.body_rate).norm());
    d.angular_acceleration =
        std::max(d.angular_acceleration, (acceleration_fd - f.body_angular_acceleration).norm());
    d.thrust_rate = std::max(d.thrust_rate, std::abs(thrust_rate_fd - f.collective_thrust_rate));
    d.rate_scale = std::max(d.rate_scale, f.body_rate.norm());
    d.angular_acceleration_scale =
        std::max(d.angular_acceleration_scale, f.body_angular_acceleration.norm());
  }
  return d;
}

/// Ω and Ω̇ within 1e-6 and 2e-6 of their largest values (each at least min_scale, so the check
/// is not vacuous) of the central differences of R and Ω on [t0, t1]; ċ within thrust_tolerance.
void expect_matches_finite_differences(const StateAt& at, const VehicleModel& m, double t0,
                                       double t1, FlatRegime regime, double min_scale,
                                       double thrust_tolerance) {
  const Deviations d = finite_difference_deviations(at, m, t0, t1, regime);
  EXPECT_GT(d.rate_scale, min_scale);
  EXPECT_GT(d.angular_acceleration_scale, min_scale);
  EXPECT_LT(d.rate, 1e-6 * d.rate_scale);
  EXPECT_LT(d.angular_acceleration, 2e-6 * d.angular_acceleration_scale);
  EXPECT_LT(d.thrust_rate, thrust_tolerance);
}

/// A minimum-snap (degree 7) race-like loop from allocate_times, rest to rest.
PiecewisePolynomial loop_trajectory() {
  const Eigen::Vector3d points[] = {{0, 0, 1},   {6, 2, 2.5}, {9, -3, 3}, {3, -7, 1.5},
                                    {-3, -4, 2}, {-2, 3, 3},  {0, 0, 1}};
  std::vector<Waypoint> waypoints;
  for (const Eigen::Vector3d& p : points) waypoints.push_back(Waypoint{0, p, {}, {}, {}});
  TimeAllocationOptions options;
  options.limits.velocity = 8.0;
  options.limits.acceleration = 15.0;
  options.minimize = Minimize::snap;
  const TimeAllocationResult r = allocate_times(waypoints, options);
  EXPECT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.trajectory.coefficient_count(), 8);
  return r.trajectory;
}

/// The trajectory's state with the analytic heading ψ(t) = 0.8 sin(1.1 t) + 0.3 t added.
StateAt with_yaw(const PiecewisePolynomial& p) {
  return [p](double t) {
    State s = p.evaluate(t);
    s.yaw = 0.8 * std::sin(1.1 * t) + 0.3 * t;
    s.yaw_rate = 0.88 * std::cos(1.1 * t) + 0.3;
    s.yaw_acceleration = -0.968 * std::sin(1.1 * t);
    return s;
  };
}

TEST(FlatOutputs, RatesAndAccelerationsMatchFiniteDifferencesAlongAMinimumSnapLoop) {
  const PiecewisePolynomial p = loop_trajectory();
  const StateAt at = with_yaw(p);
  // The loop turns at a few rad/s; central differences of step 1e-4 are good to ~1e-7 there.
  for (const VehicleModel& m : {VehicleModel{}, model_with_drag({0.5, 0.2, 0.1})})
    expect_matches_finite_differences(at, m, 0.01, p.duration() - 0.01, FlatRegime::regular, 1.0,
                                      1e-5);
}

TEST(FlatOutputs, RatesMatchFiniteDifferencesInTheHeadingFallback) {
  // a + g e3 stays within 2e-4 rad of y_c(t) (roll π/2) for |t| ≤ 1 while the heading turns:
  // the fallback construction throughout.
  const double e = 1e-4;
  const auto at = [&](double t) {
    State s;
    s.yaw = 0.4 + 0.5 * t + 0.15 * t * t;
    s.yaw_rate = 0.5 + 0.3 * t;
    s.yaw_acceleration = 0.3;
    const double w = s.yaw_rate, w_dot = s.yaw_acceleration;
    const Eigen::Vector3d xc(std::cos(s.yaw), std::sin(s.yaw), 0.0), yc(-xc.y(), xc.x(), 0.0);
    const Eigen::Vector3d xc_dot = w * yc, yc_dot = -w * xc;
    const Eigen::Vector3d xc_ddot = w_dot * yc - w * w * xc, yc_ddot = -w_dot * xc - w * w * yc;
    // α(t) = g (y_c + e (t e3 + t² x_c)),  a = α − g e3.
    s.acceleration = kG * (yc + e * (t * kE3 + t * t * xc)) - kG * kE3;
    s.jerk = kG * (yc_dot + e * (kE3 + 2.0 * t * xc + t * t * xc_dot));
    s.snap = kG * (yc_ddot + e * (2.0 * xc + 4.0 * t * xc_dot + t * t * xc_ddot));
    return s;
  };
  expect_matches_finite_differences(at, VehicleModel{}, -1.0, 1.0, FlatRegime::heading_fallback,
                                    0.2, 1e-6);
}

// ---- Singular inputs ----

void expect_finite(const FlatOutputs& f) {
  EXPECT_TRUE(f.attitude.coeffs().allFinite());
  EXPECT_NEAR(f.attitude.norm(), 1.0, 1e-12);
  EXPECT_TRUE(std::isfinite(f.collective_thrust) && std::isfinite(f.collective_thrust_rate));
  EXPECT_TRUE(f.body_rate.allFinite());
  EXPECT_TRUE(f.body_angular_acceleration.allFinite());
}

TEST(FlatOutputs, FreeFallKeepsTheWorldVerticalAndTheHeading) {
  State s;
  s.acceleration = -kG * kE3;
  s.jerk = {3.0, -2.0, 1.0};
  s.snap = {-20.0, 5.0, 7.0};
  s.yaw = -2.5;
  s.yaw_rate = 0.6;
  s.yaw_acceleration = -1.5;
  for (double offset : {0.0, 1e-7, -5e-6}) {
    s.acceleration.x() = offset;
    const FlatOutputs f = flat_outputs(s);
    expect_finite(f);
    EXPECT_EQ(f.regime, FlatRegime::thrust_degenerate);
    EXPECT_LT(f.attitude.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(-2.5, kE3))), 1e-14);
    EXPECT_EQ(f.body_rate, Eigen::Vector3d(0.0, 0.0, 0.6));
    EXPECT_EQ(f.body_angular_acceleration, Eigen::Vector3d(0.0, 0.0, -1.5));
    EXPECT_NEAR(f.collective_thrust, 0.0, 1e-14);
    EXPECT_EQ(f.collective_thrust_rate, 1.0);  // e3ᵀ jerk
  }
  // Just above the threshold the exact formulas hold: huge but finite rates.
  s.acceleration.x() = 1e-4;
  const FlatOutputs f = flat_outputs(s);
  EXPECT_EQ(f.regime, FlatRegime::regular);
  expect_finite(f);
  expect_meets_thrust_definition(s, VehicleModel{}, f);
  EXPECT_GT(f.body_rate.norm(), 1e3);
}

TEST(FlatOutputs, SingularAndVerticalThrustAxesAreFinite) {
  std::mt19937_64 rng(3);
  const VehicleModel models[] = {VehicleModel{}, model_with_drag({0.4, 0.1, 0.2})};
  int fallbacks = 0;
  for (const VehicleModel& m : models) {
    for (int i = 0; i < 300; ++i) {
      State s = random_state(rng);
      const Eigen::Vector3d xc(std::cos(s.yaw), std::sin(s.yaw), 0.0), yc(-xc.y(), xc.x(), 0.0);
      const Eigen::Vector3d axes[] = {yc, -yc, xc, -xc, kE3, -kE3};
      const Eigen::Vector3d axis = axes[i % 6];
      const double tilt = std::vector<double>{0.0, 1e-12, 1e-6, 9e-4, 2e-3}[i / 6 % 5];
      // α = a + g e3 + d_x v = 8 (axis + tilt·e), e a random unit direction.
      std::normal_distribution<double> normal;
      const Eigen::Vector3d e = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      s.acceleration = 8.0 * (axis + tilt * e) - m.gravity * kE3 - m.rotor_drag.x() * s.velocity;
      const FlatOutputs f = flat_outputs(s, m);
      expect_finite(f);
      if (f.regime == FlatRegime::thrust_degenerate) {
        ADD_FAILURE() << "thrust 8 m/s² counted as degenerate";
        continue;
      }
      expect_meets_thrust_definition(s, m, f);
      const Eigen::Matrix3d R = f.attitude.toRotationMatrix();
      if (f.regime == FlatRegime::heading_fallback) {
        ++fallbacks;
        EXPECT_LT(std::abs(R.col(1).dot(xc)), 1e-12);
        // near roll ±π/2 without drag, body x stays within ~1e-3 rad of the heading direction
        if (m.rotor_drag.isZero()) EXPECT_GT(R.col(0).dot(xc), std::cos(2e-3));
      } else {
        EXPECT_LT(std::abs(R.col(0).dot(yc)), 1e-12);
      }
      if (m.rotor_drag.isZero() && i % 6 < 2 && tilt < 5e-4)
        EXPECT_EQ(f.regime, FlatRegime::heading_fallback) << "axis ±y_c, tilt " << tilt;
    }
  }
  EXPECT_GT(fallbacks, 50);
}

TEST(FlatOutputs, RejectsNonFiniteStatesAndBadModelsNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto with = [](auto change) {
    State s;
    change(s);
    return s;
  };
  using test::expect_invalid_input;
  expect_invalid_input([&] { (void)flat_outputs(with([&](State& s) { s.position.x() = nan; })); },
                       "state.position[0]");
  expect_invalid_input([&] { (void)flat_outputs(with([&](State& s) { s.velocity.z() = inf; })); },
                       "state.velocity[2]");
  expect_invalid_input(
      [&] { (void)flat_outputs(with([&](State& s) { s.acceleration.y() = nan; })); },
      "state.acceleration[1]");
  expect_invalid_input([&] { (void)flat_outputs(with([&](State& s) { s.jerk.z() = -inf; })); },
                       "state.jerk[2]");
  expect_invalid_input([&] { (void)flat_outputs(with([&](State& s) { s.snap.x() = nan; })); },
                       "state.snap[0]");
  expect_invalid_input([&] { (void)flat_outputs(with([&](State& s) { s.yaw = inf; })); },
                       "state.yaw ");
  expect_invalid_input([&] { (void)flat_outputs(with([&](State& s) { s.yaw_rate = nan; })); },
                       "state.yaw_rate");
  expect_invalid_input(
      [&] { (void)flat_outputs(with([&](State& s) { s.yaw_acceleration = nan; })); },
      "state.yaw_acceleration");
  for (double g : {0.0, -9.81, nan, inf}) {
    VehicleModel m;
    m.gravity = g;
    expect_invalid_input([&] { (void)flat_outputs(State{}, m); }, "model.gravity");
  }
  for (double d : {-0.1, nan, inf}) {
    expect_invalid_input(
        [&] {
          (void)flat_outputs(State{}, model_with_drag({0.1, d, 0.0}));
        },
        "model.rotor_drag[1]");
  }
}

// ---- Open loop on the race's rigid body ----

#if DYNTRAJ_TEST_WITH_SIM
TEST(FlatOutputs, FlownOpenLoopTheRigidBodyFollowsTheReference) {
  const PiecewisePolynomial p = loop_trajectory();
  const StateAt at = with_yaw(p);
  race::QuadrotorParams params;
  params.drag = 0.0;  // the race body's drag is isotropic: VehicleModel{} matches it at 0
  params.thrust_to_weight = 100.0;
  params.min_thrust_to_weight = 0.0;
  params.max_body_rate = Eigen::Vector3d::Constant(1e3);
  params.max_moment = Eigen::Vector3d::Constant(1e3);
  // τ = 20 ms as in the race; the lag is inverted: f_cmd = m (c + τ ċ).
  const race::Quadrotor quad(params);
  VehicleModel model;
  model.gravity = params.gravity;
  const double dt = 1e-3, horizon = 1.0;
  double worst = 0.0, worst_attitude = 0.0;
  for (double t0 = 0.5; t0 + horizon < p.duration(); t0 += 1.7) {
    const State s0 = at(t0);
    const FlatOutputs f0 = flat_outputs(s0, model);
    race::VehicleState v;
    v.position = s0.position;
    v.velocity = s0.velocity;
    v.attitude = f0.attitude;
    v.body_rate = f0.body_rate;
    v.thrust = params.mass * f0.collective_thrust;
    const int steps = static_cast<int>(std::lround(horizon / dt));
    for (int i = 0; i < steps; ++i) {
      // The command held over [t, t + dt], sampled at the midpoint.
      const FlatOutputs f = flat_outputs(at(t0 + (i + 0.5) * dt), model);
      const Eigen::Vector3d J = params.inertia, w = f.body_rate;
      race::VehicleCommand u;
      u.thrust = params.mass *
                 (f.collective_thrust + params.thrust_time_constant * f.collective_thrust_rate);
      u.moment = J.cwiseProduct(f.body_angular_acceleration) + w.cross(J.cwiseProduct(w));
      v = quad.step(v, u, dt);
      const State ref = at(t0 + (i + 1) * dt);
      worst = std::max(worst, (v.position - ref.position).norm());
      worst_attitude =
          std::max(worst_attitude, v.attitude.angularDistance(flat_outputs(ref, model).attitude));
    }
  }
  // Open loop, unstable: the error grows like t² from the integration's and the zero-order hold's
  // O(dt²) per step. Measured 3e-6 m and 1e-6 rad; dropping Ω × JΩ from the moment gives 0.5 m.
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(worst_attitude, 1e-4);
}
#else
TEST(FlatOutputs, FlownOpenLoopTheRigidBodyFollowsTheReference) {
  GTEST_SKIP() << "needs the race simulator (DYNTRAJ_BUILD_SIM)";
}
#endif

}  // namespace
}  // namespace dyntraj
