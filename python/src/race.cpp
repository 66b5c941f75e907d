/// The race simulator (sim/): one race, and the runs of a sweep, as plain dicts (picklable, so an
/// executor can ship them to other processes or machines).

#include "race.hpp"

#include <pybind11/stl.h>

#include <iterator>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "output.hpp"
#include "signature.hpp"
#include "sweep.hpp"
#if DYNTRAJ_PYTHON_SCENARIOS
#include "json_input.hpp"
#include "scenario_input.hpp"
#endif

namespace dyntraj::python {

namespace {

using race::RaceConfig;

/// The race keywords, named as the `dyntraj race` options; dyntraj.race, race_config and sweep
/// refuse any other with a TypeError.
const char* const kRaceOptions[] = {
    "speed",
    "acceleration",
    "delay",
    "strategy",
    "modifier",
    "seed",
    "laps",
    "minimize",
    "aggressiveness",
    "computation_time",
    "measured_computation",
    "gate_speed",
    "perception_rate",
    "threshold",
    "perception_noise",
    "map_error",
    "range",
    "field_of_view",
    "min_detection_distance",
    "dropout",
    "estimator",
    "hold_time",
    "heading",
    "state_noise_position",
    "state_noise_velocity",
};

/// The one place Python race keywords become a RaceConfig. An unknown key of a configuration dict
/// raises InvalidInput listing the accepted ones; check_config then checks the values.
/// The key "scenario" holds a scenario file's JSON text (the Python layer reads the file, so a
/// config dict needs no shared file system); it is applied first and every other key overrides it.
RaceConfig race_config(const py::dict& options) {
  RaceConfig c;
  c.log_rate = 0.0;  // the summary needs no log
  if (options.contains("scenario")) {
#if DYNTRAJ_PYTHON_SCENARIOS
    const std::string text = to_text(options["scenario"], "scenario");
    try {
      cli::apply_scenario(cli::parse_json_text(text), c);
    } catch (const InvalidInput& e) {
      throw InvalidInput(std::string("scenario: ") + e.what());
    }
#else
    throw InvalidInput(
        "scenario: this module was built without the dyntraj program's input library");
#endif
  }
  for (const auto& [key, value] : options) {
    const std::string name = py::str(key);
    if (name == "scenario")
      continue;
    else if (name == "speed")
      c.speed_limit = to_double(value, name);
    else if (name == "acceleration")
      c.acceleration_limit = to_double(value, name);
    else if (name == "delay")
      c.delay = to_double(value, name);
    else if (name == "strategy")
      race::set_strategy(c, to_text(value, name), name);
    else if (name == "modifier")
      c.modifier = race::parse_modifier(to_text(value, name), name);
    else if (name == "seed")
      c.seed = static_cast<std::uint64_t>(to_integer(value, name, 0, 1LL << 53));
    else if (name == "laps")
      c.laps = static_cast<int>(to_integer(value, name, 1, 100));
    else if (name == "minimize")
      c.minimize = to_minimize(value, name);
    else if (name == "aggressiveness")
      c.aggressiveness = to_double(value, name);
    else if (name == "computation_time")
      c.nominal_computation_time = to_double(value, name);
    else if (name == "measured_computation")
      c.measured_computation = to_bool(value, name);
    else if (name == "gate_speed")
      race::set_gate_speed(c, to_double(value, name));
    else if (name == "perception_rate")
      c.perception_rate = to_double(value, name);
    else if (name == "threshold")
      c.perception_threshold = to_double(value, name);
    else if (name == "perception_noise")
      c.perception_noise = to_double(value, name);
    else if (name == "map_error")
      c.perception.map_error = to_double(value, name);
    else if (name == "range")
      c.perception.range = to_optional_double(value, name);
    else if (name == "field_of_view")
      c.perception.field_of_view = to_double(value, name);
    else if (name == "min_detection_distance")
      c.perception.min_distance = to_double(value, name);
    else if (name == "dropout")
      c.perception.dropout = to_double(value, name);
    else if (name == "estimator")
      c.perception.estimator = race::parse_estimator(to_text(value, name), name);
    else if (name == "hold_time")
      c.hold_time = to_double(value, name);
    else if (name == "state_noise_position")
      c.state_noise_position = to_double(value, name);
    else if (name == "state_noise_velocity")
      c.state_noise_velocity = to_double(value, name);
    else if (name == "heading")
      c.heading = race::parse_heading(to_text(value, name), name);
    else {
      std::string accepted = "scenario";
      for (const char* option : kRaceOptions) accepted += std::string(", ") + option;
      throw InvalidInput("config: unknown key \"" + name + "\" (accepted: " + accepted + ")");
    }
  }
  race::check_config(c);
  return c;
}

/// Every key race_config reads, so a config survives the trip through a dict unchanged.
py::dict config_dict(const RaceConfig& c) {
  py::dict d;
  d["speed"] = c.speed_limit;
  d["acceleration"] = c.acceleration_limit;
  d["delay"] = c.delay;
  d["strategy"] = std::string(race::strategy_name(c));
  d["modifier"] = std::string(to_string(c.modifier));
  d["seed"] = c.seed;
  d["laps"] = c.laps;
  d["minimize"] = std::string(to_string(c.minimize));
  d["aggressiveness"] = c.aggressiveness;
  d["computation_time"] = c.nominal_computation_time;
  d["measured_computation"] = c.measured_computation;
  d["gate_speed"] = c.gate_speed;
  d["perception_rate"] = c.perception_rate;
  d["threshold"] = c.perception_threshold;
  d["perception_noise"] = c.perception_noise;
  d["map_error"] = c.perception.map_error;
  if (c.perception.range)
    d["range"] = *c.perception.range;
  else
    d["range"] = py::none();
  d["field_of_view"] = c.perception.field_of_view;
  d["min_detection_distance"] = c.perception.min_distance;
  d["dropout"] = c.perception.dropout;
  d["estimator"] = std::string(race::estimator_name(c.perception.estimator));
  d["hold_time"] = c.hold_time;
  d["state_noise_position"] = c.state_noise_position;
  d["state_noise_velocity"] = c.state_noise_velocity;
  d["heading"] = std::string(race::heading_name(c.heading));
  return d;
}

/// summary.json's keys in its order (sim/output.cpp, summary_json), at full precision, then the
/// modifier, the difficulty, laps and diagnostics.
py::dict row(const race::RaceResult& r) {
  const RaceConfig& c = r.config;
  py::dict d;
  d["speed_limit"] = c.speed_limit;
  d["delay"] = c.ideal ? 0.0 : c.delay;
  d["strategy"] = std::string(race::strategy_name(c));
  d["seed"] = c.seed;
  d["max_reference_speed"] = r.max_reference_speed;
  d["mean_reference_speed"] = r.mean_reference_speed;
  d["max_speed"] = r.max_speed;
  d["mean_speed"] = r.mean_speed;
  d["time_elapsed"] = r.time_elapsed;
  d["gates_passed"] = r.gates_passed;
  d["gates_total"] = r.gates_total;
  d["success"] = r.success;
  d["scenario"] = r.track.name;
  d["lap_times"] = r.lap_times;
  d["worst_gate_offset"] = r.worst_gate_offset;
  d["crashed"] = r.crashed;
  d["heading"] = std::string(race::heading_name(c.heading));
  d["minimize"] = std::string(to_string(c.minimize));
  d["aggressiveness"] = c.aggressiveness;
  d["worst_camera_angle_deg"] = race::degrees(r.worst_camera_angle);
  d["mean_camera_angle_deg"] = race::degrees(r.mean_camera_angle);
  d["modifier"] = std::string(to_string(c.modifier));
  d["gate_speed"] = c.gate_speed;
  d["perception_noise"] = c.perception_noise;
  d["laps"] = c.laps;
  d["end_reason"] = r.end_reason;
  d["max_tracking_error"] = r.max_tracking_error;
  d["max_waypoint_miss"] = r.max_waypoint_miss;
  d["mean_waypoint_miss"] = r.mean_waypoint_miss;
  d["speed_overshoot"] = r.speed_overshoot;
  d["acceleration_overshoot"] = r.acceleration_overshoot;
  d["modify_calls"] = r.modify_calls;
  d["regenerations"] = r.stats.regenerations;
  d["swaps"] = r.stats.swaps;
  d["modifiers_added"] = r.stats.modifiers_added;
  d["rejected"] = r.stats.rejected;
  d["observations"] = r.observations;
  d["observations_dropped"] = r.observations_dropped;
  return d;
}

py::dict as_dict(py::handle value, const std::string& field) {
  if (!py::isinstance<py::dict>(value))
    wrong_type(field,
               "expected a configuration dict (dyntraj.race_config), got " + describe(value));
  return py::reinterpret_borrow<py::dict>(value);
}

py::dict run_race(const Arguments& a) {
  const RaceConfig c = race_config(as_dict(a["config"], "config"));
  race::RaceResult result;
  {
    py::gil_scoped_release release;
    result = race::run_race(c);
  }
  return row(result);
}

/// The values of one grid list, each checked as a race checks it: InvalidInput naming the list
/// and the item ("gate_speeds[1]: gate_speed must be in [0, 10] m/s"). None: empty.
template <class Set>
std::vector<double> grid_values(py::handle value, const std::string& field, const RaceConfig& base,
                                Set set) {
  if (value.is_none()) return {};
  std::vector<double> values = to_doubles(value, field);
  for (std::size_t i = 0; i < values.size(); ++i) {
    RaceConfig probe = base;
    set(probe, values[i]);
    try {
      race::check_config(probe);
    } catch (const InvalidInput& e) {
      throw InvalidInput(field + "[" + std::to_string(i) + "]: " + e.what());
    }
  }
  return values;
}

py::list sweep_configs(const Arguments& a) {
  const py::dict base = as_dict(a["base"], "base");
  race::SweepConfig sweep;
  sweep.base = race_config(base);
  const RaceConfig& b = sweep.base;
  sweep.speed_limits =
      grid_values(a["speeds"], "speeds", b, [](RaceConfig& c, double v) { c.speed_limit = v; });
  sweep.delays =
      grid_values(a["delays"], "delays", b, [](RaceConfig& c, double v) { c.delay = v; });
  sweep.gate_speeds = grid_values(a["gate_speeds"], "gate_speeds", b, &race::set_gate_speed);
  sweep.perception_noises = grid_values(a["noises"], "noises", b,
                                        [](RaceConfig& c, double v) { c.perception_noise = v; });
  sweep.strategies = to_strings(a["strategies"], "strategies");
  for (std::size_t i = 0; i < sweep.strategies.size(); ++i) {
    RaceConfig probe;
    race::set_strategy(probe, sweep.strategies[i], "strategies[" + std::to_string(i) + "]");
  }
  sweep.modifiers.clear();
  const std::vector<std::string> kinds = to_strings(a["modifiers"], "modifiers");
  for (std::size_t i = 0; i < kinds.size(); ++i)
    sweep.modifiers.push_back(
        race::parse_modifier(kinds[i], "modifiers[" + std::to_string(i) + "]"));
  if (!a["headings"].is_none()) {
    const std::vector<std::string> names = to_strings(a["headings"], "headings");
    for (std::size_t i = 0; i < names.size(); ++i)
      sweep.headings.push_back(
          race::parse_heading(names[i], "headings[" + std::to_string(i) + "]"));
  }
  sweep.seeds = static_cast<int>(to_integer(a["seeds"], "seeds", 1, 100000));
  sweep.first_seed =
      static_cast<std::uint64_t>(to_integer(a["first_seed"], "first_seed", 0, 1LL << 53));
  py::list out;
  for (const RaceConfig& c : race::sweep_runs(sweep)) {
    race::check_config(c);  // every point of the grid, before anything runs
    if (!base.contains("scenario")) {
      out.append(config_dict(c));
      continue;
    }
    // A scenario's track is not a dict: ship the caller's keys and the grid's instead (a gate
    // speed only when the grid sets one, so the scenario's own gate speeds stay otherwise).
    py::dict d = py::dict(base);
    d["speed"] = c.speed_limit;
    d["delay"] = c.delay;
    d["strategy"] = std::string(race::strategy_name(c));
    d["modifier"] = std::string(to_string(c.modifier));
    d["seed"] = c.seed;
    d["heading"] = std::string(race::heading_name(c.heading));
    d["perception_noise"] = c.perception_noise;
    if (!sweep.gate_speeds.empty()) d["gate_speed"] = c.gate_speed;
    out.append(d);
  }
  return out;
}

py::list run_races(const Arguments& a) {
  const py::handle configs = a["configs"];
  if (!py::isinstance<py::list>(configs) && !py::isinstance<py::tuple>(configs))
    wrong_type("configs", "expected a list of configuration dicts, got " + describe(configs));
  std::vector<RaceConfig> runs;
  const auto list = py::reinterpret_borrow<py::sequence>(configs);
  for (std::size_t i = 0; i < list.size(); ++i)
    runs.push_back(race_config(as_dict(list[i], "configs[" + std::to_string(i) + "]")));
  const auto n = static_cast<unsigned>(to_integer(a["threads"], "threads", 0, 256));
  std::vector<race::RaceResult> results;
  {
    py::gil_scoped_release release;
    results = race::run_all(runs, n, nullptr, false);
  }
  py::list out;
  for (const race::RaceResult& r : results) out.append(row(r));
  return out;
}

}  // namespace

void bind_race(py::module_& m) {
  std::vector<std::string> keywords{"scenario"};
  keywords.insert(keywords.end(), std::begin(kRaceOptions), std::end(kRaceOptions));
  def_function(m, Signature("", "_race_config", "dict[str, Any]").options("options", keywords),
               "The complete, checked race configuration for the keywords (dyntraj.race's).",
               [](const Arguments& a) {
                 const py::dict& kwargs = a.options();
                 const RaceConfig c = race_config(kwargs);  // checks every key
                 return kwargs.contains("scenario") ? py::dict(kwargs) : config_dict(c);
               });
  def_function(m, Signature("", "_race_options", "list[str]"),
               "The keywords of dyntraj.race besides scenario.", [](const Arguments&) {
                 return std::vector<std::string>(std::begin(kRaceOptions), std::end(kRaceOptions));
               });
  def_function(m, Signature("", "_run_race", "dict[str, Any]").arg("config", "dict[str, Any]"),
               "One race for a configuration dict; returns its summary row.", &run_race);
  def_function(m,
               Signature("", "_sweep_configs", "list[dict[str, Any]]")
                   .arg("base", "dict[str, Any]")
                   .arg("speeds", "Sequence[float]")
                   .arg("delays", "Sequence[float]")
                   .arg("strategies", "Sequence[str]")
                   .arg("modifiers", "Sequence[str]")
                   .arg("headings", "Optional[Sequence[str]]")
                   .arg("gate_speeds", "Optional[Sequence[float]]")
                   .arg("noises", "Optional[Sequence[float]]")
                   .arg("seeds", "int")
                   .arg("first_seed", "int"),
               "The configurations of a sweep, in the order of `dyntraj race --sweep`.",
               &sweep_configs);
  def_function(m,
               Signature("", "_run_races", "list[dict[str, Any]]")
                   .arg("configs", "Sequence[dict[str, Any]]")
                   .arg("threads", "int", py::int_(0)),
               "Runs configuration dicts on C++ threads (GIL released); rows in the same order.",
               &run_races);
}

}  // namespace dyntraj::python
