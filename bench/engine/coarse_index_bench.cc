// File: bench/engine/coarse_index_bench.cc
//
// What the FLANN coarse index (engine/coarse_index.h) costs and how well it prunes. Figures only,
// never pass/fail (house rule 15). Runs, in this order:
//   1. synthetic: points shaped like summary vectors (clustered, low intrinsic rank, correlated
//      dimensions, the way PAA summaries of motions of a few kinds are) at n = 1,000 / 10,000 /
//      100,000 and d = 32 / 64 / 128, 200 held-out queries from the same distribution:
//        build time per trees in {1, 4, 8}; Serialize time and bytes with and without the trees;
//        Deserialize time loading the trees vs rebuilding; per-query time for k = 50 and
//        recall@50 against brute force for checks in {32, 128, 512, 2048, exact};
//        baseline: brute force (one Eigen matrix-vector product + partial sort per query), timed
//        in the same process.
//   2. real: the 174 Bandai Namco clips, Prepare(motion, PrepareOptions{}) then SummaryVector
//      (PAA, 8 segments; 528 values), raw and reduced by PCA to 32: recall@10 for the same grid
//      (leave-one-out: the query's own point is excluded from both answers).
// Usage: coarse_index_bench [--quick]   (--quick: n up to 10,000, d = 64 only)
#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include "engine/coarse_index.h"
#include "engine/pca.h"
#include "engine/prepare.h"
#include "engine/summary.h"
#include "importers/motion_files.h"

namespace mocapdb::engine {
namespace {

using Clock = std::chrono::steady_clock;
using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Clustered, low-rank, correlated data: 40 clusters in a 12-dimensional latent space, mapped
// linearly to d dimensions, plus a little isotropic noise.
struct Synthetic {
  Eigen::MatrixXf points;
  Eigen::MatrixXf queries;
};

Synthetic MakeSynthetic(int n, int d, int queries, unsigned seed) {
  constexpr int kLatent = 12;
  constexpr int kClusters = 40;
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  Eigen::MatrixXf map(kLatent, d), centres(kClusters, kLatent);
  for (Eigen::Index i = 0; i < map.size(); ++i) map.data()[i] = normal(rng);
  for (Eigen::Index i = 0; i < centres.size(); ++i) centres.data()[i] = 3 * normal(rng);
  std::uniform_int_distribution<int> cluster(0, kClusters - 1);
  auto draw = [&](int rows) {
    Eigen::MatrixXf latent(rows, kLatent);
    for (int i = 0; i < rows; ++i) {
      latent.row(i) = centres.row(cluster(rng));
      for (int j = 0; j < kLatent; ++j) latent(i, j) += normal(rng);
    }
    Eigen::MatrixXf out = latent * map;
    for (Eigen::Index i = 0; i < out.size(); ++i) out.data()[i] += 0.3f * normal(rng);
    return out;
  };
  return {draw(n), draw(queries)};
}

// Exact k nearest ids of `q` among the rows of `points`, skipping `exclude` (or -1). Squared
// distances as |p|^2 - 2 p.q (+ |q|^2, the same for every row): one matrix-vector product.
std::vector<int64_t> BruteForce(const RowMatrix& points, const Eigen::VectorXf& norms,
                                const Eigen::VectorXf& q, int k, int64_t exclude) {
  const Eigen::VectorXf dist = norms - 2 * (points * q);
  std::vector<int64_t> order(points.rows());
  std::iota(order.begin(), order.end(), 0);
  if (exclude >= 0) order.erase(order.begin() + exclude);
  const size_t m = std::min<size_t>(k, order.size());
  std::partial_sort(order.begin(), order.begin() + m, order.end(), [&](int64_t a, int64_t b) {
    return dist(a) != dist(b) ? dist(a) < dist(b) : a < b;
  });
  order.resize(m);
  return order;
}

// The fastest of `reps` runs of `f`, in milliseconds (the machine is shared).
template <typename F>
double BestMs(int reps, F&& f) {
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    const auto start = Clock::now();
    f();
    best = std::min(best, Seconds(start) * 1e3);
  }
  return best;
}

double Recall(const std::vector<std::vector<int64_t>>& truth,
              const std::vector<std::vector<int64_t>>& got) {
  size_t hits = 0, total = 0;
  for (size_t q = 0; q < truth.size(); ++q) {
    const std::unordered_set<int64_t> want(truth[q].begin(), truth[q].end());
    for (int64_t id : got[q]) hits += want.count(id);
    total += truth[q].size();
  }
  return total == 0 ? 1.0 : static_cast<double>(hits) / static_cast<double>(total);
}

void RunSynthetic(int n, int d) {
  constexpr int kQueries = 200;
  constexpr int kK = 50;
  constexpr int kReps = 3;
  const Synthetic data = MakeSynthetic(n, d, kQueries, 1000u + n + d);
  const RowMatrix rows = data.points;
  const Eigen::VectorXf norms = rows.rowwise().squaredNorm();
  std::vector<int64_t> ids(n);
  std::iota(ids.begin(), ids.end(), 0);

  // Baseline: brute force.
  std::vector<std::vector<int64_t>> truth(kQueries);
  const double brute_us =
      BestMs(kReps,
             [&] {
               for (int q = 0; q < kQueries; ++q) {
                 truth[q] = BruteForce(rows, norms, data.queries.row(q).transpose(), kK, -1);
               }
             }) /
      kQueries * 1e3;
  std::printf("\n## n = %d, d = %d   (baseline brute force: %.1f us/query, recall 1)\n", n, d,
              brute_us);
  std::printf("%-6s %10s %10s %10s %10s %10s %10s %10s\n", "trees", "build_ms", "ser_ms", "ser_MB",
              "ser_pts_ms", "pts_MB", "load_ms", "rebuild_ms");
  std::vector<std::string> blobs;
  for (int trees : {1, 4, 8}) {
    CoarseIndexOptions options;
    options.trees = trees;
    Result<CoarseIndex> built = Status::Internal("bench", "not built");
    const double build_ms =
        BestMs(kReps, [&] { built = CoarseIndex::Build(ids, data.points, options); });
    if (!built.ok()) {
      std::printf("build failed: %s\n", built.status().ToString().c_str());
      return;
    }
    std::string with_trees, without_trees;
    const double ser_ms = BestMs(kReps, [&] { with_trees = built->Serialize(); });
    CoarseIndexOptions points_only = options;
    points_only.serialize_trees = false;
    Result<CoarseIndex> copy = CoarseIndex::Deserialize(with_trees, points_only);
    const double ser_pts_ms = BestMs(kReps, [&] { without_trees = copy->Serialize(); });
    bool ok = true;
    const double load_ms =
        BestMs(kReps, [&] { ok = CoarseIndex::Deserialize(with_trees, options).ok() && ok; });
    const double rebuild_ms =
        BestMs(kReps, [&] { ok = CoarseIndex::Deserialize(without_trees, options).ok() && ok; });
    std::printf("%-6d %10.1f %10.1f %10.2f %10.1f %10.2f %10.1f %10.1f%s\n", trees, build_ms,
                ser_ms, with_trees.size() / 1e6, ser_pts_ms, without_trees.size() / 1e6, load_ms,
                rebuild_ms, ok ? "" : "  (deserialize failed)");
    blobs.push_back(std::move(with_trees));
  }
  // The same trees for every checks value: each row loads the stored forest with other checks.
  std::printf("%-6s %-8s %10s %10s %8s\n", "trees", "checks", "query_us", "recall@50", "speedup");
  int blob = 0;
  for (int trees : {1, 4, 8}) {
    for (int checks : {32, 128, 512, 2048, kExactChecks}) {
      if (checks == kExactChecks && trees != 1) continue;  // exact search uses one tree
      CoarseIndexOptions options;
      options.trees = trees;
      options.checks = checks;
      Result<CoarseIndex> index = CoarseIndex::Deserialize(blobs[blob], options);
      std::vector<std::vector<int64_t>> got(kQueries);
      const double us = BestMs(kReps,
                               [&] {
                                 for (int q = 0; q < kQueries; ++q) {
                                   got[q].clear();
                                   for (const auto& [id, dist] :
                                        index->Knn(data.queries.row(q).transpose(), kK)) {
                                     got[q].push_back(id);
                                   }
                                 }
                               }) /
                        kQueries * 1e3;
      std::printf("%-6d %-8s %10.1f %10.3f %8.1f\n", trees,
                  checks == kExactChecks ? "exact" : std::to_string(checks).c_str(), us,
                  Recall(truth, got), brute_us / us);
    }
    ++blob;
  }
}

void RunReal() {
  const std::filesystem::path dir =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  if (!std::filesystem::is_directory(dir)) {
    std::printf("\n## real: skipped, %s not found\n", dir.c_str());
    return;
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".bvh") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  const SummaryOptions summary;
  Eigen::MatrixXf raw;
  for (size_t i = 0; i < files.size(); ++i) {
    Result<Motion> motion = ReadMotionFile(files[i]);
    if (!motion.ok()) continue;
    Result<Prepared> prepared = Prepare(*motion, PrepareOptions{});
    if (!prepared.ok()) continue;
    const Eigen::VectorXf v = SummaryVector(prepared->poses, summary);
    if (raw.size() == 0) raw.resize(static_cast<Eigen::Index>(files.size()), v.size());
    raw.row(static_cast<Eigen::Index>(i)) = v.transpose();
  }
  const PcaModel pca = FitPca(raw, 32);
  Eigen::MatrixXf reduced(raw.rows(), 32);
  for (Eigen::Index i = 0; i < raw.rows(); ++i) {
    reduced.row(i) = Project(pca, raw.row(i).transpose()).transpose();
  }
  const double kept =
      pca.variances.sum() /
      (raw.rowwise() - raw.colwise().mean()).array().square().colwise().mean().sum();
  std::printf(
      "\n## real: %d Bandai clips, PAA 8 segments (%d values); PCA 32 keeps %.1f%% of "
      "the variance\n",
      static_cast<int>(raw.rows()), static_cast<int>(raw.cols()), 100 * kept);
  std::printf("%-8s %-6s %-8s %10s\n", "summary", "trees", "checks", "recall@10");
  constexpr int kK = 10;
  for (const auto& [name, points] :
       {std::pair<const char*, const Eigen::MatrixXf*>{"raw528", &raw}, {"pca32", &reduced}}) {
    const RowMatrix rows = *points;
    const Eigen::VectorXf norms = rows.rowwise().squaredNorm();
    std::vector<int64_t> ids(points->rows());
    std::iota(ids.begin(), ids.end(), 0);
    std::vector<std::vector<int64_t>> truth(ids.size());
    for (size_t q = 0; q < ids.size(); ++q) {
      truth[q] = BruteForce(rows, norms, points->row(q).transpose(), kK, static_cast<int64_t>(q));
    }
    for (int trees : {1, 4, 8}) {
      for (int checks : {32, 128, 512, kExactChecks}) {
        if (checks == kExactChecks && trees != 1) continue;
        CoarseIndexOptions options;
        options.trees = trees;
        options.checks = checks;
        Result<CoarseIndex> index = CoarseIndex::Build(ids, *points, options);
        std::vector<std::vector<int64_t>> got(ids.size());
        for (size_t q = 0; q < ids.size(); ++q) {
          const int64_t self = static_cast<int64_t>(q);
          got[q] = {};
          for (const auto& [id, dist] : index->KnnFiltered(
                   points->row(q).transpose(), kK, [self](int64_t id) { return id != self; })) {
            got[q].push_back(id);
          }
        }
        std::printf("%-8s %-6d %-8s %10.3f\n", name, trees,
                    checks == kExactChecks ? "exact" : std::to_string(checks).c_str(),
                    Recall(truth, got));
      }
    }
  }
}

}  // namespace
}  // namespace mocapdb::engine

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::printf(
      "# coarse_index_bench: times are wall clock, one thread; recall against brute "
      "force\n");
  for (int n : {1000, 10000, 100000}) {
    if (quick && n > 10000) continue;
    for (int d : {32, 64, 128}) {
      if (quick && d != 64) continue;
      mocapdb::engine::RunSynthetic(n, d);
    }
  }
  mocapdb::engine::RunReal();
  return 0;
}
