// Upper bounds of A-LTK and AMSS scores: see similarity_bounds.h.
#include "engine/similarity_bounds.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/internal/local_cost.h"

namespace mocapdb::engine {
namespace {

// What x and c (the header) are rounded by: float dot products of unit rows of up to a few
// hundred dimensions are within about 1e-5 of exact.
constexpr double kCosineRounding = 2e-5;

}  // namespace

SimilarityBounds::SimilarityBounds(Measure measure, const FeatureSequence& query,
                                   AmssForm amss_form)
    : measure_(measure), amss_form_(amss_form) {
  if (measure_ == Measure::kDtw) return;
  // The rows the scorers take their cosines of (internal/local_cost.h): A-LTK normalises the
  // features, AMSS the differences; a cosine does not depend on the norms, so A-LTK's rows are
  // used as they are, divided by their norms where it matters.
  query_rows_ = measure_ == Measure::kAltk ? Rows(query.features)
                                           : internal::NormalizedDifferences(query.features);
  query_inverse_norms_ = InverseNorms(query_rows_);
  query_cap_ = CapOf(query_rows_, query_inverse_norms_);
}

Eigen::VectorXf SimilarityBounds::InverseNorms(const RowsRef& rows) {
  Eigen::VectorXf out = rows.rowwise().norm();
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = out(i) > 0 ? 1 / out(i) : 0.0f;
  return out;
}

SimilarityBounds::Cap SimilarityBounds::CapOf(const RowsRef& rows,
                                              const Eigen::VectorXf& inverse_norms) {
  Cap cap;
  if (rows.rows() == 0) return cap;
  const Eigen::VectorXf sum = rows.transpose() * inverse_norms;  // the sum of the unit rows
  const float norm = sum.norm();
  if (!(norm > 0)) {
    cap.cos_radius = -1;  // no direction: a cap of radius pi, every bound is 1
    cap.sin_radius = 0;
    cap.centre = Eigen::VectorXf::Zero(rows.cols());
    return cap;
  }
  cap.centre = sum / norm;
  const Eigen::VectorXf dots = rows * cap.centre;
  double min_cos = 1.0;
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    if (inverse_norms(i) > 0) {
      min_cos = std::min(min_cos, static_cast<double>(dots(i)) * inverse_norms(i));
    }
  }
  cap.cos_radius = std::max(-1.0, min_cos - kCosineRounding);
  cap.sin_radius = std::sqrt(std::max(0.0, 1 - cap.cos_radius * cap.cos_radius));
  return cap;
}

Eigen::VectorXd SimilarityBounds::RowBounds(const RowsRef& rows,
                                            const Eigen::VectorXf& inverse_norms, const Cap& cap) {
  Eigen::VectorXd out(rows.rows());
  const Eigen::VectorXf dots = rows * cap.centre;
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    double bound = 0.0;  // a zero row has similarity 0 with every row
    if (inverse_norms(i) > 0) {
      const double x =
          std::min(1.0, static_cast<double>(dots(i)) * inverse_norms(i) + kCosineRounding);
      bound = x >= cap.cos_radius
                  ? 1.0
                  : x * cap.cos_radius + std::sqrt(std::max(0.0, 1 - x * x)) * cap.sin_radius;
    }
    out(i) = std::clamp(bound, 0.0, 1.0);  // floored at 0: see the header
  }
  return out;
}

double SimilarityBounds::Aggregate(const Eigen::VectorXd& rows, int other_length) const {
  const double max = rows.maxCoeff();
  if (measure_ == Measure::kAmss && amss_form_ == AmssForm::kUnconstrained) {
    const double n = static_cast<double>(rows.size());
    const double bound = (rows.sum() + (other_length - 1) * max) / (n + other_length - 1);
    return std::min(max, bound);
  }
  return max;
}

double SimilarityBounds::Bound(const RowsRef& rows, const Eigen::VectorXf& inverse_norms) const {
  if (query_rows_.rows() == 0 || rows.rows() == 0) return 0.0;
  const Cap cap = CapOf(rows, inverse_norms);
  const int n = static_cast<int>(query_rows_.rows()), m = static_cast<int>(rows.rows());
  const double by_rows = Aggregate(RowBounds(query_rows_, query_inverse_norms_, cap), m);
  const double by_cols = Aggregate(RowBounds(rows, inverse_norms, query_cap_), n);
  return std::min(by_rows, by_cols);
}

double SimilarityBounds::UpperBound(const FeatureSequence& candidate) const {
  if (measure_ == Measure::kDtw) return std::numeric_limits<double>::infinity();
  if (measure_ == Measure::kAltk) {
    // The scorer's zero rows are those of norm not > 0 (NormalizedRows).
    Eigen::VectorXf inverse(candidate.length());
    for (int i = 0; i < candidate.length(); ++i) {
      inverse(i) = candidate.norms(i) > 0 ? 1 / candidate.norms(i) : 0.0f;
    }
    return Bound(candidate.features, inverse);
  }
  const Rows differences = internal::NormalizedDifferences(candidate.features);
  return Bound(differences, InverseNorms(differences));
}

}  // namespace mocapdb::engine
