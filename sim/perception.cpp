#include "perception.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "camera.hpp"
#include "dyntraj/error.hpp"

namespace dyntraj::race {

namespace {

/// The streams of a race's seed: 1 and 2 are the observation noise and the state estimate's
/// (race.cpp), 3 the map, 4 the dropout.
std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t stream) {
  return seed * 0x9E3779B97F4A7C15ULL + stream;
}

void require(bool ok, std::string_view field, std::string_view what) {
  if (!ok) throw InvalidInput(std::string(field) + " " + std::string(what));
}

}  // namespace

std::string_view estimator_name(GateEstimator estimator) noexcept {
  switch (estimator) {
    case GateEstimator::latest:
      return "latest";
    case GateEstimator::mean:
      return "mean";
    case GateEstimator::kalman:
      return "kalman";
  }
  return "latest";
}

GateEstimator parse_estimator(std::string_view text, std::string_view field) {
  for (GateEstimator e : {GateEstimator::latest, GateEstimator::mean, GateEstimator::kalman})
    if (text == estimator_name(e)) return e;
  throw InvalidInput(std::string(field) + ": unknown estimator \"" + std::string(text) +
                     "\" (expected latest, mean or kalman)");
}

void check_perception(const PerceptionModel& m) {
  require(m.map_error >= 0.0 && m.map_error <= 10.0, "perception.map_error",
          "must be in [0, 10] m");
  require(!m.range || (!std::isnan(*m.range) && *m.range > 0.0), "perception.range",
          "must be > 0 m (or none: unlimited)");
  require(m.field_of_view > 0.0 && m.field_of_view <= 360.0, "perception.field_of_view",
          "must be in (0, 360] degrees");
  require(std::isfinite(m.min_distance) && m.min_distance >= 0.0 &&
              (!m.range || m.min_distance < *m.range),
          "perception.min_distance", "must be >= 0 m and below perception.range");
  require(m.dropout >= 0.0 && m.dropout < 1.0, "perception.dropout", "must be in [0, 1)");
}

bool observable(const PerceptionModel& model, const Eigen::Vector3d& position,
                const Eigen::Quaterniond& attitude, const Eigen::Vector3d& centre) {
  const double distance = (centre - position).norm();
  if (distance < model.min_distance || (model.range && distance > *model.range)) return false;
  if (model.field_of_view >= 360.0) return true;
  return camera_angle(attitude, position, centre) <=
         0.5 * model.field_of_view * std::numbers::pi / 180.0;
}

std::vector<Eigen::Vector3d> draw_map(const Track& track, double map_error, std::uint64_t seed) {
  std::vector<Eigen::Vector3d> map;
  map.reserve(track.gates.size());
  for (const Gate& gate : track.gates) map.push_back(gate.centre(0.0));
  if (map_error <= 0.0) return map;
  std::mt19937_64 rng(stream_seed(seed, 3));
  std::normal_distribution<double> normal(0.0, map_error);
  for (Eigen::Vector3d& centre : map)
    for (int k = 0; k < 3; ++k) centre[k] += normal(rng);
  return map;
}

GateEstimate::GateEstimate(GateEstimator kind, const Eigen::Vector3d& prior, double map_error,
                           double noise)
    : kind_(kind), position_(prior) {
  const double p = std::max(map_error, kGatePriorPositionFloor);
  covariance_ << p * p, 0.0, 0.0, kGatePriorVelocitySigma * kGatePriorVelocitySigma;
  const double r = std::max(noise, kGateMeasurementFloor);
  variance_ = r * r;
}

void GateEstimate::observe(double t, const Eigen::Vector3d& seen) {
  ++count_;
  switch (kind_) {
    case GateEstimator::latest:
      position_ = seen;
      return;
    case GateEstimator::mean:
      position_ += (seen - position_) / static_cast<double>(count_);
      return;
    case GateEstimator::kalman:
      break;
  }
  // Predict to t (constant velocity, white acceleration of density q; the mean moves at most
  // kGateMaxPrediction along the velocity), then update on `seen`.
  const double dt = std::max(0.0, t - time_);
  time_ = std::max(time_, t);
  if (dt > 0.0) {
    Eigen::Matrix2d f;
    f << 1.0, dt, 0.0, 1.0;
    Eigen::Matrix2d q;
    q << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
    position_ += std::min(dt, kGateMaxPrediction) * velocity_;
    covariance_ = f * covariance_ * f.transpose() + kGateProcessNoise * q;
  }
  const double s = covariance_(0, 0) + variance_;
  const double k_position = covariance_(0, 0) / s, k_velocity = covariance_(1, 0) / s;
  const Eigen::Vector3d innovation = seen - position_;
  position_ += k_position * innovation;
  velocity_ += k_velocity * innovation;
  const Eigen::Matrix2d prior = covariance_;
  covariance_(0, 0) = (1.0 - k_position) * prior(0, 0);
  covariance_(0, 1) = (1.0 - k_position) * prior(0, 1);
  covariance_(1, 0) = covariance_(0, 1);
  covariance_(1, 1) = prior(1, 1) - k_velocity * prior(0, 1);
}

Eigen::Vector3d GateEstimate::at(double t) const {
  if (kind_ != GateEstimator::kalman) return position_;
  return position_ + std::min(t - time_, kGateMaxPrediction) * velocity_;
}

GatePerception::GatePerception(const Track& track, const PerceptionModel& model, double noise,
                               double latency, std::uint64_t seed)
    : track_(&track),
      model_(model),
      latency_(latency),
      map_(draw_map(track, model.map_error, seed)),
      dropout_rng_(stream_seed(seed, 4)) {
  estimates_.reserve(map_.size());
  for (const Eigen::Vector3d& prior : map_)
    estimates_.emplace_back(model.estimator, prior, model.map_error, noise);
}

void GatePerception::tick(double t, const Eigen::Vector3d& position,
                          const Eigen::Quaterniond& attitude,
                          std::span<const Eigen::Vector3d> noise) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (std::size_t g = 0; g < estimates_.size(); ++g) {
    const Eigen::Vector3d shown = track_->gates[g].centre(t - latency_);
    // Drawn for every gate at every tick: one gate's visibility never shifts another's draws.
    const bool lost = model_.dropout > 0.0 && unit(dropout_rng_) < model_.dropout;
    if (!observable(model_, position, attitude, shown)) continue;
    if (lost) {
      ++dropped_;
      continue;
    }
    ++observations_;
    estimates_[g].observe(t - latency_, shown + noise[g]);
  }
}

}  // namespace dyntraj::race
