// Tests for tests/testing/shared_data.h (issue 16): under CI=true a missing shared-data path
// fails the test with a message naming it; without CI the same check skips (checked by hand:
// a test run with a bogus path and CI unset reports SKIPPED). Lives here because importers_tests
// is the smallest test target; the helper serves every folder's tests.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>

#include "tests/testing/shared_data.h"

namespace mocapdb::testing {
namespace {

// Sets CI for one test and puts the old value back.
class ScopedCi {
 public:
  explicit ScopedCi(const char* value) {
    const char* old = std::getenv("CI");
    had_ = old != nullptr;
    if (had_) old_ = old;
    if (value != nullptr) {
      ::setenv("CI", value, 1);
    } else {
      ::unsetenv("CI");
    }
  }
  ~ScopedCi() {
    if (had_) {
      ::setenv("CI", old_.c_str(), 1);
    } else {
      ::unsetenv("CI");
    }
  }
  ScopedCi(const ScopedCi&) = delete;
  ScopedCi& operator=(const ScopedCi&) = delete;

 private:
  bool had_ = false;
  std::string old_;
};

TEST(SharedDataHelperTest, RunningUnderCiReadsTheEnvironment) {
  {
    ScopedCi ci("true");
    EXPECT_TRUE(RunningUnderCi());
  }
  {
    ScopedCi ci("1");
    EXPECT_TRUE(RunningUnderCi());
  }
  {
    ScopedCi ci("false");
    EXPECT_FALSE(RunningUnderCi());
  }
  {
    ScopedCi ci(nullptr);
    EXPECT_FALSE(RunningUnderCi());
  }
}

TEST(SharedDataHelperTest, MissingDataFailsUnderCi) {
  ScopedCi ci("true");
  EXPECT_FATAL_FAILURE(MOCAPDB_REQUIRE_SHARED_DATA("/nonexistent/mocapdb-shared-data"),
                       "shared data not found: /nonexistent/mocapdb-shared-data (see "
                       "MOCAPDB_SHARED_DATA in CMakeLists.txt); CI=true: the shared data must be "
                       "present");
}

TEST(SharedDataHelperTest, PresentDataPassesUnderCi) {
  ScopedCi ci("true");
  MOCAPDB_REQUIRE_SHARED_DATA(MOCAPDB_SOURCE_DIR);  // any path that exists
  SUCCEED();
}

}  // namespace
}  // namespace mocapdb::testing
