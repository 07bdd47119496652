// Tests for engine/normalize.h: exact values on hand-made poses, invariances on random motions
// (translation, rotation about the up axis, scale), exact linear resampling, errors.
#include "engine/normalize.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

constexpr float kTolerance = 1e-4f;

// joint_Root (static) -> Hips -> {UpperLeg_L, UpperLeg_R, Spine -> Head}.
Skeleton TestSkeleton() {
  Skeleton s;
  const std::vector<std::pair<std::string, int>> joints = {{"joint_Root", -1}, {"Hips", 0},
                                                           {"UpperLeg_L", 1},  {"UpperLeg_R", 1},
                                                           {"Spine", 1},       {"Head", 4}};
  for (const auto& [name, parent] : joints)
    s.joints.push_back(Joint{name, parent, {1, 1, 1}, {}, false});
  return s;
}

std::vector<int> AllJoints(const Skeleton& s) {
  std::vector<int> j(s.joint_count());
  std::iota(j.begin(), j.end(), 0);
  return j;
}

PoseMatrix RandomPoses(int frames, int joints, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  PoseMatrix p(frames, 3 * joints);
  for (Eigen::Index i = 0; i < p.size(); ++i) p.data()[i] = u(rng);
  return p;
}

// Rotates every joint of every frame by `angle` about `up` through the origin.
PoseMatrix RotatedAbout(const PoseMatrix& p, int up, float angle) {
  const int a = (up + 1) % 3;
  const int b = (up + 2) % 3;
  PoseMatrix out = p;
  const float c = std::cos(angle);
  const float s = std::sin(angle);
  for (Eigen::Index f = 0; f < p.rows(); ++f) {
    for (Eigen::Index j = 0; j < p.cols() / 3; ++j) {
      out(f, 3 * j + a) = c * p(f, 3 * j + a) - s * p(f, 3 * j + b);
      out(f, 3 * j + b) = s * p(f, 3 * j + a) + c * p(f, 3 * j + b);
    }
  }
  return out;
}

TEST(NormalizeTest, RootRelativeSubtractsThePelvisNotTheFileRoot) {
  const Skeleton s = TestSkeleton();
  PoseMatrix p = PoseMatrix::Zero(1, 18);
  p.row(0).segment<3>(3) << 1, 2, 3;   // Hips
  p.row(0).segment<3>(15) << 4, 6, 8;  // Head
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix out, Normalize(s, p, 30, {1, 5, 0}, NormalizeOptions{}));
  ASSERT_EQ(out.rows(), 1);
  ASSERT_EQ(out.cols(), 9);
  EXPECT_EQ(out.row(0).segment<3>(0), Eigen::RowVector3f(0, 0, 0));
  EXPECT_EQ(out.row(0).segment<3>(3), Eigen::RowVector3f(3, 4, 5));
  EXPECT_EQ(out.row(0).segment<3>(6), Eigen::RowVector3f(-1, -2, -3));
  NormalizeOptions world;
  world.root_relative = false;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix raw, Normalize(s, p, 30, {5}, world));
  EXPECT_EQ(raw.row(0), Eigen::RowVector3f(4, 6, 8));
}

TEST(NormalizeTest, RootRelativeIgnoresTranslation) {
  const Skeleton s = TestSkeleton();
  const PoseMatrix p = RandomPoses(40, 6, 1);
  PoseMatrix moved = p;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-50, 50);
  for (Eigen::Index f = 0; f < p.rows(); ++f) {  // a different translation in every frame
    const Eigen::RowVector3f t(u(rng), u(rng), u(rng));
    for (int j = 0; j < 6; ++j) moved.row(f).segment<3>(3 * j) += t;
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix a, Normalize(s, p, 30, AllJoints(s), {}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix b, Normalize(s, moved, 30, AllJoints(s), {}));
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), kTolerance);
  EXPECT_EQ(a.middleCols<3>(3).cwiseAbs().maxCoeff(), 0.0f);  // the pelvis is 0
}

TEST(NormalizeTest, FaceForwardTurnsTheHipsToFacePlusZ) {
  const Skeleton s = TestSkeleton();
  PoseMatrix p = PoseMatrix::Zero(1, 18);
  p.row(0).segment<3>(6) << -1, 0, 0;  // left hip at -X: faces -Z
  p.row(0).segment<3>(9) << 1, 0, 0;   // right hip
  p.row(0).segment<3>(15) << 0, 2, 1;  // head, leaning forward (-Z is forward, so +Z is back)
  NormalizeOptions o;
  o.face_forward = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix out, Normalize(s, p, 30, {2, 3, 5}, o));
  EXPECT_NEAR(out(0, 0), 1, 1e-6);  // left hip now at +X
  EXPECT_NEAR(out(0, 2), 0, 1e-6);
  EXPECT_NEAR(out(0, 3), -1, 1e-6);
  EXPECT_NEAR(out(0, 6), 0, 1e-6);
  EXPECT_NEAR(out(0, 7), 2, 1e-6);
  EXPECT_NEAR(out(0, 8), -1, 1e-6);
}

TEST(NormalizeTest, FaceForwardIgnoresRotationAboutTheUpAxis) {
  const Skeleton s = TestSkeleton();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> angle(-3.14159f, 3.14159f);
  for (int up = 0; up < 3; ++up) {
    NormalizeOptions o;
    o.face_forward = true;
    o.up_axis = up;
    const PoseMatrix p = RandomPoses(25, 6, 10 + up);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix base, Normalize(s, p, 30, AllJoints(s), o));
    for (int trial = 0; trial < 5; ++trial) {
      const float a = angle(rng);
      MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix turned,
                                   Normalize(s, RotatedAbout(p, up, a), 30, AllJoints(s), o));
      EXPECT_LT((base - turned).cwiseAbs().maxCoeff(), kTolerance) << "up " << up << " angle " << a;
    }
    // Without face_forward the rotation shows.
    o.face_forward = false;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix x, Normalize(s, p, 30, AllJoints(s), o));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix y,
                                 Normalize(s, RotatedAbout(p, up, 1.0f), 30, AllJoints(s), o));
    EXPECT_GT((x - y).cwiseAbs().maxCoeff(), 0.1f);
  }
}

TEST(NormalizeTest, BodyScaleDividesByTheHeightAndIgnoresScale) {
  const Skeleton s = TestSkeleton();
  PoseMatrix p = PoseMatrix::Zero(2, 18);
  p.row(0).segment<3>(3) << 0, 1, 0;    // Hips
  p.row(0).segment<3>(6) << 0, 0.5, 0;  // legs lowest
  p.row(0).segment<3>(9) << 0, 0.5, 0;
  p.row(0).segment<3>(12) << 0, 1.5, 0;  // Spine
  p.row(0).segment<3>(15) << 0, 2.5, 0;  // Head highest: height 2 (joint_Root at 0 not counted)
  p.row(1) = p.row(0);
  p.row(1).segment<3>(15) << 0, 3, 0;  // later frames do not change the height
  NormalizeOptions o;
  o.root_relative = false;
  o.body_scale = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix out, Normalize(s, p, 30, {5}, o));
  EXPECT_EQ(out(0, 1), 1.25f);
  EXPECT_EQ(out(1, 1), 1.5f);

  const PoseMatrix r = RandomPoses(30, 6, 4);
  o.root_relative = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix a, Normalize(s, r, 30, AllJoints(s), o));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix b,
                               Normalize(s, PoseMatrix(r * 37.5f), 30, AllJoints(s), o));
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), kTolerance);
}

TEST(NormalizeTest, Resample120To30IsExactOnALinearMotion) {
  const Skeleton s = TestSkeleton();
  PoseMatrix p(121, 18);
  for (int f = 0; f < 121; ++f) {
    for (int c = 0; c < 18; ++c) p(f, c) = 0.25f * c + 0.5f * f;
  }
  NormalizeOptions o;
  o.root_relative = false;
  o.resample_hz = 30;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix out, Normalize(s, p, 120, AllJoints(s), o));
  ASSERT_EQ(out.rows(), 31);
  for (int k = 0; k < 31; ++k) {
    for (int c = 0; c < 18; ++c) ASSERT_EQ(out(k, c), 0.25f * c + 0.5f * (4 * k)) << k << "," << c;
  }
  // 122 frames: the extra source frame does not make a whole 30 Hz frame.
  EXPECT_EQ(Resampled(PoseMatrix::Zero(124, 1), 120, 30).rows(), 31);
  EXPECT_EQ(Resampled(PoseMatrix::Zero(125, 1), 120, 30).rows(), 32);
}

TEST(NormalizeTest, ResampleUpInterpolatesLinearly) {
  PoseMatrix p(3, 2);
  p << 0, 10, 2, 20, 6, 40;
  const PoseMatrix out = Resampled(p, 30, 120);
  ASSERT_EQ(out.rows(), 9);
  const std::vector<float> x = {0, 0.5f, 1, 1.5f, 2, 3, 4, 5, 6};
  for (int k = 0; k < 9; ++k) EXPECT_FLOAT_EQ(out(k, 0), x[k]) << k;
  EXPECT_FLOAT_EQ(out(6, 1), 30);
  EXPECT_EQ(Resampled(p.topRows(1), 30, 120).rows(), 1);
}

TEST(NormalizeTest, Errors) {
  const Skeleton s = TestSkeleton();
  const PoseMatrix p = RandomPoses(3, 6, 5);
  EXPECT_THAT(Normalize(s, PoseMatrix::Zero(3, 15), 30, {0}, {}),
              StatusIs(StatusCode::kInvalidArgument,
                       "normalize: positions have 15 columns, the skeleton's 6 joints need 18"));
  EXPECT_THAT(Normalize(s, PoseMatrix::Zero(0, 18), 30, {0}, {}),
              StatusIs(StatusCode::kInvalidArgument, "the motion has 0 frames"));
  EXPECT_THAT(Normalize(s, p, 0, {0}, {}),
              StatusIs(StatusCode::kInvalidArgument, "frame rate must be positive"));
  EXPECT_THAT(Normalize(s, p, 30, {6}, {}),
              StatusIs(StatusCode::kInvalidArgument, "joint index 6 is outside 0..5"));
  NormalizeOptions bad_axis;
  bad_axis.up_axis = 3;
  EXPECT_THAT(
      Normalize(s, p, 30, {0}, bad_axis),
      StatusIs(StatusCode::kInvalidArgument, "up_axis must be 0 (X), 1 (Y) or 2 (Z), not 3"));
  NormalizeOptions bad_rate;
  bad_rate.resample_hz = -1;
  EXPECT_THAT(Normalize(s, p, 30, {0}, bad_rate),
              StatusIs(StatusCode::kInvalidArgument, "resample_hz must be 0 or a positive rate"));
  NormalizeOptions scale;
  scale.body_scale = true;
  EXPECT_THAT(Normalize(s, PoseMatrix::Zero(3, 18), 30, {0}, scale),
              StatusIs(StatusCode::kInvalidArgument, "body_scale: the body's height"));
  Skeleton no_hips;
  no_hips.joints = {Joint{"Hips", -1, {0, 0, 0}, {}, false},
                    Joint{"Head", 0, {0, 1, 0}, {}, false}};
  NormalizeOptions face;
  face.face_forward = true;
  EXPECT_THAT(Normalize(no_hips, PoseMatrix::Zero(2, 6), 30, {0}, face),
              StatusIs(StatusCode::kInvalidArgument,
                       "face_forward needs a left and a right hip or shoulder joint"));
}

// A body facing +Z (left hip at +X, Y up) whose pelvis moves `step` per frame.
PoseMatrix MovingBody(int frames, const Eigen::Vector3f& step) {
  PoseMatrix p(frames, 18);
  for (int f = 0; f < frames; ++f) {
    const Eigen::Vector3f hips = f * step + Eigen::Vector3f(0, 1, 0);
    const Eigen::Vector3f at[6] = {Eigen::Vector3f::Zero(),
                                   hips,
                                   hips + Eigen::Vector3f(0.2f, 0, 0),
                                   hips + Eigen::Vector3f(-0.2f, 0, 0),
                                   hips + Eigen::Vector3f(0, 0.3f, 0),
                                   hips + Eigen::Vector3f(0, 0.6f, 0)};
    for (int j = 0; j < 6; ++j) p.row(f).segment<3>(3 * j) = at[j].transpose();
  }
  return p;
}

TEST(RootVelocityTest, ForwardLeftAndUpInTheBodysFrame) {
  const Skeleton s = TestSkeleton();
  // 0.1 per frame along +Z (forward) at 30 Hz: 3 units/s forward; frame 0 repeats frame 1.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix v,
                               RootVelocityInHeadingFrame(s, MovingBody(4, {0, 0, 0.1f}), 30, 1));
  ASSERT_EQ(v.rows(), 4);
  ASSERT_EQ(v.cols(), 3);
  for (int f = 0; f < 4; ++f) {
    EXPECT_NEAR(v(f, 0), 3.0f, kTolerance) << f;
    EXPECT_NEAR(v(f, 1), 0.0f, kTolerance) << f;
    EXPECT_NEAR(v(f, 2), 0.0f, kTolerance) << f;
  }
  // Sideways to the left hip (+X) and up.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      v, RootVelocityInHeadingFrame(s, MovingBody(3, {0.1f, 0.05f, 0}), 10, 1));
  EXPECT_NEAR(v(2, 0), 0.0f, kTolerance);
  EXPECT_NEAR(v(2, 1), 1.0f, kTolerance);
  EXPECT_NEAR(v(2, 2), 0.5f, kTolerance);
  // One frame: no motion.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(v, RootVelocityInHeadingFrame(s, MovingBody(1, {1, 0, 0}), 30, 1));
  EXPECT_EQ(v, PoseMatrix::Zero(1, 3));
}

TEST(RootVelocityTest, InvariantToTurningAndMovingTheWholeMotion) {
  const Skeleton s = TestSkeleton();
  PoseMatrix p = RandomPoses(12, 6, 3);
  p.leftCols(3).setZero();  // the static file ROOT
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix base, RootVelocityInHeadingFrame(s, p, 30, 1));
  PoseMatrix moved = RotatedAbout(p, 1, 1.1f);
  for (Eigen::Index j = 1; j < 6; ++j) {
    moved.middleCols(3 * j, 3).rowwise() += Eigen::RowVector3f(5, -2, 7);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PoseMatrix turned, RootVelocityInHeadingFrame(s, moved, 30, 1));
  EXPECT_TRUE(turned.isApprox(base, 1e-4f)) << turned << "\n" << base;
}

TEST(RootVelocityTest, Errors) {
  Skeleton no_sides;
  no_sides.joints.push_back(Joint{"Hips", -1, {0, 0, 0}, {}, false});
  no_sides.joints.push_back(Joint{"Head", 0, {0, 1, 0}, {}, false});
  EXPECT_THAT(RootVelocityInHeadingFrame(no_sides, PoseMatrix::Zero(2, 6), 30, 1),
              StatusIs(StatusCode::kInvalidArgument,
                       "normalize: the root trajectory needs a left and a right hip"));
  const Skeleton s = TestSkeleton();
  EXPECT_THAT(RootVelocityInHeadingFrame(s, PoseMatrix::Zero(2, 6), 30, 1),
              StatusIs(StatusCode::kInvalidArgument, "positions have 6 columns"));
  EXPECT_THAT(RootVelocityInHeadingFrame(s, PoseMatrix::Zero(0, 18), 30, 1),
              StatusIs(StatusCode::kInvalidArgument, "0 frames"));
  EXPECT_THAT(RootVelocityInHeadingFrame(s, PoseMatrix::Zero(2, 18), 0, 1),
              StatusIs(StatusCode::kInvalidArgument, "frame rate must be positive"));
  EXPECT_THAT(RootVelocityInHeadingFrame(s, PoseMatrix::Zero(2, 18), 30, 3),
              StatusIs(StatusCode::kInvalidArgument, "up_axis must be 0"));
}

}  // namespace
}  // namespace mocapdb::engine
