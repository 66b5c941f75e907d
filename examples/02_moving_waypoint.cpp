// 02 — Waypoints moved while the trajectory is flown: regeneration or Local Gaussian Modifier.
//
// A DynamicTrajectory runs on the simulated clock (deterministic: each regeneration is charged
// 0.3 s of computation on the trajectory's own time, a slow onboard computer) through six
// waypoints, sampled at 100 Hz as a controller would. Mid-flight two waypoints move:
//   - waypoint 4, seconds ahead, OUTSIDE the security zone: a new base trajectory is computed and
//     stitched in at a swapping point (the reference stays smooth across the swap);
//   - waypoint 5, moved once it is the next waypoint and INSIDE the security zone (reached in
//     less than T_security): there is no time to regenerate, so a Gaussian modifier bends the live
//     reference onto it. (Moved while waypoint 4 was still ahead, the Gaussian's tail would shift
//     waypoint 4 by a few millimetres: a modifier only pins the waypoint it is made for.)
// A twin trajectory flies the same course without the changes, for comparison.
//
// Usage: example_02_moving_waypoint [output folder, default "."]. Writes reference.csv,
// base_only.csv, events.csv, waypoints.csv and modifiers.csv there (scripts/plot_flight.py plots
// them) and prints a summary. Exits 1 if a property shown here does not hold.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <dyntraj/dyntraj.hpp>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::ModificationOutcome;
using dyntraj::ModificationResult;
using dyntraj::State;
using dyntraj::Waypoint;
using dyntraj::WaypointId;
using Eigen::Vector3d;

constexpr double kRate = 100.0;      // [Hz] the control loop
constexpr double kTolerance = 1e-6;  // [m] how exactly a waypoint must be hit

/// The current target of waypoint `id` (the course, with every accepted move applied).
Waypoint& target_of(std::vector<Waypoint>& targets, WaypointId id) {
  return *std::find_if(targets.begin(), targets.end(),
                       [&](const Waypoint& w) { return w.id == id; });
}

/// One modification, as events.csv and the summary report it.
struct Event {
  WaypointId id = 0;
  Vector3d offset = Vector3d::Zero();  // [m] how far the waypoint moved
  ModificationOutcome intended = ModificationOutcome::rejected;
  ModificationResult result;
};

void write_state(std::ofstream& out, double t, const State& s) {
  out << t;
  for (const Vector3d* v : {&s.position, &s.velocity, &s.acceleration})
    for (int axis = 0; axis < 3; ++axis) out << ',' << (*v)[axis];
  out << '\n';
}

}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path folder = argc > 1 ? argv[1] : ".";
  std::filesystem::create_directories(folder);

  dyntraj::DynamicTrajectoryOptions options;
  options.limits.velocity = 5.0;      // [m/s]
  options.limits.acceleration = 5.0;  // [m/s²]
  options.mode = dyntraj::RegenerationMode::simulated_clock;
  // The paper's Gaussian, to show it (the default, bump, keeps the limits: 03_wall_clock.cpp).
  options.modifier_kind = dyntraj::ModifierKind::gaussian;
  // [s] charged per regeneration; T_security = 5 × that, scaled by the waypoints left (≈ 0.9-1.7
  // s).
  options.simulated_computation_time = 0.3;

  State start;
  start.position = Vector3d(0.0, 0.0, 1.0);
  std::vector<Waypoint> targets = {
      {.id = 1, .position = {4.0, 1.0, 1.0}},  {.id = 2, .position = {8.0, 4.0, 1.5}},
      {.id = 3, .position = {12.0, 2.0, 2.0}}, {.id = 4, .position = {16.0, -2.0, 1.5}},
      {.id = 5, .position = {20.0, 0.0, 1.0}}, {.id = 6, .position = {24.0, 3.0, 1.0}},
  };

  // The flown trajectory and its unmodified twin get the same course and the same clock ticks.
  DynamicTrajectory flown(start, options);
  DynamicTrajectory twin(start, options);
  flown.set_waypoints(targets);
  twin.set_waypoints(targets);

  std::vector<Event> events = {
      {.id = 4, .offset = {0.0, 1.5, 0.5}, .intended = ModificationOutcome::regenerate},
      {.id = 5, .offset = {0.0, 0.3, 0.0}, .intended = ModificationOutcome::modifier},
  };
  std::vector<dyntraj::GaussianModifier> added;       // the modifiers the events created
  std::vector<std::pair<WaypointId, double>> misses;  // waypoint, |F(t_w) − target| at passing

  std::ofstream reference(folder / "reference.csv"), base_only(folder / "base_only.csv");
  for (std::ofstream* out : {&reference, &base_only}) {
    out->precision(10);
    *out << "t,px,py,pz,vx,vy,vz,ax,ay,az\n";
  }
  double max_speed = 0.0, max_acceleration = 0.0, base_speed = 0.0, base_acceleration = 0.0;
  std::size_t next_event = 0;

  // Until 2 s past the last waypoint's first planned time, and on while waypoints are still ahead
  // (the moves change the times), but never past 120 s of flight.
  const double end = flown.waypoint_times().back().time + 2.0;
  for (long k = 0; k / kRate <= end || (!flown.waypoints().empty() && k / kRate < 120.0); ++k) {
    const double t = static_cast<double>(k) / kRate;
    // Before the tick passes a waypoint: where the reference will be when it gets there.
    for (const dyntraj::WaypointTime& w : flown.waypoint_times()) {
      if (w.time > t) break;
      if (std::any_of(misses.begin(), misses.end(), [&](const auto& m) { return m.first == w.id; }))
        continue;
      misses.emplace_back(
          w.id, (flown.preview(w.time).position - target_of(targets, w.id).position).norm());
    }
    flown.set_time(t);
    twin.set_time(t);

    // The modifications, each at its moment: waypoint 4 at t = 3.2 s (seconds ahead), waypoint 5
    // at the first tick it is next and reached in less than T_security (inside the zone).
    if (next_event < events.size()) {
      Event& e = events[next_event];
      const std::optional<dyntraj::WaypointTime> next = flown.next_waypoint();
      const bool due = e.intended == ModificationOutcome::regenerate
                           ? t >= 3.2
                           : next && next->id == e.id && flown.in_security_zone();
      if (due) {
        Waypoint& target = target_of(targets, e.id);
        const std::vector<dyntraj::GaussianModifier> before = flown.live_modifiers();
        e.result = flown.modify_waypoint(e.id, target.position + e.offset);
        if (e.result.accepted()) target.position += e.offset;
        // The modifier just added is the one live now that was not live before.
        for (const dyntraj::GaussianModifier& m : flown.live_modifiers()) {
          const bool old =
              std::any_of(before.begin(), before.end(), [&](const dyntraj::GaussianModifier& b) {
                return b.mu == m.mu && b.sigma == m.sigma && b.amplitude == m.amplitude;
              });
          if (!old) added.push_back(m);
        }
        ++next_event;
      }
    }

    const State s = flown.evaluate(t), b = twin.evaluate(t);
    write_state(reference, t, s);
    write_state(base_only, t, b);
    max_speed = std::max(max_speed, s.velocity.norm());
    max_acceleration = std::max(max_acceleration, s.acceleration.norm());
    base_speed = std::max(base_speed, b.velocity.norm());
    base_acceleration = std::max(base_acceleration, b.acceleration.norm());
  }

  // ---- the files the plot script reads -------------------------------------------------------
  std::ofstream events_csv(folder / "events.csv");
  events_csv.precision(10);
  events_csv << "t,kind,outcome,waypoint,security_time,swap_time\n";
  for (const Event& e : events) {
    const auto swap =
        e.result.regeneration != 0 ? flown.swap_time(e.result.regeneration) : std::nullopt;
    events_csv << e.result.time << ",modify," << dyntraj::to_string(e.result.outcome) << ',' << e.id
               << ',' << e.result.security_time << ',';
    if (swap) events_csv << *swap;
    events_csv << '\n';
  }
  std::ofstream waypoints_csv(folder / "waypoints.csv");
  waypoints_csv.precision(10);
  waypoints_csv << "id,time,x,y,z\n";
  for (const dyntraj::WaypointTime& w : flown.passed_waypoints()) {
    const Vector3d& p = target_of(targets, w.id).position;
    waypoints_csv << w.id << ',' << w.time << ',' << p.x() << ',' << p.y() << ',' << p.z() << '\n';
  }
  std::ofstream modifiers_csv(folder / "modifiers.csv");
  modifiers_csv.precision(10);
  modifiers_csv << "mu,sigma,Ax,Ay,Az\n";
  for (const dyntraj::GaussianModifier& m : added)
    modifiers_csv << m.mu << ',' << m.sigma << ',' << m.amplitude.x() << ',' << m.amplitude.y()
                  << ',' << m.amplitude.z() << '\n';

  // ---- summary and checks --------------------------------------------------------------------
  bool ok = true;
  for (const Event& e : events) {
    const ModificationResult& r = e.result;
    const double ahead = r.waypoint_time.value_or(NAN) - r.time;
    std::printf(
        "t = %5.2f s: waypoint %lld moved by (%.2f, %.2f, %.2f) m, reached in %.2f s "
        "(T_security %.2f s, %s the zone) -> %s",
        r.time, static_cast<long long>(e.id), e.offset.x(), e.offset.y(), e.offset.z(), ahead,
        r.security_time, ahead < r.security_time ? "inside" : "outside",
        std::string(dyntraj::to_string(r.outcome)).c_str());
    if (r.outcome == ModificationOutcome::regenerate) {
      const auto swap = flown.swap_time(r.regeneration);
      if (swap)
        std::printf(", new trajectory live at t = %.3f s\n", *swap);
      else
        std::printf(", but it never went live\n");
      ok = ok && swap.has_value();
    } else if (r.outcome == ModificationOutcome::modifier && !added.empty()) {
      std::printf(", Gaussian mu = %.3f s, sigma = %.3f s, |A| = %.3f m\n", added.back().mu,
                  added.back().sigma, added.back().amplitude.norm());
    } else {
      std::printf(" %s\n", r.reason.c_str());
    }
    if (r.outcome != e.intended) {
      std::printf("FAIL: waypoint %lld: expected %s\n", static_cast<long long>(e.id),
                  std::string(dyntraj::to_string(e.intended)).c_str());
      ok = false;
    }
  }
  double worst = 0.0;
  for (const auto& [id, miss] : misses) {
    worst = std::max(worst, miss);
    if (miss > kTolerance) {
      std::printf("FAIL: waypoint %lld missed by %.3g m\n", static_cast<long long>(id), miss);
      ok = false;
    }
  }
  if (misses.size() != targets.size()) {
    std::printf("FAIL: %zu of %zu waypoints passed\n", misses.size(), targets.size());
    ok = false;
  }
  const dyntraj::DynamicTrajectoryStats stats = flown.stats();
  std::printf(
      "all %zu waypoints hit within %.1g m (worst %.2g m); %llu regenerations, %llu swap(s), "
      "%llu modifier(s)\n",
      misses.size(), kTolerance, worst, static_cast<unsigned long long>(stats.regenerations),
      static_cast<unsigned long long>(stats.swaps),
      static_cast<unsigned long long>(stats.modifiers_added));
  std::printf(
      "max |v| %.2f m/s, max |a| %.2f m/s^2 (without the changes: %.2f m/s, %.2f m/s^2; limits 5, "
      "5)\n",
      max_speed, max_acceleration, base_speed, base_acceleration);
  std::printf("CSV files written to %s\n",
              std::filesystem::absolute(folder).lexically_normal().c_str());
  return ok ? 0 : 1;
}
