// File: engine/internal/local_cost.h
//
// Local-cost kernels for the alignment DPs, private to engine/ (header-only: engine/CMakeLists.txt
// compiles engine/*.cc only). Each provider hands out cost rows in order through Row(i), computing
// them a block of kBlockRows rows at a time with one product of the block by all rows of b
// (internal/cost_kernels.h: an AVX-512 or AVX2+FMA kernel when the CPU has one, else one Eigen
// GEMM), so that the full n x m matrix is never held and the arithmetic runs at GEMM speed:
// - CosineRows: cos(a_i, b_j) of row-normalised matrices (a zero row gives 0), clamped to
//   [-1, 1], or to [0, 1] (AMSS: an angle over 90 degrees scores 0).
// - EuclideanRows: ||a_i - b_j|| via ||a||^2 + ||b||^2 - 2 a.b after subtracting a common mean
//   (distances are translation-invariant; centring shrinks the norms and so the cancellation).
//   Cells whose squared distance is under kRecomputeRatio of the norms are recomputed directly,
//   so identical rows give exactly 0.
// - MatrixRows: a precomputed matrix (partial matching reuses one matrix over several passes).
// Row(i) returns a pointer to at least m floats (the row stride may be padded); it stays valid
// until the next Row call.
// Memory: the providers take their working buffers (centred or packed copies of a and b, the
// block) from a small per-thread pool (ScratchFloats), so a scorer call allocates nothing once
// a thread has seen inputs of that size.
// Thread safety: a provider is used by one thread at a time.
#ifndef MOCAPDB_ENGINE_INTERNAL_LOCAL_COST_H_
#define MOCAPDB_ENGINE_INTERNAL_LOCAL_COST_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "engine/feature_sequence.h"
#include "engine/internal/cost_kernels.h"

namespace mocapdb::engine::internal {

using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline constexpr int kBlockRows = 32;

// ---- per-thread scratch ----

struct ScratchSlot {
  std::vector<float> data;
  bool busy = false;
};

inline constexpr int kScratchSlots = 4;
inline thread_local ScratchSlot tl_scratch_slots[kScratchSlots];

// `size` floats (contents unspecified) from a free slot of this thread's pool, or owned by the
// object when every slot is taken (nested providers); the slot is released on destruction.
// Move-only in spirit: copying is deleted.
class ScratchFloats {
 public:
  explicit ScratchFloats(size_t size) {
    for (ScratchSlot& slot : tl_scratch_slots) {
      if (slot.busy) continue;
      slot_ = &slot;
      slot.busy = true;
      if (slot.data.size() < size) slot.data.resize(size);
      ptr_ = slot.data.data();
      return;
    }
    own_.resize(size);
    ptr_ = own_.data();
  }
  ~ScratchFloats() {
    if (slot_ != nullptr) slot_->busy = false;
  }
  ScratchFloats(const ScratchFloats&) = delete;
  ScratchFloats& operator=(const ScratchFloats&) = delete;

  float* data() const { return ptr_; }

 private:
  ScratchSlot* slot_ = nullptr;
  std::vector<float> own_;
  float* ptr_ = nullptr;
};

// ---- row transforms ----

// Rows divided by their norms; rows whose norm is not > 0 stay zero (their cosines are 0). With
// `reversed`, row i of the result is row n-1-i of x.
inline RowMatrixF NormalizedRows(const Eigen::Ref<const RowMatrixF>& x,
                                 const Eigen::Ref<const Eigen::VectorXf>& norms,
                                 bool reversed = false) {
  const Eigen::Index n = x.rows();
  RowMatrixF out(n, x.cols());
  for (Eigen::Index i = 0; i < n; ++i) {
    const float norm = norms(i);
    const Eigen::Index dst = reversed ? n - 1 - i : i;
    if (norm > 0.0f) {
      out.row(dst) = x.row(i) / norm;
    } else {
      out.row(dst).setZero();
    }
  }
  return out;
}

inline RowMatrixF NormalizedRows(const Eigen::Ref<const RowMatrixF>& x) {
  const Eigen::VectorXf norms = x.rowwise().norm();
  return NormalizedRows(x, norms);
}

// Differences of consecutive rows, normalised: row k = (x(k+1) - x(k)) / its norm, zero when
// that norm is not > 0; no rows when x has fewer than 2. Same values as
// NormalizedRows(RowDifferences(x)) in one pass.
inline RowMatrixF NormalizedDifferences(const Eigen::Ref<const RowMatrixF>& x) {
  const Eigen::Index n = std::max<Eigen::Index>(x.rows() - 1, 0);
  RowMatrixF out(n, x.cols());
  for (Eigen::Index k = 0; k < n; ++k) {
    out.row(k) = x.row(k + 1) - x.row(k);
    const float norm = out.row(k).norm();
    if (norm > 0.0f) {
      out.row(k) /= norm;
    } else {
      out.row(k).setZero();
    }
  }
  return out;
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

// ---- providers ----

class CosineRows {
 public:
  // a_unit, b_unit: row-normalised (or zero) rows; both must outlive the provider.
  CosineRows(const RowMatrixF& a_unit, const RowMatrixF& b_unit, bool clamp_at_zero)
      : a_(a_unit),
        b_(b_unit),
        clamp_(clamp_at_zero),
        isa_(IsaInUse()),
        m_(static_cast<int>(b_unit.rows())),
        d_(static_cast<int>(b_unit.cols())),
        stride_(IsaUsesPanels(isa_) ? RoundUpToPanel(m_) : m_),
        scratch_(static_cast<size_t>(kBlockRows) * stride_ +
                 (IsaUsesPanels(isa_) ? static_cast<size_t>(stride_) * (d_ + 1) : 0)) {
    block_ = scratch_.data();
    if (IsaUsesPanels(isa_)) {
      panels_ = block_ + static_cast<size_t>(kBlockRows) * stride_;
      zeros_ = panels_ + static_cast<size_t>(stride_) * d_;
      std::fill(zeros_, zeros_ + stride_, 0.0f);
      PackPanels(b_.data(), m_, d_, d_, panels_);
    }
  }

  const float* Row(int i) {
    if (i < first_ || i >= first_ + rows_) Fill(i);
    return block_ + static_cast<std::ptrdiff_t>(i - first_) * stride_;
  }

 private:
  void Fill(int i) {
    first_ = i;
    rows_ = std::min<int>(kBlockRows, static_cast<int>(a_.rows()) - i);
#if MOCAPDB_HAVE_AVX2_KERNEL
    if (IsaUsesPanels(isa_)) {
      const float* rows[kBlockRows];
      for (int r = 0; r < rows_; ++r) rows[r] = a_.data() + static_cast<std::ptrdiff_t>(i + r) * d_;
      if (clamp_) {
        BlockSimd<Epilogue::kCosineAtZero>(isa_, rows, rows_, d_, panels_, stride_, zeros_, zeros_,
                                           block_, stride_);
      } else {
        BlockSimd<Epilogue::kCosine>(isa_, rows, rows_, d_, panels_, stride_, zeros_, zeros_,
                                     block_, stride_);
      }
      return;
    }
#endif
    Eigen::Map<RowMatrixF> block(block_, rows_, m_);
    block.noalias() = a_.middleRows(i, rows_) * b_.transpose();
    if (clamp_) {
      block = block.cwiseMax(0.0f).cwiseMin(1.0f);
    } else {
      block = block.cwiseMax(-1.0f).cwiseMin(1.0f);
    }
  }

  const RowMatrixF& a_;
  const RowMatrixF& b_;
  bool clamp_;
  Isa isa_;
  int m_, d_, stride_;
  ScratchFloats scratch_;
  float* block_ = nullptr;
  float* panels_ = nullptr;
  float* zeros_ = nullptr;
  int first_ = 0;
  int rows_ = 0;
};

class EuclideanRows {
 public:
  EuclideanRows(const Eigen::Ref<const RowMatrixF>& a, const Eigen::Ref<const RowMatrixF>& b)
      : isa_(IsaInUse()),
        n_(static_cast<int>(a.rows())),
        m_(static_cast<int>(b.rows())),
        d_(static_cast<int>(a.cols())),
        stride_(IsaUsesPanels(isa_) ? RoundUpToPanel(m_) : m_),
        scratch_(static_cast<size_t>(n_ + m_) * d_ + n_ + stride_ +
                 static_cast<size_t>(kBlockRows) * stride_ +
                 (IsaUsesPanels(isa_) ? static_cast<size_t>(stride_) * d_ : 0)) {
    float* p = scratch_.data();
    a_ = p, p += static_cast<size_t>(n_) * d_;
    b_ = p, p += static_cast<size_t>(m_) * d_;
    a_sq_ = p, p += n_;
    b_sq_ = p, p += stride_;
    block_ = p, p += static_cast<size_t>(kBlockRows) * stride_;
    if (IsaUsesPanels(isa_)) panels_ = p;
    // Row by row: contiguous in row-major storage (a colwise() reduction walks columns).
    Eigen::RowVectorXf mean = Eigen::RowVectorXf::Zero(d_);
    for (int i = 0; i < n_; ++i) mean += a.row(i);
    for (int j = 0; j < m_; ++j) mean += b.row(j);
    mean /= static_cast<float>(n_ + m_);
    for (int i = 0; i < n_; ++i) {
      Eigen::Map<Eigen::RowVectorXf> row(a_ + static_cast<std::ptrdiff_t>(i) * d_, d_);
      row = a.row(i) - mean;
      a_sq_[i] = row.squaredNorm();
    }
    for (int j = 0; j < m_; ++j) {
      Eigen::Map<Eigen::RowVectorXf> row(b_ + static_cast<std::ptrdiff_t>(j) * d_, d_);
      row = b.row(j) - mean;
      b_sq_[j] = row.squaredNorm();
    }
    std::fill(b_sq_ + m_, b_sq_ + stride_, 0.0f);
    if (panels_ != nullptr) PackPanels(b_, m_, d_, d_, panels_);
  }

  const float* Row(int i) {
    if (i < first_ || i >= first_ + rows_) Fill(i);
    return block_ + static_cast<std::ptrdiff_t>(i - first_) * stride_;
  }

 private:
  void Fill(int i) {
    first_ = i;
    rows_ = std::min<int>(kBlockRows, n_ - i);
#if MOCAPDB_HAVE_AVX2_KERNEL
    if (IsaUsesPanels(isa_)) {
      const float* rows[kBlockRows];
      for (int r = 0; r < rows_; ++r) rows[r] = a_ + static_cast<std::ptrdiff_t>(i + r) * d_;
      const unsigned flagged = BlockSimd<Epilogue::kDistance>(
          isa_, rows, rows_, d_, panels_, stride_, a_sq_ + i, b_sq_, block_, stride_);
      for (int r = 0; r < rows_; ++r) {
        if ((flagged >> r) & 1u) Recompute(i + r);
      }
      return;
    }
#endif
    Eigen::Map<RowMatrixF> block(block_, rows_, m_);
    block.noalias() =
        Eigen::Map<const RowMatrixF>(a_ + static_cast<std::ptrdiff_t>(i) * d_, rows_, d_) *
        Eigen::Map<const RowMatrixF>(b_, m_, d_).transpose();
    for (int r = 0; r < rows_; ++r) {
      const float na = a_sq_[i + r];
      float* out = block_ + static_cast<std::ptrdiff_t>(r) * stride_;
      bool any = false;
      for (int j = 0; j < m_; ++j) {
        const float sum = na + b_sq_[j];
        const float sq = sum - 2.0f * out[j];
        const bool ok = sq > kRecomputeRatio * sum;
        out[j] = ok ? std::sqrt(sq) : -1.0f;
        any |= !ok;
      }
      if (any) Recompute(i + r);
    }
  }

  // Row i of the block: every cell marked -1 gets its distance computed directly.
  void Recompute(int i) {
    float* out = block_ + static_cast<std::ptrdiff_t>(i - first_) * stride_;
    const Eigen::Map<const Eigen::RowVectorXf> ai(a_ + static_cast<std::ptrdiff_t>(i) * d_, d_);
    for (int j = 0; j < m_; ++j) {
      if (out[j] >= 0.0f) continue;
      const Eigen::Map<const Eigen::RowVectorXf> bj(b_ + static_cast<std::ptrdiff_t>(j) * d_, d_);
      out[j] = (ai - bj).norm();
    }
  }

  Isa isa_;
  int n_, m_, d_, stride_;
  ScratchFloats scratch_;
  float* a_ = nullptr;  // centred a, n x d
  float* b_ = nullptr;  // centred b, m x d
  float* a_sq_ = nullptr;
  float* b_sq_ = nullptr;  // stride_ entries, zero past m
  float* block_ = nullptr;
  float* panels_ = nullptr;
  int first_ = 0;
  int rows_ = 0;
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
