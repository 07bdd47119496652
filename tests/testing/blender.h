// File: tests/testing/blender.h
//
// Debian's blender (3.4), run headless, as the tests' maker of binary FBX fixtures and as a real
// client that opens what `mocapdb export` writes (issue 19). Tests that need it start with
// MOCAPDB_REQUIRE_BLENDER(); like the shared data (shared_data.h), a developer's run without
// blender skips them with the reason, a CI run (CI=true) fails them. scripts/test.sh installs it
// (scripts/install-deps.sh --blender). Test-only.
#ifndef MOCAPDB_TESTS_TESTING_BLENDER_H_
#define MOCAPDB_TESTS_TESTING_BLENDER_H_

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::testing {

// The blender executable: $MOCAPDB_BLENDER, else /usr/bin/blender; "" when neither is there.
inline std::string BlenderPath() {
  const char* env = std::getenv("MOCAPDB_BLENDER");
  const std::string path = env != nullptr && *env != '\0' ? env : "/usr/bin/blender";
  return ::access(path.c_str(), X_OK) == 0 ? path : "";
}

// Runs `script` (a path under the source tree) in headless blender with `args` after "--";
// blender's own output goes to the result. Exit code 0 means the script ran to its end.
inline CommandResult RunBlender(const std::string& script, const std::string& args) {
  return RunCommand(ShellQuote(BlenderPath()) + " -b --factory-startup --python-exit-code 1 " +
                    "--python " + ShellQuote(std::string(MOCAPDB_SOURCE_DIR) + "/" + script) +
                    " -- " + args);
}

}  // namespace mocapdb::testing

// Skips the current test when blender is missing; under CI fails it. Returns from the function.
#define MOCAPDB_REQUIRE_BLENDER()                                                                 \
  do {                                                                                            \
    if (::mocapdb::testing::BlenderPath().empty()) {                                              \
      if (::mocapdb::testing::RunningUnderCi()) {                                                 \
        GTEST_FAIL() << "blender not found (MOCAPDB_BLENDER or /usr/bin/blender); CI=true: "      \
                        "the FBX fixtures and the export check need it (scripts/install-deps.sh " \
                        "--blender)";                                                             \
      }                                                                                           \
      GTEST_SKIP() << "blender not found (MOCAPDB_BLENDER or /usr/bin/blender): install it with " \
                      "scripts/install-deps.sh --blender to make the FBX fixtures";               \
    }                                                                                             \
  } while (false)

#endif  // MOCAPDB_TESTS_TESTING_BLENDER_H_
