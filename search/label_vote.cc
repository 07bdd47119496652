// Labels suggested by a weighted vote of the nearest labelled motions: see label_vote.h.
#include "search/label_vote.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "search/query.h"

namespace mocapdb::search {
namespace {

// `text` as an SQL string literal ('it''s').
std::string SqlLiteral(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    out.push_back(c);
    if (c == '\'') out.push_back('\'');
  }
  return out + "'";
}

}  // namespace

Vote VoteOf(std::vector<VoteNeighbour> neighbours) {
  Vote vote;
  if (neighbours.empty()) return vote;
  std::sort(neighbours.begin(), neighbours.end(),
            [](const VoteNeighbour& a, const VoteNeighbour& b) {
              const bool fa = std::isfinite(a.score), fb = std::isfinite(b.score);
              if (fa != fb) return fa;
              if (fa && a.score != b.score) return a.score > b.score;
              return a.motion_id < b.motion_id;
            });
  const bool any_finite = std::isfinite(neighbours.front().score);
  double lowest = neighbours.front().score;
  for (const VoteNeighbour& n : neighbours) {
    if (std::isfinite(n.score)) lowest = n.score;
  }
  const double best = neighbours.front().score;
  const double spread = any_finite ? best - lowest : 0;
  std::map<std::string, double> totals;
  double sum = 0;
  for (VoteNeighbour& n : neighbours) {
    if (!any_finite) {
      n.weight = 1;
    } else if (!std::isfinite(n.score)) {
      n.weight = 0;
    } else {
      n.weight = spread > 0 ? std::exp(-(best - n.score) / spread) : 1.0;
    }
    totals[n.value] += n.weight;
    sum += n.weight;
  }
  // The winner: the most weight; a tie goes to the value of the best-scored neighbour among
  // the tied values (neighbours are in score order).
  double top = -1;
  for (const auto& [value, total] : totals) top = std::max(top, total);
  for (const VoteNeighbour& n : neighbours) {
    if (totals[n.value] == top) {
      vote.value = n.value;
      break;
    }
  }
  vote.confidence = sum > 0 ? top / sum : 0;
  vote.neighbours = std::move(neighbours);
  return vote;
}

std::string SuggestMethod(const SuggestOptions& options, int64_t configuration_id) {
  return "knn " + std::string(engine::MeasureName(options.measure)) +
         " k=" + std::to_string(options.k) + " configuration " + std::to_string(configuration_id);
}

Result<std::vector<Suggestion>> SuggestLabels(SearchSession& session,
                                              const SuggestOptions& options) {
  if (options.key.empty()) return Status::InvalidArgument("suggest", "empty --label");
  if (options.k < 1) return Status::InvalidArgument("suggest", "-k must be >= 1");
  Archive& archive = session.archive();
  MOCAPDB_ASSIGN_OR_RETURN(const auto values, archive.LabelValues());
  if (values.count(options.key) == 0) {
    return Status::InvalidArgument(
        "suggest", "no motion has a given label \"" + options.key + "\" to vote with");
  }
  const bool blank = options.where.find_first_not_of(" \t\r\n") == std::string::npos;
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, archive.List(options.where));
  QueryOptions query;
  query.measure = options.measure;
  query.k = options.k;
  query.candidates = options.candidates;
  query.exact = options.exact;
  query.threads = options.threads;
  query.where = "id IN (SELECT motion_id FROM labels WHERE key = " + SqlLiteral(options.key) + ")";
  std::vector<Suggestion> out;
  for (const MotionInfo& info : infos) {
    const auto given = info.labels.find(options.key);
    if (blank && given != info.labels.end()) continue;
    Suggestion suggestion;
    suggestion.motion_id = info.id;
    suggestion.name = info.name;
    if (given != info.labels.end()) suggestion.given = given->second;
    MOCAPDB_ASSIGN_OR_RETURN(SearchResult result, session.QueryStored(info.id, -1, -1, query));
    std::vector<VoteNeighbour> neighbours;
    for (const SearchHit& hit : result.hits) {
      const auto value = hit.labels.find(options.key);
      if (value == hit.labels.end()) continue;  // cannot happen with the filter; kept safe
      neighbours.push_back({hit.motion_id, hit.name, value->second, hit.score.score, 0});
    }
    suggestion.vote = VoteOf(std::move(neighbours));
    out.push_back(std::move(suggestion));
  }
  return out;
}

Proportion WilsonInterval(int64_t hits, int64_t trials) {
  Proportion p;
  if (trials <= 0) return p;
  constexpr double z = 1.959963984540054;  // the 97.5 % normal quantile
  const double n = static_cast<double>(trials);
  const double phat = static_cast<double>(hits) / n;
  const double denom = 1 + z * z / n;
  const double centre = (phat + z * z / (2 * n)) / denom;
  const double half = z * std::sqrt(phat * (1 - phat) / n + z * z / (4 * n * n)) / denom;
  p.value = phat;
  p.lower = std::max(0.0, centre - half);
  p.upper = std::min(1.0, centre + half);
  return p;
}

namespace {

CalibrationRow RowAt(const std::vector<CalibrationPoint>& points, double threshold) {
  CalibrationRow row;
  row.threshold = threshold;
  for (const CalibrationPoint& p : points) {
    if (p.confidence < threshold) continue;
    ++row.applied;
    if (p.correct) ++row.correct;
  }
  row.precision = WilsonInterval(row.correct, row.applied);
  row.coverage = WilsonInterval(row.applied, static_cast<int64_t>(points.size()));
  return row;
}

}  // namespace

std::vector<CalibrationRow> Calibrate(const std::vector<CalibrationPoint>& points,
                                      const std::vector<double>& thresholds) {
  std::vector<CalibrationRow> rows;
  rows.reserve(thresholds.size());
  for (double t : thresholds) rows.push_back(RowAt(points, t));
  return rows;
}

double ChooseThreshold(const std::vector<CalibrationPoint>& points,
                       const std::vector<double>& thresholds, double target_precision,
                       ThresholdRule rule) {
  if (thresholds.empty()) return 1;
  for (double t : thresholds) {
    const CalibrationRow row = RowAt(points, t);
    const double precision =
        rule == ThresholdRule::kLowerBound ? row.precision.lower : row.precision.value;
    if (row.applied > 0 && precision >= target_precision) return t;
  }
  return thresholds.back();
}

HeldOutCalibration CalibrateOnFolds(const std::vector<CalibrationPoint>& points,
                                    const std::vector<double>& thresholds, double target_precision,
                                    ThresholdRule rule) {
  HeldOutCalibration out;
  std::set<std::string> folds;
  for (const CalibrationPoint& p : points) folds.insert(p.fold);
  out.folds.assign(folds.begin(), folds.end());
  int64_t applied = 0, correct = 0;
  for (const std::string& fold : out.folds) {
    std::vector<CalibrationPoint> train, test;
    for (const CalibrationPoint& p : points) (p.fold == fold ? test : train).push_back(p);
    const double t = ChooseThreshold(train, thresholds, target_precision, rule);
    out.chosen.push_back(t);
    const CalibrationRow row = RowAt(test, t);
    applied += row.applied;
    correct += row.correct;
  }
  std::vector<double> sorted = out.chosen;
  std::sort(sorted.begin(), sorted.end());
  out.held_out.threshold = sorted.empty() ? 0 : sorted[sorted.size() / 2];
  out.held_out.applied = applied;
  out.held_out.correct = correct;
  out.held_out.precision = WilsonInterval(correct, applied);
  out.held_out.coverage = WilsonInterval(applied, static_cast<int64_t>(points.size()));
  return out;
}

}  // namespace mocapdb::search
