// Tests for engine/joint_rotations.h: exact values for hand-checked rotations (90 degrees about
// one axis, two channels in file order, a parent chain, the trunk frame), agreement with forward
// kinematics, invariance of the heading frame under a turn of the whole motion, and the errors.
#include "engine/joint_rotations.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "importers/forward_kinematics.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;
using ::testing::ElementsAre;

constexpr ChannelType kXp = ChannelType::kXPosition;
constexpr ChannelType kYp = ChannelType::kYPosition;
constexpr ChannelType kZp = ChannelType::kZPosition;
constexpr ChannelType kXr = ChannelType::kXRotation;
constexpr ChannelType kYr = ChannelType::kYRotation;
constexpr ChannelType kZr = ChannelType::kZRotation;

// Hips (6 channels: position, then Z X Y rotations, as the Bandai files), two hips without
// channels at +-X, an arm (Z X Y rotations) 1 along +X from the hips, a hand (Z X) 1 further, and
// the hand's End Site. Y up; the body faces +Z (left hip at +X).
Skeleton ArmRig() {
  Skeleton s;
  s.joints.push_back(Joint{"Hips", -1, {0, 0, 0}, {kXp, kYp, kZp, kZr, kXr, kYr}, false});
  s.joints.push_back(Joint{"UpperLeg_L", 0, {0.1, 0, 0}, {}, false});
  s.joints.push_back(Joint{"UpperLeg_R", 0, {-0.1, 0, 0}, {}, false});
  s.joints.push_back(Joint{"UpperArm_L", 0, {1, 0, 0}, {kZr, kXr, kYr}, false});
  s.joints.push_back(Joint{"Hand_L", 3, {1, 0, 0}, {kZr, kXr}, false});
  s.joints.push_back(Joint{"Hand_L_End", 4, {0, 0, 0}, {}, true});
  return s;
}

// One frame of ArmRig's 11 channels: hips yaw (Y), arm Z, hand Z and X, in degrees.
std::vector<double> Frame(double hips_yaw, double arm_z, double hand_z, double hand_x) {
  return {0, 1, 0, 0, 0, hips_yaw, arm_z, 0, 0, hand_z, hand_x};
}

std::vector<float> Row(const PoseMatrix& m, Eigen::Index row) {
  return std::vector<float>(m.row(row).data(), m.row(row).data() + m.cols());
}

void ExpectNear(const std::vector<float>& got, const std::vector<float>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-6f) << "value " << i;
}

TEST(JointRotationsTest, NinetyDegreesAboutZ) {
  const Skeleton s = ArmRig();
  const std::vector<double> channels = Frame(0, 90, 0, 0);
  // Rz(90) = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]: first column (0, 1, 0), second (-1, 0, 0).
  const Eigen::Matrix3d r = LocalRotation(s, 3, channels.data());
  EXPECT_TRUE(r.isApprox((Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 1).finished()));
  const PoseMatrix positions = ComputeWorldPositions(s, channels, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      PoseMatrix local,
      JointRotationColumns(s, channels, positions, {3}, RotationFrame::kLocal, /*up_axis=*/1));
  ASSERT_EQ(local.rows(), 1);
  ExpectNear(Row(local, 0), {0, 1, 0, -1, 0, 0});
}

TEST(JointRotationsTest, ChannelsApplyInFileOrder) {
  const Skeleton s = ArmRig();
  // The hand: Zrotation 90 then Xrotation 90, R = Rz(90) Rx(90) = [[0, 0, 1], [1, 0, 0],
  // [0, 1, 0]] (not Rx Rz = [[0, -1, 0], [0, 0, -1], [1, 0, 0]]).
  const std::vector<double> channels = Frame(0, 0, 90, 90);
  EXPECT_TRUE(LocalRotation(s, 4, channels.data())
                  .isApprox((Eigen::Matrix3d() << 0, 0, 1, 1, 0, 0, 0, 1, 0).finished()));
  // A joint without rotation channels: the identity.
  EXPECT_TRUE(LocalRotation(s, 1, channels.data()).isApprox(Eigen::Matrix3d::Identity()));
}

TEST(JointRotationsTest, HeadingFrameComposesTheChain) {
  const Skeleton s = ArmRig();
  // Arm Rz(90), hand Rz(90): the hand's world rotation is Rz(180). The hips face +Z, so the
  // heading frame's axes are forward = +Z, left = +X, up = +Y: a world vector (x, y, z) reads
  // (z, x, y). Rz(180)'s columns (-1, 0, 0) and (0, -1, 0) read (0, -1, 0) and (0, 0, -1).
  const std::vector<double> channels = Frame(0, 90, 90, 0);
  const PoseMatrix positions = ComputeWorldPositions(s, channels, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      PoseMatrix heading,
      JointRotationColumns(s, channels, positions, {4, 3}, RotationFrame::kHeading, /*up_axis=*/1));
  ASSERT_EQ(heading.cols(), 12);
  // Hand first (the order given), then the arm: Rz(90)'s columns (0, 1, 0), (-1, 0, 0) read
  // (0, 0, 1), (0, -1, 0).
  ExpectNear(Row(heading, 0), {0, -1, 0, 0, 0, -1, 0, 0, 1, 0, -1, 0});
}

TEST(JointRotationsTest, TrunkFrameIsRelativeToTheBranchingAncestor) {
  const Skeleton s = ArmRig();
  // The hips have three children, the arm one: the hand's trunk joint is the hips, so it reads
  // Rz(90) Rz(90) = Rz(180) whatever the hips do; the hips, without such an ancestor, read their
  // world rotation Ry(90) = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]].
  for (double yaw : {0.0, 90.0}) {
    const std::vector<double> channels = Frame(yaw, 90, 90, 0);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        PoseMatrix trunk, JointRotationColumns(s, channels, ComputeWorldPositions(s, channels, 1),
                                               {4}, RotationFrame::kTrunk, /*up_axis=*/1));
    ExpectNear(Row(trunk, 0), {-1, 0, 0, 0, -1, 0});
  }
  const std::vector<double> turned = Frame(90, 0, 0, 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      PoseMatrix hips, JointRotationColumns(s, turned, ComputeWorldPositions(s, turned, 1), {0},
                                            RotationFrame::kTrunk, 1));
  ExpectNear(Row(hips, 0), {0, 0, -1, 0, 1, 0});
}

TEST(JointRotationsTest, WorldRotationMatchesForwardKinematics) {
  const Skeleton s = ArmRig();
  const std::vector<double> channels = {0.5, 1, -2, 10, 20, 30, 40, -50, 60, 70, -80};
  const PoseMatrix p = ComputeWorldPositions(s, channels, 1);
  // The arm's world rotation carries the hand's offset (1, 0, 0) from the arm to the hand.
  const Eigen::Matrix3d world =
      LocalRotation(s, 0, channels.data()) * LocalRotation(s, 3, channels.data());
  const Eigen::Vector3d step = (p.row(0).segment<3>(12) - p.row(0).segment<3>(9)).cast<double>();
  EXPECT_TRUE(step.isApprox(world.col(0), 1e-5));
}

TEST(JointRotationsTest, HeadingFrameIgnoresATurnOfTheWholeBody) {
  const Skeleton s = ArmRig();
  const std::vector<double> straight = Frame(0, 30, 20, -40);
  const std::vector<double> turned = Frame(90, 30, 20, -40);
  for (RotationFrame frame : {RotationFrame::kHeading, RotationFrame::kLocal}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        PoseMatrix a,
        JointRotationColumns(s, straight, ComputeWorldPositions(s, straight, 1), {3, 4}, frame, 1));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        PoseMatrix b,
        JointRotationColumns(s, turned, ComputeWorldPositions(s, turned, 1), {3, 4}, frame, 1));
    ExpectNear(Row(b, 0), Row(a, 0));
  }
  // Without the hips' turn in the positions (the heading then stays the world's), the turned
  // body reads differently.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      PoseMatrix c, JointRotationColumns(s, turned, ComputeWorldPositions(s, straight, 1), {3},
                                         RotationFrame::kHeading, 1));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      PoseMatrix a, JointRotationColumns(s, straight, ComputeWorldPositions(s, straight, 1), {3},
                                         RotationFrame::kHeading, 1));
  EXPECT_GT((c - a).norm(), 0.5f);
}

TEST(JointRotationsTest, RotatedJointsAndFrameNames) {
  const Skeleton s = ArmRig();
  EXPECT_THAT(RotatedJoints(s, {0, 1, 2, 3, 4, 5}), ElementsAre(0, 3, 4));
  EXPECT_THAT(RotatedJoints(s, {5, 4}), ElementsAre(4));
  EXPECT_EQ(RotationFrameName(RotationFrame::kLocal), "local");
  EXPECT_EQ(RotationFrameName(RotationFrame::kHeading), "heading");
  EXPECT_EQ(RotationFrameName(RotationFrame::kTrunk), "trunk");
  EXPECT_EQ(*ParseRotationFrame("heading"), RotationFrame::kHeading);
  EXPECT_EQ(*ParseRotationFrame("trunk"), RotationFrame::kTrunk);
  EXPECT_THAT(ParseRotationFrame("world"),
              StatusIs(StatusCode::kInvalidArgument,
                       "joint rotations: unknown rotation frame 'world' (expected local, "
                       "heading or trunk)"));
}

TEST(JointRotationsTest, EdgeCasesAndErrors) {
  const Skeleton s = ArmRig();
  std::vector<double> two = Frame(0, 0, 0, 0);
  const std::vector<double> second = Frame(0, 90, 0, 0);
  two.insert(two.end(), second.begin(), second.end());
  const PoseMatrix p = ComputeWorldPositions(s, two, 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix none,
                               JointRotationColumns(s, two, p, {}, RotationFrame::kLocal, 1));
  EXPECT_EQ(none.rows(), 2);
  EXPECT_EQ(none.cols(), 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix arm,
                               JointRotationColumns(s, two, p, {3}, RotationFrame::kLocal, 1));
  ExpectNear(Row(arm, 0), {1, 0, 0, 0, 1, 0});
  ExpectNear(Row(arm, 1), {0, 1, 0, -1, 0, 0});

  const std::vector<double> short_channels(two.begin(), two.end() - 1);
  EXPECT_THAT(JointRotationColumns(s, short_channels, p, {3}, RotationFrame::kLocal, 1),
              StatusIs(StatusCode::kInvalidArgument,
                       "joint rotations: 21 channel values for 2 frames of 11"));
  EXPECT_THAT(JointRotationColumns(s, two, p.leftCols(3), {3}, RotationFrame::kLocal, 1),
              StatusIs(StatusCode::kInvalidArgument, "positions have 3 columns"));
  EXPECT_THAT(JointRotationColumns(s, two, p, {6}, RotationFrame::kLocal, 1),
              StatusIs(StatusCode::kInvalidArgument, "joint index 6 out of range (6 joints)"));
  EXPECT_THAT(JointRotationColumns(s, two, p, {3}, RotationFrame::kLocal, 3),
              StatusIs(StatusCode::kInvalidArgument, "up_axis must be 0, 1 or 2, not 3"));
  EXPECT_THAT(JointRotationColumns(s, two, p, {3}, static_cast<RotationFrame>(3), 1),
              StatusIs(StatusCode::kInvalidArgument, "unknown rotation frame 3"));
  std::vector<double> nan = two;
  nan[11 + 9] = NAN;  // frame 1, the hand's Zrotation
  EXPECT_THAT(JointRotationColumns(s, nan, p, {4}, RotationFrame::kLocal, 1),
              StatusIs(StatusCode::kInvalidArgument, "frame 1, joint Hand_L: NaN"));
  // The arm alone does not read the hand's channels; the heading frame reads the chain above.
  EXPECT_TRUE(JointRotationColumns(s, nan, p, {3}, RotationFrame::kHeading, 1).ok());
  nan[11 + 5] = INFINITY;  // frame 1, the hips' Yrotation
  EXPECT_THAT(JointRotationColumns(s, nan, p, {3}, RotationFrame::kHeading, 1),
              StatusIs(StatusCode::kInvalidArgument, "frame 1, joint Hips: inf"));
  EXPECT_TRUE(JointRotationColumns(s, nan, p, {3}, RotationFrame::kLocal, 1).ok());
}

}  // namespace
}  // namespace mocapdb::engine
