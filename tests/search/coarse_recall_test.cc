// Recall of the coarse filters (issue 16, "Checks behind the figures"): every candidate source
// the search session chooses by default is checked against the exhaustive exact answer, so that
// the recall figures of search/search_session.h and the README are guarded by a test, not only by
// bench/search/growing_archive_bench.
//
// The archive: kArchiveMotions perturbed copies of the Bandai Namco clips of at most
// kMaxClipFrames frames (158 of the 174: the 16 longer ones would make more than half of the
// exhaustive scans' cost, which grows with the product of the lengths) with the bench's
// perturbation (bench/search/perturb.h: trim, speed, time warp, yaw, jitter), copy i from clip i mod
// 158 with a fixed seed, prepared with the default configuration (PrepareForStorage on two
// threads) and stored with Archive::Put in a temporary file, once for the whole suite
// (SetUpTestSuite). The queries are never stored:
//   - whole motions: perturbed copies drawn from another seed stream, kQueries per measure;
//   - partial: kPieceFrames-frame pieces cut from stored copies (motions of at least twice the
//     piece's length) with fresh 0.3 cm jitter of every coordinate, partial = true.
// For each, the top 10 of the default QueryOptions (the coarse filter and its default candidate
// count) is compared with the top 10 of exact = true (every motion scanned): recall@10 = the
// share of the exact top 10 found, averaged over the queries. Each case also checks that the
// filter it means to test chose the candidates (SearchResult::coarse_filter), so that a change of
// the thresholds cannot turn a case into an exhaustive scan that passes trivially.
//
// Measured at 2,000 motions (see the floors below, each just under its measured mean). A test
// whose floor fails has lost recall: look at the candidate source named in the case first.
// Cost: 70-80 s under AddressSanitizer on 2 shared cores (the archive 11-15 s of it; the exact
// scans of DTW and AMSS most of the rest).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bench/search/perturb.h"
#include "importers/motion_files.h"
#include "search/configuration.h"
#include "search/search_session.h"
#include "storage/archive.h"
#include "storage/content_hash.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb::search {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kArchiveMotions = 2000;
constexpr int kMaxClipFrames = 300;
constexpr int kQueries = 10;  // per measure and kind (whole, partial)
constexpr int kPieceFrames = 40;
constexpr int kTopK = 10;
constexpr double kPieceJitterCm = 0.3;
// Seed streams (bench::SeedFor): archive copies, whole-motion queries, partial queries. Not the
// bench's, so that the test's archive is its own.
constexpr uint64_t kArchiveStream = 1601;
constexpr uint64_t kQueryStream = 1602;
constexpr uint64_t kPieceStream = 1603;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

std::string HashOf(const Motion& m) {
  return ContentHash(std::string_view(reinterpret_cast<const char*>(m.channels.data()),
                                      m.channels.size() * sizeof(double)));
}

// The suite's archive, session and queries, made once.
struct Suite {
  mocapdb::testing::TempDir dir;
  std::optional<SearchSession> session;
  std::vector<Motion> whole_queries;
  std::vector<Motion> piece_queries;
  std::string error;  // why the suite could not be set up (skipped or failed in SetUp)
  bool missing_data = false;
};

// The Bandai clips of at most kMaxClipFrames frames, in file-name order.
std::vector<Motion> LoadClips(const fs::path& data) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(data)) {
    if (entry.path().extension() == ".bvh") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<Motion> clips;
  for (const fs::path& file : files) {
    Result<Motion> m = ReadMotionFile(file);
    if (m.ok() && m->frame_count <= kMaxClipFrames) clips.push_back(std::move(m).value());
  }
  return clips;
}

// Stores copies [0, kArchiveMotions) of `clips`, prepared on two threads a batch at a time (at
// most kBatch copies in memory), stored on this thread in order. "" or the first error.
std::string BuildArchive(Archive* archive, const CurrentConfig& config,
                         const std::vector<Motion>& clips) {
  constexpr int kBatch = 128;
  const int n_clips = static_cast<int>(clips.size());
  struct Item {
    Motion motion;
    Result<PreparedForStorage> prepared = Status::Internal("not prepared");
  };
  for (int from = 0; from < kArchiveMotions; from += kBatch) {
    const int count = std::min(kBatch, kArchiveMotions - from);
    std::vector<Item> items(count);
    std::atomic<int> next{0};
    auto work = [&] {
      for (int i = next++; i < count; i = next++) {
        const int index = from + i;
        items[i].motion =
            bench::PerturbClip(clips[index % n_clips], {}, bench::SeedFor(kArchiveStream, index),
                               std::to_string(index))
                .motion;
        items[i].prepared = PrepareForStorage(items[i].motion, config.config, config.stored.id);
      }
    };
    std::thread helper(work);
    work();
    helper.join();
    for (Item& item : items) {
      if (!item.prepared.ok()) return std::string(item.prepared.status().message());
      Result<PutResult> put = archive->Put(item.motion, HashOf(item.motion), item.prepared->row);
      if (!put.ok()) return std::string(put.status().message());
      if (put->kind != PutKind::kInserted) return item.motion.name + ": " + put->note;
    }
  }
  return "";
}

class CoarseRecallTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    suite_ = new Suite;
    const fs::path data = mocapdb::testing::kBandai;
    if (!fs::is_directory(data)) {
      suite_->missing_data = true;
      suite_->error = "no data at " + data.string();
      return;
    }
    auto t = Clock::now();
    const std::vector<Motion> clips = LoadClips(data);
    if (clips.size() < 100) {
      suite_->error = "only " + std::to_string(clips.size()) + " clips read from " + data.string();
      return;
    }
    OpenOptions create;
    create.create_if_missing = true;
    const fs::path path = suite_->dir / "recall.mocapdb";
    {
      Result<Archive> archive = Archive::Open(path, create);
      if (!archive.ok()) {
        suite_->error = std::string(archive.status().message());
        return;
      }
      Result<CurrentConfig> config = EnsureCurrentConfiguration(&*archive, true);
      if (!config.ok()) {
        suite_->error = std::string(config.status().message());
        return;
      }
      suite_->error = BuildArchive(&*archive, *config, clips);
      if (!suite_->error.empty()) return;
    }
    std::printf("[ recall   ] archive of %d perturbed copies built in %.1f s\n", kArchiveMotions,
                Seconds(t));
    t = Clock::now();
    Result<Archive> archive = Archive::Open(path, {});
    Result<SearchSession> session = archive.ok()
                                        ? SearchSession::Open(std::move(archive).value(), {})
                                        : Result<SearchSession>(archive.status());
    if (!session.ok()) {
      suite_->error = std::string(session.status().message());
      return;
    }
    suite_->session.emplace(std::move(session).value());
    std::printf("[ recall   ] session opened in %.1f s\n", Seconds(t));

    const int n_clips = static_cast<int>(clips.size());
    for (int q = 0; q < kQueries; ++q) {
      bench::Rng pick(bench::SeedFor(kQueryStream, q));
      const Motion& clip = clips[pick.Below(n_clips)];
      suite_->whole_queries.push_back(
          bench::PerturbClip(clip, {}, bench::SeedFor(kQueryStream, 1'000'000 + q),
                             "q" + std::to_string(q))
              .motion);
    }
    // Pieces of stored copies (regenerated: PerturbClip is deterministic) of at least twice the
    // piece's length, so that the piece is a part of the motion and not nearly all of it.
    bench::Rng rng(bench::SeedFor(kPieceStream, 0));
    while (static_cast<int>(suite_->piece_queries.size()) < kQueries) {
      const int index = rng.Below(kArchiveMotions);
      const Motion copy =
          bench::PerturbClip(clips[index % n_clips], {}, bench::SeedFor(kArchiveStream, index),
                             std::to_string(index))
              .motion;
      if (copy.frame_count < 2 * kPieceFrames) continue;
      const int start = rng.Below(copy.frame_count - kPieceFrames + 1);
      Result<Motion> piece = SliceFrames(copy, start, start + kPieceFrames - 1);
      if (!piece.ok()) {
        suite_->error = std::string(piece.status().message());
        return;
      }
      for (int f = 0; f < piece->frame_count; ++f) {
        for (int c = 0; c < piece->positions.cols(); ++c) {
          piece->positions(f, c) += static_cast<float>(kPieceJitterCm * rng.Normal());
        }
      }
      suite_->piece_queries.push_back(std::move(piece).value());
    }
  }

  static void TearDownTestSuite() {
    delete suite_;
    suite_ = nullptr;
  }

  void SetUp() override {
    if (suite_->missing_data) MOCAPDB_REQUIRE_SHARED_DATA(mocapdb::testing::kBandai);
    ASSERT_TRUE(suite_->error.empty()) << suite_->error;
  }

  // Mean recall@10 of the default candidates of `measure` (partial or whole) against exact =
  // true over the suite's queries, expecting `filter` to have chosen every query's candidates.
  static double RecallAt10(engine::Measure measure, bool partial, const std::string& filter) {
    const auto t = Clock::now();
    const std::vector<Motion>& queries = partial ? suite_->piece_queries : suite_->whole_queries;
    QueryOptions options;
    options.measure = measure;
    options.k = kTopK;
    options.partial = partial;
    QueryOptions exact = options;
    exact.exact = true;
    double sum = 0, worst = 1;
    int candidates = 0;
    for (size_t q = 0; q < queries.size(); ++q) {
      SCOPED_TRACE("query " + std::to_string(q) + " (" + queries[q].name + ")");
      Result<SearchResult> coarse = suite_->session->Query(queries[q], options);
      Result<SearchResult> truth = suite_->session->Query(queries[q], exact);
      EXPECT_TRUE(coarse.ok()) << coarse.status().message();
      EXPECT_TRUE(truth.ok()) << truth.status().message();
      if (!coarse.ok() || !truth.ok()) return 0;
      EXPECT_EQ(coarse->coarse_filter, filter);
      EXPECT_FALSE(truth->coarse_used());
      EXPECT_EQ(truth->hits.size(), static_cast<size_t>(kTopK));
      candidates += coarse->candidates;
      int found = 0;
      for (const SearchHit& want : truth->hits) {
        found += std::any_of(coarse->hits.begin(), coarse->hits.end(),
                             [&](const SearchHit& got) { return got.motion_id == want.motion_id; })
                     ? 1
                     : 0;
      }
      const double recall =
          truth->hits.empty() ? 1.0 : static_cast<double>(found) / truth->hits.size();
      sum += recall;
      worst = std::min(worst, recall);
    }
    const double mean = queries.empty() ? 0 : sum / static_cast<double>(queries.size());
    std::printf(
        "[ recall   ] %s %s (%s): recall@10 %.3f (worst query %.2f) over %zu queries, %.0f "
        "motions scored on average; %.1f s\n",
        std::string(engine::MeasureName(measure)).c_str(), partial ? "partial" : "whole",
        filter.c_str(), mean, worst, queries.size(),
        static_cast<double>(candidates) / std::max<size_t>(1, queries.size()), Seconds(t));
    ::testing::Test::RecordProperty("recall_at_10", std::to_string(mean));
    return mean;
  }

  static Suite* suite_;
};

Suite* CoarseRecallTest::suite_ = nullptr;

// The floors: each just below the mean measured at 2,000 motions (two misses of the 100 hits
// allowed, three for AMSS: the AVX2 and portable scorer paths round differently, which can swap
// near-ties at rank 10). The default candidates there: 112 (A-LTK, DTW: DefaultCandidates),
// 224 (the others: twice as many).

TEST_F(CoarseRecallTest, AltkWholeCoarseIndex) {
  const double measured = 0.990;
  EXPECT_GE(RecallAt10(engine::Measure::kAltk, /*partial=*/false, "coarse index"), 0.97)
      << "measured " << measured;
}

TEST_F(CoarseRecallTest, DtwWholeCoarseIndex) {
  const double measured = 1.000;
  EXPECT_GE(RecallAt10(engine::Measure::kDtw, /*partial=*/false, "coarse index"), 0.98)
      << "measured " << measured;
}

TEST_F(CoarseRecallTest, AmssWholeBandedEstimate) {
  const double measured = 0.960;
  EXPECT_GE(RecallAt10(engine::Measure::kAmss, /*partial=*/false, "banded AMSS estimate"), 0.93)
      << "measured " << measured;
}

TEST_F(CoarseRecallTest, AltkPartialWindowIndex) {
  const double measured = 1.000;
  EXPECT_GE(RecallAt10(engine::Measure::kAltk, /*partial=*/true, "window index"), 0.98)
      << "measured " << measured;
}

TEST_F(CoarseRecallTest, DtwPartialWindowIndex) {
  const double measured = 1.000;
  EXPECT_GE(RecallAt10(engine::Measure::kDtw, /*partial=*/true, "window index"), 0.98)
      << "measured " << measured;
}

TEST_F(CoarseRecallTest, AmssPartialSubsequenceEstimate) {
  const double measured = 1.000;
  EXPECT_GE(RecallAt10(engine::Measure::kAmss, /*partial=*/true, "subsequence AMSS estimate"), 0.98)
      << "measured " << measured;
}

}  // namespace
}  // namespace mocapdb::search
