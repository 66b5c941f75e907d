#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>
#include <vector>

#include "output.hpp"

// The sweep's results.md: its tables, grouped by modifier kind, difficulty and heading policy.

namespace dyntraj::race {

namespace {

constexpr int kIdealRank = 3;

/// One number printed with a printf format.
std::string fmt(const char* format, double x) {
  char b[48];
  std::snprintf(b, sizeof b, format, x);
  return std::string(b);
}
std::string percent(double x) { return fmt("%.1f %%", 100.0 * x); }
std::string fixed1(double x) { return fmt("%.1f", x); }  // strategy_rank of `ideal`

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

namespace {

/// A row per heading policy, strategy, speed limit and delay: success and the camera angle.
std::string heading_table(std::span<const RaceResult> results) {
  struct Cell {
    double success = 0.0, success_min = 1.0, worst = 0.0, worst_sum = 0.0, mean_sum = 0.0;
    int crashes = 0, runs = 0;
  };
  std::map<std::tuple<int, double, int, double, double>, Cell> cells;
  for (const RaceResult& r : results) {
    const RaceConfig& c = r.config;
    Cell& cell = cells[{static_cast<int>(c.heading), c.constant_yaw, strategy_rank(c),
                        c.speed_limit, c.ideal ? 0.0 : c.delay}];
    cell.success += r.success;
    cell.success_min = std::min(cell.success_min, r.success);
    cell.worst = std::max(cell.worst, degrees(r.worst_camera_angle));
    cell.worst_sum += degrees(r.worst_camera_angle);
    cell.mean_sum += degrees(r.mean_camera_angle);
    cell.crashes += r.crashed ? 1 : 0;
    ++cell.runs;
  }
  std::ostringstream out;
  const double min_distance = results.empty() ? 0.0 : results.front().config.camera_min_distance;
  out << "Camera: the angle between the vehicle's body x axis and the direction to the next gate's "
         "centre, while that gate is ahead and farther than "
      << format_number(min_distance)
      << " m [°]: worst over the seeds, the "
         "mean of each seed's worst, and the mean angle; success = gates passed / gates total, "
         "mean over seeds (worst seed in brackets).\n\n| heading | strategy | speed limit | delay "
         "| success | worst angle | mean "
         "worst | mean angle | crashes |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, c] : cells) {
    const auto heading = static_cast<HeadingPolicy>(std::get<0>(key));
    out << "| " << heading_name(heading);
    if (heading == HeadingPolicy::constant && std::get<1>(key) != 0.0)
      out << ' ' << format_number(std::get<1>(key)) << " rad";
    out << " | " << rank_name(std::get<2>(key)) << " | " << format_number(std::get<3>(key))
        << " m/s | " << format_number(std::get<4>(key)) << " s | "
        << fmt("%.1f %%", 100.0 * c.success / c.runs) << " ("
        << fmt("%.1f %%", 100.0 * c.success_min) << ") | " << fmt("%.1f", c.worst) << " | "
        << fmt("%.1f", c.worst_sum / c.runs) << " | " << fmt("%.1f", c.mean_sum / c.runs) << " | "
        << c.crashes << " / " << c.runs << " |\n";
  }
  return out.str();
}

}  // namespace

std::string results_markdown(std::span<const RaceResult> results) {
  // One block per modifier kind, difficulty (gate speed, perception noise), heading and
  // perception (map error, field of view).
  using Block = std::tuple<int, double, double, int, double, double, double>;
  const auto block_of = [](const RaceConfig& c) {
    const PerceptionModel& p = c.perception;
    return Block(static_cast<int>(c.modifier), c.gate_speed, c.perception_noise,
                 static_cast<int>(c.heading), c.constant_yaw, p.map_error, p.field_of_view);
  };
  std::vector<Block> blocks;
  for (const RaceResult& r : results)
    if (const Block b = block_of(r.config);
        std::find(blocks.begin(), blocks.end(), b) == blocks.end())
      blocks.push_back(b);
  std::sort(blocks.begin(), blocks.end());
  if (blocks.empty()) blocks.emplace_back(0, 0.0, 0.0, 0, 0.0, 0.0, 360.0);
  bool difficulty = false, headings = false, perception = false;
  for (const Block& b : blocks) {
    difficulty = difficulty || std::get<1>(b) != std::get<1>(blocks.front()) ||
                 std::get<2>(b) != std::get<2>(blocks.front());
    headings = headings || std::get<3>(b) != 0 || std::get<4>(b) != 0.0;
    perception = perception || std::get<5>(b) != std::get<5>(blocks.front()) ||
                 std::get<6>(b) != std::get<6>(blocks.front());
  }
  std::ostringstream out;
  out << "Scenario: " << (results.empty() ? std::string("stadium") : results.front().track.name)
      << "\n\n";
  for (const Block& block : blocks) {
    std::vector<RaceResult> of_block;
    for (const RaceResult& r : results)
      if (block_of(r.config) == block) of_block.push_back(r);
    const auto kind = static_cast<ModifierKind>(std::get<0>(block));
    if (blocks.size() > 1) {
      out << (block == blocks.front() ? "" : "\n") << "## Modifier: " << to_string(kind);
      if (difficulty)
        out << ", gate speed " << format_number(std::get<1>(block)) << " m/s, perception noise "
            << format_number(std::get<2>(block)) << " m";
      if (headings)
        out << ", heading " << heading_name(static_cast<HeadingPolicy>(std::get<3>(block)));
      if (perception)
        out << ", map error " << format_number(std::get<5>(block)) << " m, field of view "
            << format_number(std::get<6>(block)) << "°";
      out << "\n\n";
    }
    out << success_tables(of_block) << '\n'
        << reference_tables(of_block) << '\n'
        << lap_tables(of_block);
  }
  out << "\n## Where full holds\n\n" << discrimination_table(results);
  // Only where a heading is planned: sweeps without one keep their tables as they were.
  if (headings) out << "\n## Heading\n\n" << heading_table(results);
  return out.str();
}

}  // namespace dyntraj::race
