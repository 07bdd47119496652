// End-to-end tests of `mocapdb eval`: both experiments on the 174 Bandai Namco clips with the
// default configuration, checked against accuracy floors (the measured figures of README.md's
// "Accuracy" section minus a small margin) and for the documented JSON keys (the strict criterion
// and the chance levels of Experiment 2 included); and the error cases
// (unknown label key, labels with fewer than 2 motions, a bad --measure) with their messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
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

// Issue 21: the ranked-list measures of Experiment 1 (engine/ranking.h), in the JSON and the
// table. P@1 is the 1-NN accuracy; every interval holds its figure; every figure stands above
// its chance level; the per-label figures average to the overall ones.
TEST_F(BandaiEvalTest, RankedListMeasuresAreReportedWithIntervals) {
  const nlohmann::json j = Eval("--label content --measure altk,dtw");
  ASSERT_FALSE(j.is_null());
  ASSERT_EQ(j["measures"].size(), 2u);
  for (const nlohmann::json& m : j["measures"]) {
    ASSERT_TRUE(m.contains("ranking")) << m["measure"];
    const nlohmann::json& r = m["ranking"];
    EXPECT_EQ(r["queries"], 171);
    EXPECT_EQ(r["resamples"], 1000);
    EXPECT_EQ(r["bootstrap_seed"], 1);
    EXPECT_DOUBLE_EQ(r["p_at_1"]["value"].get<double>(), m["accuracy"].get<double>());
    for (const char* key :
         {"map", "p_at_1", "p_at_5", "p_at_10", "r_at_1", "r_at_5", "r_at_10", "ndcg_at_10"}) {
      ASSERT_TRUE(r.contains(key)) << key;
      const double v = r[key]["value"], lo = r[key]["lower"], hi = r[key]["upper"];
      const double chance = r[key]["chance"];
      EXPECT_LE(lo, v) << key;
      EXPECT_GE(hi, v) << key;
      EXPECT_LT(hi - lo, 0.25) << key;
      EXPECT_GT(lo, chance) << key;
      EXPECT_GE(v, 0.0) << key;
      EXPECT_LE(v, 1.0) << key;
      double weighted = 0;
      int queries = 0;
      for (const nlohmann::json& l : r["per_label"]) {
        weighted += l[key]["value"].get<double>() * l["queries"].get<int>();
        queries += l["queries"].get<int>();
      }
      EXPECT_EQ(queries, 171);
      EXPECT_NEAR(weighted / queries, v, 1e-9) << key;
    }
    // Recall can only grow with k, precision@10 is at most (relevant / 10).
    EXPECT_LE(r["r_at_1"]["value"].get<double>(), r["r_at_5"]["value"].get<double>());
    EXPECT_LE(r["r_at_5"]["value"].get<double>(), r["r_at_10"]["value"].get<double>());
    // P@10's chance is the mean of relevant / 173 over the queries.
    double chance = 0;
    for (const nlohmann::json& l : r["per_label"]) {
      chance += l["queries"].get<int>() * l["mean_relevant"].get<double>() / 173;
    }
    EXPECT_NEAR(r["p_at_10"]["chance"].get<double>(), chance / 171, 1e-12);
  }
  // The same bootstrap seed gives the same intervals; another seed other ones.
  const nlohmann::json again = Eval("--label content --measure altk");
  const nlohmann::json other = Eval("--label content --measure altk --bootstrap-seed 2");
  ASSERT_FALSE(again.is_null());
  ASSERT_FALSE(other.is_null());
  EXPECT_EQ(again["measures"][0]["ranking"]["map"], j["measures"][0]["ranking"]["map"]);
  EXPECT_NE(other["measures"][0]["ranking"]["map"]["lower"],
            j["measures"][0]["ranking"]["map"]["lower"]);
  EXPECT_EQ(other["measures"][0]["ranking"]["map"]["value"],
            j["measures"][0]["ranking"]["map"]["value"]);
  // The table.
  auto t = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --measure altk");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("ranked lists (%, 95 % percentile bootstrap over the queries, 1000 "
                       "resamples, seed 1):"),
            std::string::npos)
      << t.out;
  EXPECT_NE(t.out.find("mAP_%"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("NDCG@10_%"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("\nchance "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("per label (mAP / P@10, %):"), std::string::npos) << t.out;
  t = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --resamples 0");
  EXPECT_EQ(t.exit_code, kExitInvalidArgument);
  EXPECT_NE(t.err.find("--resamples 0: expected at least 1"), std::string::npos) << t.err;
}

TEST_F(BandaiEvalTest, CompositeOverlapIsReported) {
  const nlohmann::json j = Eval("--label content --measure altk --experiment composite");
  ASSERT_FALSE(j.is_null());
  const nlohmann::json& m = j["measures"][0];
  ASSERT_TRUE(m.contains("mean_overlap_frames"));
  ASSERT_TRUE(m.contains("mean_overlap_fraction"));
  EXPECT_FALSE(m.contains("ranking"));
  // Right answers mostly find their clip: well above 0, at most all of it.
  EXPECT_GT(m["mean_overlap_fraction"].get<double>(), 0.3);
  EXPECT_LE(m["mean_overlap_fraction"].get<double>(), 1.0);
  EXPECT_GT(m["mean_overlap_frames"].get<double>(), 10.0);
  // Issue 21: bootstrap intervals over the queries hold each figure (seed 1: accuracy 92.6 %,
  // 86.4-97.5, docs/accuracy.md).
  for (const char* key :
       {"accuracy", "strict_accuracy", "mean_overlap_frames", "mean_overlap_fraction"}) {
    const nlohmann::json& i = m["intervals"][key];
    EXPECT_LE(i["lower"].get<double>(), m[key].get<double>()) << key;
    EXPECT_GE(i["upper"].get<double>(), m[key].get<double>()) << key;
    EXPECT_LT(i["lower"].get<double>(), i["upper"].get<double>()) << key;
  }
  auto t = RunCommand(kMocapdb + " eval " + Q(db_) +
                      " -q --label content --measure altk --experiment composite");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("overlap_frames  overlap_%"), std::string::npos) << t.out;
}

std::string WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path.string();
}

// --sweep: each configuration's figures are those of a single run with its flags.
TEST_F(BandaiEvalTest, SweepOfTwoEqualsTwoSingleRuns) {
  const std::string sweep = WriteText(
      dir_->path() / "two.json",
      R"([{"name": "default"}, {"name": "arm5", "arm_weight": 5, "trajectory_weight": 2}])");
  const nlohmann::json j = Eval("--label content --measure altk --sweep " + Q(sweep));
  ASSERT_FALSE(j.is_null());
  ASSERT_EQ(j["configurations"].size(), 2u);
  const nlohmann::json one = Eval("--label content --measure altk");
  const nlohmann::json two =
      Eval("--label content --measure altk --arm-weight 5 --trajectory-weight 2");
  ASSERT_FALSE(one.is_null());
  ASSERT_FALSE(two.is_null());
  const nlohmann::json* singles[] = {&one, &two};
  for (size_t c = 0; c < 2; ++c) {
    const nlohmann::json& config = j["configurations"][c];
    EXPECT_EQ(config["configuration"], (*singles[c])["configuration"]) << c;
    const nlohmann::json& a = config["measures"][0];
    const nlohmann::json& b = (*singles[c])["measures"][0];
    EXPECT_EQ(a["correct"], b["correct"]) << c;
    EXPECT_EQ(a["ranking"]["map"], b["ranking"]["map"]) << c;
    EXPECT_EQ(a["ranking"]["ndcg_at_10"], b["ranking"]["ndcg_at_10"]) << c;
    EXPECT_EQ(a["mistakes"], b["mistakes"]) << c;
  }
  EXPECT_EQ(j["configurations"][1]["name"], "arm5");
  EXPECT_EQ(j["configurations"][1]["options"]["arm_weight"], 5);
  EXPECT_NE(j["configurations"][0]["configuration"], j["configurations"][1]["configuration"]);
  // The table: one row per configuration.
  auto t = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --measure altk --sweep " +
                      Q(sweep));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("2 configurations of " + sweep), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("\narm5 "), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("\ndefault "), std::string::npos) << t.out;
}

TEST_F(BandaiEvalTest, BadSweepFilesFailNamingTheFileAndKey) {
  const auto fails = [&](const std::string& file, int code, const std::string& message) {
    auto r = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --sweep " + Q(file));
    EXPECT_EQ(r.exit_code, code) << file;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  };
  const std::string missing = (dir_->path() / "missing.json").string();
  fails(missing, kExitIOError, missing);
  const std::string broken = WriteText(dir_->path() / "broken.json", "[{\"name\": \"a\",");
  fails(broken, kExitInvalidArgument, "--sweep: " + broken + ": not JSON at byte");
  const std::string key =
      WriteText(dir_->path() / "key.json", R"([{"name": "a"}, {"name": "b", "arm_wieght": 5}])");
  fails(key, kExitInvalidArgument,
        "--sweep: " + key + ": configuration 2 (b): unknown key \"arm_wieght\"");
  const std::string value =
      WriteText(dir_->path() / "value.json", R"([{"name": "a", "trajectory_weight": -2}])");
  fails(value, kExitInvalidArgument,
        "--sweep: " + value +
            ": configuration 1 (a): \"trajectory_weight\": -2: expected a number >= 0");
}

// --folds style with a 2-configuration sweep: 15 folds, each query held out once, and the
// pooled held-out mAP is the fold figures of the chosen configurations, weighted by queries.
TEST_F(BandaiEvalTest, FoldsChooseOnTheOtherStyles) {
  const std::string sweep =
      WriteText(dir_->path() / "folds.json",
                R"([{"name": "default"}, {"name": "positions", "preset": "positions"}])");
  const nlohmann::json j = Eval("--label content --measure altk --folds style --sweep " + Q(sweep));
  ASSERT_FALSE(j.is_null());
  ASSERT_TRUE(j.contains("folds"));
  const nlohmann::json& f = j["folds"];
  EXPECT_EQ(f["key"], "style");
  EXPECT_EQ(f["folds"], 15);
  const nlohmann::json& m = f["per_measure"][0];
  EXPECT_EQ(m["measure"], "altk");
  ASSERT_EQ(m["per_fold"].size(), 15u);
  double weighted = 0;
  int queries = 0;
  for (const nlohmann::json& fold : m["per_fold"]) {
    ASSERT_EQ(fold["configurations"].size(), 2u);
    const nlohmann::json& a = fold["configurations"][0];
    const nlohmann::json& b = fold["configurations"][1];
    const std::string chosen =
        a["train_map"].get<double>() >= b["train_map"].get<double>() ? "default" : "positions";
    EXPECT_EQ(fold["chosen"], chosen) << fold;
    const nlohmann::json& c = chosen == "default" ? a : b;
    weighted += c["held_out_map"].get<double>() * fold["held_out_queries"].get<int>();
    queries += fold["held_out_queries"].get<int>();
    // Training: the other 14 styles' queries (each needs a partner of its content there).
    EXPECT_GT(a["train_queries"].get<int>(), 140) << fold;
  }
  EXPECT_EQ(queries, 171);
  const nlohmann::json& held = m["held_out"];
  EXPECT_EQ(held["queries"], 171);
  EXPECT_NEAR(held["map"]["value"].get<double>(), weighted / queries, 1e-9);
  EXPECT_LE(held["map"]["lower"].get<double>(), held["map"]["value"].get<double>());
  EXPECT_GE(held["map"]["upper"].get<double>(), held["map"]["value"].get<double>());
  // Measured: every fold chooses the default for A-LTK; then the held-out figures are the
  // default's Experiment 1 figures, intervals included (the pooled queries in motion order).
  bool all_default = true;
  for (const nlohmann::json& fold : m["per_fold"]) all_default &= fold["chosen"] == "default";
  EXPECT_TRUE(all_default);
  if (all_default) {
    const nlohmann::json single = Eval("--label content --measure altk");
    ASSERT_FALSE(single.is_null());
    EXPECT_EQ(held["map"], single["measures"][0]["ranking"]["map"]);
    EXPECT_EQ(held["p_at_10"], single["measures"][0]["ranking"]["p_at_10"]);
  }
  // --fold-count 3: the 15 sorted styles dealt into 3 folds of 5.
  const nlohmann::json three =
      Eval("--label content --measure altk --folds style --fold-count 3 --sweep " + Q(sweep));
  ASSERT_FALSE(three.is_null());
  ASSERT_EQ(three["folds"]["per_measure"][0]["per_fold"].size(), 3u);
  EXPECT_EQ(three["folds"]["per_measure"][0]["per_fold"][0]["values"].size(), 5u);
  // The table names the choices.
  auto t = RunCommand(kMocapdb + " eval " + Q(db_) +
                      " -q --label content --measure altk --folds style --fold-count 3 --sweep " +
                      Q(sweep));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("folds of style (3 folds), altk"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("held out, pooled over the folds (171 queries;"), std::string::npos)
      << t.out;
  // Errors: folds with composites, a key some motion lacks.
  t = RunCommand(kMocapdb + " eval " + Q(db_) +
                 " -q --label content --folds style --experiment composite");
  EXPECT_EQ(t.exit_code, kExitInvalidArgument);
  EXPECT_NE(t.err.find("--folds style: the folds choose by mAP"), std::string::npos) << t.err;
  t = RunCommand(kMocapdb + " eval " + Q(db_) + " -q --label content --folds mood");
  EXPECT_EQ(t.exit_code, kExitInvalidArgument);
  EXPECT_NE(t.err.find("--folds mood: motion "), std::string::npos) << t.err;
  EXPECT_NE(t.err.find("has label 'content' but not 'mood'"), std::string::npos) << t.err;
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
