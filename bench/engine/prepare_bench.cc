// Benchmark: engine::Prepare on the 174 real Bandai Namco BVH files (read and parsed once,
// before timing). Runs, each reporting µs per Prepare (one motion) as time per iteration:
//   BM_Prepare/default   Prepare with PrepareOptions{} (root-relative, keep_fraction 0.5, (7), t=0)
//   BM_Prepare/paper     Prepare with PaperPreset() (world coordinates, delta 1.0, epsilon 0.1)
//   BM_Naive/default     the baseline: the same computation with plain loops over std::vector
//   BM_Naive/paper       (double arithmetic, no Eigen, a full sort for the fraction mode)
// The ratio naive / Prepare is the figure to report, with the absolute times. Timing is
// reported, never asserted.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "engine/prepare.h"
#include "importers/bvh_reader.h"
#include "importers/motion_files.h"

namespace mocapdb::engine {
namespace {

const std::vector<Motion>& Motions() {
  static const std::vector<Motion>* motions = [] {
    auto* out = new std::vector<Motion>;
    const std::filesystem::path dir =
        std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
    if (!std::filesystem::exists(dir)) return out;
    std::vector<std::filesystem::path> paths;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() == ".bvh") paths.push_back(e.path());
    }
    std::sort(paths.begin(), paths.end());
    for (const auto& p : paths) {
      Result<std::string> bytes = ReadFileBytes(p);
      if (!bytes.ok()) continue;
      Result<Motion> m = ParseBvh(*bytes, p.string());
      if (m.ok()) out->push_back(std::move(m).value());
    }
    return out;
  }();
  return *motions;
}

// The baseline: Prepare's computation written the plain way.
struct NaivePrepared {
  std::vector<std::vector<double>> poses;
  std::vector<std::vector<double>> features;
  std::vector<double> pose_norms;
  std::vector<double> feature_norms;
};

NaivePrepared NaivePrepare(const Motion& m, const PrepareOptions& o) {
  std::vector<int> joints;
  for (int j = 0; j < m.joint_count(); ++j) {
    if (!m.skeleton.joints[j].end_site) joints.push_back(j);
  }
  const int pelvis = m.skeleton.FindJoint("Hips");
  const int n = m.frame_count;
  NaivePrepared out;
  for (int f = 0; f < n; ++f) {
    std::vector<double> row;
    for (int j : joints) {
      for (int a = 0; a < 3; ++a) {
        double v = m.positions(f, 3 * j + a);
        if (o.normalize.root_relative) v -= m.positions(f, 3 * pelvis + a);
        row.push_back(v);
      }
    }
    out.poses.push_back(row);
  }
  const auto second_norm = [&](int i) {
    double s = 0;
    for (size_t c = 0; c < out.poses[i].size(); ++c) {
      const double d = out.poses[i - 1][c] - 2 * out.poses[i][c] + out.poses[i + 1][c];
      s += d * d;
    }
    return std::sqrt(s);
  };
  std::vector<int> keys;
  if (o.keypoints.keep_fraction > 0 && n > 2) {
    std::vector<std::pair<double, int>> ranked;
    for (int i = 1; i + 1 < n; ++i) ranked.push_back({-second_norm(i), i});
    std::sort(ranked.begin(), ranked.end());
    const int target = std::max(2, static_cast<int>(std::lround(o.keypoints.keep_fraction * n)));
    keys = {0, n - 1};
    for (int k = 0; k < target - 2; ++k) keys.push_back(ranked[k].second);
    std::sort(keys.begin(), keys.end());
  } else {
    keys.push_back(0);
    for (int i = 1; i + 1 < n; ++i) {
      const double s = second_norm(i);
      if (s / 3 > o.keypoints.delta || s < o.keypoints.epsilon) keys.push_back(i);
    }
    if (n > 1) keys.push_back(n - 1);
  }
  for (int k : keys) out.features.push_back(out.poses[k]);
  for (const auto& r : out.poses) {
    double s = 0;
    for (double v : r) s += v * v;
    out.pose_norms.push_back(std::sqrt(s));
  }
  for (const auto& r : out.features) {
    double s = 0;
    for (double v : r) s += v * v;
    out.feature_norms.push_back(std::sqrt(s));
  }
  return out;
}

PrepareOptions OptionsFor(int which) { return which == 0 ? PrepareOptions{} : PaperPreset(); }

void BM_Prepare(benchmark::State& state) {
  const std::vector<Motion>& motions = Motions();
  if (motions.empty()) {
    state.SkipWithError("shared data not found");
    return;
  }
  const PrepareOptions options = OptionsFor(static_cast<int>(state.range(0)));
  size_t i = 0;
  double kept = 0;
  double frames = 0;
  for (auto _ : state) {
    Result<Prepared> p = Prepare(motions[i], options);
    if (!p.ok()) {
      state.SkipWithError(p.status().ToString().c_str());
      return;
    }
    kept += p->features.length();
    frames += p->poses.length();
    benchmark::DoNotOptimize(p);
    i = (i + 1) % motions.size();
  }
  state.counters["kept_fraction"] = kept / frames;
  state.counters["motions"] = static_cast<double>(motions.size());
}

void BM_Naive(benchmark::State& state) {
  const std::vector<Motion>& motions = Motions();
  if (motions.empty()) {
    state.SkipWithError("shared data not found");
    return;
  }
  const PrepareOptions options = OptionsFor(static_cast<int>(state.range(0)));
  size_t i = 0;
  for (auto _ : state) {
    NaivePrepared p = NaivePrepare(motions[i], options);
    benchmark::DoNotOptimize(p);
    i = (i + 1) % motions.size();
  }
}

BENCHMARK(BM_Prepare)->ArgName("paper")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Naive)->ArgName("paper")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mocapdb::engine

BENCHMARK_MAIN();
