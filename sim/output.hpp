#pragma once
/// What a race writes: summary.json, CSV logs, and a sweep's results.md / results.csv.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "race.hpp"

namespace dyntraj::race {

/// x rounded to 1e-6 and printed in the shortest form that reads back to that value (so the same
/// run always prints the same bytes). Non-finite values print as null.
[[nodiscard]] std::string format_number(double x);

/// The summary object, keys in this order: speed_limit, delay, strategy, seed,
/// max_reference_speed, mean_reference_speed, max_speed, mean_speed, time_elapsed, gates_passed,
/// gates_total, success, then scenario, lap_times, worst_gate_offset, crashed, heading,
/// worst_camera_angle_deg, mean_camera_angle_deg. One line, no trailing newline.
[[nodiscard]] std::string summary_json(const RaceResult& result);

/// The limits a race planned with (RaceResult::limits) as one JSON object: velocity [m/s],
/// acceleration [m/s²], thrust_min, thrust_max [m/s²], body_rate [rad/s] (null: none), gravity,
/// arena {min, max} ([x, y, z] in m, null: unbounded).
[[nodiscard]] std::string limits_json(const DynamicLimits& limits);

/// [°] of an angle in radians (the camera angles of the summary and tables).
[[nodiscard]] double degrees(double radians) noexcept;

/// Writes into `dir` (created if needed): summary.json, details.json (planner statistics, why the
/// race ended, perception's counts), gates.csv (one row per gate instance, with what perception
/// knew of it when it was resolved); with `logs` also trajectory.csv (vehicle and
/// reference at the log rate), events.csv (every planner call), swaps.csv and gate_motion.csv (the
/// gates' centres at 10 Hz). Throws std::runtime_error when a file cannot be written.
void write_run(const RaceResult& result, const std::filesystem::path& dir, bool logs);

/// One row per run, the summary's keys as columns, the perception model's last (range "inf":
/// unlimited).
[[nodiscard]] std::string results_csv(std::span<const RaceResult> results);
/// Mean lap time of a run that completed every lap [s]; 0 otherwise.
[[nodiscard]] double mean_lap_time(const RaceResult& result);
/// Per run, its mean lap time over that of the `ideal` run on the same problem (speed limit,
/// seed, modifier kind, gate speed, noise, perception model, laps, heading) in `results`; 0 where
/// either is missing.
[[nodiscard]] std::vector<double> lap_time_vs_ideal(std::span<const RaceResult> results);
/// The paper's layout: one table per delay, a row per speed limit, a column per strategy; each cell
/// the mean success over seeds (minimum in brackets) and the mean top speed.
[[nodiscard]] std::string results_markdown(std::span<const RaceResult> results);

/// Runs the plotting script (plot_race.py: matplotlib) on an output folder: `kind` is "run" or
/// "sweep". Returns true when the plots were written; otherwise says why on `log` (no python3, no
/// matplotlib) and returns false. The script is find_plot_script(); the interpreter is
/// $DYNTRAJ_PYTHON, else /usr/bin/python3 when present (where Debian's matplotlib is), else python3
/// from PATH.
/// The race plot script: $DYNTRAJ_RACE_PLOT_SCRIPT if set, else plot_race.py next to the running
/// program (a build tree), else <program dir>/../share/dyntraj/plot_race.py (an install).
[[nodiscard]] std::filesystem::path find_plot_script();
bool make_plots(std::string_view kind, const std::filesystem::path& dir, std::ostream& log);

/// Writes `text` to `path` (std::runtime_error naming the path on failure).
void write_text(const std::filesystem::path& path, const std::string& text);

}  // namespace dyntraj::race
