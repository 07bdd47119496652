// Tests of importers/isolated_parse.h (issue 19): what a parse in the helper program
// mocapdb-scene-parse gives back, and how a crash, a hang, a runaway allocation, an exception or
// a half-written result there end: as the file's error, with the caller alive. The faults are
// the helper's test hook (MOCAPDB_TEST_CHILD_FAULT), acting in the helper process only.
#include "importers/isolated_parse.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "importers/assimp_reader.h"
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

// Sets an environment variable for the scope (the helper inherits the environment).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) { ::setenv(name, value, 1); }
  ~ScopedEnv() { ::unsetenv(name_); }

 private:
  const char* name_;
};

// The fuzz corpus' hand-written glTF: two bones, one animation of three keys.
std::string TwoBones() {
  std::ifstream in(std::filesystem::path(MOCAPDB_SOURCE_DIR) /
                   "fuzz/corpus/scene_import/two_bones.gltf");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(bytes.empty());
  return bytes;
}

TEST(IsolatedParseTest, TheHelperIsFound) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const std::filesystem::path helper, FindSceneParseHelper());
  EXPECT_EQ(helper.filename(), "mocapdb-scene-parse");
}

TEST(IsolatedParseTest, MotionsComeBackWholeAsAnInProcessParseGivesThem) {
  const std::string bytes = TwoBones();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const std::vector<Motion> want, ParseScene(bytes, "two.gltf"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const std::vector<Motion> got,
                               ParseSceneIsolated(bytes, "two.gltf", {.frame_rate_hz = 0}));
  ASSERT_EQ(got.size(), want.size());
  ASSERT_EQ(got.size(), 1u);
  const Motion& m = got[0];
  EXPECT_EQ(m.name, want[0].name);
  EXPECT_EQ(m.source, "two.gltf");
  EXPECT_EQ(m.format, "gltf");
  ASSERT_EQ(m.joint_count(), want[0].joint_count());
  for (int j = 0; j < m.joint_count(); ++j) {
    EXPECT_EQ(m.skeleton.joints[j].name, want[0].skeleton.joints[j].name);
    EXPECT_EQ(m.skeleton.joints[j].parent, want[0].skeleton.joints[j].parent);
    EXPECT_EQ(m.skeleton.joints[j].offset, want[0].skeleton.joints[j].offset);
    EXPECT_EQ(m.skeleton.joints[j].end_site, want[0].skeleton.joints[j].end_site);
  }
  EXPECT_EQ(m.frame_rate_hz, want[0].frame_rate_hz);
  EXPECT_EQ(m.frame_count, want[0].frame_count);
  EXPECT_GT(m.frame_count, 2);
  EXPECT_EQ(m.positions, want[0].positions);
  // The options reach the helper: another sampling rate gives other frames.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const std::vector<Motion> resampled,
                               ParseSceneIsolated(bytes, "two.gltf", {.frame_rate_hz = 10}));
  EXPECT_EQ(resampled[0].frame_rate_hz, 10);
  EXPECT_LT(resampled[0].frame_count, m.frame_count);
}

TEST(IsolatedParseTest, ErrorsAndExceptionsComeBackAsTheFilesError) {
  EXPECT_THAT(ParseSceneIsolated(R"({"asset": {"version": "2.0"}})", "x.gltf").status(),
              StatusIs(StatusCode::kInvalidArgument, "x.gltf: assimp: GLTF: No scene"));
  const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "throw");
  EXPECT_THAT(
      ParseSceneIsolated(TwoBones(), "x.gltf").status(),
      StatusIs(StatusCode::kInternal, "x.gltf: unexpected error in the parser: boom (test hook)"));
}

TEST(IsolatedParseTest, ACrashFailsTheFileAlone) {
  {
    const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "crash");
    EXPECT_THAT(ParseSceneIsolated(TwoBones(), "x.gltf").status(),
                StatusIs(StatusCode::kInvalidArgument,
                         "x.gltf: the parser crashed (signal 6, Aborted); nothing of the file was "
                         "imported"));
  }
  {
    const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "exit");
    EXPECT_THAT(ParseSceneIsolated(TwoBones(), "x.gltf").status(),
                StatusIs(StatusCode::kCorruption, "x.gltf: the parsing child sent 0 bytes"));
  }
  {
    const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "truncate");
    EXPECT_THAT(ParseSceneIsolated(TwoBones(), "x.gltf").status(),
                StatusIs(StatusCode::kCorruption, "x.gltf: the parsing child sent"));
  }
}

TEST(IsolatedParseTest, AHangIsStoppedAtTheTimeLimit) {
  const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "hang");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THAT(ParseSceneIsolated(TwoBones(), "x.gltf", {}, {.time_limit_s = 0.5}).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.gltf: the parser took longer than 0.5 s and was stopped"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(IsolatedParseTest, ARunawayAllocationEndsAtTheMemoryLimit) {
#ifdef MOCAPDB_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer build: the memory limit is not set (its shadow memory is "
                  "terabytes of address space; isolated_parse.h)";
#endif
  const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "allocate");
  EXPECT_THAT(ParseSceneIsolated(TwoBones(), "x.gltf", {}, {.memory_mb = 256}).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "x.gltf: the parser ran out of memory (limit 256 MB)"));
}

// The test hook of the header: ParseMotion's helper crashes for the named file only.
TEST(IsolatedParseTest, TheTestHookCrashesTheHelperOfOneFile) {
  const std::string no_animation = R"({"asset": {"version": "2.0"}})";
  const ScopedEnv fault("MOCAPDB_TEST_CHILD_FAULT", "crash:hooked");
  EXPECT_THAT(ParseMotion(no_animation, "hooked.gltf").status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "hooked.gltf: the parser crashed (signal 6, Aborted)"));
  EXPECT_THAT(ParseMotion(no_animation, "other.gltf").status(),
              StatusIs(StatusCode::kInvalidArgument, "other.gltf: assimp: GLTF: No scene"));
}

TEST(IsolatedParseTest, AMissingHelperIsAClearError) {
  EXPECT_THAT(
      ParseSceneIsolated(TwoBones(), "x.gltf", {}, {.helper = "/nonexistent/mocapdb-scene-parse"})
          .status(),
      StatusIs(StatusCode::kIOError, "x.gltf: starting /nonexistent/mocapdb-scene-parse"));
  const ScopedEnv helper("MOCAPDB_SCENE_PARSE_HELPER", "/nonexistent/mocapdb-scene-parse");
  EXPECT_THAT(ParseSceneIsolated(TwoBones(), "x.gltf").status(),
              StatusIs(StatusCode::kNotFound,
                       "x.gltf: mocapdb-scene-parse: the helper program that parses FBX, glTF and "
                       "Collada is not at MOCAPDB_SCENE_PARSE_HELPER="
                       "/nonexistent/mocapdb-scene-parse"));
}

// What a batch import does: many parses at once from worker threads (a fork without exec here
// could block its child on a lock another thread held, above all under AddressSanitizer).
TEST(IsolatedParseTest, ConcurrentParsesFromManyThreadsAllFinish) {
  const std::string bytes = TwoBones();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const std::vector<Motion> want, ParseScene(bytes, "two.gltf"));
  std::vector<std::thread> threads;
  std::vector<int> good(8, 0);
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 4; ++i) {
        std::vector<char> churn(1 << 16, 'x');  // keep the allocator busy meanwhile
        const Result<std::vector<Motion>> got =
            ParseSceneIsolated(bytes, "two.gltf", {}, {.time_limit_s = 60});
        if (got.ok() && got->size() == 1 && (*got)[0].positions == want[0].positions) ++good[t];
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < 8; ++t) EXPECT_EQ(good[t], 4) << "thread " << t;
}

}  // namespace
}  // namespace mocapdb
