// A scenario's arena and vehicle limits (tools/dyntraj/scenario_input.cpp), and split-s flown by
// `ideal` at its real heights: every gate passed, the reference above the floor.
#include <gtest/gtest.h>

#include <string>

#include "dyntraj/error.hpp"
#include "race.hpp"
#include "scenario_input.hpp"

namespace dyntraj::cli {
namespace {

using race::RaceConfig;

Json scenario(const char* extra = "") {
  return Json::parse(std::string(R"({
    "track": {"start": {"position": [0, 0, 1.2]}, "laps": 1,
              "gates": [{"position": [10, 0, 2.0], "normal": [1, 0, 0]},
                        {"position": [10, 10, 1.0]}]},
    "vehicle": {"thrust_to_weight": 3.3, "max_body_rate": [10, 12, 4], "radius": 0.2})") +
                     extra + "}");
}

RaceConfig applied(const Json& document) {
  RaceConfig config;
  apply_scenario(document, config);
  return config;
}

/// Applying `document` throws InvalidInput naming `field` and leaves the configuration as it was.
void expect_refused(const Json& document, const std::string& field) {
  RaceConfig config;
  try {
    apply_scenario(document, config);
    ADD_FAILURE() << "accepted; expected a refusal naming " << field;
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
  EXPECT_FALSE(config.track.has_value());
  EXPECT_FALSE(config.arena.has_value());
}

TEST(ScenarioArena, AbsentItIsAFloorAtTheBodyRadiusPlusTheClearance) {
  const RaceConfig config = applied(scenario());
  EXPECT_FALSE(config.arena.has_value());
  const DynamicLimits l = race::planner_limits(config);
  ASSERT_TRUE(l.position_min[2].has_value());
  EXPECT_DOUBLE_EQ(*l.position_min[2], 0.2 + race::kFloorClearance);
  EXPECT_FALSE(l.position_max[2].has_value());
  const RaceConfig wider = applied(scenario(R"(, "arena": {})"));
  EXPECT_EQ(race::planner_limits(wider).position_min, l.position_min);
}

TEST(ScenarioArena, AnExplicitBoxWithNullComponents) {
  const RaceConfig config =
      applied(scenario(R"(, "arena": {"min": [-20, null, 0.5], "max": [30, 25, null]})"));
  ASSERT_TRUE(config.arena.has_value());
  const DynamicLimits l = race::planner_limits(config);
  EXPECT_EQ(l.position_min[0], -20.0);
  EXPECT_FALSE(l.position_min[1].has_value());
  EXPECT_EQ(l.position_min[2], 0.5);
  EXPECT_EQ(l.position_max[0], 30.0);
  EXPECT_EQ(l.position_max[1], 25.0);
  EXPECT_FALSE(l.position_max[2].has_value());
  // An absent side keeps the default: a ceiling alone still has the floor.
  const DynamicLimits ceiling =
      race::planner_limits(applied(scenario(R"(, "arena": {"max": [null, null, 8]})")));
  EXPECT_DOUBLE_EQ(*ceiling.position_min[2], 0.2 + race::kFloorClearance);
  EXPECT_EQ(ceiling.position_max[2], 8.0);
  // Nulls everywhere: no floor.
  const DynamicLimits open =
      race::planner_limits(applied(scenario(R"(, "arena": {"min": [null, null, null]})")));
  EXPECT_FALSE(open.position_min[0] || open.position_min[1] || open.position_min[2]);
}

TEST(ScenarioArena, BadShapesAndBoxesNameTheField) {
  expect_refused(scenario(R"(, "arena": [0, 0, 0])"), "arena");
  expect_refused(scenario(R"(, "arena": {"floor": 0.3})"), "arena.floor");
  expect_refused(scenario(R"(, "arena": {"min": [0, 0]})"), "arena.min");
  expect_refused(scenario(R"(, "arena": {"min": 0.3})"), "arena.min");
  expect_refused(scenario(R"(, "arena": {"min": [0, "low", 0]})"), "arena.min[1]");
  expect_refused(scenario(R"(, "arena": {"max": [null, null, 1e9]})"), "arena.max[2]");
  expect_refused(scenario(R"(, "arena": {"min": [null, null, 3], "max": [null, null, 3]})"),
                 "arena.min[2]");
  expect_refused(scenario(R"(, "arena": {"max": [null, null, 0.25]})"), "arena.max[2]");
  // A valid box the track does not fit: the gate at z = 1 is below the floor.
  expect_refused(scenario(R"(, "arena": {"min": [null, null, 1.1]})"), "arena.min[2]");
}

TEST(ScenarioLimits, AScenariosOwnLimitsOverrideTheVehicleOnesTheyName) {
  const RaceConfig derived = applied(scenario());
  const DynamicLimits from_vehicle = race::planner_limits(derived);
  EXPECT_DOUBLE_EQ(*from_vehicle.thrust_max, (1.0 - race::kThrustHeadroom) * 3.3 * 9.81);
  EXPECT_DOUBLE_EQ(*from_vehicle.body_rate, (1.0 - race::kBodyRateHeadroom) * 10.0);

  const RaceConfig own = applied(scenario(
      R"(, "limits": {"velocity": 7, "acceleration": 12, "thrust_max": 18, "body_rate": 6})"));
  const DynamicLimits l = race::planner_limits(own);
  EXPECT_EQ(l.velocity, 7.0);
  EXPECT_EQ(l.acceleration, 12.0);
  EXPECT_EQ(l.thrust_max, 18.0);
  EXPECT_EQ(l.body_rate, 6.0);
  EXPECT_EQ(l.thrust_min, from_vehicle.thrust_min);  // not named: the vehicle's

  const RaceConfig idle = applied(Json::parse(R"({
    "track": {"start": {"position": [0, 0, 1.2]}, "gates": [{"position": [10, 0, 2.0]}]},
    "vehicle": {"min_thrust_to_weight": 0.2}})"));
  EXPECT_DOUBLE_EQ(*race::planner_limits(idle).thrust_min,
                   (0.2 + race::kIdleThrustHeadroom) * 9.81);

  expect_refused(scenario(R"(, "limits": {"thrust_max": 9})"), "limits.thrust_max");
  expect_refused(scenario(R"(, "limits": {"thrust_min": 10})"), "limits.thrust_min");
  expect_refused(scenario(R"(, "limits": {"body_rate": 0})"), "limits.body_rate");
  expect_refused(scenario(R"(, "limits": {"jerk": 100})"), "limits.jerk");
  expect_refused(Json::parse(R"({"track": {"gates": [{"position": [10, 0, 2.0]}]},
                                 "vehicle": {"thrust_to_weight": 1.2}})"),
                 "vehicle.thrust_to_weight");
}

TEST(SplitS, IdealAtItsRealHeightsPassesEveryGateAboveTheFloor) {
  RaceConfig config;
  load_scenario(DYNTRAJ_SCENARIO_DIR "/split-s.json", config);
  ASSERT_TRUE(config.track.has_value());
  ASSERT_NEAR(config.track->gates[1].nominal_centre.z(), 1.5, 1e-12);  // the published heights
  race::set_strategy(config, "ideal");
  config.log_rate = 0.0;
  const double floor = *race::planner_limits(config).position_min[2];
  for (std::uint64_t seed : {1, 2, 3}) {
    config.seed = seed;
    const race::RaceResult r = race::run_race(config);
    EXPECT_FALSE(r.crashed) << "seed " << seed << ": " << r.end_reason;
    EXPECT_EQ(r.gates_passed, r.gates_total) << "seed " << seed << ": " << r.end_reason;
    EXPECT_GE(r.min_reference_altitude, floor - 1e-6) << "seed " << seed;
    EXPECT_GT(r.min_altitude, config.body_radius) << "seed " << seed;
  }
}

}  // namespace
}  // namespace dyntraj::cli
