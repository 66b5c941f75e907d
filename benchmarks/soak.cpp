// Soak test (not in CI; scripts/soak.sh): one simulated hour of a DynamicTrajectory on its
// simulated clock, flown like a race that never ends. An 8-gate circuit (radius 12 m, limits 5 m/s,
// 5 m/s², minimum snap, each regeneration charged 0.05 s) is kept 16 gates ahead: every passed gate
// is appended again, one lap later, under a fresh id. The gates sway sideways (0.5 m at 0.1 Hz,
// like the paper's race) and perception reports one at 30 Hz (every other report the next gate,
// which inside the security zone becomes a modifier, the others regenerations); the controller
// calls evaluate at 1 kHz. Per 5-minute block of simulated time it prints evaluate's latency (p50,
// p99, max), the live modifier and waypoint counts (max over the block), RSS and the block's stats.
//
// The process exits 1 if evaluate was ever not finite, the vehicle stopped passing gates, or
// anything grows: RSS, live modifiers or active waypoints higher in the last block than in the
// second (the first holds the warm-up) by more than a margin.
//   soak [--minutes N = 60] [--no-moves]   (--no-moves: the same flight without perception, a
//   baseline)

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "dyntraj/dynamic_trajectory.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::Waypoint;
using Eigen::Vector3d;

constexpr int kGates = 8;
constexpr int kAhead = 16;              // active waypoints kept
constexpr double kRadius = 12.0;        // [m]
constexpr double kSway = 0.5;           // [m]
constexpr double kSwayFrequency = 0.1;  // [Hz]
constexpr double kBlock = 300.0;        // [s] of simulated time per report line

/// Resident set size [MiB] from /proc/self/statm (second field, in pages).
double rss_mib() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1.0;
  long size = 0, resident = 0;
  const int read = std::fscanf(f, "%ld %ld", &size, &resident);
  std::fclose(f);
  return read == 2 ? static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
                         (1024.0 * 1024.0)
                   : -1.0;
}

/// Gate g of the circuit at time t: on the circle, swaying along the radius (each gate its own
/// phase).
Vector3d gate_position(int gate, double t) {
  const double angle = 2.0 * std::numbers::pi * gate / kGates;
  const double r = kRadius + kSway * std::sin(2.0 * std::numbers::pi * kSwayFrequency * t + gate);
  return {r * std::cos(angle), r * std::sin(angle), 2.0 + 0.5 * std::sin(3.0 * angle)};
}

int gate_of(dyntraj::WaypointId id) { return static_cast<int>(id % kGates); }

double percentile(std::vector<float>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  return sorted[std::min(sorted.size() - 1,
                         static_cast<std::size_t>(q * static_cast<double>(sorted.size())))];
}

/// A failure message with its numbers replaced by '#', so failures group by reason.
std::string failure_class(const std::string& message) {
  std::string out;
  for (char c : message) {
    const bool digit = (c >= '0' && c <= '9') || c == '.' || c == 'e' || c == '-';
    if (!(digit && !out.empty() && out.back() == '#')) out += (c >= '0' && c <= '9') ? '#' : c;
  }
  return out;
}

struct Block {
  double rss = 0.0;           // [MiB] at the block's end
  std::size_t modifiers = 0;  // max live modifiers seen
  std::size_t waypoints = 0;  // max active waypoints seen
};

}  // namespace

int main(int argc, char** argv) {
  double minutes = 60.0;
  bool moves = true;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--minutes") == 0 && i + 1 < argc) {
      minutes = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--no-moves") == 0) {
      moves = false;
    } else {
      std::fprintf(stderr, "usage: soak [--minutes N = 60] [--no-moves]\n");
      return 2;
    }
  }
  if (!(minutes > 0.0)) {
    std::fprintf(stderr, "soak: --minutes must be > 0\n");
    return 2;
  }
  const double duration = 60.0 * minutes;

  dyntraj::DynamicTrajectoryOptions options;
  options.limits.velocity = 5.0;
  options.limits.acceleration = 5.0;
  options.mode = dyntraj::RegenerationMode::simulated_clock;
  options.simulated_computation_time = 0.05;
  dyntraj::State start;
  start.position = gate_position(kGates - 1, 0.0) + Vector3d(0.0, -3.0, 0.0);
  DynamicTrajectory traj(start, options);

  dyntraj::WaypointId next_id = 0;  // ids only grow: gate g of lap k is k·8 + g
  std::vector<Waypoint> initial;
  for (; next_id < kAhead; ++next_id)
    initial.push_back({next_id, gate_position(gate_of(next_id), 0.0)});
  traj.set_waypoints(initial);

  const double rss_start = rss_mib();
  std::printf(
      "soak: %.0f simulated minutes, evaluate at 1 kHz, modify_waypoint at %s, %d gates kept "
      "ahead\n",
      minutes, moves ? "30 Hz" : "0 Hz (--no-moves)", kAhead);
  std::printf("RSS at start %.2f MiB\n\n", rss_start);
  std::printf(
      "| block [min] | evaluate p50 [ns] | p99 [ns] | p99.9 [ns] | max [ns] | live modifiers (max) "
      "| waypoints (max) "
      "| gates passed (re-appended) | modifiers added | regenerations | swaps | discarded | failed "
      "| RSS [MiB] |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");

  const auto wall_start = std::chrono::steady_clock::now();
  std::vector<float> latencies;
  latencies.reserve(static_cast<std::size_t>(kBlock * 1000.0) + 16);
  std::vector<Block> blocks;
  Block block;
  dyntraj::DynamicTrajectoryStats previous{};
  std::size_t passed_total = 0, passed_before = 0;
  bool finite = true;
  std::size_t round_robin = 0;
  std::uint64_t failed_seen = 0;
  std::map<std::string, std::size_t> failure_reasons;
  // The request ledger: when each request was accepted, and how many terminal events it got.
  std::map<std::uint64_t, std::pair<double, int>> requests;
  std::map<dyntraj::EventKind, std::size_t> endings;
  std::map<std::string, std::size_t> drop_reasons;
  const auto drain = [&] {
    for (const dyntraj::DynamicEvent& e : traj.drain_events()) {
      if (e.kind == dyntraj::EventKind::request_accepted) requests[e.request] = {e.time, 0};
      if (!dyntraj::is_terminal(e.kind)) continue;
      ++requests[e.request].second;
      ++endings[e.kind];
      if (e.kind == dyntraj::EventKind::change_dropped) ++drop_reasons[failure_class(e.reason)];
    }
  };
  const long ticks = std::lround(duration * 1000.0);
  const long block_ticks = std::lround(kBlock * 1000.0);
  for (long tick = 1; tick <= ticks; ++tick) {
    const double t = 1e-3 * static_cast<double>(tick);
    const auto before = std::chrono::steady_clock::now();
    const dyntraj::State s = traj.evaluate(t);
    const auto after = std::chrono::steady_clock::now();
    latencies.push_back(
        static_cast<float>(std::chrono::duration<double, std::nano>(after - before).count()));
    if (!(s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite()))
      finite = false;

    if (tick % 33 == 0) {  // perception, ~30 Hz: report where a gate is now
      const std::vector<Waypoint> active = traj.waypoints();
      if (moves && !active.empty()) {
        dyntraj::WaypointId id = active[round_robin++ % active.size()].id;
        if (tick % 66 == 0)
          if (const auto next = traj.next_waypoint()) id = next->id;
        (void)traj.modify_waypoint(id, gate_position(gate_of(id), t));
      }
      // Passed gates come round again a lap later: keep kAhead ahead.
      const std::size_t now_active = traj.waypoints().size();
      if (now_active < kAhead) {
        std::vector<Waypoint> lap;
        for (std::size_t k = now_active; k < kAhead; ++k, ++next_id)
          lap.push_back({next_id, gate_position(gate_of(next_id), t)});
        passed_total += lap.size();
        (void)traj.append_waypoints(lap);
      }
      // Why regenerations fail, by reason (numbers stripped): polled here, so a burst between two
      // polls counts once, under the latest reason.
      if (const dyntraj::DynamicTrajectoryStats now_stats = traj.stats();
          now_stats.failed != failed_seen) {
        failed_seen = now_stats.failed;
        ++failure_reasons[failure_class(now_stats.last_failure)];
      }
      block.modifiers =
          std::max(block.modifiers, traj.live_modifiers().size() + traj.live_bumps().size());
      drain();
      block.waypoints = std::max(block.waypoints, traj.waypoints().size());
    }

    if (tick % block_ticks == 0 || tick == ticks) {
      std::sort(latencies.begin(), latencies.end());
      const dyntraj::DynamicTrajectoryStats stats = traj.stats();
      block.rss = rss_mib();
      const double from = kBlock * static_cast<double>(blocks.size()) / 60.0;
      std::printf(
          "| %.0f–%.0f | %.0f | %.0f | %.0f | %.0f | %zu | %zu | %zu | %llu | %llu | %llu | %llu | "
          "%llu | %.2f |\n",
          from, t / 60.0, percentile(latencies, 0.5), percentile(latencies, 0.99),
          percentile(latencies, 0.999), static_cast<double>(latencies.back()), block.modifiers,
          block.waypoints, passed_total - passed_before,
          static_cast<unsigned long long>(stats.modifiers_added - previous.modifiers_added),
          static_cast<unsigned long long>(stats.regenerations - previous.regenerations),
          static_cast<unsigned long long>(stats.swaps - previous.swaps),
          static_cast<unsigned long long>(stats.discarded - previous.discarded),
          static_cast<unsigned long long>(stats.failed - previous.failed), block.rss);
      std::fflush(stdout);
      blocks.push_back(block);
      previous = stats;
      passed_before = passed_total;
      block = Block{};
      latencies.clear();
    }
  }

  const dyntraj::DynamicTrajectoryStats stats = traj.stats();
  const double rss_end = rss_mib();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  std::printf("\nRSS at start %.2f MiB, at end %.2f MiB; %.0f s wall time\n", rss_start, rss_end,
              wall);
  std::printf(
      "totals: %zu gates passed, %llu modifiers added, %llu regenerations, %llu swaps, %llu "
      "discarded, "
      "%llu failed (last failure: %s), %llu rejected\n",
      passed_total, static_cast<unsigned long long>(stats.modifiers_added),
      static_cast<unsigned long long>(stats.regenerations),
      static_cast<unsigned long long>(stats.swaps),
      static_cast<unsigned long long>(stats.discarded),
      static_cast<unsigned long long>(stats.failed),
      stats.last_failure.empty() ? "none" : stats.last_failure.c_str(),
      static_cast<unsigned long long>(stats.rejected));

  for (const auto& [reason, count] : failure_reasons)
    std::printf("  failed (polled) %zu× %s\n", count, reason.c_str());
  drain();
  // Silent: accepted more than 10 s before the end and never ended; twice: more than one end.
  std::size_t silent = 0, twice = 0, open = 0;
  for (const auto& [id, entry] : requests) {
    if (entry.second > 1) ++twice;
    if (entry.second == 0) (entry.first < duration - 10.0 ? silent : open) += 1;
  }
  std::printf(
      "requests: %zu accepted, %zu flown, %zu superseded, %zu dropped, %zu still open (accepted in "
      "the last 10 s), %zu silent, %zu ended twice; regeneration failures %.2f %% (%llu of %llu), "
      "%llu retried\n",
      requests.size(), endings[dyntraj::EventKind::request_flown],
      endings[dyntraj::EventKind::request_superseded], endings[dyntraj::EventKind::change_dropped],
      open, silent, twice,
      stats.regenerations > 0
          ? 100.0 * static_cast<double>(stats.failed) / static_cast<double>(stats.regenerations)
          : 0.0,
      static_cast<unsigned long long>(stats.failed),
      static_cast<unsigned long long>(stats.regenerations),
      static_cast<unsigned long long>(stats.retries));
  for (const auto& [reason, count] : drop_reasons)
    std::printf("  dropped %zu× %s\n", count, reason.c_str());

  // Growth: compare the last block with the second (the first includes start-up and first laps).
  bool ok = finite && silent == 0 && twice == 0;
  if (!finite) std::printf("FAIL: evaluate returned a non-finite state\n");
  if (silent > 0 || twice > 0)
    std::printf("FAIL: %zu requests never ended, %zu ended twice\n", silent, twice);
  const double expected_gates = duration / 30.0;  // a lap of ~75 m takes well under 30 s at 5 m/s
  if (static_cast<double>(passed_total) < expected_gates) {
    std::printf("FAIL: only %zu gates passed (expected more than %.0f): the vehicle got stuck\n",
                passed_total, expected_gates);
    ok = false;
  }
  if (blocks.size() >= 3) {
    const Block& early = blocks[1];
    const Block& late = blocks.back();
    if (late.rss > early.rss + 1.0) {
      std::printf("FAIL: RSS grew from %.2f to %.2f MiB\n", early.rss, late.rss);
      ok = false;
    }
    if (late.modifiers > 2 * early.modifiers + 8) {
      std::printf("FAIL: live modifiers grew from %zu to %zu\n", early.modifiers, late.modifiers);
      ok = false;
    }
    if (late.waypoints > early.waypoints) {
      std::printf("FAIL: active waypoints grew from %zu to %zu\n", early.waypoints, late.waypoints);
      ok = false;
    }
  }
  std::printf("%s\n", ok ? "soak: ok (no growth)" : "soak: FAILED");
  return ok ? 0 : 1;
}
