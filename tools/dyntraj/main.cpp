/// `dyntraj` — JSON in, JSON out. Every failure is exit status 2 with exactly one line on stderr.

#include <exception>
#include <iostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "commands.hpp"

namespace {

using dyntraj::cli::run_race;
using dyntraj::cli::run_replay;
using dyntraj::cli::run_solve;

struct Subcommand {
  std::string_view name;
  std::string_view synopsis;
  int (*run)(std::span<const std::string_view> args, std::ostream& out);
};

// New subcommands plug in here.
constexpr Subcommand kSubcommands[] = {
    {"solve", "solve [FILE|-]    minimum-derivative trajectory through waypoints", run_solve},
    {"replay", "replay [FILE|-]   a dynamic trajectory on a simulated clock through timed events",
     run_replay},
    {"race", "race [options]    the moving-gate race simulation (--help for its options)",
     run_race},
};

constexpr int kExitBadInput = 2;

void print_usage(std::ostream& out) {
  out << "usage: dyntraj <command> [args]   (JSON in, JSON out; every key: docs/cli.md)\n";
  for (const Subcommand& c : kSubcommands) out << "  dyntraj " << c.synopsis << '\n';
}

/// The contract promises exactly one line: fold any line breaks a message may carry.
std::string one_line(std::string_view message) {
  std::string line(message);
  for (char& c : line)
    if (c == '\n' || c == '\r') c = ' ';
  return line.empty() ? "unknown error" : line;
}

int fail(std::string_view message) {
  std::cerr << "dyntraj: " << one_line(message) << std::endl;
  return kExitBadInput;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string_view> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  if (args.empty()) return fail("no command given; try 'dyntraj --help'");
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    print_usage(std::cout);
    return 0;
  }
  for (const Subcommand& command : kSubcommands) {
    if (args[0] != command.name) continue;
    try {
      const int status = command.run(std::span(args).subspan(1), std::cout);
      std::cout.flush();
      if (!std::cout) return fail("output: cannot write to standard output");
      return status;
    } catch (const std::exception& e) {
      return fail(e.what());
    } catch (...) {
      return fail("internal error: unknown exception");
    }
  }
  return fail("unknown command \"" + std::string(args[0]) + "\"; try 'dyntraj --help'");
}
