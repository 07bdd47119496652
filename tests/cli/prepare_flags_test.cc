// Tests for cli/prepare_flags.h: presets, the pose row extension flags, and errors naming the flag.
#include "cli/prepare_flags.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace mocapdb::cli {
namespace {

using ::mocapdb::testing::StatusIs;

TEST(PrepareFlagsTest, Presets) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions d, ToPrepareOptions(PrepareFlags{}));
  EXPECT_EQ(d, engine::PrepareOptions{});
  PrepareFlags f;
  f.preset = "positions";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions p, ToPrepareOptions(f));
  EXPECT_EQ(p, engine::PositionsPreset());
  f.preset = "paper";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions paper, ToPrepareOptions(f));
  EXPECT_EQ(paper, engine::PaperPreset());
  f.preset = "fast";
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kInvalidArgument,
                                            "--preset fast: expected default, paper or positions"));
}

TEST(PrepareFlagsTest, ExtensionFlagsOverrideThePreset) {
  PrepareFlags f;
  f.preset = "positions";
  f.arm_weight = 3;
  f.center = 2;
  f.velocity_weight = 0.25;
  f.trajectory_weight = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions o, ToPrepareOptions(f));
  EXPECT_EQ(o.arm_weight, 3);
  EXPECT_EQ(o.center, engine::CenterMode::kFirstFrame);
  EXPECT_EQ(o.velocity_weight, 0.25);
  EXPECT_EQ(o.trajectory_weight, 0);
  // Unset (negative) flags keep the preset's values.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions d, ToPrepareOptions(PrepareFlags{}));
  EXPECT_EQ(d.arm_weight, engine::PrepareOptions{}.arm_weight);
}

TEST(PrepareFlagsTest, BadWeights) {
  PrepareFlags f;
  f.trajectory_weight = 5000;
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kInvalidArgument,
                                            "--trajectory-weight 5000.000000: expected a "
                                            "weight from 0 to 1000"));
  f = PrepareFlags{};
  f.center = 7;
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kInvalidArgument, "unknown center mode 7"));
}

}  // namespace
}  // namespace mocapdb::cli
