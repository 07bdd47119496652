// File: engine/pca.cc
//
// PCA by eigendecomposition of the covariance (pca.h), and its byte encoding. The byte format:
//   offset  size      field
//   0       8         magic "MCDBPCA1"
//   8       4         version (uint32, 1)
//   12      4         d (uint32)
//   16      4         k (uint32)
//   20      4         reserved, 0
//   24      4 d       mean (float32)
//   ...     4 k       variances (float32)
//   ...     4 k d     components, row-major (float32)
//   end-8   8         checksum (uint64) of every byte before it
// All little-endian (static_assert below).
#include "engine/pca.h"

#include <Eigen/Eigenvalues>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "engine/internal/checksum.h"

namespace mocapdb::engine {
namespace {

static_assert(std::endian::native == std::endian::little, "the PCA byte format is little-endian");

constexpr char kMagic[8] = {'M', 'C', 'D', 'B', 'P', 'C', 'A', '1'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 24;
constexpr size_t kChecksumBytes = 8;
// Upper bound of d and k on decode, so a corrupt header cannot ask for gigabytes.
constexpr uint32_t kMaxDims = 1u << 20;

using internal::Checksum;

void PutU32(std::string* out, uint32_t v) { out->append(reinterpret_cast<const char*>(&v), 4); }

void PutFloats(std::string* out, const float* p, size_t n) {
  out->append(reinterpret_cast<const char*>(p), n * sizeof(float));
}

uint32_t GetU32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

}  // namespace

PcaModel FitPca(const Eigen::Ref<const Eigen::MatrixXf>& rows, int k) {
  const Eigen::Index n = rows.rows();
  const Eigen::Index d = rows.cols();
  MOCAPDB_DCHECK(n >= 1, "FitPca: no rows");
  MOCAPDB_DCHECK(k >= 1 && k <= std::min(n, d), "FitPca: k must be in 1..min(rows, cols)");
  MOCAPDB_DCHECK(rows.allFinite(), "FitPca: non-finite input");
  const Eigen::MatrixXd x = rows.cast<double>();
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - mean;
  const Eigen::MatrixXd cov = (centred.transpose() * centred) / static_cast<double>(n);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(cov);
  MOCAPDB_DCHECK(solver.info() == Eigen::Success, "FitPca: eigensolver failed");
  // Eigenvalues come in ascending order: take the last k, largest first.
  PcaModel model;
  model.mean = mean.transpose().cast<float>();
  model.components.resize(k, d);
  model.variances.resize(k);
  for (int c = 0; c < k; ++c) {
    const Eigen::Index src = d - 1 - c;
    Eigen::VectorXd axis = solver.eigenvectors().col(src);
    Eigen::Index largest = 0;
    axis.cwiseAbs().maxCoeff(&largest);
    if (axis(largest) < 0) axis = -axis;
    model.components.row(c) = axis.transpose().cast<float>();
    model.variances(c) = static_cast<float>(std::max(0.0, solver.eigenvalues()(src)));
  }
  return model;
}

Eigen::VectorXf Project(const PcaModel& model, const Eigen::Ref<const Eigen::VectorXf>& x) {
  MOCAPDB_DCHECK(x.size() == model.input_dims(), "Project: vector length != model input dims");
  return model.components * (x - model.mean);
}

Eigen::VectorXf Reconstruct(const PcaModel& model, const Eigen::Ref<const Eigen::VectorXf>& y) {
  MOCAPDB_DCHECK(y.size() == model.output_dims(), "Reconstruct: vector length != model dims");
  return model.mean + model.components.transpose() * y;
}

std::string EncodePca(const PcaModel& model) {
  const uint32_t d = static_cast<uint32_t>(model.input_dims());
  const uint32_t k = static_cast<uint32_t>(model.output_dims());
  MOCAPDB_DCHECK(model.components.cols() == static_cast<Eigen::Index>(d) &&
                     model.variances.size() == static_cast<Eigen::Index>(k),
                 "EncodePca: inconsistent model shapes");
  std::string out(kMagic, sizeof(kMagic));
  out.reserve(kHeaderBytes + 4 * (d + k + static_cast<size_t>(k) * d) + kChecksumBytes);
  PutU32(&out, kVersion);
  PutU32(&out, d);
  PutU32(&out, k);
  PutU32(&out, 0);
  PutFloats(&out, model.mean.data(), d);
  PutFloats(&out, model.variances.data(), k);
  const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows =
      model.components;
  PutFloats(&out, rows.data(), static_cast<size_t>(k) * d);
  const uint64_t sum = Checksum(out);
  out.append(reinterpret_cast<const char*>(&sum), sizeof(sum));
  return out;
}

Result<PcaModel> DecodePca(std::string_view bytes) {
  constexpr std::string_view kPlace = "pca";
  if (bytes.size() < kHeaderBytes + kChecksumBytes) {
    return Status::Corruption(kPlace, "truncated: " + std::to_string(bytes.size()) + " bytes");
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return Status::Corruption(kPlace, "bad magic");
  }
  const uint32_t version = GetU32(bytes.data() + 8);
  if (version != kVersion) {
    return Status::Corruption(kPlace, "unsupported version " + std::to_string(version));
  }
  const uint32_t d = GetU32(bytes.data() + 12);
  const uint32_t k = GetU32(bytes.data() + 16);
  if (d == 0 || k == 0 || d > kMaxDims || k > d) {
    return Status::Corruption(kPlace,
                              "bad shape d=" + std::to_string(d) + " k=" + std::to_string(k));
  }
  const size_t floats = d + k + static_cast<size_t>(k) * d;
  const size_t expected = kHeaderBytes + 4 * floats + kChecksumBytes;
  if (bytes.size() != expected) {
    return Status::Corruption(kPlace, "length " + std::to_string(bytes.size()) + " != expected " +
                                          std::to_string(expected));
  }
  uint64_t stored;
  std::memcpy(&stored, bytes.data() + expected - kChecksumBytes, sizeof(stored));
  if (stored != Checksum(bytes.substr(0, expected - kChecksumBytes))) {
    return Status::Corruption(kPlace, "checksum mismatch");
  }
  PcaModel model;
  const char* p = bytes.data() + kHeaderBytes;
  model.mean.resize(d);
  std::memcpy(model.mean.data(), p, 4 * static_cast<size_t>(d));
  p += 4 * static_cast<size_t>(d);
  model.variances.resize(k);
  std::memcpy(model.variances.data(), p, 4 * static_cast<size_t>(k));
  p += 4 * static_cast<size_t>(k);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows(k, d);
  std::memcpy(rows.data(), p, 4 * static_cast<size_t>(k) * d);
  model.components = rows;
  if (!model.mean.allFinite() || !model.variances.allFinite() || !model.components.allFinite()) {
    return Status::Corruption(kPlace, "non-finite values");
  }
  return model;
}

}  // namespace mocapdb::engine
