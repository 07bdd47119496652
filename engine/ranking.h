// File: engine/ranking.h
//
// Ranked-list measures of retrieval (issue 21): how good a query's whole ranking of the other
// motions is, not only its first answer, with their chance levels and percentile bootstrap
// intervals over queries. Pure computation; engine/evaluation.h ranks Experiment 1's
// leave-one-out scores with it, and CrossValidate (below) chooses a configuration on some folds
// of a key and reports it on the others.
//
// Conventions (binary relevance: a candidate is relevant when it has the query's label). A query
// ranks N candidates (Experiment 1: every other motion, N = n - 1), R of them relevant, R >= 1
// (a query whose label has no other motion is excluded, as Experiment 1 excludes it). The
// ranking is by descending score, ties by the lower motion index (so its first entry is
// Experiment 1's 1-NN prediction). hits(k) is the number of relevant candidates among the first
// min(k, N) of the ranking.
// - average precision AP = (1/R) * sum over the ranks r of relevant candidates of hits(r) / r;
//   the mean over queries is mAP.
// - precision@k P@k = hits(k) / k (k = 1, 5, 10; also when N < k).
// - recall at k R@k = hits(k) / R.
// - NDCG@10 = DCG / IDCG, DCG = sum over r = 1..min(10, N) of rel(r) / log2(r + 1), IDCG the
//   same sum for the ideal ranking: r = 1..min(R, 10).
// Chance levels are the exact expected values under a uniformly random ranking of the same N
// candidates with the same R, per query (closed forms, no simulation):
// - E[P@k] = min(k, N) R / (N k); E[R@k] = min(k, N) / N;
// - E[NDCG@10] = (R / N) * sum over r = 1..min(10, N) of 1 / log2(r + 1), divided by IDCG;
// - E[AP] = (1/N) (H_N + (R - 1) / (N - 1) (N - H_N)), H_N the N-th harmonic number (N = 1:
//   1). Derivation: a relevant candidate sits at each rank r with probability 1/N, and then the
//   other R - 1 relevant ones fill (r - 1)(R - 1)/(N - 1) of the r - 1 ranks above it on
//   average, so its precision is (1 + (r - 1)(R - 1)/(N - 1)) / r on average.
// A figure's chance level is the mean of its queries' chance levels.
//
// Intervals: the percentile bootstrap over queries at BootstrapOptions::level. Each of B
// resamples draws as many queries as there are, uniformly with replacement, by a 64-bit Mersenne
// Twister seeded with the seed (draws by rejection, no library distribution, so the same seed gives
// the same interval on every platform), and takes each measure's mean over the drawn queries (every
// measure on the same draws). The interval's ends are the (1 - level)/2 and (1 + level)/2
// quantiles of the B means, interpolated linearly between order statistics (position
// q (B - 1) in the sorted means, as numpy's default). No query: the interval is [0, 0].
//
// Thread-safe: no shared state.
#ifndef MOCAPDB_ENGINE_RANKING_H_
#define MOCAPDB_ENGINE_RANKING_H_

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"

namespace mocapdb::engine {

// The measures, in the order of QueryRanking::values.
enum RankingMeasure : int {
  kAveragePrecision = 0,
  kPrecisionAt1,
  kPrecisionAt5,
  kPrecisionAt10,
  kRecallAt1,
  kRecallAt5,
  kRecallAt10,
  kNdcgAt10,
  kRankingMeasures  // how many
};

// "map", "p_at_1", "p_at_5", "p_at_10", "r_at_1", "r_at_5", "r_at_10", "ndcg_at_10" (the JSON
// keys); REQUIRES 0 <= m < kRankingMeasures.
std::string_view RankingMeasureKey(int m);
// "mAP", "P@1", ..., "NDCG@10" (table headers).
std::string_view RankingMeasureTitle(int m);

// One query's figures (or a mean of them): values indexed by RankingMeasure, all in 0..1.
struct QueryRanking {
  int candidates = 0;  // N
  int relevant = 0;    // R
  std::array<double, kRankingMeasures> values{};
};

// The figures of one ranking given as the relevance of each candidate in rank order (its size
// is N; R = the number of true entries). REQUIRES R >= 1 (MOCAPDB_DCHECK). Cost: O(N).
QueryRanking MeasureRanking(const std::vector<bool>& relevant_in_rank_order);

// The expected figures under a uniformly random ranking of `candidates` with `relevant` of them
// relevant (the closed forms above). REQUIRES 1 <= relevant <= candidates. Cost: O(N).
QueryRanking ChanceRanking(int candidates, int relevant);

// `candidates` (motion indices) sorted by descending scores[index], ties by the lower index; a
// NaN score ranks below every number. Cost: O(N log N).
std::vector<int> RankByScore(const std::vector<double>& scores, std::vector<int> candidates);

struct Interval {
  double lower = 0;
  double upper = 0;
};

struct BootstrapOptions {
  int resamples = 1000;  // B, >= 1
  uint64_t seed = 1;
  double level = 0.95;  // the intervals' coverage (a setting, not a measurement), in (0, 1)
};

// InvalidArgument "bootstrap: ..." for resamples < 1 or a level outside (0, 1).
Status ValidateBootstrap(const BootstrapOptions& options);

// The percentile bootstrap interval of each column's mean (columns[c][q]: column c's value for
// query q; every column as long as the first), all columns on the same draws. REQUIRES valid
// options. Cost: O(B * queries * columns).
std::vector<Interval> BootstrapMeans(const std::vector<std::vector<double>>& columns,
                                     const BootstrapOptions& options);

// Per label: its queries' mean figures and mean chance levels.
struct LabelRanking {
  std::string label;
  int queries = 0;
  double mean_relevant = 0;  // mean R over its queries
  QueryRanking mean;         // values: means over its queries
  QueryRanking chance;       // values: means of its queries' chance levels
};

// The figures over a set of queries: mean, interval and chance level of every measure.
struct RankingSummary {
  int queries = 0;
  std::array<double, kRankingMeasures> mean{};
  std::array<Interval, kRankingMeasures> interval{};
  std::array<double, kRankingMeasures> chance{};
  std::vector<LabelRanking> per_label;  // sorted by label
};

// Summarizes `rankings` (per query) whose labels are `labels` (same order) and chance levels
// `chance` (same order, ChanceRanking of each). REQUIRES equal sizes and valid options.
RankingSummary SummarizeRankings(const std::vector<QueryRanking>& rankings,
                                 const std::vector<QueryRanking>& chance,
                                 const std::vector<std::string>& labels,
                                 const BootstrapOptions& options);

// --- Choosing a configuration on folds (eval --folds KEY) ---------------------------------
//
// The protocol. Every motion has a value of the fold key (e.g. its style). The distinct values,
// sorted, make the folds: each value its own fold (fold_count 0), or dealt in turn into
// fold_count groups (value i, in sorted order, into fold i mod fold_count). For each fold f and
// each configuration c, the training figure is the mAP of c over the queries of the other folds,
// each ranking only the motions of the other folds (so the held-out motions take no part in the
// choice, neither as queries nor as candidates; a training query needs another motion of its
// label in the other folds). The configuration with the largest training mAP (ties: the first
// in the list) is chosen for f, and reported on f's held-out queries: each motion of f whose
// label has another motion anywhere, ranking every other motion (as Experiment 1 does). The
// held-out figures of all folds' queries, pooled (each query once, under its fold's choice),
// are the protocol's result, with bootstrap intervals over those queries.

// One configuration's leave-one-out scores: scores[q][j] is query q's score of motion j (q in
// the order of `queries`, j over all motions; the query's own entry is ignored).
struct ScoreTable {
  std::vector<int> queries;                 // motion indices, ascending
  std::vector<std::vector<double>> scores;  // per query, one score per motion
};

struct FoldChoice {
  std::vector<std::string> values;  // the key values of this fold, sorted
  int chosen = 0;                   // index of the chosen configuration
  // Per configuration: the training mAP and its query count, the held-out mAP (for the record;
  // not used to choose).
  std::vector<double> train_map;
  std::vector<int> train_queries;
  std::vector<double> held_out_map;
  int held_out_queries = 0;
};

struct CrossValidation {
  std::vector<FoldChoice> folds;  // in fold order
  // The held-out queries of every fold (motion indices, ascending) and their figures under
  // their fold's chosen configuration. When every fold chooses the same configuration, these
  // are that configuration's Experiment 1 figures, and so is the summary, intervals included.
  std::vector<int> held_out_queries;
  std::vector<QueryRanking> held_out;
  RankingSummary summary;  // over held_out
};

// The protocol above. `labels` and `fold_values` per motion; `tables` one per configuration,
// all over the same motions. Errors (InvalidArgument "folds: ..."): no configuration, sizes
// that differ, fold_count < 0 or larger than the number of values, fewer than 2 folds, a fold
// whose other folds hold no training query (naming the fold's values), invalid bootstrap
// options. Cost: configurations x folds x queries x N log N.
Result<CrossValidation> CrossValidate(const std::vector<std::string>& labels,
                                      const std::vector<std::string>& fold_values, int fold_count,
                                      const std::vector<const ScoreTable*>& tables,
                                      const BootstrapOptions& options);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_RANKING_H_
