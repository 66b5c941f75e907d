// The trade-off between flight time and smoothness: duration and cost J against the time weight ρ
// for one seeded 14-waypoint circuit (v_max = 5 m/s, a_max = 5 m/s², minimum snap), printed as a
// Markdown table. Each ρ is run at the default budget (TimeAllocationOptions::max_evaluations) and
// at 1000 evaluations, where every run converges, to show how far the default stops from the
// optimum. "final stretch" is time_scale: the factor by which the last step slowed the free
// segments to meet the limits.
//   rho_curve [waypoints = 14] [seed = 2024]

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "dyntraj/time_allocation.hpp"
#include "support/random_circuit.hpp"

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 14;
  const unsigned seed =
      argc > 2 ? static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10)) : 2024u;
  if (n < 3) {
    std::fprintf(stderr, "usage: rho_curve [waypoints >= 3] [seed]\n");
    return 2;
  }
  const std::vector<dyntraj::Waypoint> waypoints = dyntraj::bench::random_circuit(n, seed);
  dyntraj::TimeAllocationOptions options;
  options.limits = {5.0, 5.0, std::nullopt};

  std::printf(
      "%d-waypoint circuit (seed %u), v_max = 5 m/s, a_max = 5 m/s², minimum snap, rest to "
      "rest.\n\n",
      n, seed);
  std::printf(
      "| ρ | duration [s] | J [m²/s⁷] | max ‖v‖ [m/s] | max ‖a‖ [m/s²] | evaluations | status "
      "| final stretch | duration, 1000 evaluations [s] | J, 1000 evaluations [m²/s⁷] |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|\n");
  for (double rho : {0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 30.0, 100.0, 300.0, 1000.0}) {
    options.time_weight = rho;
    options.max_evaluations = dyntraj::TimeAllocationOptions{}.max_evaluations;
    const dyntraj::TimeAllocationResult r = dyntraj::allocate_times(waypoints, options);
    options.max_evaluations = 1000;
    const dyntraj::TimeAllocationResult converged = dyntraj::allocate_times(waypoints, options);
    if (!r.ok() || !converged.ok()) {
      std::fprintf(stderr, "rho %g: %s\n", rho, (r.ok() ? converged : r).message.c_str());
      return 1;
    }
    std::printf("| %g | %.3f | %.4g | %.3f | %.3f | %d | %s | %.4f | %.3f | %.4g |\n", rho,
                r.duration, r.cost, r.max_speed, r.max_acceleration, r.evaluations,
                std::string(to_string(r.status)).c_str(), r.time_scale, converged.duration,
                converged.cost);
  }
  return 0;
}
