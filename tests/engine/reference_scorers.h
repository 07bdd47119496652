// Test-only reference implementations of the scorers, written straight from the definitions in
// DESIGN.md "The method": memoised recursion, double precision, plain loops, norms recomputed
// for every pair, no Eigen products. They share only the documented tie-breaking rules with the
// engine (diagonal first, then the second named predecessor, then the third; a later candidate
// must be strictly better). Each result also says whether a decision on its best path was a near
// tie (two candidates closer than kNearTie, or equal), where float rounding in the engine may
// legitimately pick the other path; tests compare paths only when there was none, and otherwise
// check that the engine's path is optimal too (PathValue equals the reference's best value).
// Also used by bench/engine/scorers_bench.cc as the naive baseline.
#ifndef MOCAPDB_TESTS_ENGINE_REFERENCE_SCORERS_H_
#define MOCAPDB_TESTS_ENGINE_REFERENCE_SCORERS_H_

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "engine/feature_sequence.h"

namespace mocapdb::engine::reference {

inline constexpr double kNearTie = 1e-4;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

struct RefScore {
  double score = 0;
  double raw = 0;
  int cells = 0;
  std::vector<std::pair<int, int>> path;  // row indices (not frames)
  bool near_tie = false;
  bool reachable = true;
};

using Rows = std::vector<std::vector<double>>;

inline Rows ToRows(const FeatureSequence& s) {
  Rows rows(s.length(), std::vector<double>(s.dims()));
  for (int i = 0; i < s.length(); ++i)
    for (int d = 0; d < s.dims(); ++d) rows[i][d] = s.features(i, d);
  return rows;
}

inline double Dot(const std::vector<double>& x, const std::vector<double>& y) {
  double sum = 0;
  for (size_t d = 0; d < x.size(); ++d) sum += x[d] * y[d];
  return sum;
}

inline double Cosine(const std::vector<double>& x, const std::vector<double>& y) {
  const double nx = std::sqrt(Dot(x, x)), ny = std::sqrt(Dot(y, y));
  if (nx == 0 || ny == 0) return 0;
  double c = Dot(x, y) / (nx * ny);
  return c > 1 ? 1 : (c < -1 ? -1 : c);
}

inline double Distance(const std::vector<double>& x, const std::vector<double>& y) {
  double sum = 0;
  for (size_t d = 0; d < x.size(); ++d) sum += (x[d] - y[d]) * (x[d] - y[d]);
  return std::sqrt(sum);
}

inline Rows Differences(const Rows& v) {
  Rows q;
  for (size_t k = 0; k + 1 < v.size(); ++k) {
    std::vector<double> d(v[k].size());
    for (size_t c = 0; c < d.size(); ++c) d[c] = v[k + 1][c] - v[k][c];
    q.push_back(d);
  }
  return q;
}

// Picks the best of candidates in order (strictly better to replace), noting near ties.
struct Pick {
  int index = -1;
  double value = 0;
  bool near_tie = false;
};
inline Pick Choose(const std::vector<double>& values, bool maximize) {
  Pick p;
  for (size_t k = 0; k < values.size(); ++k) {
    const double v = values[k];
    if (p.index < 0 || (maximize ? v > p.value : v < p.value))
      p.index = static_cast<int>(k), p.value = v;
  }
  for (size_t k = 0; k < values.size(); ++k) {
    if (static_cast<int>(k) == p.index || std::isinf(values[k])) continue;
    const double gap = std::abs(values[k] - p.value);
    if (gap < kNearTie) p.near_tie = true;
  }
  return p;
}

// A-LTK: SIM over suffixes by memoised recursion from the definition.
inline RefScore Altk(const FeatureSequence& sa, const FeatureSequence& sb) {
  const Rows a = ToRows(sa), b = ToRows(sb);
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  RefScore r;
  if (n == 0 || m == 0) return r;
  std::vector<double> memo(n * m, kInf);
  std::function<double(int, int)> sim = [&](int i, int j) -> double {
    if (i >= n || j >= m) return 0.0;
    double& slot = memo[i * m + j];
    if (slot != kInf) return slot;
    const double best = std::max({sim(i + 1, j + 1), sim(i + 1, j), sim(i, j + 1)});
    return slot = Cosine(a[i], b[j]) + best;
  };
  r.raw = sim(0, 0);
  int i = 0, j = 0;
  while (i < n && j < m) {
    r.path.emplace_back(i, j);
    // Empty rests are all 0 and the first one listed wins: later ones are not real ties.
    const bool diag_empty = i + 1 >= n || j + 1 >= m;
    const double down = i + 1 >= n && diag_empty ? -kInf : sim(i + 1, j);
    const double right = j + 1 >= m && (diag_empty || i + 1 >= n) ? -kInf : sim(i, j + 1);
    const Pick p = Choose({sim(i + 1, j + 1), down, right}, true);
    r.near_tie = r.near_tie || p.near_tie;
    if (p.index == 0) ++i, ++j;
    if (p.index == 1) ++i;
    if (p.index == 2) ++j;
  }
  r.cells = static_cast<int>(r.path.size());
  r.score = r.raw / r.cells;
  return r;
}

// Prefix DP by memoised recursion: V(i,j) = local(i,j) + best(V(i-1,j-1), V(i-1,j), V(i,j-1)),
// V(-1,-1) = 0, other border cells unreachable; cells outside `allowed` unreachable.
inline RefScore PrefixDp(int n, int m, const std::function<double(int, int)>& local, bool maximize,
                         const std::function<bool(int, int)>& allowed) {
  const double worst = maximize ? -kInf : kInf;
  std::vector<double> memo(n * m, std::numeric_limits<double>::quiet_NaN());
  std::function<double(int, int)> v = [&](int i, int j) -> double {
    if (i == -1 && j == -1) return 0.0;
    if (i < 0 || j < 0 || !allowed(i, j)) return worst;
    double& slot = memo[i * m + j];
    if (!std::isnan(slot)) return slot;
    const double best = maximize ? std::max({v(i - 1, j - 1), v(i - 1, j), v(i, j - 1)})
                                 : std::min({v(i - 1, j - 1), v(i - 1, j), v(i, j - 1)});
    return slot = (best == worst ? worst : local(i, j) + best);
  };
  RefScore r;
  r.raw = v(n - 1, m - 1);
  if (r.raw == worst) {
    r.reachable = false;
    return r;
  }
  int i = n - 1, j = m - 1;
  while (i >= 0 && j >= 0) {
    r.path.emplace_back(i, j);
    const Pick p = Choose({v(i - 1, j - 1), v(i - 1, j), v(i, j - 1)}, maximize);
    r.near_tie = r.near_tie || p.near_tie;
    if (p.index == 0) --i, --j;
    if (p.index == 1) --i;
    if (p.index == 2) --j;
  }
  std::reverse(r.path.begin(), r.path.end());
  r.cells = static_cast<int>(r.path.size());
  return r;
}

// DTW with the documented band widening: |i - j| <= max(band, |n - m|) when band >= 0.
inline RefScore Dtw(const FeatureSequence& sa, const FeatureSequence& sb, int band) {
  const Rows a = ToRows(sa), b = ToRows(sb);
  const int n = static_cast<int>(a.size()), m = static_cast<int>(b.size());
  RefScore r;
  if (n == 0 || m == 0) {
    r.raw = kInf, r.score = -kInf, r.reachable = false;
    return r;
  }
  const int w = band < 0 ? -1 : std::max(band, std::abs(n - m));
  r = PrefixDp(
      n, m, [&](int i, int j) { return Distance(a[i], b[j]); }, false,
      [&](int i, int j) { return w < 0 || std::abs(i - j) <= w; });
  r.score = -(r.raw / r.cells);
  return r;
}

inline double AmssSim(const std::vector<double>& q, const std::vector<double>& c) {
  const double cos = Cosine(q, c);
  return cos > 0 ? cos : 0.0;
}

// Unconstrained AMSS over the differences.
inline RefScore AmssUnconstrained(const FeatureSequence& sa, const FeatureSequence& sb) {
  const Rows q = Differences(ToRows(sa)), c = Differences(ToRows(sb));
  RefScore r;
  if (q.empty() || c.empty()) return r;
  r = PrefixDp(
      static_cast<int>(q.size()), static_cast<int>(c.size()),
      [&](int i, int j) { return AmssSim(q[i], c[j]); }, true, [](int, int) { return true; });
  r.score = r.raw / r.cells;
  return r;
}

// Slope-limited AMSS, 1-based A(i, j) exactly as published; A(0,0) = 0, other borders -inf.
inline RefScore AmssSlopeLimited(const FeatureSequence& sa, const FeatureSequence& sb) {
  const Rows q = Differences(ToRows(sa)), c = Differences(ToRows(sb));
  const int n = static_cast<int>(q.size()), m = static_cast<int>(c.size());
  RefScore r;
  if (n == 0 || m == 0) return r;
  // Out-of-range terms only ever pair with an unreachable A (-inf); give them 0.
  auto s = [&](int i, int j) { return i < 1 || j < 1 ? 0.0 : AmssSim(q[i - 1], c[j - 1]); };
  std::vector<double> memo((n + 1) * (m + 1), std::numeric_limits<double>::quiet_NaN());
  std::function<double(int, int)> A = [&](int i, int j) -> double {
    if (i == 0 && j == 0) return 0.0;
    if (i <= 0 || j <= 0) return -kInf;
    double& slot = memo[i * (m + 1) + j];
    if (!std::isnan(slot)) return slot;
    return slot =
               std::max({A(i - 1, j - 1) + 2 * s(i, j), A(i - 2, j - 1) + 2 * s(i - 1, j) + s(i, j),
                         A(i - 1, j - 2) + 2 * s(i, j - 1) + s(i, j)});
  };
  const double value = A(n, m);
  if (value == -kInf) {
    r.reachable = false;
    return r;
  }
  r.raw = value;
  r.score = value / (n + m);
  int i = n, j = m;
  while (i > 0 && j > 0) {
    r.path.emplace_back(i - 1, j - 1);
    const Pick p =
        Choose({A(i - 1, j - 1) + 2 * s(i, j), A(i - 2, j - 1) + 2 * s(i - 1, j) + s(i, j),
                A(i - 1, j - 2) + 2 * s(i, j - 1) + s(i, j)},
               true);
    r.near_tie = r.near_tie || p.near_tie;
    if (p.index == 0) --i, --j;
    if (p.index == 1) r.path.emplace_back(i - 2, j - 1), i -= 2, --j;
    if (p.index == 2) r.path.emplace_back(i - 1, j - 2), --i, j -= 2;
  }
  std::reverse(r.path.begin(), r.path.end());
  r.cells = static_cast<int>(r.path.size());
  return r;
}

// Random test input: n rows of `dims` values in [-1, 1], with a share of zero rows and of repeated
// rows (zero differences), on strictly increasing frames with random gaps (to test the mapping).
inline FeatureSequence RandomSequence(std::mt19937& rng, int n, int dims, double zero_share = 0.15,
                                      double repeat_share = 0.1) {
  std::uniform_real_distribution<float> value(-1.0f, 1.0f);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> gap(1, 3);
  FeatureMatrix rows(n, dims);
  for (int i = 0; i < n; ++i) {
    const double u = unit(rng);
    for (int d = 0; d < dims; ++d) rows(i, d) = value(rng);
    if (u < zero_share) {
      rows.row(i).setZero();
    } else if (u < zero_share + repeat_share && i > 0) {
      rows.row(i) = rows.row(i - 1);
    }
  }
  FeatureSequence seq = MakeSequence(std::move(rows), 30.0);
  int frame = gap(rng) - 1;
  for (int i = 0; i < n; ++i, frame += gap(rng)) seq.frames[i] = frame;
  seq.source_frames = n > 0 ? seq.frames.back() + 1 : 0;
  return seq;
}

// A sequence from literal rows, frames 0..n-1.
inline FeatureSequence SequenceOf(const std::vector<std::vector<float>>& rows) {
  const int n = static_cast<int>(rows.size());
  const int dims = n > 0 ? static_cast<int>(rows[0].size()) : 0;
  FeatureMatrix m(n, dims);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < dims; ++d) m(i, d) = rows[i][d];
  return MakeSequence(std::move(m), 30.0);
}

// Row-index path of a reference mapped to original frames of the two sequences.
inline std::vector<std::pair<int, int>> FramePath(const RefScore& r, const FeatureSequence& a,
                                                  const FeatureSequence& b) {
  std::vector<std::pair<int, int>> out;
  for (const auto& [i, j] : r.path) out.emplace_back(a.frames[i], b.frames[j]);
  return out;
}

// The engine's path (original frames) as row indices of a and b.
inline std::vector<std::pair<int, int>> RowPath(const std::vector<std::pair<int, int>>& path,
                                                const FeatureSequence& a,
                                                const FeatureSequence& b) {
  std::vector<std::pair<int, int>> out;
  for (const auto& [fa, fb] : path) {
    const int i =
        static_cast<int>(std::lower_bound(a.frames.begin(), a.frames.end(), fa) - a.frames.begin());
    const int j =
        static_cast<int>(std::lower_bound(b.frames.begin(), b.frames.end(), fb) - b.frames.begin());
    out.emplace_back(i, j);
  }
  return out;
}

// Whether a row-index path is a legal three-step path (each step (1,0), (0,1) or (1,1)).
inline bool IsStepPath(const std::vector<std::pair<int, int>>& path) {
  for (size_t k = 1; k < path.size(); ++k) {
    const int di = path[k].first - path[k - 1].first, dj = path[k].second - path[k - 1].second;
    if (di < 0 || dj < 0 || di > 1 || dj > 1 || di + dj == 0) return false;
  }
  return true;
}

enum class LocalKind { kCosine, kDistance, kAmssSim };

// Sum of the local values over the cells of a row-index path, in double, from the definitions.
inline double PathValue(LocalKind kind, const FeatureSequence& sa, const FeatureSequence& sb,
                        const std::vector<std::pair<int, int>>& path) {
  Rows a = ToRows(sa), b = ToRows(sb);
  if (kind == LocalKind::kAmssSim) a = Differences(a), b = Differences(b);
  double sum = 0;
  for (const auto& [i, j] : path) {
    if (kind == LocalKind::kCosine) sum += Cosine(a[i], b[j]);
    if (kind == LocalKind::kDistance) sum += Distance(a[i], b[j]);
    if (kind == LocalKind::kAmssSim) sum += AmssSim(a[i], b[j]);
  }
  return sum;
}

inline bool Close(double x, double y, double rel = 1e-5) {
  if (std::isinf(x) || std::isinf(y)) return x == y;
  return std::abs(x - y) <= rel * (1.0 + std::max(std::abs(x), std::abs(y)));
}

}  // namespace mocapdb::engine::reference

#endif  // MOCAPDB_TESTS_ENGINE_REFERENCE_SCORERS_H_
