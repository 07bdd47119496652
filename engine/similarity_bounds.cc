// Upper bounds of A-LTK and AMSS scores: see similarity_bounds.h.
#include "engine/similarity_bounds.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/internal/local_cost.h"

namespace mocapdb::engine {

SimilarityBounds::SimilarityBounds(Measure measure, const FeatureSequence& query,
                                   AmssForm amss_form)
    : measure_(measure), amss_form_(amss_form) {
  if (measure_ == Measure::kDtw) return;
  query_unit_ = UnitRows(query);
  query_cap_ = CapOf(query_unit_);
}

Eigen::MatrixXd SimilarityBounds::UnitRows(const FeatureSequence& s) const {
  // The same unit rows the scorers take their cosines of (internal/local_cost.h).
  if (measure_ == Measure::kAltk) {
    if (s.empty()) return {};
    return internal::NormalizedRows(s.features, s.norms).cast<double>();
  }
  return internal::NormalizedDifferences(s.features).cast<double>();
}

SimilarityBounds::Cap SimilarityBounds::CapOf(const Eigen::MatrixXd& unit) {
  Cap cap;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(unit.cols());
  for (Eigen::Index i = 0; i < unit.rows(); ++i) {
    if (unit.row(i).squaredNorm() > 0) sum += unit.row(i).transpose();
  }
  const double norm = sum.norm();
  if (!(norm > 0)) return cap;  // no direction: no cap, every bound is 1
  cap.centre = sum / norm;
  double min_cos = 1.0;
  for (Eigen::Index i = 0; i < unit.rows(); ++i) {
    const double sq = unit.row(i).squaredNorm();
    if (!(sq > 0)) continue;
    min_cos = std::min(min_cos, unit.row(i).dot(cap.centre) / std::sqrt(sq));
  }
  cap.radius = std::acos(std::clamp(min_cos, -1.0, 1.0));
  return cap;
}

Eigen::VectorXd SimilarityBounds::RowBounds(const Eigen::MatrixXd& unit, const Cap& cap) {
  Eigen::VectorXd out(unit.rows());
  for (Eigen::Index i = 0; i < unit.rows(); ++i) {
    const double sq = unit.row(i).squaredNorm();
    double bound = 1.0;
    if (!(sq > 0)) {
      bound = 0.0;  // a zero row has similarity 0 with every row
    } else if (cap.centre.size() > 0) {
      const double angle =
          std::acos(std::clamp(unit.row(i).dot(cap.centre) / std::sqrt(sq), -1.0, 1.0));
      bound = std::cos(std::max(0.0, angle - cap.radius));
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

double SimilarityBounds::UpperBound(const FeatureSequence& candidate) const {
  if (measure_ == Measure::kDtw) return std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd unit = UnitRows(candidate);
  if (query_unit_.rows() == 0 || unit.rows() == 0) return 0.0;
  const Cap cap = CapOf(unit);
  const int n = static_cast<int>(query_unit_.rows()), m = static_cast<int>(unit.rows());
  const double by_rows = Aggregate(RowBounds(query_unit_, cap), m);
  const double by_cols = Aggregate(RowBounds(unit, query_cap_), n);
  return std::min(by_rows, by_cols);
}

}  // namespace mocapdb::engine
