// dyntraj against am_traj (FAST Lab's constrained generator) on the random walks of
// allocation_quality.cpp: mean duration over the bound L/v_max + v_max/a_max, the largest exact
// max‖v‖/v_max and max‖a‖/a_max over the seeds, and the wall time per waypoint, all from one run.
// am_traj is not part of dyntraj: scripts/am_traj_table.sh builds this file against a checkout
// of it. Prints a Markdown table.
//   am_traj_walks [seeds = 5]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>

#include "am_traj/am_traj.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/time_allocation.hpp"
#include "support/random_walk.hpp"

namespace {

struct Outcome {
  double duration = 0.0, speed = 0.0, acceleration = 0.0;  // [s], exact maxima
};

struct Column {
  double ratio = 0.0, worst_speed = 0.0, worst_acceleration = 0.0, seconds = 0.0;
  int failed = 0;
};

Outcome run_am_traj(const std::vector<dyntraj::Waypoint>& w, double v, double a, double time_weight,
                    int iterations) {
  std::vector<Eigen::Vector3d> points;
  for (const auto& x : w) points.push_back(x.position);
  const AmTraj generator(time_weight, 32.0, 1.0, v, a, iterations, 0.02);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const Trajectory t = generator.genOptimalTrajDTC(points, zero, zero, zero, zero);
  if (t.getPieceNum() == 0) return {};
  return {t.getTotalDuration(), t.getMaxVelRate(), t.getMaxAccRate()};
}

Outcome run_dyntraj(const std::vector<dyntraj::Waypoint>& w, double v, double a,
                    dyntraj::Minimize m, double aggressiveness) {
  dyntraj::TimeAllocationOptions o;
  o.limits.velocity = v;
  o.limits.acceleration = a;
  o.minimize = m;
  o.aggressiveness = aggressiveness;
  const auto r = dyntraj::allocate_times(w, o);
  return {r.trajectory.duration(), dyntraj::max_norm(r.trajectory, 1).value,
          dyntraj::max_norm(r.trajectory, 2).value};
}

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 5;
  using dyntraj::Minimize;
  struct Method {
    const char* name;
    std::function<Outcome(const std::vector<dyntraj::Waypoint>&, double, double)> run;
  };
  const std::vector<Method> methods = {
      {"am_traj, README weights (ρ_T = 1024)",
       [](const auto& w, double v, double a) { return run_am_traj(w, v, a, 1024.0, 32); }},
      {"am_traj, ρ_T = 262144, 128 iterations",
       [](const auto& w, double v, double a) { return run_am_traj(w, v, a, 262144.0, 128); }},
      {"dyntraj snap, default",
       [](const auto& w, double v, double a) { return run_dyntraj(w, v, a, Minimize::snap, 0.0); }},
      {"dyntraj jerk, default",
       [](const auto& w, double v, double a) { return run_dyntraj(w, v, a, Minimize::jerk, 0.0); }},
      {"dyntraj snap, aggressiveness 1",
       [](const auto& w, double v, double a) { return run_dyntraj(w, v, a, Minimize::snap, 1.0); }},
      {"dyntraj jerk, aggressiveness 1",
       [](const auto& w, double v, double a) { return run_dyntraj(w, v, a, Minimize::jerk, 1.0); }},
  };
  std::printf(
      "Mean duration / (L/v_max + v_max/a_max) over %d seeds (random walks of "
      "allocation_quality); worst exact max‖v‖/v_max, max‖a‖/a_max over the seeds; wall time per "
      "waypoint.\n\n",
      seeds);
  std::printf(
      "| v, a | waypoints | method | duration / bound | max v, a ratio | µs / waypoint |\n");
  std::printf("|---|---:|---|---:|---:|---:|\n");
  for (auto [v, a] : {std::pair{5.0, 5.0}, std::pair{10.0, 20.0}})
    for (int n : {6, 14, 26, 100})
      for (const Method& method : methods) {
        Column c;
        for (int seed = 0; seed < seeds; ++seed) {
          const auto w = dyntraj::bench::random_walk(n, 1000 + seed);
          dyntraj::DynamicLimits limits;
          limits.velocity = v;
          limits.acceleration = a;
          const double bound = dyntraj::bench::duration_bound(w, limits);
          const auto start = std::chrono::steady_clock::now();
          const Outcome o = method.run(w, v, a);
          c.seconds +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          if (!(o.duration > 0.0)) {
            ++c.failed;
            continue;
          }
          c.ratio += o.duration / bound;
          c.worst_speed = std::max(c.worst_speed, o.speed / v);
          c.worst_acceleration = std::max(c.worst_acceleration, o.acceleration / a);
        }
        const int solved = seeds - c.failed;
        std::printf("| %g, %g | %d | %s | %.3f%s | %.4f, %.4f | %.0f |\n", v, a, n, method.name,
                    solved > 0 ? c.ratio / solved : 0.0, c.failed > 0 ? " (some failed)" : "",
                    c.worst_speed, c.worst_acceleration, 1e6 * c.seconds / (seeds * n));
      }
}
