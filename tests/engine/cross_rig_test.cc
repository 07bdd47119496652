// Cross-rig comparison on the real data (issue 6, "fair comparison across frame rates and body
// sizes"): the CMU walks (ASF/AMC 02_01 at 120 fps, metres; the cgspeed BVH 131_01 at 120 fps,
// its own unit) as queries over the 174 Bandai Namco clips (30 fps, centimetres), all prepared on
// the canonical skeleton with resampling to 30 Hz and body scale. Also: a Bandai clip resampled
// to 120 fps, or shrunk to a child's size, against itself.
//
// Figures are printed as "[ figures ]" lines; the assertions are measured properties with margin
// (see each test's comment for the figures they were set from).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "engine/canonical_skeleton.h"
#include "engine/normalize.h"
#include "engine/prepare.h"
#include "engine/scorer.h"
#include "importers/motion_files.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;

const std::filesystem::path kData = MOCAPDB_SHARED_DATA;
const std::filesystem::path kBandai = kData / "bandai-namco-1" / "data";

// The cross-rig configuration: the default preparation on the canonical joints, at 30 Hz,
// divided by body height.
PrepareOptions CrossRigOptions() {
  PrepareOptions o;
  o.canonical = true;
  o.normalize.resample_hz = 30;
  o.normalize.body_scale = true;
  return o;
}

// "walk" of "dataset-1_walk_normal_001".
std::string Content(const std::string& stem) {
  const size_t a = stem.find('_');
  const size_t b = stem.find('_', a + 1);
  return stem.substr(a + 1, b - a - 1);
}

struct Clip {
  std::string name;
  std::string content;
  Prepared prepared;
};

class CrossRigTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(kBandai)) return;
    std::vector<std::filesystem::path> files;
    for (const auto& e : std::filesystem::directory_iterator(kBandai)) {
      if (e.path().extension() == ".bvh") files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
    clips_ = new std::vector<Clip>;
    for (const auto& f : files) {
      Result<Motion> m = ReadMotionFile(f);
      if (!m.ok()) continue;
      Result<Prepared> p = Prepare(*m, CrossRigOptions());
      if (!p.ok()) continue;
      clips_->push_back(Clip{m->name, Content(m->name), std::move(p).value()});
    }
  }
  static void TearDownTestSuite() {
    delete clips_;
    clips_ = nullptr;
  }
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    ASSERT_EQ(clips_->size(), 174u) << "every Bandai clip reads and maps canonically";
  }

 public:
  // Clips ranked by `measure` against `query`, best first.
  static std::vector<std::pair<double, const Clip*>> Rank(const Prepared& query, Measure measure) {
    std::vector<std::pair<double, const Clip*>> ranked;
    for (const Clip& c : *clips_) {
      const MatchScore s = ScoreSequences(measure, SequenceFor(query, measure),
                                          SequenceFor(c.prepared, measure), ScoreOptions{});
      ranked.emplace_back(s.score, &c);
    }
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    return ranked;
  }

  // Prints the top 5 and the mean rank (1-based) per content; returns walks among the top 5.
  static int Report(const std::string& query, Measure measure,
                    const std::vector<std::pair<double, const Clip*>>& ranked,
                    std::map<std::string, double>* mean_rank) {
    int walks = 0;
    std::cout << "[ figures ] " << query << " " << MeasureName(measure) << " top 5:";
    for (int i = 0; i < 5; ++i) {
      std::cout << " " << ranked[i].second->content << "(" << ranked[i].first << ")";
      if (ranked[i].second->content == "walk") ++walks;
    }
    std::map<std::string, std::pair<double, int>> sums;
    for (size_t i = 0; i < ranked.size(); ++i) {
      auto& s = sums[ranked[i].second->content];
      s.first += static_cast<double>(i + 1);
      ++s.second;
    }
    for (const auto& [content, s] : sums) (*mean_rank)[content] = s.first / s.second;
    std::cout << "; mean rank walk " << (*mean_rank)["walk"] << ", run " << (*mean_rank)["run"]
              << ", bow " << (*mean_rank)["bow"] << ", kick " << (*mean_rank)["kick"] << " of "
              << ranked.size() << "\n";
    return walks;
  }

  static std::vector<Clip>* clips_;
};

std::vector<Clip>* CrossRigTest::clips_ = nullptr;

// Ranks the 174 clips with every measure and checks A-LTK (the archive's default measure):
// at least `min_walks_top5` walks among its top 5, and walks ranked above bows and kicks on
// average. Measured (A-LTK): 5 of 5 walks for both queries; mean rank of the 30 walks 20.2 (ASF)
// and 41.3 (BVH) against bows 70.9 and 46.6 and kicks 154 and 141, of 174. Asserted: >= 4 of 5.
void CheckWalkQuery(const std::string& file, const std::string& label, int min_walks_top5) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion query, ReadMotionFile(kData / file));
  EXPECT_EQ(query.frame_rate_hz, 120);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared q, Prepare(query, CrossRigOptions()));
  EXPECT_EQ(q.poses.frame_rate_hz, 30);
  std::map<std::string, double> altk_rank;
  for (Measure m : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    std::map<std::string, double> mean_rank;
    const int walks = CrossRigTest::Report(label, m, CrossRigTest::Rank(q, m), &mean_rank);
    if (m == Measure::kAltk) {
      altk_rank = mean_rank;
      EXPECT_GE(walks, min_walks_top5) << label;
    }
  }
  // Baseline: the same canonical joints without resampling and body scale (120 fps against
  // 30 fps, metres or inches against centimetres). Printed only.
  PrepareOptions plain = CrossRigOptions();
  plain.normalize.resample_hz = 0;
  plain.normalize.body_scale = false;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared raw, Prepare(query, plain));
  std::map<std::string, double> unused;
  std::cout << "[ figures ] baseline: this query without resampling or body scale, against the "
               "same archive:\n";
  CrossRigTest::Report(label, Measure::kAltk, CrossRigTest::Rank(raw, Measure::kAltk), &unused);
  EXPECT_LT(altk_rank["walk"], altk_rank["bow"]) << label;
  EXPECT_LT(altk_rank["walk"], altk_rank["kick"]) << label;
}

TEST_F(CrossRigTest, AsfAmcWalkFindsBandaiWalks) {
  CheckWalkQuery("samples/asf_amc/02_01.amc", "CMU ASF/AMC 02_01 walk", 4);
}

TEST_F(CrossRigTest, CmuBvhStartWalkStopFindsBandaiWalks) {
  CheckWalkQuery("samples/bvh/131_01.bvh", "CMU BVH 131_01 start-walk-stop", 4);
}

// Self-score of a clip against its copy at 120 fps (frames interpolated linearly from the 30 fps
// ones, as a 120 Hz capture of the same motion), and against a child-sized copy (every
// coordinate times 0.6): with resampling and body scale the copies score as the clip itself.
TEST_F(CrossRigTest, FrameRateAndBodySizeCopiesScoreAsTheClip) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion clip,
                               ReadMotionFile(kBandai / "dataset-1_walk_normal_001.bvh"));
  Motion fast = clip;
  fast.positions = Resampled(clip.positions, 30, 120);
  fast.frame_rate_hz = 120;
  fast.frame_count = static_cast<int>(fast.positions.rows());
  fast.channels.clear();
  Motion child = clip;
  child.positions *= 0.6f;

  for (Measure m : {Measure::kAltk, Measure::kDtw, Measure::kAmss}) {
    const auto score = [m](const Motion& a, const Motion& b, const PrepareOptions& o) {
      Result<Prepared> pa = Prepare(a, o);
      Result<Prepared> pb = Prepare(b, o);
      EXPECT_THAT(pa, IsOk());
      EXPECT_THAT(pb, IsOk());
      if (!pa.ok() || !pb.ok()) return 0.0;
      return ScoreSequences(m, SequenceFor(*pa, m), SequenceFor(*pb, m), ScoreOptions{}).score;
    };
    const PrepareOptions fair = CrossRigOptions();
    PrepareOptions unfair = fair;
    unfair.normalize.resample_hz = 0;
    unfair.normalize.body_scale = false;
    const double self = score(clip, clip, fair);
    const double rate = score(clip, fast, fair);
    const double size = score(clip, child, fair);
    const double rate_unfair = score(clip, fast, unfair);
    const double size_unfair = score(clip, child, unfair);
    std::cout << "[ figures ] " << MeasureName(m) << " walk_normal_001: self " << self
              << ", vs 120 fps copy " << rate << " (not resampled " << rate_unfair
              << "), vs 0.6x copy " << size << " (no body scale " << size_unfair << ")\n";
    // Resampling 120 -> 30 Hz lands on the original frames (4 x integer positions), and the
    // body scale divides the 0.6 out: equal to float rounding.
    EXPECT_NEAR(rate, self, 1e-3 * std::max(1.0, std::abs(self))) << MeasureName(m);
    EXPECT_NEAR(size, self, 1e-3 * std::max(1.0, std::abs(self))) << MeasureName(m);
  }
}

}  // namespace
}  // namespace mocapdb::engine
