// The race on a DynamicTrajectory: strategy mapping, a short smoke race, determinism.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "dyntraj/error.hpp"
#include "output.hpp"
#include "race.hpp"
#include "sweep.hpp"

namespace dyntraj::race {
namespace {

RaceConfig short_race() {
  RaceConfig c;
  c.laps = 1;
  c.speed_limit = 10.0;
  c.delay = 0.5;
  c.seed = 3;
  c.log_rate = 10.0;
  return c;
}

TEST(RaceRun, StrategiesMapOntoThePlannerOptions) {
  RaceConfig c = short_race();
  DynamicTrajectoryOptions o = planner_options(c);
  EXPECT_EQ(o.policy, ModificationPolicy::full);
  EXPECT_EQ(o.mode, RegenerationMode::simulated_clock);
  EXPECT_EQ(o.added_delay, 0.5);
  ASSERT_TRUE(o.simulated_computation_time.has_value());
  EXPECT_EQ(*o.simulated_computation_time, c.nominal_computation_time);
  EXPECT_EQ(o.limits.velocity, 10.0);
  EXPECT_EQ(o.limits.acceleration, c.acceleration_limit);
  set_strategy(c, "regen-only");
  EXPECT_EQ(planner_options(c).policy, ModificationPolicy::regenerate_only);
  set_strategy(c, "lgm-only");
  EXPECT_EQ(planner_options(c).policy, ModificationPolicy::modifiers_only);
  set_strategy(c, "ideal");
  o = planner_options(c);
  EXPECT_EQ(o.policy, ModificationPolicy::regenerate_only);
  EXPECT_EQ(o.added_delay, 0.0);
  EXPECT_LT(*o.simulated_computation_time, 1e-5);
  set_strategy(c, "full");
  c.measured_computation = true;
  EXPECT_FALSE(planner_options(c).simulated_computation_time.has_value());
}

TEST(RaceRun, BadConfigurationsNameTheField) {
  RaceConfig c = short_race();
  c.speed_limit = -1.0;
  try {
    check_config(c);
    FAIL() << "no throw";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("speed_limit"), std::string::npos);
  }
  c = short_race();
  c.physics_rate = 200.0;
  EXPECT_THROW(check_config(c), InvalidInput);
  c = short_race();
  EXPECT_THROW(set_strategy(c, "fast"), InvalidInput);
  EXPECT_EQ(strategy_name(c), "full");  // unchanged by the failed call
  set_strategy(c, "regen-only");
  EXPECT_EQ(c.policy, ModificationPolicy::regenerate_only);
  EXPECT_FALSE(c.ideal);
  for (const char* name : {"full", "regen-only", "lgm-only", "ideal"}) {
    set_strategy(c, name);
    EXPECT_EQ(strategy_name(c), name);
  }
}

TEST(RaceRun, OneLapSmokeRace) {
  const RaceResult r = run_race(short_race());
  EXPECT_FALSE(r.crashed) << r.end_reason;
  EXPECT_EQ(r.gates_total, 8);
  EXPECT_GE(r.gates_passed, 7) << summary_json(r);
  EXPECT_GT(r.max_speed, 5.0);
  EXPECT_LE(r.max_reference_speed, 10.0 * 1.05);  // limits hold (modifiers may add a little)
  EXPECT_GT(r.time_elapsed, 0.0);
  EXPECT_FALSE(r.log.empty());
  EXPECT_GT(r.modify_calls, 0u);  // moving gates were seen and sent
}

TEST(RaceRun, SameSeedGivesTheSameSummary) {
  const std::string a = summary_json(run_race(short_race()));
  const std::string b = summary_json(run_race(short_race()));
  EXPECT_EQ(a, b);
}

TEST(RaceRun, SweepOutputDoesNotDependOnThreads) {
  SweepConfig sweep;
  sweep.speed_limits = {10.0};
  sweep.delays = {0.0, 1.0};
  sweep.strategies = {"full", "ideal"};
  sweep.seeds = 1;
  sweep.base = short_race();
  sweep.base.log_rate = 0.0;
  const std::vector<RaceConfig> runs = sweep_runs(sweep);
  ASSERT_EQ(runs.size(), 3u);  // ideal once: it has no delay
  const std::vector<RaceResult> one = run_all(runs, 1, nullptr, false);
  const std::vector<RaceResult> two = run_all(runs, 2, nullptr, false);
  EXPECT_EQ(results_csv(one), results_csv(two));
  EXPECT_EQ(results_markdown(one), results_markdown(two));
}

TEST(RaceRun, NumbersPrintShortAndStable) {
  EXPECT_EQ(format_number(0.5), "0.5");
  EXPECT_EQ(format_number(-1e-9), "0");
  EXPECT_EQ(format_number(12.3456789), "12.345679");
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN()), "null");
}

TEST(RaceRun, BumpRunsAreByteDeterministicAndReportTheReferenceQuality) {
  RaceConfig c = short_race();
  c.modifier = ModifierKind::bump;
  c.gate_speed = 0.5;  // moves inside the security zone: modifiers are added
  EXPECT_EQ(planner_options(c).modifier_kind, ModifierKind::bump);
  const auto files = [&](const char* name) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / name;
    std::filesystem::remove_all(dir);
    write_run(run_race(c), dir, true);
    std::string all;
    for (const char* f : {"summary.json", "details.json", "gates.csv", "events.csv", "sends.csv",
                          "trajectory.csv"}) {
      std::ifstream in(dir / f, std::ios::binary);
      all += std::string(std::istreambuf_iterator<char>(in), {});
    }
    std::filesystem::remove_all(dir);
    return all;
  };
  const std::string a = files("dyntraj_race_bump_a"), b = files("dyntraj_race_bump_b");
  EXPECT_EQ(a, b);
  EXPECT_NE(a.find("\"modifier\": \"bump\""), std::string::npos);
  const RaceResult r = run_race(c);
  EXPECT_GT(r.stats.modifiers_added, 0u);
  EXPECT_EQ(r.switch_on_jump_position, 0.0);  // a bump is exactly zero at its switch-on time
  EXPECT_EQ(r.switch_on_jump_velocity, 0.0);
  EXPECT_LE(r.speed_overshoot, 0.05 + 1e-6);
  EXPECT_GT(r.waypoints_passed, 0);
  c.modifier = ModifierKind::gaussian;  // the paper's switches on with a jump: the metric sees it
  EXPECT_GT(run_race(c).switch_on_jump_position, 0.0);
}

TEST(RaceRun, SweepHasAModifierDimensionAndATablePerKind) {
  SweepConfig sweep;
  sweep.speed_limits = {10.0};
  sweep.delays = {0.5};
  sweep.strategies = {"full"};
  sweep.modifiers = {ModifierKind::gaussian, ModifierKind::bump};
  sweep.seeds = 1;
  sweep.base = short_race();
  const std::vector<RaceConfig> runs = sweep_runs(sweep);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(run_name(runs[0]), "v10_d0.5_full_s1_gaussian");
  EXPECT_EQ(run_name(runs[1]), "v10_d0.5_full_s1");
  const std::string md = results_markdown(run_all(runs, 1, nullptr, false));
  EXPECT_NE(md.find("## Modifier: gaussian"), std::string::npos);
  EXPECT_NE(md.find("## Modifier: bump"), std::string::npos);
  EXPECT_THROW((void)parse_modifier("gauss"), InvalidInput);
}

// A sweep without a gate-speed grid flies each moving gate at its own speed (a scenario's), and one
// with a grid sets every moving gate to each speed of it.
TEST(RaceRun, SweepKeepsTheTracksGateSpeedsUnlessAGridIsGiven) {
  SweepConfig sweep;
  sweep.speed_limits = {10.0};
  sweep.delays = {0.5};
  sweep.strategies = {"full"};
  sweep.modifiers = {ModifierKind::bump};
  sweep.seeds = 1;
  sweep.base = short_race();
  sweep.base.track = make_stadium_track(1, 1);
  std::vector<double> own;
  for (Gate& gate : sweep.base.track->gates)
    if (gate.dynamic) own.push_back(gate.speed = 0.3 + 0.1 * static_cast<double>(own.size()));
  ASSERT_FALSE(own.empty());
  const std::vector<RaceConfig> kept = sweep_runs(sweep);
  ASSERT_EQ(kept.size(), 1u);
  std::vector<double> flown;
  for (const Gate& gate : kept[0].track->gates)
    if (gate.dynamic) flown.push_back(gate.speed);
  EXPECT_EQ(flown, own);
  sweep.gate_speeds = {0.7};
  const std::vector<RaceConfig> set = sweep_runs(sweep);
  ASSERT_EQ(set.size(), 1u);
  for (const Gate& gate : set[0].track->gates)
    if (gate.dynamic) EXPECT_EQ(gate.speed, 0.7);
}

}  // namespace
}  // namespace dyntraj::race
