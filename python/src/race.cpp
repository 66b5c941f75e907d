/// The race simulator (sim/): one race, and the runs of a sweep, as plain dicts (picklable, so an
/// executor can ship them to other processes or machines).

#include "race.hpp"

#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "sweep.hpp"
#if DYNTRAJ_PYTHON_SCENARIOS
#include "json_input.hpp"
#include "scenario_input.hpp"
#endif

namespace dyntraj::python {

namespace {

using race::RaceConfig;

/// The one place Python race keywords (named as the `dyntraj race` options) become a RaceConfig.
/// Unknown keys raise InvalidInput naming them; check_config then checks the values.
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
    else if (name == "hold_time")
      c.hold_time = to_double(value, name);
    else if (name == "state_noise_position")
      c.state_noise_position = to_double(value, name);
    else if (name == "state_noise_velocity")
      c.state_noise_velocity = to_double(value, name);
    else
      throw InvalidInput("race: unknown option \"" + name + "\" (docs/python.md)");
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
  d["hold_time"] = c.hold_time;
  d["state_noise_position"] = c.state_noise_position;
  d["state_noise_velocity"] = c.state_noise_velocity;
  return d;
}

/// summary.json's keys in its order, then the modifier, laps and diagnostics.
py::dict row(const race::RaceResult& r) {
  py::dict d;
  d["speed_limit"] = r.config.speed_limit;
  d["delay"] = r.config.delay;
  d["strategy"] = std::string(race::strategy_name(r.config));
  d["seed"] = r.config.seed;
  d["max_reference_speed"] = r.max_reference_speed;
  d["mean_reference_speed"] = r.mean_reference_speed;
  d["max_speed"] = r.max_speed;
  d["mean_speed"] = r.mean_speed;
  d["time_elapsed"] = r.time_elapsed;
  d["gates_passed"] = r.gates_passed;
  d["gates_total"] = r.gates_total;
  d["success"] = r.success;
  d["modifier"] = std::string(to_string(r.config.modifier));
  d["scenario"] = r.track.name;
  d["lap_times"] = r.lap_times;
  d["worst_gate_offset"] = r.worst_gate_offset;
  d["laps"] = r.config.laps;
  d["crashed"] = r.crashed;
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
  return d;
}

py::dict run_race(const py::dict& options) {
  const RaceConfig c = race_config(options);
  race::RaceResult result;
  {
    py::gil_scoped_release release;
    result = race::run_race(c);
  }
  return row(result);
}

std::vector<std::string> to_strings(py::handle value, std::string_view field) {
  if (!py::isinstance<py::sequence>(value) || py::isinstance<py::str>(value))
    throw InvalidInput(std::string(field) + ": expected a list of strings, got " + describe(value));
  std::vector<std::string> out;
  const auto list = py::reinterpret_borrow<py::sequence>(value);
  for (std::size_t i = 0; i < list.size(); ++i)
    out.push_back(to_text(list[i], std::string(field) + "[" + std::to_string(i) + "]"));
  return out;
}

py::list sweep_configs(const py::dict& base, py::handle speeds, py::handle delays,
                       py::handle strategies, py::handle modifiers, py::handle seeds,
                       py::handle first_seed) {
  race::SweepConfig sweep;
  sweep.base = race_config(base);
  sweep.speed_limits = to_doubles(speeds, "speeds");
  sweep.delays = to_doubles(delays, "delays");
  sweep.strategies = to_strings(strategies, "strategies");
  sweep.modifiers.clear();
  const std::vector<std::string> kinds = to_strings(modifiers, "modifiers");
  for (std::size_t i = 0; i < kinds.size(); ++i)
    sweep.modifiers.push_back(
        race::parse_modifier(kinds[i], "modifiers[" + std::to_string(i) + "]"));
  sweep.seeds = static_cast<int>(to_integer(seeds, "seeds", 1, 100000));
  sweep.first_seed = static_cast<std::uint64_t>(to_integer(first_seed, "first_seed", 0, 1LL << 53));
  py::list out;
  for (const RaceConfig& c : race::sweep_runs(sweep)) {
    race::check_config(c);  // every speed and delay of the grid, before anything runs
    if (!base.contains("scenario")) {
      out.append(config_dict(c));
      continue;
    }
    // A scenario's track is not a dict: ship the caller's keys and the grid's instead.
    py::dict d = py::dict(base);
    d["speed"] = c.speed_limit;
    d["delay"] = c.delay;
    d["strategy"] = std::string(race::strategy_name(c));
    d["modifier"] = std::string(to_string(c.modifier));
    d["seed"] = c.seed;
    out.append(d);
  }
  return out;
}

py::list run_races(py::handle configs, py::handle threads) {
  if (!py::isinstance<py::sequence>(configs))
    throw InvalidInput("configs: expected a list of dicts, got " + describe(configs));
  std::vector<RaceConfig> runs;
  const auto list = py::reinterpret_borrow<py::sequence>(configs);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const py::object item = list[i];
    if (!py::isinstance<py::dict>(item))
      throw InvalidInput("configs[" + std::to_string(i) + "]: expected a dict");
    runs.push_back(race_config(item.cast<py::dict>()));
  }
  const auto n = static_cast<unsigned>(to_integer(threads, "threads", 0, 256));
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
  m.def(
      "_race_config",
      [](const py::kwargs& kwargs) {
        const RaceConfig c = race_config(kwargs);  // checks every key
        return kwargs.contains("scenario") ? py::dict(kwargs) : config_dict(c);
      },
      "The complete, checked race configuration for the keywords (dyntraj.race's).");
  m.def("_run_race", &run_race, py::arg("config"),
        "One race for a configuration dict; returns its summary row.");
  m.def("_sweep_configs", &sweep_configs, py::arg("base"), py::arg("speeds"), py::arg("delays"),
        py::arg("strategies"), py::arg("modifiers"), py::arg("seeds"), py::arg("first_seed"),
        "The configurations of a sweep, in the order of `dyntraj race --sweep`.");
  m.def("_run_races", &run_races, py::arg("configs"), py::arg("threads") = 0,
        "Runs configuration dicts on C++ threads (GIL released); rows in the same order.");
}

}  // namespace dyntraj::python
