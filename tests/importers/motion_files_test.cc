// Tests for importers/motion_files.h: reading bytes and its errors, format detection, parsing
// by format, and finding motion files and orphan sidecars in scratch folders.
#include "importers/motion_files.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/testing/shared_data.h"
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
  EXPECT_EQ(DetectFormat("", "a.c3d"), MotionFormat::kC3d);
  EXPECT_EQ(DetectFormat("", "a.txt"), MotionFormat::kUnknown);
}

// A C3D header block: parameter block 2, key 0x50, processor byte `processor` at byte 515.
std::string C3dHead(char processor) {
  std::string b(1024, '\0');
  b[0] = 2;
  b[1] = 0x50;
  b[512 + 3] = processor;
  return b;
}

TEST(DetectFormatTest, EveryFormatFromContentWhateverTheExtension) {
  EXPECT_EQ(DetectFormat(C3dHead(84), "a.bvh"), MotionFormat::kC3d);
  EXPECT_EQ(DetectFormat(C3dHead(86), "a"), MotionFormat::kC3d);
  EXPECT_EQ(DetectFormat(C3dHead(83), "a"), MotionFormat::kUnknown);  // no such processor
  EXPECT_EQ(DetectFormat(C3dHead(84).substr(0, 511), "a"), MotionFormat::kUnknown);
  EXPECT_EQ(DetectFormat("\xEF\xBB\xBFPathFileType\t4\t(X/Y/Z)\r\n", "a.c3d"), MotionFormat::kTrc);
  EXPECT_EQ(DetectFormat("# AST/ASF file\n# ---\n:version 1.10\n", "a.amc"), MotionFormat::kAsf);
  EXPECT_EQ(DetectFormat("\n  :units\n  mass 1\n", "a"), MotionFormat::kAsf);
  EXPECT_EQ(DetectFormat(":root\n", "a"), MotionFormat::kAsf);
  EXPECT_EQ(DetectFormat("#!OML:ASF x\n:FULLY-SPECIFIED\n:DEGREES\n1\n", "a.trc"),
            MotionFormat::kAsfAmc);
  EXPECT_EQ(DetectFormat(":degrees\n1\n", "a"), MotionFormat::kAsfAmc);
  EXPECT_EQ(DetectFormat("# c\n1\nroot 1 2 3 0 0 0\nlfemur 1 2 3\n", "a"), MotionFormat::kAsfAmc);
  EXPECT_EQ(DetectFormat("1\nlfemur 1 2 3\n", "a"), MotionFormat::kUnknown);
  EXPECT_EQ(DetectFormat("1 2\nroot 1\n", "a"), MotionFormat::kUnknown);
  // Extensions as the fallback, any letter case.
  EXPECT_EQ(DetectFormat("x", "a.AMC"), MotionFormat::kAsfAmc);
  EXPECT_EQ(DetectFormat("x", "a.Trc"), MotionFormat::kTrc);
  EXPECT_EQ(DetectFormat("x", "a.asf"), MotionFormat::kAsf);
  EXPECT_EQ(MotionFormatName(MotionFormat::kAsfAmc), "asf/amc");
  EXPECT_EQ(MotionFormatName(MotionFormat::kC3d), "c3d");
  EXPECT_EQ(MotionFormatName(MotionFormat::kTrc), "trc");
  EXPECT_EQ(MotionFormatName(MotionFormat::kAsf), "asf");
  EXPECT_EQ(MotionFormatName(MotionFormat::kBvh), "bvh");
  EXPECT_EQ(MotionFormatName(MotionFormat::kUnknown), "unknown");
}

TEST(DetectFormatTest, RealSamples) {
  const fs::path samples = fs::path(MOCAPDB_SHARED_DATA) / "samples";
  MOCAPDB_REQUIRE_SHARED_DATA(samples);
  auto detect = [&](const fs::path& relative) {
    const fs::path p = samples / relative;
    Result<std::string> bytes = ReadFileBytes(p);
    EXPECT_TRUE(bytes.ok()) << p;
    // A neutral name: content alone decides.
    return bytes.ok() ? DetectFormat(*bytes, "file") : MotionFormat::kUnknown;
  };
  EXPECT_EQ(detect("asf_amc/02.asf"), MotionFormat::kAsf);
  EXPECT_EQ(detect("asf_amc/02_01.amc"), MotionFormat::kAsfAmc);
  EXPECT_EQ(detect("bvh/131_01.bvh"), MotionFormat::kBvh);
  EXPECT_EQ(detect("c3d/TRCSamples/Gait.trc"), MotionFormat::kTrc);
  EXPECT_EQ(detect("c3d/TRCSamples/Truncated.trc"), MotionFormat::kTrc);
  for (const char* c3d : {"c3d.org/sample01/Eb015pi.c3d", "c3d.org/sample01/Eb015sr.c3d",
                          "c3d.org/sample01/Eb015vr.c3d", "c3d.org/sample08/TESTBPI.c3d",
                          "c3d.org/sample13/Dance.c3d", "others/MyCube.c3d"}) {
    EXPECT_EQ(detect(fs::path("c3d/C3DSamples") / c3d), MotionFormat::kC3d) << c3d;
  }
}

TEST_F(MotionFilesTest, ParseMotionUsesStemAndPath) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseMotion(kTinyBvh, "clips/take_1.txt"));
  EXPECT_EQ(m.name, "take_1");
  EXPECT_EQ(m.source, "clips/take_1.txt");
  EXPECT_EQ(m.format, "bvh");
  EXPECT_THAT(ParseMotion("C3D?", "x.dat"),
              StatusIs(StatusCode::kNotSupported,
                       "x.dat: unrecognised motion format (supported: BVH, ASF/AMC, C3D, TRC, "
                       "FBX, glTF, Collada)"));
  EXPECT_THAT(ParseMotion("C3D?", "x.c3d"),
              StatusIs(StatusCode::kCorruption,
                       "x.c3d: byte 4: file of 4 bytes is shorter than the 512-byte C3D header"));
  EXPECT_THAT(
      ParseMotion(":version 1.10\n", "s/02.asf"),
      StatusIs(StatusCode::kNotSupported,
               "s/02.asf: an ASF skeleton, not a motion: import the .amc files that use it"));
  EXPECT_THAT(
      ParseMotion("HIERARCHY\n", "d/x.bvh"),
      StatusIs(StatusCode::kInvalidArgument, "d/x.bvh:1: expected 'ROOT', found end of file"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion r, ReadMotionFile(Write("a/walk.bvh", kTinyBvh)));
  EXPECT_EQ(r.name, "walk");
  EXPECT_EQ(r.source, (root_ / "a/walk.bvh").string());
  EXPECT_FLOAT_EQ(r.positions(0, 0), 3.0f);
}

constexpr const char* kTinyAsf =
    ":units\n length 1.0\n angle deg\n:root\n order TX TY TZ RX RY RZ\n axis XYZ\n"
    ":bonedata\n begin\n name a\n direction 0 1 0\n length 10\n axis 0 0 0 XYZ\n dof rx\n end\n"
    ":hierarchy\n begin\n root a\n end\n";
constexpr const char* kTinyAmc = ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 0 0\na 0\n";

TEST_F(MotionFilesTest, FindAsfForAmcRulesInOrder) {
  const fs::path amc = Write("s/02_01.amc", kTinyAmc);
  // The only .asf of the folder.
  const fs::path other = Write("s/other.asf", kTinyAsf);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(fs::path found, FindAsfForAmc(amc));
  EXPECT_EQ(found, other);
  // The stem before the first '_' beats the only-file rule (two files now).
  const fs::path subject = Write("s/02.ASF", kTinyAsf);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(found, FindAsfForAmc(amc));
  EXPECT_EQ(found, subject);
  // The full stem beats both.
  const fs::path same = Write("s/02_01.asf", kTinyAsf);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(found, FindAsfForAmc(amc));
  EXPECT_EQ(found, same);
  // An explicit skeleton beats everything; a missing one is NotFound.
  const fs::path chosen = Write("t/x.asf", kTinyAsf);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(found, FindAsfForAmc(amc, {.asf = chosen}));
  EXPECT_EQ(found, chosen);
  EXPECT_THAT(FindAsfForAmc(amc, {.asf = root_ / "t/none.asf"}),
              StatusIs(StatusCode::kNotFound,
                       (root_ / "t/none.asf").string() + ": no such ASF skeleton file"));
  // Nothing fits: two unrelated .asf files.
  const fs::path lonely = Write("u/walk.amc", kTinyAmc);
  Write("u/p.asf", kTinyAsf);
  Write("u/q.asf", kTinyAsf);
  EXPECT_THAT(
      FindAsfForAmc(lonely),
      StatusIs(StatusCode::kNotFound,
               lonely.string() + ": no ASF skeleton found (tried walk.asf; the folder holds 2 .asf "
                                 "files); name one with --asf"));
}

TEST_F(MotionFilesTest, ParseMotionReadsAmcWithItsSkeletonAndRate) {
  Write("s/02.asf", kTinyAsf);
  const fs::path amc = Write("s/02_01.amc", kTinyAmc);
  ParseOptions at_60;
  at_60.amc_fps = 60;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(amc, at_60));
  EXPECT_EQ(m.format, "asf/amc");
  EXPECT_EQ(m.name, "02_01");
  EXPECT_EQ(m.source, amc.string());
  EXPECT_EQ(m.frame_rate_hz, 60.0);
  ASSERT_EQ(m.joint_count(), 2);
  EXPECT_FLOAT_EQ(m.positions(0, 4), 10 * 0.0254f);  // bone a's end, metres
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion d, ReadMotionFile(amc));
  EXPECT_EQ(d.frame_rate_hz, 120.0);
  // A bad skeleton: the error names the .asf and its line.
  Write("b/02.asf", ":root\n:bonedata\n begin\n name a\n length x\n");
  const fs::path bad = Write("b/02_01.amc", kTinyAmc);
  EXPECT_THAT(ReadMotionFile(bad), StatusIs(StatusCode::kInvalidArgument,
                                            (root_ / "b/02.asf").string() + ":5: malformed"));
  const fs::path none = Write("n/02_01.amc", kTinyAmc);
  EXPECT_THAT(ReadMotionFile(none), StatusIs(StatusCode::kNotFound, "no ASF skeleton found"));
}

TEST(MotionFilesRealDataTest, EveryFormatThroughTheRegistry) {
  const fs::path samples = fs::path(MOCAPDB_SHARED_DATA) / "samples";
  MOCAPDB_REQUIRE_SHARED_DATA(samples);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion amc, ReadMotionFile(samples / "asf_amc/02_01.amc"));
  EXPECT_EQ(amc.format, "asf/amc");
  EXPECT_EQ(amc.frame_count, 343);
  EXPECT_EQ(amc.joint_count(), 31);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      Motion c3d, ReadMotionFile(samples / "c3d/C3DSamples/c3d.org/sample01/Eb015vr.c3d"));
  EXPECT_EQ(c3d.format, "c3d");
  EXPECT_EQ(c3d.name, "Eb015vr");
  EXPECT_EQ(c3d.frame_count, 450);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion trc, ReadMotionFile(samples / "c3d/TRCSamples/MOTEK/T.trc"));
  EXPECT_EQ(trc.format, "trc");
  EXPECT_EQ(trc.joint_count(), 41);
  EXPECT_THAT(ReadMotionFile(samples / "c3d/C3DSamples/others/Empty.c3d"),
              StatusIs(StatusCode::kCorruption, "Empty.c3d: byte 0:"));
  EXPECT_THAT(ReadMotionFile(samples / "asf_amc/02.asf"),
              StatusIs(StatusCode::kNotSupported, "an ASF skeleton, not a motion"));
}

TEST_F(MotionFilesTest, FindsEveryMotionFormatButNotSkeletons) {
  const fs::path amc = Write("m/02_01.AMC", kTinyAmc);
  Write("m/02.asf", kTinyAsf);
  const fs::path c3d = Write("m/x.c3d", "");
  const fs::path trc = Write("m/y.trc", "");
  Write("m/y.json", "{}");
  const fs::path orphan = Write("m/02.json", "{}");  // 02.asf is no motion
  MOCAPDB_ASSERT_OK_AND_ASSIGN(FoundFiles found, FindMotionFiles({root_ / "m"}));
  EXPECT_THAT(found.motions, ElementsAre(amc, c3d, trc));
  EXPECT_THAT(found.orphan_sidecars, ElementsAre(orphan));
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
