#pragma once
/// The subcommands of the `dyntraj` program. Each takes the arguments after its name, writes its
/// JSON answer to `out` and returns the exit status; bad input is thrown as dyntraj::InvalidInput
/// (or any std::exception), which main turns into exit status 2 and one line on stderr.

#include <ostream>
#include <span>
#include <string_view>

namespace dyntraj::cli {

/// `dyntraj solve [FILE|-]`: minimum-derivative trajectory through waypoints (DESIGN.md).
int run_solve(std::span<const std::string_view> args, std::ostream& out);

/// `dyntraj replay [FILE|-]`: a DynamicTrajectory on a simulated clock through timed events.
int run_replay(std::span<const std::string_view> args, std::ostream& out);
/// The `replay` path on JSON text already in memory (for the fuzz target).
int replay_json_text(std::string_view json_text, std::ostream& out);

}  // namespace dyntraj::cli
