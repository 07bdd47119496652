// Tests for importers/trc_reader.h: exact values and gaps on small hand-written files, every
// error with its line and column, and the real samples (Gait.trc, MOTEK/T.trc, Truncated.trc).
#include "importers/trc_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;
using testing::StatusIs;

const fs::path kTrcDir = fs::path(MOCAPDB_SHARED_DATA) / "samples/c3d/TRCSamples";

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Two markers, three frames; marker B is missing in frame 2.
constexpr const char* kSmall =
    "PathFileType\t4\t(X/Y/Z)\tsmall.trc\r\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\r\n"
    "50.00\t100.00\t3\t2\tmm\t50.00\r\n"
    "Frame#\tTime\tA\t\t\tB\t\t\t\r\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\r\n"
    "\r\n"
    "1\t0.00\t1.5\t2\t-3\t10\t20\t30\r\n"
    "2\t0.02\t4\t5\t6\t\t\t\r\n"
    "3\t0.04\t7\t8\t9e1\t+11\t21\t31\r\n";

TEST(TrcReaderTest, SmallFileExactValuesAndGaps) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseTrc(kSmall, "dir/small.trc"));
  EXPECT_EQ(m.name, "small");
  EXPECT_EQ(m.source, "dir/small.trc");
  EXPECT_EQ(m.format, "trc");
  EXPECT_EQ(m.frame_rate_hz, 50.0);
  EXPECT_EQ(m.frame_count, 3);
  ASSERT_EQ(m.joint_count(), 2);
  EXPECT_EQ(m.skeleton.joints[0].name, "A");
  EXPECT_EQ(m.skeleton.joints[1].name, "B");
  EXPECT_EQ(m.skeleton.joints[1].parent, -1);
  EXPECT_TRUE(m.skeleton.joints[1].channels.empty());
  EXPECT_FALSE(m.skeleton.joints[1].end_site);
  EXPECT_TRUE(m.channels.empty());
  EXPECT_EQ(m.labels.at("units"), "mm");
  ASSERT_EQ(m.positions.rows(), 3);
  ASSERT_EQ(m.positions.cols(), 6);
  EXPECT_FLOAT_EQ(m.positions(0, 0), 1.5f);
  EXPECT_FLOAT_EQ(m.positions(0, 2), -3.0f);
  EXPECT_FLOAT_EQ(m.positions(0, 5), 30.0f);
  EXPECT_FLOAT_EQ(m.positions(1, 1), 5.0f);
  EXPECT_TRUE(std::isnan(m.positions(1, 3)));
  EXPECT_TRUE(std::isnan(m.positions(1, 4)));
  EXPECT_TRUE(std::isnan(m.positions(1, 5)));
  EXPECT_FLOAT_EQ(m.positions(2, 2), 90.0f);
  EXPECT_FLOAT_EQ(m.positions(2, 3), 11.0f);
}

TEST(TrcReaderTest, NamesTrimmedDeduplicatedAndFilled) {
  const std::string text =
      "PathFileType\t4\n"
      "DataRate\tNumFrames\tNumMarkers\n"
      "30\t1\t4\n"
      "Frame#\tTime\t A \t\t\tA\t\t\t\t\t\n"
      "\t\tX1\tY1\tZ1\n"
      "1\t0\t1\t2\t3\t4\t5\t6\t7\t8\t9\t10\t11\t12\t13\t14\t15\n";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseTrc(text, "n.trc"));
  // Four declared, five in the row (the widest row wins); no Units key, no label.
  ASSERT_EQ(m.joint_count(), 5);
  EXPECT_EQ(m.skeleton.joints[0].name, "A");
  EXPECT_EQ(m.skeleton.joints[1].name, "A_2");
  EXPECT_EQ(m.skeleton.joints[2].name, "marker_3");
  EXPECT_EQ(m.skeleton.joints[4].name, "marker_5");
  EXPECT_FLOAT_EQ(m.positions(0, 14), 15.0f);
  EXPECT_TRUE(m.labels.empty());
}

TEST(TrcReaderTest, ErrorsNameLineAndColumn) {
  EXPECT_THAT(ParseTrc("Hello\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.trc:1: expected a first line starting with 'PathFileType'"));
  EXPECT_THAT(ParseTrc("PathFileType\t4\nDataRate\tNumFrames\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:3: expected the header values line"));
  EXPECT_THAT(ParseTrc("PathFileType\nDataRate\tNumFrames\n30\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:3: 1 header values for 2 header keys"));
  EXPECT_THAT(ParseTrc("PathFileType\nDataRate\tNumFrames\n-30\t1\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.trc:3: column 1: DataRate must be a positive number, found '-30'"));
  EXPECT_THAT(ParseTrc("PathFileType\nDataRate\tNumFrames\n30\t1.5\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.trc:3: column 2: NumFrames must be a non-negative integer, found '1.5'"));
  EXPECT_THAT(ParseTrc("PathFileType\nNumFrames\n1\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:2: no DataRate or CameraRate key"));
  EXPECT_THAT(ParseTrc("PathFileType\nDataRate\n30\nTime\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.trc:4: expected the marker names line starting with 'Frame#'"));
  const std::string head = "PathFileType\nDataRate\tNumFrames\n30\t2\nFrame#\tTime\tA\nX\n";
  EXPECT_THAT(ParseTrc(head + "1\t0\t1\tabc\t3\n2\t0\t1\t2\t3\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:6: column 4: malformed number 'abc'"));
  EXPECT_THAT(ParseTrc(head + "1\t0\t1\tnan\t3\n2\t0\t1\t2\t3\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:6: column 4: malformed number 'nan'"));
  EXPECT_THAT(ParseTrc(head + "1\t0\t1\t2\t3\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:7: expected 2 frames, found 1"));
  EXPECT_THAT(ParseTrc(head + "1\t0\t1\t2\t3\n2\t0\t1\t2\t3\n3\t0\t1\t2\t3\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:8: expected 2 frames, found 3"));
  EXPECT_THAT(ParseTrc(head, "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:6: no frames"));
  EXPECT_THAT(ParseTrc("PathFileType\nDataRate\tNumMarkers\n30\t100000000\n", "x.trc"),
              StatusIs(StatusCode::kInvalidArgument, "x.trc:3: NumMarkers 100000000 exceeds"));
}

TEST(TrcReaderTest, HostileShapeIsBoundedByTheText) {
  std::string text = "PathFileType\nDataRate\n30\nFrame#\tTime\tA\nX\n1\t0";
  for (int i = 0; i < 30000; ++i) text += "\t1";
  text += "\n";
  for (int f = 2; f < 50000; ++f) text += "2\t0\n";
  EXPECT_THAT(ParseTrc(text, "w.trc"),
              StatusIs(StatusCode::kInvalidArgument,
                       "w.trc:4: 49999 frames x 10000 markers is more than the text can"));
}

TEST(TrcReaderTest, GaitSample) {
  MOCAPDB_REQUIRE_SHARED_DATA(kTrcDir);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseTrc(Slurp(kTrcDir / "Gait.trc"), "Gait.trc"));
  EXPECT_EQ(m.frame_count, 487);
  EXPECT_EQ(m.frame_rate_hz, 100.0);
  EXPECT_EQ(m.labels.at("units"), "mm");
  // 33 named markers; rows reach 105 markers (unlabelled trajectories).
  ASSERT_EQ(m.joint_count(), 105);
  EXPECT_EQ(m.skeleton.joints[0].name, "R.Shoulder");
  EXPECT_EQ(m.skeleton.joints[32].name, "PX");
  EXPECT_EQ(m.skeleton.joints[33].name, "marker_34");
  // Frame 1: every named marker is a gap, the unlabelled marker 67 is at (4012.05127, ...);
  // frame 194 (row 193) starts with R.Shoulder at 1388.38232.
  EXPECT_TRUE(m.positions.row(0).head(3 * 66).array().isNaN().all());
  EXPECT_FLOAT_EQ(m.positions(0, 3 * 66), 4012.05127f);
  EXPECT_FLOAT_EQ(m.positions(193, 0), 1388.38232f);
  EXPECT_FLOAT_EQ(m.positions(193, 1), 110.73420f);
  EXPECT_FLOAT_EQ(m.positions(193, 2), 1379.49219f);
  const int gaps = static_cast<int>(m.positions.array().isNaN().count());
  EXPECT_GT(gaps, 0);
  EXPECT_LT(gaps, m.positions.size());
}

TEST(TrcReaderTest, MotekTPose) {
  MOCAPDB_REQUIRE_SHARED_DATA(kTrcDir);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseTrc(Slurp(kTrcDir / "MOTEK/T.trc"), "T.trc"));
  EXPECT_EQ(m.frame_count, 89);
  EXPECT_EQ(m.frame_rate_hz, 30.0);
  ASSERT_EQ(m.joint_count(), 41);
  EXPECT_EQ(m.skeleton.joints[0].name, "RFHD");
  EXPECT_EQ(m.skeleton.joints[3].name, "C7");
  EXPECT_FLOAT_EQ(m.positions(0, 0), -336.42437f);
  EXPECT_FLOAT_EQ(m.positions(1, 5), 76.61248f);
  EXPECT_FALSE(m.positions.array().isNaN().any());
  // A T-pose: the head markers sit 1.5-1.7 m above the floor (Y up, mm).
  EXPECT_GT(m.positions(0, 1), 1500.0f);
  EXPECT_LT(m.positions(0, 1), 1700.0f);
}

TEST(TrcReaderTest, TruncatedSampleIsAnErrorNamingTheLine) {
  MOCAPDB_REQUIRE_SHARED_DATA(kTrcDir);
  EXPECT_THAT(
      ParseTrc(Slurp(kTrcDir / "Truncated.trc"), "Truncated.trc"),
      StatusIs(StatusCode::kInvalidArgument, "Truncated.trc:3: expected the header values line"));
}

}  // namespace
}  // namespace mocapdb
