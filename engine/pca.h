// File: engine/pca.h
//
// Principal component analysis of summary vectors: an optional step between SummaryVector
// (summary.h) and the FLANN coarse index (coarse_index.h), since kd-trees lose their edge in high
// dimension (a PAA of 8 segments over 22 joints has 528 values). FitPca computes the covariance
// in double and its symmetric eigendecomposition (Eigen::SelfAdjointEigenSolver): O(n d^2 + d^3)
// time, O(d^2) memory, exact, deterministic (each component's sign is fixed so that its largest
// absolute entry is positive). EncodePca / DecodePca give a versioned, checksummed byte string for
// storage. Stateless; every function is pure and thread-safe.
//
// Usage:
//   PcaModel pca = FitPca(summaries /* n x d */, 32);
//   Eigen::VectorXf reduced = Project(pca, summary);  // 32 values
#ifndef MOCAPDB_ENGINE_PCA_H_
#define MOCAPDB_ENGINE_PCA_H_

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "model/status.h"

namespace mocapdb::engine {

struct PcaModel {
  Eigen::VectorXf mean;        // d: the mean of the fitted rows
  Eigen::MatrixXf components;  // k x d: principal axes as orthonormal rows, largest variance first
  Eigen::VectorXf variances;   // k: the variance (1/n) of the data along each component, descending

  int input_dims() const { return static_cast<int>(mean.size()); }
  int output_dims() const { return static_cast<int>(components.rows()); }
};

// Fits a k-component model to `rows` (n x d, one observation per row).
// REQUIRES (programmer errors, checked): n >= 1, 1 <= k <= min(n, d), every value finite.
// Components beyond the rank of the centred data have variance 0 and are still orthonormal
// (an arbitrary basis of the remaining space). Cost O(n d^2 + d^3) time, O(d^2) extra memory.
PcaModel FitPca(const Eigen::Ref<const Eigen::MatrixXf>& rows, int k);

// components * (x - mean): k values. REQUIRES x.size() == model.input_dims() (checked).
// O(k d). Thread-safe.
Eigen::VectorXf Project(const PcaModel& model, const Eigen::Ref<const Eigen::VectorXf>& x);

// mean + components^T y, the point of input space that Project maps to y: exact for points in
// the span of the components. REQUIRES y.size() == model.output_dims() (checked). O(k d).
Eigen::VectorXf Reconstruct(const PcaModel& model, const Eigen::Ref<const Eigen::VectorXf>& y);

// Versioned little-endian bytes: magic "MCDBPCA1", version, d, k, mean, variances, components,
// a 64-bit checksum of all that. Size 32 + 4 (d + k + k d) bytes.
std::string EncodePca(const PcaModel& model);

// The inverse of EncodePca. Corruption "pca: ..." for a wrong magic, an unknown version, a
// length that does not match d and k, a checksum mismatch or non-finite values. Never crashes on
// any input. O(bytes).
Result<PcaModel> DecodePca(std::string_view bytes);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PCA_H_
