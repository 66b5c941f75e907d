#pragma once
/// The racer's perception: a prior map of the gates, a camera that sees some of them, and one
/// estimator per gate that turns what was seen into the position sent to the planner.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <string_view>
#include <vector>

#include "track.hpp"

namespace dyntraj::race {

/// How a gate's observations become its estimate.
enum class GateEstimator {
  latest,  ///< the last observation (the map before any)
  mean,    ///< the mean of every observation so far (the map before any)
  kalman,  ///< a constant-velocity Kalman filter per axis, its prior the map
};

/// "latest" | "mean" | "kalman".
[[nodiscard]] std::string_view estimator_name(GateEstimator estimator) noexcept;
/// The estimator of a name; throws InvalidInput naming `field` for any other text.
[[nodiscard]] GateEstimator parse_estimator(std::string_view text,
                                            std::string_view field = "--estimator");

/// What the camera can see and what perception believes. The defaults see every gate at every
/// tick from anywhere, start from the true centres and send the last observation.
struct PerceptionModel {
  /// [m] σ per axis of the Gaussian offset of each gate in the prior map (the planner's first
  /// waypoints and the estimators' prior); 0: the map is the true centres at t = 0.
  double map_error = 0.0;
  std::optional<double> range;  ///< [m] a gate farther than this is not observed; empty: no limit
  /// [°] full cone angle of the camera around the body x axis; 360: it sees every direction.
  double field_of_view = 360.0;
  double min_distance = 0.0;  ///< [m] a gate closer than this is not observed
  double dropout = 0.0;       ///< probability that one observation (one gate, one tick) is lost
  GateEstimator estimator = GateEstimator::latest;

  bool operator==(const PerceptionModel&) const = default;
};

/// Throws InvalidInput naming the field (perception.map_error, ...) unless map_error is in
/// [0, 10], range > 0, field_of_view in (0, 360], 0 <= min_distance < range, dropout in [0, 1).
void check_perception(const PerceptionModel& model);

/// Whether the camera at `position` with `attitude` (body → world) observes a gate centred at
/// `centre`: its distance is within [min_distance, range] and its angle from the body x axis
/// (camera_angle) at most field_of_view / 2.
[[nodiscard]] bool observable(const PerceptionModel& model, const Eigen::Vector3d& position,
                              const Eigen::Quaterniond& attitude, const Eigen::Vector3d& centre);

/// [m] The prior map of `track`: per gate its true centre at t = 0 plus a Gaussian offset of σ
/// `map_error` per axis, drawn from a stream of `seed` of its own (nothing drawn when it is 0).
[[nodiscard]] std::vector<Eigen::Vector3d> draw_map(const Track& track, double map_error,
                                                    std::uint64_t seed);

// The Kalman estimator's tuning.
/// [m²/s³] Spectral density of the white acceleration driving each axis of a gate's motion: the
/// shipped gates accelerate by up to ~1 m/s²; of 1, 0.1 and 0.01 this tracked them best.
inline constexpr double kGateProcessNoise = 0.1;
/// [m/s] σ of the prior velocity of a gate (the map says nothing about motion).
inline constexpr double kGatePriorVelocitySigma = 1.0;
/// [m] Floor of the prior position σ (a perfect map is still not trusted absolutely).
inline constexpr double kGatePriorPositionFloor = 0.01;
/// [m] Floor of the measurement σ (noise-free observations would make the filter brittle).
inline constexpr double kGateMeasurementFloor = 0.01;
/// [s] How far past its last observation the filter carries its position along its velocity;
/// then it holds (its covariance still grows): a gate unseen for long is not assumed to drift on.
/// Of 0.2, 0.5 and 1 s this did best where the field of view loses gates for seconds.
inline constexpr double kGateMaxPrediction = 0.2;

/// One gate's estimate of its centre from its observations (the map before any).
class GateEstimate {
 public:
  /// `prior`: the map's centre [m]; `map_error`, `noise`: the map's and the observations' σ [m]
  /// (the Kalman filter's, floored at kGatePriorPositionFloor and kGateMeasurementFloor).
  GateEstimate(GateEstimator kind, const Eigen::Vector3d& prior, double map_error, double noise);

  /// Adds an observation `seen` [m] of the centre as it was at time `t` [s] (non-decreasing).
  void observe(double t, const Eigen::Vector3d& seen);
  /// [m] The estimated centre at time `t` [s]: the Kalman filter predicts it forward (at most
  /// kGateMaxPrediction past its last observation); the others do not depend on t.
  [[nodiscard]] Eigen::Vector3d at(double t) const;
  /// [m/s] The Kalman filter's velocity estimate (zero for the others).
  [[nodiscard]] Eigen::Vector3d velocity() const { return velocity_; }
  [[nodiscard]] std::int64_t observations() const noexcept { return count_; }

 private:
  GateEstimator kind_;
  Eigen::Vector3d position_;  // latest: the last; mean: the running mean; kalman: the state
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  Eigen::Matrix2d covariance_;  // kalman: (position, velocity) of one axis, the same for all
  double variance_;             // kalman: measurement variance [m²]
  double time_ = 0.0;           // kalman: when the state holds [s]
  std::int64_t count_ = 0;
};

/// Perception over one race: the map, the camera, dropout, one GateEstimate per gate of `track`.
class GatePerception {
 public:
  /// `noise` [m]: σ of the observations; `latency` [s]: they show the gates this long ago;
  /// `seed`: the map's and the dropout's streams (their own, untouched when unused).
  GatePerception(const Track& track, const PerceptionModel& model, double noise, double latency,
                 std::uint64_t seed);

  /// One perception tick at time `t` [s] with the vehicle at `position` and `attitude`: each gate
  /// the camera sees (observable, at the centre it shows) and dropout spares is observed at that
  /// centre plus `noise[g]` (one per gate, drawn by the caller whether it is used or not).
  void tick(double t, const Eigen::Vector3d& position, const Eigen::Quaterniond& attitude,
            std::span<const Eigen::Vector3d> noise);

  [[nodiscard]] const std::vector<Eigen::Vector3d>& map() const noexcept { return map_; }
  [[nodiscard]] const GateEstimate& estimate(std::size_t gate) const { return estimates_[gate]; }
  [[nodiscard]] std::int64_t observations() const noexcept { return observations_; }
  [[nodiscard]] std::int64_t dropped() const noexcept { return dropped_; }  ///< lost to dropout

 private:
  const Track* track_;
  PerceptionModel model_;
  double latency_;
  std::vector<Eigen::Vector3d> map_;
  std::vector<GateEstimate> estimates_;
  std::mt19937_64 dropout_rng_;
  std::int64_t observations_ = 0;
  std::int64_t dropped_ = 0;
};

}  // namespace dyntraj::race
