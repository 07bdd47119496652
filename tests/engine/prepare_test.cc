// Tests for engine/prepare.h: the presets, the options key and its inverse, validation errors
// with their text, edge cases (1 frame, resampling) and end-to-end runs on a Bandai walk.
#include "engine/prepare.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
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

// The default of key versions 2 and 3: the current default with its half of the frames kept by
// rule 1's ranking (KeypointSpacing::kDeviation), whose key is written as version 2 or 3.
PrepareOptions Version3Default() {
  PrepareOptions o;
  o.keypoints.spacing = KeypointSpacing::kDeviation;
  return o;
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

TEST(PrepareTest, KeyIsCanonicalText) {
  EXPECT_EQ(PrepareOptionsKey(PrepareOptions{}),
            "version=4;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=0;gaps=0;rig_tables=;keypoint_spacing=2;clip_heading=0;speed_weight=0;"
            "hands_weight=0;relation_weight=0");
  EXPECT_EQ(PrepareOptionsKey(Version3Default()),
            "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1");
  EXPECT_EQ(PrepareOptionsKey(PositionsPreset()),
            "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=1;center=0;velocity_weight=0;trajectory_weight=0");
  EXPECT_EQ(PrepareOptionsKey(PaperPreset()),
            "version=2;joints=all;names=;root_relative=0;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0;literal_rule2=0;"
            "feature=7;width=0;arm_weight=1;center=0;velocity_weight=0;trajectory_weight=0");
  PrepareOptions a;
  PrepareOptions b;
  EXPECT_EQ(PrepareOptionsKey(a), PrepareOptionsKey(b));
  b.keypoints.epsilon = 0.2;
  EXPECT_NE(PrepareOptionsKey(a), PrepareOptionsKey(b));
}

TEST(PrepareTest, KeyRoundTrips) {
  PrepareOptions o;
  o.joints.group = JointGroup::kLegs;
  o.joints.names = {"Head", "a,b;c=d%e", ""};
  o.normalize.face_forward = true;
  o.normalize.body_scale = true;
  o.normalize.resample_hz = 29.97;
  o.normalize.up_axis = 2;
  o.keypoints.delta = 1.0 / 3.0;
  o.keypoints.epsilon = 1e-7;
  o.keypoints.keep_fraction = 0.123456789012345;
  o.keypoints.literal_rule2 = true;
  o.feature = FeatureKind::kBoth;
  o.width = 3;
  o.arm_weight = 2.5;
  o.center = CenterMode::kFirstFrame;
  o.velocity_weight = 0.1;
  o.trajectory_weight = 1.0 / 3.0;
  for (const PrepareOptions& options : {PrepareOptions{}, PaperPreset(), PositionsPreset(), o}) {
    const std::string key = PrepareOptionsKey(options);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(key));
    EXPECT_EQ(back, options) << key;
    EXPECT_EQ(PrepareOptionsKey(back), key);
  }
  EXPECT_NE(PrepareOptionsKey(o).find("names=Head,a%2Cb%3Bc%3Dd%25e,;"), std::string::npos);
}

TEST(PrepareTest, KeyErrors) {
  const std::string good = PrepareOptionsKey(Version3Default());
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string k = good;
    k.replace(k.find(from), from.size(), to);
    return k;
  };
  EXPECT_THAT(ParsePrepareOptionsKey(with(";width=0", "")),
              StatusIs(StatusCode::kInvalidArgument, "prepare options key: missing field 'width'"));
  EXPECT_THAT(ParsePrepareOptionsKey(good + ";width=1"),
              StatusIs(StatusCode::kInvalidArgument, "repeated field 'width'"));
  EXPECT_THAT(ParsePrepareOptionsKey(good + ";speed=2"),
              StatusIs(StatusCode::kInvalidArgument, "unknown field 'speed'"));
  EXPECT_THAT(
      ParsePrepareOptionsKey(with("version=2", "version=6")),
      StatusIs(StatusCode::kInvalidArgument, "unsupported version 6 (this build reads 1 to 5)"));
  // A version 2 key relabelled 3 lacks the version 3 fields.
  EXPECT_THAT(ParsePrepareOptionsKey(with("version=2", "version=3")),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'canonical'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with(";trajectory_weight=1", "")),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'trajectory_weight'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("center=0", "center=3")),
              StatusIs(StatusCode::kInvalidArgument, "bad value '3' for field 'center'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("arm_weight=2", "arm_weight=-2")),
              StatusIs(StatusCode::kInvalidArgument, "arm_weight must be finite and >= 0"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("delta=1", "delta=x")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'x' for field 'delta'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("feature=7", "feature=positions")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'positions' for field 'feature'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("root_relative=1", "root_relative=yes")),
              StatusIs(StatusCode::kInvalidArgument, "field 'root_relative'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("width=0", "width=-1")),
              StatusIs(StatusCode::kInvalidArgument, "width must be in 0..1000, not -1"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("names=", "names=%4")),
              StatusIs(StatusCode::kInvalidArgument, "bad escape"));
  EXPECT_THAT(ParsePrepareOptionsKey(""),
              StatusIs(StatusCode::kInvalidArgument, "expected field=value"));
}

// Keys written before the pose row extensions still read, as the configuration they meant.
TEST(PrepareTest, Version1KeysStillParse) {
  const std::string v1_default =
      "version=1;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
      "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
      "feature=7;width=0";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(v1_default));
  EXPECT_EQ(back, PositionsPreset());
  const std::string v1_paper =
      "version=1;joints=all;names=;root_relative=0;face_forward=0;body_scale=0;"
      "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0;literal_rule2=0;"
      "feature=7;width=0";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(v1_paper));
  EXPECT_EQ(back, PaperPreset());
  // A version 1 key does not know the new fields.
  EXPECT_THAT(ParsePrepareOptionsKey(v1_default + ";arm_weight=1"),
              StatusIs(StatusCode::kInvalidArgument, "unknown field 'arm_weight'"));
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

// Options whose new fields have their defaults keep the version 2 text byte for byte, so the
// configuration keys of existing archives do not change.
TEST(PrepareMixedRigsTest, DefaultsKeepTheVersion2Text) {
  const PrepareOptions d = Version3Default();
  EXPECT_FALSE(d.canonical);
  EXPECT_EQ(d.gaps, GapFill::kInterpolate);
  EXPECT_TRUE(d.rig_tables.empty());
  const std::string v2 =
      "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;resample_hz=0;"
      "up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;feature=7;width=0;"
      "arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1";
  EXPECT_EQ(PrepareOptionsKey(d), v2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions parsed, ParsePrepareOptionsKey(v2));
  EXPECT_EQ(parsed, d);
  EXPECT_EQ(PrepareOptionsKey(parsed), v2);
}

TEST(PrepareMixedRigsTest, Version3KeyTextAndRoundTrip) {
  PrepareOptions o = Version3Default();
  o.canonical = true;
  o.normalize.resample_hz = 30;
  o.normalize.body_scale = true;
  EXPECT_EQ(PrepareOptionsKey(o),
            "version=3;joints=all;names=;root_relative=1;face_forward=0;body_scale=1;"
            "resample_hz=30;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=1;gaps=0;rig_tables=");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(PrepareOptionsKey(o)));
  EXPECT_EQ(back, o);

  PrepareOptions r = Version3Default();
  r.gaps = GapFill::kReject;
  EXPECT_THAT(PrepareOptionsKey(r), ::testing::EndsWith(";canonical=0;gaps=1;rig_tables="));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(PrepareOptionsKey(r)));
  EXPECT_EQ(back, r);

  // Rig tables with every separator in their names survive the key.
  PrepareOptions t = Version3Default();
  t.canonical = true;
  RigTable a;
  a.rig = "studio:a|b";
  a.joints[static_cast<int>(CanonicalJoint::kPelvis)] = "ns:Hips";
  a.joints[static_cast<int>(CanonicalJoint::kLeftToe)] = "toe+1,=;%";
  RigTable b;
  b.rig = "empty";
  t.rig_tables = {a, b};
  const std::string key = PrepareOptionsKey(t);
  EXPECT_THAT(key, ::testing::EndsWith(
                       ";rig_tables=studio%3Aa%7Cb:pelvis+ns%3AHips+left_toe+toe%2B1%2C%3D%3B%25,"
                       "empty:"));
  EXPECT_EQ(key.find('|'), std::string::npos);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(key));
  EXPECT_EQ(back, t);
}

TEST(PrepareMixedRigsTest, Version3KeyErrors) {
  PrepareOptions o = Version3Default();
  o.canonical = true;
  const std::string good = PrepareOptionsKey(o);
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string k = good;
    k.replace(k.find(from), from.size(), to);
    return k;
  };
  EXPECT_THAT(ParsePrepareOptionsKey(with(";gaps=0", "")),
              StatusIs(StatusCode::kInvalidArgument, "prepare options key: missing field 'gaps'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("gaps=0", "gaps=2")),
              StatusIs(StatusCode::kInvalidArgument, "bad value '2' for field 'gaps'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("canonical=1", "canonical=yes")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'yes' for field 'canonical'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("rig_tables=", "rig_tables=x")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'x' for field 'rig_tables'"));
  EXPECT_THAT(
      ParsePrepareOptionsKey(with("rig_tables=", "rig_tables=x:pelvis")),
      StatusIs(StatusCode::kInvalidArgument, "bad value 'x:pelvis' for field 'rig_tables'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("rig_tables=", "rig_tables=x:knee+K")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'knee' for field 'rig_tables'"));
  PrepareOptions bad;
  bad.gaps = static_cast<GapFill>(7);
  EXPECT_THAT(ValidatePrepareOptions(bad),
              StatusIs(StatusCode::kInvalidArgument, "prepare: unknown gap policy 7"));
}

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

// Body-frame columns (key version 4): the text, the round trip and the columns they append.
TEST(PrepareBodyFeaturesTest, Version4KeyTextAndRoundTrip) {
  PrepareOptions o = Version3Default();
  o.speed_weight = 0.5;
  EXPECT_EQ(PrepareOptionsKey(o),
            "version=4;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=0;gaps=0;rig_tables=;keypoint_spacing=0;clip_heading=0;"
            "speed_weight=0.5;hands_weight=0;relation_weight=0");
  PrepareOptions all = o;
  all.clip_heading = true;
  all.hands_weight = 1.0 / 3.0;
  all.relation_weight = 2;
  all.canonical = true;
  for (const PrepareOptions& options : {o, all}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back,
                                 ParsePrepareOptionsKey(PrepareOptionsKey(options)));
    EXPECT_EQ(back, options);
  }
  // Older keys get the off values; a version 3 key relabelled 4 lacks the new fields.
  PrepareOptions v3 = Version3Default();
  v3.canonical = true;
  const std::string v3_key = PrepareOptionsKey(v3);
  EXPECT_EQ(v3_key.rfind("version=3;", 0), 0u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(v3_key));
  EXPECT_EQ(back, v3);
  EXPECT_FALSE(back.clip_heading);
  EXPECT_EQ(back.keypoints.spacing, KeypointSpacing::kDeviation);
  EXPECT_EQ(back.speed_weight, 0);
  std::string relabelled = v3_key;
  relabelled.replace(0, 9, "version=4");
  EXPECT_THAT(ParsePrepareOptionsKey(relabelled),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'keypoint_spacing'"));
  // The default's spacing: in the key, and only 0 or 1.
  std::string even = PrepareOptionsKey(PrepareOptions{});
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(even));
  EXPECT_EQ(back, PrepareOptions{});
  even.replace(even.find("keypoint_spacing=2"), 18, "keypoint_spacing=3");
  EXPECT_THAT(ParsePrepareOptionsKey(even),
              StatusIs(StatusCode::kInvalidArgument, "bad value '3' for field 'keypoint_spacing'"));
  std::string bad = PrepareOptionsKey(o);
  bad.replace(bad.find("speed_weight=0.5"), 16, "speed_weight=-1");
  EXPECT_THAT(ParsePrepareOptionsKey(bad),
              StatusIs(StatusCode::kInvalidArgument, "speed_weight must be finite and >= 0"));
  o.hands_weight = NAN;
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "hands_weight must be finite and >= 0"));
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

TEST(PrepareRotationsTest, Version5KeyTextAndRoundTrip) {
  // The default keeps its version 4 text: the rotation fields are off.
  EXPECT_EQ(PrepareOptionsKey(PrepareOptions{}).rfind("version=4;", 0), 0u);
  PrepareOptions o;
  o.rotation_weight = 40;
  EXPECT_EQ(PrepareOptionsKey(o),
            "version=5;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=0;gaps=0;rig_tables=;keypoint_spacing=2;clip_heading=0;"
            "speed_weight=0;hands_weight=0;relation_weight=0;rotation_weight=40;"
            "rotation_joints=all;rotation_names=;rotation_frame=1");
  PrepareOptions named = o;
  named.rotation_joints = JointSelection{JointGroup::kArms, {"Hand_L", "a,b"}};
  named.rotation_frame = RotationFrame::kTrunk;
  // A rotation field off its default is written too, even at weight 0.
  PrepareOptions local = PositionsPreset();
  local.rotation_frame = RotationFrame::kLocal;
  EXPECT_EQ(PrepareOptionsKey(local).rfind("version=5;", 0), 0u);
  for (const PrepareOptions& options : {o, named, local}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back,
                                 ParsePrepareOptionsKey(PrepareOptionsKey(options)));
    EXPECT_EQ(back, options);
  }
  EXPECT_NE(PrepareOptionsKey(named).find(";rotation_joints=arms;rotation_names=Hand_L,a%2Cb;"
                                          "rotation_frame=2"),
            std::string::npos);
  // Older keys get the off values; a version 4 key relabelled 5 lacks the new fields.
  std::string v4 = PrepareOptionsKey(PrepareOptions{});
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(v4));
  EXPECT_EQ(back.rotation_weight, 0);
  EXPECT_EQ(back.rotation_frame, RotationFrame::kHeading);
  v4.replace(0, 9, "version=5");
  EXPECT_THAT(ParsePrepareOptionsKey(v4),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'rotation_weight'"));
  const std::string good = PrepareOptionsKey(o);
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string k = good;
    k.replace(k.find(from), from.size(), to);
    return k;
  };
  EXPECT_THAT(ParsePrepareOptionsKey(with("rotation_frame=1", "rotation_frame=3")),
              StatusIs(StatusCode::kInvalidArgument, "bad value '3' for field 'rotation_frame'"));
  EXPECT_THAT(
      ParsePrepareOptionsKey(with("rotation_joints=all", "rotation_joints=wings")),
      StatusIs(StatusCode::kInvalidArgument, "bad value 'wings' for field 'rotation_joints'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("rotation_weight=40", "rotation_weight=-1")),
              StatusIs(StatusCode::kInvalidArgument, "rotation_weight must be finite and >= 0"));
  o.rotation_frame = static_cast<RotationFrame>(3);
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "unknown rotation frame 3"));
}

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
