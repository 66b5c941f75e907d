/// `dyntraj race [options]`: the moving-gate race simulation (the simulator in sim/).

#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <ostream>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "commands.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "json_input.hpp"
#include "output.hpp"
#include "race.hpp"
#include "scenario_input.hpp"
#include "sweep.hpp"

namespace dyntraj::cli {
namespace {

using race::RaceConfig;

constexpr std::string_view kUsage =
    "dyntraj race [--scenario FILE] [--speed V] [--acceleration A] [--delay D] "
    "[--computation-time S] [--measured-computation] [--strategy full|regen-only|lgm-only|ideal] "
    "[--modifier gaussian|bump] [--seed N] [--laps N] [--gate-speed V] [--threshold M] "
    "[--perception-noise M] [--map-error M] [--range M] [--field-of-view DEG] "
    "[--min-detection-distance M] [--dropout P] [--estimator latest|mean|kalman] "
    "[--hold-time S] [--heading constant|velocity|next-gate] "
    "[--minimize snap|jerk|acceleration] [--aggressiveness A] [--out DIR] "
    "[--no-plots] [--sweep] [--seeds N] [--speeds V,V] [--delays D,D] [--strategies NAME,NAME] "
    "[--modifiers gaussian,bump] [--gate-speeds V,V] [--noises M,M] [--map-errors M,M] "
    "[--fields-of-view DEG,DEG] "
    "[--headings constant,velocity,next-gate] [--threads N]";

double parse_double(std::string_view option, std::string_view text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
    throw InvalidInput(std::string(option) + ": expected a number, got \"" + std::string(text) +
                       "\"");
  return value;
}

/// A number within [low, high]; the message names the option and the range (docs/cli.md).
double parse_number_in(std::string_view option, std::string_view text, double low, double high) {
  const double value = parse_double(option, text);
  if (!(value >= low && value <= high))
    throw InvalidInput(std::string(option) + ": must be within [" + format_bound(low) + ", " +
                       format_bound(high) + "], got " + std::string(text));
  return value;
}

long long parse_integer(std::string_view option, std::string_view text, long long low,
                        long long high) {
  long long value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || value < low || value > high)
    throw InvalidInput(std::string(option) + ": expected an integer in [" + std::to_string(low) +
                       ", " + std::to_string(high) + "], got \"" + std::string(text) + "\"");
  return value;
}

/// A comma-separated list of numbers, each within [low, high].
std::vector<double> parse_list(std::string_view option, std::string_view text, double low,
                               double high) {
  std::vector<double> values;
  for (;;) {
    const auto comma = text.find(',');
    values.push_back(parse_number_in(option, text.substr(0, comma), low, high));
    if (comma == std::string_view::npos) return values;
    text = text.substr(comma + 1);
  }
}

/// [°] A camera's full cone angle, in (0, 360].
double parse_field_of_view(std::string_view option, std::string_view text) {
  const double value = parse_number_in(option, text, 0.0, 360.0);
  if (!(value > 0.0))
    throw InvalidInput(std::string(option) + ": must be above 0, got " + std::string(text));
  return value;
}

/// A comma-separated list of names, each passed through `parse_one`.
template <typename Parse>
void for_each_name(std::string_view text, Parse parse_one) {
  for (;;) {
    const auto comma = text.find(',');
    parse_one(text.substr(0, comma));
    if (comma == std::string_view::npos) return;
    text = text.substr(comma + 1);
  }
}

struct Options {
  RaceConfig config;
  std::filesystem::path out = "race_output";
  bool sweep = false;
  int seeds = 5;
  bool plots = true;
  unsigned threads = 0;
  std::vector<ModifierKind> modifiers;        ///< sweep: empty = config.modifier only
  std::vector<double> speeds;                 ///< sweep: speed limits; empty = 5, 10, 15, 20 m/s
  std::vector<double> gate_speeds;            ///< sweep: empty = config.gate_speed only
  std::vector<double> noises;                 ///< sweep: empty = config.perception_noise only
  std::vector<double> map_errors;             ///< sweep: empty = perception.map_error only
  std::vector<double> fields_of_view;         ///< sweep: empty = perception.field_of_view only
  std::vector<double> delays;                 ///< sweep: empty = 0, 0.5, 1 s
  std::vector<std::string> strategies;        ///< sweep: empty = all four
  std::vector<race::HeadingPolicy> headings;  ///< sweep: empty = config.heading only
  bool help = false;                          ///< print the usage and exit 0
};

/// The value of --scenario (or --scenario=FILE), if given: loaded before every other option, so
/// each of them overrides what the file says.
std::optional<std::string_view> scenario_argument(std::span<const std::string_view> args) {
  std::optional<std::string_view> file;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--scenario") {
      if (i + 1 >= args.size()) throw InvalidInput("--scenario: missing value");
      file = args[++i];
    } else if (args[i].starts_with("--scenario=")) {
      file = args[i].substr(std::string_view("--scenario=").size());
    }
  }
  return file;
}

Options parse(std::span<const std::string_view> args) {
  Options o;
  if (const auto file = scenario_argument(args)) load_scenario(*file, o.config);
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view name = args[i];
    std::string_view value;
    bool has_value = false;
    if (const auto eq = name.find('='); name.starts_with("--") && eq != std::string_view::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    const auto flag = [&] {
      if (has_value) throw InvalidInput(std::string(name) + ": takes no value");
    };
    const auto next = [&]() -> std::string_view {
      if (has_value) return value;
      if (i + 1 >= args.size()) throw InvalidInput(std::string(name) + ": missing value");
      return args[++i];
    };
    if (name == "--scenario")
      static_cast<void>(next());  // loaded first (scenario_argument)
    else if (name == "--speed")
      o.config.speed_limit = parse_number_in(name, next(), 0.1, 100.0);
    else if (name == "--delay")
      o.config.delay = parse_number_in(name, next(), 0.0, 100.0);
    else if (name == "--strategy")
      race::set_strategy(o.config, next(), name);
    else if (name == "--modifier")
      o.config.modifier = race::parse_modifier(next(), name);
    else if (name == "--modifiers") {
      o.modifiers.clear();
      for_each_name(next(), [&](std::string_view k) {
        o.modifiers.push_back(race::parse_modifier(k, name));
      });
    } else if (name == "--heading")
      o.config.heading = race::parse_heading(next(), name);
    else if (name == "--headings") {
      o.headings.clear();
      for_each_name(
          next(), [&](std::string_view k) { o.headings.push_back(race::parse_heading(k, name)); });
    } else if (name == "--strategies") {
      o.strategies.clear();
      for_each_name(next(), [&](std::string_view k) {
        RaceConfig probe;
        race::set_strategy(probe, k, name);
        o.strategies.emplace_back(k);
      });
    } else if (name == "--delays")
      o.delays = parse_list(name, next(), 0.0, 100.0);
    else if (name == "--seed")
      o.config.seed = static_cast<std::uint64_t>(parse_integer(name, next(), 0, 1LL << 53));
    else if (name == "--laps")
      o.config.laps = static_cast<int>(parse_integer(name, next(), 1, 100));
    else if (name == "--out") {
      const std::string_view dir = next();
      if (dir.empty()) throw InvalidInput("--out: empty folder name");
      o.out = std::filesystem::path(std::string(dir));
    } else if (name == "--sweep") {
      flag();
      o.sweep = true;
    } else if (name == "--seeds")
      o.seeds = static_cast<int>(parse_integer(name, next(), 1, 1000));
    else if (name == "--no-plots") {
      flag();
      o.plots = false;
    } else if (name == "--measured-computation") {
      flag();
      o.config.measured_computation = true;
    } else if (name == "--acceleration")
      o.config.acceleration_limit = parse_number_in(name, next(), 0.1, 200.0);
    else if (name == "--threshold")
      o.config.perception_threshold = parse_number_in(name, next(), 0.0, 10.0);
    else if (name == "--hold-time")
      o.config.hold_time = parse_number_in(name, next(), 0.0, 10.0);
    else if (name == "--minimize") {
      const std::string_view m = next();
      const auto parsed = minimize_from_string(m);
      if (!parsed)
        throw InvalidInput("--minimize: expected snap, jerk or acceleration, got '" +
                           std::string(m) + "'");
      o.config.minimize = *parsed;
    } else if (name == "--aggressiveness")
      o.config.aggressiveness = parse_number_in(name, next(), 0.0, 1.0);
    else if (name == "--speeds")
      o.speeds = parse_list(name, next(), 0.1, 100.0);
    else if (name == "--gate-speeds")
      o.gate_speeds = parse_list(name, next(), 0.0, 10.0);
    else if (name == "--noises")
      o.noises = parse_list(name, next(), 0.0, 10.0);
    else if (name == "--gate-speed")
      race::set_gate_speed(o.config, parse_number_in(name, next(), 0.0, 10.0));
    else if (name == "--perception-noise")
      o.config.perception_noise = parse_number_in(name, next(), 0.0, 10.0);
    else if (name == "--map-error")
      o.config.perception.map_error = parse_number_in(name, next(), 0.0, 10.0);
    else if (name == "--map-errors")
      o.map_errors = parse_list(name, next(), 0.0, 10.0);
    else if (name == "--range")
      o.config.perception.range = parse_number_in(name, next(), 1e-3, 1e4);
    else if (name == "--field-of-view")
      o.config.perception.field_of_view = parse_field_of_view(name, next());
    else if (name == "--fields-of-view") {
      o.fields_of_view.clear();
      for_each_name(next(), [&](std::string_view v) {
        o.fields_of_view.push_back(parse_field_of_view(name, v));
      });
    } else if (name == "--min-detection-distance")
      o.config.perception.min_distance = parse_number_in(name, next(), 0.0, 1e4);
    else if (name == "--dropout") {
      const std::string_view text = next();
      o.config.perception.dropout = parse_number_in(name, text, 0.0, 1.0);
      if (!(o.config.perception.dropout < 1.0))
        throw InvalidInput("--dropout: must be below 1, got " + std::string(text));
    } else if (name == "--estimator")
      o.config.perception.estimator = race::parse_estimator(next(), name);
    else if (name == "--computation-time")
      o.config.nominal_computation_time = parse_number_in(name, next(), 1e-6, 100.0);
    else if (name == "--threads")
      o.threads = static_cast<unsigned>(parse_integer(name, next(), 0, 256));
    else if (name == "--help" || name == "-h")
      o.help = true;
    else
      throw InvalidInput("unknown option \"" + std::string(name) +
                         "\"; usage: " + std::string(kUsage));
  }
  if (o.help) return o;
  race::check_config(o.config);  // names the field before anything runs
  return o;
}

/// One line: the limits a race planned with, e.g. "v <= 10 m/s, a <= 20 m/s², thrust 1.47–25.9
/// m/s², body rate <= 9 rad/s, arena z >= 0.3 m".
std::string describe_limits(const DynamicLimits& l) {
  const auto number = [](double x) { return format_bound(x); };
  std::string text =
      "v <= " + number(l.velocity) + " m/s, a <= " + number(l.acceleration) + " m/s²";
  if (l.thrust_min || l.thrust_max)
    text += ", thrust " + number(l.thrust_min.value_or(0.0)) + "–" +
            (l.thrust_max ? number(*l.thrust_max) : std::string("∞")) + " m/s²";
  if (l.body_rate) text += ", body rate <= " + number(*l.body_rate) + " rad/s";
  std::string arena;
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (l.position_min[k])
      arena += std::string(arena.empty() ? "" : ", ") + kAxis[k] +
               " >= " + number(*l.position_min[k]) + " m";
    if (l.position_max[k])
      arena += std::string(arena.empty() ? "" : ", ") + kAxis[k] +
               " <= " + number(*l.position_max[k]) + " m";
  }
  return text + ", arena " + (arena.empty() ? std::string("unbounded") : arena);
}

int run_single(const Options& o, std::ostream& out) {
  const race::RaceResult result = race::run_race(o.config);
  race::write_run(result, o.out, /*logs=*/true);
  std::cerr << "race: planned with " << describe_limits(result.limits)
            << " (details.json: planner_limits)\n";
  if (o.plots) race::make_plots("run", o.out, std::cerr);
  out << race::summary_json(result) << '\n';
  return 0;
}

int run_sweep(const Options& o, std::ostream& out) {
  race::SweepConfig sweep;
  sweep.base = o.config;
  sweep.base.log_rate = 0.0;
  sweep.seeds = o.seeds;
  sweep.first_seed = o.config.seed;
  if (!o.speeds.empty()) sweep.speed_limits = o.speeds;
  sweep.gate_speeds = o.gate_speeds;
  sweep.perception_noises = o.noises;
  sweep.map_errors = o.map_errors;
  sweep.fields_of_view = o.fields_of_view;
  sweep.headings = o.headings;
  if (!o.delays.empty()) sweep.delays = o.delays;
  if (!o.strategies.empty()) sweep.strategies = o.strategies;
  sweep.modifiers =
      o.modifiers.empty() ? std::vector<ModifierKind>{o.config.modifier} : o.modifiers;
  const std::vector<RaceConfig> runs = race::sweep_runs(sweep);
  const std::vector<race::RaceResult> results =
      race::run_all(runs, o.threads, &std::cerr, isatty(STDERR_FILENO) != 0);
  std::filesystem::create_directories(o.out / "runs");
  for (const race::RaceResult& r : results)
    race::write_run(r, o.out / "runs" / race::run_name(r.config), false);
  race::write_text(o.out / "results.csv", race::results_csv(results));
  race::write_text(o.out / "results.md", race::results_markdown(results));
  if (o.plots) race::make_plots("sweep", o.out, std::cerr);
  double success = 0.0;
  for (const race::RaceResult& r : results) success += r.success;
  out << "{\"runs\": " << results.size() << ", \"mean_success\": "
      << race::format_number(results.empty() ? 0.0 : success / static_cast<double>(results.size()))
      << ", \"results_md\": " << Json((o.out / "results.md").string()).dump()
      << ", \"results_csv\": " << Json((o.out / "results.csv").string()).dump() << "}\n";
  return 0;
}

}  // namespace

int run_race(std::span<const std::string_view> args, std::ostream& out) {
  const Options o = parse(args);
  if (o.help) {
    out << "usage: " << kUsage
        << "\n  flies the moving-gate race (or, with --sweep, strategies x speed limits x delays x "
           "seeds) and writes summary.json, CSV logs and PNG plots to --out; every option: "
           "docs/cli.md\n";
    return 0;
  }
  return o.sweep ? run_sweep(o, out) : run_single(o, out);
}

}  // namespace dyntraj::cli
