// File: bench/search/rerank_bench.cc
//
// The rerank's pruning (search/rerank.h) on the 174 Bandai Namco clips, prepared as stored by
// default (search::PrepareForStorage). Figures only, never pass/fail. For each measure and k in
// {1, 10}: every clip (every 4th with --quick) as query against the other 173 as candidates
// (an exhaustive rerank, the --exact path), scored on one thread with Pruning::kNone and
// Pruning::kBounds alternately in the same minutes (the baseline of the ratio); prints the
// median and mean CPU time per query of each, their ratio, the share of candidates pruned by
// their bound and (DTW) abandoned, the CPU time of a pair and of a bound, the share of
// candidates whose bound alone is below the exact k-th score (what a bound could prune with the
// final k-th known from the start; AMSS is not pruned by the rerank, so only this column
// says what its bound would do), and the queries whose top k differ (must be 0).
// Usage: rerank_bench [--quick] [--threads N]
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "bench/search/bandai_clips.h"
#include "engine/dtw_lower_bounds.h"
#include "engine/similarity_bounds.h"
#include "importers/motion_files.h"
#include "search/configuration.h"
#include "search/rerank.h"

namespace {

using namespace mocapdb;

double CpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Mean(const std::vector<double>& v) {
  return v.empty() ? 0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

bool SameTop(const search::Reranked& a, const search::Reranked& b) {
  if (a.top.size() != b.top.size()) return false;
  for (size_t r = 0; r < a.top.size(); ++r) {
    if (a.top[r].first != b.top[r].first || a.top[r].second.score != b.top[r].second.score) {
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int threads = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) threads = std::atoi(argv[++i]);
  }
  const auto clips = bench::ReadBandaiClips();
  if (!clips) return 0;
  std::vector<std::shared_ptr<const engine::Prepared>> prepared;
  for (const bench::BandaiClip& clip : *clips) {
    auto p = search::PrepareForStorage(clip.motion, search::DefaultSearchConfig(), 1);
    if (!p.ok()) continue;
    prepared.push_back(std::make_shared<engine::Prepared>(std::move(p->prepared)));
  }
  const int n = static_cast<int>(prepared.size());
  std::printf("%d Bandai Namco motions, %s, %d thread(s); CPU ms per query (all threads)\n", n,
              quick ? "every 4th as query" : "every one as query", threads);
  std::printf("%-5s %3s  %10s %10s  %10s %10s  %6s  %7s %9s  %8s %8s %9s  %s\n", "meas", "k",
              "full med", "pruned med", "full mean", "prun mean", "ratio", "pruned", "abandoned",
              "us/pair", "us/bound", "bound<kth", "differ");
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    for (int k : {1, 10}) {
      std::vector<double> full_ms, pruned_ms;
      double bound_ms = 0;
      long long below_kth = 0;  // candidates whose bound alone is below the exact k-th score
      std::vector<double> bounds;
      long long candidates = 0, pruned = 0, abandoned = 0;
      int differ = 0;
      for (int q = 0; q < n; q += quick ? 4 : 1) {
        std::vector<int64_t> ids;
        std::vector<std::shared_ptr<const engine::Prepared>> sequences;
        for (int i = 0; i < n; ++i) {
          if (i == q) continue;
          ids.push_back(i);
          sequences.push_back(prepared[i]);
        }
        search::QueryOptions options;
        options.measure = measure;
        options.k = k;
        options.threads = threads;
        const double b0 = CpuMs();
        {
          const engine::FeatureSequence& qs = engine::SequenceFor(*prepared[q], measure);
          const engine::DtwQueryBounds dtw(qs, -1);
          const engine::SimilarityBounds similarity(measure, qs, engine::AmssForm::kUnconstrained);
          bounds.clear();
          for (const auto& c : sequences) {
            const engine::FeatureSequence& cs = engine::SequenceFor(*c, measure);
            bounds.push_back(measure == engine::Measure::kDtw ? -dtw.LowerBound(cs)
                                                              : similarity.UpperBound(cs));
          }
        }
        bound_ms += CpuMs() - b0;
        double t0 = CpuMs();
        auto full =
            search::RerankTopK(*prepared[q], ids, sequences, options, search::Pruning::kNone);
        double t1 = CpuMs();
        auto fast =
            search::RerankTopK(*prepared[q], ids, sequences, options, search::Pruning::kBounds);
        double t2 = CpuMs();
        if (!full.ok() || !fast.ok()) {
          std::printf(
              "error: %s\n",
              std::string(full.ok() ? fast.status().message() : full.status().message()).c_str());
          return 1;
        }
        full_ms.push_back(t1 - t0);
        pruned_ms.push_back(t2 - t1);
        candidates += static_cast<long long>(ids.size());
        pruned += fast->pruned;
        abandoned += fast->abandoned;
        differ += SameTop(*full, *fast) ? 0 : 1;
        const double kth = full->top.back().second.score;
        for (double b : bounds) {
          below_kth += measure == engine::Measure::kDtw ? (-b > -kth * (1 + 1e-4) + 1e-12)
                                                        : (b < kth - engine::kSimilarityBoundSlack);
        }
      }
      std::printf(
          "%-5s %3d  %10.2f %10.2f  %10.2f %10.2f  %5.2fx  %6.1f%% %8.1f%%  %8.1f %8.2f %8.1f%%  "
          "%d\n",
          std::string(engine::MeasureName(measure)).c_str(), k, Median(full_ms), Median(pruned_ms),
          Mean(full_ms), Mean(pruned_ms), Mean(full_ms) / std::max(1e-9, Mean(pruned_ms)),
          100.0 * pruned / candidates, 100.0 * abandoned / candidates,
          1e3 * Mean(full_ms) * full_ms.size() / candidates, 1e3 * bound_ms / candidates,
          100.0 * below_kth / candidates, differ);
      std::fflush(stdout);
    }
  }
  return 0;
}
