// Scorer benchmarks (Google Benchmark). Named runs:
//   BM_Gemm            Eigen float GEMM of 183x66 by 66x183: this machine's product throughput
//                      in the same run, the yardstick for "fraction of GEMM" (gemm_frac).
//   BM_Dtw / BM_DtwNaive     DTW, 183 x 183 frames, D = 66; naive = plain loops, norms and
//                      distances recomputed, full DP matrix (the baseline; ratio in the summary).
//   BM_Altk / BM_AltkNaive   A-LTK on the keypoint features (half the frames kept) of the same
//   clips. BM_Amss / BM_AmssNaive   unconstrained AMSS on the poses. BM_Batch/threads   DTW of one
//   query against 64 clips via ScoreBatch on 1 and 2 threads (wall time; counter busy_threads =
//   process CPU seconds per wall second: 2.0 means both threads had work all along, so a
//   speedup below 2 on a loaded machine comes from other processes, not from a serial part).
//   BM_DpSteps / BM_DpCounted / BM_DpWave/size   the DP alone on precomputed costs: step codes
//                      walked back (path requests) vs cell counts carried in O(m) (score only)
//                      vs the AVX-512 anti-diagonal wavefront (internal/dp.h, RunDpWave).
//   BM_DtwKnn/k        the top k by DTW of each of the 64 clips against the other 63 with
//                      DtwKnn's cascade (LB_Kim, LB_Keogh, early abandoning: dtw_lower_bounds.h)
//                      against scoring all 63 (BM_DtwKnn/0); counters pruned_frac (skipped by a
//                      bound or abandoned, of all pairs) and kim/keogh/abandoned fractions.
//   BM_Partial/mode    a 100-frame query
//   over a 10,000-frame motion, sliding window (s = 20) vs
//                      subsequence; counters start_frame/expected say whether the planted
//                      segment was found.
// Inputs: random pairs of real Bandai Namco clips (root-relative positions of the 22 joints,
// D = 66, via ParseBvh + Prepare), cut to 183 frames. Fallback when the data or the preparation
// code is missing: random walks of the same size, and every run is labelled "random-walk".
//   BM_CostStage/measure   the local costs alone (every Row of the provider, no DP) of the same
//                      pairs: 0 = DTW's distances, 1 = A-LTK's cosines, 2 = AMSS's cosines.
// Counters: us_per_pair, ns_per_cell, GFLOPs = 2 n m D flops (the products of the cost stage)
// per second, gemm_frac = that rate / GEMM's in the same run, peak_frac = that rate / the
// core's FMA peak measured at start (independent chains of fused multiply-adds on the widest
// vectors the CPU has: printed with the AVX2 one; the peak is what the FMA units retire, so on
// cores that split a 512-bit operation in two halves both peaks are equal).
// The label names the cost-kernel path measured (internal/cost_kernels.h: "avx512", "avx2+fma"
// or "portable"; MOCAPDB_SCORER_ISA=avx2|portable forces one, to compare paths in one build).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "engine/altk.h"
#include "engine/amss.h"
#include "engine/batch.h"
#include "engine/dtw.h"
#include "engine/dtw_lower_bounds.h"
#include "engine/internal/cost_kernels.h"
#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"
#include "engine/partial.h"
#include "engine/prepare.h"
#include "importers/bvh_reader.h"

namespace {

using namespace mocapdb;          // NOLINT: benchmark file
using namespace mocapdb::engine;  // NOLINT

constexpr int kFrames = 183;
constexpr int kPairs = 16;

struct Clip {
  FeatureSequence poses;     // kFrames rows
  FeatureSequence features;  // keypoints of the same frames
};

struct Data {
  std::vector<Clip> clips;
  std::vector<FeatureSequence> full_poses;  // whole clips, for the partial benchmark
  std::string label;
};

FeatureSequence Head(const FeatureSequence& s, int rows) {
  FeatureSequence out =
      MakeSequence(s.features.topRows(std::min(rows, s.length())), s.frame_rate_hz);
  return out;
}

Data LoadData() {
  Data data;
  const std::filesystem::path dir =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  std::vector<std::filesystem::path> files;
  if (std::filesystem::exists(dir)) {
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".bvh") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::mt19937 rng(2024);
  std::shuffle(files.begin(), files.end(), rng);
  for (const auto& path : files) {
    if (data.clips.size() >= 64) break;
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    Result<Motion> motion = ParseBvh(text.str(), path.filename().string());
    if (!motion.ok() || motion->frame_count < kFrames) continue;
    Result<Prepared> whole = Prepare(*motion, PrepareOptions{});
    Result<Motion> cut = SliceFrames(*motion, 0, kFrames - 1);
    if (!whole.ok() || !cut.ok()) continue;
    Result<Prepared> head = Prepare(*cut, PrepareOptions{});
    if (!head.ok()) continue;
    data.clips.push_back({head->poses, head->features});
    data.full_poses.push_back(whole->poses);
  }
  if (data.clips.size() >= 8) {
    data.label = "bandai D=" + std::to_string(data.clips[0].poses.dims());
    return data;
  }
  data = Data{};
  data.label = "random-walk D=66";
  std::normal_distribution<float> step(0.0f, 1.0f);
  for (int c = 0; c < 64; ++c) {
    FeatureMatrix rows(600, 66);
    for (int i = 0; i < 600; ++i)
      for (int d = 0; d < 66; ++d) rows(i, d) = (i > 0 ? rows(i - 1, d) : 0.0f) + step(rng);
    FeatureSequence whole = MakeSequence(rows, 30.0);
    FeatureSequence head = Head(whole, kFrames);
    FeatureSequence kept =
        MakeSequence(head.features(Eigen::seq(0, kFrames - 1, 2), Eigen::all), 30.0);
    data.clips.push_back({head, kept});
    data.full_poses.push_back(whole);
  }
  return data;
}

const Data& GetData() {
  static const Data data = LoadData();
  return data;
}

std::vector<std::pair<int, int>> Pairs() {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(GetData().clips.size()) - 1);
  std::vector<std::pair<int, int>> pairs;
  while (static_cast<int>(pairs.size()) < kPairs) {
    const int a = pick(rng), b = pick(rng);
    if (a != b) pairs.emplace_back(a, b);
  }
  return pairs;
}

// ---- naive baselines: plain loops, norms and local costs recomputed, full DP matrix ----
using Rows = std::vector<std::vector<double>>;
Rows ToRows(const FeatureSequence& s) {
  Rows r(s.length(), std::vector<double>(s.dims()));
  for (int i = 0; i < s.length(); ++i)
    for (int d = 0; d < s.dims(); ++d) r[i][d] = s.features(i, d);
  return r;
}
double NaiveCos(const std::vector<double>& x, const std::vector<double>& y) {
  double dot = 0, nx = 0, ny = 0;
  for (size_t d = 0; d < x.size(); ++d) dot += x[d] * y[d], nx += x[d] * x[d], ny += y[d] * y[d];
  return nx == 0 || ny == 0 ? 0 : dot / std::sqrt(nx * ny);
}
double NaiveDtw(const Rows& a, const Rows& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<double>> D(n, std::vector<double>(m));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < m; ++j) {
      double s = 0;
      for (size_t d = 0; d < a[i].size(); ++d) s += (a[i][d] - b[j][d]) * (a[i][d] - b[j][d]);
      double best = (i == 0 && j == 0) ? 0 : INFINITY;
      if (i > 0 && j > 0) best = std::min(best, D[i - 1][j - 1]);
      if (i > 0) best = std::min(best, D[i - 1][j]);
      if (j > 0) best = std::min(best, D[i][j - 1]);
      D[i][j] = std::sqrt(s) + best;
    }
  return D[n - 1][m - 1];
}
double NaiveAltk(const Rows& a, const Rows& b) {
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<double>> S(n + 1, std::vector<double>(m + 1, 0.0));
  for (size_t i = n; i-- > 0;)
    for (size_t j = m; j-- > 0;)
      S[i][j] = NaiveCos(a[i], b[j]) + std::max({S[i][j + 1], S[i + 1][j + 1], S[i + 1][j]});
  return S[0][0];
}
double NaiveAmss(const Rows& a, const Rows& b) {
  auto diff = [](const Rows& v) {
    Rows q;
    for (size_t k = 0; k + 1 < v.size(); ++k) {
      std::vector<double> d(v[k].size());
      for (size_t c = 0; c < d.size(); ++c) d[c] = v[k + 1][c] - v[k][c];
      q.push_back(d);
    }
    return q;
  };
  const Rows q = diff(a), c = diff(b);
  const size_t n = q.size(), m = c.size();
  std::vector<std::vector<double>> S(n, std::vector<double>(m));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < m; ++j) {
      double best = (i == 0 && j == 0) ? 0 : -INFINITY;
      if (i > 0 && j > 0) best = std::max(best, S[i - 1][j - 1]);
      if (i > 0) best = std::max(best, S[i - 1][j]);
      if (j > 0) best = std::max(best, S[i][j - 1]);
      S[i][j] = std::max(0.0, NaiveCos(q[i], c[j])) + best;
    }
  return S[n - 1][m - 1];
}

double GemmFlopsPerSecond() {
  static const double rate = [] {
    Eigen::MatrixXf a = Eigen::MatrixXf::Random(kFrames, 66),
                    b = Eigen::MatrixXf::Random(66, kFrames);
    Eigen::MatrixXf c(kFrames, kFrames);
    // Thread CPU time, like the benchmarks' own CPU column (the machine may be shared).
    auto cpu_now = [] {
      timespec ts;
      clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return ts.tv_sec + 1e-9 * ts.tv_nsec;
    };
    int reps = 0;
    const double t0 = cpu_now();
    double elapsed = 0;
    while (elapsed < 0.3) {
      c.noalias() = a * b;
      benchmark::DoNotOptimize(c.data());
      ++reps;
      elapsed = cpu_now() - t0;
    }
    return 2.0 * kFrames * kFrames * 66 * reps / elapsed;
  }();
  return rate;
}

// FMA peak: `chains` independent accumulators, each updated `kSteps` times per rep (enough
// chains to cover FMA latency x pipes on current cores, few enough to stay in registers: 12 of
// the 16 ymm, 24 of the 32 zmm), over thread CPU time.
template <class Step>
double PeakOf(Step step, int lanes, int chains) {
  auto cpu_now = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  constexpr long kSteps = 1 << 16;
  long reps = 0;
  const double t0 = cpu_now();
  double elapsed = 0;
  while (elapsed < 0.2) {
    step(kSteps);
    ++reps;
    elapsed = cpu_now() - t0;
  }
  return 2.0 * lanes * chains * kSteps * reps / elapsed;
}

#if MOCAPDB_HAVE_AVX2_KERNEL
constexpr int kChainsAvx2 = 12, kChainsAvx512 = 24;
__attribute__((target("avx2,fma"))) void FmaStepsAvx2(long steps) {
  constexpr int kPeakChains = kChainsAvx2;
  __m256 acc[kPeakChains];
  const __m256 x = _mm256_set1_ps(0.999f), y = _mm256_set1_ps(1e-3f);
  for (int c = 0; c < kPeakChains; ++c) acc[c] = _mm256_set1_ps(float(c));
  for (long s = 0; s < steps; ++s) {
#pragma GCC unroll 24
    for (int c = 0; c < kPeakChains; ++c) acc[c] = _mm256_fmadd_ps(acc[c], x, y);
  }
  for (int c = 0; c < kPeakChains; ++c) benchmark::DoNotOptimize(acc[c]);
}
__attribute__((target("avx512f"))) void FmaStepsAvx512(long steps) {
  constexpr int kPeakChains = kChainsAvx512;
  __m512 acc[kPeakChains];
  const __m512 x = _mm512_set1_ps(0.999f), y = _mm512_set1_ps(1e-3f);
  for (int c = 0; c < kPeakChains; ++c) acc[c] = _mm512_set1_ps(float(c));
  for (long s = 0; s < steps; ++s) {
#pragma GCC unroll 24
    for (int c = 0; c < kPeakChains; ++c) acc[c] = _mm512_fmadd_ps(acc[c], x, y);
  }
  for (int c = 0; c < kPeakChains; ++c) benchmark::DoNotOptimize(acc[c]);
}
#endif

struct Peaks {
  double avx2 = 0, avx512 = 0;
  double Best() const { return std::max(avx2, avx512); }
};

const Peaks& FmaPeaks() {
  static const Peaks peaks = [] {
    Peaks p;
#if MOCAPDB_HAVE_AVX2_KERNEL
    using engine::internal::Isa;
    if (engine::internal::IsaSupported(Isa::kAvx2Fma))
      p.avx2 = PeakOf(FmaStepsAvx2, 8, kChainsAvx2);
    if (engine::internal::IsaSupported(Isa::kAvx512))
      p.avx512 = PeakOf(FmaStepsAvx512, 16, kChainsAvx512);
#endif
    return p;
  }();
  return peaks;
}

// The counters every scorer run reports for `flops` of products per iteration.
void RateCounters(benchmark::State& state, double flops) {
  state.counters["GFLOPs"] =
      benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["gemm_frac"] = benchmark::Counter(flops / GemmFlopsPerSecond(),
                                                   benchmark::Counter::kIsIterationInvariantRate);
  if (FmaPeaks().Best() > 0) {
    state.counters["peak_frac"] = benchmark::Counter(flops / FmaPeaks().Best(),
                                                     benchmark::Counter::kIsIterationInvariantRate);
  }
}

enum Which { kDtwRun, kAltkRun, kAmssRun };

template <bool kNaive>
void RunPairs(benchmark::State& state, Which which) {
  const Data& data = GetData();
  const auto pairs = Pairs();
  std::vector<Rows> rows;
  if (kNaive) {
    for (const Clip& c : data.clips)
      rows.push_back(ToRows(which == kAltkRun ? c.features : c.poses));
  }
  double cells = 0, flops = 0;
  for (const auto& [a, b] : pairs) {
    const FeatureSequence& x = which == kAltkRun ? data.clips[a].features : data.clips[a].poses;
    const FeatureSequence& y = which == kAltkRun ? data.clips[b].features : data.clips[b].poses;
    cells += double(x.length()) * y.length();
    flops += 2.0 * x.length() * y.length() * x.dims();
  }
  for (auto _ : state) {
    for (const auto& [a, b] : pairs) {
      if (kNaive) {
        const double v = which == kDtwRun    ? NaiveDtw(rows[a], rows[b])
                         : which == kAltkRun ? NaiveAltk(rows[a], rows[b])
                                             : NaiveAmss(rows[a], rows[b]);
        benchmark::DoNotOptimize(v);
      } else {
        const Clip& x = data.clips[a];
        const Clip& y = data.clips[b];
        const MatchScore s = which == kDtwRun    ? DtwScore(x.poses, y.poses, DtwOptions{})
                             : which == kAltkRun ? AltkScore(x.features, y.features, AltkOptions{})
                                                 : AmssScore(x.poses, y.poses, AmssOptions{});
        benchmark::DoNotOptimize(s.score);
      }
    }
  }
  const double per_pair =
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert;
  state.counters["us_per_pair"] =
      benchmark::Counter(double(pairs.size()) / 1e6, benchmark::Counter::Flags(per_pair));
  state.counters["ns_per_cell"] =
      benchmark::Counter(cells / 1e9, benchmark::Counter::Flags(per_pair));
  RateCounters(state, flops);
  state.counters["rows"] = cells / pairs.size();
  state.SetLabel(data.label + " " + engine::internal::IsaName(engine::internal::IsaInUse()));
}

void BM_Gemm(benchmark::State& state) {
  Eigen::MatrixXf a = Eigen::MatrixXf::Random(kFrames, 66),
                  b = Eigen::MatrixXf::Random(66, kFrames);
  Eigen::MatrixXf c(kFrames, kFrames);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * kFrames * kFrames * 66 / 1e9,
                                                benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Gemm);

void BM_Dtw(benchmark::State& s) { RunPairs<false>(s, kDtwRun); }
void BM_DtwNaive(benchmark::State& s) { RunPairs<true>(s, kDtwRun); }
void BM_Altk(benchmark::State& s) { RunPairs<false>(s, kAltkRun); }
void BM_AltkNaive(benchmark::State& s) { RunPairs<true>(s, kAltkRun); }
void BM_Amss(benchmark::State& s) { RunPairs<false>(s, kAmssRun); }
void BM_AmssNaive(benchmark::State& s) { RunPairs<true>(s, kAmssRun); }
BENCHMARK(BM_Dtw)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DtwNaive)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Altk)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AltkNaive)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Amss)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AmssNaive)->Unit(benchmark::kMicrosecond);

// The cost stage alone: every row of the scorer's provider, as the DP would ask for them.
void BM_CostStage(benchmark::State& state) {
  const Data& data = GetData();
  const auto pairs = Pairs();
  const Which which = static_cast<Which>(state.range(0));
  std::vector<std::pair<engine::internal::RowMatrixF, engine::internal::RowMatrixF>> inputs;
  double cells = 0, flops = 0;
  for (const auto& [a, b] : pairs) {
    const FeatureSequence& x = which == kAltkRun ? data.clips[a].features : data.clips[a].poses;
    const FeatureSequence& y = which == kAltkRun ? data.clips[b].features : data.clips[b].poses;
    if (which == kAmssRun) {
      inputs.emplace_back(engine::internal::NormalizedDifferences(x.features),
                          engine::internal::NormalizedDifferences(y.features));
    } else if (which == kAltkRun) {
      inputs.emplace_back(engine::internal::NormalizedRows(x.features),
                          engine::internal::NormalizedRows(y.features));
    } else {
      inputs.emplace_back(x.features, y.features);
    }
    const auto& [p, q] = inputs.back();
    cells += double(p.rows()) * q.rows();
    flops += 2.0 * p.rows() * q.rows() * p.cols();
  }
  for (auto _ : state) {
    for (const auto& [p, q] : inputs) {
      float sink = 0;
      if (which == kDtwRun) {
        engine::internal::EuclideanRows rows(p, q);
        for (int i = 0; i < p.rows(); ++i) sink += rows.Row(i)[0];
      } else {
        engine::internal::CosineRows rows(p, q, /*clamp_at_zero=*/which == kAmssRun);
        for (int i = 0; i < p.rows(); ++i) sink += rows.Row(i)[0];
      }
      benchmark::DoNotOptimize(sink);
    }
  }
  const auto per_pair = benchmark::Counter::Flags(benchmark::Counter::kIsIterationInvariantRate |
                                                  benchmark::Counter::kInvert);
  state.counters["us_per_pair"] = benchmark::Counter(double(inputs.size()) / 1e6, per_pair);
  state.counters["ns_per_cell"] = benchmark::Counter(cells / 1e9, per_pair);
  RateCounters(state, flops);
  state.SetLabel(data.label + " " +
                 std::string(which == kDtwRun    ? "dtw"
                             : which == kAltkRun ? "altk"
                                                 : "amss") +
                 " " + engine::internal::IsaName(engine::internal::IsaInUse()));
}
BENCHMARK(BM_CostStage)->Arg(kDtwRun)->Arg(kAltkRun)->Arg(kAmssRun)->Unit(benchmark::kMicrosecond);

// The dynamic program alone, on precomputed DTW cost matrices of the same pairs: step codes
// kept and walked back (form 0, what a path request runs) against cell counts carried in O(m)
// (form 1, the score-only form). Arg 2: 0 = the clip pairs, 1 = one pair of 4,000 x 4,000 cells
// made of the clips end to end (16 MB of step codes).
template <int kForm>
void RunDpForm(benchmark::State& state) {
  const Data& data = GetData();
  std::vector<engine::internal::RowMatrixF> costs;
  if (state.range(0) == 0) {
    for (const auto& [a, b] : Pairs()) {
      engine::internal::EuclideanRows rows(data.clips[a].poses.features,
                                           data.clips[b].poses.features);
      costs.push_back(engine::internal::FullCost(data.clips[a].poses.length(),
                                                 data.clips[b].poses.length(), rows));
    }
  } else {
    const int dims = data.clips[0].poses.dims();
    FeatureMatrix x(0, dims), y(0, dims);
    for (size_t k = 0; k < data.clips.size() && x.rows() < 4000; ++k) {
      const FeatureMatrix& f = data.clips[k].poses.features;
      const FeatureMatrix& g = data.clips[data.clips.size() - 1 - k].poses.features;
      x.conservativeResize(x.rows() + f.rows(), dims);
      x.bottomRows(f.rows()) = f;
      y.conservativeResize(y.rows() + g.rows(), dims);
      y.bottomRows(g.rows()) = g;
    }
    engine::internal::EuclideanRows rows(x, y);
    costs.push_back(engine::internal::FullCost(int(x.rows()), int(y.rows()), rows));
  }
  double cells = 0;
  for (const auto& c : costs) cells += double(c.rows()) * c.cols();
  engine::internal::DpSpec spec;
  for (auto _ : state) {
    for (const auto& c : costs) {
      engine::internal::MatrixRows rows(c);
#if MOCAPDB_HAVE_AVX2_KERNEL
      const engine::internal::DpResult r =
          kForm == 2 ? engine::internal::RunDpWave<false>(int(c.rows()), int(c.cols()), spec, rows)
                     : engine::internal::RunDpImpl<false, kForm == 1>(int(c.rows()), int(c.cols()),
                                                                      spec, rows);
#else
      const engine::internal::DpResult r =
          engine::internal::RunDpImpl<false, kForm == 1>(int(c.rows()), int(c.cols()), spec, rows);
#endif
      benchmark::DoNotOptimize(r.cells);
    }
  }
  state.counters["ns_per_cell"] = benchmark::Counter(
      cells / 1e9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["rows"] = cells / costs.size();
}
void BM_DpSteps(benchmark::State& s) { RunDpForm<0>(s); }
void BM_DpCounted(benchmark::State& s) { RunDpForm<1>(s); }
BENCHMARK(BM_DpSteps)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DpCounted)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
#if MOCAPDB_HAVE_AVX2_KERNEL
void BM_DpWave(benchmark::State& s) {
  if (!engine::internal::IsaSupported(engine::internal::Isa::kAvx512)) {
    s.SkipWithError("no AVX-512 on this CPU");
    return;
  }
  RunDpForm<2>(s);
}
BENCHMARK(BM_DpWave)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
#endif

void BM_Batch(benchmark::State& state) {
  const Data& data = GetData();
  std::vector<const FeatureSequence*> cands;
  for (const Clip& c : data.clips) cands.push_back(&c.poses);
  auto process_cpu = [] {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
  };
  double cpu = 0, wall = 0;
  for (auto _ : state) {
    const double c0 = process_cpu();
    const auto w0 = std::chrono::steady_clock::now();
    auto out = ScoreBatch(Measure::kDtw, data.clips[0].poses, cands, ScoreOptions{},
                          static_cast<int>(state.range(0)));
    benchmark::DoNotOptimize(out.data());
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    cpu += process_cpu() - c0;
  }
  state.counters["pairs"] = static_cast<double>(cands.size());
  state.counters["busy_threads"] = wall > 0 ? cpu / wall : 0;
  state.counters["cpu_us_per_pair"] =
      1e6 * cpu / (static_cast<double>(state.iterations()) * cands.size());
  state.SetLabel(data.label);
}
BENCHMARK(BM_Batch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DtwKnn(benchmark::State& state) {
  const Data& data = GetData();
  const int k = static_cast<int>(state.range(0));
  KnnStats total;
  double pairs = 0;
  for (auto _ : state) {
    for (size_t q = 0; q < data.clips.size(); ++q) {
      std::vector<const FeatureSequence*> cands;
      for (size_t c = 0; c < data.clips.size(); ++c) {
        if (c != q) cands.push_back(&data.clips[c].poses);
      }
      if (k == 0) {
        for (const FeatureSequence* c : cands) {
          benchmark::DoNotOptimize(DtwScore(data.clips[q].poses, *c, DtwOptions{}).score);
        }
        pairs += static_cast<double>(cands.size());
        continue;
      }
      KnnStats stats;
      auto top = DtwKnn(data.clips[q].poses, cands, k, DtwOptions{}, &stats);
      benchmark::DoNotOptimize(top.data());
      total.candidates += stats.candidates;
      total.pruned_by_kim += stats.pruned_by_kim;
      total.pruned_by_keogh += stats.pruned_by_keogh;
      total.abandoned += stats.abandoned;
      pairs += static_cast<double>(cands.size());
    }
  }
  const double n = std::max(1, total.candidates);
  state.counters["pruned_frac"] =
      (total.pruned_by_kim + total.pruned_by_keogh + total.abandoned) / n;
  state.counters["kim_frac"] = total.pruned_by_kim / n;
  state.counters["keogh_frac"] = total.pruned_by_keogh / n;
  state.counters["abandoned_frac"] = total.abandoned / n;
  state.counters["us_per_pair"] =
      benchmark::Counter(pairs / static_cast<double>(state.iterations()) / 1e6,
                         benchmark::Counter::Flags(benchmark::Counter::kIsIterationInvariantRate |
                                                   benchmark::Counter::kInvert));
  state.SetLabel(data.label + " " + engine::internal::IsaName(engine::internal::IsaInUse()));
}
BENCHMARK(BM_DtwKnn)->Arg(0)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond);

void BM_Partial(benchmark::State& state) {
  const Data& data = GetData();
  FeatureMatrix rows(0, data.full_poses[0].dims());
  for (size_t c = 0; rows.rows() < 10000; c = (c + 1) % data.full_poses.size()) {
    const FeatureMatrix& f = data.full_poses[c].features;
    const Eigen::Index take = std::min<Eigen::Index>(f.rows(), 10000 - rows.rows());
    FeatureMatrix grown(rows.rows() + take, rows.cols());
    grown << rows, f.topRows(take);
    rows = std::move(grown);
  }
  FeatureSequence motion = MakeSequence(rows, 30.0);
  constexpr int kAt = 6543;
  FeatureSequence query = MakeSequence(rows.middleRows(kAt, 100), 30.0);
  PartialOptions options;
  options.mode = static_cast<PartialMode>(state.range(0));
  const Measure measure = static_cast<Measure>(state.range(1));
  int start = -1;
  for (auto _ : state) {
    Result<MatchScore> s = PartialMatch(measure, query, motion, options, ScoreOptions{});
    start = s.ok() ? s->start_frame : -2;
  }
  state.counters["start_frame"] = start;
  state.counters["expected"] = kAt;
  state.SetLabel(data.label +
                 (options.mode == PartialMode::kSlidingWindow ? " window" : " subseq") + " " +
                 std::string(MeasureName(measure)));
}
BENCHMARK(BM_Partial)->ArgsProduct({{0, 1}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  std::printf("GEMM (Eigen float, %dx66x%d): %.1f GFLOP/s\n", kFrames, kFrames,
              GemmFlopsPerSecond() / 1e9);
  std::printf(
      "FMA peak of one core (measured, fp32): AVX2 %.1f GFLOP/s, AVX-512 %.1f GFLOP/s; "
      "GEMM at %.2f of the best; cost-kernel path %s\n",
      FmaPeaks().avx2 / 1e9, FmaPeaks().avx512 / 1e9,
      FmaPeaks().Best() > 0 ? GemmFlopsPerSecond() / FmaPeaks().Best() : 0.0,
      engine::internal::IsaName(engine::internal::IsaInUse()));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
