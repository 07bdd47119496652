// Tests for cli/demo_motions.h: the demo set is valid BVH, labelled, deterministic, and its
// movements are really different from each other.
#include "cli/demo_motions.h"

#include <gtest/gtest.h>

#include <set>

#include "importers/bvh_reader.h"
#include "importers/bvh_writer.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::cli {
namespace {

TEST(DemoMotionsTest, CountsAndNames) {
  const std::vector<DemoMotion> motions = MakeDemoMotions(1, 2);
  ASSERT_EQ(motions.size(), 4u * 4u * 2u);
  std::set<std::string> names;
  for (const DemoMotion& d : motions) {
    names.insert(d.motion.name);
    EXPECT_EQ(d.motion.name, "demo_" + d.content + "_" + d.style + "_00" + std::to_string(d.take));
    EXPECT_GE(d.motion.frame_count, 90);
    EXPECT_LE(d.motion.frame_count, 120);
    EXPECT_EQ(d.motion.positions.rows(), d.motion.frame_count);
    EXPECT_TRUE(d.motion.positions.allFinite());
  }
  EXPECT_EQ(names.size(), motions.size());
}

TEST(DemoMotionsTest, Deterministic) {
  const auto a = MakeDemoMotions(7, 1);
  const auto b = MakeDemoMotions(7, 1);
  const auto c = MakeDemoMotions(8, 1);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].motion.channels, b[i].motion.channels);
  EXPECT_NE(a[0].motion.channels, c[0].motion.channels);
}

TEST(DemoMotionsTest, RoundTripsThroughBvh) {
  for (const DemoMotion& d : MakeDemoMotions(3, 1)) {
    const std::string text = WriteBvh(d.motion, 0, d.motion.frame_count - 1);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion back, ParseBvh(text, d.motion.name + ".bvh"));
    ASSERT_EQ(back.frame_count, d.motion.frame_count);
    ASSERT_EQ(back.positions.cols(), d.motion.positions.cols());
    EXPECT_LT((back.positions - d.motion.positions).cwiseAbs().maxCoeff(), 1e-2) << d.motion.name;
  }
}

// Plausible bodies: feet near the floor, head at adult height, walks move forward.
TEST(DemoMotionsTest, PlausibleBodies) {
  for (const DemoMotion& d : MakeDemoMotions(5, 1)) {
    const Motion& m = d.motion;
    const int head = m.skeleton.FindJoint("Head_End");
    const int toe = m.skeleton.FindJoint("LeftToe_End");
    const int hips = m.skeleton.FindJoint("Hips");
    ASSERT_GE(head, 0);
    ASSERT_GE(toe, 0);
    const float head_y = m.positions.col(3 * head + 1).maxCoeff();
    EXPECT_GT(head_y, 120.f) << m.name;
    EXPECT_LT(head_y, 175.f) << m.name;
    EXPECT_LT(m.positions.col(3 * toe + 1).minCoeff(), 15.f) << m.name;
    EXPECT_GT(m.positions.col(3 * toe + 1).minCoeff(), -10.f) << m.name;
    const float travel =
        m.positions(m.frame_count - 1, 3 * hips + 2) - m.positions(0, 3 * hips + 2);
    if (d.content == "walk") {
      EXPECT_GT(travel, 150.f) << m.name;
    } else {
      EXPECT_NEAR(travel, 0.f, 1.f) << m.name;
    }
  }
}

// Different movements differ more than different takes of one movement (mean pose distance of
// hands and feet relative to the hips).
TEST(DemoMotionsTest, MovementsAreDistinct) {
  const auto motions = MakeDemoMotions(2, 2);
  auto mean_pose = [](const Motion& m) {
    Eigen::RowVectorXf mean = m.positions.colwise().mean();
    const int hips = m.skeleton.FindJoint("Hips");
    for (int j = 0; j < m.joint_count(); ++j) {
      for (int a = 0; a < 3; ++a) mean(3 * j + a) -= mean(3 * hips + a);
    }
    return mean;
  };
  double same = 0, different = 0;
  int n_same = 0, n_different = 0;
  for (size_t i = 0; i < motions.size(); ++i) {
    for (size_t k = i + 1; k < motions.size(); ++k) {
      if (motions[i].style != "normal" || motions[k].style != "normal") continue;
      const double dist = (mean_pose(motions[i].motion) - mean_pose(motions[k].motion)).norm();
      if (motions[i].content == motions[k].content) {
        same += dist;
        ++n_same;
      } else {
        different += dist;
        ++n_different;
      }
    }
  }
  ASSERT_GT(n_same, 0);
  ASSERT_GT(n_different, 0);
  EXPECT_GT(different / n_different, 3 * same / n_same);
}

}  // namespace
}  // namespace mocapdb::cli
