#pragma once
/// The subcommands of the `dyntraj` program. Each takes the arguments after its name, writes its
/// JSON answer to `out` and returns the exit status; bad input is thrown as dyntraj::InvalidInput
/// (or any std::exception), which main turns into exit status 2 and one line on stderr.

#include <cstdint>
#include <ostream>
#include <span>
#include <string_view>

namespace dyntraj::cli {

/// `dyntraj solve [FILE|-]`: minimum-derivative trajectory through waypoints (docs/cli.md).
int run_solve(std::span<const std::string_view> args, std::ostream& out);

/// `dyntraj replay [FILE|-]`: a DynamicTrajectory on a simulated clock through timed events.
int run_replay(std::span<const std::string_view> args, std::ostream& out);
/// The `replay` path on JSON text already in memory (for the fuzz target).
int replay_json_text(std::string_view json_text, std::ostream& out);

/// `dyntraj race [options]`: the moving-gate race simulation (sim/); writes
/// summary.json, CSV logs and plots to --out and prints the summary (or, with --sweep, an
/// overview).
int run_race(std::span<const std::string_view> args, std::ostream& out);

/// Size bounds of one `solve` run; anything beyond them is refused as InvalidInput naming the
/// field. The defaults are the program's; the fuzz target lowers them so one input stays cheap.
struct SolveBounds {
  std::int64_t max_samples = 10'000'000;  ///< samples in the answer, whichever rule makes them
};

/// The `solve` path on JSON text already in memory: what run_solve does once it has read FILE.
/// Writes the answer to `out` only after everything that can fail has run, so on a throw `out`
/// is untouched.
int solve_json_text(std::string_view json_text, std::ostream& out, const SolveBounds& bounds = {});

}  // namespace dyntraj::cli
