#include "output.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace dyntraj::race {

std::string format_number(double x) {
  if (!std::isfinite(x)) return "null";
  double rounded = std::round(x * 1e6) / 1e6;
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

}  // namespace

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
      << ", \"crashed\": " << (r.crashed ? "true" : "false") << "}";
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
           a.laps == b.laps;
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
  std::ostringstream d;
  d << "{\n  \"summary\": " << summary_json(r)
    << ",\n  \"end_reason\": " << json_string(r.end_reason)
    << ",\n  \"crashed\": " << (r.crashed ? "true" : "false")
    << ",\n  \"max_tracking_error\": " << format_number(r.max_tracking_error)
    << ",\n  \"initial_duration\": " << format_number(r.initial_duration)
    << ",\n  \"acceleration_limit\": " << format_number(c.acceleration_limit)
    << ",\n  \"computation_time\": "
    << (c.measured_computation && !c.ideal
            ? std::string("\"measured\"")
            : format_number(c.ideal ? 1e-6 : c.nominal_computation_time))
    << ",\n  \"perception\": {\"rate\": " << format_number(c.perception_rate)
    << ", \"threshold\": " << format_number(c.perception_threshold)
    << ", \"noise\": " << format_number(c.perception_noise) << "}"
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
  gates << "instance,gate,lap,dynamic,result,time,lateral,vertical,speed\n";
  for (const GateOutcome& g : r.gates)
    gates << g.instance << ',' << g.gate << ',' << g.lap << ','
          << (r.track.gates[static_cast<std::size_t>(g.gate)].dynamic ? 1 : 0) << ','
          << crossing_name(g.result) << ',' << format_number(g.time) << ','
          << format_number(g.lateral) << ',' << format_number(g.vertical) << ','
          << format_number(g.speed) << '\n';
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
  motion << "t,gate,dynamic,x,y,z,normal_x,normal_y\n";
  const double end = std::max(r.time_elapsed, 0.1);
  for (int i = 0; i * 0.1 <= end + 1e-9; ++i)
    for (std::size_t g = 0; g < r.track.gates.size(); ++g) {
      const Gate& gate = r.track.gates[g];
      motion << format_number(i * 0.1) << ',' << g << ',' << (gate.dynamic ? 1 : 0) << ','
             << vector_csv(gate.centre(i * 0.1)) << ',' << format_number(gate.normal.x()) << ','
             << format_number(gate.normal.y()) << '\n';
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
         "crashed\n";
  const std::vector<double> ratios = lap_time_vs_ideal(results);
  for (std::size_t k = 0; k < results.size(); ++k) {
    const RaceResult& r = results[k];
    const RaceConfig& c = r.config;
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
        << format_number(r.worst_gate_offset) << ',' << (r.crashed ? 1 : 0) << '\n';
  }
  return out.str();
}

namespace {

constexpr int kIdealRank = 3;  // strategy_rank of `ideal`

/// The strategy a table rank stands for (the inverse of strategy_rank).
std::string_view rank_name(int rank) {
  RaceConfig config;
  if (rank == kIdealRank)
    config.ideal = true;
  else
    config.policy = static_cast<ModificationPolicy>(rank);
  return strategy_name(config);
}

std::string success_tables(std::span<const RaceResult> results) {
  struct Cell {
    double success_sum = 0.0, success_min = 1.0, speed_sum = 0.0, speed_max = 0.0;
    int runs = 0;
  };
  // Keys as printed numbers so equal values group whatever their rounding.
  std::map<std::tuple<double, double, int>, Cell> cells;
  std::vector<double> delays, speeds;
  std::vector<int> strategies;  // strategy_rank
  for (const RaceResult& r : results) {
    const RaceConfig& c = r.config;
    // `ideal` has no delay: one set of runs, shown in every delay's table.
    const bool ideal = c.ideal;
    Cell& cell = cells[{ideal ? -1.0 : c.delay, c.speed_limit, strategy_rank(c)}];
    cell.success_sum += r.success;
    cell.success_min = std::min(cell.success_min, r.success);
    cell.speed_sum += r.max_speed;
    cell.speed_max = std::max(cell.speed_max, r.max_speed);
    ++cell.runs;
    if (!ideal && std::find(delays.begin(), delays.end(), c.delay) == delays.end())
      delays.push_back(c.delay);
    if (std::find(speeds.begin(), speeds.end(), c.speed_limit) == speeds.end())
      speeds.push_back(c.speed_limit);
    if (std::find(strategies.begin(), strategies.end(), strategy_rank(c)) == strategies.end())
      strategies.push_back(strategy_rank(c));
  }
  if (delays.empty()) delays.push_back(0.0);
  std::sort(delays.begin(), delays.end());
  std::sort(speeds.begin(), speeds.end());
  std::sort(strategies.begin(), strategies.end());
  const auto percent = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f %%", 100.0 * x);
    return std::string(b);
  };
  const auto fixed1 = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f", x);
    return std::string(b);
  };
  std::ostringstream out;
  out << "Success = gates passed / gates total, mean over seeds (worst seed in brackets); top "
         "speed = the vehicle's maximum speed, mean over seeds [m/s].\n";
  for (double delay : delays) {
    out << "\n**Added delay " << format_number(delay) << " s**"
        << " (`ideal` always runs with no delay)\n\n| speed limit |";
    for (int s : strategies) out << ' ' << rank_name(s) << " success | top speed |";
    out << "\n|---|";
    for (std::size_t i = 0; i < strategies.size(); ++i) out << "---|---|";
    out << '\n';
    for (double speed : speeds) {
      out << "| " << format_number(speed) << " m/s |";
      for (int s : strategies) {
        const auto it = cells.find({s == kIdealRank ? -1.0 : delay, speed, s});
        if (it == cells.end()) {
          out << " | |";
          continue;
        }
        const Cell& c = it->second;
        out << ' ' << percent(c.success_sum / c.runs) << " (" << percent(c.success_min) << ") | "
            << fixed1(c.speed_sum / c.runs) << " |";
      }
      out << '\n';
    }
  }
  return out.str();
}

/// Per strategy, a row per speed × delay: what the reference did against the limits and the
/// waypoints. Worst over seeds except success and the mean miss (means).
std::string reference_tables(std::span<const RaceResult> results) {
  struct Cell {
    double success = 0.0, v_over = 0.0, a_over = 0.0, jump_p = 0.0, jump_v = 0.0, miss_max = 0.0,
           miss_mean = 0.0;
    std::uint64_t widened = 0, reshaped = 0, scaled = 0, rejected = 0;
    int runs = 0;
  };
  std::map<std::tuple<int, double, double>, Cell> cells;  // strategy, speed, delay
  std::vector<int> strategies;                            // strategy_rank
  for (const RaceResult& r : results) {
    const RaceConfig& c = r.config;
    Cell& cell = cells[{strategy_rank(c), c.speed_limit, c.ideal ? 0.0 : c.delay}];
    cell.success += r.success;
    cell.v_over = std::max(cell.v_over, r.speed_overshoot);
    cell.a_over = std::max(cell.a_over, r.acceleration_overshoot);
    cell.jump_p = std::max(cell.jump_p, r.switch_on_jump_position);
    cell.jump_v = std::max(cell.jump_v, r.switch_on_jump_velocity);
    cell.miss_max = std::max(cell.miss_max, r.max_waypoint_miss);
    cell.miss_mean += r.mean_waypoint_miss;
    cell.widened += r.stats.modifiers_widened;
    cell.reshaped += r.stats.modifiers_reshaped;
    cell.scaled += r.stats.modifiers_scaled;
    cell.rejected += r.stats.rejected;
    ++cell.runs;
    if (std::find(strategies.begin(), strategies.end(), strategy_rank(c)) == strategies.end())
      strategies.push_back(strategy_rank(c));
  }
  std::sort(strategies.begin(), strategies.end());
  const auto fmt = [](const char* f, double x) {
    char b[48];
    std::snprintf(b, sizeof b, f, x);
    return std::string(b);
  };
  std::ostringstream out;
  out << "Reference quality: v over / a over = worst max(0, peak/limit − 1) of the reference's "
         "speed / "
         "acceleration; jump = worst change of the reference's position [mm] / velocity [mm/s] "
         "when a modifier is added; miss = ‖F(t_pass) − target‖ at the gate waypoints [m], worst "
         "and mean; widened / reshaped / scaled / rejected: modifications, summed over seeds.\n";
  for (int s : strategies) {
    out << "\n**Strategy " << rank_name(s)
        << "**\n\n| speed limit | delay | success | v over | a over | "
        << "jump p [mm] | jump v [mm/s] | miss max | miss mean | widened | reshaped | scaled | "
           "rejected |\n"
        << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& [key, c] : cells) {
      if (std::get<0>(key) != s) continue;
      out << "| " << format_number(std::get<1>(key)) << " m/s | " << format_number(std::get<2>(key))
          << " s | " << fmt("%.1f %%", 100.0 * c.success / c.runs) << " | "
          << fmt("%.1f %%", 100.0 * c.v_over) << " | " << fmt("%.1f %%", 100.0 * c.a_over) << " | "
          << fmt("%.3g", 1e3 * c.jump_p) << " | " << fmt("%.3g", 1e3 * c.jump_v) << " | "
          << fmt("%.3f", c.miss_max) << " | " << fmt("%.4f", c.miss_mean / c.runs) << " | "
          << c.widened << " | " << c.reshaped << " | " << c.scaled << " | " << c.rejected << " |\n";
    }
  }
  return out.str();
}

}  // namespace

namespace {

/// Per strategy, a row per speed × delay: mean lap time, against `ideal`, worst gate offset and
/// crashes (means over seeds, worst where said).
std::string lap_tables(std::span<const RaceResult> results) {
  struct Cell {
    double lap = 0.0, ratio = 0.0, offset = 0.0;
    int laps_runs = 0, ratio_runs = 0, crashes = 0, runs = 0;
  };
  const std::vector<double> ratios = lap_time_vs_ideal(results);
  std::map<std::tuple<int, double, double>, Cell> cells;  // strategy, speed, delay
  for (std::size_t k = 0; k < results.size(); ++k) {
    const RaceResult& r = results[k];
    const RaceConfig& c = r.config;
    Cell& cell = cells[{strategy_rank(c), c.speed_limit, c.ideal ? 0.0 : c.delay}];
    if (const double lap = mean_lap_time(r); lap > 0.0) {
      cell.lap += lap;
      ++cell.laps_runs;
    }
    if (ratios[k] > 0.0) {
      cell.ratio += ratios[k];
      ++cell.ratio_runs;
    }
    cell.offset = std::max(cell.offset, r.worst_gate_offset);
    cell.crashes += r.crashed ? 1 : 0;
    ++cell.runs;
  }
  const auto fmt = [](const char* f, double x) {
    char b[48];
    std::snprintf(b, sizeof b, f, x);
    return std::string(b);
  };
  std::ostringstream out;
  out << "Laps: mean lap time over the runs that completed every lap [s], the same against the "
         "`ideal` run of the same seed, the worst in-plane offset of a gate crossing from its "
         "centre [m], crashes.\n\n| strategy | speed limit | delay | lap time | vs ideal | worst "
         "offset | crashes |\n|---|---|---|---|---|---|---|\n";
  for (const auto& [key, c] : cells)
    out << "| " << rank_name(std::get<0>(key)) << " | " << format_number(std::get<1>(key))
        << " m/s | " << format_number(std::get<2>(key)) << " s | "
        << (c.laps_runs > 0 ? fmt("%.2f", c.lap / c.laps_runs) : std::string("–")) << " | "
        << (c.ratio_runs > 0 ? fmt("%.3f", c.ratio / c.ratio_runs) : std::string("–")) << " | "
        << fmt("%.2f", c.offset) << " | " << c.crashes << " / " << c.runs << " |\n";
  return out.str();
}

/// Where `full` holds ≥ 95 % and the other planners do not: one row per difficulty, delay and
/// speed limit.
std::string discrimination_table(std::span<const RaceResult> results) {
  struct Cell {
    double sum[3] = {0.0, 0.0, 0.0};
    int runs[3] = {0, 0, 0};
  };
  std::map<std::tuple<int, double, double, double, double>, Cell> cells;
  for (const RaceResult& r : results) {
    const RaceConfig& c = r.config;
    const int rank = strategy_rank(c);
    if (rank > 2) continue;  // ideal
    Cell& cell = cells[{static_cast<int>(c.modifier), c.gate_speed, c.perception_noise, c.delay,
                        c.speed_limit}];
    cell.sum[rank] += r.success;
    ++cell.runs[rank];
  }
  std::ostringstream out;
  out << "Where `full` holds: mean success per cell; **bold** where `full` is at least 95 % and "
         "`regen-only` and `lgm-only` are both below it.\n\n| modifier | gate speed | noise | "
         "delay | speed limit | full | regen-only | lgm-only "
         "|\n|---|---|---|---|---|---|---|---|\n";
  const auto percent = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f %%", 100.0 * x);
    return std::string(b);
  };
  for (const auto& [key, c] : cells) {
    double mean[3];
    for (int k = 0; k < 3; ++k) mean[k] = c.runs[k] > 0 ? c.sum[k] / c.runs[k] : -1.0;
    const bool holds =
        mean[0] >= 0.95 && mean[1] >= 0.0 && mean[1] < 0.95 && mean[2] >= 0.0 && mean[2] < 0.95;
    out << "| " << to_string(static_cast<ModifierKind>(std::get<0>(key))) << " | "
        << format_number(std::get<1>(key)) << " m/s | " << format_number(std::get<2>(key))
        << " m | " << format_number(std::get<3>(key)) << " s | " << format_number(std::get<4>(key))
        << " m/s |";
    for (int k = 0; k < 3; ++k) {
      const std::string cell = mean[k] < 0.0 ? "–" : percent(mean[k]);
      out << ' ' << (holds && k == 0 ? "**" + cell + "**" : cell) << " |";
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace

std::string results_markdown(std::span<const RaceResult> results) {
  // One block per modifier kind and difficulty (gate speed, perception noise).
  using Block = std::tuple<int, double, double>;
  std::vector<Block> blocks;
  for (const RaceResult& r : results) {
    const Block b{static_cast<int>(r.config.modifier), r.config.gate_speed,
                  r.config.perception_noise};
    if (std::find(blocks.begin(), blocks.end(), b) == blocks.end()) blocks.push_back(b);
  }
  std::sort(blocks.begin(), blocks.end());
  if (blocks.empty()) blocks.emplace_back(0, 0.0, 0.0);
  bool difficulty = false;
  for (const Block& b : blocks)
    difficulty = difficulty || std::get<1>(b) != std::get<1>(blocks.front()) ||
                 std::get<2>(b) != std::get<2>(blocks.front());
  std::ostringstream out;
  out << "Scenario: " << (results.empty() ? std::string("stadium") : results.front().track.name)
      << "\n\n";
  for (const Block& block : blocks) {
    std::vector<RaceResult> of_block;
    for (const RaceResult& r : results)
      if (Block{static_cast<int>(r.config.modifier), r.config.gate_speed,
                r.config.perception_noise} == block)
        of_block.push_back(r);
    const auto kind = static_cast<ModifierKind>(std::get<0>(block));
    if (blocks.size() > 1) {
      out << (block == blocks.front() ? "" : "\n") << "## Modifier: " << to_string(kind);
      if (difficulty)
        out << ", gate speed " << format_number(std::get<1>(block)) << " m/s, perception noise "
            << format_number(std::get<2>(block)) << " m";
      out << "\n\n";
    }
    out << success_tables(of_block) << '\n'
        << reference_tables(of_block) << '\n'
        << lap_tables(of_block);
  }
  out << "\n## Where full holds\n\n" << discrimination_table(results);
  return out.str();
}

}  // namespace dyntraj::race
