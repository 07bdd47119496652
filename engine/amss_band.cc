// The AMSS coarse estimate: see amss_band.h. The banded DP keeps two rows of length m (values and
// path cell counts) with -inf outside the band; the tie rules are those of internal/dp.h, so a
// band covering everything reproduces the exact unconstrained score of the same directions.
// Hand-written rather than internal::RunDp: its band is |i - j| <= w, which cannot reach the
// corner of two sequences whose lengths differ by more than w.
#include "engine/amss_band.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {

FeatureMatrix FrameDifferences(const FeatureSequence& poses) {
  return internal::RowDifferences(poses.features);
}

FeatureMatrix AmssSketchAxes(const Eigen::Ref<const FeatureMatrix>& differences, int count) {
  const Eigen::Index d = differences.cols();
  const Eigen::Index r = std::clamp<Eigen::Index>(count, 1, std::max<Eigen::Index>(d, 1));
  if (differences.rows() == 0 || d == 0) return FeatureMatrix::Identity(d, std::min(r, d));
  // The product in float (Eigen's vectorised GEMM: 32,768 rows of 69 in a few ms), the
  // eigensolver in double.
  const Eigen::MatrixXf product = differences.transpose() * differences;
  const Eigen::MatrixXd second = product.cast<double>();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(second);
  // Eigenvalues ascend: the last columns are the principal axes.
  FeatureMatrix axes(d, r);
  for (Eigen::Index k = 0; k < r; ++k) {
    axes.col(k) = eigen.eigenvectors().col(d - 1 - k).cast<float>();
  }
  return axes;
}

AmssSketchMatrix AmssSketch(const FeatureSequence& poses,
                            const Eigen::Ref<const FeatureMatrix>& axes) {
  MOCAPDB_DCHECK(axes.rows() == poses.dims(), "AmssSketch: axes do not match the pose rows");
  const internal::RowMatrixF projected = FrameDifferences(poses) * axes;
  return internal::NormalizedRows(projected);
}

namespace {

// One DP cell: the predecessors' values and cell counts, the clipped cosine; updates the
// running left neighbour. Diagonal first, then (i-1, j), then (i, j-1), with max and masks
// instead of jumps (as internal/dp.h).
[[gnu::always_inline]] inline void BandCell(double diag, double up, int diag_cells, int up_cells,
                                            float sim, double& left, int& left_cells) {
  const bool take_up = up > diag;
  const double best_du = std::max(diag, up);
  const bool take_left = left > best_du;
  const double best = std::max(best_du, left);
  const int cells_du = diag_cells + (-static_cast<int>(take_up) & (up_cells - diag_cells));
  left_cells = cells_du + (-static_cast<int>(take_left) & (left_cells - cells_du)) + 1;
  left = best + sim;
}

// The banded DP; Dims > 0 fixes the direction length at compile time (the sketch's common
// width), 0 reads it at run time. (Interleaving two rows, as internal/dp.h does, measured no
// faster here.)
template <int Dims>
double BandDp(const Eigen::Ref<const AmssSketchMatrix>& a,
              const Eigen::Ref<const AmssSketchMatrix>& b, const AmssBandOptions& options) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(b.rows());
  const int dims = Dims > 0 ? Dims : static_cast<int>(a.cols());
  const double slope = n > 1 ? static_cast<double>(m - 1) / (n - 1) : 0.0;
  const int half =
      std::max({options.min_half_width, static_cast<int>(options.fraction * std::max(n, m)),
                static_cast<int>(std::ceil(slope)) + 1});
  constexpr double kUnreached = -std::numeric_limits<double>::infinity();
  // Two rows with a border cell in front (index -1); every value outside the range a row last
  // wrote is unreachable, except the origin: the border of the row before row 0 is the
  // diagonal predecessor of cell (0, 0), value 0, no cells.
  thread_local std::vector<double> values;
  thread_local std::vector<int> counts;
  thread_local std::vector<float> sims;  // the clipped cosines of one row's band
  const size_t stride = static_cast<size_t>(m) + 1;
  values.assign(2 * stride, kUnreached);
  counts.assign(2 * stride, 0);
  sims.resize(static_cast<size_t>(m));
  double* prev = values.data() + 1;
  double* cur = prev + stride;
  int* prev_cells = counts.data() + 1;
  int* cur_cells = prev_cells + stride;
  prev[-1] = 0.0;
  const float* a_data = a.data();
  const float* b_data = b.data();
  const Eigen::Index a_stride = a.outerStride(), b_stride = b.outerStride();
  int prev_lo = 0, prev_hi = -1;  // band of the previous row (empty before row 0)
  int old_lo = 0, old_hi = -1;    // band last written into `cur` (two rows back)
  for (int i = 0; i < n; ++i) {
    const int lo = i == 0 ? 0 : std::max(0, static_cast<int>(std::floor(i * slope)) - half);
    const int hi =
        i == n - 1 ? m - 1 : std::min(m - 1, static_cast<int>(std::ceil(i * slope)) + half);
    for (int j = old_lo; j <= old_hi; ++j) cur[j] = kUnreached;
    // The cosines first (independent, so they pipeline), then the DP's dependent chain.
    const float* ai = a_data + i * a_stride;
    for (int j = lo; j <= hi; ++j) {
      const float* bj = b_data + j * b_stride;
      float dot = 0.0f;
      for (int k = 0; k < dims; ++k) dot += ai[k] * bj[k];
      sims[j] = 0.5f * (dot + std::fabs(dot));  // max(0, dot), exactly, without a jump
    }
    double left = kUnreached;  // cur[j - 1]
    int left_cells = 0;
    for (int j = lo; j <= hi; ++j) {
      BandCell(prev[j - 1], prev[j], prev_cells[j - 1], prev_cells[j], sims[j], left, left_cells);
      cur[j] = left;
      cur_cells[j] = left_cells;
    }
    if (i == 0) prev[-1] = kUnreached;  // the origin served row 0 only
    old_lo = prev_lo, old_hi = prev_hi;
    prev_lo = lo, prev_hi = hi;
    std::swap(prev, cur);
    std::swap(prev_cells, cur_cells);
  }
  // Row n-1's band ends at m-1 and every band overlaps the next, so the corner is reached.
  return prev_cells[m - 1] > 0 ? prev[m - 1] / prev_cells[m - 1] : 0.0;
}

}  // namespace

double AmssBandEstimate(const Eigen::Ref<const AmssSketchMatrix>& a,
                        const Eigen::Ref<const AmssSketchMatrix>& b,
                        const AmssBandOptions& options) noexcept {
  if (a.rows() == 0 || b.rows() == 0) return 0.0;
  MOCAPDB_DCHECK(a.cols() == b.cols(), "AmssBandEstimate: directions of different dimensions");
  if (a.cols() == kAmssSketchDims) return BandDp<kAmssSketchDims>(a, b, options);
  return BandDp<0>(a, b, options);
}

}  // namespace mocapdb::engine
