// Tests for importers/positions_csv.h: the exact text on a small motion, ranges, quoting, gaps.
#include "importers/positions_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "importers/bvh_reader.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

constexpr const char* kRig =
    "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n"
    " End Site\n {\n  OFFSET 0 1.5 0\n }\n}\nMOTION\nFrames: 3\nFrame Time: 0.5\n"
    "1 2 3\n-4 0.25 6\n7 8 9\n";

TEST(PositionsCsvTest, ExactText) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(kRig, "t.bvh"));
  EXPECT_EQ(WritePositionsCsv(m, 0, 2),
            "frame,time_s,Hips_x,Hips_y,Hips_z,Hips_End_x,Hips_End_y,Hips_End_z\n"
            "0,0,1,2,3,1,3.5,3\n"
            "1,0.5,-4,0.25,6,-4,1.75,6\n"
            "2,1,7,8,9,7,9.5,9\n");
}

TEST(PositionsCsvTest, RangeKeepsMotionFrameNumbers) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(kRig, "t.bvh"));
  EXPECT_EQ(WritePositionsCsv(m, 1, 1),
            "frame,time_s,Hips_x,Hips_y,Hips_z,Hips_End_x,Hips_End_y,Hips_End_z\n"
            "1,0.5,-4,0.25,6,-4,1.75,6\n");
}

TEST(PositionsCsvTest, QuotesOddNamesAndLeavesGapsEmpty) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(kRig, "t.bvh"));
  m.skeleton.joints[0].name = "a,\"b\"";
  m.positions(0, 4) = std::numeric_limits<float>::quiet_NaN();
  const std::string csv = WritePositionsCsv(m, 0, 0);
  EXPECT_EQ(csv,
            "frame,time_s,\"a,\"\"b\"\"_x\",\"a,\"\"b\"\"_y\",\"a,\"\"b\"\"_z\",Hips_End_x,"
            "Hips_End_y,Hips_End_z\n0,0,1,2,3,1,,3\n");
}

}  // namespace
}  // namespace mocapdb
