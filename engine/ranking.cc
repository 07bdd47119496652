// Ranked-list measures, their chance levels, bootstrap intervals and the fold protocol: see
// ranking.h for every definition.
#include "engine/ranking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <utility>

namespace mocapdb::engine {
namespace {

constexpr char kFoldsPlace[] = "folds";
constexpr int kCutoffs[3] = {1, 5, 10};
constexpr int kNdcgCutoff = 10;

// A uniform draw from [0, n) by rejection (as engine/evaluation.cc's). REQUIRES n > 0.
uint64_t Below(std::mt19937_64* gen, uint64_t n) {
  const uint64_t limit = std::mt19937_64::max() - std::mt19937_64::max() % n;
  uint64_t v = (*gen)();
  while (v >= limit) v = (*gen)();
  return v % n;
}

// The ideal DCG@10 of R relevant candidates.
double IdealDcg(int relevant) {
  double idcg = 0;
  for (int r = 1; r <= std::min(relevant, kNdcgCutoff); ++r) idcg += 1.0 / std::log2(r + 1.0);
  return idcg;
}

// The quantile q of sorted values, interpolated linearly at position q (n - 1).
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const size_t below = static_cast<size_t>(std::floor(pos));
  const size_t above = std::min(below + 1, sorted.size() - 1);
  const double t = pos - static_cast<double>(below);
  return sorted[below] + t * (sorted[above] - sorted[below]);
}

double MeanAp(const std::vector<QueryRanking>& rankings) {
  if (rankings.empty()) return 0;
  double sum = 0;
  for (const QueryRanking& r : rankings) sum += r.values[kAveragePrecision];
  return sum / static_cast<double>(rankings.size());
}

// The rankings of `queries` (motion indices, each with a row in `table`) over `candidates`
// (ascending motion indices), skipping queries without a relevant candidate.
std::vector<QueryRanking> RankSubset(const ScoreTable& table, const std::vector<int>& queries,
                                     const std::vector<int>& candidates,
                                     const std::vector<std::string>& labels) {
  std::map<int, size_t> row_of;
  for (size_t q = 0; q < table.queries.size(); ++q) row_of[table.queries[q]] = q;
  std::vector<QueryRanking> out;
  for (int i : queries) {
    std::vector<int> others;
    for (int j : candidates) {
      if (j != i) others.push_back(j);
    }
    const auto row = row_of.find(i);
    if (row == row_of.end()) continue;
    const std::vector<int> ranked = RankByScore(table.scores[row->second], others);
    std::vector<bool> relevance;
    bool any = false;
    for (int j : ranked) {
      relevance.push_back(labels[j] == labels[i]);
      any = any || relevance.back();
    }
    if (any) out.push_back(MeasureRanking(relevance));
  }
  return out;
}

}  // namespace

std::string_view RankingMeasureKey(int m) {
  static constexpr std::string_view kKeys[kRankingMeasures] = {
      "map", "p_at_1", "p_at_5", "p_at_10", "r_at_1", "r_at_5", "r_at_10", "ndcg_at_10"};
  return kKeys[m];
}

std::string_view RankingMeasureTitle(int m) {
  static constexpr std::string_view kTitles[kRankingMeasures] = {"mAP", "P@1", "P@5",  "P@10",
                                                                 "R@1", "R@5", "R@10", "NDCG@10"};
  return kTitles[m];
}

QueryRanking MeasureRanking(const std::vector<bool>& relevant_in_rank_order) {
  QueryRanking out;
  out.candidates = static_cast<int>(relevant_in_rank_order.size());
  for (bool r : relevant_in_rank_order) out.relevant += r;
  MOCAPDB_DCHECK(out.relevant >= 1, "MeasureRanking: no relevant candidate");
  int hits = 0;
  double precision_sum = 0, dcg = 0;
  std::array<int, 3> hits_at{};
  for (int rank = 1; rank <= out.candidates; ++rank) {
    if (relevant_in_rank_order[rank - 1]) {
      ++hits;
      precision_sum += static_cast<double>(hits) / rank;
      if (rank <= kNdcgCutoff) dcg += 1.0 / std::log2(rank + 1.0);
    }
    for (int c = 0; c < 3; ++c) {
      if (rank <= kCutoffs[c]) hits_at[c] = hits;
    }
  }
  const double r = out.relevant;
  out.values[kAveragePrecision] = precision_sum / r;
  for (int c = 0; c < 3; ++c) {
    out.values[kPrecisionAt1 + c] = static_cast<double>(hits_at[c]) / kCutoffs[c];
    out.values[kRecallAt1 + c] = static_cast<double>(hits_at[c]) / r;
  }
  out.values[kNdcgAt10] = dcg / IdealDcg(out.relevant);
  return out;
}

QueryRanking ChanceRanking(int candidates, int relevant) {
  MOCAPDB_DCHECK(relevant >= 1 && relevant <= candidates, "ChanceRanking: bad counts");
  QueryRanking out;
  out.candidates = candidates;
  out.relevant = relevant;
  const double n = candidates, r = relevant;
  double harmonic = 0;
  for (int i = 1; i <= candidates; ++i) harmonic += 1.0 / i;
  out.values[kAveragePrecision] =
      candidates == 1 ? 1.0 : (harmonic + (r - 1) / (n - 1) * (n - harmonic)) / n;
  for (int c = 0; c < 3; ++c) {
    const double seen = std::min(kCutoffs[c], candidates);
    out.values[kPrecisionAt1 + c] = seen * r / (n * kCutoffs[c]);
    out.values[kRecallAt1 + c] = seen / n;
  }
  double discount = 0;
  for (int rank = 1; rank <= std::min(kNdcgCutoff, candidates); ++rank) {
    discount += 1.0 / std::log2(rank + 1.0);
  }
  out.values[kNdcgAt10] = r / n * discount / IdealDcg(relevant);
  return out;
}

std::vector<int> RankByScore(const std::vector<double>& scores, std::vector<int> candidates) {
  const auto key = [&](int i) {
    const double s = scores[i];
    return std::isnan(s) ? -std::numeric_limits<double>::infinity() : s;
  };
  std::sort(candidates.begin(), candidates.end(), [&](int a, int b) {
    const double ka = key(a), kb = key(b);
    if (ka != kb) return ka > kb;
    const bool na = std::isnan(scores[a]), nb = std::isnan(scores[b]);
    if (na != nb) return nb;  // a number before a NaN of the same (infinite) key
    return a < b;
  });
  return candidates;
}

Status ValidateBootstrap(const BootstrapOptions& options) {
  if (options.resamples < 1) {
    return Status::InvalidArgument(
        "bootstrap", "resamples must be >= 1, got " + std::to_string(options.resamples));
  }
  if (!(options.level > 0 && options.level < 1)) {
    return Status::InvalidArgument("bootstrap",
                                   "level must be in (0, 1), got " + std::to_string(options.level));
  }
  return Status::Ok();
}

std::vector<Interval> BootstrapMeans(const std::vector<std::vector<double>>& columns,
                                     const BootstrapOptions& options) {
  std::vector<Interval> out(columns.size());
  if (columns.empty() || columns[0].empty()) return out;
  const size_t n = columns[0].size();
  std::vector<std::vector<double>> means(columns.size());
  std::mt19937_64 gen(options.seed);
  std::vector<double> sums(columns.size());
  for (int b = 0; b < options.resamples; ++b) {
    std::fill(sums.begin(), sums.end(), 0.0);
    for (size_t i = 0; i < n; ++i) {
      const size_t q = static_cast<size_t>(Below(&gen, n));
      for (size_t c = 0; c < columns.size(); ++c) sums[c] += columns[c][q];
    }
    for (size_t c = 0; c < columns.size(); ++c) {
      means[c].push_back(sums[c] / static_cast<double>(n));
    }
  }
  for (size_t c = 0; c < columns.size(); ++c) {
    std::sort(means[c].begin(), means[c].end());
    out[c] = {Quantile(means[c], (1 - options.level) / 2),
              Quantile(means[c], (1 + options.level) / 2)};
  }
  return out;
}

RankingSummary SummarizeRankings(const std::vector<QueryRanking>& rankings,
                                 const std::vector<QueryRanking>& chance,
                                 const std::vector<std::string>& labels,
                                 const BootstrapOptions& options) {
  MOCAPDB_DCHECK(rankings.size() == chance.size() && rankings.size() == labels.size(),
                 "SummarizeRankings: sizes differ");
  RankingSummary out;
  out.queries = static_cast<int>(rankings.size());
  if (rankings.empty()) return out;
  std::vector<std::vector<double>> columns(kRankingMeasures);
  std::map<std::string, LabelRanking> per_label;
  for (size_t q = 0; q < rankings.size(); ++q) {
    LabelRanking& l = per_label[labels[q]];
    l.label = labels[q];
    ++l.queries;
    l.mean_relevant += rankings[q].relevant;
    for (int m = 0; m < kRankingMeasures; ++m) {
      columns[m].push_back(rankings[q].values[m]);
      out.mean[m] += rankings[q].values[m];
      out.chance[m] += chance[q].values[m];
      l.mean.values[m] += rankings[q].values[m];
      l.chance.values[m] += chance[q].values[m];
    }
  }
  const double n = static_cast<double>(rankings.size());
  for (int m = 0; m < kRankingMeasures; ++m) {
    out.mean[m] /= n;
    out.chance[m] /= n;
  }
  const std::vector<Interval> intervals = BootstrapMeans(columns, options);
  for (int m = 0; m < kRankingMeasures; ++m) out.interval[m] = intervals[m];
  for (auto& [label, l] : per_label) {
    l.mean_relevant /= l.queries;
    for (int m = 0; m < kRankingMeasures; ++m) {
      l.mean.values[m] /= l.queries;
      l.chance.values[m] /= l.queries;
    }
    out.per_label.push_back(std::move(l));
  }
  return out;
}

Result<CrossValidation> CrossValidate(const std::vector<std::string>& labels,
                                      const std::vector<std::string>& fold_values, int fold_count,
                                      const std::vector<const ScoreTable*>& tables,
                                      const BootstrapOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateBootstrap(options));
  if (tables.empty()) return Status::InvalidArgument(kFoldsPlace, "no configuration");
  if (labels.size() != fold_values.size()) {
    return Status::InvalidArgument(kFoldsPlace, std::to_string(labels.size()) + " labels but " +
                                                    std::to_string(fold_values.size()) +
                                                    " fold values");
  }
  const int n = static_cast<int>(labels.size());
  for (const ScoreTable* t : tables) {
    for (const std::vector<double>& row : t->scores) {
      if (static_cast<int>(row.size()) != n) {
        return Status::InvalidArgument(
            kFoldsPlace, "a score row has " + std::to_string(row.size()) + " entries for " +
                             std::to_string(n) + " motions");
      }
    }
  }
  const std::set<std::string> distinct(fold_values.begin(), fold_values.end());
  const std::vector<std::string> values(distinct.begin(), distinct.end());
  if (fold_count < 0 || fold_count > static_cast<int>(values.size())) {
    return Status::InvalidArgument(kFoldsPlace, "fold count " + std::to_string(fold_count) +
                                                    " for " + std::to_string(values.size()) +
                                                    " values (expected 0 = one fold per value, "
                                                    "or 2 to the number of values)");
  }
  const int folds = fold_count == 0 ? static_cast<int>(values.size()) : fold_count;
  if (folds < 2) {
    return Status::InvalidArgument(kFoldsPlace, "need at least 2 folds, the key has " +
                                                    std::to_string(values.size()) + " value(s)");
  }
  std::map<std::string, int> fold_of_value;
  for (size_t v = 0; v < values.size(); ++v) {
    fold_of_value[values[v]] = static_cast<int>(v) % folds;
  }
  std::map<std::string, int> members;
  for (const std::string& l : labels) ++members[l];

  CrossValidation out;
  std::vector<std::pair<int, QueryRanking>> pooled;  // held-out motion and its figures
  for (int f = 0; f < folds; ++f) {
    FoldChoice choice;
    for (const std::string& v : values) {
      if (fold_of_value[v] == f) choice.values.push_back(v);
    }
    std::vector<int> train, test, everyone;
    for (int i = 0; i < n; ++i) {
      everyone.push_back(i);
      if (fold_of_value[fold_values[i]] == f) {
        if (members[labels[i]] >= 2) test.push_back(i);
      } else {
        train.push_back(i);
      }
    }
    std::string named;
    for (const std::string& v : choice.values) named += (named.empty() ? "" : ", ") + v;
    double best = -1;
    std::vector<std::vector<QueryRanking>> held(tables.size());
    for (size_t c = 0; c < tables.size(); ++c) {
      const std::vector<QueryRanking> trained = RankSubset(*tables[c], train, train, labels);
      if (trained.empty()) {
        return Status::InvalidArgument(kFoldsPlace, "fold " + std::to_string(f) + " (" + named +
                                                        "): the other folds hold no query with "
                                                        "another motion of its label");
      }
      held[c] = RankSubset(*tables[c], test, everyone, labels);
      if (held[c].size() != test.size()) {
        return Status::InvalidArgument(kFoldsPlace, "configuration " + std::to_string(c) +
                                                        " has no score row for a query of fold " +
                                                        std::to_string(f));
      }
      choice.train_map.push_back(MeanAp(trained));
      choice.train_queries.push_back(static_cast<int>(trained.size()));
      choice.held_out_map.push_back(MeanAp(held[c]));
      if (choice.train_map.back() > best) {  // strict: ties keep the first configuration
        best = choice.train_map.back();
        choice.chosen = static_cast<int>(c);
      }
    }
    choice.held_out_queries = static_cast<int>(held[choice.chosen].size());
    for (size_t k = 0; k < test.size(); ++k) {
      pooled.push_back({test[k], held[choice.chosen][k]});
    }
    out.folds.push_back(std::move(choice));
  }
  // In motion order, so that the same choice in every fold gives that configuration's figures
  // of Experiment 1, intervals included (the bootstrap draws by position).
  std::sort(pooled.begin(), pooled.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> held_out_labels;
  std::vector<QueryRanking> held_out_chance;
  for (const auto& [i, r] : pooled) {
    out.held_out_queries.push_back(i);
    out.held_out.push_back(r);
    held_out_labels.push_back(labels[i]);
    held_out_chance.push_back(ChanceRanking(r.candidates, r.relevant));
  }
  out.summary = SummarizeRankings(out.held_out, held_out_chance, held_out_labels, options);
  return out;
}

}  // namespace mocapdb::engine
