// Tests for engine/prepare.h: the presets, validation errors with their text, edge cases (1 frame,
// resampling) and end-to-end runs on a Bandai walk. The options key: prepare_options_key_test.cc.
#include "engine/prepare.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "engine/body_features.h"
#include "importers/bvh_reader.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;
using ::testing::ElementsAre;

const std::string kData = MOCAPDB_SHARED_DATA;

Skeleton TestSkeleton() {
  Skeleton s;
  const std::vector<std::pair<std::string, int>> joints = {
      {"Hips", -1}, {"UpperLeg_L", 0}, {"UpperLeg_R", 0}, {"Spine", 0}, {"Head", 3}};
  for (const auto& [name, parent] : joints) {
    s.joints.push_back(Joint{name, parent, {1, 1, 1}, {}, false});
  }
  return s;
}

PoseMatrix RandomPoses(int frames, int joints, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  PoseMatrix p(frames, 3 * joints);
  for (Eigen::Index i = 0; i < p.size(); ++i) p.data()[i] = u(rng);
  return p;
}

TEST(PrepareTest, DefaultsAndPaperPreset) {
  const PrepareOptions d;
  EXPECT_TRUE(d.normalize.root_relative);
  EXPECT_FALSE(d.normalize.face_forward);
  EXPECT_EQ(d.keypoints.keep_fraction, 0.5);  // measured (README.md "Accuracy")
  EXPECT_EQ(d.keypoints.spacing, KeypointSpacing::kSlots);
  EXPECT_EQ(d.arm_weight, 2);  // measured (README.md "Accuracy")
  EXPECT_EQ(d.trajectory_weight, 1);
  EXPECT_EQ(d.velocity_weight, 0);
  EXPECT_EQ(d.center, CenterMode::kNone);
  const PrepareOptions plain = PositionsPreset();
  EXPECT_TRUE(plain.normalize.root_relative);
  EXPECT_EQ(plain.keypoints.keep_fraction, 0.5);
  EXPECT_EQ(plain.keypoints.spacing, KeypointSpacing::kDeviation);
  EXPECT_EQ(plain.arm_weight, 1);
  EXPECT_EQ(plain.trajectory_weight, 0);
  EXPECT_EQ(plain.velocity_weight, 0);
  EXPECT_EQ(plain.center, CenterMode::kNone);
  const PrepareOptions p = PaperPreset();
  EXPECT_FALSE(p.normalize.root_relative);
  EXPECT_EQ(p.keypoints.delta, 1.0);
  EXPECT_EQ(p.keypoints.epsilon, 0.1);
  EXPECT_EQ(p.keypoints.keep_fraction, 0);
  EXPECT_EQ(p.feature, FeatureKind::kPositions);
  EXPECT_EQ(p.width, 0);
  EXPECT_EQ(p.joints.group, JointGroup::kAll);
  EXPECT_EQ(p.arm_weight, 1);
  EXPECT_EQ(p.trajectory_weight, 0);
}

TEST(PrepareTest, SequencesOnASmallMotion) {
  const Skeleton s = TestSkeleton();
  const PoseMatrix p = RandomPoses(20, 5, 1);
  PrepareOptions o = PositionsPreset();
  o.keypoints.keep_fraction = 0.5;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared prepared, Prepare(s, p, 30, o));
  EXPECT_THAT(prepared.joints, ElementsAre(0, 1, 2, 3, 4));
  EXPECT_EQ(prepared.poses.length(), 20);
  EXPECT_EQ(prepared.poses.dims(), 15);
  EXPECT_EQ(prepared.poses.source_frames, 20);
  EXPECT_EQ(prepared.poses.frame_rate_hz, 30);
  EXPECT_EQ(prepared.poses.frames.front(), 0);
  EXPECT_EQ(prepared.poses.frames.back(), 19);
  EXPECT_EQ(prepared.features.length(), 10);
  EXPECT_EQ(prepared.features.frames.front(), 0);
  EXPECT_EQ(prepared.features.frames.back(), 19);
  EXPECT_EQ(prepared.features.source_frames, 20);
  for (int r = 0; r < prepared.features.length(); ++r) {
    const int f = prepared.features.frames[r];
    EXPECT_EQ(prepared.features.features.row(r), prepared.poses.features.row(f));  // (7), t = 0
    EXPECT_FLOAT_EQ(prepared.features.norms[r], prepared.features.features.row(r).norm());
  }
  EXPECT_EQ(&SequenceFor(prepared, Measure::kAltk), &prepared.features);
  EXPECT_EQ(&SequenceFor(prepared, Measure::kDtw), &prepared.poses);
  EXPECT_EQ(&SequenceFor(prepared, Measure::kAmss), &prepared.poses);
}

TEST(PrepareTest, OneFrameIsValid) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared prepared,
                               Prepare(TestSkeleton(), RandomPoses(1, 5, 2), 30, PrepareOptions{}));
  EXPECT_EQ(prepared.poses.length(), 1);
  EXPECT_EQ(prepared.features.length(), 1);
  EXPECT_THAT(prepared.features.frames, ElementsAre(0));
}

TEST(PrepareTest, ResampledFramesAreAtTheNewRate) {
  PrepareOptions o;
  o.normalize.resample_hz = 30;
  o.keypoints.keep_fraction = 1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared prepared,
                               Prepare(TestSkeleton(), RandomPoses(121, 5, 3), 120, o));
  EXPECT_EQ(prepared.poses.length(), 31);
  EXPECT_EQ(prepared.poses.source_frames, 31);
  EXPECT_EQ(prepared.poses.frame_rate_hz, 30);
  EXPECT_EQ(prepared.features.frames.back(), 30);
  EXPECT_EQ(prepared.features.frame_rate_hz, 30);
}

TEST(PrepareTest, Errors) {
  const Skeleton s = TestSkeleton();
  PrepareOptions o = PositionsPreset();
  EXPECT_THAT(Prepare(s, PoseMatrix(0, 15), 30, o),
              StatusIs(StatusCode::kInvalidArgument, "prepare: the motion has 0 frames"));
  EXPECT_THAT(Prepare(s, RandomPoses(3, 5, 4), 0, o),
              StatusIs(StatusCode::kInvalidArgument, "prepare: frame rate must be positive"));
  EXPECT_THAT(Prepare(s, RandomPoses(3, 4, 4), 30, o),
              StatusIs(StatusCode::kInvalidArgument,
                       "prepare: positions have 12 columns, the skeleton's 5 joints need 15"));
  PoseMatrix nan = RandomPoses(20, 5, 5);
  nan(12, 3 * 4 + 1) = NAN;
  // A NaN is a gap: an error with GapFill::kReject, filled by the default kInterpolate.
  o.gaps = GapFill::kReject;
  EXPECT_THAT(Prepare(s, nan, 30, o),
              StatusIs(StatusCode::kInvalidArgument, "prepare: frame 12, joint Head: NaN"));
  o.gaps = GapFill::kInterpolate;
  EXPECT_THAT(Prepare(s, nan, 30, o), IsOk());
  PoseMatrix inf = RandomPoses(20, 5, 5);
  inf(3, 0) = INFINITY;  // the pelvis, not selected but subtracted
  o.joints.names = {"Head"};
  EXPECT_THAT(Prepare(s, inf, 30, o),
              StatusIs(StatusCode::kInvalidArgument, "prepare: frame 3, joint Hips: inf"));
  o.normalize.root_relative = false;  // then the pelvis does not matter
  EXPECT_THAT(Prepare(s, inf, 30, o), IsOk());
  o.joints.names = {"Tail"};
  EXPECT_THAT(Prepare(s, inf, 30, o), StatusIs(StatusCode::kNotFound, "no joint named 'Tail'"));
  PrepareOptions wide;
  wide.width = 1001;
  EXPECT_THAT(Prepare(s, RandomPoses(3, 5, 4), 30, wide),
              StatusIs(StatusCode::kInvalidArgument, "width must be in 0..1000"));
  PrepareOptions kind;
  kind.feature = static_cast<FeatureKind>(3);
  EXPECT_THAT(Prepare(s, RandomPoses(3, 5, 4), 30, kind),
              StatusIs(StatusCode::kInvalidArgument, "unknown feature kind 3"));

  Motion m;
  m.name = "walk";
  m.skeleton = s;
  m.frame_rate_hz = 30;
  m.frame_count = 4;
  m.positions = RandomPoses(3, 5, 6);
  EXPECT_THAT(Prepare(m, PrepareOptions{}),
              StatusIs(StatusCode::kInvalidArgument, "walk: prepare: positions have 3 rows for 4"));
  m.frame_count = 3;
  m.frame_rate_hz = -1;
  EXPECT_THAT(Prepare(m, PrepareOptions{}),
              StatusIs(StatusCode::kInvalidArgument, "walk: prepare: frame rate must be positive"));
}

// Hips -> {UpperLeg_L, UpperLeg_R, Spine -> Hand_L}: one arm joint (Hand_L) for arm_weight.
Skeleton ArmSkeleton() {
  Skeleton s;
  const std::vector<std::pair<std::string, int>> joints = {
      {"Hips", -1}, {"UpperLeg_L", 0}, {"UpperLeg_R", 0}, {"Spine", 0}, {"Hand_L", 3}};
  for (const auto& [name, parent] : joints) {
    s.joints.push_back(Joint{name, parent, {1, 1, 1}, {}, false});
  }
  return s;
}

// Three frames of ArmSkeleton: hips left at +X, right at -X (facing +Z), the pelvis moving +Z by
// 1 per frame, the hand rising by 1 per frame, everything else fixed relative to the pelvis.
PoseMatrix ArmPoses() {
  PoseMatrix p(3, 15);
  for (int f = 0; f < 3; ++f) {
    const float z = static_cast<float>(f);
    p.row(f) << 0, 1, z, 0.2f, 1, z, -0.2f, 1, z, 0, 1.5f, z, 0.5f, 1.0f + z, z;
  }
  return p;
}

PrepareOptions Plain() {
  PrepareOptions o = PositionsPreset();
  o.keypoints.keep_fraction = 1;
  return o;
}

TEST(PrepareExtensionsTest, ArmWeightScalesOnlyArmJoints) {
  PrepareOptions o = Plain();
  o.arm_weight = 2;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared plain, Prepare(ArmSkeleton(), ArmPoses(), 30, Plain()));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared weighted, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  ASSERT_EQ(weighted.poses.dims(), 15);
  EXPECT_EQ(weighted.poses.features.leftCols(12), plain.poses.features.leftCols(12));
  EXPECT_EQ(weighted.poses.features.rightCols(3), 2.0f * plain.poses.features.rightCols(3));
  // Frame 2: the hand is at (0.5, 3, 2) - pelvis (0, 1, 2) = (0.5, 2, 0), doubled.
  EXPECT_THAT(std::vector<float>(weighted.poses.features.row(2).data() + 12,
                                 weighted.poses.features.row(2).data() + 15),
              ElementsAre(1.0f, 4.0f, 0.0f));
  // A rig without arm joints is unchanged.
  o.arm_weight = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared no_arms,
                               Prepare(TestSkeleton(), RandomPoses(5, 5, 1), 30, o));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared ref,
                               Prepare(TestSkeleton(), RandomPoses(5, 5, 1), 30, Plain()));
  EXPECT_EQ(no_arms.poses.features, ref.poses.features);
}

TEST(PrepareExtensionsTest, CenterSubtractsTheMeanOrTheFirstFrame) {
  PrepareOptions o = Plain();
  o.center = CenterMode::kMean;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared mean, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  // Only the hand's y moves relative to the pelvis: 0, 1, 2 around its mean 1.
  EXPECT_FLOAT_EQ(mean.poses.features(0, 13), -1.0f);
  EXPECT_FLOAT_EQ(mean.poses.features(2, 13), 1.0f);
  EXPECT_FLOAT_EQ(mean.poses.features(1, 13), 0.0f);
  EXPECT_FLOAT_EQ(mean.poses.features(2, 3), 0.0f);  // a fixed joint centres to 0
  o.center = CenterMode::kFirstFrame;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared first, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  EXPECT_EQ(first.poses.features.row(0), Eigen::RowVectorXf::Zero(15));
  EXPECT_FLOAT_EQ(first.poses.features(2, 13), 2.0f);
}

TEST(PrepareExtensionsTest, VelocityColumns) {
  PrepareOptions o = Plain();
  o.velocity_weight = 0.5;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  ASSERT_EQ(p.poses.dims(), 30);
  ASSERT_EQ(p.features.dims(), 30);
  // The hand rises 1 per frame relative to the pelvis: 1 * 30 Hz * 0.5 = 15; frame 0 repeats 1.
  for (int f = 0; f < 3; ++f) {
    EXPECT_FLOAT_EQ(p.poses.features(f, 15 + 13), 15.0f) << f;
    EXPECT_FLOAT_EQ(p.poses.features(f, 15 + 3), 0.0f) << f;
  }
  // Keep the positions as they were.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared plain, Prepare(ArmSkeleton(), ArmPoses(), 30, Plain()));
  EXPECT_EQ(p.poses.features.leftCols(15), plain.poses.features);
  // One frame: zero velocity.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared one, Prepare(ArmSkeleton(), ArmPoses().topRows(1), 30, o));
  EXPECT_EQ(one.poses.features.rightCols(15), Eigen::RowVectorXf::Zero(15));
}

TEST(PrepareExtensionsTest, TrajectoryColumns) {
  PrepareOptions o = Plain();
  o.trajectory_weight = 0.1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  ASSERT_EQ(p.poses.dims(), 18);
  // Forward (+Z) 1 per frame at 30 Hz = 30 units/s, times 0.1.
  for (int f = 0; f < 3; ++f) {
    EXPECT_FLOAT_EQ(p.poses.features(f, 15), 3.0f) << f;
    EXPECT_FLOAT_EQ(p.poses.features(f, 16), 0.0f) << f;
    EXPECT_FLOAT_EQ(p.poses.features(f, 17), 0.0f) << f;
  }
  // With velocities too: positions, then velocities, then the trajectory.
  o.velocity_weight = 1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared both, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  ASSERT_EQ(both.poses.dims(), 33);
  EXPECT_FLOAT_EQ(both.poses.features(1, 30), 3.0f);
  // body_scale divides the trajectory by the same height as the positions.
  o.velocity_weight = 0;
  o.normalize.body_scale = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared scaled, Prepare(ArmSkeleton(), ArmPoses(), 30, o));
  // Frame 0's height: y from 1 (hips, legs, hand) to 1.5 (spine) = 0.5.
  EXPECT_NEAR(scaled.poses.features(0, 15), 3.0f / 0.5f, 1e-4f);
  // No hips or shoulders: an error naming the need.
  Skeleton bare;
  bare.joints.push_back(Joint{"Hips", -1, {0, 0, 0}, {}, false});
  bare.joints.push_back(Joint{"Head", 0, {0, 1, 0}, {}, false});
  o.normalize.body_scale = false;
  EXPECT_THAT(Prepare(bare, RandomPoses(3, 2, 1), 30, o),
              StatusIs(StatusCode::kInvalidArgument,
                       "prepare: normalize: the root trajectory needs a left and a right hip"));
}

TEST(PrepareExtensionsTest, BadWeightsAndModes) {
  PrepareOptions o;
  o.arm_weight = -1;
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "arm_weight must be finite and >= 0, not -1"));
  o = PrepareOptions{};
  o.velocity_weight = NAN;
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "velocity_weight must be finite"));
  o = PrepareOptions{};
  o.trajectory_weight = INFINITY;
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "trajectory_weight must be finite"));
  o = PrepareOptions{};
  o.center = static_cast<CenterMode>(5);
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "unknown center mode 5"));
}

class PrepareRealDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = kData + "/bandai-namco-1/data/dataset-1_walk_normal_001.bvh";
    MOCAPDB_REQUIRE_SHARED_DATA(path);
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    Result<Motion> m = ParseBvh(text.str(), path);
    ASSERT_THAT(m, IsOk());
    motion_ = std::move(m).value();
  }
  Motion motion_;
};

TEST_F(PrepareRealDataTest, WalkRootRelativeHalfTheFrames) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(motion_, PositionsPreset()));
  ASSERT_EQ(motion_.frame_count, 195);
  EXPECT_EQ(p.joints.size(), 22u);
  EXPECT_EQ(p.poses.length(), 195);
  EXPECT_EQ(p.poses.dims(), 66);
  const int hips = motion_.skeleton.FindJoint("Hips");
  ASSERT_EQ(hips, 1);
  EXPECT_EQ(p.poses.features.middleCols<3>(3 * hips).cwiseAbs().maxCoeff(), 0.0f);
  // The static joint_Root becomes minus the pelvis: the Hips are 88-92 cm high.
  EXPECT_LT(p.poses.features.col(1).maxCoeff(), -85.0f);
  EXPECT_NEAR(p.features.length(), 195 * 0.5, 1.0);
  EXPECT_EQ(p.features.dims(), 66);
  EXPECT_TRUE(p.features.features.allFinite());
}

TEST_F(PrepareRealDataTest, WalkPaperPresetAndGroups) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared paper, Prepare(motion_, PaperPreset()));
  ASSERT_EQ(paper.poses.dims(), 66);  // world coordinates of the 22 joints (no End Sites)
  for (size_t k = 0; k < paper.joints.size(); ++k) {
    EXPECT_EQ(paper.poses.features.middleCols<3>(3 * k),
              motion_.positions.middleCols<3>(3 * paper.joints[k]));
  }
  EXPECT_GE(paper.features.length(), 2);
  EXPECT_LE(paper.features.length(), 195);
  PrepareOptions upper = PositionsPreset();
  upper.joints.group = JointGroup::kUpperBody;
  upper.normalize.face_forward = true;
  upper.normalize.body_scale = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared u, Prepare(motion_, upper));
  EXPECT_EQ(u.poses.dims(), 36);
  // Unit-free: the head is less than one body height from the pelvis.
  EXPECT_LT(u.poses.features.cwiseAbs().maxCoeff(), 1.0f);
}

TEST_F(PrepareRealDataTest, WalkDefaultHasWeightedArmsAndTheTrajectory) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared d, Prepare(motion_, PrepareOptions{}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared plain, Prepare(motion_, PositionsPreset()));
  ASSERT_EQ(d.poses.dims(), 66 + 3);
  EXPECT_EQ(d.features.dims(), 66 + 3);
  // Columns follow the selected joints (End Sites are not selected).
  const auto column = [&d](int joint) {
    return static_cast<int>(std::find(d.joints.begin(), d.joints.end(), joint) - d.joints.begin());
  };
  const int hand = column(motion_.skeleton.FindJoint("Hand_R"));
  const int head = column(motion_.skeleton.FindJoint("Head"));
  ASSERT_LT(hand, 22);
  ASSERT_LT(head, 22);
  EXPECT_EQ(d.poses.features.middleCols<3>(3 * hand),
            2.0f * plain.poses.features.middleCols<3>(3 * hand));
  EXPECT_EQ(d.poses.features.middleCols<3>(3 * head), plain.poses.features.middleCols<3>(3 * head));
  // The walk goes forward at about 1.26 m/s (data README): 126 cm/s on average (weight 1),
  // little sideways.
  const float forward = d.poses.features.col(66).mean();
  const float left = d.poses.features.col(67).mean();
  EXPECT_NEAR(forward, 126.0f, 15.0f);
  EXPECT_LT(std::abs(left), 15.0f);
}

// ----- key version 3: canonical joints, gap policy, user rig tables (issue 6) -----

TEST_F(PrepareRealDataTest, CanonicalWalkUsesTheCanonicalJoints) {
  PrepareOptions o;
  o.canonical = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(motion_, o));
  EXPECT_EQ(p.joints.size(), 19u);
  EXPECT_EQ(p.poses.features.cols(), 57 + 3);  // positions + the root trajectory
  EXPECT_EQ(p.poses.features.rows(), motion_.frame_count);
  // The canonical columns are the Bandai joints': compare with a rig-only preparation that
  // selects the same joints in canonical order (both root-relative; arms weighted the same).
  PrepareOptions rig;
  rig.joints.names = {"Hips",       "Spine",      "Chest",      "Neck",       "Head",
                      "UpperArm_L", "LowerArm_L", "Hand_L",     "UpperArm_R", "LowerArm_R",
                      "Hand_R",     "UpperLeg_L", "LowerLeg_L", "Foot_L",     "Toes_L",
                      "UpperLeg_R", "LowerLeg_R", "Foot_R",     "Toes_R"};
  rig.trajectory_weight = 0;
  o.trajectory_weight = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared c, Prepare(motion_, o));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared r, Prepare(motion_, rig));
  // ResolveJoints sorts indices: map each canonical column block to its Bandai joint's block.
  for (int k = 0; k < 19; ++k) {
    const int j = motion_.skeleton.FindJoint(rig.joints.names[k]);
    const auto at = std::find(r.joints.begin(), r.joints.end(), j) - r.joints.begin();
    EXPECT_EQ(c.poses.features.middleCols(3 * k, 3), r.poses.features.middleCols(3 * at, 3))
        << rig.joints.names[k];
  }
  // Selections name canonical joints.
  o.joints.names = {"left_knee", "right_knee"};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared knees, Prepare(motion_, o));
  EXPECT_THAT(knees.joints, ElementsAre(12, 16));
  o.joints.names = {"LowerLeg_L"};
  EXPECT_THAT(Prepare(motion_, o), StatusIs(StatusCode::kNotFound, "LowerLeg_L"));
}

TEST(PrepareMixedRigsTest, CanonicalNeedsAMappedRig) {
  PrepareOptions o;
  o.canonical = true;
  EXPECT_THAT(Prepare(TestSkeleton(), RandomPoses(3, 5, 1), 30, o),
              StatusIs(StatusCode::kNotFound,
                       "prepare: canonical skeleton: rig 'bandai-namco' maps 5 of 19 canonical "
                       "joints; missing: chest, neck, left_shoulder"));
}

TEST(PrepareBodyFeaturesTest, ColumnsFollowTheTrajectory) {
  const Skeleton& s = CanonicalSkeleton();
  PoseMatrix poses = RandomPoses(4, s.joint_count(), 7);
  PrepareOptions o = Plain();
  o.trajectory_weight = 1;
  o.speed_weight = 0.5;
  o.hands_weight = 2;
  o.relation_weight = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(s, poses, 30, o));
  ASSERT_EQ(p.poses.dims(), 57 + 3 + 5 + 9 + 5);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix speeds, EffectorSpeeds(s, poses, 30, 1));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix hands, HandsInBodyFrame(s, poses, 1));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix relations, BodyRelations(s, poses, 1));
  for (int f = 0; f < 4; ++f) {
    for (int k = 0; k < 5; ++k) EXPECT_FLOAT_EQ(p.poses.features(f, 60 + k), 0.5f * speeds(f, k));
    for (int k = 0; k < 9; ++k) EXPECT_FLOAT_EQ(p.poses.features(f, 65 + k), 2 * hands(f, k));
    for (int k = 0; k < 5; ++k) {
      EXPECT_FLOAT_EQ(p.poses.features(f, 74 + k), 3 * relations(f, k));
    }
  }
  // Clip heading turns the input first: the same as preparing the turned positions.
  PrepareOptions turn = Plain();
  turn.clip_heading = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared turned, Prepare(s, poses, 30, turn));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix rotated, ClipHeadingRotated(s, poses, 1));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared expected, Prepare(s, rotated, 30, Plain()));
  EXPECT_TRUE(turned.poses.features.isApprox(expected.poses.features));
  // A rig without a canonical mapping: NotFound for the columns that need one.
  PrepareOptions speed = Plain();
  speed.speed_weight = 1;
  EXPECT_THAT(Prepare(TestSkeleton(), RandomPoses(3, 5, 1), 30, speed),
              StatusIs(StatusCode::kNotFound, "prepare: body features: canonical skeleton"));
}

// ----- key version 5: joint rotations -----

TEST_F(PrepareRealDataTest, WalkRotationColumnsFollowEverythingElse) {
  PrepareOptions o;
  o.rotation_weight = 3;
  o.rotation_joints.names = {"Hand_L", "Hand_R", "Hand_R_End"};  // the End Site has no rotation
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared d, Prepare(motion_, PrepareOptions{}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared r, Prepare(motion_, o));
  ASSERT_EQ(r.poses.dims(), 66 + 3 + 12);
  EXPECT_EQ(r.features.dims(), 66 + 3 + 12);
  EXPECT_EQ(r.poses.features.leftCols(69), d.poses.features);
  const std::vector<int> hands = {motion_.skeleton.FindJoint("Hand_L"),
                                  motion_.skeleton.FindJoint("Hand_R")};
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      PoseMatrix rotations,
      JointRotationColumns(motion_.skeleton, motion_.channels, motion_.positions, hands,
                           RotationFrame::kHeading, /*up_axis=*/1));
  EXPECT_TRUE(r.poses.features.rightCols(12).isApprox(3.0f * rotations));
  EXPECT_TRUE(HasRotationColumns(motion_.skeleton, o));
  // Without channels (the Skeleton overload), or on the canonical rig: no rotation columns.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      Prepared no_channels, Prepare(motion_.skeleton, motion_.positions, motion_.frame_rate_hz, o));
  EXPECT_EQ(no_channels.poses.features, d.poses.features);
  o.canonical = true;
  o.rotation_joints.names.clear();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared canonical, Prepare(motion_, o));
  EXPECT_EQ(canonical.poses.dims(), 57 + 3);
  EXPECT_FALSE(HasRotationColumns(motion_.skeleton, o));
  // Channels of the wrong length are an error when rotations are asked for.
  o.canonical = false;
  const std::vector<double> few(motion_.channels.begin(), motion_.channels.end() - 1);
  EXPECT_THAT(Prepare(motion_.skeleton, motion_.positions, few, motion_.frame_rate_hz, o),
              StatusIs(StatusCode::kInvalidArgument, "prepare: joint rotations: "));
}

TEST(PrepareRotationsTest, MarkerDataHasNoRotationColumns) {
  // TestSkeleton's joints have no channels (as C3D and TRC markers).
  PrepareOptions o = Plain();
  o.rotation_weight = 5;
  EXPECT_FALSE(HasRotationColumns(TestSkeleton(), o));
  const PoseMatrix poses = RandomPoses(3, 5, 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(TestSkeleton(), poses, 30, o));
  EXPECT_EQ(p.poses.dims(), 15);
}

}  // namespace
}  // namespace mocapdb::engine
