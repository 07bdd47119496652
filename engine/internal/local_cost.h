// File: engine/internal/local_cost.h
//
// Local-cost kernels for the alignment DPs, private to engine/ (header-only: engine/CMakeLists.txt
// compiles engine/*.cc only). Each provider hands out cost rows in order through Row(i), computing
// them a block of kBlockRows rows at a time as one Eigen matrix product (GEMM), so that the full
// n x m matrix is never held and the arithmetic runs at GEMM speed:
// - CosineRows: cos(a_i, b_j) of row-normalised matrices (a zero row gives 0), optionally clamped
//   at 0 (AMSS: an angle over 90 degrees scores 0).
// - EuclideanRows: ||a_i - b_j|| via ||a||^2 + ||b||^2 - 2 a.b after subtracting a common mean
//   (distances are translation-invariant; centring shrinks the norms and so the cancellation).
//   Cells whose squared distance is under kRecomputeRatio of the norms are recomputed directly,
//   so identical rows give exactly 0.
// - MatrixRows: a precomputed matrix (partial matching reuses one matrix over several passes).
// Thread safety: a provider is used by one thread at a time.
#ifndef MOCAPDB_ENGINE_INTERNAL_LOCAL_COST_H_
#define MOCAPDB_ENGINE_INTERNAL_LOCAL_COST_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "engine/feature_sequence.h"

namespace mocapdb::engine::internal {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline constexpr int kBlockRows = 32;
inline constexpr float kRecomputeRatio = 1e-3f;

// Rows divided by their norms; rows whose norm is not > 0 stay zero (their cosines are 0).
inline RowMatrixF NormalizedRows(const Eigen::Ref<const RowMatrixF>& x,
                                 const Eigen::Ref<const Eigen::VectorXf>& norms) {
  RowMatrixF out(x.rows(), x.cols());
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const float norm = norms(i);
    if (norm > 0.0f) {
      out.row(i) = x.row(i) / norm;
    } else {
      out.row(i).setZero();
    }
  }
  return out;
}

inline RowMatrixF NormalizedRows(const Eigen::Ref<const RowMatrixF>& x) {
  const Eigen::VectorXf norms = x.rowwise().norm();
  return NormalizedRows(x, norms);
}

// Differences of consecutive rows: row k = x(k+1) - x(k); zero rows when x has fewer than 2.
inline RowMatrixF RowDifferences(const Eigen::Ref<const RowMatrixF>& x) {
  const Eigen::Index n = std::max<Eigen::Index>(x.rows() - 1, 0);
  RowMatrixF out(n, x.cols());
  if (n > 0) out = x.bottomRows(n) - x.topRows(n);
  return out;
}

// The rows of x in reverse order.
inline RowMatrixF ReversedRows(const Eigen::Ref<const RowMatrixF>& x) {
  return x.colwise().reverse();
}

class CosineRows {
 public:
  // a_unit, b_unit: row-normalised (or zero) rows; both must outlive the provider.
  CosineRows(const RowMatrixF& a_unit, const RowMatrixF& b_unit, bool clamp_at_zero)
      : a_(a_unit), b_(b_unit), clamp_(clamp_at_zero) {}

  const float* Row(int i) {
    if (i < first_ || i >= first_ + static_cast<int>(block_.rows())) Fill(i);
    return block_.data() + static_cast<Eigen::Index>(i - first_) * b_.rows();
  }

 private:
  void Fill(int i) {
    first_ = i;
    const int rows = std::min<int>(kBlockRows, static_cast<int>(a_.rows()) - i);
    block_.resize(rows, b_.rows());
    block_.noalias() = a_.middleRows(i, rows) * b_.transpose();
    if (clamp_) {
      block_ = block_.cwiseMax(0.0f).cwiseMin(1.0f);
    } else {
      block_ = block_.cwiseMax(-1.0f).cwiseMin(1.0f);
    }
  }

  const RowMatrixF& a_;
  const RowMatrixF& b_;
  bool clamp_;
  int first_ = 0;
  RowMatrixF block_;
};

class EuclideanRows {
 public:
  EuclideanRows(const Eigen::Ref<const RowMatrixF>& a, const Eigen::Ref<const RowMatrixF>& b) {
    Eigen::RowVectorXf mean =
        (a.colwise().sum() + b.colwise().sum()) / static_cast<float>(a.rows() + b.rows());
    a_ = a.rowwise() - mean;
    b_ = b.rowwise() - mean;
    a_sq_ = a_.rowwise().squaredNorm();
    b_sq_ = b_.rowwise().squaredNorm();
  }

  const float* Row(int i) {
    if (i < first_ || i >= first_ + static_cast<int>(block_.rows())) Fill(i);
    return block_.data() + static_cast<Eigen::Index>(i - first_) * b_.rows();
  }

 private:
  void Fill(int i) {
    first_ = i;
    const int rows = std::min<int>(kBlockRows, static_cast<int>(a_.rows()) - i);
    const int m = static_cast<int>(b_.rows());
    block_.resize(rows, m);
    block_.noalias() = a_.middleRows(i, rows) * b_.transpose();
    for (int r = 0; r < rows; ++r) {
      const float na = a_sq_(i + r);
      float* out = block_.data() + static_cast<Eigen::Index>(r) * m;
      for (int j = 0; j < m; ++j) {
        const float sum = na + b_sq_(j);
        const float sq = sum - 2.0f * out[j];
        out[j] = sq > kRecomputeRatio * sum ? std::sqrt(sq) : -1.0f;
      }
      for (int j = 0; j < m; ++j) {
        if (out[j] < 0.0f) out[j] = (a_.row(i + r) - b_.row(j)).norm();
      }
    }
  }

  RowMatrixF a_, b_;
  Eigen::VectorXf a_sq_, b_sq_;
  int first_ = 0;
  RowMatrixF block_;
};

class MatrixRows {
 public:
  explicit MatrixRows(const RowMatrixF& m) : m_(m) {}
  const float* Row(int i) { return m_.data() + static_cast<Eigen::Index>(i) * m_.cols(); }

 private:
  const RowMatrixF& m_;
};

// The whole cost matrix of a provider (n rows of m), for reuse over several DP passes.
template <class CostRows>
RowMatrixF FullCost(int n, int m, CostRows& cost) {
  RowMatrixF out(n, m);
  for (int i = 0; i < n; ++i) {
    const float* row = cost.Row(i);
    std::copy(row, row + m, out.data() + static_cast<Eigen::Index>(i) * m);
  }
  return out;
}

}  // namespace mocapdb::engine::internal

#endif  // MOCAPDB_ENGINE_INTERNAL_LOCAL_COST_H_
