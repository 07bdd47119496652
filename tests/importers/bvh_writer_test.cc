// Tests for importers/bvh_writer.h: the exact text of a tiny motion, frame ranges, and round
// trips ParseBvh -> WriteBvh -> ParseBvh on a mixed-order rig and on a real file.
#include "importers/bvh_writer.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "importers/bvh_reader.h"
#include "importers/motion_files.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

constexpr const char* kMixedRig =
    "HIERARCHY\n"
    "ROOT Hips\n{\n OFFSET 0 0 0\n"
    " CHANNELS 6 Zrotation Xposition Yrotation Yposition Xrotation Zposition\n"
    " JOINT Spine\n {\n  OFFSET 0 12.5 -1\n  CHANNELS 3 Xrotation Zrotation Yrotation\n"
    "  JOINT Head\n  {\n   OFFSET 0 20 0\n   CHANNELS 4 Yrotation Xposition Zrotation Xrotation\n"
    "   End Site\n   {\n    OFFSET 0 9 0.5\n   }\n  }\n }\n"
    " JOINT Leg\n {\n  OFFSET 3 -1 0\n  CHANNELS 2 Yrotation Xrotation\n"
    "  End Site\n  {\n   OFFSET 0 -40 0\n  }\n }\n}\n"
    "MOTION\nFrames: 3\nFrame Time: 0.0333333\n"
    "10 1.5 -20 90 33.3 -7 5 6 7 1 -2 3 4 11 -12\n"
    "-170 2.5 45 91 -60 -8 0.001 -0.002 1e-3 0 0 0 0 0 0\n"
    "179.9 3.5 -89.9 92 0.5 -9 12 -34 56 -1 2.25 -3 4.125 -5 6\n";

void ExpectSamePositions(const Motion& a, const Motion& b, int b_first) {
  ASSERT_EQ(a.positions.cols(), b.positions.cols());
  for (int f = 0; f < a.frame_count; ++f) {
    for (int c = 0; c < a.positions.cols(); ++c) {
      EXPECT_FLOAT_EQ(a.positions(f, c), b.positions(b_first + f, c))
          << "frame " << f << " column " << c;
    }
  }
}

TEST(BvhWriterTest, WritesExactText) {
  const std::string text =
      "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 2 Yposition Zrotation\n"
      " End Site\n {\n  OFFSET 0 1.5 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.04\n"
      "1 -0\n2.5 1e-07\n";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(text, "t.bvh"));
  EXPECT_EQ(WriteBvh(m, 0, 1),
            "HIERARCHY\nROOT R\n{\n\tOFFSET 0 0 0\n\tCHANNELS 2 Yposition Zrotation\n"
            "\tEnd Site\n\t{\n\t\tOFFSET 0 1.5 0\n\t}\n}\nMOTION\nFrames:\t2\nFrame Time:\t0.04\n"
            "1 0\n2.5 1e-07\n");
  EXPECT_EQ(WriteBvh(m, 1, 1).substr(WriteBvh(m, 1, 1).find("MOTION")),
            "MOTION\nFrames:\t1\nFrame Time:\t0.04\n2.5 1e-07\n");
}

TEST(BvhWriterTest, RoundTripOfMixedChannelOrders) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(kMixedRig, "mixed.bvh"));
  const std::string written = WriteBvh(m, 0, m.frame_count - 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion back, ParseBvh(written, "mixed.bvh"));
  EXPECT_EQ(back.frame_count, 3);
  EXPECT_DOUBLE_EQ(back.frame_rate_hz, 30.0);
  EXPECT_EQ(back.channels, m.channels);  // shortest round-trip numbers: bit for bit
  ASSERT_EQ(back.joint_count(), m.joint_count());
  for (int j = 0; j < m.joint_count(); ++j) {
    EXPECT_EQ(back.skeleton.joints[j].name, m.skeleton.joints[j].name);
    EXPECT_EQ(back.skeleton.joints[j].channels, m.skeleton.joints[j].channels);
    EXPECT_EQ(back.skeleton.joints[j].offset, m.skeleton.joints[j].offset);
  }
  ExpectSamePositions(back, m, 0);
}

TEST(BvhWriterTest, RangeRoundTripKeepsThoseFrames) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(kMixedRig, "mixed.bvh"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion back, ParseBvh(WriteBvh(m, 1, 2), "mixed.bvh"));
  EXPECT_EQ(back.frame_count, 2);
  ExpectSamePositions(back, m, 1);
}

TEST(BvhWriterTest, SkeletonNotInDepthFirstOrderIsReordered) {
  // Breadth-first order: root, A, B, A's child. Channels in the stored order.
  Motion m;
  m.frame_rate_hz = 10;
  m.frame_count = 1;
  auto joint = [](std::string name, int parent, std::array<double, 3> offset,
                  std::vector<ChannelType> channels) {
    Joint j;
    j.name = std::move(name);
    j.parent = parent;
    j.offset = offset;
    j.channels = std::move(channels);
    return j;
  };
  m.skeleton.joints = {joint("R", -1, {0, 0, 0}, {ChannelType::kXPosition}),
                       joint("A", 0, {1, 0, 0}, {ChannelType::kZRotation}),
                       joint("B", 0, {0, 1, 0}, {ChannelType::kXRotation}),
                       joint("A1", 1, {1, 0, 0}, {ChannelType::kYRotation})};
  m.channels = {5, 90, 30, 45};  // R.X, A.Z, B.X, A1.Y
  const std::string text = WriteBvh(m, 0, 0);
  EXPECT_NE(text.find("5 90 45 30\n"), std::string::npos) << text;  // R, A, A1, B
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion back, ParseBvh(text, "t.bvh"));
  EXPECT_EQ(back.skeleton.joints[2].name, "A1");
  EXPECT_EQ(back.skeleton.joints[3].name, "B");
}

TEST(BvhWriterTest, RoundTripOfRealFile) {
  const std::filesystem::path path = std::filesystem::path(MOCAPDB_SHARED_DATA) /
                                     "bandai-namco-1/data/dataset-1_walk_normal_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(path);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(path));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion back, ParseBvh(WriteBvh(m, 0, m.frame_count - 1), "w.bvh"));
  EXPECT_EQ(back.frame_count, m.frame_count);
  EXPECT_EQ(back.channels, m.channels);
  EXPECT_EQ(back.frame_rate_hz, m.frame_rate_hz);
  ExpectSamePositions(back, m, 0);
}

}  // namespace
}  // namespace mocapdb
