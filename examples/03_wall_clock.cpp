// A dynamic trajectory on the real clock: a control thread samples it at 500 Hz, a perception
// thread keeps moving the gates, and the main thread prints the trajectory's events as they
// happen. Exits 1 if a request was left without its end, or the reference left the limits.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <thread>
#include <vector>

#include "dyntraj/dyntraj.hpp"

int main() {
  using Clock = std::chrono::steady_clock;
  dyntraj::DynamicTrajectoryOptions options;  // worker thread, policy full, bump modifiers
  options.limits = {.velocity = 6.0, .acceleration = 6.0};
  dyntraj::State start;
  start.position = {0, 0, 1};
  dyntraj::DynamicTrajectory reference(start, options);
  std::vector<dyntraj::Waypoint> gates;
  for (int i = 0; i < 4; ++i)
    gates.push_back({i, Eigen::Vector3d(4.0 * (i + 1), i % 2 ? 1.5 : -1.5, 1.0 + 0.3 * i)});
  reference.set_waypoints(gates);

  const auto t0 = Clock::now();
  const auto now = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  std::atomic<bool> done{false};
  std::atomic<double> peak_acceleration{0.0};

  std::thread control([&] {  // 500 Hz: evaluate is lock-free, allocation-free, noexcept
    auto next = Clock::now();
    while (!done) {
      const dyntraj::State s = reference.evaluate(now());
      peak_acceleration = std::max(peak_acceleration.load(), s.acceleration.norm());
      next += std::chrono::microseconds(2000);
      std::this_thread::sleep_until(next);
    }
  });
  std::thread perception([&] {  // every 100 ms: each gate not yet passed drifts sideways
    while (!done) {
      const double t = now();
      for (const dyntraj::Waypoint& w : reference.waypoints()) {
        const Eigen::Vector3d seen = gates[static_cast<std::size_t>(w.id)].position +
                                     Eigen::Vector3d(0, 0.4 * std::sin(1.5 * t + w.id), 0);
        (void)reference.modify_waypoint(w.id, seen);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });

  std::map<std::uint64_t, int> ends;  // request → terminal events seen
  const auto print = [&](const dyntraj::DynamicEvent& e) {
    if (e.kind == dyntraj::EventKind::request_accepted) ends.try_emplace(e.request, 0);
    if (dyntraj::is_terminal(e.kind)) ++ends[e.request];
    if (e.kind == dyntraj::EventKind::request_accepted ||
        e.kind == dyntraj::EventKind::request_flown)
      return;  // one line per request is enough: print what is not routine
    std::printf("%7.3f s  %-22s", e.time, std::string(dyntraj::to_string(e.kind)).c_str());
    if (e.request != 0) std::printf(" request %llu", static_cast<unsigned long long>(e.request));
    if (e.waypoint >= 0) std::printf(" waypoint %ld", static_cast<long>(e.waypoint));
    if (e.kind == dyntraj::EventKind::swap || e.kind == dyntraj::EventKind::waypoint_passed)
      std::printf(" at %.3f s", e.at);
    if (e.kind == dyntraj::EventKind::waypoint_passed) std::printf(" miss %.4f m", e.miss);
    if (e.limit_action)
      std::printf(" (%s)", std::string(dyntraj::to_string(*e.limit_action)).c_str());
    if (!e.reason.empty()) std::printf(": %s", e.reason.c_str());
    std::printf("\n");
  };
  while (!reference.waypoints().empty() && now() < 20.0) {
    for (const dyntraj::DynamicEvent& e : reference.drain_events()) print(e);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  done = true;
  control.join();
  perception.join();
  reference.wait_idle();
  for (const dyntraj::DynamicEvent& e : reference.drain_events()) print(e);

  const int unended = static_cast<int>(
      std::count_if(ends.begin(), ends.end(), [](const auto& r) { return r.second != 1; }));
  const double ratio = peak_acceleration / options.limits.acceleration;
  const dyntraj::DynamicTrajectoryStats stats = reference.stats();
  std::printf(
      "%zu requests, %d without exactly one end; %llu modifiers, %llu swaps, %llu retries; "
      "peak |a| %.2f x a_max\n",
      ends.size(), unended, static_cast<unsigned long long>(stats.modifiers_added),
      static_cast<unsigned long long>(stats.swaps), static_cast<unsigned long long>(stats.retries),
      ratio);
  const bool ok = unended == 0 && ratio <= 1.0 + options.tuning.limit_margin + 1e-6 &&
                  reference.waypoints().empty();
  return ok ? 0 : 1;
}
