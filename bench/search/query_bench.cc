// File: bench/search/query_bench.cc
//
// The search pipeline (search/search_session.h) on the 174 Bandai Namco clips. Figures only, never
// pass/fail (house rule 15). Runs, in this order:
//   1. designs: which summary vector the coarse filter should use. For each design at equal
//      length (PAA over 5 segments vs per-dimension statistics: 5 x 66 = 330 values; plus PAA 8,
//      528 values, for reference) the FLANN index (4 trees, 128 checks) over the 174 summaries,
//      and recall@10 of "top 10 of the exact rerank of the C nearest candidates" against the
//      exhaustive exact top 10, for C in {20, 50, 100}, per measure; queries: (a) each archive
//      motion leave-one-out, (b) a perturbed copy of each (speed x0.8..1.25 by resampling,
//      trimming up to 10% at each end, 0.5 cm noise, up to 10 degrees about the vertical axis)
//      searched among all 174. Baseline: the exhaustive answer (every pair scored) in the same
//      process.
//   2. pipeline: an archive file built through the storage API with the default configuration,
//      opened with SearchSession; per measure, whole-motion top-10 queries with every motion as
//      query (--id), coarse (default candidates) vs --exact: median and p95 latency (ms) and
//      recall@10 of coarse against exact; and partial (subsequence) queries of 30-frame pieces:
//      latency and whether the source motion ranks first at the right frames.
// Usage: query_bench [--quick]   (--quick: every 4th motion as query)
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include "bench/search/bandai_clips.h"
#include "engine/batch.h"
#include "engine/coarse_index.h"
#include "engine/prepare.h"
#include "engine/scorer.h"
#include "engine/summary.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "search/configuration.h"
#include "search/search_session.h"
#include "storage/archive.h"

namespace {

using namespace mocapdb;
using Clock = std::chrono::steady_clock;

constexpr engine::Measure kMeasures[] = {engine::Measure::kAltk, engine::Measure::kDtw,
                                         engine::Measure::kAmss};

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

// A perturbed copy: resampled in time, trimmed, noisy, turned about Y (the data's up axis).
Motion Perturb(const Motion& m, std::mt19937* rng) {
  std::uniform_real_distribution<double> speed(0.8, 1.25), trim(0.0, 0.1), angle(-10, 10);
  std::normal_distribution<float> noise(0.0f, 0.5f);
  const int n = m.frame_count;
  const int first = static_cast<int>(trim(*rng) * n);
  const int last = n - 1 - static_cast<int>(trim(*rng) * n);
  const double s = speed(*rng);
  const int out_frames = std::max(2, static_cast<int>((last - first) / s) + 1);
  const double a = angle(*rng) * M_PI / 180.0;
  const float c = static_cast<float>(std::cos(a)), sn = static_cast<float>(std::sin(a));
  Motion out = m;
  out.name = m.name + "~";
  out.frame_count = out_frames;
  out.positions.resize(out_frames, m.positions.cols());
  out.channels.assign(static_cast<size_t>(out_frames) * m.skeleton.channel_count(), 0.0);
  for (int f = 0; f < out_frames; ++f) {
    const double t = std::min<double>(last, first + f * s);
    const int i0 = static_cast<int>(t);
    const int i1 = std::min(last, i0 + 1);
    const float w = static_cast<float>(t - i0);
    for (int j = 0; j < m.positions.cols(); j += 3) {
      float p[3];
      for (int d = 0; d < 3; ++d) {
        p[d] = (1 - w) * m.positions(i0, j + d) + w * m.positions(i1, j + d) + noise(*rng);
      }
      out.positions(f, j) = c * p[0] + sn * p[2];
      out.positions(f, j + 1) = p[1];
      out.positions(f, j + 2) = -sn * p[0] + c * p[2];
    }
  }
  return out;
}

std::vector<int> TopK(const std::vector<double>& scores, const std::vector<int>& pool, int k) {
  std::vector<int> order = pool;
  const size_t top = std::min(order.size(), static_cast<size_t>(k));
  std::partial_sort(order.begin(), order.begin() + top, order.end(), [&](int a, int b) {
    return scores[a] != scores[b] ? scores[a] > scores[b] : a < b;
  });
  order.resize(top);
  return order;
}

double Recall(const std::vector<int>& truth, const std::vector<int>& got) {
  if (truth.empty()) return 1;
  int hit = 0;
  for (int t : truth) hit += std::count(got.begin(), got.end(), t) > 0 ? 1 : 0;
  return static_cast<double>(hit) / truth.size();
}

void Designs(const std::vector<Motion>& motions, bool quick) {
  std::printf(
      "== 1. summary designs: recall@10 of the coarse filter (FLANN 4 trees, 128 checks)\n");
  const auto t0 = Clock::now();
  std::vector<engine::Prepared> prepared;
  for (const Motion& m : motions) prepared.push_back(*engine::Prepare(m, {}));
  std::mt19937 rng(7);
  std::vector<engine::Prepared> perturbed;
  for (const Motion& m : motions) perturbed.push_back(*engine::Prepare(Perturb(m, &rng), {}));
  const int n = static_cast<int>(motions.size());
  std::vector<int> queries;
  for (int i = 0; i < n; i += quick ? 4 : 1) queries.push_back(i);
  // Exhaustive exact scores: [measure][set][query] -> score per archive motion.
  std::map<int, std::vector<std::vector<double>>> exact[2];
  for (engine::Measure measure : kMeasures) {
    for (int set = 0; set < 2; ++set) {
      auto& rows = exact[set][static_cast<int>(measure)];
      rows.assign(n, {});
      std::vector<const engine::FeatureSequence*> all;
      for (const auto& p : prepared) all.push_back(&engine::SequenceFor(p, measure));
      for (int q : queries) {
        const engine::Prepared& query = set == 0 ? prepared[q] : perturbed[q];
        const auto scores = engine::ScoreBatch(measure, engine::SequenceFor(query, measure), all,
                                               engine::ScoreOptions{}, 0);
        for (const auto& s : scores) rows[q].push_back(s.score);
      }
    }
  }
  std::printf("exhaustive scores (%zu queries x 2 sets x 3 measures x %d motions): %.1f s\n",
              queries.size(), n, Ms(t0, Clock::now()) / 1000);
  struct Design {
    const char* name;
    engine::SummaryOptions options;
  };
  const Design designs[] = {{"paa-5 (330)", {engine::SummaryKind::kPiecewiseAggregate, 5}},
                            {"statistics (330)", {engine::SummaryKind::kStatistics, 8}},
                            {"paa-8 (528)", {engine::SummaryKind::kPiecewiseAggregate, 8}}};
  std::printf("%-18s %-10s %-8s %8s %8s %8s\n", "design", "queries", "measure", "C=20", "C=50",
              "C=100");
  for (const Design& design : designs) {
    std::vector<int64_t> ids(n);
    Eigen::MatrixXf points(n, engine::SummaryLength(design.options, prepared[0].poses.dims()));
    for (int i = 0; i < n; ++i) {
      ids[i] = i;
      points.row(i) = engine::SummaryVector(prepared[i].poses, design.options).transpose();
    }
    auto index = engine::CoarseIndex::Build(ids, points, {});
    for (int set = 0; set < 2; ++set) {
      for (engine::Measure measure : kMeasures) {
        double recall[3] = {0, 0, 0};
        const int cs[3] = {20, 50, 100};
        for (int q : queries) {
          const engine::Prepared& query = set == 0 ? prepared[q] : perturbed[q];
          const auto& scores = exact[set][static_cast<int>(measure)][q];
          std::vector<int> pool;
          for (int i = 0; i < n; ++i) {
            if (set == 1 || i != q) pool.push_back(i);
          }
          const std::vector<int> truth = TopK(scores, pool, 10);
          const Eigen::VectorXf s = engine::SummaryVector(query.poses, design.options);
          for (int c = 0; c < 3; ++c) {
            const auto hits =
                index->KnnFiltered(s, cs[c], [&](int64_t id) { return set == 1 || id != q; });
            std::vector<int> cand;
            for (const auto& [id, d] : hits) cand.push_back(static_cast<int>(id));
            recall[c] += Recall(truth, TopK(scores, cand, 10));
          }
        }
        std::printf("%-18s %-10s %-8s %8.3f %8.3f %8.3f\n", design.name,
                    set == 0 ? "archive" : "perturbed",
                    std::string(engine::MeasureName(measure)).c_str(), recall[0] / queries.size(),
                    recall[1] / queries.size(), recall[2] / queries.size());
      }
    }
  }
}

void Pipeline(const std::vector<Motion>& motions, const std::filesystem::path& folder, bool quick) {
  std::printf("\n== 2. pipeline through SearchSession (default configuration)\n");
  const auto path = folder / "bench.mocapdb";
  std::filesystem::remove(path);
  const auto t0 = Clock::now();
  {
    OpenOptions create;
    create.create_if_missing = true;
    Archive archive = std::move(Archive::Open(path, create)).value();
    const search::CurrentConfig config = *search::EnsureCurrentConfiguration(&archive, true);
    for (const Motion& m : motions) {
      auto p = search::PrepareForStorage(m, config.config, config.stored.id);
      (void)archive.Put(m, m.name, p->row);
    }
  }
  const auto t1 = Clock::now();
  auto session = search::SearchSession::Open(std::move(Archive::Open(path, {})).value(), {});
  if (!session.ok()) {
    std::printf("open failed: %s\n", std::string(session.status().message()).c_str());
    return;
  }
  std::printf("import with preparation: %.2f s; session open (index %s): %.1f ms\n",
              Ms(t0, t1) / 1000, search::IndexSourceName(session->index_source()),
              Ms(t1, Clock::now()));
  const auto t2 = Clock::now();
  auto reopened = search::SearchSession::Open(std::move(Archive::Open(path, {})).value(), {});
  std::printf("reopen (index %s): %.1f ms\n", search::IndexSourceName(reopened->index_source()),
              Ms(t2, Clock::now()));
  const int n = static_cast<int>(motions.size());
  std::printf("%-8s %-7s %10s %10s %10s %10s\n", "measure", "mode", "median_ms", "p95_ms",
              "recall@10", "scored");
  for (engine::Measure measure : kMeasures) {
    std::vector<double> coarse_ms, exact_ms;
    double recall = 0, scored = 0, scored_exact = 0;
    int count = 0;
    // Warm the sequence cache once so both modes read decoded sequences from memory.
    search::QueryOptions warm;
    warm.exact = true;
    (void)session->QueryStored(1, -1, -1, warm);
    for (int id = 1; id <= n; id += quick ? 4 : 1) {
      search::QueryOptions q;
      q.measure = measure;
      auto a = Clock::now();
      auto coarse = session->QueryStored(id, -1, -1, q);
      coarse_ms.push_back(Ms(a, Clock::now()));
      q.exact = true;
      a = Clock::now();
      auto exact = session->QueryStored(id, -1, -1, q);
      exact_ms.push_back(Ms(a, Clock::now()));
      std::vector<int> truth, got;
      for (const auto& h : exact->hits) truth.push_back(static_cast<int>(h.motion_id));
      for (const auto& h : coarse->hits) got.push_back(static_cast<int>(h.motion_id));
      recall += Recall(truth, got);
      scored += coarse->candidates;
      scored_exact += exact->candidates;
      ++count;
    }
    const std::string name(engine::MeasureName(measure));
    std::printf("%-8s %-7s %10.2f %10.2f %10.3f %10.0f\n", name.c_str(), "coarse",
                Percentile(coarse_ms, 0.5), Percentile(coarse_ms, 0.95), recall / count,
                scored / count);
    std::printf("%-8s %-7s %10.2f %10.2f %10s %10.0f\n", name.c_str(), "exact",
                Percentile(exact_ms, 0.5), Percentile(exact_ms, 0.95), "1 (ref)",
                scored_exact / count);
  }
  std::printf("\npartial (subsequence) queries of 30-frame pieces, scanning every motion:\n");
  std::printf("%-8s %10s %10s %12s %12s\n", "measure", "median_ms", "p95_ms", "source_1st",
              "frames_+-3");
  for (engine::Measure measure : kMeasures) {
    std::vector<double> ms;
    int first = 0, at_frames = 0, count = 0;
    for (int i = 0; i < n; i += quick ? 8 : 2) {
      const Motion& m = motions[i];
      if (m.frame_count < 60) continue;
      const int start = m.frame_count / 3;
      auto piece = SliceFrames(m, start, start + 29);
      search::QueryOptions q;
      q.measure = measure;
      q.partial = true;
      q.k = 5;
      const auto a = Clock::now();
      auto r = session->Query(*piece, q);
      ms.push_back(Ms(a, Clock::now()));
      ++count;
      if (r.ok() && !r->hits.empty() && r->hits[0].motion_id == i + 1) {
        ++first;
        if (std::abs(r->hits[0].score.start_frame - start) <= 3 &&
            std::abs(r->hits[0].score.end_frame - (start + 29)) <= 3) {
          ++at_frames;
        }
      }
    }
    std::printf("%-8s %10.2f %10.2f %9d/%-3d %9d/%-3d\n",
                std::string(engine::MeasureName(measure)).c_str(), Percentile(ms, 0.5),
                Percentile(ms, 0.95), first, count, at_frames, count);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  auto clips = bench::ReadBandaiClips();
  if (!clips) return 0;
  std::vector<Motion> motions;
  for (bench::BandaiClip& clip : *clips) {
    auto labels =
        LabelsFromPattern("{dataset}_{content}_{style}_{take}", clip.file.stem().string());
    if (labels.ok()) clip.motion.labels = *labels;
    motions.push_back(std::move(clip.motion));
  }
  std::printf("%zu Bandai Namco motions\n", motions.size());
  Designs(motions, quick);
  const auto folder = std::filesystem::temp_directory_path() / "mocapdb_query_bench";
  std::filesystem::create_directories(folder);
  Pipeline(motions, folder, quick);
  std::filesystem::remove_all(folder);
  return 0;
}
