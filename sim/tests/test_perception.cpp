// The racer's perception: what the camera sees, the prior map, dropout, the gate estimators, and
// the default model giving the races it always gave.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "camera.hpp"
#include "dyntraj/error.hpp"
#include "output.hpp"
#include "perception.hpp"
#include "race.hpp"

namespace dyntraj::race {
namespace {

Eigen::Quaterniond random_attitude(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

Eigen::Vector3d random_point(std::mt19937_64& rng, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  return Eigen::Vector3d(u(rng), u(rng), u(rng));
}

/// Three static gates on a straight line along +x, one lap: the vehicle flies +x.
Track straight_track() {
  Track track;
  track.name = "straight";
  track.laps = 1;
  track.start = Eigen::Vector3d(0.0, 0.0, 2.0);
  track.finish = Eigen::Vector3d(24.0, 0.0, 2.0);
  for (double x : {6.0, 12.0, 18.0}) {
    Gate gate;
    gate.nominal_centre = Eigen::Vector3d(x, 0.0, 2.0);
    gate.normal = Eigen::Vector3d::UnitX();
    track.gates.push_back(gate);
  }
  return track;
}

RaceConfig one_lap() {
  RaceConfig c;
  c.laps = 1;
  c.log_rate = 0.0;
  return c;
}

TEST(Perception, TheFieldOfViewAgreesWithTheCameraAngle) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> fov(1.0, 360.0);
  int seen = 0, hidden = 0;
  for (int i = 0; i < 5000; ++i) {
    PerceptionModel model;
    model.field_of_view = fov(rng);
    const Eigen::Quaterniond attitude = random_attitude(rng);
    const Eigen::Vector3d position = random_point(rng, 20.0), centre = random_point(rng, 20.0);
    const double angle = camera_angle(attitude, position, centre);
    const bool inside = angle <= 0.5 * model.field_of_view * std::numbers::pi / 180.0;
    EXPECT_EQ(observable(model, position, attitude, centre), inside)
        << "fov " << model.field_of_view << "°, angle " << angle << " rad";
    (inside ? seen : hidden) += 1;
    model.field_of_view = 360.0;
    EXPECT_TRUE(observable(model, position, attitude, centre));
  }
  EXPECT_GT(seen, 1000);
  EXPECT_GT(hidden, 1000);
}

TEST(Perception, GatesBehindTheCameraAreNeverObserved) {
  RaceConfig c = one_lap();
  c.track = straight_track();
  c.speed_limit = 6.0;
  c.perception.field_of_view = 90.0;
  c.constant_yaw = std::numbers::pi;  // flown backwards: every gate ahead is behind the camera
  c.perception.map_error = 0.15;
  c.seed = 2;
  const RaceResult backwards = run_race(c);
  ASSERT_EQ(backwards.gates.size(), 3u);
  const std::vector<Eigen::Vector3d> map = draw_map(backwards.track, 0.15, 2);
  for (const GateOutcome& g : backwards.gates) {
    EXPECT_EQ(g.observations, 0) << "gate " << g.gate << " seen before it was passed";
    // Never seen: the estimate is still the map, and the vehicle flew through the map's centre.
    const Gate& gate = backwards.track.gates[static_cast<std::size_t>(g.gate)];
    EXPECT_GT(g.map_error, 0.0);
    EXPECT_DOUBLE_EQ(g.estimate_error, g.map_error);
    EXPECT_NEAR(g.lateral,
                (map[static_cast<std::size_t>(g.gate)] - gate.centre(0.0)).dot(gate.lateral()),
                0.05)
        << "gate " << g.gate;
  }
  // Nothing seen ahead, nothing sent: the first plan was through the map's centres.
  EXPECT_EQ(backwards.modify_calls, 0u);
  // Passed gates are in front of the camera: perception does see the ones it can.
  EXPECT_GT(backwards.observations, 0);
  EXPECT_EQ(backwards.gate_observations.size(), 3u);

  c.constant_yaw = 0.0;  // facing the way it flies: every gate is seen on its approach
  const RaceResult forwards = run_race(c);
  for (const GateOutcome& g : forwards.gates) {
    EXPECT_GT(g.observations, 10) << "gate " << g.gate;
    EXPECT_LT(g.estimate_error, 1e-9) << "gate " << g.gate;  // seen without noise: corrected
  }
}

TEST(Perception, GatesOutsideTheRangeOrTooCloseAreNotObserved) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.5, 15.0);
  for (int i = 0; i < 2000; ++i) {
    PerceptionModel model;
    model.range = u(rng);
    model.min_distance = 0.5 * *model.range * u(rng) / 15.0;
    const Eigen::Quaterniond attitude = random_attitude(rng);
    const Eigen::Vector3d position = random_point(rng, 10.0), centre = random_point(rng, 10.0);
    const double distance = (centre - position).norm();
    EXPECT_EQ(observable(model, position, attitude, centre),
              distance >= model.min_distance && distance <= *model.range);
  }
  // In a race: a short range sees fewer gates, a long minimum distance loses the last metres.
  const RaceResult all = run_race(one_lap());
  RaceConfig c = one_lap();
  c.perception.range = 6.0;
  const RaceResult near = run_race(c);
  c.perception.range.reset();
  c.perception.min_distance = 6.0;
  const RaceResult far = run_race(c);
  EXPECT_LT(near.observations, all.observations / 2);
  EXPECT_LT(far.observations, all.observations);
  EXPECT_GT(near.observations, 0);
  for (const RaceResult* r : {&all, &near, &far}) EXPECT_FALSE(r->crashed) << r->end_reason;
}

TEST(Perception, BadModelsNameTheField) {
  const auto refused = [](auto change, const char* field) {
    RaceConfig c = one_lap();
    change(c.perception);
    try {
      check_config(c);
      ADD_FAILURE() << field << ": accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused([](PerceptionModel& m) { m.map_error = 10.5; }, "perception.map_error");
  refused([](PerceptionModel& m) { m.map_error = -0.1; }, "perception.map_error");
  refused([](PerceptionModel& m) { m.range = 0.0; }, "perception.range");
  refused([](PerceptionModel& m) { m.field_of_view = 0.0; }, "perception.field_of_view");
  refused([](PerceptionModel& m) { m.field_of_view = 361.0; }, "perception.field_of_view");
  refused([](PerceptionModel& m) { m.min_distance = -1.0; }, "perception.min_distance");
  refused(
      [](PerceptionModel& m) {
        m.range = 5.0;
        m.min_distance = 5.0;
      },
      "perception.min_distance");
  refused([](PerceptionModel& m) { m.dropout = 1.0; }, "perception.dropout");
  refused([](PerceptionModel& m) { m.dropout = std::nan(""); }, "perception.dropout");
  EXPECT_THROW(static_cast<void>(parse_estimator("median")), InvalidInput);
  for (GateEstimator e : {GateEstimator::latest, GateEstimator::mean, GateEstimator::kalman})
    EXPECT_EQ(parse_estimator(estimator_name(e)), e);
}

TEST(Perception, TheMapIsDrawnFromTheSeed) {
  const Track track = make_stadium_track(1, 1);
  const std::vector<Eigen::Vector3d> exact = draw_map(track, 0.0, 7);
  for (std::size_t g = 0; g < track.gates.size(); ++g)
    EXPECT_EQ(exact[g], track.gates[g].centre(0.0));
  EXPECT_EQ(draw_map(track, 0.4, 7), draw_map(track, 0.4, 7));
  EXPECT_NE(draw_map(track, 0.4, 7), draw_map(track, 0.4, 8));
  // σ per axis over many gates and seeds.
  const double sigma = 0.4;
  double sum = 0.0, squares = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    const std::vector<Eigen::Vector3d> map = draw_map(track, sigma, seed);
    for (std::size_t g = 0; g < track.gates.size(); ++g)
      for (int k = 0; k < 3; ++k) {
        const double e = map[g][k] - track.gates[g].centre(0.0)[k];
        sum += e;
        squares += e * e;
        ++n;
      }
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(squares / n), sigma, 0.03 * sigma);

  // A race plans on the map and reports each gate's error.
  RaceConfig c = one_lap();
  c.perception.map_error = 0.3;
  c.seed = 4;
  const RaceResult r = run_race(c);
  const std::vector<Eigen::Vector3d> map = draw_map(r.track, 0.3, 4);
  for (const GateOutcome& g : r.gates) {
    const auto k = static_cast<std::size_t>(g.gate);
    EXPECT_DOUBLE_EQ(g.map_error, (map[k] - r.track.gates[k].centre(0.0)).norm());
  }
  EXPECT_EQ(run_race(one_lap()).gates.front().map_error, 0.0);
}

/// [m] Root mean square over `trials` of each estimator's per-axis error on a static gate after
/// `n` observations of noise σ, its prior 0.5 m off.
double rms_error(GateEstimator kind, int n, double sigma, int trials) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, sigma);
  const Eigen::Vector3d truth(4.0, -2.0, 1.5);
  double squares = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    GateEstimate estimate(kind, truth + Eigen::Vector3d(0.5, -0.5, 0.5), 0.5, sigma);
    for (int i = 0; i < n; ++i)
      estimate.observe(i / 30.0, truth + Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    squares += (estimate.at(n / 30.0) - truth).squaredNorm();
  }
  return std::sqrt(squares / (3.0 * trials));
}

TEST(Perception, EstimatesConvergeOnAStaticGate) {
  const double sigma = 0.1;
  for (int n : {4, 16, 64, 256}) {
    const double bound = 3.0 * sigma / std::sqrt(static_cast<double>(n));
    EXPECT_LT(rms_error(GateEstimator::mean, n, sigma, 200), bound) << n << " observations";
    EXPECT_NEAR(rms_error(GateEstimator::latest, n, sigma, 200), sigma, 0.15 * sigma);
  }
  // The Kalman filter weighs its prior and keeps tracking (its process noise): well under one
  // observation's error, shrinking with the observations until its steady state.
  const double few = rms_error(GateEstimator::kalman, 4, sigma, 200);
  const double many = rms_error(GateEstimator::kalman, 256, sigma, 200);
  EXPECT_LT(many, few);
  EXPECT_LT(few, sigma);
  EXPECT_LT(many, 0.7 * sigma);
  // Before any observation every estimator is the map.
  const Eigen::Vector3d prior(1.0, 2.0, 3.0);
  for (GateEstimator e : {GateEstimator::latest, GateEstimator::mean, GateEstimator::kalman})
    EXPECT_EQ(GateEstimate(e, prior, 0.2, 0.05).at(3.0), prior);
}

TEST(Perception, TheKalmanFilterTracksAConstantVelocityGate) {
  const double sigma = 0.05;
  const Eigen::Vector3d start(2.0, 1.0, 2.0), velocity(0.0, 0.5, -0.2);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal(0.0, sigma);
  const int trials = 100;
  double position_squares = 0.0, latest_squares = 0.0, ahead_squares = 0.0, lag = 0.0;
  Eigen::Vector3d velocity_sum = Eigen::Vector3d::Zero();
  for (int trial = 0; trial < trials; ++trial) {
    GateEstimate kalman(GateEstimator::kalman, start, 0.0, sigma);
    GateEstimate latest(GateEstimator::latest, start, 0.0, sigma);
    GateEstimate mean(GateEstimator::mean, start, 0.0, sigma);
    double t = 0.0;
    for (int i = 1; i <= 150; ++i) {  // 5 s at 30 Hz
      t = i / 30.0;
      const Eigen::Vector3d seen =
          start + t * velocity + Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      kalman.observe(t, seen);
      latest.observe(t, seen);
      mean.observe(t, seen);
    }
    const Eigen::Vector3d truth = start + t * velocity;
    position_squares += (kalman.at(t) - truth).squaredNorm();
    latest_squares += (latest.at(t) - truth).squaredNorm();
    // Predicted ahead, where the gate will be; past kGateMaxPrediction the estimate holds.
    const double ahead = kGateMaxPrediction;
    ahead_squares += (kalman.at(t + ahead) - (truth + ahead * velocity)).squaredNorm();
    EXPECT_EQ(kalman.at(t + 10.0), kalman.at(t + ahead));
    velocity_sum += kalman.velocity();
    lag += (mean.at(t) - truth).norm();
  }
  const auto rms = [&](double squares) { return std::sqrt(squares / (3.0 * trials)); };
  EXPECT_LT(rms(position_squares), 0.7 * sigma);
  EXPECT_NEAR(rms(latest_squares), sigma, 0.15 * sigma);
  EXPECT_LT(rms(ahead_squares), 2.0 * sigma);
  // The velocity estimate is unbiased; the mean lags behind by about half the path.
  EXPECT_LT((velocity_sum / trials - velocity).norm(), 0.05);
  EXPECT_GT(lag / trials, 0.5);
}

TEST(Perception, DropoutLosesItsShareOfTheObservations) {
  Track track = make_stadium_track(2, 1);
  const std::vector<Eigen::Vector3d> no_noise(track.gates.size(), Eigen::Vector3d::Zero());
  for (double p : {0.0, 0.1, 0.5}) {
    PerceptionModel model;
    model.dropout = p;
    GatePerception perception(track, model, 0.0, 0.0, 3);
    for (int i = 0; i < 1000; ++i)
      perception.tick(i / 30.0, track.start, Eigen::Quaterniond::Identity(), no_noise);
    const double total = static_cast<double>(perception.observations() + perception.dropped());
    EXPECT_EQ(total, 1000.0 * static_cast<double>(track.gates.size()));
    EXPECT_NEAR(static_cast<double>(perception.dropped()) / total, p, 0.02) << "dropout " << p;
  }
  RaceConfig c = one_lap();
  c.perception.dropout = 0.3;
  const RaceResult r = run_race(c);
  const double total = static_cast<double>(r.observations + r.observations_dropped);
  EXPECT_NEAR(static_cast<double>(r.observations_dropped) / total, 0.3, 0.03);
  EXPECT_EQ(run_race(one_lap()).observations_dropped, 0);
}

/// Every field of the perception model set to its default, the range as an explicit infinity.
RaceConfig explicit_defaults(RaceConfig c) {
  c.perception.map_error = 0.0;
  c.perception.range = std::numeric_limits<double>::infinity();
  c.perception.field_of_view = 360.0;
  c.perception.min_distance = 0.0;
  c.perception.dropout = 0.0;
  c.perception.estimator = GateEstimator::latest;
  return c;
}

TEST(Perception, TheDefaultModelFliesTheRacesItAlwaysFlew) {
  RaceConfig noisy = one_lap();
  noisy.perception_noise = 0.05;
  noisy.perception_threshold = 0.25;  // a scenario's noise, without a second of resends
  noisy.seed = 2;
  for (const RaceConfig& c : {one_lap(), noisy}) {
    const RaceResult a = run_race(c), b = run_race(explicit_defaults(c));
    EXPECT_EQ(a.time_elapsed, b.time_elapsed);
    EXPECT_EQ(a.gates_passed, b.gates_passed);
    EXPECT_EQ(a.sends.size(), b.sends.size());
    EXPECT_EQ(a.max_tracking_error, b.max_tracking_error);
    EXPECT_EQ(summary_json(a), summary_json(b));
    EXPECT_EQ(a.observations, b.observations);
  }
  // `latest` without noise sends what the camera saw: the gate's true centre at that tick.
  const RaceResult r = run_race(one_lap());
  ASSERT_GT(r.sends.size(), 1u);
  for (std::size_t i = 1; i < r.sends.size(); ++i) {
    const Send& s = r.sends[i];
    EXPECT_EQ(s.position, r.track.gate_of(s.id).centre(s.time)) << "send " << i;
  }
  // Every gate seen at every tick: 8 gates times the ticks flown.
  EXPECT_EQ(r.observations % 8, 0);
  EXPECT_EQ(r.gate_observations.size(), 8u);
}

}  // namespace
}  // namespace dyntraj::race
