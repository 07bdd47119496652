// Tests of importers/isolated_parse.h (issue 19): what a parse in a child process gives back,
// and how a crash, a hang, a runaway allocation, an exception or a half-written result end: as
// the file's error, with the caller alive.
#include "importers/isolated_parse.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>
#include <vector>

#include "importers/motion_files.h"
#include "tests/testing/status_matchers.h"

#if defined(__SANITIZE_ADDRESS__)
#define MOCAPDB_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MOCAPDB_TEST_ASAN 1
#endif
#endif

namespace mocapdb {
namespace {

using ::mocapdb::testing::StatusIs;

Motion SmallMotion() {
  Motion m;
  m.name = "small";
  m.source = "small.fbx";
  m.format = "fbx";
  m.skeleton.joints.push_back({"Hips", -1, {0, 90, 0}, {ChannelType::kXPosition}, false});
  m.skeleton.joints.push_back({"Head_End", 0, {0, 70.5, 0}, {}, true});
  m.frame_rate_hz = 29.97;
  m.frame_count = 2;
  m.channels = {1.5, -2.25};
  m.positions = PoseMatrix::Zero(2, 6);
  m.positions(1, 4) = 160.5f;
  m.labels["content"] = "walk";
  return m;
}

TEST(IsolatedParseTest, MotionsComeBackWhole) {
  const Motion sent = SmallMotion();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Motion> got,
                               ParseIsolated(
                                   [&]() -> Result<std::vector<Motion>> {
                                     return std::vector<Motion>{sent, sent};
                                   },
                                   "small.fbx"));
  ASSERT_EQ(got.size(), 2u);
  const Motion& m = got[1];
  EXPECT_EQ(m.name, "small");
  EXPECT_EQ(m.source, "small.fbx");
  EXPECT_EQ(m.format, "fbx");
  ASSERT_EQ(m.joint_count(), 2);
  EXPECT_EQ(m.skeleton.joints[1].name, "Head_End");
  EXPECT_EQ(m.skeleton.joints[1].parent, 0);
  EXPECT_EQ(m.skeleton.joints[1].offset[1], 70.5);
  EXPECT_TRUE(m.skeleton.joints[1].end_site);
  EXPECT_EQ(m.skeleton.joints[0].channels, std::vector<ChannelType>{ChannelType::kXPosition});
  EXPECT_EQ(m.frame_rate_hz, 29.97);
  EXPECT_EQ(m.frame_count, 2);
  EXPECT_EQ(m.channels, (std::vector<double>{1.5, -2.25}));
  EXPECT_EQ(m.positions, sent.positions);
  EXPECT_EQ(m.labels, sent.labels);
}

TEST(IsolatedParseTest, ErrorsAndExceptionsComeBackAsTheFilesError) {
  EXPECT_THAT(
      ParseIsolated(
          []() -> Result<std::vector<Motion>> { return Status::InvalidArgument("x.fbx", "bad"); },
          "x.fbx")
          .status(),
      StatusIs(StatusCode::kInvalidArgument, "x.fbx: bad"));
  EXPECT_THAT(
      ParseIsolated([]() -> Result<std::vector<Motion>> { throw std::runtime_error("boom"); },
                    "x.fbx")
          .status(),
      StatusIs(StatusCode::kInternal, "x.fbx: unexpected error in the parser: boom"));
}

TEST(IsolatedParseTest, ACrashFailsTheFileAlone) {
  EXPECT_THAT(
      ParseIsolated([]() -> Result<std::vector<Motion>> { std::abort(); }, "x.fbx").status(),
      StatusIs(StatusCode::kInvalidArgument,
               "x.fbx: the parser crashed (signal 6, Aborted); nothing of the file was "
               "imported"));
  EXPECT_THAT(ParseIsolated([]() -> Result<std::vector<Motion>> { _exit(0); }, "x.fbx").status(),
              StatusIs(StatusCode::kCorruption, "x.fbx: the parsing child sent 0 bytes"));
}

TEST(IsolatedParseTest, AHangIsStoppedAtTheTimeLimit) {
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THAT(ParseIsolated(
                  []() -> Result<std::vector<Motion>> {
                    std::this_thread::sleep_for(std::chrono::hours(1));
                    return std::vector<Motion>{};
                  },
                  "x.fbx", {.time_limit_s = 0.3})
                  .status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.fbx: the parser took longer than 0.3 s and was stopped"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(IsolatedParseTest, ARunawayAllocationEndsAtTheMemoryLimit) {
#ifdef MOCAPDB_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer build: the memory limit is not set (its shadow memory is "
                  "terabytes of address space; isolated_parse.h)";
#endif
  EXPECT_THAT(
      ParseIsolated(
          []() -> Result<std::vector<Motion>> {
            std::vector<std::vector<char>> blocks;
            while (true) blocks.emplace_back(16 << 20, 'x');
          },
          "x.fbx", {.memory_mb = 256})
          .status(),
      StatusIs(StatusCode::kInvalidArgument, "x.fbx: the parser ran out of memory (limit 256 MB)"));
}

// The test hook of the header: ParseMotion's child crashes for the named file only.
TEST(IsolatedParseTest, TheTestHookCrashesTheChildOfOneFile) {
  const std::string no_animation = R"({"asset": {"version": "2.0"}})";
  ::setenv("MOCAPDB_TEST_CHILD_FAULT", "crash:hooked", 1);
  const Status hooked = ParseMotion(no_animation, "hooked.gltf").status();
  const Status other = ParseMotion(no_animation, "other.gltf").status();
  ::unsetenv("MOCAPDB_TEST_CHILD_FAULT");
  EXPECT_THAT(hooked, StatusIs(StatusCode::kInvalidArgument,
                               "hooked.gltf: the parser crashed (signal 6, Aborted)"));
  EXPECT_THAT(other, StatusIs(StatusCode::kInvalidArgument, "other.gltf: assimp: GLTF: No scene"));
}

}  // namespace
}  // namespace mocapdb
