// File: bench/search/growing_archive_bench.cc
//
// The growing-archive benchmark of issue 4 ("Benchmarks"): how import, the coarse index, disk
// use and query latency scale from 1,000 to 100,000 motions. Figures only, never pass/fail
// (house rule 15). A plain main() that prints tables (not Google Benchmark's runner: each run
// builds gigabytes once and measures many things on it).
//
// The archive is made from the 174 Bandai Namco clips by seeded perturbation in channel space
// (bench/search/perturb.h: trimming, speed change, time warp, yaw about Y, jitter; labels kept;
// positions by forward kinematics), copy i from clip i mod 174. ONE archive grows through the
// sizes (1k, then 9k more, ...), as a real archive does. Runs, for each size:
//   1. import: the real import path, that of `mocapdb import DIR`: the copies are written as BVH
//      files (importers/bvh_writer.h, <content>_<style>_<i>.bvh, 1,000 at a time; untimed,
//      reported apart as gen_s) and search::ImportFiles (search/import_batch.h) reads, parses,
//      hashes, labels (from the file name) and prepares them on every core and stores each in ONE
//      Archive::Put transaction, in order; then search::SearchSession::Open brings the coarse index
//      up to date and saves it. Reported: motions/s (wall of ImportFiles only), CPU ms per
//      motion, the file writing time, and the index update (Open) time.
//   2. index: a fresh engine::CoarseIndex::Build over the stored summaries (FLANN only), and
//      the reopen time of a session whose stored index is current ("loaded").
//   3. disk: the .db plus -wal after every connection closed (SQLite checkpoints on close).
//   4. queries: `--queries` top-10 A-LTK queries with perturbed clips NOT in the archive (a
//      separate seed stream) through SearchSession::Query: coarse filter with a cold sequence
//      cache (fresh session), exact=true, coarse again (warm cache). Median and p95 of wall and
//      CPU time (process CPU, all threads), the pipeline's own timing split (filter, coarse,
//      rerank), recall@10 of coarse against exact, and content-label precision@10 (sanity).
//      Above --stream-exact-above motions the exact answer is computed by streaming the stored
//      rows in chunks (the session caches every decoded sequence, O(archive) memory); at
//      smaller sizes both are computed once and compared, to show the streamed one is the same.
//   5. at 10,000 (--all-measures-at, a list of sizes): the same for DTW and AMSS. AMSS's coarse
//      filter is the banded AMSS estimate over every motion (engine/amss_band.h), not the
//      summary index, so its coarse time includes making the sketches on its first query.
// Then the partial run: --partial long motions (concatenations of 5-10 perturbed clips, the
// pelvis carried on across the joins), planted 40-frame segments cut from them (with fresh
// jitter) as queries, partial=true (subsequence alignment), each with the window index choosing
// the candidates (the default, and each --candidates-sweep count) and exact (every motion
// scanned): window index build and load time, latency, recall@10 of the windowed answer against
// the exact one, the planted motion at rank 1 (and in the top 10) at the right frames (+-10), and
// rank 1 on a copy of the same source clip. For AMSS the window index ("window") is compared, in
// the same run, with the subsequence AMSS estimate on the sketches (engine/amss_subsequence.h,
// "est pP lL [sS] N": at most P Dinkelbach passes from a first lambda L (default the session's,
// engine::AmssSubsequenceOptions; -1, "least", starts at the least cell as PartialMatch does),
// rows thinned by S, N candidates reranked exactly; --amss-passes, --amss-candidates,
// --amss-lambdas, --amss-strides; "est p1 l0.80 default" is the session's default for partial
// AMSS); the first estimate query, which makes every motion's sketch, is timed
// apart. Baselines in the same process: the exact (exhaustive) answer for every coarse figure.
//
// Usage: growing_archive_bench [--sizes=1000,10000,100000] [--queries=100] [--seed=1]
//          [--dir=/tmp/mocapdb_growbench] [--budget-min=25] [--partial=1000]
//          [--partial-queries=100] [--slow-queries=100] [--all-measures-at=10000]
//          [--stream-exact-above=50000] [--candidates-sweep=100,300,1000] [--keep]
//          [--window-trees=1] [--window-checks=512] [--window-min=16] [--window-segments=4]
//          [--window-components=8]   (the partial run's window index, SessionOptions::windows)
//          [--amss-passes=1,2,3] [--amss-candidates=0,100,400] [--amss-lambdas=0.8]
//          [--amss-strides=1]
//          [--partial-measures=altk,dtw,amss]
//          [--reuse-partial]   (with --keep: reuse the partial archive of an earlier run)
//          [--reuse]   (with --keep and one size: reuse that archive of an earlier run, same
//                       --seed; its import columns are then zero: for iterating on queries)
// --candidates-sweep reruns each measure's top-10 queries with each candidate count and prints its
// recall@10 and latency (how the default should grow with the archive).
// --budget-min caps the wall time of one size's import: the archive stops growing there and the
// table says how far it got. --keep leaves the archive files in --dir.
#include <time.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "bench/search/perturb.h"
#include "engine/amss_subsequence.h"
#include "engine/batch.h"
#include "engine/coarse_index.h"
#include "engine/prepare.h"
#include "engine/prepared_codec.h"
#include "engine/scorer.h"
#include "engine/window_index.h"
#include "importers/bvh_writer.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "search/configuration.h"
#include "search/import_batch.h"
#include "search/search_session.h"
#include "storage/archive.h"

namespace {

using namespace mocapdb;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using bench::Piece;

// Seed streams (perturb.h SeedFor): archive copies, whole-motion queries, long motions, planted
// segment queries.
constexpr uint64_t kArchiveStream = 1;
constexpr uint64_t kQueryStream = 2;
constexpr uint64_t kLongStream = 3;
constexpr uint64_t kPlantStream = 4;
constexpr int kTopK = 10;
constexpr int kPlantFrames = 40;
constexpr int kPlantTolerance = 10;  // frames

struct Args {
  std::vector<int> sizes = {1000, 10000, 100000};
  int queries = 100;
  uint64_t seed = 1;
  fs::path dir = "/tmp/mocapdb_growbench";
  double budget_min = 25;
  int partial = 1000;
  int partial_queries = 100;
  int slow_queries = 100;
  std::vector<int> all_measures_at = {10000};
  int stream_exact_above = 50000;
  std::vector<int> candidates_sweep;
  bool keep = false;
  bool reuse_partial = false;  // --reuse-partial: keep an existing partial archive of that size
  bool reuse = false;          // --reuse: keep an existing archive of the (single) size
  // The partial run's AMSS coarse filters: the subsequence estimate with each pass count at
  // each candidate count (0 = DefaultPartialAmssCandidates), beside the window index.
  std::vector<int> amss_passes = {1, 2, 3};
  std::vector<int> amss_candidates = {0, 100, 400};
  std::vector<int> amss_strides = {1};  // AmssSubsequenceOptions::stride values
  // AmssSubsequenceOptions::initial_lambda values; the default run measures the session's.
  std::vector<double> amss_lambdas = {engine::AmssSubsequenceOptions{}.initial_lambda};
  std::string partial_measures = "altk,dtw,amss";  // the partial run's measures (names)
  search::SessionOptions partial_session;  // --window-trees, --window-min, --window-segments, ...
};

// "1,20,300" -> {1, 20, 300}.
std::vector<int> ParseIntList(const std::string& text) {
  std::vector<int> out;
  size_t at = 0;
  while (at < text.size()) {
    const size_t comma = text.find(',', at);
    out.push_back(std::atoi(text.substr(at, comma - at).c_str()));
    at = comma == std::string::npos ? text.size() : comma + 1;
  }
  return out;
}

double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

double Median(const std::vector<double>& v) { return Percentile(v, 0.5); }

// Resident memory of this process in MB (Linux /proc), for the cache discussion.
double RssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return 0;
}

double DiskMb(const fs::path& db) {
  double bytes = 0;
  for (const char* suffix : {"", "-wal", "-shm"}) {
    std::error_code ec;
    const auto size = fs::file_size(db.string() + suffix, ec);
    if (!ec && std::strcmp(suffix, "-shm") != 0) bytes += static_cast<double>(size);
  }
  return bytes / 1e6;
}

// The clips and their labels, the pelvis joint.
struct Clips {
  std::vector<Motion> motions;
  int pelvis = 1;
};

Clips LoadClips(const fs::path& data) {
  Clips clips;
  auto found = FindMotionFiles({data});
  if (!found.ok()) return clips;
  for (const auto& file : found->motions) {
    auto m = ReadMotionFile(file);
    if (!m.ok()) continue;
    auto labels = LabelsFromPattern("{dataset}_{content}_{style}_{take}", file.stem().string());
    if (labels.ok()) m->labels = *labels;
    m->labels.erase("dataset");
    m->labels.erase("take");
    clips.motions.push_back(std::move(m).value());
  }
  if (!clips.motions.empty()) {
    const int hips = clips.motions[0].skeleton.FindJoint("Hips");
    if (hips > 0) clips.pelvis = hips;
  }
  return clips;
}

// --- Import through the real import path ------------------------------------------------------

struct ImportStats {
  int64_t attempted = 0;
  int64_t stored = 0;
  int64_t failed = 0;
  double wall_s = 0;      // inside search::ImportFiles only
  double cpu_s = 0;       // process CPU inside search::ImportFiles
  double generate_s = 0;  // making and writing the BVH files (not part of the import)
  bool budget_hit = false;
  std::string first_error;
};

// Imports copies [from, to) made by `make` (a motion and the file stem to write it as) the way
// `mocapdb import` does: each chunk of kImportChunk copies is written as BVH files to `folder`
// (importers/bvh_writer.h; untimed), then search::ImportFiles reads, parses, hashes, labels
// (`labels_pattern` on the stem), prepares and stores them (timed), and the files are removed.
// Stops after the chunk during which `budget_s` of import time has passed. The stored ids are
// appended to *stored_ids in input order.
template <typename Make>
ImportStats ImportRange(Archive* archive, const search::CurrentConfig& config, int64_t from,
                        int64_t to, double budget_s, const fs::path& folder,
                        const std::string& labels_pattern, Make make,
                        std::vector<int64_t>* stored_ids = nullptr) {
  constexpr int64_t kImportChunk = 1000;  // files on disk at a time (about 100 MB of BVH)
  ImportStats stats;
  search::ImportBatchOptions options;
  options.labels_pattern = labels_pattern;
  options.sidecars = false;
  options.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  fs::create_directories(folder);
  for (int64_t begin = from; begin < to && !stats.budget_hit; begin += kImportChunk) {
    const int64_t end = std::min(to, begin + kImportChunk);
    const auto g0 = Clock::now();
    std::vector<fs::path> files;
    for (int64_t i = begin; i < end; ++i) {
      const auto [motion, stem] = make(i);
      files.push_back(folder / (stem + ".bvh"));
      std::ofstream(files.back(), std::ios::binary) << WriteBvh(motion, 0, motion.frame_count - 1);
    }
    stats.generate_s += Seconds(g0, Clock::now());
    const auto t0 = Clock::now();
    const double c0 = CpuSeconds();
    const std::vector<search::ImportedFile> outcomes =
        search::ImportFiles(archive, config, files, options, nullptr);
    stats.wall_s += Seconds(t0, Clock::now());
    stats.cpu_s += CpuSeconds() - c0;
    for (const search::ImportedFile& file : outcomes) {
      ++stats.attempted;
      if (file.status.ok() && file.kind == PutKind::kInserted) {
        ++stats.stored;
        if (stored_ids) stored_ids->push_back(file.motion_id);
      } else {
        ++stats.failed;
        if (stats.first_error.empty()) {
          stats.first_error = file.status.ok() ? file.path.string() + ": " + file.note
                                               : std::string(file.status.message());
        }
      }
    }
    for (const fs::path& file : files) fs::remove(file);
    if (stats.wall_s > budget_s) stats.budget_hit = end < to;
  }
  return stats;
}

// --- Queries ---------------------------------------------------------------------------------

struct QueryRun {
  std::vector<double> wall_ms, cpu_ms, filter_ms, coarse_ms, rerank_ms;
  std::vector<std::vector<int64_t>> hits;  // per query, best first
  double candidates = 0;                   // mean motions scored
  int errors = 0;
  std::string first_error;
};

QueryRun RunQueries(search::SearchSession* session, const std::vector<Motion>& queries,
                    const search::QueryOptions& options, size_t limit) {
  QueryRun run;
  const size_t n = std::min(limit, queries.size());
  for (size_t i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    const double c0 = CpuSeconds();
    auto r = session->Query(queries[i], options);
    run.cpu_ms.push_back((CpuSeconds() - c0) * 1e3);
    run.wall_ms.push_back(Seconds(t0, Clock::now()) * 1e3);
    std::vector<int64_t> ids;
    if (r.ok()) {
      for (const auto& h : r->hits) ids.push_back(h.motion_id);
      run.filter_ms.push_back(r->timing.filter_ms);
      run.coarse_ms.push_back(r->timing.coarse_ms);
      run.rerank_ms.push_back(r->timing.rerank_ms);
      run.candidates += r->candidates;
    } else {
      ++run.errors;
      if (run.first_error.empty()) run.first_error = std::string(r.status().message());
    }
    run.hits.push_back(std::move(ids));
  }
  if (n > 0) run.candidates /= static_cast<double>(n);
  return run;
}

double RecallAt(const std::vector<std::vector<int64_t>>& truth,
                const std::vector<std::vector<int64_t>>& got) {
  double sum = 0;
  const size_t n = std::min(truth.size(), got.size());
  for (size_t q = 0; q < n; ++q) {
    if (truth[q].empty()) {
      sum += 1;
      continue;
    }
    int hit = 0;
    for (int64_t id : truth[q]) {
      hit += std::count(got[q].begin(), got[q].end(), id) > 0 ? 1 : 0;
    }
    sum += static_cast<double>(hit) / static_cast<double>(truth[q].size());
  }
  return n > 0 ? sum / static_cast<double>(n) : 0;
}

// The exhaustive top-k of every query, streaming the stored rows `chunk` motions at a time
// (memory O(chunk), not O(archive)); ties by id as in SearchSession. Wall seconds in *seconds.
std::vector<std::vector<int64_t>> StreamedExact(const Archive& archive,
                                                const search::CurrentConfig& config,
                                                const std::vector<Motion>& queries, size_t limit,
                                                engine::Measure measure, double* seconds) {
  const auto t0 = Clock::now();
  const size_t nq = std::min(limit, queries.size());
  std::vector<engine::Prepared> prepared;
  for (size_t q = 0; q < nq; ++q)
    prepared.push_back(*engine::Prepare(queries[q], config.config.prepare));
  std::vector<std::vector<std::pair<double, int64_t>>> best(nq);
  auto all = archive.ListIds();
  const std::vector<int64_t> ids = all.ok() ? *all : std::vector<int64_t>{};
  constexpr size_t kChunk = 2000;
  for (size_t at = 0; at < ids.size(); at += kChunk) {
    std::vector<int64_t> chunk(ids.begin() + at, ids.begin() + std::min(ids.size(), at + kChunk));
    auto rows = archive.LoadPreparations(config.stored.id, &chunk, true);
    if (!rows.ok()) break;
    std::vector<engine::Prepared> decoded;
    std::vector<int64_t> row_ids;
    for (const auto& row : *rows) {
      auto p = engine::DecodePrepared(row.sequences);
      if (!p.ok()) continue;
      decoded.push_back(std::move(p).value());
      row_ids.push_back(row.motion_id);
    }
    std::vector<const engine::FeatureSequence*> ptrs;
    for (const auto& p : decoded) ptrs.push_back(&engine::SequenceFor(p, measure));
    for (size_t q = 0; q < nq; ++q) {
      const auto scores = engine::ScoreBatch(measure, engine::SequenceFor(prepared[q], measure),
                                             ptrs, engine::ScoreOptions{}, 0);
      auto& b = best[q];
      for (size_t i = 0; i < scores.size(); ++i) b.emplace_back(scores[i].score, row_ids[i]);
      std::sort(b.begin(), b.end(), [](const auto& x, const auto& y) {
        return x.first != y.first ? x.first > y.first : x.second < y.second;
      });
      if (b.size() > static_cast<size_t>(kTopK)) b.resize(kTopK);
    }
  }
  std::vector<std::vector<int64_t>> out(nq);
  for (size_t q = 0; q < nq; ++q) {
    for (const auto& [score, id] : best[q]) out[q].push_back(id);
  }
  *seconds = Seconds(t0, Clock::now());
  return out;
}

// Fraction of top-k hits whose content label equals the query's.
double ContentPrecision(search::SearchSession* session, const std::vector<Motion>& queries,
                        const std::vector<std::vector<int64_t>>& hits) {
  double sum = 0;
  int count = 0;
  for (size_t q = 0; q < hits.size(); ++q) {
    const auto want = queries[q].labels.find("content");
    if (want == queries[q].labels.end()) continue;
    for (int64_t id : hits[q]) {
      auto info = session->archive().Info(id);
      if (!info.ok()) continue;
      const auto got = info->labels.find("content");
      sum += got != info->labels.end() && got->second == want->second ? 1 : 0;
      ++count;
    }
  }
  return count > 0 ? sum / count : 0;
}

std::string Fmt(const char* format, double a, double b) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, a, b);
  return buf;
}

void PrintRun(const char* label, const QueryRun& run, const std::string& recall) {
  std::printf(
      "  %-22s wall med %8.2f p95 %8.2f | cpu med %8.2f p95 %8.2f | filter %.2f coarse "
      "%.2f rerank %.2f | scored %.0f | recall@10 %s%s\n",
      label, Median(run.wall_ms), Percentile(run.wall_ms, 0.95), Median(run.cpu_ms),
      Percentile(run.cpu_ms, 0.95), Median(run.filter_ms), Median(run.coarse_ms),
      Median(run.rerank_ms), run.candidates, recall.c_str(),
      run.errors ? (" ERRORS: " + run.first_error).c_str() : "");
}

// One row of the final table.
struct SizeRow {
  int64_t motions = 0;
  double import_rate = 0, cpu_per_motion_ms = 0, generate_s = 0;
  double update_ms = 0;
  std::string update_source;
  double build_ms = 0, reopen_ms = 0, disk_mb = 0;
  double coarse_cold_med = 0, coarse_warm_med = 0, coarse_warm_p95 = 0, coarse_cpu_med = 0;
  double exact_med = -1, exact_p95 = -1;
  double recall = 0, precision = 0;
  double rss_mb = 0;
};

SizeRow MeasureSize(const fs::path& path, int64_t motions, const ImportStats& import,
                    const std::vector<Motion>& queries, const Args& args) {
  SizeRow row;
  row.motions = motions;
  row.import_rate = import.stored / std::max(1e-9, import.wall_s);
  row.cpu_per_motion_ms = 1e3 * import.cpu_s / std::max<int64_t>(1, import.attempted);
  row.generate_s = import.generate_s;

  // The index update of the import path.
  {
    auto archive = Archive::Open(path, {});
    const auto t0 = Clock::now();
    auto session = search::SearchSession::Open(std::move(archive).value(), {});
    row.update_ms = Seconds(t0, Clock::now()) * 1e3;
    if (!session.ok()) {
      std::printf("  session open failed: %s\n", std::string(session.status().message()).c_str());
      return row;
    }
    row.update_source = search::IndexSourceName(session->index_source());
    if (!session->index_note().empty()) row.update_source += " (" + session->index_note() + ")";
    // A fresh FLANN build over the stored summaries.
    const search::CurrentConfig config{session->stored_configuration(), session->search_config()};
    auto rows = session->archive().LoadPreparations(config.stored.id, nullptr, false);
    if (rows.ok() && !rows->empty()) {
      std::vector<int64_t> ids;
      Eigen::MatrixXf points(static_cast<int>(rows->size()),
                             static_cast<int>((*rows)[0].summary.size()));
      for (size_t i = 0; i < rows->size(); ++i) {
        ids.push_back((*rows)[i].motion_id);
        points.row(static_cast<int>(i)) =
            Eigen::Map<const Eigen::RowVectorXf>((*rows)[i].summary.data(), points.cols());
      }
      const auto b0 = Clock::now();
      auto built = engine::CoarseIndex::Build(std::move(ids), std::move(points), {});
      row.build_ms = Seconds(b0, Clock::now()) * 1e3;
    }
  }
  row.disk_mb = DiskMb(path);  // every connection closed: checkpointed

  auto archive = Archive::Open(path, {});
  const auto t0 = Clock::now();
  auto session = search::SearchSession::Open(std::move(archive).value(), {});
  row.reopen_ms = Seconds(t0, Clock::now()) * 1e3;
  const search::CurrentConfig config{session->stored_configuration(), session->search_config()};
  std::printf(
      "  index update on open: %.0f ms (%s); fresh FLANN build: %.0f ms; reopen (%s): "
      "%.0f ms; disk %.1f MB\n",
      row.update_ms, row.update_source.c_str(), row.build_ms,
      search::IndexSourceName(session->index_source()), row.reopen_ms, row.disk_mb);

  const bool stream = motions > args.stream_exact_above;
  std::vector<engine::Measure> measures = {engine::Measure::kAltk};
  if (std::count(args.all_measures_at.begin(), args.all_measures_at.end(), motions) > 0) {
    measures.push_back(engine::Measure::kDtw);
    measures.push_back(engine::Measure::kAmss);
  }
  for (engine::Measure measure : measures) {
    const bool altk = measure == engine::Measure::kAltk;
    const size_t limit = altk ? queries.size() : static_cast<size_t>(args.slow_queries);
    std::printf("  %s, %zu top-10 queries (ms):\n",
                std::string(engine::MeasureName(measure)).c_str(), std::min(limit, queries.size()));
    search::QueryOptions coarse;
    coarse.measure = measure;
    coarse.k = kTopK;
    const QueryRun cold = RunQueries(&*session, queries, coarse, limit);
    std::vector<std::vector<int64_t>> truth;
    QueryRun exact_run;
    double stream_s = 0;
    if (stream) {
      truth = StreamedExact(session->archive(), config, queries, limit, measure, &stream_s);
    } else {
      search::QueryOptions exact = coarse;
      exact.exact = true;
      exact_run = RunQueries(&*session, queries, exact, limit);
      truth = exact_run.hits;
    }
    const QueryRun warm = RunQueries(&*session, queries, coarse, limit);
    const double recall = RecallAt(truth, warm.hits);
    char rtext[32];
    std::snprintf(rtext, sizeof(rtext), "%.3f", recall);
    PrintRun("coarse, cold cache", cold, rtext);
    if (!cold.wall_ms.empty()) {
      std::printf("  first coarse query of the session: %.0f ms wall, %.0f ms cpu\n",
                  cold.wall_ms[0], cold.cpu_ms[0]);
    }
    if (!stream) PrintRun("exact", exact_run, "1 (ref)");
    PrintRun("coarse, warm cache", warm, rtext);
    if (stream) {
      std::printf("  exact reference streamed in chunks: %.1f s for %zu queries (%.0f ms each)\n",
                  stream_s, truth.size(), 1e3 * stream_s / std::max<size_t>(1, truth.size()));
    } else if (altk && queries.size() >= 10) {
      // Check the streamed reference against the session's exact answer on a few queries.
      double s = 0;
      const auto streamed = StreamedExact(session->archive(), config, queries, 10, measure, &s);
      int same = 0;
      for (size_t q = 0; q < streamed.size(); ++q) same += streamed[q] == truth[q] ? 1 : 0;
      std::printf(
          "  streamed exact reference agrees with exact=true on %d/%zu queries (%.0f ms "
          "each)\n",
          same, streamed.size(), 1e3 * s / streamed.size());
    }
    if (altk) {
      row.coarse_cold_med = Median(cold.wall_ms);
      row.coarse_warm_med = Median(warm.wall_ms);
      row.coarse_warm_p95 = Percentile(warm.wall_ms, 0.95);
      row.coarse_cpu_med = Median(warm.cpu_ms);
      if (!stream) {
        row.exact_med = Median(exact_run.wall_ms);
        row.exact_p95 = Percentile(exact_run.wall_ms, 0.95);
      }
      row.recall = recall;
      row.precision = ContentPrecision(&*session, queries, warm.hits);
      std::printf("  content precision@10 (coarse): %.3f\n", row.precision);
    }
    for (int c : args.candidates_sweep) {
      search::QueryOptions swept = coarse;
      swept.candidates = c;
      const QueryRun run = RunQueries(&*session, queries, swept, limit);
      std::printf(
          "  candidates %5d: recall@10 %.3f, scored %.0f, wall %.1f ms, CPU %.1f ms "
          "(medians, warm)\n",
          c, RecallAt(truth, run.hits), run.candidates, Median(run.wall_ms), Median(run.cpu_ms));
    }
  }
  row.rss_mb = RssMb();
  std::printf("  resident memory after the queries: %.0f MB\n", row.rss_mb);
  return row;
}

// --- Partial matching ------------------------------------------------------------------------

struct LongMotion {
  Motion motion;
  std::vector<Piece> pieces;
};

LongMotion MakeLong(const Clips& clips, int64_t index, uint64_t seed) {
  LongMotion out;
  bench::Rng rng(bench::SeedFor(kLongStream ^ (seed << 8), static_cast<uint64_t>(index)));
  const int count = 5 + rng.Below(6);
  out.motion.name = "long-" + std::to_string(index);
  for (int p = 0; p < count; ++p) {
    const int clip = rng.Below(static_cast<int>(clips.motions.size()));
    const auto copy = bench::PerturbClip(clips.motions[clip], {}, rng.Uniform() * 1e18,
                                         std::to_string(index) + "." + std::to_string(p));
    out.pieces.push_back(bench::AppendClip(&out.motion, copy.motion, clips.pelvis, clip));
  }
  out.motion.name = "long-" + std::to_string(index);
  out.motion.source.clear();
  out.motion.labels = {{"kind", "long"}, {"pieces", std::to_string(count)}};
  return out;
}

void PartialRun(const Clips& clips, const Args& args) {
  std::printf(
      "\n== partial matching: %d long motions (5-10 perturbed clips each), planted "
      "%d-frame segments\n",
      args.partial, kPlantFrames);
  const fs::path path = args.dir / "partial.mocapdb";
  std::vector<int64_t> ids;
  if (args.reuse_partial && fs::exists(path)) {
    // The archive of an earlier run with --keep (same --seed and --partial): its ids in
    // import order are those ImportRange returned.
    Archive archive = std::move(Archive::Open(path, {})).value();
    ids = archive.ListIds().value();
    if (static_cast<int>(ids.size()) != args.partial) ids.clear();
    std::printf("  reusing %s: %zu motions%s\n", path.c_str(), ids.size(),
                ids.empty() ? " (wrong size: rebuilt)" : "");
  }
  const bool reused = !ids.empty();
  if (!reused) {
    for (const char* s : {"", "-wal", "-shm"}) fs::remove(path.string() + s);
  }
  OpenOptions create;
  create.create_if_missing = true;
  ImportStats import;
  double junction_gap_cm = 0;
  if (!reused) {
    Archive archive = std::move(Archive::Open(path, create)).value();
    const search::CurrentConfig config = *search::EnsureCurrentConfiguration(&archive, true);
    auto make_long = [&](int64_t i) {
      return std::pair(MakeLong(clips, i, args.seed).motion, "long-" + std::to_string(i));
    };
    import = ImportRange(&archive, config, 0, args.partial, args.budget_min * 60,
                         args.dir / "partial_files", "", make_long, &ids);
  }
  {
    // The joins: the pelvis must carry on (ground plane) from one piece to the next.
    const LongMotion sample = MakeLong(clips, 0, args.seed);
    for (size_t p = 1; p < sample.pieces.size(); ++p) {
      const int a = sample.pieces[p].first_frame - 1, b = a + 1, j = 3 * clips.pelvis;
      const double dx = sample.motion.positions(b, j) - sample.motion.positions(a, j);
      const double dz = sample.motion.positions(b, j + 2) - sample.motion.positions(a, j + 2);
      junction_gap_cm = std::max(junction_gap_cm, std::hypot(dx, dz));
    }
  }
  double open_ms = 0;
  {
    // The import path's index build, then every connection closes (checkpoint) for the size.
    const auto t0 = Clock::now();
    auto first = search::SearchSession::Open(std::move(Archive::Open(path, {})).value(), {});
    open_ms = Seconds(t0, Clock::now()) * 1e3;
    if (!first.ok()) {
      std::printf("  open failed: %s\n", std::string(first.status().message()).c_str());
      return;
    }
  }
  std::printf(
      "  import: %lld motions in %.1f s (%.1f motions/s, cpu %.1f s), failed %lld %s; "
      "index build on open %.0f ms; disk %.1f MB; largest pelvis step at a join "
      "(sample): %.1f cm\n",
      static_cast<long long>(import.stored), import.wall_s,
      import.stored / std::max(1e-9, import.wall_s), import.cpu_s,
      static_cast<long long>(import.failed), import.first_error.c_str(), open_ms, DiskMb(path),
      junction_gap_cm);
  auto session =
      search::SearchSession::Open(std::move(Archive::Open(path, {})).value(), args.partial_session);
  if (!session.ok()) {
    std::printf("  open failed: %s\n", std::string(session.status().message()).c_str());
    return;
  }

  // Planted queries: a random stored long motion, a random piece of >= 40 frames, a random
  // start inside it; the 40 frames with fresh 0.3 cm jitter of every joint (positions only:
  // a query clip is never stored).
  struct Plant {
    Motion clip;
    int64_t id;
    int start;
    int source_clip;
  };
  std::vector<Plant> plants;
  std::map<int64_t, std::vector<Piece>> pieces_of;  // by motion id, for the source-clip check
  bench::Rng rng(bench::SeedFor(kPlantStream, args.seed));
  for (int q = 0; q < args.partial_queries && !ids.empty(); ++q) {
    const int64_t index = rng.Below(static_cast<int>(ids.size()));
    const LongMotion lm = MakeLong(clips, index, args.seed);
    std::vector<const Piece*> fit;
    for (const Piece& p : lm.pieces) {
      if (p.last_frame - p.first_frame + 1 >= kPlantFrames) fit.push_back(&p);
    }
    if (fit.empty()) continue;
    const Piece& piece = *fit[rng.Below(static_cast<int>(fit.size()))];
    const int start =
        piece.first_frame + rng.Below(piece.last_frame - piece.first_frame + 2 - kPlantFrames);
    auto clip = SliceFrames(lm.motion, start, start + kPlantFrames - 1);
    for (int f = 0; f < clip->frame_count; ++f) {
      for (int c = 0; c < clip->positions.cols(); ++c) {
        clip->positions(f, c) += static_cast<float>(0.3 * rng.Normal());
      }
    }
    plants.push_back({std::move(clip).value(), ids[index], start, piece.source_clip});
  }
  // Pieces of every motion that appears in a result (regenerated on demand; deterministic).
  auto pieces_for = [&](int64_t id) -> const std::vector<Piece>& {
    auto it = pieces_of.find(id);
    if (it != pieces_of.end()) return it->second;
    const auto pos = std::find(ids.begin(), ids.end(), id);
    std::vector<Piece> pieces;
    if (pos != ids.end()) pieces = MakeLong(clips, pos - ids.begin(), args.seed).pieces;
    return pieces_of.emplace(id, std::move(pieces)).first->second;
  };

  // The window index: built by the first partial query of a writable session (timed here on its
  // own), then loaded by the next session.
  {
    const auto t0 = Clock::now();
    const double c0 = CpuSeconds();
    const Status built = session->EnsureWindowIndex();
    const double build_ms = Seconds(t0, Clock::now()) * 1e3, build_cpu = (CpuSeconds() - c0) * 1e3;
    if (!built.ok()) {
      std::printf("  window index failed: %s\n", std::string(built.message()).c_str());
      return;
    }
    const int64_t windows = session->window_index()->windows();
    auto again = search::SearchSession::Open(std::move(Archive::Open(path, {})).value(),
                                             args.partial_session);
    // What a planted query loads: the header and its scale's part (SQLite read, then decode).
    {
      Archive reader = std::move(Archive::Open(path, {})).value();
      const int scale = engine::WindowScaleOf(args.partial_session.windows, kPlantFrames);
      const auto r0 = Clock::now();
      auto header = reader.LoadWindowIndexPart(again->stored_configuration().id, 0);
      auto part = reader.LoadWindowIndexPart(again->stored_configuration().id, 1 + scale);
      const auto r1 = Clock::now();
      auto decoded =
          engine::WindowIndex::Deserialize(header->data, args.partial_session.windows.index);
      const Status scale_ok =
          decoded.ok() ? decoded->LoadScale(scale, part->data) : decoded.status();
      std::printf(
          "  a %d-frame query reads the header (%.2f MB) and scale %d (%.1f MB) in %.0f ms, "
          "decodes them in %.0f ms (%s)\n",
          kPlantFrames, header->data.size() / 1e6, scale, part->data.size() / 1e6,
          Seconds(r0, r1) * 1e3, Seconds(r1, Clock::now()) * 1e3, scale_ok.ok() ? "ok" : "failed");
    }
    const auto t1 = Clock::now();
    const Status loaded = again->EnsureWindowIndex();  // every scale
    std::printf(
        "  window index: %lld windows of %d motions, built in %.0f ms (cpu %.0f), every scale "
        "loaded by the next session in %.0f ms (%s); disk now %.1f MB\n",
        static_cast<long long>(windows), session->window_index()->motions(), build_ms, build_cpu,
        Seconds(t1, Clock::now()) * 1e3,
        loaded.ok() ? search::IndexSourceName(again->window_index_source()) : "failed",
        DiskMb(path));
  }

  // Each query windowed (the default: the window index names the candidates) and exact (every
  // motion scanned); recall@10 of the windowed top 10 against the exact one.
  std::printf("  %-6s %-21s %7s %9s %9s %9s %9s %9s %10s %11s %12s\n", "measure", "candidates",
              "queries", "wall_med", "wall_p95", "cpu_med", "cpu_p95", "recall@10", "planted@1",
              "planted@10", "same_clip@1");
  // AMSS: the window index ("window"), then the subsequence estimate ("est pP": P Dinkelbach
  // passes) at each candidate count; each row's coarse filter is checked on every query.
  struct Run {
    std::string label;
    int candidates = 0;
    search::PartialAmssFilter filter = search::PartialAmssFilter::kWindowIndex;
    int passes = 0;
    double lambda = -1.0;
    int stride = 1;
  };
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    if (args.partial_measures.find(engine::MeasureName(measure)) == std::string::npos) continue;
    const size_t limit = measure == engine::Measure::kAltk
                             ? plants.size()
                             : std::min(plants.size(), static_cast<size_t>(args.slow_queries));
    std::vector<Run> runs;
    runs.push_back({"exact", -1, search::PartialAmssFilter::kWindowIndex, 0, -1.0});
    const bool amss = measure == engine::Measure::kAmss;
    std::vector<int> counts = {0};
    counts.insert(counts.end(), args.candidates_sweep.begin(), args.candidates_sweep.end());
    for (int c : counts) {
      runs.push_back(
          {(amss ? "window " : "") + (c == 0 ? std::string("default") : std::to_string(c)), c,
           search::PartialAmssFilter::kWindowIndex, 0, -1.0});
    }
    if (amss && limit > 0) {
      // The first estimate query makes every motion's sketch (kept by the session): timed apart.
      search::QueryOptions warm;
      warm.measure = measure;
      warm.k = kTopK;
      warm.partial = true;
      const auto t0 = Clock::now();
      const double c0 = CpuSeconds();
      auto r = session->Query(plants[0].clip, warm);
      std::printf(
          "  amss: the first estimate query (axes and %zu sketches made) took %.0f ms (cpu %.0f), "
          "coarse filter \"%s\"\n",
          session->amss_sketches(), Seconds(t0, Clock::now()) * 1e3, (CpuSeconds() - c0) * 1e3,
          r.ok() ? r->coarse_filter.c_str() : "failed");
      for (int stride : args.amss_strides) {
        for (double lambda : args.amss_lambdas) {
          for (int p : args.amss_passes) {
            for (int c : args.amss_candidates) {
              const std::string start = lambda < 0 ? " least" : Fmt(" l%.2f", lambda, 0);
              const std::string thin = stride == 1 ? "" : " s" + std::to_string(stride);
              runs.push_back({"est p" + std::to_string(p) + start + thin + " " +
                                  (c == 0 ? std::string("default") : std::to_string(c)),
                              c, search::PartialAmssFilter::kSubsequenceEstimate, p, lambda,
                              stride});
            }
          }
        }
      }
    }
    std::vector<std::vector<int64_t>> exact_top(limit);
    for (const Run& run : runs) {
      const bool exact = run.candidates < 0;
      std::vector<double> wall, cpu;
      int at1 = 0, at10 = 0, same = 0, wrong_filter = 0;
      double recall = 0;
      for (size_t q = 0; q < limit; ++q) {
        search::QueryOptions options;
        options.measure = measure;
        options.k = kTopK;
        options.partial = true;
        options.exact = exact;
        if (!exact) options.candidates = run.candidates;
        options.partial_amss_filter = run.filter;
        if (run.passes > 0) options.partial_amss.passes = run.passes;
        options.partial_amss.initial_lambda = run.lambda;
        options.partial_amss.stride = run.stride;
        const auto t0 = Clock::now();
        const double c0 = CpuSeconds();
        auto r = session->Query(plants[q].clip, options);
        cpu.push_back((CpuSeconds() - c0) * 1e3);
        wall.push_back(Seconds(t0, Clock::now()) * 1e3);
        if (!r.ok() || r->hits.empty()) continue;
        if (!exact) {
          const bool estimate =
              run.filter == search::PartialAmssFilter::kSubsequenceEstimate && amss;
          const std::string& want = estimate ? "subsequence AMSS estimate" : "window index";
          wrong_filter += r->coarse_filter == want ? 0 : 1;
        }
        std::vector<int64_t> top;
        for (const auto& hit : r->hits) top.push_back(hit.motion_id);
        if (exact) {
          exact_top[q] = top;
        } else {
          int found = 0;
          for (int64_t id : top) {
            found += std::count(exact_top[q].begin(), exact_top[q].end(), id) > 0 ? 1 : 0;
          }
          recall += static_cast<double>(found) / std::max<size_t>(1, exact_top[q].size());
        }
        for (size_t h = 0; h < r->hits.size(); ++h) {
          const auto& hit = r->hits[h];
          const bool right = hit.motion_id == plants[q].id &&
                             std::abs(hit.score.start_frame - plants[q].start) <= kPlantTolerance;
          if (right) {
            at1 += h == 0 ? 1 : 0;
            ++at10;
            break;
          }
        }
        const auto& top_hit = r->hits[0];
        const int mid = (top_hit.score.start_frame + top_hit.score.end_frame) / 2;
        for (const Piece& p : pieces_for(top_hit.motion_id)) {
          if (mid >= p.first_frame && mid <= p.last_frame) {
            same += p.source_clip == plants[q].source_clip ? 1 : 0;
            break;
          }
        }
      }
      const double n = std::max<size_t>(1, limit);
      const std::string recall_text = exact ? "-" : std::to_string(recall / n).substr(0, 5);
      std::printf("  %-6s %-21s %7zu %9.1f %9.1f %9.1f %9.1f %9s %10.2f %11.2f %12.2f%s\n",
                  std::string(engine::MeasureName(measure)).c_str(), run.label.c_str(), limit,
                  Median(wall), Percentile(wall, 0.95), Median(cpu), Percentile(cpu, 0.95),
                  recall_text.c_str(), at1 / n, at10 / n, same / n,
                  wrong_filter > 0
                      ? Fmt("  (%.0f queries not filtered as labelled)", wrong_filter, 0).c_str()
                      : "");
    }
  }
}  // namespace

Args ParseArgs(int argc, char** argv) {
  Args args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* key) -> std::optional<std::string> {
      const std::string prefix = std::string(key) + "=";
      if (a.rfind(prefix, 0) == 0) return a.substr(prefix.size());
      return std::nullopt;
    };
    if (auto v = value("--sizes")) {
      args.sizes = ParseIntList(*v);
    } else if (auto v = value("--queries")) {
      args.queries = std::atoi(v->c_str());
    } else if (auto v = value("--seed")) {
      args.seed = std::strtoull(v->c_str(), nullptr, 10);
    } else if (auto v = value("--dir")) {
      args.dir = *v;
    } else if (auto v = value("--budget-min")) {
      args.budget_min = std::atof(v->c_str());
    } else if (auto v = value("--partial")) {
      args.partial = std::atoi(v->c_str());
    } else if (auto v = value("--window-trees")) {
      args.partial_session.windows.index.trees = std::atoi(v->c_str());
    } else if (auto v = value("--window-checks")) {
      args.partial_session.windows.index.checks = std::atoi(v->c_str());
    } else if (auto v = value("--window-min")) {
      args.partial_session.windows.min_window = std::atoi(v->c_str());
    } else if (auto v = value("--window-segments")) {
      args.partial_session.windows.segments = std::atoi(v->c_str());
    } else if (auto v = value("--window-components")) {
      args.partial_session.windows.components = std::atoi(v->c_str());
    } else if (auto v = value("--partial-queries")) {
      args.partial_queries = std::atoi(v->c_str());
    } else if (auto v = value("--slow-queries")) {
      args.slow_queries = std::atoi(v->c_str());
    } else if (auto v = value("--all-measures-at")) {
      args.all_measures_at = ParseIntList(*v);
    } else if (auto v = value("--stream-exact-above")) {
      args.stream_exact_above = std::atoi(v->c_str());
    } else if (auto v = value("--candidates-sweep")) {
      args.candidates_sweep = ParseIntList(*v);
    } else if (a == "--keep") {
      args.keep = true;
    } else if (a == "--reuse-partial") {
      args.reuse_partial = true;
    } else if (a == "--reuse") {
      args.reuse = true;
    } else if (auto v = value("--amss-passes")) {
      args.amss_passes = ParseIntList(*v);
    } else if (auto v = value("--amss-strides")) {
      args.amss_strides = ParseIntList(*v);
    } else if (auto v = value("--amss-candidates")) {
      args.amss_candidates = ParseIntList(*v);
    } else if (auto v = value("--amss-lambdas")) {
      args.amss_lambdas.clear();
      for (size_t at = 0; at <= v->size();) {
        const size_t comma = std::min(v->find(',', at), v->size());
        args.amss_lambdas.push_back(std::atof(v->substr(at, comma - at).c_str()));
        at = comma + 1;
      }
    } else if (auto v = value("--partial-measures")) {
      args.partial_measures = *v;
    } else {
      std::fprintf(stderr, "growing_archive_bench: unknown argument %s\n", a.c_str());
      std::exit(2);
    }
  }
  std::sort(args.sizes.begin(), args.sizes.end());
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress shows when redirected to a file
  const Args args = ParseArgs(argc, argv);
  const fs::path data = fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  if (!fs::is_directory(data)) {
    std::printf("skipped: %s not found\n", data.c_str());
    return 0;
  }
  const Clips clips = LoadClips(data);
  if (clips.motions.empty()) {
    std::printf("no clips could be read from %s\n", data.c_str());
    return 1;
  }
  std::printf("%zu Bandai Namco clips; %u hardware threads; seed %llu; archive in %s\n",
              clips.motions.size(), std::thread::hardware_concurrency(),
              static_cast<unsigned long long>(args.seed), args.dir.c_str());
  fs::create_directories(args.dir);
  const int64_t n_clips = static_cast<int64_t>(clips.motions.size());
  const bench::PerturbOptions perturb;
  // Copy i as a BVH file named <content>_<style>_<i>.bvh, labelled from its name on import.
  auto make_copy = [&](int64_t i) {
    Motion copy =
        bench::PerturbClip(clips.motions[i % n_clips], perturb,
                           bench::SeedFor(kArchiveStream ^ (args.seed << 8), i), std::to_string(i))
            .motion;
    std::string stem =
        copy.labels["content"] + "_" + copy.labels["style"] + "_" + std::to_string(i);
    return std::pair(std::move(copy), std::move(stem));
  };
  std::vector<Motion> queries;
  for (int q = 0; q < args.queries; ++q) {
    bench::Rng pick(bench::SeedFor(kQueryStream ^ (args.seed << 8), q));
    const int clip = pick.Below(static_cast<int>(n_clips));
    queries.push_back(
        bench::PerturbClip(clips.motions[clip], perturb,
                           bench::SeedFor(kQueryStream ^ (args.seed << 8), 1000000 + q),
                           "q" + std::to_string(q))
            .motion);
  }

  std::vector<SizeRow> rows;
  if (!args.sizes.empty() && args.sizes.back() > 0) {
    const fs::path path = args.dir / "growing.mocapdb";
    int64_t have = 0;
    if (args.reuse && args.sizes.size() == 1 && fs::exists(path)) {
      have = std::move(Archive::Open(path, {})).value().motion_count();
      std::printf("reusing %s: %lld motions%s\n", path.c_str(), static_cast<long long>(have),
                  have == args.sizes[0] ? "" : " (wrong size: rebuilt)");
      if (have != args.sizes[0]) have = 0;
    }
    if (have == 0) {
      for (const char* s : {"", "-wal", "-shm"}) fs::remove(path.string() + s);
    }
    OpenOptions create;
    create.create_if_missing = true;
    for (int size : args.sizes) {
      std::printf("\n== %d motions\n", size);
      ImportStats import;
      if (have < size) {
        Archive archive = std::move(Archive::Open(path, create)).value();
        const search::CurrentConfig config = *search::EnsureCurrentConfiguration(&archive, true);
        import = ImportRange(&archive, config, have, size, args.budget_min * 60,
                             args.dir / "import_files", "{content}_{style}_{copy}", make_copy);
        have = archive.motion_count();
      }
      std::printf(
          "  import %lld motions (BVH files through search::ImportFiles): %.1f s wall, %.1f s cpu "
          "(%.1f motions/s; writing the files took %.1f s more, not counted), failed %lld%s%s\n",
          static_cast<long long>(import.stored), import.wall_s, import.cpu_s,
          import.stored / std::max(1e-9, import.wall_s), import.generate_s,
          static_cast<long long>(import.failed),
          import.first_error.empty() ? "" : (": " + import.first_error).c_str(),
          import.budget_hit ? " -- time budget reached, archive stops here" : "");
      rows.push_back(MeasureSize(path, have, import, queries, args));
      if (import.budget_hit) break;
    }
    if (!args.keep) {
      for (const char* s : {"", "-wal", "-shm"}) fs::remove(path.string() + s);
    }
  }
  if (args.partial > 0) PartialRun(clips, args);

  std::printf("\n== summary (A-LTK, top-10, %d queries; ms are medians unless p95)\n",
              args.queries);
  std::printf("%8s %9s %8s %6s %10s %9s %9s %9s %9s %9s %9s %9s %9s %8s %7s\n", "motions",
              "import/s", "cpu_ms/m", "gen_s", "update_ms", "build_ms", "disk_MB", "cold_ms",
              "warm_ms", "warm_p95", "cpu_ms", "exact_ms", "exact_p95", "recall", "prec");
  for (const SizeRow& r : rows) {
    std::printf(
        "%8lld %9.1f %8.1f %6.1f %10.0f %9.0f %9.1f %9.2f %9.2f %9.2f %9.2f %9s %9s "
        "%8.3f %7.3f\n",
        static_cast<long long>(r.motions), r.import_rate, r.cpu_per_motion_ms, r.generate_s,
        r.update_ms, r.build_ms, r.disk_mb, r.coarse_cold_med, r.coarse_warm_med, r.coarse_warm_p95,
        r.coarse_cpu_med, r.exact_med < 0 ? "stream" : Fmt("%.1f", r.exact_med, 0).c_str(),
        r.exact_p95 < 0 ? "stream" : Fmt("%.1f", r.exact_p95, 0).c_str(), r.recall, r.precision);
  }
  if (!args.keep) fs::remove_all(args.dir);
  return 0;
}
