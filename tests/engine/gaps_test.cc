// Tests of engine/gaps.h and of the gap policy in engine::Prepare: exact fills on hand-checked
// columns, errors naming the joint, linear signals recovered exactly from generated gaps, and
// the real Bandai walk with a hole punched into it.
#include "engine/gaps.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <random>

#include "engine/prepare.h"
#include "importers/motion_files.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

const std::filesystem::path kData = MOCAPDB_SHARED_DATA;

Skeleton Chain(int joints) {
  Skeleton s;
  for (int j = 0; j < joints; ++j) {
    Joint joint;
    joint.name = "M" + std::to_string(j);
    joint.parent = j - 1;
    s.joints.push_back(joint);
  }
  return s;
}

TEST(GapsTest, NamesParseBack) {
  EXPECT_EQ(GapFillName(GapFill::kInterpolate), "interpolate");
  EXPECT_EQ(GapFillName(GapFill::kReject), "reject");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(GapFill g, ParseGapFill("reject"));
  EXPECT_EQ(g, GapFill::kReject);
  EXPECT_THAT(ParseGapFill("zero"),
              StatusIs(StatusCode::kInvalidArgument,
                       "gaps: unknown gap policy 'zero' (expected interpolate or reject)"));
}

TEST(GapsTest, InterpolatesInsideAndHoldsTheEnds) {
  const Skeleton s = Chain(1);
  PoseMatrix p(6, 3);
  // x: NaN 1 NaN NaN 4 NaN; y: complete; z: 10 NaN 20 NaN NaN NaN
  p << NAN, 0, 10, 1, 1, NAN, NAN, 2, 20, NAN, 3, NAN, 4, 4, NAN, NAN, 5, NAN;
  EXPECT_TRUE(HasGaps(p, {0}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int filled, FillGaps(s, {0}, &p));
  EXPECT_EQ(filled, 8);
  PoseMatrix want(6, 3);
  want << 1, 0, 10, 1, 1, 15, 2, 2, 20, 3, 3, 20, 4, 4, 20, 4, 5, 20;
  EXPECT_EQ(p, want);
  EXPECT_FALSE(HasGaps(p, {0}));
}

TEST(GapsTest, OnlySelectedJointsAreFilled) {
  const Skeleton s = Chain(2);
  PoseMatrix p = PoseMatrix::Zero(3, 6);
  p(1, 0) = NAN;
  p(1, 4) = NAN;
  EXPECT_FALSE(HasGaps(p, {}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int filled, FillGaps(s, {1}, &p));
  EXPECT_EQ(filled, 1);
  EXPECT_EQ(p(1, 4), 0.0f);
  EXPECT_TRUE(std::isnan(p(1, 0)));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int none, FillGaps(s, {1}, &p));
  EXPECT_EQ(none, 0);
}

TEST(GapsTest, JointWithoutValidFrameIsAnErrorAndChangesNothing) {
  const Skeleton s = Chain(2);
  PoseMatrix p = PoseMatrix::Zero(4, 6);
  p(2, 0) = NAN;
  p.col(4).setConstant(NAN);
  const PoseMatrix before = p;
  EXPECT_THAT(FillGaps(s, {0, 1}, &p),
              StatusIs(StatusCode::kInvalidArgument,
                       "gaps: joint M1 has no valid frame (all 4 frames are gaps)"));
  EXPECT_TRUE(std::isnan(p(2, 0)));  // joint 0 was not filled either
  EXPECT_EQ(p.col(1), before.col(1));
  EXPECT_THAT(FillGaps(s, {2}, &p),
              StatusIs(StatusCode::kInvalidArgument, "gaps: joint index 2 out of range"));
}

TEST(GapsTest, InfinityIsNotAGap) {
  const Skeleton s = Chain(1);
  PoseMatrix p = PoseMatrix::Zero(3, 3);
  p(1, 1) = INFINITY;
  EXPECT_FALSE(HasGaps(p, {0}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int filled, FillGaps(s, {0}, &p));
  EXPECT_EQ(filled, 0);
  EXPECT_EQ(p(1, 1), INFINITY);
}

// Property: a signal linear in time is recovered exactly (to float rounding) between valid
// frames, and the ends hold the first and last valid values.
TEST(GapsTest, LinearSignalsAreRecoveredFromRandomGaps) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> coef(-5, 5);
  std::bernoulli_distribution gap(0.4);
  const Skeleton s = Chain(3);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 2 + static_cast<int>(rng() % 60);
    PoseMatrix truth(n, 9);
    Eigen::VectorXf a(9), b(9);
    for (int c = 0; c < 9; ++c) {
      a(c) = coef(rng);
      b(c) = coef(rng);
      for (int f = 0; f < n; ++f) truth(f, c) = a(c) + b(c) * static_cast<float>(f);
    }
    PoseMatrix holed = truth;
    for (int c = 0; c < 9; ++c) {
      for (int f = 0; f < n; ++f) {
        if (gap(rng)) holed(f, c) = NAN;
      }
      if (holed.col(c).array().isNaN().all()) holed(n / 2, c) = truth(n / 2, c);
    }
    PoseMatrix filled = holed;
    ASSERT_THAT(FillGaps(s, {0, 1, 2}, &filled), IsOk());
    for (int c = 0; c < 9; ++c) {
      int first = 0;
      while (std::isnan(holed(first, c))) ++first;
      int last = n - 1;
      while (std::isnan(holed(last, c))) --last;
      for (int f = 0; f < n; ++f) {
        const float want = f < first ? truth(first, c) : f > last ? truth(last, c) : truth(f, c);
        ASSERT_NEAR(filled(f, c), want, 1e-3) << "trial " << trial << " col " << c << " f " << f;
      }
    }
  }
}

TEST(GapsTest, PreparePolicies) {
  Skeleton s = Chain(2);
  s.joints[0].name = "Hips";
  PoseMatrix p(4, 6);
  p << 0, 0, 0, 0, 1, 0,  //
      0, 0, 0, NAN, NAN, NAN, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 4, 0;
  PrepareOptions reject = PositionsPreset();
  reject.gaps = GapFill::kReject;
  EXPECT_THAT(Prepare(s, p, 30, reject),
              StatusIs(StatusCode::kInvalidArgument, "prepare: frame 1, joint M1: NaN"));
  PrepareOptions fill = PositionsPreset();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared filled, Prepare(s, p, 30, fill));
  PoseMatrix by_hand = p;
  by_hand.row(1) << 0, 0, 0, 0, 2, 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared want, Prepare(s, by_hand, 30, fill));
  EXPECT_EQ(filled.poses.features, want.poses.features);
  EXPECT_EQ(filled.features.features, want.features.features);
  // A joint that is never seen cannot be filled: named explicitly it is an error; an unselected
  // one does not matter.
  p.col(4).setConstant(NAN);
  PrepareOptions named = fill;
  named.joints.names = {"Hips", "M1"};
  EXPECT_THAT(Prepare(s, p, 30, named),
              StatusIs(StatusCode::kInvalidArgument,
                       "prepare: gaps: joint M1 has no valid frame (all 4 frames are gaps)"));
  named.joints.names = {"Hips"};
  EXPECT_THAT(Prepare(s, p, 30, named), IsOk());
  // Infinity stays an error under either policy.
  by_hand(2, 0) = INFINITY;
  EXPECT_THAT(Prepare(s, by_hand, 30, PositionsPreset()),
              StatusIs(StatusCode::kInvalidArgument, "prepare: frame 2, joint Hips: inf"));
}

// Issue 24: under a joint group, joints that no frame holds (dead markers) are left out as if
// the rig lacked them, named in left_out, with the rig's own indices in joints; a motion with no
// live joint is refused.
TEST(GapsTest, DeadJointsAreLeftOut) {
  Skeleton s = Chain(4);
  s.joints[0].name = "Hips";
  for (Joint& j : s.joints) j.parent = -1;  // a marker set
  PoseMatrix p(3, 12);
  p << 0, 0, 0, NAN, NAN, NAN, 1, 1, 1, NAN, 0, 0,   //
      0, 1, 0, NAN, NAN, NAN, 2, NAN, 2, NAN, 0, 0,  //
      0, 2, 0, NAN, NAN, NAN, 3, 3, 3, NAN, 0, 0;
  EXPECT_EQ(JointsWithoutValidFrame(p), (std::vector<int>{1, 3}));
  const PrepareOptions options = PositionsPreset();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared got, Prepare(s, p, 30, options));
  EXPECT_EQ(got.joints, (std::vector<int>{0, 2}));
  EXPECT_EQ(got.left_out, (std::vector<std::string>{"M1", "M3"}));
  // The same as the rig of the live joints, with M2's gap filled.
  Skeleton live;
  live.joints = {s.joints[0], s.joints[2]};
  PoseMatrix q(3, 6);
  q << 0, 0, 0, 1, 1, 1, 0, 1, 0, 2, 2, 2, 0, 2, 0, 3, 3, 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared want, Prepare(live, q, 30, options));
  EXPECT_EQ(got.poses.features, want.poses.features);
  EXPECT_EQ(got.features.features, want.features.features);
  EXPECT_TRUE(want.left_out.empty());
  // Nothing usable left.
  p.setConstant(NAN);
  EXPECT_THAT(Prepare(s, p, 30, options),
              StatusIs(StatusCode::kInvalidArgument,
                       "prepare: no joint has a valid frame (all 4 joints are gaps in every "
                       "frame)"));
}

// The real walk with every joint missing for 10 frames: preparation succeeds, the frames outside
// the hole are untouched, and the hole is bridged smoothly (measured: see the bound).
TEST(GapsTest, BandaiWalkWithAHole) {
  MOCAPDB_REQUIRE_SHARED_DATA(kData);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      Motion walk, ReadMotionFile(kData / "bandai-namco-1/data/dataset-1_walk_normal_001.bvh"));
  Motion holed = walk;
  holed.positions.middleRows(50, 10).setConstant(NAN);
  PrepareOptions reject;
  reject.gaps = GapFill::kReject;
  EXPECT_THAT(Prepare(holed, reject),
              StatusIs(StatusCode::kInvalidArgument,
                       "dataset-1_walk_normal_001: prepare: frame 50, joint joint_Root: NaN"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared a, Prepare(walk, PrepareOptions{}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared b, Prepare(holed, PrepareOptions{}));
  ASSERT_EQ(a.poses.features.rows(), b.poses.features.rows());
  const int pose_cols = 3 * static_cast<int>(a.joints.size());
  // Root-relative poses outside the hole are the same; inside, within 40 cm of the truth: a
  // third of a second of a 1.3 m/s walk bridged by straight lines (measured max 27.0, on an arm
  // coordinate, which the default preparation weights 2; a zero fill would be off by metres).
  EXPECT_EQ(a.poses.features.topRows(50).leftCols(pose_cols),
            b.poses.features.topRows(50).leftCols(pose_cols));
  const float worst = (a.poses.features.middleRows(50, 10).leftCols(pose_cols) -
                       b.poses.features.middleRows(50, 10).leftCols(pose_cols))
                          .cwiseAbs()
                          .maxCoeff();
  RecordProperty("hole_max_error_cm", std::to_string(worst));
  std::cout << "[ figures ] 10-frame hole in the Bandai walk: max coordinate error " << worst
            << " cm\n";
  EXPECT_LT(worst, 40.0f);
}

// A real marker capture with gaps (C3D sample01, 26 markers at 50 Hz): rejected by kReject,
// prepared after filling by kInterpolate; every filled value lies between the valid values
// around its gap (or equals the held end value).
TEST(GapsTest, RealC3dCaptureWithGaps) {
  const std::filesystem::path file = kData / "samples/c3d/C3DSamples/c3d.org/sample01/Eb015pi.c3d";
  MOCAPDB_REQUIRE_SHARED_DATA(file);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(file));
  const int gaps = static_cast<int>(m.positions.array().isNaN().count());
  ASSERT_GT(gaps, 0);
  PrepareOptions reject = PositionsPreset();
  reject.gaps = GapFill::kReject;
  EXPECT_THAT(Prepare(m, reject), StatusIs(StatusCode::kInvalidArgument, ": NaN"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(m, PositionsPreset()));
  EXPECT_EQ(p.poses.features.rows(), m.frame_count);
  EXPECT_TRUE(p.poses.features.allFinite());

  std::vector<int> all(static_cast<size_t>(m.joint_count()));
  for (int j = 0; j < m.joint_count(); ++j) all[static_cast<size_t>(j)] = j;
  PoseMatrix filled = m.positions;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int count, FillGaps(m.skeleton, all, &filled));
  EXPECT_EQ(count, gaps);
  for (Eigen::Index c = 0; c < filled.cols(); ++c) {
    for (Eigen::Index f = 0; f < filled.rows(); ++f) {
      if (!std::isnan(m.positions(f, c))) {
        ASSERT_EQ(filled(f, c), m.positions(f, c));
        continue;
      }
      Eigen::Index a = f, b = f;
      while (a >= 0 && std::isnan(m.positions(a, c))) --a;
      while (b < filled.rows() && std::isnan(m.positions(b, c))) ++b;
      const float lo = std::min(a >= 0 ? m.positions(a, c) : m.positions(b, c),
                                b < filled.rows() ? m.positions(b, c) : m.positions(a, c));
      const float hi = std::max(a >= 0 ? m.positions(a, c) : m.positions(b, c),
                                b < filled.rows() ? m.positions(b, c) : m.positions(a, c));
      ASSERT_GE(filled(f, c), lo - 1e-3f) << "frame " << f << " column " << c;
      ASSERT_LE(filled(f, c), hi + 1e-3f) << "frame " << f << " column " << c;
    }
  }
  std::cout << "[ figures ] Eb015pi.c3d: " << gaps << " gap values of " << m.positions.size()
            << " filled\n";
}

}  // namespace
}  // namespace mocapdb::engine
