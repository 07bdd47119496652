// End-to-end tests of `mocapdb eval`: both experiments on the 174 Bandai Namco clips with the
// default configuration, checked against accuracy floors (the measured figures of README.md's
// "Accuracy" section minus a small margin) and for the documented JSON keys (the strict criterion
// and the chance levels of Experiment 2 included); and the error cases
// (unknown label key, labels with fewer than 2 motions, a bad --measure) with their messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/exit_codes.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::cli {
namespace {

using mocapdb::testing::RunCommand;
using mocapdb::testing::TempDir;
namespace fs = std::filesystem;

using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
const std::string kPattern = "'{dataset}_{content}_{style}_{take}'";

// Measured with the default configuration (README.md); floors leave a small margin.
// Measured: 86.5 % (148/171) and 92.6 % (75/81, seed 1; seeds 1-20 average 89.4 %); the target
// of issue 4 for Experiment 1 (95 %) is not reached (README.md says what was tried).
constexpr double kLooAltkFloor = 0.84;
constexpr double kCompositeAltkFloor = 0.90;

std::string Q(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// One archive of the Bandai clips for the whole suite (importing takes about 2 s).
class BandaiEvalTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(kBandai)) return;
    dir_ = new TempDir();
    db_ = (dir_->path() / "bandai.db").string();
    auto r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(kBandai) + " --labels " +
                        kPattern + " -q");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override { MOCAPDB_REQUIRE_SHARED_DATA(kBandai); }

  static nlohmann::json Eval(const std::string& args) {
    auto r = RunCommand(kMocapdb + " eval " + Q(db_) + " --json -q " + args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.exit_code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
  }

  static TempDir* dir_;
  static std::string db_;
};

TempDir* BandaiEvalTest::dir_ = nullptr;
std::string BandaiEvalTest::db_;

void ExpectDocumentedKeys(const nlohmann::json& j) {
  for (const char* key :
       {"experiment", "label", "default_measure", "configuration", "motions", "measures"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  ASSERT_TRUE(j["measures"].is_array());
  for (const nlohmann::json& m : j["measures"]) {
    for (const char* key :
         {"measure", "accuracy", "queries", "correct", "us_per_pair", "confusions"}) {
      EXPECT_TRUE(m.contains(key)) << key;
    }
    EXPECT_GE(m["accuracy"].get<double>(), 0.0);
    EXPECT_LE(m["accuracy"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(m["accuracy"].get<double>(),
                     m["correct"].get<double>() / m["queries"].get<double>());
    // One entry per wrong answer, naming both motions.
    ASSERT_TRUE(m["mistakes"].is_array());
    EXPECT_EQ(m["mistakes"].size(), m["queries"].get<size_t>() - m["correct"].get<size_t>());
    for (const nlohmann::json& e : m["mistakes"]) {
      for (const char* key :
           {"query_id", "query", "truth", "predicted_id", "predicted", "predicted_label"}) {
        EXPECT_TRUE(e.contains(key)) << key;
      }
      EXPECT_NE(e["query_id"], e["predicted_id"]);
      // Bandai names carry their content: dataset-1_bye_sad_001.
      EXPECT_NE(e["query"].get<std::string>().find("_" + e["truth"].get<std::string>() + "_"),
                std::string::npos)
          << e;
      EXPECT_NE(e["predicted"].get<std::string>().find(
                    "_" + e["predicted_label"].get<std::string>() + "_"),
                std::string::npos)
          << e;
    }
  }
}

TEST_F(BandaiEvalTest, LeaveOneOutDefaultAltkReachesTheFloor) {
  const nlohmann::json j = Eval("--label content --measure altk");
  ASSERT_FALSE(j.is_null());
  ExpectDocumentedKeys(j);
  EXPECT_EQ(j["experiment"], "loo");
  EXPECT_EQ(j["label"], "content");
  EXPECT_EQ(j["default_measure"], "altk");
  EXPECT_EQ(j["motions"], 174);
  // 174 clips; the 3 contents with a single clip (dance-short, kick, respond) are not queried.
  EXPECT_EQ(j["measures"][0]["queries"], 171);
  EXPECT_EQ(j["measures"][0]["measure"], "altk");
  EXPECT_GE(j["measures"][0]["accuracy"].get<double>(), kLooAltkFloor);
  EXPECT_NE(j["configuration"].get<std::string>().find("version=4;"), std::string::npos);
  EXPECT_NE(j["configuration"].get<std::string>().find(";keypoint_spacing=2;"), std::string::npos);
  for (const nlohmann::json& e : j["measures"][0]["mistakes"]) {
    EXPECT_NE(e["truth"], e["predicted_label"]) << e;
    EXPECT_FALSE(e.contains("composite"));
  }
}

TEST_F(BandaiEvalTest, MistakesAreListedUnderTheTable) {
  auto r = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --measure altk");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find(" wrong\n"), std::string::npos) << "only with --mistakes";
  const nlohmann::json j = Eval("--label content --measure altk");
  ASSERT_FALSE(j.is_null());
  r = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --measure altk --mistakes");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json& mistakes = j["measures"][0]["mistakes"];
  EXPECT_NE(r.out.find("\naltk: " + std::to_string(mistakes.size()) + " wrong\n"),
            std::string::npos)
      << r.out;
  for (const nlohmann::json& e : mistakes) {
    const std::string line =
        "  " + e["query"].get<std::string>() + " (" + e["truth"].get<std::string>() + ") -> " +
        e["predicted"].get<std::string>() + " (" + e["predicted_label"].get<std::string>() + ")\n";
    EXPECT_NE(r.out.find(line), std::string::npos) << line;
  }
}

TEST_F(BandaiEvalTest, CompositesDefaultAltkReachesTheFloor) {
  const nlohmann::json j = Eval("--label content --measure altk --experiment composite");
  ASSERT_FALSE(j.is_null());
  ExpectDocumentedKeys(j);
  EXPECT_EQ(j["experiment"], "composite");
  EXPECT_EQ(j["composites"], 30);
  EXPECT_EQ(j["slide"], 20);
  // 90 motions sit in the composites; the queries are among the other 84.
  EXPECT_LE(j["measures"][0]["queries"].get<int>(), 84);
  EXPECT_GE(j["measures"][0]["queries"].get<int>(), 60);
  EXPECT_GE(j["measures"][0]["accuracy"].get<double>(), kCompositeAltkFloor);
  // Issue 16: the strict criterion and both chance levels (README.md, `eval`). The strict
  // answers are a subset of the right ones, and each figure stands far above its chance level
  // (measured, seed 1: strict 88.9 %; a random composite holds the query's label 25.5 % of the
  // time, a random segment lies mostly inside its motion 9.5 %).
  const nlohmann::json& m = j["measures"][0];
  for (const char* key :
       {"strict_accuracy", "strict_correct", "chance_accuracy", "strict_chance_accuracy"}) {
    ASSERT_TRUE(m.contains(key)) << key;
  }
  EXPECT_LE(m["strict_correct"].get<int>(), m["correct"].get<int>());
  EXPECT_DOUBLE_EQ(m["strict_accuracy"].get<double>(),
                   m["strict_correct"].get<double>() / m["queries"].get<double>());
  EXPECT_GT(m["chance_accuracy"].get<double>(), 0.0);
  EXPECT_LT(m["chance_accuracy"].get<double>(), 0.5);
  EXPECT_LT(m["strict_chance_accuracy"].get<double>(), m["chance_accuracy"].get<double>());
  EXPECT_GT(m["strict_accuracy"].get<double>(), 2 * m["strict_chance_accuracy"].get<double>());
  // A composite answer is wrong when none of its three parts has the query's label: the part
  // named (the one holding the best segment) has another label, and the composite is named.
  for (const nlohmann::json& e : j["measures"][0]["mistakes"]) {
    EXPECT_NE(e["truth"], e["predicted_label"]) << e;
    ASSERT_TRUE(e.contains("composite")) << e;
    EXPECT_GE(e["composite"].get<int>(), 0);
    EXPECT_LT(e["composite"].get<int>(), 30);
  }
}

TEST_F(BandaiEvalTest, SeedsReportTheSpreadOfTheRuns) {
  const std::string base = "--label content --measure altk --experiment composite --composites 10";
  const nlohmann::json j = Eval(base + " --seed 4 --seeds 2");
  ASSERT_FALSE(j.is_null());
  ExpectDocumentedKeys(j);
  EXPECT_EQ(j["seed"], 4);
  EXPECT_EQ(j["seeds"], 2);
  const nlohmann::json& m = j["measures"][0];
  const nlohmann::json& runs = m["seeds"]["per_seed"];
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0]["seed"], 4);
  EXPECT_EQ(runs[1]["seed"], 5);
  // Each run is the single experiment of its seed.
  for (const nlohmann::json& run : runs) {
    const nlohmann::json one = Eval(base + " --seed " + std::to_string(run["seed"].get<int>()));
    ASSERT_FALSE(one.is_null());
    EXPECT_EQ(run["correct"], one["measures"][0]["correct"]) << run;
    EXPECT_EQ(run["queries"], one["measures"][0]["queries"]) << run;
  }
  // Pooled counts, and mean / population sd / range of the two accuracies.
  const double a = runs[0]["accuracy"].get<double>(), b = runs[1]["accuracy"].get<double>();
  EXPECT_EQ(m["correct"].get<int>(), runs[0]["correct"].get<int>() + runs[1]["correct"].get<int>());
  EXPECT_EQ(m["queries"].get<int>(), runs[0]["queries"].get<int>() + runs[1]["queries"].get<int>());
  EXPECT_NEAR(m["seeds"]["mean_accuracy"].get<double>(), (a + b) / 2, 1e-12);
  EXPECT_NEAR(m["seeds"]["sd_accuracy"].get<double>(), std::abs(a - b) / 2, 1e-9);
  EXPECT_DOUBLE_EQ(m["seeds"]["min_accuracy"].get<double>(), std::min(a, b));
  EXPECT_DOUBLE_EQ(m["seeds"]["max_accuracy"].get<double>(), std::max(a, b));
  for (const nlohmann::json& e : m["mistakes"]) {
    ASSERT_TRUE(e.contains("seed")) << e;
    EXPECT_TRUE(e["seed"] == 4 || e["seed"] == 5) << e;
    EXPECT_LT(e["composite"].get<int>(), 10) << e;
  }

  // The table shows the spread and every run.
  auto r = RunCommand(kMocapdb + " eval " + Q(db_) + " -q " + base + " --seed 4 --seeds 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("10 composites, seeds 4-5, window slide 20"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mean_%   sd  min-max_%"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("strict_%  chance_%  strict_chance_%"), std::string::npos) << r.out;
  for (const nlohmann::json& run : runs) {
    EXPECT_LE(run["strict_correct"].get<int>(), run["correct"].get<int>()) << run;
  }
  EXPECT_NE(r.out.find("altk per seed: "), std::string::npos) << r.out;

  // Leave-one-out has no seed to repeat.
  r = RunCommand(kMocapdb + " eval " + Q(db_) + " --label content --seeds 3");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--seeds 3: only Experiment 2 (--experiment composite) draws with seeds"),
            std::string::npos)
      << r.err;
}

TEST_F(BandaiEvalTest, UnknownLabelKeyIsNamed) {
  auto r = RunCommand(kMocapdb + " eval " + Q(db_) + " --label contnt");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--label contnt: no motion of the archive (174 motions) has label "
                       "'contnt'; label keys present: content, dataset, style, take"),
            std::string::npos)
      << r.err;
}

TEST_F(BandaiEvalTest, BadMeasureIsRefused) {
  auto r = RunCommand(kMocapdb + " eval " + Q(db_) + " --label content --measure altk,lcss");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("--measure: measure: unknown measure \"lcss\""), std::string::npos) << r.err;
}

TEST_F(BandaiEvalTest, LabelsWithSingleMotionsCannotBeEvaluated) {
  // A fresh archive of two clips of different contents.
  TempDir dir;
  const std::string db = (dir.path() / "two.db").string();
  auto r = RunCommand(
      kMocapdb + " import " + Q(db) + " " + Q(kBandai + "/dataset-1_walk_normal_001.bvh") + " " +
      Q(kBandai + "/dataset-1_bow_normal_001.bvh") + " --labels " + kPattern + " -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(kMocapdb + " eval " + Q(db) + " --label content");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("leave-one-out: no label has 2 or more motions (2 motions, 2 labels)"),
            std::string::npos)
      << r.err;
  r = RunCommand(kMocapdb + " eval " + Q(db) + " --label content --experiment composite");
  EXPECT_EQ(r.exit_code, kExitInvalidArgument);
  EXPECT_NE(r.err.find("composites: only built 0 of 30"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace mocapdb::cli
