// Tests for engine/body_features.h: exact values on a hand-built canonical body, invariance under
// a turn of the whole motion about the vertical, and the errors.
#include "engine/body_features.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "engine/canonical_skeleton.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;

void Put(PoseMatrix* p, int frame, CanonicalJoint joint, float x, float y, float z) {
  p->row(frame).segment<3>(3 * static_cast<int>(joint)) << x, y, z;
}

// Two frames of the canonical skeleton (Y up), facing +Z: left hip at +X, right hip at -X. The
// pelvis is at (0, 1, 0), the chest at (0, 1.5, 0), the head at (0, 1.8, 0). Frame 0: left wrist
// (0.3, 1, 0), right wrist (-0.3, 1, 0); frame 1: the right wrist moves by (0, 0.3, 0.4) to
// (-0.3, 1.3, 0.4), everything else stays.
PoseMatrix Body() {
  PoseMatrix p = PoseMatrix::Zero(2, 3 * kCanonicalJointCount);
  for (int f = 0; f < 2; ++f) {
    Put(&p, f, CanonicalJoint::kPelvis, 0, 1, 0);
    Put(&p, f, CanonicalJoint::kLeftHip, 0.1f, 1, 0);
    Put(&p, f, CanonicalJoint::kRightHip, -0.1f, 1, 0);
    Put(&p, f, CanonicalJoint::kChest, 0, 1.5f, 0);
    Put(&p, f, CanonicalJoint::kHead, 0, 1.8f, 0);
    Put(&p, f, CanonicalJoint::kLeftShoulder, 0.2f, 1.5f, 0);
    Put(&p, f, CanonicalJoint::kRightShoulder, -0.2f, 1.5f, 0);
    Put(&p, f, CanonicalJoint::kLeftWrist, 0.3f, 1, 0);
  }
  Put(&p, 0, CanonicalJoint::kRightWrist, -0.3f, 1, 0);
  Put(&p, 1, CanonicalJoint::kRightWrist, -0.3f, 1.3f, 0.4f);
  return p;
}

// `p` turned by 90 degrees about +Y through the origin: (x, y, z) -> (z, y, -x).
PoseMatrix Turned(const PoseMatrix& p) {
  PoseMatrix out = p;
  for (Eigen::Index f = 0; f < p.rows(); ++f) {
    for (int j = 0; j < kCanonicalJointCount; ++j) {
      out(f, 3 * j) = p(f, 3 * j + 2);
      out(f, 3 * j + 2) = -p(f, 3 * j);
    }
  }
  return out;
}

TEST(BodyFeaturesTest, EffectorSpeeds) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix v,
                               EffectorSpeeds(CanonicalSkeleton(), Body(), 10, /*up_axis=*/1));
  ASSERT_EQ(v.rows(), 2);
  ASSERT_EQ(v.cols(), kEffectorSpeedColumns);
  // Head, left wrist, right wrist, left ankle, right ankle; the right wrist moves 0.5 in 0.1 s.
  for (int f = 0; f < 2; ++f) {
    EXPECT_FLOAT_EQ(v(f, 0), 0) << f;
    EXPECT_FLOAT_EQ(v(f, 1), 0) << f;
    EXPECT_NEAR(v(f, 2), 5.0f, 1e-5f) << f;  // frame 0 repeats frame 1
    EXPECT_FLOAT_EQ(v(f, 3), 0) << f;
    EXPECT_FLOAT_EQ(v(f, 4), 0) << f;
  }
}

TEST(BodyFeaturesTest, HandsInBodyFrameAndTurnInvariance) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix h, HandsInBodyFrame(CanonicalSkeleton(), Body(), 1));
  ASSERT_EQ(h.cols(), kHandsInBodyFrameColumns);
  // (forward, left, up): left wrist - chest = (0.3, -0.5, 0): left 0.3, up -0.5.
  EXPECT_NEAR(h(1, 0), 0, 1e-6f);
  EXPECT_NEAR(h(1, 1), 0.3f, 1e-6f);
  EXPECT_NEAR(h(1, 2), -0.5f, 1e-6f);
  // Right wrist - chest in frame 1 = (-0.3, -0.2, 0.4): forward 0.4, left -0.3, up -0.2.
  EXPECT_NEAR(h(1, 3), 0.4f, 1e-6f);
  EXPECT_NEAR(h(1, 4), -0.3f, 1e-6f);
  EXPECT_NEAR(h(1, 5), -0.2f, 1e-6f);
  // Head - pelvis = up 0.8.
  EXPECT_NEAR(h(1, 6), 0, 1e-6f);
  EXPECT_NEAR(h(1, 7), 0, 1e-6f);
  EXPECT_NEAR(h(1, 8), 0.8f, 1e-6f);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix t,
                               HandsInBodyFrame(CanonicalSkeleton(), Turned(Body()), 1));
  EXPECT_TRUE(t.isApprox(h, 1e-5f)) << t << "\n" << h;
}

TEST(BodyFeaturesTest, BodyRelations) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix r, BodyRelations(CanonicalSkeleton(), Body(), 1));
  ASSERT_EQ(r.cols(), kBodyRelationColumns);
  // Frame 0: wrists 0.6 apart; each 0.3 across and 0.8 below the head.
  EXPECT_NEAR(r(0, 0), 0.6f, 1e-6f);
  EXPECT_NEAR(r(0, 1), std::sqrt(0.09f + 0.64f), 1e-6f);
  EXPECT_NEAR(r(0, 2), std::sqrt(0.09f + 0.64f), 1e-6f);
  EXPECT_NEAR(r(0, 3), -0.8f, 1e-6f);
  EXPECT_NEAR(r(0, 4), -0.8f, 1e-6f);
  // Frame 1: the right wrist at (-0.3, 1.3, 0.4).
  EXPECT_NEAR(r(1, 0), std::sqrt(0.36f + 0.09f + 0.16f), 1e-6f);
  EXPECT_NEAR(r(1, 2), std::sqrt(0.09f + 0.25f + 0.16f), 1e-6f);
  EXPECT_NEAR(r(1, 4), -0.5f, 1e-6f);
}

TEST(BodyFeaturesTest, ClipHeadingTurnsTheClipToFaceForward) {
  // The turned body faces +X (its left hip at -Z); turning it back gives the original poses.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix back,
                               ClipHeadingRotated(CanonicalSkeleton(), Turned(Body()), 1));
  EXPECT_TRUE(back.isApprox(Body(), 1e-5f)) << back;
  // A body that already faces forward is left as it is.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix same, ClipHeadingRotated(CanonicalSkeleton(), Body(), 1));
  EXPECT_TRUE(same.isApprox(Body(), 1e-6f));
}

TEST(BodyFeaturesTest, JointsAndErrors) {
  // On the canonical skeleton: every canonical joint (the hips are among them).
  EXPECT_EQ(BodyFeatureJoints(CanonicalSkeleton()).size(), static_cast<size_t>(19));
  EXPECT_THAT(EffectorSpeeds(CanonicalSkeleton(), Body(), 0, 1),
              StatusIs(StatusCode::kInvalidArgument, "body features: frame rate must be positive"));
  EXPECT_THAT(BodyRelations(CanonicalSkeleton(), Body(), 3),
              StatusIs(StatusCode::kInvalidArgument, "up_axis must be 0 (X), 1 (Y) or 2 (Z)"));
  EXPECT_THAT(HandsInBodyFrame(CanonicalSkeleton(), PoseMatrix::Zero(2, 6), 1),
              StatusIs(StatusCode::kInvalidArgument, "positions have 6 columns"));
  EXPECT_THAT(BodyRelations(CanonicalSkeleton(), PoseMatrix::Zero(0, 57), 1),
              StatusIs(StatusCode::kInvalidArgument, "the motion has 0 frames"));
  // A rig no table maps: NotFound from the canonical mapping.
  Skeleton odd;
  odd.joints.push_back(Joint{"Hips", -1, {0, 0, 0}, {}, false});
  odd.joints.push_back(Joint{"UpperLeg_L", 0, {1, 0, 0}, {}, false});
  odd.joints.push_back(Joint{"UpperLeg_R", 0, {-1, 0, 0}, {}, false});
  EXPECT_THAT(BodyRelations(odd, PoseMatrix::Zero(2, 9), 1),
              StatusIs(StatusCode::kNotFound, "body features: canonical skeleton"));
  // Heading functions need a hip or shoulder pair.
  Skeleton bare;
  bare.joints.push_back(Joint{"Hips", -1, {0, 0, 0}, {}, false});
  EXPECT_THAT(ClipHeadingRotated(bare, PoseMatrix::Zero(2, 3), 1),
              StatusIs(StatusCode::kInvalidArgument, "a left and a right hip or shoulder"));
}

}  // namespace
}  // namespace mocapdb::engine
