#include "output.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace dyntraj::race {

double degrees(double radians) noexcept { return radians * 180.0 / std::numbers::pi; }

std::string format_number(double x) {
  if (!std::isfinite(x)) return "null";
  // Micro-units where that rounding is exact enough to matter; above 1e15 x is kept as it is (x·1e6
  // would overflow to inf for x near the largest double).
  double rounded = std::abs(x) < 1e15 ? std::round(x * 1e6) / 1e6 : x;
  if (rounded == 0.0) rounded = 0.0;  // no "-0"
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, rounded);
  return ec == std::errc() ? std::string(buffer, end) : std::string("null");
}

namespace {

std::string json_string(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string vector_csv(const Eigen::Vector3d& v) {
  return format_number(v.x()) + "," + format_number(v.y()) + "," + format_number(v.z());
}

std::string_view crossing_name(Crossing c) {
  switch (c) {
    case Crossing::pass:
      return "pass";
    case Crossing::miss:
      return "miss";
    case Crossing::none:
      return "not reached";
  }
  return "not reached";
}

std::string optional_number(const std::optional<double>& x) {
  return x ? format_number(*x) : std::string("null");
}

std::string bounds_json(const std::array<std::optional<double>, 3>& side) {
  return "[" + optional_number(side[0]) + ", " + optional_number(side[1]) + ", " +
         optional_number(side[2]) + "]";
}

}  // namespace

std::string limits_json(const DynamicLimits& l) {
  return "{\"velocity\": " + format_number(l.velocity) +
         ", \"acceleration\": " + format_number(l.acceleration) +
         ", \"thrust_min\": " + optional_number(l.thrust_min) +
         ", \"thrust_max\": " + optional_number(l.thrust_max) +
         ", \"body_rate\": " + optional_number(l.body_rate) +
         ", \"gravity\": " + format_number(l.gravity) +
         ", \"arena\": {\"min\": " + bounds_json(l.position_min) +
         ", \"max\": " + bounds_json(l.position_max) + "}}";
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream file(path, std::ios::binary);
  file << text;
  file.close();
  if (!file) throw std::runtime_error("output: cannot write " + path.string());
}

std::string summary_json(const RaceResult& r) {
  const RaceConfig& c = r.config;
  std::ostringstream out;
  out << "{\"speed_limit\": " << format_number(c.speed_limit)
      << ", \"delay\": " << format_number(c.ideal ? 0.0 : c.delay)
      << ", \"strategy\": " << json_string(strategy_name(c)) << ", \"seed\": " << c.seed
      << ", \"max_reference_speed\": " << format_number(r.max_reference_speed)
      << ", \"mean_reference_speed\": " << format_number(r.mean_reference_speed)
      << ", \"max_speed\": " << format_number(r.max_speed)
      << ", \"mean_speed\": " << format_number(r.mean_speed)
      << ", \"time_elapsed\": " << format_number(r.time_elapsed)
      << ", \"gates_passed\": " << r.gates_passed << ", \"gates_total\": " << r.gates_total
      << ", \"success\": " << format_number(r.success)
      << ", \"scenario\": " << json_string(r.track.name) << ", \"lap_times\": [";
  for (std::size_t i = 0; i < r.lap_times.size(); ++i)
    out << (i == 0 ? "" : ", ") << format_number(r.lap_times[i]);
  out << "], \"worst_gate_offset\": " << format_number(r.worst_gate_offset)
      << ", \"crashed\": " << (r.crashed ? "true" : "false")
      << ", \"heading\": " << json_string(heading_name(c.heading))
      << ", \"minimize\": " << json_string(to_string(c.minimize))
      << ", \"aggressiveness\": " << format_number(c.aggressiveness)
      << ", \"worst_camera_angle_deg\": " << format_number(degrees(r.worst_camera_angle))
      << ", \"mean_camera_angle_deg\": " << format_number(degrees(r.mean_camera_angle)) << "}";
  return out.str();
}

double mean_lap_time(const RaceResult& r) {
  if (r.lap_times.empty() || static_cast<int>(r.lap_times.size()) < r.config.laps) return 0.0;
  double sum = 0.0;
  for (double lap : r.lap_times) sum += lap;
  return sum / static_cast<double>(r.lap_times.size());
}

std::vector<double> lap_time_vs_ideal(std::span<const RaceResult> results) {
  const auto same_problem = [](const RaceConfig& a, const RaceConfig& b) {
    return a.speed_limit == b.speed_limit && a.seed == b.seed && a.modifier == b.modifier &&
           a.gate_speed == b.gate_speed && a.perception_noise == b.perception_noise &&
           a.perception == b.perception && a.laps == b.laps && a.heading == b.heading &&
           a.constant_yaw == b.constant_yaw;
  };
  std::vector<double> ratios(results.size(), 0.0);
  for (std::size_t i = 0; i < results.size(); ++i) {
    const double own = mean_lap_time(results[i]);
    if (own <= 0.0) continue;
    for (const RaceResult& ideal : results) {
      if (!ideal.config.ideal || !same_problem(ideal.config, results[i].config)) continue;
      const double reference = mean_lap_time(ideal);
      if (reference > 0.0) ratios[i] = own / reference;
      break;
    }
  }
  return ratios;
}

void write_run(const RaceResult& r, const std::filesystem::path& dir, bool logs) {
  std::filesystem::create_directories(dir);
  write_text(dir / "summary.json", summary_json(r) + "\n");

  const RaceConfig& c = r.config;
  const PerceptionModel& p = c.perception;
  double worst_estimate = 0.0, estimate_sum = 0.0;
  for (const GateOutcome& g : r.gates) {
    worst_estimate = std::max(worst_estimate, g.estimate_error);
    estimate_sum += g.estimate_error;
  }
  const double mean_estimate =
      r.gates.empty() ? 0.0 : estimate_sum / static_cast<double>(r.gates.size());
  std::ostringstream d;
  d << "{\n  \"summary\": " << summary_json(r)
    << ",\n  \"end_reason\": " << json_string(r.end_reason)
    << ",\n  \"crashed\": " << (r.crashed ? "true" : "false")
    << ",\n  \"max_tracking_error\": " << format_number(r.max_tracking_error)
    << ",\n  \"initial_duration\": " << format_number(r.initial_duration)
    << ",\n  \"camera\": {\"worst_angle_deg\": " << format_number(degrees(r.worst_camera_angle))
    << ", \"worst_time\": " << format_number(r.worst_camera_angle_time)
    << ", \"mean_angle_deg\": " << format_number(degrees(r.mean_camera_angle))
    << ", \"samples\": " << r.camera_samples
    << ", \"min_distance\": " << format_number(c.camera_min_distance) << "}"
    << ",\n  \"acceleration_limit\": " << format_number(r.limits.acceleration)
    << ",\n  \"planner_limits\": " << limits_json(r.limits)
    << ",\n  \"min_altitude\": " << format_number(r.min_altitude)
    << ",\n  \"min_reference_altitude\": " << format_number(r.min_reference_altitude)
    << ",\n  \"computation_time\": "
    << (c.measured_computation && !c.ideal
            ? std::string("\"measured\"")
            : format_number(c.ideal ? 1e-6 : c.nominal_computation_time))
    << ",\n  \"perception\": {\"rate\": " << format_number(c.perception_rate)
    << ", \"threshold\": " << format_number(c.perception_threshold)
    << ", \"noise\": " << format_number(c.perception_noise)
    << ", \"latency\": " << format_number(c.perception_latency)
    << ", \"map_error\": " << format_number(p.map_error)
    << ", \"range\": " << optional_number(p.range)
    << ", \"field_of_view\": " << format_number(p.field_of_view)
    << ", \"min_distance\": " << format_number(p.min_distance)
    << ", \"dropout\": " << format_number(p.dropout)
    << ", \"estimator\": " << json_string(estimator_name(p.estimator))
    << ", \"observations\": " << r.observations
    << ", \"observations_dropped\": " << r.observations_dropped
    << ", \"max_estimate_error\": " << format_number(worst_estimate)
    << ", \"mean_estimate_error\": " << format_number(mean_estimate) << "}"
    << ",\n  \"gate_speed\": " << format_number(c.gate_speed)
    << ",\n  \"modifier\": " << json_string(to_string(c.modifier))
    << ",\n  \"reference\": {\"max_acceleration\": " << format_number(r.max_reference_acceleration)
    << ", \"speed_overshoot\": " << format_number(r.speed_overshoot)
    << ", \"acceleration_overshoot\": " << format_number(r.acceleration_overshoot)
    << ", \"switch_on_jump_position\": " << format_number(r.switch_on_jump_position)
    << ", \"switch_on_jump_velocity\": " << format_number(r.switch_on_jump_velocity)
    << ", \"max_waypoint_miss\": " << format_number(r.max_waypoint_miss)
    << ", \"mean_waypoint_miss\": " << format_number(r.mean_waypoint_miss)
    << ", \"waypoints_passed\": " << r.waypoints_passed << "}"
    << ",\n  \"planner\": {\"modifiers_added\": " << r.stats.modifiers_added
    << ", \"regenerations\": " << r.stats.regenerations << ", \"swaps\": " << r.stats.swaps
    << ", \"discarded\": " << r.stats.discarded << ", \"failed\": " << r.stats.failed
    << ", \"rejected\": " << r.stats.rejected
    << ", \"modifiers_widened\": " << r.stats.modifiers_widened
    << ", \"modifiers_reshaped\": " << r.stats.modifiers_reshaped
    << ", \"carried_over\": " << r.stats.carried_over
    << ", \"modifiers_scaled\": " << r.stats.modifiers_scaled
    << ", \"modify_calls\": " << r.modify_calls << "}\n}\n";
  write_text(dir / "details.json", d.str());

  std::ostringstream gates;
  gates << "instance,gate,lap,dynamic,result,time,lateral,vertical,speed,observations,"
           "estimate_error,map_error\n";
  for (const GateOutcome& g : r.gates)
    gates << g.instance << ',' << g.gate << ',' << g.lap << ','
          << (r.track.gates[static_cast<std::size_t>(g.gate)].dynamic ? 1 : 0) << ','
          << crossing_name(g.result) << ',' << format_number(g.time) << ','
          << format_number(g.lateral) << ',' << format_number(g.vertical) << ','
          << format_number(g.speed) << ',' << g.observations << ','
          << format_number(g.estimate_error) << ',' << format_number(g.map_error) << '\n';
  write_text(dir / "gates.csv", gates.str());
  if (!logs) return;

  std::ostringstream trajectory;
  trajectory << "t,x,y,z,vx,vy,vz,ref_x,ref_y,ref_z,ref_vx,ref_vy,ref_vz,ref_ax,ref_ay,ref_az,"
                "speed,ref_speed,thrust\n";
  for (const LogSample& s : r.log)
    trajectory << format_number(s.time) << ',' << vector_csv(s.position) << ','
               << vector_csv(s.velocity) << ',' << vector_csv(s.reference_position) << ','
               << vector_csv(s.reference_velocity) << ',' << vector_csv(s.reference_acceleration)
               << ',' << format_number(s.velocity.norm()) << ','
               << format_number(s.reference_velocity.norm()) << ',' << format_number(s.thrust)
               << '\n';
  write_text(dir / "trajectory.csv", trajectory.str());

  const auto csv_text = [](std::string text) {
    std::replace(text.begin(), text.end(), ',', ';');
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
  };
  std::ostringstream sends;
  sends << "t,id,outcome,reason,security_time,waypoint_time,x,y,z,limit_action,residual_miss\n";
  for (const Send& e : r.sends)
    sends << format_number(e.time) << ',' << e.id << ',' << to_string(e.outcome) << ','
          << csv_text(e.reason) << ',' << format_number(e.security_time) << ','
          << (e.waypoint_time ? format_number(*e.waypoint_time) : std::string()) << ','
          << vector_csv(e.position) << ','
          << (e.limit_action ? std::string(to_string(*e.limit_action)) : std::string()) << ','
          << format_number(e.residual_miss) << '\n';
  write_text(dir / "sends.csv", sends.str());

  std::ostringstream events;
  events
      << "t,kind,request,regeneration,waypoint,at,miss,attempt,by,modifier,limit_action,reason\n";
  for (const DynamicEvent& e : r.events)
    events << format_number(e.time) << ',' << to_string(e.kind) << ',' << e.request << ','
           << e.regeneration << ',' << e.waypoint << ',' << format_number(e.at) << ','
           << format_number(e.miss) << ',' << e.attempt << ',' << e.by << ','
           << (e.modifier ? std::string(to_string(*e.modifier)) : std::string()) << ','
           << (e.limit_action ? std::string(to_string(*e.limit_action)) : std::string()) << ','
           << csv_text(e.reason) << '\n';
  write_text(dir / "events.csv", events.str());

  std::ostringstream swaps;
  swaps << "t\n";
  for (double t : r.swap_times) swaps << format_number(t) << '\n';
  write_text(dir / "swaps.csv", swaps.str());

  std::ostringstream motion;
  motion << "t,gate,dynamic,x,y,z,normal_x,normal_y,normal_z,size\n";
  const double end = std::max(r.time_elapsed, 0.1);
  for (int i = 0; i * 0.1 <= end + 1e-9; ++i)
    for (std::size_t g = 0; g < r.track.gates.size(); ++g) {
      const Gate& gate = r.track.gates[g];
      motion << format_number(i * 0.1) << ',' << g << ',' << (gate.dynamic ? 1 : 0) << ','
             << vector_csv(gate.centre(i * 0.1)) << ',' << format_number(gate.normal.x()) << ','
             << format_number(gate.normal.y()) << ',' << format_number(gate.normal.z()) << ','
             << format_number(gate.opening) << '\n';
    }
  write_text(dir / "gate_motion.csv", motion.str());
}

std::filesystem::path find_plot_script() {
  if (const char* env = std::getenv("DYNTRAJ_RACE_PLOT_SCRIPT"); env != nullptr && *env != '\0')
    return env;
  std::error_code error;
  const std::filesystem::path program = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return "plot_race.py";
  const std::filesystem::path bin = program.parent_path();
  for (const std::filesystem::path& candidate :
       {bin / "plot_race.py", bin.parent_path() / "share" / "dyntraj" / "plot_race.py"})
    if (std::filesystem::exists(candidate, error)) return candidate;
  return bin / "plot_race.py";
}

bool make_plots(std::string_view kind, const std::filesystem::path& dir, std::ostream& log) {
  const std::filesystem::path script = find_plot_script();
  if (!std::filesystem::exists(script)) {
    log << "race: plots skipped: " << script.string() << " not found\n";
    return false;
  }
  const auto shell_quote = [](const std::string& text) {
    std::string out = "'";
    for (char c : text) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
  };
  // Debian's python3-matplotlib lives in the system interpreter, which a python3 earlier on PATH
  // (pyenv, a venv) would not see: prefer /usr/bin/python3; $DYNTRAJ_PYTHON overrides both.
  const char* python_env = std::getenv("DYNTRAJ_PYTHON");
  const std::string python = python_env != nullptr && *python_env != '\0' ? std::string(python_env)
                             : std::filesystem::exists("/usr/bin/python3")
                                 ? std::string("/usr/bin/python3")
                                 : std::string("python3");
  const std::string command = shell_quote(python) + " " + shell_quote(script.string()) + " " +
                              shell_quote(std::string(kind)) + " " + shell_quote(dir.string());
  const int status = std::system(command.c_str());
  if (status != 0) {
    log << "race: plots skipped: `" << command << "` failed (python3 with matplotlib is needed: "
        << "scripts/install_deps.sh installs python3-matplotlib)\n";
    return false;
  }
  return true;
}

std::string results_csv(std::span<const RaceResult> results) {
  std::ostringstream out;
  out << "speed_limit,delay,strategy,seed,max_reference_speed,mean_reference_speed,max_speed,"
         "mean_speed,time_elapsed,gates_passed,gates_total,success,modifier,"
         "max_reference_acceleration,speed_overshoot,acceleration_overshoot,switch_on_jump_"
         "position,"
         "switch_on_jump_velocity,max_waypoint_miss,mean_waypoint_miss,modifiers_widened,"
         "modifiers_scaled,rejected,modifiers_reshaped,carried_over,scenario,gate_speed,"
         "perception_noise,laps_completed,mean_lap_time,lap_time_vs_ideal,worst_gate_offset,"
         "crashed,heading,worst_camera_angle_deg,mean_camera_angle_deg,map_error,field_of_view,"
         "range,dropout,estimator\n";
  const std::vector<double> ratios = lap_time_vs_ideal(results);
  for (std::size_t k = 0; k < results.size(); ++k) {
    const RaceResult& r = results[k];
    const RaceConfig& c = r.config;
    const PerceptionModel& p = c.perception;
    out << format_number(c.speed_limit) << ',' << format_number(c.ideal ? 0.0 : c.delay) << ','
        << strategy_name(c) << ',' << c.seed << ',' << format_number(r.max_reference_speed) << ','
        << format_number(r.mean_reference_speed) << ',' << format_number(r.max_speed) << ','
        << format_number(r.mean_speed) << ',' << format_number(r.time_elapsed) << ','
        << r.gates_passed << ',' << r.gates_total << ',' << format_number(r.success) << ','
        << to_string(c.modifier) << ',' << format_number(r.max_reference_acceleration) << ','
        << format_number(r.speed_overshoot) << ',' << format_number(r.acceleration_overshoot) << ','
        << format_number(r.switch_on_jump_position) << ','
        << format_number(r.switch_on_jump_velocity) << ',' << format_number(r.max_waypoint_miss)
        << ',' << format_number(r.mean_waypoint_miss) << ',' << r.stats.modifiers_widened << ','
        << r.stats.modifiers_scaled << ',' << r.stats.rejected << ',' << r.stats.modifiers_reshaped
        << ',' << r.stats.carried_over << ',' << r.track.name << ',' << format_number(c.gate_speed)
        << ',' << format_number(c.perception_noise) << ',' << r.lap_times.size() << ','
        << format_number(mean_lap_time(r)) << ',' << format_number(ratios[k]) << ','
        << format_number(r.worst_gate_offset) << ',' << (r.crashed ? 1 : 0) << ','
        << heading_name(c.heading) << ',' << format_number(degrees(r.worst_camera_angle)) << ','
        << format_number(degrees(r.mean_camera_angle)) << ',' << format_number(p.map_error) << ','
        << format_number(p.field_of_view) << ','
        << (p.range && std::isfinite(*p.range) ? format_number(*p.range) : std::string("inf"))
        << ',' << format_number(p.dropout) << ',' << estimator_name(p.estimator) << '\n';
  }
  return out.str();
}

}  // namespace dyntraj::race
