// DTW lower bounds, early abandoning and the k-NN cascade: see dtw_lower_bounds.h.
#include "engine/dtw_lower_bounds.h"

#include <algorithm>
#include <cmath>

#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"
#include "model/status.h"

namespace mocapdb::engine {
namespace {

// Slack on the pruning tests: the bounds and DTW are computed in float with different rounding.
constexpr double kPruneSlack = 1e-4;

double RowDistance(const FeatureSequence& a, int i, const FeatureSequence& b, int j) {
  return (a.features.row(i).cast<double>() - b.features.row(j).cast<double>()).norm();
}

bool Better(const MatchScore& x, int xi, const MatchScore& y, int yi) {
  if (x.score != y.score) return x.score > y.score;
  return xi < yi;
}

}  // namespace

double LbKim(const FeatureSequence& query, const FeatureSequence& candidate) noexcept {
  if (query.empty() || candidate.empty()) return 0.0;
  const int n = query.length(), m = candidate.length();
  double lb = RowDistance(query, 0, candidate, 0);
  if (n > 1 || m > 1) lb += RowDistance(query, n - 1, candidate, m - 1);
  return lb;
}

DtwEnvelope BuildEnvelope(const FeatureSequence& query, int candidate_length, int band) {
  const int n = query.length();
  const int w = EffectiveDtwBand(band, n, candidate_length);
  DtwEnvelope env;
  env.lower.resize(candidate_length, query.dims());
  env.upper.resize(candidate_length, query.dims());
  for (int j = 0; j < candidate_length; ++j) {
    const int lo = w < 0 ? 0 : std::max(0, j - w);
    const int hi = w < 0 ? n - 1 : std::min(n - 1, j + w);
    env.lower.row(j) = query.features.middleRows(lo, hi - lo + 1).colwise().minCoeff();
    env.upper.row(j) = query.features.middleRows(lo, hi - lo + 1).colwise().maxCoeff();
  }
  return env;
}

double LbKeogh(const DtwEnvelope& envelope, const FeatureSequence& candidate) noexcept {
  MOCAPDB_DCHECK(envelope.lower.rows() == candidate.length(), "LbKeogh: envelope length");
  double sum = 0;
  for (int j = 0; j < candidate.length(); ++j) {
    double sq = 0;
    for (int d = 0; d < candidate.dims(); ++d) {
      const double c = candidate.features(j, d);
      const double over = c - envelope.upper(j, d), under = envelope.lower(j, d) - c;
      const double gap = over > 0 ? over : (under > 0 ? under : 0.0);
      sq += gap * gap;
    }
    sum += std::sqrt(sq);
  }
  return sum;
}

DtwQueryBounds::DtwQueryBounds(const FeatureSequence& query, int band)
    : query_(query), band_(band) {
  if (query.empty()) return;
  lower_ = query.features.colwise().minCoeff();
  upper_ = query.features.colwise().maxCoeff();
}

double DtwQueryBounds::LowerBound(const FeatureSequence& candidate) const {
  if (query_.empty() || candidate.empty()) return 0.0;
  const int n = query_.length(), m = candidate.length();
  return std::max(LbKim(query_, candidate), Keogh(candidate)) / (n + m - 1);
}

double DtwQueryBounds::Keogh(const FeatureSequence& candidate) const {
  if (query_.empty() || candidate.empty()) return 0.0;
  const int n = query_.length(), m = candidate.length();
  const int w = EffectiveDtwBand(band_, n, m);
  double keogh = 0;
  if (w < 0 || (w >= n - 1 && w >= m - 1)) {
    // Every window [j - w, j + w] clipped to the query is the whole query: one box for all j.
    // In float, vectorised (the callers' relative slack covers the rounding).
    for (int j = 0; j < m; ++j) {
      const auto c = candidate.features.row(j);
      const float sq = ((c - upper_).cwiseMax(0.0f) + (lower_ - c).cwiseMax(0.0f)).squaredNorm();
      keogh += std::sqrt(static_cast<double>(sq));
    }
  } else {
    keogh = LbKeogh(BuildEnvelope(query_, m, band_), candidate);
  }
  return keogh;
}

MatchScore DtwScoreAbandoning(const FeatureSequence& a, const FeatureSequence& b,
                              const DtwOptions& options, double abandon_above,
                              bool* abandoned) noexcept {
  *abandoned = false;
  if (a.empty() || b.empty() || !std::isfinite(abandon_above)) return DtwScore(a, b, options);
  MOCAPDB_DCHECK(a.dims() == b.dims(), "DtwScoreAbandoning: sequences of different dimensions");
  const int n = a.length(), m = b.length();
  internal::EuclideanRows cost(a.features, b.features);
  internal::DpSpec spec;
  spec.band = EffectiveDtwBand(options.band, n, m);
  spec.want_path = options.want_path;
  spec.abandon_above = abandon_above * (n + m - 1);
  internal::DpResult dp = internal::RunDp(n, m, spec, cost);
  MatchScore result;
  if (dp.abandoned) {
    *abandoned = true;
    result.raw_score = std::numeric_limits<double>::infinity();
    result.score = -std::numeric_limits<double>::infinity();
    return result;
  }
  result.raw_score = dp.value;
  result.path_cells = dp.cells;
  result.score = -(dp.value / dp.cells);
  const SequenceView va(a), vb(b);
  for (const auto& [i, j] : dp.path) result.path.emplace_back(va.Frame(i), vb.Frame(j));
  return result;
}

std::vector<std::pair<int, MatchScore>> DtwKnn(
    const FeatureSequence& query, const std::vector<const FeatureSequence*>& candidates, int k,
    const DtwOptions& options, KnnStats* stats) {
  KnnStats local;
  KnnStats& st = stats != nullptr ? *stats : local;
  st = KnnStats{};
  std::vector<std::pair<int, MatchScore>> top;  // best first
  if (k <= 0) return top;
  const DtwQueryBounds bounds(query, options.band);  // LB_Keogh: the box without a band
  for (int index = 0; index < static_cast<int>(candidates.size()); ++index) {
    const FeatureSequence* c = candidates[index];
    if (c == nullptr) continue;
    ++st.candidates;
    MatchScore score;
    const bool full_heap = static_cast<int>(top.size()) == k;
    if (full_heap && !query.empty() && !c->empty()) {
      const double tau = -top.back().second.score;  // k-th best mean distance
      const double cells = query.length() + c->length() - 1;
      const double limit = tau * (1 + kPruneSlack) + 1e-12;
      if (LbKim(query, *c) / cells > limit) {
        ++st.pruned_by_kim;
        continue;
      }
      if (bounds.Keogh(*c) / cells > limit) {
        ++st.pruned_by_keogh;
        continue;
      }
      bool abandoned = false;
      score = DtwScoreAbandoning(query, *c, options, limit, &abandoned);
      if (abandoned) {
        ++st.abandoned;
        continue;
      }
    } else {
      score = DtwScore(query, *c, options);
    }
    ++st.full;
    if (full_heap && !Better(score, index, top.back().second, top.back().first)) continue;
    auto pos = std::find_if(top.begin(), top.end(), [&](const auto& entry) {
      return Better(score, index, entry.second, entry.first);
    });
    top.insert(pos, {index, std::move(score)});
    if (static_cast<int>(top.size()) > k) top.pop_back();
  }
  return top;
}

}  // namespace mocapdb::engine
