// Tests of importers/fbx_binary.h on binary FBX written byte by byte here, as assimp 5.2.5's
// writer lays it out (no nested-block sentinels): the exact bytes of the completed file (the
// sentinels after a node's children, after an object and after a node without properties, the
// end offsets, the footer), the time mode set from the frame rate, a file that already has its
// sentinels, and malformed input. The assimp and Blender round trips of real exports are in
// tests/cli/scene_export_test.cc.
#include "importers/fbx_binary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::mocapdb::testing::StatusIs;

const std::string kHeader("Kaydara FBX Binary  \0\x1a\0\x4c\x1d\0\0", 27);  // version 7500
const std::string kSentinel(25, '\0');

std::string U64(uint64_t v) {
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[i] = static_cast<char>(v >> (8 * i));
  return s;
}

std::string Int32Property(int32_t v) {
  std::string s = "I";
  s.append(reinterpret_cast<const char*>(&v), 4);
  return s;
}

std::string StringProperty(const std::string& v) {
  std::string s = "S";
  const uint32_t n = static_cast<uint32_t>(v.size());
  s.append(reinterpret_cast<const char*>(&n), 4);
  return s + v;
}

std::string DoubleProperty(double v) {
  std::string s = "D";
  s.append(reinterpret_cast<const char*>(&v), 8);
  return s;
}

// A node record at byte `at` of the file: children are already laid out from the byte after the
// properties; `sentinel` appends the all-zero record after them.
std::string Node(size_t at, const std::string& name, int count, const std::string& properties,
                 const std::string& children = "", bool sentinel = false) {
  const size_t size = 25 + name.size() + properties.size() + children.size() + (sentinel ? 25 : 0);
  return U64(at + size) + U64(count) + U64(properties.size()) + static_cast<char>(name.size()) +
         name + properties + children + (sentinel ? kSentinel : "");
}

std::string Footer(size_t at) {
  std::string f("\xfa\xbc\xab\x09\xd0\xc8\xd4\x66\xb1\x76\xfb\x83\x1c\xf7\x26\x7e", 16);
  const size_t padding = 16 - (at + 16) % 16;
  f += std::string(padding, '\0') + std::string("\x4c\x1d\0\0", 4) + std::string(120, '\0');
  return f + std::string("\xf8\x5a\x8c\x6a\xde\xf5\xd9\x7e\xec\xe9\x0c\xe3\x75\x8f\x29\x0b", 16);
}

// Top-level "A" (one int, child "B" with one int) and "Objects" (no properties, child
// "Model" with one int and no children), without sentinels, then assimp's top-level one and
// its footer (copied as is: the output's footer is written anew).
struct Sample {
  std::string assimp, completed;
};

Sample MakeSample(bool with_sentinels) {
  Sample s;
  for (const bool complete : {false, true}) {
    const bool sentinels = complete || with_sentinels;
    std::string out = kHeader;
    const std::string b = Node(out.size() + 25 + 1 + 5, "B", 1, Int32Property(2));
    out += Node(out.size(), "A", 1, Int32Property(1), b, sentinels);
    const size_t objects_at = out.size();
    const size_t model_at = objects_at + 25 + 7;
    const std::string model = Node(model_at, "Model", 1, Int32Property(3), "", sentinels);
    out += Node(objects_at, "Objects", 0, "", model, sentinels);
    out += kSentinel;
    out += Footer(out.size());
    (complete ? s.completed : s.assimp) = out;
  }
  return s;
}

TEST(FbxBinaryTest, SentinelsEndOffsetsAndFooterAreWritten) {
  const Sample sample = MakeSample(false);
  ASSERT_NE(sample.assimp, sample.completed);
  const Result<std::string> got = CompleteAssimpBinaryFbx(sample.assimp);
  ASSERT_TRUE(got.ok()) << got.status().message();
  EXPECT_EQ(got->size(), sample.completed.size());
  EXPECT_EQ(*got, sample.completed);
}

TEST(FbxBinaryTest, AFileWithItsSentinelsKeepsItsTree) {
  const Sample sample = MakeSample(true);
  EXPECT_EQ(sample.assimp, sample.completed);
  const Result<std::string> got = CompleteAssimpBinaryFbx(sample.assimp);
  ASSERT_TRUE(got.ok()) << got.status().message();
  EXPECT_EQ(*got, sample.completed);
}

TEST(FbxBinaryTest, TheFrameRateSetsTimeModeAndCustomFrameRate) {
  for (const auto& [rate, mode] : std::vector<std::pair<double, int32_t>>{
           {30, 6}, {120, 1}, {24, 11}, {60, 3}, {29.97, 14}, {144, 14}}) {
    SCOPED_TRACE(rate);
    // GlobalSettings { Properties70 { P "TimeMode" ... I:11; P "CustomFrameRate" ... D:-1 } }
    const auto build = [](int32_t time_mode, double custom, bool complete) {
      const std::string p1 = StringProperty("TimeMode") + StringProperty("enum") +
                             StringProperty("") + StringProperty("") + Int32Property(time_mode);
      const std::string p2 = StringProperty("CustomFrameRate") + StringProperty("double") +
                             StringProperty("Number") + StringProperty("") + DoubleProperty(custom);
      std::string out = kHeader;
      const size_t settings_at = out.size();
      const size_t group_at = settings_at + 25 + 14;
      const size_t p1_at = group_at + 25 + 12;
      const std::string n1 = Node(p1_at, "P", 5, p1);
      const std::string n2 = Node(p1_at + n1.size(), "P", 5, p2);
      const std::string group = Node(group_at, "Properties70", 0, "", n1 + n2, complete);
      out += Node(settings_at, "GlobalSettings", 0, "", group, complete);
      out += kSentinel;
      return out + Footer(out.size());
    };
    const Result<std::string> got = CompleteAssimpBinaryFbx(build(11, -1, false), rate);
    ASSERT_TRUE(got.ok()) << got.status().message();
    EXPECT_EQ(*got, build(mode, rate, true));
  }
}

TEST(FbxBinaryTest, MalformedInputIsAnInternalErrorNamingTheByte) {
  EXPECT_THAT(
      CompleteAssimpBinaryFbx("; FBX 7.5.0 project file"),
      StatusIs(StatusCode::kInternal, "assimp's binary FBX: no binary FBX header at byte 0"));
  std::string past_end = kHeader + U64(1000) + U64(0) + U64(0) + std::string(1, '\x01') + "A";
  EXPECT_THAT(CompleteAssimpBinaryFbx(past_end),
              StatusIs(StatusCode::kInternal,
                       "assimp's binary FBX: an end offset outside its parent or before its "
                       "properties at byte 27"));
  EXPECT_THAT(CompleteAssimpBinaryFbx(kHeader + U64(60)),
              StatusIs(StatusCode::kInternal, "a node record cut short at byte 27"));
  // A record whose properties claim more bytes than the node holds.
  const std::string node =
      U64(27 + 26 + 5) + U64(1) + U64(100) + std::string(1, '\x01') + "A" + Int32Property(1);
  EXPECT_THAT(CompleteAssimpBinaryFbx(kHeader + node + kSentinel),
              StatusIs(StatusCode::kInternal, "before its properties at byte 27"));
  // Nesting deeper than 64: each node holds the next.
  std::string deep;
  const int depth = 70;
  const size_t end = kHeader.size() + depth * 26;  // every record 26 bytes, all ending there
  for (int d = depth - 1; d >= 0; --d) {
    deep = U64(end) + U64(0) + U64(0) + std::string(1, '\x01') + "N" + deep;
  }
  EXPECT_THAT(CompleteAssimpBinaryFbx(kHeader + deep + kSentinel),
              StatusIs(StatusCode::kInternal, "nesting deeper than 64"));
}

}  // namespace
}  // namespace mocapdb
