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

// Cosines of the rows of a with the rows of b. Three ways to say what the rows are:
// - unit rows (row-normalised or zero) as they are;
// - rows with their norms (FeatureSequence's), optionally both sides reversed (row i of a side
//   is its row n-1-i): the SIMD kernels scale each product by both inverse norms, so no
//   normalised copy is made (a row whose norm is not > 0 has cosine 0 with everything);
// - the differences of consecutive rows (AMSS: row k is x(k+1) - x(k)), scaled likewise.
// The portable path normalises copies first (NormalizedRows, NormalizedDifferences) and takes
// one Eigen product of them; with bf16 cosines (internal/cost_kernels.h, BfloatCosinesInUse)
// the products come from bf16 pairs of the same rows and panels. The inputs must outlive the
// provider.
class CosineRows {
 public:
  struct RowsTag {};
  struct DifferencesTag {};
  static constexpr RowsTag kRows{};
  static constexpr DifferencesTag kDifferences{};

  CosineRows(const RowMatrixF& a_unit, const RowMatrixF& b_unit, bool clamp_at_zero)
      : CosineRows(static_cast<int>(a_unit.rows()), static_cast<int>(b_unit.rows()),
                   static_cast<int>(b_unit.cols()), clamp_at_zero, 0) {
    SetA(a_unit.data(), d_, false);
    b_unit_ = b_unit.data();
#if MOCAPDB_HAVE_AVX2_KERNEL
    if (simd_) {
      std::fill(a_scale_, a_scale_ + n_, 1.0f);
      std::fill(b_scale_, b_scale_ + stride_, 1.0f);
      PackRowsAvx2(RowSource::kRows, b_unit.data(), m_, d_, d_, nullptr, panels_, nullptr);
      PairForBfloat();
    }
#endif
  }

  CosineRows(RowsTag, const SequenceView& a, const SequenceView& b, bool reversed,
             bool clamp_at_zero)
      : CosineRows(a.length(), b.length(), b.dims(), clamp_at_zero, 0) {
    if (!simd_) {
      own_a_ = NormalizedRows(a.features, a.norms, reversed);
      own_b_ = NormalizedRows(b.features, b.norms, reversed);
      SetA(own_a_.data(), d_, false);
      b_unit_ = own_b_.data();
      return;
    }
    SetA(a.features.data(), d_, reversed);
    for (int i = 0; i < n_; ++i) a_scale_[i] = InverseNorm(a.norms(reversed ? n_ - 1 - i : i));
    for (int j = 0; j < m_; ++j) b_scale_[j] = InverseNorm(b.norms(reversed ? m_ - 1 - j : j));
    std::fill(b_scale_ + m_, b_scale_ + stride_, 0.0f);
    const float* b_first = reversed && m_ > 0
                               ? b.features.data() + static_cast<std::ptrdiff_t>(m_ - 1) * d_
                               : b.features.data();
#if MOCAPDB_HAVE_AVX2_KERNEL
    PackRowsAvx2(RowSource::kRows, b_first, m_, d_, reversed ? -d_ : d_, nullptr, panels_, nullptr);
    PairForBfloat();
#endif
  }

  CosineRows(DifferencesTag, const Eigen::Ref<const RowMatrixF>& a,
             const Eigen::Ref<const RowMatrixF>& b, bool clamp_at_zero)
      : CosineRows(std::max<int>(static_cast<int>(a.rows()) - 1, 0),
                   std::max<int>(static_cast<int>(b.rows()) - 1, 0), static_cast<int>(b.cols()),
                   clamp_at_zero,
                   static_cast<size_t>(std::max<Eigen::Index>(a.rows() - 1, 0)) * b.cols()) {
    if (!simd_) {
      own_a_ = NormalizedDifferences(a);
      own_b_ = NormalizedDifferences(b);
      SetA(own_a_.data(), d_, false);
      b_unit_ = own_b_.data();
      return;
    }
#if MOCAPDB_HAVE_AVX2_KERNEL
    // The differences of a written out (the kernel broadcasts from its rows), b's packed as they
    // are made; the squared norms land in the scales and become their inverse square roots.
    TransformRowsAvx2(RowSource::kDifferences, a.data(), n_, d_, a.outerStride(), nullptr, extra_,
                      a_scale_);
    PackRowsAvx2(RowSource::kDifferences, b.data(), m_, d_, b.outerStride(), nullptr, panels_,
                 b_scale_);
    InverseNormsAvx2(a_scale_, n_);
    InverseNormsAvx2(b_scale_, m_);
    std::fill(b_scale_ + m_, b_scale_ + stride_, 0.0f);
    SetA(extra_, d_, false);
    PairForBfloat();
#endif
  }

  const float* Row(int i) {
    if (i < first_ || i >= first_ + rows_) Fill(i);
    return block_ + static_cast<std::ptrdiff_t>(i - first_) * stride_;
  }

 private:
  // The common part: sizes and scratch (`extra` floats more for the differences).
  CosineRows(int n, int m, int d, bool clamp_at_zero, size_t extra)
      : clamp_(clamp_at_zero),
        isa_(IsaInUse()),
        simd_(IsaUsesPanels(isa_)),
        n_(n),
        m_(m),
        d_(d),
        stride_(simd_ ? RoundUpToPanel(m_) : m_),
#if MOCAPDB_HAVE_AVX2_KERNEL
        bfloat_(simd_ && BfloatCosinesInUse()),
#endif
        scratch_(static_cast<size_t>(kBlockRows) * stride_ +
                 (simd_ ? static_cast<size_t>(stride_) * (d_ + 1) + n_ + extra : 0) +
                 (bfloat_ ? static_cast<size_t>(stride_ + n_) * ((d_ + 1) / 2) : 0)) {
    block_ = scratch_.data();
    if (simd_) {
      panels_ = block_ + static_cast<size_t>(kBlockRows) * stride_;
      b_scale_ = panels_ + static_cast<size_t>(stride_) * d_;
      a_scale_ = b_scale_ + stride_;
      extra_ = a_scale_ + n_;
    }
    if (bfloat_) {
      pair_panels_ = extra_ + extra;
      a_pairs_ = pair_panels_ + static_cast<size_t>(stride_) * ((d_ + 1) / 2);
    }
  }

#if MOCAPDB_HAVE_AVX2_KERNEL
  // With bf16 products (BfloatCosinesInUse): the packed panels and a's rows (in the provider's
  // order) as bf16 pairs.
  void PairForBfloat() {
    if (!bfloat_) return;
    PairPanelsAvx512(panels_, stride_, d_, pair_panels_);
    PairRowsAvx512(a_rows_, n_, d_, a_ld_, a_reversed_, a_pairs_);
  }
#endif

  static float InverseNorm(float norm) { return norm > 0.0f ? 1.0f / norm : 0.0f; }

  void SetA(const float* rows, int ld, bool reversed) {
    a_rows_ = rows;
    a_ld_ = ld;
    a_reversed_ = reversed;
  }

  void Fill(int i) {
    first_ = i;
    rows_ = std::min<int>(kBlockRows, n_ - i);
#if MOCAPDB_HAVE_AVX2_KERNEL
    if (bfloat_) {
      const int pairs = BfloatPairs(d_);
      const float* rows[kBlockRows];
      for (int r = 0; r < rows_; ++r)
        rows[r] = a_pairs_ + static_cast<std::ptrdiff_t>(i + r) * pairs;
      if (clamp_) {
        BlockBf16Avx512<Epilogue::kCosineAtZero>(rows, rows_, d_, pair_panels_, stride_,
                                                 a_scale_ + i, b_scale_, block_, stride_);
      } else {
        BlockBf16Avx512<Epilogue::kCosine>(rows, rows_, d_, pair_panels_, stride_, a_scale_ + i,
                                           b_scale_, block_, stride_);
      }
      return;
    }
    if (simd_) {
      const float* rows[kBlockRows];
      for (int r = 0; r < rows_; ++r) {
        const int row = a_reversed_ ? n_ - 1 - (i + r) : i + r;
        rows[r] = a_rows_ + static_cast<std::ptrdiff_t>(row) * a_ld_;
      }
      if (clamp_) {
        BlockSimd<Epilogue::kCosineAtZero>(isa_, rows, rows_, d_, panels_, stride_, a_scale_ + i,
                                           b_scale_, block_, stride_);
      } else {
        BlockSimd<Epilogue::kCosine>(isa_, rows, rows_, d_, panels_, stride_, a_scale_ + i,
                                     b_scale_, block_, stride_);
      }
      return;
    }
#endif
    const Eigen::Map<const RowMatrixF> a(a_rows_ + static_cast<std::ptrdiff_t>(i) * a_ld_, rows_,
                                         d_);
    const Eigen::Map<const RowMatrixF> b(b_unit_, m_, d_);
    Eigen::Map<RowMatrixF> block(block_, rows_, m_);
    block.noalias() = a * b.transpose();
    if (clamp_) {
      block = block.cwiseMax(0.0f).cwiseMin(1.0f);
    } else {
      block = block.cwiseMax(-1.0f).cwiseMin(1.0f);
    }
  }

  bool clamp_;
  Isa isa_;
  bool simd_;
  int n_, m_, d_, stride_;
  bool bfloat_ = false;  // bf16 products (BfloatCosinesInUse)
  ScratchFloats scratch_;
  float* block_ = nullptr;
  float* pair_panels_ = nullptr;  // bf16: the panels as pairs (PairPanelsAvx512)
  float* a_pairs_ = nullptr;      // bf16: a's rows as pairs, n_ x BfloatPairs(d_)
  float* panels_ = nullptr;       // SIMD: b packed (PackPanels)
  float* b_scale_ = nullptr;      // SIMD: stride_ scales of b's rows, zero past m_
  float* a_scale_ = nullptr;      // SIMD: n_ scales of a's rows, in the provider's order
  float* extra_ = nullptr;        // SIMD, differences: a's differences, n_ x d_
  const float* a_rows_ = nullptr;
  int a_ld_ = 0;
  bool a_reversed_ = false;
  const float* b_unit_ = nullptr;  // portable: m_ x d_ unit rows
  RowMatrixF own_a_, own_b_;       // portable, rows or differences: the normalised copies
  int first_ = 0;
  int rows_ = 0;
};

class EuclideanRows {
 public:
  // a and b must outlive the provider (recomputed cells read their rows).
  EuclideanRows(const Eigen::Ref<const RowMatrixF>& a, const Eigen::Ref<const RowMatrixF>& b)
      : isa_(IsaInUse()),
        simd_(IsaUsesPanels(isa_)),
        n_(static_cast<int>(a.rows())),
        m_(static_cast<int>(b.rows())),
        d_(static_cast<int>(a.cols())),
        stride_(simd_ ? RoundUpToPanel(m_) : m_),
        a_rows_(a.data()),
        b_rows_(b.data()),
        lda_(a.outerStride()),
        ldb_(b.outerStride()),
        scratch_(static_cast<size_t>(n_) * d_ + n_ + stride_ + d_ +
                 static_cast<size_t>(kBlockRows) * stride_ + static_cast<size_t>(stride_) * d_) {
    float* p = scratch_.data();
    a_ = p, p += static_cast<size_t>(n_) * d_;
    a_sq_ = p, p += n_;
    b_sq_ = p, p += stride_;
    mean_ = p, p += d_;
    block_ = p, p += static_cast<size_t>(kBlockRows) * stride_;
    // The SIMD paths keep b packed only; the portable one a centred copy (stride_ == m_ there).
    (simd_ ? panels_ : b_) = p;
    std::fill(b_sq_ + m_, b_sq_ + stride_, 0.0f);
#if MOCAPDB_HAVE_AVX2_KERNEL
    if (simd_) {
      // The common mean, then each side centred with its squared norms in one pass; b is
      // packed as it is centred.
      std::fill(mean_, mean_ + d_, 0.0f);
      AddColumnSumsAvx2(a_rows_, n_, d_, lda_, mean_);
      AddColumnSumsAvx2(b_rows_, m_, d_, ldb_, mean_);
      if (n_ + m_ > 0) {
        for (int k = 0; k < d_; ++k) mean_[k] /= static_cast<float>(n_ + m_);
      }
      TransformRowsAvx2(RowSource::kCentred, a_rows_, n_, d_, lda_, mean_, a_, a_sq_);
      PackRowsAvx2(RowSource::kCentred, b_rows_, m_, d_, ldb_, mean_, panels_, b_sq_);
      return;
    }
#endif
    // Row by row: contiguous in row-major storage (a colwise() reduction walks columns).
    Eigen::Map<Eigen::RowVectorXf> mean(mean_, d_);
    mean.setZero();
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
    if (simd_) {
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

  // Row i of the block: every cell marked -1 gets its distance computed directly from the
  // rows as given (identical rows give exactly 0).
  void Recompute(int i) {
    float* out = block_ + static_cast<std::ptrdiff_t>(i - first_) * stride_;
    const Eigen::Map<const Eigen::RowVectorXf> ai(a_rows_ + i * lda_, d_);
    for (int j = 0; j < m_; ++j) {
      if (out[j] >= 0.0f) continue;
      const Eigen::Map<const Eigen::RowVectorXf> bj(b_rows_ + j * ldb_, d_);
      out[j] = (ai - bj).norm();
    }
  }

  Isa isa_;
  bool simd_;
  int n_, m_, d_, stride_;
  const float* a_rows_;  // a and b as given
  const float* b_rows_;
  Eigen::Index lda_, ldb_;
  ScratchFloats scratch_;
  float* a_ = nullptr;  // centred a, n x d
  float* b_ = nullptr;  // portable: centred b, m x d
  float* a_sq_ = nullptr;
  float* b_sq_ = nullptr;  // stride_ entries, zero past m
  float* mean_ = nullptr;
  float* block_ = nullptr;
  float* panels_ = nullptr;  // SIMD: centred b packed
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
