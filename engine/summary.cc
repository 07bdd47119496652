// File: engine/summary.cc
//
// Summary vectors (summary.h): fractional piecewise aggregate approximation and per-dimension
// statistics of a feature sequence. Accumulates in double so that long clips (tens of thousands
// of frames) lose no precision, then rounds once to float.
#include "engine/summary.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <string_view>

#include "engine/internal/checksum.h"

namespace mocapdb::engine {
namespace {

// Statistics blocks: mean, standard deviation, min, max, mean absolute velocity.
constexpr int kStatisticsBlocks = 5;

Eigen::VectorXf PiecewiseAggregate(const FeatureMatrix& x, int segments) {
  const int n = static_cast<int>(x.rows());
  const int d = static_cast<int>(x.cols());
  Eigen::VectorXd out = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(segments) * d);
  // Time is measured in units of 1/segments of a frame, so every border is an integer: segment j
  // spans [j n, (j+1) n) and frame i spans [i S, (i+1) S). Each segment has length n in these
  // units, and every overlap is an exact integer.
  const int64_t seg_len = n;
  for (int j = 0; j < segments; ++j) {
    const int64_t seg_begin = static_cast<int64_t>(j) * n;
    const int64_t seg_end = seg_begin + seg_len;
    const int first = static_cast<int>(seg_begin / segments);
    const int last = static_cast<int>(std::min<int64_t>((seg_end - 1) / segments, n - 1));
    auto block = out.segment(static_cast<Eigen::Index>(j) * d, d);
    for (int i = first; i <= last; ++i) {
      const int64_t frame_begin = static_cast<int64_t>(i) * segments;
      const int64_t frame_end = frame_begin + segments;
      const int64_t overlap = std::min(seg_end, frame_end) - std::max(seg_begin, frame_begin);
      if (overlap <= 0) continue;
      block += static_cast<double>(overlap) * x.row(i).transpose().cast<double>();
    }
    block /= static_cast<double>(seg_len);
  }
  return out.cast<float>();
}

Eigen::VectorXf Statistics(const FeatureSequence& seq) {
  const FeatureMatrix& x = seq.features;
  const int n = static_cast<int>(x.rows());
  const int d = static_cast<int>(x.cols());
  const Eigen::MatrixXd xd = x.cast<double>();
  const Eigen::RowVectorXd mean = xd.colwise().mean();
  const Eigen::RowVectorXd var = (xd.rowwise() - mean).array().square().colwise().mean();
  Eigen::RowVectorXd velocity = Eigen::RowVectorXd::Zero(d);
  if (n > 1) {
    velocity = (xd.bottomRows(n - 1) - xd.topRows(n - 1)).array().abs().colwise().mean();
    if (seq.frame_rate_hz > 0) velocity *= seq.frame_rate_hz;
  }
  Eigen::VectorXf out(static_cast<Eigen::Index>(kStatisticsBlocks) * d);
  out.segment(0, d) = mean.transpose().cast<float>();
  out.segment(d, d) = var.array().sqrt().matrix().transpose().cast<float>();
  out.segment(2 * d, d) = x.colwise().minCoeff().transpose();
  out.segment(3 * d, d) = x.colwise().maxCoeff().transpose();
  out.segment(4 * d, d) = velocity.transpose().cast<float>();
  return out;
}

}  // namespace

Status ValidateSummaryOptions(const SummaryOptions& options) {
  switch (options.kind) {
    case SummaryKind::kPiecewiseAggregate:
      if (options.segments < 1 || options.segments > kMaxSummarySegments) {
        return Status::InvalidArgument(
            "summary options", "segments must be in 1.." + std::to_string(kMaxSummarySegments) +
                                   ", got " + std::to_string(options.segments));
      }
      return Status::Ok();
    case SummaryKind::kStatistics:
      return Status::Ok();
  }
  return Status::InvalidArgument("summary options",
                                 "unknown kind " + std::to_string(static_cast<int>(options.kind)));
}

int SummaryLength(const SummaryOptions& options, int dims) {
  MOCAPDB_DCHECK(ValidateSummaryOptions(options).ok(), "SummaryLength: invalid options");
  MOCAPDB_DCHECK(dims >= 0, "SummaryLength: negative dims");
  if (options.kind == SummaryKind::kStatistics) return kStatisticsBlocks * dims;
  return options.segments * dims;
}

Eigen::VectorXf SummaryVector(const FeatureSequence& poses, const SummaryOptions& options) {
  MOCAPDB_DCHECK(ValidateSummaryOptions(options).ok(), "SummaryVector: invalid options");
  MOCAPDB_DCHECK(poses.length() >= 1, "SummaryVector: empty sequence");
  if (options.kind == SummaryKind::kStatistics) return Statistics(poses);
  return PiecewiseAggregate(poses.features, options.segments);
}

uint64_t SummaryHash(const float* values, size_t count) {
  return internal::Checksum(
      std::string_view(reinterpret_cast<const char*>(values), count * sizeof(float)));
}

}  // namespace mocapdb::engine
