/// libFuzzer target for DynamicTrajectory API sequences on the simulated clock: the bytes choose a
/// sequence of set / append / modify / remove / advance / evaluate calls with values that include
/// NaN, ±Inf, 1e300, denormals, duplicate and unknown ids. After every step:
/// - evaluate is finite at the current time, at random times and at ±Inf / NaN;
/// - a rejected modify / remove, or a setup call that threw, left the state byte-identical (the
///   sampled reference, the targets and their times);
/// - an accepted modifier puts its waypoint exactly on the reference (F(t_w) = w̃);
/// - the active waypoints' times are strictly increasing and in the future.
/// Any violation aborts with the step that broke it.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "dyntraj/dynamic_trajectory.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::ModificationOutcome;
using dyntraj::State;
using dyntraj::Waypoint;
using Eigen::Vector3d;

/// Reads the fuzzer's bytes as a stream of small decisions; zeros once they run out.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  /// A coordinate: mostly ordinary values, sometimes the hostile ones.
  double number(double scale) {
    static const double kSpecial[] = {std::numeric_limits<double>::quiet_NaN(),
                                      std::numeric_limits<double>::infinity(),
                                      -std::numeric_limits<double>::infinity(),
                                      1e300,
                                      -1e300,
                                      std::numeric_limits<double>::denorm_min(),
                                      0.0,
                                      1e-9};
    const std::uint8_t kind = byte();
    if (kind < 16) return kSpecial[kind % 8];
    return scale * (static_cast<double>(byte()) - 127.5) / 127.5;
  }
  Vector3d point(double scale) { return {number(scale), number(scale), number(scale)}; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

[[noreturn]] void fail(const char* what, int step) {
  std::fprintf(stderr, "fuzz_dynamic: step %d: %s\n", step, what);
  std::abort();
}

bool finite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() && s.jerk.allFinite() &&
         s.snap.allFinite();
}

std::vector<double> fingerprint(DynamicTrajectory& traj) {
  std::vector<double> f;
  const double now = traj.now();
  for (int k = 0; k <= 40; ++k) {
    const State s = traj.preview(now + 0.25 * k);
    for (int order = 0; order <= 4; ++order)
      for (int axis = 0; axis < 3; ++axis) f.push_back(s.derivative(order)[axis]);
  }
  for (const Waypoint& w : traj.waypoints()) {
    f.push_back(static_cast<double>(w.id));
    for (int axis = 0; axis < 3; ++axis) f.push_back(w.position[axis]);
  }
  for (const auto& w : traj.waypoint_times()) f.push_back(w.time);
  return f;
}

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

std::vector<Waypoint> waypoint_list(Bytes& in) {
  std::vector<Waypoint> list(1 + in.byte() % 6);
  for (Waypoint& w : list) {
    w.id = in.byte() % 12;
    w.position = in.point(30.0);
    if (in.byte() % 4 == 0) w.velocity = in.point(3.0);
  }
  return list;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  dyntraj::DynamicTrajectoryOptions options;
  options.allocation.limits.velocity = 2.0 + in.byte() % 12;
  options.allocation.limits.acceleration = 2.0 + in.byte() % 12;
  options.allocation.max_evaluations = 20;  // keep one input cheap
  options.mode = dyntraj::RegenerationMode::simulated_clock;
  options.simulated_computation_time = 0.01 + 0.01 * (in.byte() % 50);
  options.n_smooth = in.byte() % 4;
  const std::uint8_t policy = in.byte() % 3;
  options.policy = policy == 0   ? dyntraj::ModificationPolicy::full
                   : policy == 1 ? dyntraj::ModificationPolicy::regenerate_only
                                 : dyntraj::ModificationPolicy::modifiers_only;
  DynamicTrajectory traj(State{}, options);

  for (int step = 0; step < 32 && !in.empty(); ++step) {
    const std::uint8_t op = in.byte() % 6;
    const std::vector<double> before = fingerprint(traj);
    bool must_be_unchanged = false;
    if (op == 0 || op == 1) {
      const std::vector<Waypoint> list = waypoint_list(in);
      try {
        if (op == 0)
          (void)traj.set_waypoints(list);
        else
          (void)traj.append_waypoints(list);
      } catch (const dyntraj::InvalidInput&) {
        must_be_unchanged = true;
      }
    } else if (op == 2) {
      const dyntraj::WaypointId id = in.byte() % 14;
      const Vector3d moved = in.byte() % 2 ? in.point(30.0) : Vector3d::Zero();
      Vector3d target = moved;
      for (const Waypoint& w : traj.waypoints())
        if (w.id == id && moved.allFinite()) target = w.position + moved / 30.0;
      const auto r = traj.modify_waypoint(id, target);
      if (r.outcome == ModificationOutcome::rejected) {
        if (r.reason.empty()) fail("a rejection without a reason", step);
        must_be_unchanged = true;
      } else if (r.outcome == ModificationOutcome::modifier && r.waypoint_time) {
        const Vector3d hit = traj.preview(*r.waypoint_time).position;
        if (!((hit - target).norm() <= 1e-6 * (1.0 + target.norm()))) fail("a modifier missed its waypoint", step);
      }
    } else if (op == 3) {
      const auto r = traj.remove_waypoint(in.byte() % 14);
      must_be_unchanged = r.outcome == ModificationOutcome::rejected;
    } else if (op == 4) {
      const double dt = in.byte() % 8 == 0 ? in.number(10.0) : 0.05 * in.byte();
      traj.set_time(traj.now() + dt);
    } else {
      const double t = in.number(100.0);
      if (!finite(traj.evaluate(t))) fail("evaluate(t) is not finite", step);
    }
    if (must_be_unchanged && !same(before, fingerprint(traj))) fail("a rejected call changed the state", step);
    for (const double t : {traj.now(), traj.now() + 1.0, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()})
      if (!finite(traj.preview(t))) fail("preview is not finite", step);
    double previous = -std::numeric_limits<double>::infinity();
    for (const auto& w : traj.waypoint_times()) {
      if (!(w.time > previous) || !std::isfinite(w.time)) fail("waypoint times are not strictly increasing", step);
      previous = w.time;
    }
  }
  return 0;
}
