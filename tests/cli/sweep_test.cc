// Tests for cli/sweep.h: entries become the options their flags give (on top of the command
// line's), and every bad file, key and value fails naming the file, the entry and the key.
#include "cli/sweep.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace mocapdb::cli {
namespace {

using ::mocapdb::testing::StatusIs;

TEST(SweepTest, EntriesAreTheirFlagsOnTopOfTheCommandLine) {
  PrepareFlags base;
  base.preset = "positions";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<SweepEntry> entries,
      ParseSweep(R"([{"name": "arm5", "arm_weight": 5, "trajectory-weight": 2},
                     {"name": "plain"},
                     {"name": "rot", "rotation_weight": 50, "rotation_joints": "Hand_L,Hand_R",
                      "feature": 7, "clip_heading": true, "center": 0, "world": true}])",
                 "s.json", base));
  ASSERT_EQ(entries.size(), 3u);
  PrepareFlags flags = base;
  flags.arm_weight = 5;
  flags.trajectory_weight = 2;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions arm5, ToPrepareOptions(flags));
  EXPECT_EQ(entries[0].name, "arm5");
  EXPECT_EQ(entries[0].options, arm5);
  EXPECT_EQ(entries[0].json, R"({"arm_weight":5,"name":"arm5","trajectory-weight":2})");
  EXPECT_EQ(entries[1].options, engine::PositionsPreset());
  flags = base;
  flags.rotation_weight = 50;
  flags.rotation_joints = "Hand_L,Hand_R";
  flags.feature = "7";
  flags.clip_heading = 1;
  flags.center = 0;
  flags.world = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions rot, ToPrepareOptions(flags));
  EXPECT_EQ(entries[2].options, rot);
}

TEST(SweepTest, BadFilesKeysAndValuesAreNamed) {
  const PrepareFlags base;
  const auto fails = [&](const std::string& text, const std::string& message) {
    EXPECT_THAT(ParseSweep(text, "s.json", base), StatusIs(StatusCode::kInvalidArgument, message))
        << text;
  };
  fails("[{\"name\": ", "s.json: not JSON at byte");
  fails("{\"name\": \"a\"}", "s.json: expected a non-empty JSON array of configurations");
  fails("[]", "s.json: expected a non-empty JSON array");
  fails("[3]", "s.json: configuration 1: expected an object");
  fails("[{\"arm_weight\": 2}]", "s.json: configuration 1: \"name\" must be a non-empty string");
  fails("[{\"name\": \"a\"}, {\"name\": \"a\"}]",
        "s.json: configuration 2 (a): the name is used twice");
  fails("[{\"name\": \"a\", \"arm_wieght\": 2}]",
        "s.json: configuration 1 (a): unknown key \"arm_wieght\"");
  fails("[{\"name\": \"a\", \"arm_weight\": -1}]",
        "s.json: configuration 1 (a): \"arm_weight\": -1: expected a number >= 0");
  fails("[{\"name\": \"a\", \"arm_weight\": \"5\"}]",
        "s.json: configuration 1 (a): \"arm_weight\": \"5\": expected a number >= 0");
  fails("[{\"name\": \"a\", \"center\": 3}]", "\"center\": 3: expected an integer from 0 to 2");
  fails("[{\"name\": \"a\", \"world\": 1}]", "\"world\": 1: expected true or false");
  fails("[{\"name\": \"a\", \"joints\": 5}]", "\"joints\": 5: expected a string");
  // Values the flags' own checks refuse, named as the flag is.
  fails("[{\"name\": \"a\", \"arm_weight\": 2000}]",
        "s.json: configuration 1 (a): --arm-weight 2000.000000: expected a weight from 0 to 1000");
  fails("[{\"name\": \"a\", \"preset\": \"best\"}]",
        "s.json: configuration 1 (a): --preset best: expected default, paper or positions");
  fails("[{\"name\": \"a\", \"keep_fraction\": 2}]", "configuration 1 (a): --keep-fraction");
  EXPECT_THAT(ReadSweepFile("/nonexistent/sweep.json", base),
              StatusIs(StatusCode::kIOError, "/nonexistent/sweep.json"));
}

}  // namespace
}  // namespace mocapdb::cli
