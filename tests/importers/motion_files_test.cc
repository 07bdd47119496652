// Tests for importers/motion_files.h: reading bytes and its errors, format detection, parsing
// by format, and finding motion files and orphan sidecars in scratch folders.
#include "importers/motion_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using testing::IsOk;
using testing::StatusIs;

constexpr const char* kTinyBvh =
    "HIERARCHY\nROOT R\n{\n OFFSET 0 0 0\n CHANNELS 1 Xposition\n}\n"
    "MOTION\nFrames: 1\nFrame Time: 0.5\n3\n";

class MotionFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("mocapdb_files_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path Write(const fs::path& relative, const std::string& text) {
    fs::create_directories((root_ / relative).parent_path());
    std::ofstream(root_ / relative, std::ios::binary) << text;
    return root_ / relative;
  }
  fs::path root_;
};

TEST_F(MotionFilesTest, ReadFileBytesReadsEverything) {
  std::string big(200000, 'x');
  big[123456] = '\0';
  const fs::path p = Write("big.bin", big);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string bytes, ReadFileBytes(p));
  EXPECT_EQ(bytes, big);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string empty, ReadFileBytes(Write("empty", "")));
  EXPECT_EQ(empty, "");
}

TEST_F(MotionFilesTest, ReadFileBytesErrorsNamePathAndReason) {
  const fs::path missing = root_ / "missing.bvh";
  EXPECT_THAT(ReadFileBytes(missing),
              StatusIs(StatusCode::kIOError, missing.string() + ": No such file or directory"));
  EXPECT_THAT(ReadFileBytes(root_),
              StatusIs(StatusCode::kIOError, root_.string() + ": Is a directory"));
}

TEST(DetectFormatTest, ContentFirstThenExtension) {
  EXPECT_EQ(DetectFormat("HIERARCHY\nROOT", "a.txt"), MotionFormat::kBvh);
  EXPECT_EQ(DetectFormat("\xEF\xBB\xBF \r\n\thierarchy\r\n", "a"), MotionFormat::kBvh);
  EXPECT_EQ(DetectFormat("HIERARCHY", "a"), MotionFormat::kBvh);
  EXPECT_EQ(DetectFormat("HIERARCHYX", "a"), MotionFormat::kUnknown);
  EXPECT_EQ(DetectFormat("garbage", "a.BVH"), MotionFormat::kBvh);
  EXPECT_EQ(DetectFormat("", "a.c3d"), MotionFormat::kUnknown);
}

TEST_F(MotionFilesTest, ParseMotionUsesStemAndPath) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseMotion(kTinyBvh, "clips/take_1.txt"));
  EXPECT_EQ(m.name, "take_1");
  EXPECT_EQ(m.source, "clips/take_1.txt");
  EXPECT_EQ(m.format, "bvh");
  EXPECT_THAT(
      ParseMotion("C3D?", "x.c3d"),
      StatusIs(StatusCode::kNotSupported, "x.c3d: unrecognised motion format (supported: BVH)"));
  EXPECT_THAT(
      ParseMotion("HIERARCHY\n", "d/x.bvh"),
      StatusIs(StatusCode::kInvalidArgument, "d/x.bvh:1: expected 'ROOT', found end of file"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion r, ReadMotionFile(Write("a/walk.bvh", kTinyBvh)));
  EXPECT_EQ(r.name, "walk");
  EXPECT_EQ(r.source, (root_ / "a/walk.bvh").string());
  EXPECT_FLOAT_EQ(r.positions(0, 0), 3.0f);
}

TEST_F(MotionFilesTest, FindsMotionsRecursivelyAndOrphanSidecars) {
  const fs::path a = Write("d/a.bvh", kTinyBvh);
  Write("d/a.json", "{}");
  const fs::path b = Write("d/sub/b.BVH", kTinyBvh);
  Write("d/sub/b.json", "{}");
  const fs::path orphan = Write("d/sub/lonely.json", "{}");
  Write("d/notes.txt", "hello");
  const fs::path c = Write("c.bvh", kTinyBvh);
  const fs::path explicit_file = Write("odd.motion", kTinyBvh);
  const fs::path explicit_orphan = Write("x.json", "{}");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(FoundFiles found, FindMotionFiles({root_ / "d", c, explicit_file,
                                                                  explicit_orphan, root_ / "d"}));
  EXPECT_THAT(found.motions, ElementsAre(c, a, b, explicit_file));
  EXPECT_THAT(found.orphan_sidecars, ElementsAre(orphan, explicit_orphan));
}

TEST_F(MotionFilesTest, MissingInputIsNotFound) {
  const fs::path missing = root_ / "nope";
  EXPECT_THAT(FindMotionFiles({root_, missing}),
              StatusIs(StatusCode::kNotFound, missing.string() + ": no such file or folder"));
}

}  // namespace
}  // namespace mocapdb
