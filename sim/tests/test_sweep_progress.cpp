// The sweep's progress bar: the elapsed time, the estimate of the time left, the bar itself.
#include <gtest/gtest.h>

#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "sweep.hpp"

namespace dyntraj::race {
namespace {

TEST(SweepProgress, DurationsReadAsSecondsMinutesAndHours) {
  EXPECT_EQ(format_duration(0.0), "0.0 s");
  EXPECT_EQ(format_duration(3.24), "3.2 s");
  EXPECT_EQ(format_duration(9.96), "10 s");
  EXPECT_EQ(format_duration(18.4), "18 s");
  EXPECT_EQ(format_duration(59.6), "1 min 00 s");
  EXPECT_EQ(format_duration(125.0), "2 min 05 s");
  EXPECT_EQ(format_duration(3840.0), "1 h 04 min");
  EXPECT_EQ(format_duration(-1.0), "0.0 s");
  EXPECT_EQ(format_duration(std::numeric_limits<double>::quiet_NaN()), "0.0 s");
}

TEST(SweepProgress, NoEstimateBeforeTheFirstRunFinished) {
  EXPECT_EQ(progress_line(0, 80, 0.0),
            "race sweep [........................................] 0/80 runs, 0.0 s elapsed");
}

TEST(SweepProgress, EstimateIsTheMeanTimePerRunTimesTheRunsLeft) {
  // 12 runs in 3.2 s: 0.2667 s a run, 68 left: 18.1 s.
  EXPECT_EQ(progress_line(12, 80, 3.2),
            "race sweep [######..................................] 12/80 runs, 3.2 s elapsed, "
            "~18 s left");
  // One run finished: the estimate is already there.
  EXPECT_EQ(progress_line(1, 4, 2.0),
            "race sweep [##########..............................] 1/4 runs, 2.0 s elapsed, "
            "~6.0 s left");
  // Minutes left.
  EXPECT_NE(progress_line(10, 100, 20.0).find(" 20 s elapsed, ~3 min 00 s left"),
            std::string::npos);
}

TEST(SweepProgress, NothingLeftAtTheEnd) {
  EXPECT_EQ(progress_line(4, 4, 8.0),
            "race sweep [########################################] 4/4 runs, 8.0 s elapsed");
  EXPECT_EQ(progress_line(0, 0, 0.0),
            "race sweep [########################################] 0/0 runs, 0.0 s elapsed");
}

TEST(SweepProgress, RunAllWritesTheEstimate) {
  // Three one-lap races, non-interactive: a line at each 10 % step crossed, the estimate on the
  // lines before the last.
  RaceConfig c;
  c.laps = 1;
  c.log_rate = 0.0;
  const std::vector<RaceConfig> runs(3, c);
  std::ostringstream progress;
  const std::vector<RaceResult> results = run_all(runs, 1, &progress, false);
  ASSERT_EQ(results.size(), 3u);
  std::istringstream lines(progress.str());
  std::vector<std::string> drawn;
  for (std::string line; std::getline(lines, line);) drawn.push_back(line);
  ASSERT_EQ(drawn.size(), 3u) << progress.str();
  EXPECT_NE(drawn[0].find("1/3 runs"), std::string::npos) << drawn[0];
  EXPECT_NE(drawn[0].find(" elapsed, ~"), std::string::npos) << drawn[0];
  EXPECT_NE(drawn[0].find(" left"), std::string::npos) << drawn[0];
  EXPECT_NE(drawn[1].find(" left"), std::string::npos) << drawn[1];
  EXPECT_EQ(drawn[2].find(" left"), std::string::npos) << drawn[2];
}

}  // namespace
}  // namespace dyntraj::race
