// End-to-end: every file of ../shared/data/samples imported into one archive with the default
// configuration. The faulty files fail alone with their messages; the marker captures (C3D, TRC)
// are stored with their gaps (Gait.trc without its dead markers) and searched among their own rig
// (no root trajectory: a marker set has no hip pair); `check` finds the mixed archive healthy; a
// C3D capture finds its other encodings first.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;
using ::testing::HasSubstr;

using mocapdb::testing::kMocapdb;
const std::string kSamples = std::string(MOCAPDB_SHARED_DATA) + "/samples";

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

TEST(FormatsEndToEndTest, EverySampleFileIntoOneArchive) {
  MOCAPDB_REQUIRE_SHARED_DATA(kSamples);
  TempDir dir;
  const std::string db = dir / "samples.db";
  auto imp = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(kSamples) + " -q --json");
  EXPECT_EQ(imp.exit_code, 1) << imp.err;  // some files are faulty on purpose
  const nlohmann::json summary = nlohmann::json::parse(imp.out);
  EXPECT_EQ(summary["files"], 22);
  EXPECT_EQ(summary["formats"],
            nlohmann::json({{"asf/amc", 1}, {"bvh", 1}, {"c3d", 17}, {"trc", 3}}));
  EXPECT_EQ(summary["inserted"], 20);
  std::set<std::string> failed;
  for (const auto& f : summary["failures"]) {
    failed.insert(std::filesystem::path(f["path"].get<std::string>()).filename().string());
    const std::string error = f["error"];
    if (error.find("Empty.c3d") != std::string::npos) {
      EXPECT_THAT(error,
                  HasSubstr("byte 0: file of 0 bytes is shorter than the 512-byte C3D header"));
    } else {
      EXPECT_THAT(error, HasSubstr("Truncated.trc:3: expected the header values line"));
    }
  }
  EXPECT_EQ(failed, std::set<std::string>({"Empty.c3d", "Truncated.trc"}));
  // Issue 24: Gait.trc's 13 dead marker columns (of 105) are left out with a warning; the motion is
  // stored.
  bool gait_warned = false;
  for (const auto& w : summary["warnings"]) {
    const std::string text = w;
    if (text.find("Gait.trc") == std::string::npos) continue;
    gait_warned = true;
    EXPECT_THAT(text,
                HasSubstr("left out 13 of 105 joints with no valid frame: marker_35, marker_38"));
  }
  EXPECT_TRUE(gait_warned) << summary["warnings"];
  for (const auto& r : summary["results"]) {
    if (r["status"] == "inserted" && r["format"] == "asf/amc") {
      EXPECT_THAT(r["skeleton"].get<std::string>(), HasSubstr("02.asf"));
    }
  }
  auto check = RunCommand(kMocapdb + " check " + Q(db) + " --json");
  EXPECT_EQ(check.exit_code, 0) << check.out;
  // Eb015pi (sample01, Intel integers): its five other encodings and TESTAPI/TESTBPI, the same
  // capture, come first.
  auto list = RunCommand(kMocapdb + " list " + Q(db) + " --where \"name = 'Eb015pi'\" --json");
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const int id = nlohmann::json::parse(list.out)[0]["id"];
  auto query = RunCommand(kMocapdb + " query " + Q(db) + " --id " + std::to_string(id) +
                          " -k 7 --measure dtw --json");
  ASSERT_EQ(query.exit_code, 0) << query.err;
  const nlohmann::json result = nlohmann::json::parse(query.out);
  EXPECT_EQ(result["comparison"], "rig-only, no root trajectory");
  EXPECT_GT(result["other_layouts"].get<int>(), 0);
  std::set<std::string> top;
  for (const auto& hit : result["results"]) top.insert(hit["name"]);
  EXPECT_EQ(top, std::set<std::string>({"Eb015pr", "Eb015si", "Eb015sr", "Eb015vi", "Eb015vr",
                                        "TESTAPI", "TESTBPI"}));
}

// Export keeps to what is true: an AMC or a marker capture is not written as BVH (their channels
// are ASF dofs or absent); CSV of positions works for both.
TEST(FormatsEndToEndTest, ExportOfOtherFormats) {
  MOCAPDB_REQUIRE_SHARED_DATA(kSamples);
  TempDir dir;
  const std::string db = dir / "two.db";
  auto imp = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(kSamples + "/asf_amc/02_01.amc") +
                        " " + Q(kSamples + "/c3d/TRCSamples/MOTEK/T.trc") + " -q");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  for (const char* name : {"02_01", "T"}) {
    SCOPED_TRACE(name);
    auto bvh = RunCommand(kMocapdb + " export " + Q(db) + " " + name + " --format bvh");
    EXPECT_EQ(bvh.exit_code, 8);
    EXPECT_THAT(bvh.err, HasSubstr("use --format csv or json"));
    EXPECT_TRUE(bvh.out.empty());
    auto csv = RunCommand(kMocapdb + " export " + Q(db) + " " + name + " --format csv");
    EXPECT_EQ(csv.exit_code, 0) << csv.err;
    EXPECT_FALSE(csv.out.empty());
  }
}

}  // namespace
}  // namespace mocapdb::cli
