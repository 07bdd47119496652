// Tests for importers/labels.h: pattern matching and its errors, sidecar files with label lists
// found in cfg/ folders, and the Bandai Namco case (content index 6 = "dataset-1_bow" -> "bow").
#include "importers/labels.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::IsOk;
using testing::StatusIs;

std::string PatternError(std::string_view pattern, std::string_view stem) {
  Result<Labels> r = LabelsFromPattern(pattern, stem);
  return r.ok() ? "OK" : std::string(r.status().message());
}

TEST(LabelsFromPatternTest, BandaiNamcoExample) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels l, LabelsFromPattern("{dataset}_{content}_{style}_{take}",
                                                           "dataset-1_walk-back_sad_001"));
  EXPECT_EQ(
      l,
      (Labels{
          {"dataset", "dataset-1"}, {"content", "walk-back"}, {"style", "sad"}, {"take", "001"}}));
}

TEST(LabelsFromPatternTest, LiteralsAtBothEndsAndMultiCharacterSeparators) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels l,
                               LabelsFromPattern("take{take}--{who}.v2", "take07--ann-lee.v2"));
  EXPECT_EQ(l, (Labels{{"take", "07"}, {"who", "ann-lee"}}));
}

TEST(LabelsFromPatternTest, ShortestFieldFirstThenBacktracks) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels a, LabelsFromPattern("{a}_{b}", "x_y_z"));
  EXPECT_EQ(a, (Labels{{"a", "x"}, {"b", "y_z"}}));
  // The shortest {b} ("y") would leave "z_" unmatched: backtracking finds b = "y_z".
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels b, LabelsFromPattern("{a}_{b}_", "x_y_z_"));
  EXPECT_EQ(b, (Labels{{"a", "x"}, {"b", "y_z"}}));
}

TEST(LabelsFromPatternTest, PatternWithoutFields) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels l, LabelsFromPattern("walk", "walk"));
  EXPECT_TRUE(l.empty());
  EXPECT_EQ(PatternError("walk", "walks"),
            "label pattern 'walk': does not match the file name 'walks'");
}

TEST(LabelsFromPatternTest, NoMatch) {
  EXPECT_THAT(LabelsFromPattern("{dataset}_{content}_{style}_{take}", "walk_normal"),
              StatusIs(StatusCode::kInvalidArgument,
                       "label pattern '{dataset}_{content}_{style}_{take}': does not match the "
                       "file name 'walk_normal'"));
  // Fields are never empty.
  EXPECT_EQ(PatternError("{a}_{b}", "_x"),
            "label pattern '{a}_{b}': does not match the file name '_x'");
  EXPECT_EQ(PatternError("{a}_{b}", "x_"),
            "label pattern '{a}_{b}': does not match the file name 'x_'");
  EXPECT_EQ(PatternError("v{a}", "w1"), "label pattern 'v{a}': does not match the file name 'w1'");
}

TEST(LabelsFromPatternTest, MalformedPatterns) {
  EXPECT_EQ(PatternError("", "x"), "label pattern '': the pattern is empty");
  EXPECT_EQ(PatternError("{a}_{b", "x_y"), "label pattern '{a}_{b': unbalanced '{' at character 5");
  EXPECT_EQ(PatternError("{a{b}}", "x"), "label pattern '{a{b}}': unbalanced '{' at character 1");
  EXPECT_EQ(PatternError("a}_{b}", "x_y"), "label pattern 'a}_{b}': unbalanced '}' at character 2");
  EXPECT_EQ(PatternError("{}_x", "a_x"), "label pattern '{}_x': empty field '{}' at character 1");
  EXPECT_EQ(PatternError("{a}{b}", "xy"),
            "label pattern '{a}{b}': fields {a} and {b} have no literal text between them");
  EXPECT_EQ(PatternError("{a}_{a}", "x_y"), "label pattern '{a}_{a}': field {a} appears twice");
}

// A scratch folder per test, removed afterwards.
class SidecarTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("mocapdb_labels_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "set/data/sub");
    fs::create_directories(root_ / "set/cfg");
  }
  void TearDown() override { fs::remove_all(root_); }

  void Write(const fs::path& relative, const std::string& text) {
    std::ofstream(root_ / relative, std::ios::binary) << text;
  }
  std::string ErrorOf(const fs::path& motion, const Labels& known = {}) {
    auto r = ReadSidecarLabels(root_ / motion, known);
    return r.ok() ? "OK" : std::string(r.status().message());
  }

  fs::path root_;
};

TEST_F(SidecarTest, NoSidecarGivesNullopt) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto s, ReadSidecarLabels(root_ / "set/data/walk.bvh", {}));
  EXPECT_FALSE(s.has_value());
}

TEST_F(SidecarTest, IndicesResolveThroughCfgListsAndKnownLabels) {
  Write("set/cfg/content_label.txt", "dataset-1_walk\r\ndataset-1_bow\r\n");
  Write("set/cfg/style_label.txt", "dataset-1_normal\ndataset-1_sad\n");
  Write("set/data/x.json", R"({"content": 1, "style": 1, "take": "007"})");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      auto s, ReadSidecarLabels(root_ / "set/data/x.bvh", {{"content", "bow"}, {"dataset", "d"}}));
  ASSERT_TRUE(s.has_value());
  // content: the known "bow" (the line ends with "_bow"); style: no known label, the line as is.
  EXPECT_EQ(s->labels, (Labels{{"content", "bow"}, {"style", "dataset-1_sad"}, {"take", "007"}}));
  EXPECT_TRUE(s->warnings.empty());
}

TEST_F(SidecarTest, ListTwoFoldersUpIsFoundButNotThree) {
  Write("set/cfg/content_label.txt", "walk\nbow\n");
  Write("set/data/sub/x.json", R"({"content": 0})");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto s, ReadSidecarLabels(root_ / "set/data/sub/x.bvh", {}));
  EXPECT_EQ(s->labels, (Labels{{"content", "walk"}}));
  fs::create_directories(root_ / "set/data/sub/deeper");
  Write("set/data/sub/deeper/y.json", R"({"content": 1})");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto t, ReadSidecarLabels(root_ / "set/data/sub/deeper/y.bvh", {}));
  EXPECT_EQ(t->labels, (Labels{{"content", "1"}}));  // no list found: the index kept as text
  ASSERT_EQ(t->warnings.size(), 1u);
  EXPECT_THAT(t->warnings[0],
              HasSubstr("no label list cfg/content_label.txt found; 'content' kept as 1"));
}

TEST_F(SidecarTest, DisagreementUsesSidecarAndWarns) {
  Write("set/cfg/content_label.txt", "dataset-1_walk\n");
  Write("set/data/x.json", R"({"content": 0, "style": "sad"})");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto s, ReadSidecarLabels(root_ / "set/data/x.bvh",
                                                         {{"content", "bow"}, {"style", "happy"}}));
  EXPECT_EQ(s->labels, (Labels{{"content", "dataset-1_walk"}, {"style", "sad"}}));
  ASSERT_EQ(s->warnings.size(), 2u);
  EXPECT_THAT(s->warnings[0], HasSubstr("'content' is 'dataset-1_walk' (line 1 of "));
  EXPECT_THAT(s->warnings[0], HasSubstr("but the file name says 'bow'; using the sidecar's value"));
  EXPECT_THAT(s->warnings[1], HasSubstr("'style' is 'sad' but the file name says 'happy'"));
}

TEST_F(SidecarTest, OtherValueTypesAreSkippedWithAWarning) {
  Write("set/data/x.json", R"({"score": 1.5, "ok": true, "style": "sad"})");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto s, ReadSidecarLabels(root_ / "set/data/x.bvh", {}));
  EXPECT_EQ(s->labels, (Labels{{"style", "sad"}}));
  ASSERT_EQ(s->warnings.size(), 2u);
  EXPECT_THAT(s->warnings[0],
              HasSubstr("'ok' ignored: a boolean is neither a label nor a label index"));
  EXPECT_THAT(s->warnings[1], HasSubstr("'score' ignored: a number is neither"));
}

TEST_F(SidecarTest, Errors) {
  const std::string json = (root_ / "set/data/x.json").string();
  Write("set/data/x.json", R"({"content": )");
  EXPECT_THAT(ErrorOf("set/data/x.bvh"), HasSubstr(json + ": malformed JSON: "));
  EXPECT_THAT(ReadSidecarLabels(root_ / "set/data/x.bvh", {}),
              StatusIs(StatusCode::kInvalidArgument, "parse error at line 1, column 13"));
  Write("set/data/x.json", "[1, 2]");
  EXPECT_EQ(ErrorOf("set/data/x.bvh"), json + ": expected a JSON object, found array");
  Write("set/cfg/content_label.txt", "a\nb\n");
  Write("set/data/x.json", R"({"content": 2})");
  EXPECT_EQ(ErrorOf("set/data/x.bvh"), json + ": 'content' index 2 is out of range: " +
                                           (root_ / "set/cfg/content_label.txt").string() +
                                           " has 2 lines");
  Write("set/data/x.json", R"({"content": -1})");
  EXPECT_EQ(ErrorOf("set/data/x.bvh"), json + ": 'content' index -1 is out of range (negative)");
}

TEST(SidecarRealDataTest, BandaiNamcoBowGetsTheFileNamesContent) {
  const fs::path motion =
      fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1/data/dataset-1_bow_active_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(motion);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels known, LabelsFromPattern("{dataset}_{content}_{style}_{take}",
                                                               motion.stem().string()));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto s, ReadSidecarLabels(motion, known));
  ASSERT_TRUE(s.has_value());
  // {"content": 6, "style": 11}: line 7 "dataset-1_bow", line 12 "dataset-1_active".
  EXPECT_EQ(s->labels, (Labels{{"content", "bow"}, {"style", "active"}}));
  EXPECT_THAT(s->warnings, ElementsAre());
}

}  // namespace
}  // namespace mocapdb
