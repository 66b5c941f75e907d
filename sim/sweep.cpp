#include "sweep.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <sstream>
#include <thread>

#include "output.hpp"

namespace dyntraj::race {

std::vector<RaceConfig> sweep_runs(const SweepConfig& sweep) {
  std::vector<RaceConfig> runs;
  const std::vector<double> gate_speeds =
      sweep.gate_speeds.empty() ? std::vector<double>{sweep.base.gate_speed} : sweep.gate_speeds;
  const std::vector<double> noises = sweep.perception_noises.empty()
                                         ? std::vector<double>{sweep.base.perception_noise}
                                         : sweep.perception_noises;
  const std::vector<double> map_errors = sweep.map_errors.empty()
                                             ? std::vector<double>{sweep.base.perception.map_error}
                                             : sweep.map_errors;
  const std::vector<double> fields_of_view =
      sweep.fields_of_view.empty() ? std::vector<double>{sweep.base.perception.field_of_view}
                                   : sweep.fields_of_view;
  const std::vector<HeadingPolicy> headings =
      sweep.headings.empty() ? std::vector<HeadingPolicy>{sweep.base.heading} : sweep.headings;
  for (HeadingPolicy heading : headings)
    for (ModifierKind modifier : sweep.modifiers)
      for (double gate_speed : gate_speeds)
        for (double noise : noises)
          for (double map_error : map_errors)
            for (double field_of_view : fields_of_view)
              for (double speed : sweep.speed_limits)
                for (std::size_t d = 0; d < sweep.delays.size(); ++d)
                  for (const std::string& strategy : sweep.strategies) {
                    RaceConfig planner = sweep.base;
                    set_strategy(planner, strategy, "strategies");
                    if (planner.ideal && d > 0) continue;
                    for (int s = 0; s < sweep.seeds; ++s) {
                      RaceConfig c = planner;
                      c.heading = heading;
                      c.modifier = modifier;
                      // Only a --gate-speeds grid overrides the track's own per-gate speeds.
                      if (!sweep.gate_speeds.empty()) set_gate_speed(c, gate_speed);
                      c.perception_noise = noise;
                      c.perception.map_error = map_error;
                      c.perception.field_of_view = field_of_view;
                      c.speed_limit = speed;
                      c.delay = planner.ideal ? 0.0 : sweep.delays[d];
                      c.seed = sweep.first_seed + static_cast<std::uint64_t>(s);
                      runs.push_back(c);
                    }
                  }
  return runs;
}

std::string run_name(const RaceConfig& c) {
  std::ostringstream name;
  name << 'v' << format_number(c.speed_limit) << "_d" << format_number(c.delay) << '_'
       << strategy_name(c) << "_s" << c.seed;
  if (c.modifier != ModifierKind::bump) name << '_' << to_string(c.modifier);
  if (c.gate_speed != 0.1) name << "_g" << format_number(c.gate_speed);
  if (c.perception_noise != 0.0) name << "_n" << format_number(c.perception_noise);
  if (c.perception.map_error != 0.0) name << "_m" << format_number(c.perception.map_error);
  if (c.perception.field_of_view != 360.0)
    name << "_fov" << format_number(c.perception.field_of_view);
  if (c.heading != HeadingPolicy::constant) name << '_' << heading_name(c.heading);
  return name.str();
}

std::string format_duration(double seconds) {
  if (!(seconds > 0.0) || !std::isfinite(seconds)) seconds = 0.0;
  char text[64];
  if (seconds < 9.95) {
    std::snprintf(text, sizeof text, "%.1f s", seconds);
    return text;
  }
  const long long whole = std::llround(seconds);
  if (whole < 60)
    std::snprintf(text, sizeof text, "%lld s", whole);
  else if (whole < 3600)
    std::snprintf(text, sizeof text, "%lld min %02lld s", whole / 60, whole % 60);
  else {
    const long long minutes = std::llround(seconds / 60.0);
    std::snprintf(text, sizeof text, "%lld h %02lld min", minutes / 60, minutes % 60);
  }
  return text;
}

std::string progress_line(std::size_t done, std::size_t total, double seconds) {
  constexpr std::size_t width = 40;
  const std::size_t filled = total == 0 ? width : width * std::min(done, total) / total;
  std::string line = "race sweep [" + std::string(filled, '#') + std::string(width - filled, '.') +
                     "] " + std::to_string(done) + "/" + std::to_string(total) + " runs, " +
                     format_duration(seconds) + " elapsed";
  // Runs take about the same time, so the mean so far (wall clock, all threads together) times the
  // runs left estimates the rest.
  if (done > 0 && done < total)
    line +=
        ", ~" +
        format_duration(seconds / static_cast<double>(done) * static_cast<double>(total - done)) +
        " left";
  return line;
}

namespace {

// Redrawn in place (padded over a longer previous line) when interactive, one line each otherwise.
void draw(std::ostream& out, std::size_t done, std::size_t total, double seconds, bool interactive,
          std::size_t& drawn_width) {
  const std::string line = progress_line(done, total, seconds);
  if (interactive) {
    const std::size_t pad = drawn_width > line.size() ? drawn_width - line.size() : 0;
    drawn_width = line.size();
    out << '\r' << line << std::string(pad, ' ') << (done == total ? "\n" : "") << std::flush;
  } else
    out << line << '\n' << std::flush;
}

}  // namespace

std::vector<RaceResult> run_all(const std::vector<RaceConfig>& runs, unsigned threads,
                                std::ostream* progress, bool interactive) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads =
      std::min<unsigned>(threads, static_cast<unsigned>(std::max<std::size_t>(runs.size(), 1)));
  std::vector<RaceResult> results(runs.size());
  std::atomic<std::size_t> next{0};
  std::size_t done = 0, last_decile = 0, drawn_width = 0;
  std::mutex mutex;
  std::exception_ptr failure;
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const auto worker = [&] {
    for (std::size_t i = next++; i < runs.size(); i = next++) {
      try {
        RaceResult r = run_race(runs[i]);
        r.log.clear();  // a sweep keeps summaries, not time series
        r.log.shrink_to_fit();
        r.events.clear();
        r.events.shrink_to_fit();
        r.sends.clear();
        r.sends.shrink_to_fit();
        results[i] = std::move(r);
      } catch (...) {
        const std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        next = runs.size();
      }
      const std::lock_guard lock(mutex);
      ++done;
      if (progress != nullptr) {
        const std::size_t decile = 10 * done / std::max<std::size_t>(runs.size(), 1);
        if (interactive || decile != last_decile)
          draw(*progress, done, runs.size(), elapsed(), interactive, drawn_width);
        last_decile = decile;
      }
    }
  };
  if (progress != nullptr && interactive)
    draw(*progress, 0, runs.size(), 0.0, interactive, drawn_width);
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return results;
}

}  // namespace dyntraj::race
