// End-to-end tests of `mocapdb suggest` (cli/suggest_command.cc): on a small archive of demo
// motions (32 labelled, 4 imported without labels) the suggestions, their JSON (weights and
// confidence as search/label_vote.h defines them, recomputed from the printed scores), --apply
// storing suggested labels that `list` shows apart and `--where` tells apart, and the errors
// with their exit codes; on the 174 Bandai clips the leave-one-out calibration of the default
// threshold (docs/accuracy.md, "Suggested labels").
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/exit_codes.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;
namespace fs = std::filesystem;

std::string Q(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

class SuggestCommandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const fs::path labelled = dir_->path() / "labelled";
    const fs::path unlabelled = dir_->path() / "unlabelled";
    auto r = RunCommand(kMocapdb + " demo-data " + Q(labelled.string()) + " --takes 2 -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    fs::create_directories(unlabelled);
    for (const char* content : {"punch", "squat", "walk", "wave"}) {
      const std::string name = std::string("demo_") + content + "_normal_002.bvh";
      fs::rename(labelled / name, unlabelled / name);
    }
    db_ = (dir_->path() / "demo.mocapdb").string();
    r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(labelled.string()) +
                   " --labels '{dataset}_{content}_{style}_{take}' -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(unlabelled.string()) + " -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }

  static nlohmann::json Json(const std::string& args) {
    auto r = RunCommand(kMocapdb + " " + args + " --json");
    EXPECT_EQ(r.exit_code, 0) << args << ": " << r.err;
    return r.exit_code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
  }

  static TempDir* dir_;
  static std::string db_;
};

TempDir* SuggestCommandTest::dir_ = nullptr;
std::string SuggestCommandTest::db_;

TEST_F(SuggestCommandTest, SuggestsForTheUnlabelledWithTheDocumentedWeights) {
  const nlohmann::json j = Json("suggest " + Q(db_) + " --label content -k 5");
  EXPECT_EQ(j["label"], "content");
  EXPECT_EQ(j["k"], 5);
  ASSERT_EQ(j["suggestions"].size(), 4u);  // ids 29-32, the unlabelled imports
  for (const nlohmann::json& s : j["suggestions"]) {
    const std::string name = s["name"];
    // demo_walk_normal_002 -> walk: the demo contents are far apart.
    const std::string truth = name.substr(5, name.find('_', 5) - 5);
    EXPECT_EQ(s["value"], truth) << name;
    EXPECT_GE(s["motion_id"].get<int>(), 29);
    EXPECT_FALSE(s.contains("given"));
    const nlohmann::json& n = s["neighbours"];
    ASSERT_EQ(n.size(), 5u);
    const double best = n[0]["score"], lowest = n[4]["score"];
    double total = 0, winner = 0;
    for (const nlohmann::json& each : n) {
      EXPECT_LT(each["motion_id"].get<int>(), 29);  // only labelled motions vote
      const double expected = std::exp(-(best - each["score"].get<double>()) / (best - lowest));
      EXPECT_NEAR(each["weight"].get<double>(), expected, 1e-12);
      total += expected;
      if (each["value"] == s["value"]) winner += expected;
    }
    EXPECT_NEAR(s["confidence"].get<double>(), winner / total, 1e-12);
  }
}

TEST_F(SuggestCommandTest, ApplyStoresSuggestionsThatListAndWhereTellApart) {
  const fs::path copy = dir_->path() / "apply.mocapdb";
  fs::copy_file(db_, copy, fs::copy_options::overwrite_existing);
  const std::string db = Q(copy.string());
  const nlohmann::json applied =
      Json("suggest " + db + " --label content --apply --min-confidence 0");
  EXPECT_EQ(applied["applied"]["stored"], 4);
  EXPECT_EQ(applied["applied"]["eligible"], 4);
  EXPECT_EQ(applied["applied"]["min_confidence"], 0.0);
  // Given labels only in the label columns: the unlabelled walk is not a `content = 'walk'`.
  const nlohmann::json walks = Json("list " + db + " --where \"content = 'walk'\"");
  EXPECT_EQ(walks.size(), 7u);
  const nlohmann::json suggested =
      Json("list " + db +
           " --where \"id IN (SELECT motion_id FROM suggested_labels WHERE value = 'walk')\"");
  ASSERT_EQ(suggested.size(), 1u);
  EXPECT_EQ(suggested[0]["name"], "demo_walk_normal_002");
  EXPECT_TRUE(suggested[0]["labels"].empty());
  const nlohmann::json& s = suggested[0]["suggested_labels"]["content"];
  EXPECT_EQ(s["value"], "walk");
  EXPECT_GT(s["confidence"].get<double>(), 0);
  EXPECT_EQ(s["method"], "knn altk k=10 configuration 1");
  // The text table gains a "suggested" column.
  auto text = RunCommand(kMocapdb + " list " + db +
                         " --where \"id = " + std::to_string(suggested[0]["id"].get<int>()) + "\"");
  EXPECT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("suggested"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("content=walk ("), std::string::npos) << text.out;
  // The unlabelled motions still lack a given label, so suggest finds them again.
  const nlohmann::json again = Json("suggest " + db + " --label content");
  EXPECT_EQ(again["suggestions"].size(), 4u);
  // A given target (--where over labelled motions) is never overwritten by --apply.
  const nlohmann::json over =
      Json("suggest " + db + " --label content --where 'id <= 3' --apply --min-confidence 0");
  EXPECT_EQ(over["applied"]["eligible"], 3);
  EXPECT_EQ(over["applied"]["stored"], 0);
}

TEST_F(SuggestCommandTest, ErrorsHaveTheirExitCodes) {
  const std::string db = Q(db_);
  auto r = RunCommand(kMocapdb + " suggest " + db + " --label content -k 0");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("-k 0: must be at least 1"), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " suggest " + db + " --label tempo");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("no motion has a given label \"tempo\""), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " suggest " + db + " --label content --apply --min-confidence 2");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--min-confidence 2: must be in [0, 1]"), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " suggest " + db + " --label content --where 'nosuch = 1'");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("no such column: nosuch"), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " suggest " + db + " --label content --calibrate --apply");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  r = RunCommand(kMocapdb + " suggest " + db + " --label content --folds style");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--folds: needs --calibrate"), std::string::npos) << r.err;
  r = RunCommand(kMocapdb + " suggest " + Q((dir_->path() / "missing.mocapdb").string()) +
                 " --label content");
  EXPECT_EQ(r.exit_code, kExitNotFound);
  r = RunCommand(kMocapdb + " suggest " + db);
  EXPECT_EQ(r.exit_code, kExitUsage);  // --label is required
}

TEST_F(SuggestCommandTest, CalibrationCountsAndPlot) {
  const fs::path plot = dir_->path() / "calibration.png";
  const nlohmann::json j =
      Json("suggest " + Q(db_) + " --label content --calibrate --folds style --plot " +
           Q(plot.string()));
  EXPECT_EQ(j["motions"], 28);  // the labelled motions; each left out in turn
  ASSERT_EQ(j["thresholds"].size(), 21u);
  EXPECT_EQ(j["thresholds"][0]["threshold"], 0.0);
  EXPECT_EQ(j["thresholds"][0]["applied"], 28);
  EXPECT_EQ(j["folds"]["chosen"].size(), 4u);  // big, fast, noisy, normal
  EXPECT_TRUE(fs::exists(plot));
  EXPECT_GT(fs::file_size(plot), 1000u);
}

class BandaiSuggestTest : public ::testing::Test {
 protected:
  void SetUp() override { MOCAPDB_REQUIRE_SHARED_DATA(kBandai); }
};

TEST_F(BandaiSuggestTest, DefaultThresholdHeldOutMeetsTheTarget) {
  TempDir dir;
  const std::string db = Q((dir.path() / "bandai.mocapdb").string());
  auto r = RunCommand(kMocapdb + " import " + db + " " + Q(kBandai) +
                      " --labels '{dataset}_{content}_{style}_{take}' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(kMocapdb + " suggest " + db + " --label content --calibrate --folds style --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["motions"], 174);
  const nlohmann::json& held = j["folds"]["held_out"];
  // Measured (docs/accuracy.md): every style's fold chooses 0.7, the default --min-confidence;
  // held out 126 of 174 applied, all right.
  for (const nlohmann::json& fold : j["folds"]["chosen"]) EXPECT_EQ(fold["threshold"], 0.7);
  EXPECT_EQ(held["threshold"], 0.7);
  EXPECT_GE(held["precision"]["value"].get<double>(), 0.95);
  EXPECT_GE(held["coverage"]["value"].get<double>(), 0.60);
  EXPECT_EQ(held["applied"], 126);
  EXPECT_EQ(held["correct"], 126);
}

}  // namespace
}  // namespace mocapdb::cli
