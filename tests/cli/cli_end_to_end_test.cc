// End-to-end tests of the mocapdb executable: the commands of the archive issue on the demo set
// and on the real data in ../shared/data, checked through their JSON output and exit statuses.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/exit_codes.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::ReadWholeFile;
using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;
namespace fs = std::filesystem;

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
const std::string kPattern = "'{dataset}_{content}_{style}_{take}'";

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

nlohmann::json ListJson(const std::string& db, const std::string& where = "") {
  auto r = RunCommand(kMocapdb + " list " + Q(db) + " --json" +
                      (where.empty() ? "" : " --where " + Q(where)));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

class DemoArchiveTest : public ::testing::Test {
 protected:
  void SetUp() override {
    bvh_ = dir_ / "bvh";
    db_ = dir_ / "demo.db";
    auto gen = RunCommand(kMocapdb + " demo-data " + Q(bvh_) + " --takes 1");
    ASSERT_EQ(gen.exit_code, 0) << gen.err;
    auto imp = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bvh_) + " --labels " + kPattern +
                          " --json");
    ASSERT_EQ(imp.exit_code, 0) << imp.err;
    import_summary_ = nlohmann::json::parse(imp.out);
  }
  TempDir dir_;
  std::string bvh_, db_;
  nlohmann::json import_summary_;
};

TEST_F(DemoArchiveTest, ImportsAndListsWithLabels) {
  EXPECT_EQ(import_summary_["files"], 16);
  EXPECT_EQ(import_summary_["inserted"], 16);
  EXPECT_EQ(import_summary_["failed"], 0);
  const nlohmann::json all = ListJson(db_);
  ASSERT_EQ(all.size(), 16u);
  for (const auto& m : all) {
    for (const char* key :
         {"id", "name", "format", "frames", "fps", "duration", "joints", "labels"}) {
      EXPECT_TRUE(m.contains(key)) << key;
    }
    EXPECT_EQ(m["format"], "bvh");
    EXPECT_EQ(m["fps"], 30.0);
    EXPECT_EQ(m["labels"]["dataset"], "demo");
  }
  const nlohmann::json walks = ListJson(db_, "content = 'walk' AND frames > 10");
  ASSERT_EQ(walks.size(), 4u);
  for (const auto& m : walks) EXPECT_EQ(m["labels"]["content"], "walk");
  EXPECT_EQ(ListJson(db_, "content = 'nothing'").size(), 0u);
}

TEST_F(DemoArchiveTest, ReimportSkipsEverything) {
  auto again = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bvh_) + " --json");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto summary = nlohmann::json::parse(again.out);
  EXPECT_EQ(summary["skipped"], 16);
  EXPECT_EQ(summary["inserted"], 0);
  EXPECT_EQ(ListJson(db_).size(), 16u);
}

TEST_F(DemoArchiveTest, ChangedFileUpdatesInPlace) {
  const auto before = ListJson(db_, "name = 'demo_wave_big_001'");
  ASSERT_EQ(before.size(), 1u);
  // Rewrite the file with other frames (the first 40 of another motion, same rig).
  const std::string other = dir_ / "other.bvh";
  ASSERT_EQ(RunCommand(kMocapdb + " export " + Q(db_) + " demo_walk_normal_001 --frames 0:39 -o " +
                       Q(bvh_ + "/demo_wave_big_001.bvh"))
                .exit_code,
            0);
  auto imp = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bvh_) + " --labels " + kPattern +
                        " --json");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const auto summary = nlohmann::json::parse(imp.out);
  EXPECT_EQ(summary["updated"], 1);
  EXPECT_EQ(summary["skipped"], 15);
  const auto after = ListJson(db_, "name = 'demo_wave_big_001'");
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(after[0]["id"], before[0]["id"]);
  EXPECT_EQ(after[0]["frames"], 40);
  EXPECT_NE(after[0]["content_hash"], before[0]["content_hash"]);
}

TEST_F(DemoArchiveTest, ExportRoundTripsThroughTheArchive) {
  const std::string exported = dir_ / "walk_copy.bvh";
  auto exp = RunCommand(kMocapdb + " export " + Q(db_) + " demo_walk_fast_001 -o " + Q(exported));
  ASSERT_EQ(exp.exit_code, 0) << exp.err;
  const std::string copy_db = dir_ / "copy.db";
  ASSERT_EQ(RunCommand(kMocapdb + " import " + Q(copy_db) + " " + Q(exported)).exit_code, 0);
  auto a = RunCommand(kMocapdb + " export " + Q(db_) + " demo_walk_fast_001 --format json");
  auto b = RunCommand(kMocapdb + " export " + Q(copy_db) + " walk_copy --format json");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const auto ja = nlohmann::json::parse(a.out);
  const auto jb = nlohmann::json::parse(b.out);
  ASSERT_EQ(ja["positions"].size(), jb["positions"].size());
  EXPECT_EQ(ja["joint_names"], jb["joint_names"]);
  double worst = 0;
  for (size_t f = 0; f < ja["positions"].size(); ++f) {
    for (size_t c = 0; c < ja["positions"][f].size(); ++c) {
      worst = std::max(worst, std::abs(ja["positions"][f][c].get<double>() -
                                       jb["positions"][f][c].get<double>()));
    }
  }
  EXPECT_LT(worst, 1e-2);  // centimetres; float32 storage and 6-digit BVH text
  auto csv = RunCommand(kMocapdb + " export " + Q(db_) + " 1 --format csv --frames 2:4");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(std::count(csv.out.begin(), csv.out.end(), '\n'), 4);  // header + 3 frames
  EXPECT_EQ(csv.out.rfind("frame,time_s,", 0), 0u);
}

TEST_F(DemoArchiveTest, BadFileFailsAloneAndStoresNothing) {
  const std::string bad_dir = dir_ / "bad";
  fs::create_directories(bad_dir);
  // A truncated copy of a good file, and a good new one.
  const std::string good_text = ReadWholeFile(bvh_ + "/demo_squat_noisy_001.bvh");
  std::ofstream(bad_dir + "/truncated.bvh") << good_text.substr(0, good_text.size() / 2);
  auto exp = RunCommand(kMocapdb + " export " + Q(db_) + " demo_punch_big_001 --frames 0:29 -o " +
                        Q(bad_dir + "/short_punch.bvh"));
  ASSERT_EQ(exp.exit_code, 0) << exp.err;
  const auto before = ListJson(db_);
  auto imp = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bad_dir) + " --json");
  EXPECT_EQ(imp.exit_code, kExitSomeFailed);
  const auto summary = nlohmann::json::parse(imp.out);
  EXPECT_EQ(summary["failed"], 1);
  EXPECT_EQ(summary["inserted"], 1);
  ASSERT_EQ(summary["failures"].size(), 1u);
  const std::string error = summary["failures"][0]["error"];
  EXPECT_NE(error.find("truncated.bvh"), std::string::npos) << error;
  EXPECT_NE(imp.err.find("truncated.bvh"), std::string::npos) << imp.err;
  const auto after = ListJson(db_);
  EXPECT_EQ(after.size(), before.size() + 1);
  EXPECT_EQ(ListJson(db_, "name = 'truncated'").size(), 0u);
}

TEST_F(DemoArchiveTest, ErrorsHaveMessagesAndStatuses) {
  auto where = RunCommand(kMocapdb + " list " + Q(db_) + " --where \"contnt = 'walk'\"");
  EXPECT_EQ(where.exit_code, kExitInvalidArgument);
  EXPECT_NE(where.err.find("no such column: contnt"), std::string::npos) << where.err;
  auto missing = RunCommand(kMocapdb + " info " + Q(db_) + " no_such_motion");
  EXPECT_EQ(missing.exit_code, kExitNotFound);
  EXPECT_NE(missing.err.find("no_such_motion"), std::string::npos) << missing.err;
  auto no_db = RunCommand(kMocapdb + " list " + Q(dir_ / "absent.db"));
  EXPECT_EQ(no_db.exit_code, kExitNotFound);
  EXPECT_FALSE(fs::exists(dir_ / "absent.db"));
  auto usage = RunCommand(kMocapdb + " list");
  EXPECT_EQ(usage.exit_code, kExitUsage);
  auto frames = RunCommand(kMocapdb + " export " + Q(db_) + " 1 --frames 5:1");
  EXPECT_EQ(frames.exit_code, kExitInvalidArgument);
  EXPECT_NE(frames.err.find("--frames 5:1"), std::string::npos) << frames.err;
  auto tag = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(bvh_) + " --tag nokey");
  EXPECT_EQ(tag.exit_code, kExitInvalidArgument);
}

TEST_F(DemoArchiveTest, RemoveIsAllOrNothing) {
  auto bad = RunCommand(kMocapdb + " rm " + Q(db_) + " 1 no_such_motion");
  EXPECT_EQ(bad.exit_code, kExitNotFound);
  EXPECT_EQ(ListJson(db_).size(), 16u);
  auto ok = RunCommand(kMocapdb + " rm " + Q(db_) + " 1 demo_wave_fast_001");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(ListJson(db_).size(), 14u);
  EXPECT_EQ(ListJson(db_, "name = 'demo_wave_fast_001'").size(), 0u);
}

TEST_F(DemoArchiveTest, InfoShowsSkeleton) {
  auto info = RunCommand(kMocapdb + " info " + Q(db_) + " demo_walk_normal_001 --json");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["name"], "demo_walk_normal_001");
  EXPECT_EQ(j["labels"]["content"], "walk");
  ASSERT_TRUE(j["skeleton"]["joints"].is_array());
  EXPECT_EQ(j["skeleton"]["joints"][0]["name"], "Hips");
  EXPECT_EQ(j["skeleton"]["joints"][0]["channels"].size(), 6u);
}

// The real data: all 174 BVH files of Bandai Namco dataset 1.
TEST(BandaiArchiveTest, ImportsAllWithLabelCounts) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  TempDir dir;
  const std::string db = dir / "bandai.db";
  auto imp = RunCommand(kMocapdb + " import " + Q(db) + " " + Q(kBandai) + " --labels " + kPattern +
                        " --json");
  ASSERT_EQ(imp.exit_code, 0) << imp.err;
  const auto summary = nlohmann::json::parse(imp.out);
  EXPECT_EQ(summary["inserted"], 174);
  EXPECT_EQ(summary["failed"], 0);
  // The annotation without a motion is reported, not fatal.
  bool orphan_reported = false;
  for (const auto& w : summary["warnings"]) {
    if (w.get<std::string>().find("dataset-1_dance-long_normal_001.json") != std::string::npos) {
      orphan_reported = true;
    }
  }
  EXPECT_TRUE(orphan_reported) << summary["warnings"].dump();
  const auto all = ListJson(db);
  ASSERT_EQ(all.size(), 174u);
  std::map<std::string, int> contents, styles;
  int frames = 0;
  for (const auto& m : all) {
    contents[m["labels"]["content"]]++;
    styles[m["labels"]["style"]]++;
    frames += m["frames"].get<int>();
    EXPECT_EQ(m["joints"].get<int>() >= 22, true);
  }
  EXPECT_EQ(contents.size(), 16u);
  EXPECT_EQ(styles.size(), 15u);
  EXPECT_EQ(contents["walk"], 30);
  EXPECT_EQ(contents["bow"], 15);
  EXPECT_EQ(contents["punch"], 2);
  EXPECT_EQ(styles["normal"], 20);
  EXPECT_EQ(styles["sad"], 11);
  EXPECT_EQ(frames, 31914);  // the sum of the files' Frames: lines
  EXPECT_EQ(ListJson(db, "content = 'walk' AND style = 'sad'").size(), 2u);
}

// MOCAPDB_SCORER_BF16=1 (an explicit option) multiplies the cosines of A-LTK and AMSS in bf16
// where the CPU has AVX512_BF16: their scores move within bf16 rounding, DTW's do not move.
// Without the instruction (or on another path) every score is the fp32 one.
TEST(ScorerOptionsTest, BfloatCosinesMoveTheCosineScoresOnlyAndLittle) {
  const std::string a = kBandai + "/dataset-1_walk_normal_001.bvh";
  const std::string b = kBandai + "/dataset-1_walk_happy_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(a);
  const std::string command = kMocapdb + " compare " + Q(a) + " " + Q(b) + " --json";
  auto fp32 = RunCommand("MOCAPDB_SCORER_BF16=0 MOCAPDB_SCORER_ISA=avx512 " + command);
  auto bf16 = RunCommand("MOCAPDB_SCORER_BF16=1 MOCAPDB_SCORER_ISA=avx512 " + command);
  ASSERT_EQ(fp32.exit_code, 0) << fp32.err;
  ASSERT_EQ(bf16.exit_code, 0) << bf16.err;
  const auto x = nlohmann::json::parse(fp32.out)["results"];
  const auto y = nlohmann::json::parse(bf16.out)["results"];
  ASSERT_EQ(x.size(), 3u);
  ASSERT_EQ(y.size(), 3u);
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  const bool has_bf16 = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                        __builtin_cpu_supports("avx512bf16");
#else
  const bool has_bf16 = false;
#endif
  for (size_t i = 0; i < 3; ++i) {
    const std::string measure = x[i]["measure"];
    SCOPED_TRACE(measure);
    const double s = x[i]["score"], t = y[i]["score"];
    if (measure == "dtw" || !has_bf16) {
      EXPECT_EQ(s, t);
    } else {
      EXPECT_NE(s, t);
      EXPECT_NEAR(s, t, 5e-3);
    }
  }
}

}  // namespace
}  // namespace mocapdb::cli
