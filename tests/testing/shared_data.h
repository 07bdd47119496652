// File: tests/testing/shared_data.h
//
// Tests that read ../shared/data (MOCAPDB_SHARED_DATA: the Bandai Namco clips, the sample
// files) start with MOCAPDB_REQUIRE_SHARED_DATA(path). Where the data is absent, a developer's
// run skips the test, but a CI run (environment CI=true, as .ci/run sets it) fails it: CI must
// never report a pass for a test that did not run. Test-only.
//
// Usage, in a TEST body or a fixture's SetUp (the macro returns from that function):
//   MOCAPDB_REQUIRE_SHARED_DATA(mocapdb::testing::kBandai);
#ifndef MOCAPDB_TESTS_TESTING_SHARED_DATA_H_
#define MOCAPDB_TESTS_TESTING_SHARED_DATA_H_

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

namespace mocapdb::testing {

// True when the environment variable CI is "true" or "1" (GitHub Actions, GitLab CI and .ci/run
// set CI=true).
inline bool RunningUnderCi() {
  const char* ci = std::getenv("CI");
  if (ci == nullptr) return false;
  const std::string_view value(ci);
  return value == "true" || value == "TRUE" || value == "True" || value == "1";
}

// The text both outcomes print for a missing `path`.
inline std::string MissingSharedDataMessage(const std::filesystem::path& path) {
  return "shared data not found: " + path.string() + " (see MOCAPDB_SHARED_DATA in CMakeLists.txt)";
}

}  // namespace mocapdb::testing

// Skips the current test when `required_path` (a file or folder of the shared data) does not exist;
// under CI (RunningUnderCi) fails it instead, with the same message plus "CI=true: the shared data
// must be present". Returns from the enclosing function either way, so use it in a TEST body or in
// SetUp (gtest then does not run the body after a skip or a fatal failure in SetUp).
#define MOCAPDB_REQUIRE_SHARED_DATA(required_path)                                           \
  do {                                                                                       \
    const std::filesystem::path mocapdb_required_path_(required_path);                       \
    if (!std::filesystem::exists(mocapdb_required_path_)) {                                  \
      if (::mocapdb::testing::RunningUnderCi()) {                                            \
        GTEST_FAIL() << ::mocapdb::testing::MissingSharedDataMessage(mocapdb_required_path_) \
                     << "; CI=true: the shared data must be present";                        \
      }                                                                                      \
      GTEST_SKIP() << ::mocapdb::testing::MissingSharedDataMessage(mocapdb_required_path_);  \
    }                                                                                        \
  } while (false)

#endif  // MOCAPDB_TESTS_TESTING_SHARED_DATA_H_
