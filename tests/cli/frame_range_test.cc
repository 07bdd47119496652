// Tests for cli/frame_range.h.
#include "cli/frame_range.h"

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace mocapdb::cli {
namespace {

using testing::StatusIs;

TEST(FrameRangeTest, Forms) {
  EXPECT_EQ(*ParseFrameRange("", 10), std::make_pair(0, 9));
  EXPECT_EQ(*ParseFrameRange("2:5", 10), std::make_pair(2, 5));
  EXPECT_EQ(*ParseFrameRange("3:", 10), std::make_pair(3, 9));
  EXPECT_EQ(*ParseFrameRange(":4", 10), std::make_pair(0, 4));
  EXPECT_EQ(*ParseFrameRange("7", 10), std::make_pair(7, 7));
  EXPECT_EQ(*ParseFrameRange(":", 10), std::make_pair(0, 9));
}

TEST(FrameRangeTest, Errors) {
  EXPECT_THAT(ParseFrameRange("5:2", 10),
              StatusIs(StatusCode::kInvalidArgument, "--frames 5:2: the range is empty (B < A)"));
  EXPECT_THAT(ParseFrameRange("0:10", 10),
              StatusIs(StatusCode::kInvalidArgument, "--frames 0:10: the motion has frames 0:9"));
  EXPECT_THAT(ParseFrameRange("a:3", 10),
              StatusIs(StatusCode::kInvalidArgument, "expected A:B with 0-based frame numbers"));
  EXPECT_THAT(ParseFrameRange("-1:3", 10), StatusIs(StatusCode::kInvalidArgument, "expected A:B"));
  EXPECT_THAT(ParseFrameRange("1:2", 0),
              StatusIs(StatusCode::kInvalidArgument, "the motion has no frames"));
}

}  // namespace
}  // namespace mocapdb::cli
