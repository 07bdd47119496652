// The local matrix of a measure, pooled for display: see local_matrix.h.
#include "engine/local_matrix.h"

#include <algorithm>

#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {
namespace {

// Group of each of `n` elements when they are split into min(n, max_groups) contiguous groups of
// near-equal size, and the first element of each group.
struct Groups {
  std::vector<int> of;     // n entries
  std::vector<int> first;  // one per group
};

Groups MakeGroups(int n, int max_groups) {
  Groups g;
  const int count = std::min(n, max_groups);
  g.of.resize(n);
  for (int i = 0; i < n; ++i) {
    g.of[i] = static_cast<int>(static_cast<long long>(i) * count / n);
    if (g.first.size() <= static_cast<size_t>(g.of[i])) g.first.push_back(i);
  }
  return g;
}

template <typename Provider>
void Accumulate(Provider& provider, const Groups& rows, const Groups& cols, int m,
                LocalMatrix* out) {
  std::vector<double> sums(static_cast<size_t>(out->rows) * out->cols, 0.0);
  std::vector<int> counts(sums.size(), 0);
  for (int i = 0; i < static_cast<int>(rows.of.size()); ++i) {
    const float* row = provider.Row(i);
    const size_t base = static_cast<size_t>(rows.of[i]) * out->cols;
    for (int j = 0; j < m; ++j) {
      sums[base + cols.of[j]] += row[j];
      ++counts[base + cols.of[j]];
    }
  }
  out->values.resize(sums.size());
  for (size_t c = 0; c < sums.size(); ++c) {
    out->values[c] = static_cast<float>(sums[c] / std::max(counts[c], 1));
  }
  const auto [lo, hi] = std::minmax_element(out->values.begin(), out->values.end());
  out->min = *lo;
  out->max = *hi;
}

}  // namespace

std::string_view LocalMatrixKindName(LocalMatrix::Kind kind) {
  return kind == LocalMatrix::Kind::kDistance ? "distance" : "similarity";
}

LocalMatrix ComputeLocalMatrix(Measure measure, const FeatureSequence& a, const FeatureSequence& b,
                               int max_cells) {
  MOCAPDB_DCHECK(a.dims() == b.dims(), "ComputeLocalMatrix: sequences of different dimensions");
  MOCAPDB_DCHECK(max_cells >= 1, "ComputeLocalMatrix: max_cells < 1");
  LocalMatrix out;
  out.kind =
      measure == Measure::kDtw ? LocalMatrix::Kind::kDistance : LocalMatrix::Kind::kSimilarity;
  // AMSS compares steps: one element fewer than frames.
  const int step = measure == Measure::kAmss ? 1 : 0;
  const int n = std::max(a.length() - step, 0), m = std::max(b.length() - step, 0);
  if (n == 0 || m == 0) return out;
  const Groups rows = MakeGroups(n, max_cells), cols = MakeGroups(m, max_cells);
  out.rows = static_cast<int>(rows.first.size());
  out.cols = static_cast<int>(cols.first.size());
  for (int i : rows.first) out.row_frames.push_back(a.frames[i]);
  for (int j : cols.first) out.col_frames.push_back(b.frames[j]);
  switch (measure) {
    case Measure::kAltk: {
      internal::CosineRows cost(internal::CosineRows::kRows, a, b, /*reversed=*/false,
                                /*clamp_at_zero=*/false);
      Accumulate(cost, rows, cols, m, &out);
      break;
    }
    case Measure::kDtw: {
      internal::EuclideanRows cost(a.features, b.features);
      Accumulate(cost, rows, cols, m, &out);
      break;
    }
    case Measure::kAmss: {
      internal::CosineRows cost(internal::CosineRows::kDifferences, a.features, b.features,
                                /*clamp_at_zero=*/true);
      Accumulate(cost, rows, cols, m, &out);
      break;
    }
  }
  return out;
}

}  // namespace mocapdb::engine
