// Tests for importers/forward_kinematics.h: hand-computed 90-degree cases for every rotation
// order, chains of joints, and position channels replacing (not adding to) the OFFSET.
#include "importers/forward_kinematics.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace mocapdb {
namespace {

using C = ChannelType;

Joint MakeJoint(std::string name, int parent, std::array<double, 3> offset,
                std::vector<ChannelType> channels, bool end_site = false) {
  Joint j;
  j.name = std::move(name);
  j.parent = parent;
  j.offset = offset;
  j.channels = std::move(channels);
  j.end_site = end_site;
  return j;
}

void ExpectJointAt(const PoseMatrix& p, int frame, int joint, double x, double y, double z) {
  EXPECT_NEAR(p(frame, 3 * joint + 0), x, 1e-6) << "joint " << joint;
  EXPECT_NEAR(p(frame, 3 * joint + 1), y, 1e-6) << "joint " << joint;
  EXPECT_NEAR(p(frame, 3 * joint + 2), z, 1e-6) << "joint " << joint;
}

// 90 degrees about one axis moves a unit vector as the right-hand rule says.
TEST(ForwardKinematicsTest, SingleAxisRotationsAreRightHanded) {
  struct Case {
    ChannelType axis;
    std::array<double, 3> offset;
    std::array<double, 3> expected;
  };
  const Case cases[] = {{C::kXRotation, {0, 1, 0}, {0, 0, 1}},
                        {C::kYRotation, {0, 0, 1}, {1, 0, 0}},
                        {C::kZRotation, {1, 0, 0}, {0, 1, 0}}};
  for (const Case& c : cases) {
    Skeleton s;
    s.joints = {MakeJoint("root", -1, {0, 0, 0}, {c.axis}),
                MakeJoint("root_End", 0, c.offset, {}, true)};
    const PoseMatrix p = ComputeWorldPositions(s, {90.0}, 1);
    SCOPED_TRACE(std::string(ChannelTypeName(c.axis)));
    ExpectJointAt(p, 0, 1, c.expected[0], c.expected[1], c.expected[2]);
  }
}

// The child at offset (1, 2, 3) under a root rotated 90 degrees about each of its three axes;
// R = R_first * R_second * R_third, so the last listed rotation acts on the offset first.
// With Rx: (x,y,z) -> (x,-z,y), Ry: -> (z,y,-x), Rz: -> (-y,x,z), by hand:
TEST(ForwardKinematicsTest, EveryRotationOrderAt90Degrees) {
  struct Case {
    std::vector<ChannelType> order;
    std::array<double, 3> expected;
  };
  const Case cases[] = {
      {{C::kXRotation, C::kYRotation, C::kZRotation}, {3, -2, 1}},
      {{C::kXRotation, C::kZRotation, C::kYRotation}, {-2, 1, 3}},
      {{C::kYRotation, C::kXRotation, C::kZRotation}, {1, -3, 2}},
      {{C::kYRotation, C::kZRotation, C::kXRotation}, {2, 1, -3}},
      {{C::kZRotation, C::kXRotation, C::kYRotation}, {-1, 3, 2}},
      {{C::kZRotation, C::kYRotation, C::kXRotation}, {3, 2, -1}},
  };
  for (const Case& c : cases) {
    Skeleton s;
    s.joints = {MakeJoint("root", -1, {0, 0, 0}, c.order),
                MakeJoint("root_End", 0, {1, 2, 3}, {}, true)};
    const PoseMatrix p = ComputeWorldPositions(s, {90, 90, 90}, 1);
    SCOPED_TRACE(std::string(ChannelTypeName(c.order[0])) +
                 std::string(ChannelTypeName(c.order[1])) +
                 std::string(ChannelTypeName(c.order[2])));
    ExpectJointAt(p, 0, 0, 0, 0, 0);
    ExpectJointAt(p, 0, 1, c.expected[0], c.expected[1], c.expected[2]);
  }
}

// Root translated to (10, 0, 0) and turned Rz(90); child A at (1, 0, 0) turned Rx(90); its End
// Site at (0, 1, 0). A = (10,0,0) + Rz(1,0,0) = (10,1,0); End = A + Rz*Rx*(0,1,0) = (10,1,1).
TEST(ForwardKinematicsTest, ThreeJointChainComposesParentTransforms) {
  Skeleton s;
  s.joints = {MakeJoint("root", -1, {0, 0, 0},
                        {C::kXPosition, C::kYPosition, C::kZPosition, C::kZRotation}),
              MakeJoint("A", 0, {1, 0, 0}, {C::kXRotation}),
              MakeJoint("A_End", 1, {0, 1, 0}, {}, true)};
  // Frame 0 as described; frame 1 all zero: the rest pose at the origin.
  const PoseMatrix p = ComputeWorldPositions(s, {10, 0, 0, 90, 90, 0, 0, 0, 0, 0}, 2);
  ASSERT_EQ(p.rows(), 2);
  ASSERT_EQ(p.cols(), 9);
  ExpectJointAt(p, 0, 0, 10, 0, 0);
  ExpectJointAt(p, 0, 1, 10, 1, 0);
  ExpectJointAt(p, 0, 2, 10, 1, 1);
  ExpectJointAt(p, 1, 0, 0, 0, 0);
  ExpectJointAt(p, 1, 1, 1, 0, 0);
  ExpectJointAt(p, 1, 2, 1, 1, 0);
}

TEST(ForwardKinematicsTest, PositionChannelsReplaceTheOffset) {
  Skeleton s;
  s.joints = {MakeJoint("root", -1, {100, 100, 100}, {C::kZPosition, C::kXPosition, C::kYPosition}),
              MakeJoint("child", 0, {5, 5, 5}, {C::kXPosition}),
              MakeJoint("grandchild", 1, {7, 8, 9}, {C::kXPosition, C::kYPosition, C::kZPosition})};
  // root: Z=3, X=1, Y=2 (in the listed order); child X=2; grandchild (0.5, 0.25, 0.125).
  const PoseMatrix p = ComputeWorldPositions(s, {3, 1, 2, 2, 0.5, 0.25, 0.125}, 1);
  ExpectJointAt(p, 0, 0, 1, 2, 3);                       // not (101, 102, 103)
  ExpectJointAt(p, 0, 1, 1 + 2, 2 + 5, 3 + 5);           // Y and Z from the OFFSET
  ExpectJointAt(p, 0, 2, 3 + 0.5, 7 + 0.25, 8 + 0.125);  // the OFFSET ignored entirely
}

TEST(ForwardKinematicsTest, TranslationIsAppliedBeforeTheJointsOwnRotation) {
  // local = translate(t) * R: a joint's own rotation does not move the joint, only its children.
  Skeleton s;
  s.joints = {MakeJoint("root", -1, {0, 0, 0}, {C::kXPosition, C::kYRotation}),
              MakeJoint("root_End", 0, {0, 0, 2}, {}, true)};
  const PoseMatrix p = ComputeWorldPositions(s, {4, 90}, 1);
  ExpectJointAt(p, 0, 0, 4, 0, 0);
  ExpectJointAt(p, 0, 1, 6, 0, 0);
}

TEST(ForwardKinematicsTest, ZeroFramesGiveAnEmptyMatrix) {
  Skeleton s;
  s.joints = {MakeJoint("root", -1, {0, 0, 0}, {C::kXRotation})};
  const PoseMatrix p = ComputeWorldPositions(s, {}, 0);
  EXPECT_EQ(p.rows(), 0);
  EXPECT_EQ(p.cols(), 3);
}

}  // namespace
}  // namespace mocapdb
