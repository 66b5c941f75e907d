// Race scenario files: the parser's strictness (bad keys and values named, config unchanged),
// normals normalised or derived, and every shipped scenario flown by `ideal` through every gate.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "dyntraj/error.hpp"
#include "race.hpp"
#include "scenario_input.hpp"

namespace dyntraj::cli {
namespace {

using race::RaceConfig;

Json scenario() {
  return Json::parse(R"({
    "name": "test",
    "track": {"start": {"position": [0, 0, 1.2]}, "laps": 2,
              "gates": [{"position": [10, 0, 2.0], "normal": [1, 0, 0], "size": 1.5},
                        {"position": [20, 5, 3.0], "size": 1.5,
                         "motion": {"axis": [0, 1, 0], "amplitude": 1.0, "speed": 0.3, "phase": 0.25}},
                        {"position": [10, 10, 2.0]}]},
    "vehicle": {"mass": 0.85, "thrust_to_weight": 3.3, "drag": 0.1, "thrust_time_constant": 0.02,
                "max_body_rate": [12, 12, 4], "radius": 0.2},
    "limits": {"velocity": 12, "acceleration": 15},
    "perception": {"rate": 30, "noise": 0.05, "latency": 0.01, "threshold": 0.15},
    "computation": {"delay": 0.5}
  })");
}

/// Applying `document` throws InvalidInput whose message contains `field`, and leaves the
/// configuration as it was.
void expect_refused(const Json& document, const std::string& field) {
  RaceConfig config;
  config.speed_limit = 7.0;
  try {
    apply_scenario(document, config);
    ADD_FAILURE() << "accepted; expected a refusal naming " << field;
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
  EXPECT_EQ(config.speed_limit, 7.0);
  EXPECT_FALSE(config.track.has_value());
}

TEST(ScenarioFile, EverySectionIsApplied) {
  RaceConfig config;
  apply_scenario(scenario(), config);
  ASSERT_TRUE(config.track.has_value());
  EXPECT_EQ(config.track->name, "test");
  EXPECT_EQ(config.laps, 2);
  ASSERT_EQ(config.track->gates.size(), 3u);
  EXPECT_EQ(config.track->start, Eigen::Vector3d(0, 0, 1.2));
  EXPECT_EQ(config.track->finish, config.track->start);  // absent: back to the start
  const race::Gate& moving = config.track->gates[1];
  EXPECT_TRUE(moving.dynamic);
  EXPECT_EQ(moving.profile, race::GateProfile::sine);
  EXPECT_DOUBLE_EQ(moving.speed, 0.3);
  EXPECT_DOUBLE_EQ(moving.phase, 0.25);
  EXPECT_FALSE(moving.random_phase);
  EXPECT_DOUBLE_EQ(config.vehicle.mass, 0.85);
  EXPECT_DOUBLE_EQ(config.vehicle.thrust_to_weight, 3.3);
  EXPECT_DOUBLE_EQ(config.body_radius, 0.2);
  EXPECT_DOUBLE_EQ(config.speed_limit, 12.0);
  EXPECT_DOUBLE_EQ(config.acceleration_limit, 15.0);
  EXPECT_DOUBLE_EQ(config.perception_noise, 0.05);
  EXPECT_DOUBLE_EQ(config.perception_latency, 0.01);
  EXPECT_DOUBLE_EQ(config.delay, 0.5);
}

TEST(ScenarioFile, OnlyTheGatesAreRequired) {
  RaceConfig config;
  const RaceConfig defaults;
  apply_scenario(Json::parse(R"({"track": {"gates": [{"position": [5, 0, 2]}]}})"), config);
  ASSERT_TRUE(config.track.has_value());
  EXPECT_EQ(config.speed_limit, defaults.speed_limit);
  EXPECT_EQ(config.laps, defaults.laps);
  EXPECT_EQ(config.vehicle.mass, defaults.vehicle.mass);
  expect_refused(Json::parse(R"({"track": {}})"), "track.gates");
  expect_refused(Json::parse(R"({"name": "x"})"), "track");
  expect_refused(Json::parse(R"({"track": {"gates": []}})"), "track.gates");
}

TEST(ScenarioFile, UnknownKeysAreNamedByTheirPath) {
  Json j = scenario();
  j["speed"] = 3;
  expect_refused(j, "\"speed\"");
  j = scenario();
  j["track"]["gates"][1]["motion"]["period"] = 3;
  expect_refused(j, "track.gates[1].motion.period");
  j = scenario();
  j["vehicle"]["arms"] = 4;
  expect_refused(j, "vehicle.arms");
  j = scenario();
  j["track"]["gates"][0]["width"] = 1;
  expect_refused(j, "track.gates[0].width");
}

TEST(ScenarioFile, BadValuesAreNamed) {
  const auto with = [](const char* pointer, Json value) {
    Json j = scenario();
    j[Json::json_pointer(pointer)] = std::move(value);
    return j;
  };
  expect_refused(with("/track/laps", 0), "track.laps");
  expect_refused(with("/track/laps", 1.5), "track.laps");
  expect_refused(with("/track/gates/0/size", -1.0), "track.gates[0].size");
  expect_refused(with("/track/gates/0/position", Json::array({1, 2})), "track.gates[0].position");
  expect_refused(with("/track/gates/1/motion/speed", 50.0), "track.gates[1].motion.speed");
  expect_refused(with("/vehicle/thrust_to_weight", 0.5), "vehicle.thrust_to_weight");
  expect_refused(with("/vehicle/mass", "heavy"), "vehicle.mass");
  expect_refused(with("/limits/velocity", 0.0), "limits.velocity");
  expect_refused(with("/perception/noise", -0.1), "perception.noise");
  expect_refused(with("/vehicle/radius", 1.0), "vehicle.radius");  // does not fit a 1.5 m gate
  expect_refused(with("/track/gates/0/normal", Json::array({0, 0, 0})), "track.gates[0].normal");
  expect_refused(with("/track/gates/1/motion/axis", Json::array({0, 0, 0})),
                 "track.gates[1].motion.axis");
}

TEST(ScenarioFile, TheHeadingSectionSetsThePolicyAndBadOnesAreNamed) {
  Json j = scenario();
  j["heading"] = Json::parse(R"({"policy": "next-gate", "yaw": 0.5})");
  RaceConfig config;
  apply_scenario(j, config);
  EXPECT_EQ(config.heading, race::HeadingPolicy::next_gate);
  EXPECT_DOUBLE_EQ(config.constant_yaw, 0.5);
  j["heading"]["policy"] = "sideways";
  expect_refused(j, "heading.policy");
  j["heading"]["policy"] = 3;
  expect_refused(j, "heading.policy");
  j["heading"] = Json::parse(R"({"policy": "constant", "yaw": 1000})");
  expect_refused(j, "heading.yaw");
  j["heading"] = Json::parse(R"({"roll": 1})");
  expect_refused(j, "heading.roll");
}

TEST(ScenarioFile, NonUnitDirectionsAreNormalised) {
  Json j = scenario();
  j["track"]["gates"][0]["normal"] = Json::array({0, 3, 4});
  j["track"]["gates"][1]["motion"]["axis"] = Json::array({0, 0, 2});
  RaceConfig config;
  apply_scenario(j, config);
  EXPECT_NEAR((config.track->gates[0].normal - Eigen::Vector3d(0, 0.6, 0.8)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((*config.track->gates[1].axis - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
}

TEST(ScenarioFile, AnAbsentNormalPointsFromThePreviousGateToTheNext) {
  RaceConfig config;
  apply_scenario(scenario(), config);
  const auto& g = config.track->gates;
  // Gate 1: from gate 0 (10, 0, 2) to gate 2 (10, 10, 2). Gate 2, the last: from gate 1 to gate 0.
  EXPECT_NEAR((g[1].normal - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((g[2].normal - (g[0].nominal_centre - g[1].nominal_centre).normalized()).norm(), 0.0,
              1e-15);
  // The first gate without a normal looks from the start.
  Json j = scenario();
  j["track"]["gates"][0].erase("normal");
  apply_scenario(j, config);
  EXPECT_NEAR((config.track->gates[0].normal -
               (Eigen::Vector3d(20, 5, 3) - Eigen::Vector3d(0, 0, 1.2)).normalized())
                  .norm(),
              0.0, 1e-15);
}

TEST(ScenarioFile, AbsentPhasesAreDrawnFromTheSeed) {
  Json j = scenario();
  j["track"]["gates"][1]["motion"].erase("phase");
  RaceConfig config;
  apply_scenario(j, config);
  EXPECT_TRUE(config.track->gates[1].random_phase);
  config.seed = 1;
  const double a = race::race_track(config).gates[1].phase;
  config.seed = 2;
  const double b = race::race_track(config).gates[1].phase;
  EXPECT_NE(a, b);
  EXPECT_GE(a, 0.0);
  EXPECT_LT(a, 1.0);  // turns
  config.seed = 1;
  EXPECT_EQ(race::race_track(config).gates[1].phase, a);
}

std::vector<std::filesystem::path> shipped_scenarios() {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(DYNTRAJ_SCENARIO_DIR))
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ShippedScenarios, ThereAreFiveAndEachLoads) {
  const auto files = shipped_scenarios();
  EXPECT_GE(files.size(), 5u);
  for (const auto& file : files) {
    RaceConfig config;
    EXPECT_NO_THROW(load_scenario(file.string(), config)) << file;
    ASSERT_TRUE(config.track.has_value());
    EXPECT_EQ(config.track->name + ".json", file.filename().string());
    EXPECT_GE(config.vehicle.thrust_to_weight, 2.5) << file;
    EXPECT_LE(config.vehicle.thrust_to_weight, 4.0) << file;
  }
}

class IdealOnShippedScenario : public testing::TestWithParam<std::string> {};

TEST_P(IdealOnShippedScenario, PassesEveryGate) {
  RaceConfig config;
  load_scenario(GetParam(), config);
  race::set_strategy(config, "ideal");
  config.log_rate = 0.0;
  for (std::uint64_t seed : {1, 2}) {
    config.seed = seed;
    const race::RaceResult r = race::run_race(config);
    EXPECT_FALSE(r.crashed) << r.end_reason;
    EXPECT_EQ(r.gates_passed, r.gates_total) << "seed " << seed << ": " << r.end_reason;
    EXPECT_EQ(static_cast<int>(r.lap_times.size()), config.laps);
  }
}

std::vector<std::string> scenario_names() {
  std::vector<std::string> names;
  for (const auto& file : shipped_scenarios()) names.push_back(file.string());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Shipped, IdealOnShippedScenario, testing::ValuesIn(scenario_names()),
                         [](const auto& info) {
                           std::string name = std::filesystem::path(info.param).stem().string();
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

}  // namespace
}  // namespace dyntraj::cli
