// Tests for cli/prepare_flags.h: presets, the pose row extension flags, and errors naming the flag.
#include "cli/prepare_flags.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/testing/status_matchers.h"

namespace mocapdb::cli {
namespace {

using ::mocapdb::testing::StatusIs;

constexpr int kPelvis = static_cast<int>(engine::CanonicalJoint::kPelvis);
constexpr int kLeftToe = static_cast<int>(engine::CanonicalJoint::kLeftToe);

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

// Issue 16: --keep-fraction meets the engine's one rule (engine::ValidateKeepFraction): [0, 1],
// 0 = the thresholds, NaN and values outside refused with the flag named.
TEST(PrepareFlagsTest, KeepFractionFollowsTheEngineRule) {
  PrepareFlags f;
  f.keep_fraction = 1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions o, ToPrepareOptions(f));
  EXPECT_EQ(o.keypoints.keep_fraction, 1);
  f.keep_fraction = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(f));
  EXPECT_EQ(o.keypoints.keep_fraction, 0);
  EXPECT_EQ(o.keypoints.delta, engine::KeypointOptions{}.delta);
  for (double bad : {1.5, static_cast<double>(NAN)}) {
    f.keep_fraction = bad;
    EXPECT_THAT(ToPrepareOptions(f),
                StatusIs(StatusCode::kInvalidArgument,
                         "--keep-fraction: keypoints: keep_fraction must be in [0, 1], not "))
        << bad;
  }
  f.keep_fraction = 0.5;
  f.delta = 1;
  EXPECT_THAT(ToPrepareOptions(f),
              StatusIs(StatusCode::kInvalidArgument,
                       "--keep-fraction: give either a kept fraction or --delta/--epsilon"));
}

TEST(PrepareFlagsTest, BodyFeatureFlags) {
  PrepareFlags f;
  f.clip_heading = 1;
  f.speed_weight = 0.1;
  f.hands_weight = 2;
  f.relation_weight = 0.5;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions o, ToPrepareOptions(f));
  EXPECT_TRUE(o.clip_heading);
  EXPECT_EQ(o.speed_weight, 0.1);
  EXPECT_EQ(o.hands_weight, 2);
  EXPECT_EQ(o.relation_weight, 0.5);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions d, ToPrepareOptions(PrepareFlags{}));
  EXPECT_FALSE(d.clip_heading);
  EXPECT_EQ(d.speed_weight, 0);
  f = PrepareFlags{};
  f.keypoint_spacing = "deviation";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(f));
  EXPECT_EQ(o.keypoints.spacing, engine::KeypointSpacing::kDeviation);
  EXPECT_EQ(d.keypoints.spacing, engine::KeypointSpacing::kSlots);
  f.keypoint_spacing = "even";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(f));
  EXPECT_EQ(o.keypoints.spacing, engine::KeypointSpacing::kEven);
  f.keypoint_spacing = "uniform";
  EXPECT_THAT(ToPrepareOptions(f),
              StatusIs(StatusCode::kInvalidArgument,
                       "--keypoint-spacing uniform: expected slots, even or deviation"));
  f = PrepareFlags{};
  f.hands_weight = 2000;
  EXPECT_THAT(ToPrepareOptions(f),
              StatusIs(StatusCode::kInvalidArgument,
                       "--hands-weight 2000.000000: expected a weight from 0 to 1000"));
}

TEST(PrepareFlagsTest, RotationFlags) {
  PrepareFlags f;
  f.rotation_weight = 40;
  f.rotation_joints = "Hand_L,,Hand_R";
  f.rotation_frame = "local";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions o, ToPrepareOptions(f));
  EXPECT_EQ(o.rotation_weight, 40);
  EXPECT_EQ(o.rotation_joints.group, engine::JointGroup::kAll);
  EXPECT_EQ(o.rotation_joints.names, (std::vector<std::string>{"Hand_L", "Hand_R"}));
  EXPECT_EQ(o.rotation_frame, engine::RotationFrame::kLocal);
  EXPECT_TRUE(o.joints.names.empty());  // --joints is its own flag
  f.rotation_frame = "trunk";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(f));
  EXPECT_EQ(o.rotation_frame, engine::RotationFrame::kTrunk);
  f.rotation_joints = "Arms";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(f));
  EXPECT_EQ(o.rotation_joints.group, engine::JointGroup::kArms);
  EXPECT_TRUE(o.rotation_joints.names.empty());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions d, ToPrepareOptions(PrepareFlags{}));
  EXPECT_EQ(d.rotation_weight, 0);
  EXPECT_EQ(d.rotation_frame, engine::RotationFrame::kHeading);
  f.rotation_joints = ",";
  EXPECT_THAT(ToPrepareOptions(f),
              StatusIs(StatusCode::kInvalidArgument,
                       "--rotation-joints ,: expected a group or a comma-separated list"));
  f.rotation_joints.clear();
  f.rotation_frame = "world";
  EXPECT_THAT(ToPrepareOptions(f),
              StatusIs(StatusCode::kInvalidArgument,
                       "--rotation-frame world: expected local, heading or trunk"));
  f = PrepareFlags{};
  f.rotation_weight = 1001;
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kInvalidArgument,
                                            "--rotation-weight 1001.000000: expected a weight"));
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

TEST(PrepareFlagsTest, CanonicalAndGaps) {
  PrepareFlags f;
  f.canonical = true;
  f.gaps = "reject";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions o, ToPrepareOptions(f));
  EXPECT_TRUE(o.canonical);
  EXPECT_EQ(o.gaps, engine::GapFill::kReject);
  f.gaps = "interpolate";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(f));
  EXPECT_EQ(o.gaps, engine::GapFill::kInterpolate);
  f.gaps = "zero";
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kInvalidArgument,
                                            "--gaps zero: expected interpolate or reject"));
  // Unset: the defaults, whose options key is version 4 (keypoints by slots).
  MOCAPDB_ASSERT_OK_AND_ASSIGN(o, ToPrepareOptions(PrepareFlags{}));
  EXPECT_FALSE(o.canonical);
  EXPECT_EQ(o.gaps, engine::GapFill::kInterpolate);
  EXPECT_TRUE(engine::PrepareOptionsKey(o).starts_with("version=4;"));
}

TEST(PrepareFlagsTest, JointMapJson) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<engine::RigTable> one,
      ParseJointMap(R"({"rig": "studio", "joints": {"pelvis": "Root", "left_toe": "LToe"}})",
                    "map.json"));
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].rig, "studio");
  EXPECT_EQ(one[0].joints[kPelvis], "Root");
  EXPECT_EQ(one[0].joints[kLeftToe], "LToe");
  EXPECT_EQ(one[0].joints[1], "");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<engine::RigTable> two,
      ParseJointMap(R"([{"rig": "a", "joints": {}}, {"rig": "b", "joints": {"neck": "N"}}])",
                    "map.json"));
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[1].rig, "b");

  const std::pair<const char*, const char*> bad[] = {
      {"{", "map.json: not JSON at byte 2"},
      {"[1]", "map.json: table 0: expected an object"},
      {R"({"joints": {}})", "map.json: \"rig\" must be a non-empty string"},
      {R"({"rig": "", "joints": {}})", "map.json: \"rig\" must be a non-empty string"},
      {R"({"rig": "a"})", "map.json: \"joints\" must be an object"},
      {R"({"rig": "a", "joints": {"knee": "K"}})",
       "map.json: canonical skeleton: unknown canonical joint 'knee'"},
      {R"({"rig": "a", "joints": {"neck": 3}})",
       "map.json: joint of 'neck' must be a non-empty string"}};
  for (const auto& [text, message] : bad) {
    EXPECT_THAT(ParseJointMap(text, "map.json"), StatusIs(StatusCode::kInvalidArgument, message))
        << text;
  }
}

TEST(PrepareFlagsTest, JointMapFileSetsTablesAndCanonical) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("mocapdb_prepare_flags_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "rig.json";
  {
    std::ofstream out(file);
    out << R"({"rig": "bandai-namco", "joints": {"left_toe": "ToeBase_L"}})";
  }
  PrepareFlags f;
  f.joint_map = file.string();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions o, ToPrepareOptions(f));
  EXPECT_TRUE(o.canonical);
  ASSERT_EQ(o.rig_tables.size(), 1u);
  EXPECT_EQ(o.rig_tables[0].joints[kLeftToe], "ToeBase_L");
  // The tables are part of the configuration key.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::PrepareOptions back,
                               engine::ParsePrepareOptionsKey(engine::PrepareOptionsKey(o)));
  EXPECT_EQ(back, o);
  f.joint_map = (dir / "missing.json").string();
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kIOError, "--joint-map: "));
  EXPECT_THAT(ToPrepareOptions(f), StatusIs(StatusCode::kIOError, "missing.json"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocapdb::cli
