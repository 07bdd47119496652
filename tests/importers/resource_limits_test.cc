// Hostile BVH input (issue 7, resource limits): files that claim or hold far more than they
// should. Each must end in a clear error, or a bounded read, quickly and without an out-of-memory
// kill: a file claiming 10^9 frames, a hierarchy 10,000 joints deep, a 100 MB line, a 2 GB file
// (sparse, so it costs no disk). Memory is bounded by what the input holds, never by what it
// claims; timing is not asserted here (tests never assert speed), but each case runs in seconds.
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "importers/bvh_reader.h"
#include "importers/motion_files.h"
#include "tests/testing/run_command.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;

// A root with three position channels and `frames_claimed` in the header, then `body`.
std::string OneJointBvh(const std::string& frames_claimed, const std::string& body) {
  return "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Zposition\n}\n"
         "MOTION\nFrames: " +
         frames_claimed + "\nFrame Time: 0.0333333\n" + body;
}

TEST(ResourceLimitsTest, BillionFramesClaimedButOneGivenIsAnError) {
  // The frame buffer is reserved from the claim only up to what the bytes could hold.
  const std::string text = OneJointBvh("1000000000", "1 2 3\n");
  EXPECT_THAT(ParseBvh(text, "claims.bvh").status(),
              StatusIs(StatusCode::kInvalidArgument, "expected 1000000000 frames, found 1"));
}

TEST(ResourceLimitsTest, FrameCountBeyondIntIsAnError) {
  const std::string text = OneJointBvh("99999999999999999999", "1 2 3\n");
  Result<Motion> motion = ParseBvh(text, "huge_count.bvh");
  EXPECT_THAT(motion.status(), StatusIs(StatusCode::kInvalidArgument, "huge_count.bvh:8"));
}

// A chain of `depth` joints below the root, each with one rotation channel, and two frames.
std::string DeepChainBvh(int depth) {
  std::string text =
      "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition "
      "Zposition\n";
  for (int i = 1; i <= depth; ++i) {
    text += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n";
  }
  text += "End Site\n{\nOFFSET 0 1 0\n}\n";
  for (int i = 0; i <= depth; ++i) text += "}\n";
  text += "MOTION\nFrames: 2\nFrame Time: 0.01\n";
  for (int f = 0; f < 2; ++f) {
    text += "0 0 0";
    for (int i = 1; i <= depth; ++i) text += f == 0 ? " 0" : " 0.001";
    text += "\n";
  }
  return text;
}

TEST(ResourceLimitsTest, HierarchyTenThousandJointsDeepParsesWithoutRecursion) {
  // The reader keeps an explicit stack, so depth costs no call stack; FK is O(frames x joints).
  constexpr int kDepth = 10000;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, ParseBvh(DeepChainBvh(kDepth), "deep.bvh"));
  ASSERT_EQ(motion.skeleton.joint_count(), kDepth + 2);  // root, chain, End Site
  EXPECT_EQ(motion.skeleton.channel_count(), kDepth + 3);
  EXPECT_EQ(motion.skeleton.joints.back().name, "j10000_End");
  EXPECT_EQ(motion.skeleton.joints.back().parent, kDepth);
  // Frame 0: no rotation, the chain is straight up, one unit per bone.
  EXPECT_FLOAT_EQ(motion.positions(0, 3 * (kDepth + 1) + 1), kDepth + 1.0f);
  EXPECT_TRUE(motion.positions.allFinite());
}

TEST(ResourceLimitsTest, UnclosedDeepHierarchyIsAnError) {
  std::string text = DeepChainBvh(10000);
  text = text.substr(0, text.find("End Site"));  // every brace left open
  Result<Motion> motion = ParseBvh(text, "open.bvh");
  EXPECT_THAT(motion.status(), StatusIs(StatusCode::kInvalidArgument, "open.bvh:"));
}

TEST(ResourceLimitsTest, HundredMegabyteFrameLineIsAnError) {
  // One frame line of 100 MB: 50 million values where 3 are expected.
  std::string line;
  line.reserve(100'000'001);
  for (int i = 0; i < 50'000'000; ++i) line += "1 ";
  line += "\n";
  Result<Motion> motion = ParseBvh(OneJointBvh("1", line), "long_line.bvh");
  EXPECT_THAT(motion.status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "long_line.bvh:10: frame 0 has 50000000 values, expected 3"));
}

TEST(ResourceLimitsTest, HundredMegabyteNameIsCutInTheMessage) {
  const std::string name(100'000'000, 'a');
  const std::string text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 1 " + name + "\n}\n";
  Result<Motion> motion = ParseBvh(text, "long_name.bvh");
  ASSERT_THAT(motion.status(), StatusIs(StatusCode::kInvalidArgument, "long_name.bvh:5"));
  EXPECT_LT(motion.status().message().size(), 200u) << "the message must not echo 100 MB";
}

TEST(ResourceLimitsTest, HundredMegabyteNumberIsReadOrRefused) {
  // A value of 100 million digits: from_chars reads it as the double it denotes (1) or refuses
  // it as out of range; either way without a copy of the line.
  const std::string digits = std::string(100'000'000, '0') + "1";
  Result<Motion> motion = ParseBvh(OneJointBvh("1", digits + " 2 3\n"), "long_number.bvh");
  if (motion.ok()) {
    EXPECT_DOUBLE_EQ(motion->channels[0], 1.0);
  } else {
    EXPECT_THAT(motion.status(), StatusIs(StatusCode::kInvalidArgument, "long_number.bvh:10"));
  }
}

TEST(ResourceLimitsTest, TwoGigabyteSparseFileIsAnErrorNotAHang) {
  // A valid header, then 2 GB of NUL bytes (a sparse hole: no disk used). ReadMotionFile holds
  // the file in memory (2 GB: bounded by the file's size), and the parser stops at the first
  // NUL byte after the last frame. Measured: about 10 s and 2 GB of memory, all of it the read
  // (ReadFileBytes holds the whole file); the parse itself stops at once.
  ::mocapdb::testing::TempDir dir;
  const std::string path = dir / "huge.bvh";
  const std::string header = OneJointBvh("1", "1 2 3\n");
  {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, header.data(), header.size()), static_cast<ssize_t>(header.size()));
    ASSERT_EQ(::ftruncate(fd, off_t{2} << 30), 0);
    ::close(fd);
  }
  ASSERT_EQ(std::filesystem::file_size(path), uintmax_t{2} << 30);
  Result<Motion> motion = ReadMotionFile(path);
  EXPECT_THAT(motion.status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "huge.bvh:11: expected 1 frames, found more data after the last one"));
}

}  // namespace
}  // namespace mocapdb
