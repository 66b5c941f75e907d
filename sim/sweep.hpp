#pragma once
/// The benchmark sweep: speed limits × added delays × strategies × seeds, run on a few threads.

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "race.hpp"

namespace dyntraj::race {

struct SweepConfig {
  std::vector<double> speed_limits{5.0, 10.0, 15.0, 20.0};  ///< [m/s]
  std::vector<double> delays{0.0, 0.5, 1.0};                ///< [s]
  /// Strategy names (see strategy_name).
  std::vector<std::string> strategies{"full", "regen-only", "lgm-only", "ideal"};
  /// Modifier kinds: every run above once per kind.
  std::vector<ModifierKind> modifiers{ModifierKind::bump};
  /// Difficulty: speeds of the moving gates [m/s] and σ of the perception noise [m]; empty = the
  /// base configuration's. Every run above once per value.
  std::vector<double> gate_speeds;
  std::vector<double> perception_noises;
  /// Perception: σ of the map's error [m] and the camera's field of view [°]; empty = the base
  /// configuration's (base.perception). Every run above once per value.
  std::vector<double> map_errors;
  std::vector<double> fields_of_view;
  /// Heading policies: every run above once per policy; empty = the base configuration's.
  std::vector<HeadingPolicy> headings;
  int seeds = 5;  ///< seeds first_seed .. first_seed + seeds − 1
  std::uint64_t first_seed = 1;
  RaceConfig base;       ///< everything else (speed, delay, strategy, seed overwritten)
  unsigned threads = 0;  ///< 0: std::thread::hardware_concurrency(), at least 1
};

/// The runs of a sweep, in a fixed order (heading, modifier, gate speed, noise, map error, field
/// of view, speed, delay, strategy, seed). `ideal` has no delay, so it is run once per speed and
/// seed (with delay 0), not once per delay.
[[nodiscard]] std::vector<RaceConfig> sweep_runs(const SweepConfig& sweep);

/// Runs every configuration on `threads` threads; results come back in the order of `runs`
/// whatever the scheduling, so the outputs are deterministic. `progress` (may be null) gets a
/// progress bar: redrawn in place when `interactive`, otherwise a line every 10 %.
[[nodiscard]] std::vector<RaceResult> run_all(const std::vector<RaceConfig>& runs, unsigned threads,
                                              std::ostream* progress, bool interactive);

/// A duration for a person to read: "3.2 s" under 10 s, "18 s" under a minute, then "2 min 05 s"
/// and "1 h 04 min" (negative or not finite: "0.0 s").
[[nodiscard]] std::string format_duration(double seconds);

/// One line of run_all's progress bar after `done` of `total` runs and `seconds` of wall-clock
/// time: "race sweep [####....] 12/80 runs, 3.2 s elapsed, ~18 s left". The estimate of the time
/// left (the mean wall-clock time per finished run × the runs left) is shown once a run finished
/// and until the last one did.
[[nodiscard]] std::string progress_line(std::size_t done, std::size_t total, double seconds);

/// Folder name of one run inside a sweep's output: v10_d0.5_full_s1 (Gaussian modifiers, the
/// paper's), v10_d0.5_full_s1_bump (bumps); _g0.5 / _n0.05 when the gate speed is not 0.1 m/s or
/// the perception noise not 0; _m1.5 / _fov90 when the map error is not 0 or the field of view not
/// 360°; _velocity / _next-gate for those heading policies.
[[nodiscard]] std::string run_name(const RaceConfig& config);

}  // namespace dyntraj::race
