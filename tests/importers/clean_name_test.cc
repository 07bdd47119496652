// Tests of importers/clean_name.h: exact bytes for each rule, and names made clean by
// ParseMotion (issue 24: a C3D label with non-UTF-8 bytes ended a whole import).
#include "importers/clean_name.h"

#include <gtest/gtest.h>

#include <string>

namespace mocapdb {
namespace {

TEST(CleanNameTest, CleanTextIsUnchanged) {
  EXPECT_EQ(CleanName("LASI"), "LASI");
  EXPECT_EQ(CleanName(""), "");
  EXPECT_EQ(CleanName("H\xC3\xBC"
                      "fte \xE2\x82\xAC \xF0\x9F\x98\x80"),
            "H\xC3\xBC"
            "fte \xE2\x82\xAC \xF0\x9F\x98\x80");
}

TEST(CleanNameTest, InvalidBytesAreReadAsLatin1) {
  EXPECT_EQ(CleanName("H\xFC"
                      "fte"),
            "H\xC3\xBC"
            "fte");  // Latin-1 "Hüfte"
  EXPECT_EQ(CleanName("\xFF"), "\xC3\xBF");
  EXPECT_EQ(CleanName("\xC3"), "\xC3\x83");                          // a lead byte at the end
  EXPECT_EQ(CleanName("\xC0\xAF"), "\xC3\x80\xC2\xAF");              // overlong '/'
  EXPECT_EQ(CleanName("\xED\xA0\x80"), "\xC3\xAD\xC2\xA0\xC2\x80");  // a surrogate
  EXPECT_EQ(CleanName("\xF4\x90\x80\x80"), "\xC3\xB4\xC2\x90\xC2\x80\xC2\x80");  // > U+10FFFF
}

TEST(CleanNameTest, ControlCharactersBecomeQuestionMarks) {
  EXPECT_EQ(CleanName(std::string("a\0b", 3)), "a?b");
  EXPECT_EQ(CleanName("\x1B[31mred\x7F"), "?[31mred?");
}

TEST(CleanNameTest, MotionNamesStayUnique) {
  Motion m;
  m.name = "take\xE9";
  for (const char* name : {"M\xE9", "M\xC3\xA9", "N"}) {
    Joint joint;
    joint.name = name;
    m.skeleton.joints.push_back(joint);
  }
  m.labels = {{"k\x01", "v\xFF"}};
  CleanNames(&m);
  EXPECT_EQ(m.name, "take\xC3\xA9");
  EXPECT_EQ(m.skeleton.joints[0].name, "M\xC3\xA9");
  EXPECT_EQ(m.skeleton.joints[1].name, "M\xC3\xA9_2");
  EXPECT_EQ(m.skeleton.joints[2].name, "N");
  EXPECT_EQ(m.labels, (Labels{{"k?", "v\xC3\xBF"}}));
}

}  // namespace
}  // namespace mocapdb
