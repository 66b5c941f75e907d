// The duration/smoothness trade-off of TimeAllocationOptions::aggressiveness: mean duration over
// the bound L/v_max + v_max/a_max and mean cost J over J at aggressiveness 0, on the seeded
// rest-to-rest random walks of allocation_quality.cpp (v = a = 5), minimum snap and jerk. Prints a
// Markdown table.
//   aggressiveness_curve [seeds = 5]

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "dyntraj/time_allocation.hpp"
#include "support/random_walk.hpp"

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 5;
  const std::vector<double> levels = {0.0, 0.25, 0.5, 0.75, 1.0};
  std::printf(
      "Means over %d seeds of 6, 14, 26 and 100 waypoints (v_max = a_max = 5): duration / (L/v_max "
      "+ v_max/a_max), J / J(aggressiveness 0), wall time per waypoint.\n\n",
      seeds);
  std::printf("| objective | aggressiveness | duration / bound | J / J(0) | µs / waypoint |\n");
  std::printf("|---|---:|---:|---:|---:|\n");
  for (dyntraj::Minimize m : {dyntraj::Minimize::snap, dyntraj::Minimize::jerk}) {
    std::vector<double> ratio(levels.size()), cost(levels.size()), micros(levels.size());
    int runs = 0;
    for (int n : {6, 14, 26, 100})
      for (int seed = 0; seed < seeds; ++seed, ++runs) {
        const auto w = dyntraj::bench::random_walk(n, 1000 + seed);
        dyntraj::TimeAllocationOptions o;
        o.limits = {5.0, 5.0, std::nullopt};
        o.minimize = m;
        const double bound = dyntraj::bench::duration_bound(w, o.limits);
        double base_cost = 0.0;
        for (std::size_t k = 0; k < levels.size(); ++k) {
          o.aggressiveness = levels[k];
          const auto start = std::chrono::steady_clock::now();
          const dyntraj::TimeAllocationResult r = dyntraj::allocate_times(w, o);
          const double seconds =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          if (!r.ok()) {
            std::fprintf(stderr, "n %d seed %d: %s\n", n, seed, r.message.c_str());
            return 1;
          }
          if (k == 0) base_cost = r.cost;
          ratio[k] += r.duration / bound;
          cost[k] += r.cost / base_cost;
          micros[k] += 1e6 * seconds / n;
        }
      }
    for (std::size_t k = 0; k < levels.size(); ++k)
      std::printf("| %s | %g | %.3f | %.3g | %.0f |\n",
                  m == dyntraj::Minimize::snap ? "snap" : "jerk", levels[k], ratio[k] / runs,
                  cost[k] / runs, micros[k] / runs);
  }
}
