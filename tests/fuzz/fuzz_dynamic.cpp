/// libFuzzer target for DynamicTrajectory API sequences on the simulated clock: the bytes choose
/// the options (limits, s = 2..4, N_smooth, policy, modifier kind, charged computation time) and a
/// sequence of set / append / modify / remove / advance / evaluate calls with values that include
/// NaN, ±Inf, 1e300, denormals, duplicate and unknown ids. After every step:
/// - evaluate is finite at the current time, a second ahead and at NaN / ±Inf (evaluate at a
///   non-finite t must not move the clock either);
/// - a rejected modify / remove, or a setup call that threw InvalidInput, left the state
///   byte-identical (the sampled reference, the targets, their times, the passed waypoints); a
///   rejection names its reason; any other exception escapes and fails;
/// - an accepted modifier puts its waypoint on the reference (F(t_w) = w̃, and its yaw, modulo
///   2π, when the move gives one), unless a bump move was scaled to the limits (limit_action
///   scaled: then it is missed by residual_miss) or a regeneration is pending (the move is
///   carried over to it, which times the waypoint itself);
/// - once the newest regeneration request is live and no modifier was added to that plan, every
///   active waypoint in it is on the reference at its time: no accepted move is lost. (A modifier
///   leaks into its neighbours, the paper's known weak point, so after one only its own waypoint
///   is exact. A bump move made while a regeneration is pending is carried over to it, where the
///   limits may scale it: after one, this check waits for the next request.)
/// - the active waypoints' times are finite, strictly increasing and in the future; the passed
///   ones' times never decrease, and set / append pass none at an earlier time (only one where
///   the vehicle is now).
/// A clock beyond 1e9 s (evaluate(1e300) is allowed and moves it there) no longer resolves a
/// segment's duration (1e300 + 5 == 1e300): every new waypoint is passed the moment it is planned
/// and each query's catch-up starts and finishes another regeneration at once. There only
/// finiteness is checked.
/// Any violation aborts with the step that broke it. DYNTRAJ_FUZZ_TRACE=1 prints every call with
/// its arguments at 17 digits (run the target on one input to get its reproducer).

#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "dyntraj/dynamic_trajectory.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/yaw.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::ModificationOutcome;
using dyntraj::State;
using dyntraj::Waypoint;
using Eigen::Vector3d;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Reads the fuzzer's bytes as a stream of small decisions; zeros once they run out.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const { return at_ >= size_; }
  std::uint8_t byte() { return at_ < size_ ? data_[at_++] : 0; }
  /// A coordinate: mostly ordinary values, sometimes the hostile ones.
  double number(double scale) {
    static const double kSpecial[] = {
        kNaN, kInf, -kInf, 1e300, -1e300, std::numeric_limits<double>::denorm_min(), 0.0, 1e-9};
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

bool tracing() {
  static const bool value = [] {
    const char* flag = std::getenv("DYNTRAJ_FUZZ_TRACE");
    return flag != nullptr && std::string_view(flag) == "1";
  }();
  return value;
}

void trace(const char* format, ...) {
  if (!tracing()) return;
  std::va_list args;
  va_start(args, format);
  std::vfprintf(stderr, format, args);
  va_end(args);
}

void trace_point(const char* name, const Vector3d& p) {
  trace(" %s=(%.17g, %.17g, %.17g)", name, p.x(), p.y(), p.z());
}

[[noreturn]] void fail(const char* what, int step) {
  std::fprintf(stderr, "fuzz_dynamic: step %d: %s (DYNTRAJ_FUZZ_TRACE=1 prints the calls)\n", step,
               what);
  std::abort();
}

bool finite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         s.jerk.allFinite() && s.snap.allFinite() && std::isfinite(s.yaw) &&
         std::isfinite(s.yaw_rate) && std::isfinite(s.yaw_acceleration) &&
         std::isfinite(s.yaw_jerk);
}

std::vector<double> fingerprint(DynamicTrajectory& traj) {
  std::vector<double> f;
  const double now = traj.now();
  f.push_back(now);
  for (int k = 0; k <= 40; ++k) {
    const State s = traj.preview(now + 0.25 * k);
    for (int order = 0; order <= 4; ++order)
      for (int axis = 0; axis < 3; ++axis) f.push_back(s.derivative(order)[axis]);
    f.insert(f.end(), {s.yaw, s.yaw_rate, s.yaw_acceleration, s.yaw_jerk});
  }
  for (const Waypoint& w : traj.waypoints()) {
    f.push_back(static_cast<double>(w.id));
    for (int axis = 0; axis < 3; ++axis) f.push_back(w.position[axis]);
    for (int k = 1; k <= 3; ++k)
      if (const Vector3d* d = w.fixed_derivative(k))
        for (int axis = 0; axis < 3; ++axis) f.push_back((*d)[axis]);
    f.push_back(w.yaw.value_or(-1e300));
  }
  for (const auto& w : traj.waypoint_times()) f.push_back(w.time);
  for (const auto& w : traj.passed_waypoints())
    f.push_back(static_cast<double>(w.id)), f.push_back(w.time);
  f.push_back(static_cast<double>(traj.live_modifiers().size()));
  return f;
}

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// True while the clock still resolves times well below a millisecond (see the top).
bool resolved(double now) { return std::abs(now) < 1e9; }

bool near(const Vector3d& a, const Vector3d& b) {
  return (a - b).norm() <= 1e-6 * (1.0 + b.norm());
}

std::vector<Waypoint> waypoint_list(Bytes& in) {
  std::vector<Waypoint> list(1 + in.byte() % 6);
  for (Waypoint& w : list) {
    w.id = in.byte() % 12;
    w.position = in.point(30.0);
    const std::uint8_t extras = in.byte();
    if (extras % 4 == 0) w.velocity = in.point(3.0);
    if (extras % 8 >= 6) w.yaw = in.number(4.0);
  }
  return list;
}

void trace_list(const char* call, const std::vector<Waypoint>& list) {
  trace("%s:", call);
  for (const Waypoint& w : list) {
    trace(" {id %lld", static_cast<long long>(w.id));
    trace_point("p", w.position);
    if (w.velocity) trace_point("v", *w.velocity);
    if (w.yaw) trace(" yaw=%.17g", *w.yaw);
    trace("}");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  dyntraj::DynamicTrajectoryOptions options;
  options.limits.velocity = 2.0 + in.byte() % 12;
  options.limits.acceleration = 2.0 + in.byte() % 12;
  options.tuning.max_evaluations = 20;  // keep one input cheap
  options.mode = dyntraj::RegenerationMode::simulated_clock;
  options.simulated_computation_time = 0.01 + 0.01 * (in.byte() % 50);
  options.n_smooth = in.byte() % 4;
  const std::uint8_t policy = in.byte() % 3;
  options.policy = policy == 0   ? dyntraj::ModificationPolicy::full
                   : policy == 1 ? dyntraj::ModificationPolicy::regenerate_only
                                 : dyntraj::ModificationPolicy::modifiers_only;
  // Minimum snap most of the time (the default), acceleration and jerk now and then.
  const std::uint8_t order_and_kind = in.byte();
  const std::uint8_t order = order_and_kind % 8;
  // Bit 3 of the same byte picks the kind, so the committed seeds keep their other options.
  options.modifier_kind = (order_and_kind >> 3) % 2 == 0 ? dyntraj::ModifierKind::gaussian
                                                         : dyntraj::ModifierKind::bump;
  options.minimize = order == 0   ? dyntraj::Minimize::acceleration
                     : order == 1 ? dyntraj::Minimize::jerk
                                  : dyntraj::Minimize::snap;
  trace("options: v %.17g a %.17g charged %.17g n_smooth %d policy %d minimize %d kind %s\n",
        options.limits.velocity, options.limits.acceleration, *options.simulated_computation_time,
        options.n_smooth, policy, static_cast<int>(options.minimize),
        std::string(to_string(options.modifier_kind)).c_str());
  DynamicTrajectory traj(State{}, options);

  std::uint64_t latest_request = 0;     // the newest regeneration request accepted
  std::optional<double> last_modifier;  // [s] when the latest modifier was accepted
  bool bump_since_request = false;      // a bump move since latest_request (maybe scaled on it)
  for (int step = 0; step < 32 && !in.empty(); ++step) {
    const std::uint8_t op = in.byte() % 6;
    const std::vector<double> before = fingerprint(traj);
    const std::size_t passed_before = traj.passed_waypoints().size();
    bool must_be_unchanged = false;
    trace("step %d now %.17g: ", step, traj.now());
    if (op == 0 || op == 1) {
      const std::vector<Waypoint> list = waypoint_list(in);
      trace_list(op == 0 ? "set_waypoints" : "append_waypoints", list);
      try {
        const auto r = op == 0 ? traj.set_waypoints(list) : traj.append_waypoints(list);
        if (r.outcome == ModificationOutcome::rejected)
          fail("a setup call rejected instead of throwing", step);
        latest_request = r.regeneration;
        bump_since_request = false;
        trace(" -> request %llu\n", static_cast<unsigned long long>(r.regeneration));
        // Only a waypoint where the vehicle is now may pass at once, never one at an older time.
        const auto passed = traj.passed_waypoints();
        for (std::size_t k = passed_before; k < passed.size(); ++k)
          if (resolved(traj.now()) && passed[k].time < traj.now())
            fail("set / append passed a waypoint at an earlier time", step);
      } catch (const dyntraj::InvalidInput& e) {
        trace(" -> InvalidInput: %s\n", e.what());
        if (std::string_view(e.what()).empty()) fail("InvalidInput without a message", step);
        must_be_unchanged = true;
      }
    } else if (op == 2) {
      const dyntraj::WaypointId id = in.byte() % 14;  // 12 and 13 never exist
      const Vector3d moved = in.byte() % 2 ? in.point(30.0) : Vector3d::Zero();
      Vector3d target = moved;
      for (const Waypoint& w : traj.waypoints())
        if (w.id == id && moved.allFinite()) target = w.position + moved / 30.0;
      const std::uint8_t derivatives = in.byte();
      std::optional<Vector3d> velocity, acceleration;
      if (derivatives % 4 == 1) velocity = in.point(3.0);
      if (derivatives % 8 == 2) acceleration = in.point(3.0);
      std::optional<double> yaw;
      if (derivatives % 16 >= 12) yaw = in.number(4.0);
      trace("modify_waypoint: id %lld", static_cast<long long>(id));
      trace_point("p", target);
      if (velocity) trace_point("v", *velocity);
      if (acceleration) trace_point("a", *acceleration);
      if (yaw) trace(" yaw=%.17g", *yaw);
      const std::uint64_t added_before = traj.stats().modifiers_added;
      const auto r = traj.modify_waypoint(id, target, velocity, acceleration, yaw);
      trace(" -> %s %s\n", std::string(to_string(r.outcome)).c_str(), r.reason.c_str());
      if (r.outcome == ModificationOutcome::rejected) {
        if (r.reason.empty()) fail("a rejection without a reason", step);
        must_be_unchanged = true;
      } else if (r.outcome == ModificationOutcome::modifier &&
                 traj.stats().modifiers_added > added_before) {
        // Only when one was added: a move to where the live plan already is adds nothing, and a
        // pending regeneration (another F at t_w) then stays.
        if (!r.waypoint_time) fail("a modifier without its waypoint time", step);
        trace("  t_w %.17g", *r.waypoint_time);
        trace_point("F(t_w)", traj.preview(*r.waypoint_time).position);
        trace("\n");
        const bool scaled = r.limit_action == dyntraj::LimitOutcome::scaled;
        // A bump move is carried over to a pending regeneration, and a Gaussian one restarts it
        // from the new target: that plan passes the waypoint at its own time, preview(t_w) then
        // reads it, so only a move with no regeneration pending is checked here (the request
        // ledger's property test checks that the target is passed in the end).
        const auto swap = latest_request > 0 ? traj.swap_time(latest_request) : std::nullopt;
        const bool pending = latest_request > 0 && !(swap && *swap <= traj.now());
        if (!scaled && !pending && !near(traj.preview(*r.waypoint_time).position, target))
          fail("a modifier missed its waypoint", step);
        if (yaw && !pending &&
            !(std::abs(dyntraj::shortest_turn(*yaw, traj.preview(*r.waypoint_time).yaw)) <= 1e-9))
          fail("a heading modifier missed its yaw", step);
        last_modifier = r.time;
        bump_since_request = bump_since_request || r.limit_action.has_value();
      } else if (r.outcome == ModificationOutcome::regenerate) {
        latest_request = r.regeneration;
        bump_since_request = false;
      }
    } else if (op == 3) {
      const dyntraj::WaypointId id = in.byte() % 14;
      trace("remove_waypoint: id %lld", static_cast<long long>(id));
      const auto r = traj.remove_waypoint(id);
      trace(" -> %s %s\n", std::string(to_string(r.outcome)).c_str(), r.reason.c_str());
      if (r.outcome == ModificationOutcome::rejected) {
        if (r.reason.empty()) fail("a rejection without a reason", step);
        must_be_unchanged = true;
      } else {
        latest_request = r.regeneration;
        bump_since_request = false;
      }
    } else if (op == 4) {
      const double dt = in.byte() % 8 == 0 ? in.number(10.0) : 0.05 * in.byte();
      trace("set_time: now + %.17g\n", dt);
      const double t = traj.now() + dt;
      try {
        traj.set_time(t);
        if (!std::isfinite(t)) fail("set_time accepted a non-finite time", step);
      } catch (const dyntraj::InvalidInput& e) {
        trace(" -> InvalidInput: %s\n", e.what());
        if (std::isfinite(t)) fail("set_time refused a finite time", step);
        must_be_unchanged = true;
      }
    } else {
      const double t = in.number(100.0);
      trace("evaluate: %.17g\n", t);
      if (!finite(traj.evaluate(t))) fail("evaluate(t) is not finite", step);
    }
    if (must_be_unchanged && resolved(traj.now()) && !same(before, fingerprint(traj)))
      fail("a rejected call changed the state", step);

    const double now = traj.now();
    if (!std::isfinite(now)) fail("the clock is not finite", step);
    for (const double t : {kNaN, kInf, -kInf})
      if (!finite(traj.evaluate(t))) fail("evaluate at a non-finite time is not finite", step);
    if (!same({traj.now()}, {now})) fail("evaluate at a non-finite time moved the clock", step);
    for (const double t : {now, now + 1.0})
      if (!finite(traj.preview(t))) fail("preview is not finite", step);

    if (!resolved(now)) continue;
    const std::vector<Waypoint> targets = traj.waypoints();
    const auto times = traj.waypoint_times();
    double previous = now;
    for (const auto& w : times) {
      if (!(w.time > previous) || !std::isfinite(w.time))
        fail("waypoint times are not strictly increasing and in the future", step);
      previous = w.time;
    }
    double passed_at = -kInf;
    for (const auto& w : traj.passed_waypoints()) {
      if (!(w.time >= passed_at)) fail("passing times decrease", step);
      passed_at = w.time;
    }
    // Once the newest request is live, nothing accepted may be left unflown. A modifier added
    // before its swap made the pending result stale (redone from the targets); one added after sits
    // on it.
    const auto swap = latest_request > 0 ? traj.swap_time(latest_request) : std::nullopt;
    if (swap && *swap <= now && !(last_modifier && *last_modifier >= *swap) && !bump_since_request)
      for (const auto& w : times)
        for (const Waypoint& target : targets)
          if (target.id == w.id && !near(traj.preview(w.time).position, target.position))
            fail("an accepted waypoint is not on the live reference", step);
  }
  return 0;
}
