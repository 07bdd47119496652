// Tests for cli/output.h.
#include "cli/output.h"

#include <gtest/gtest.h>

namespace mocapdb::cli {
namespace {

TEST(TableTest, PadsAndRightAligns) {
  Table t({"id", "name", "frames"}, {0, 2});
  t.AddRow({"1", "walk", "195"});
  t.AddRow({"12", "a-much-longer-name", "7"});
  EXPECT_EQ(t.Render(),
            "id  name                frames\n"
            " 1  walk                   195\n"
            "12  a-much-longer-name       7\n");
}

TEST(FormatTest, Numbers) {
  EXPECT_EQ(FormatNumber(6.5, 3), "6.5");
  EXPECT_EQ(FormatNumber(30.0, 2), "30");
  EXPECT_EQ(FormatNumber(0.1234567, 3), "0.123");
  EXPECT_EQ(FormatNumber(-0.0001, 3), "0");
}

TEST(FormatTest, Labels) {
  EXPECT_EQ(FormatLabels({{"style", "sad"}, {"content", "walk"}}), "content=walk style=sad");
  EXPECT_EQ(FormatLabels({}), "");
}

}  // namespace
}  // namespace mocapdb::cli
