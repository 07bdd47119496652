// File: search/label_vote.h
//
// Labels suggested for unlabelled motions (issue 21): a motion's k nearest motions that have a
// given label of the key vote for its value, weighted by score, and the winner's share of the
// weight is the suggestion's confidence. The pure parts (VoteOf, Calibrate, WilsonInterval) take
// plain values; SuggestLabels runs the queries on a SearchSession. `mocapdb suggest`
// (cli/suggest_command.cc), and through this header Python and the web server, use it.
//
// Weights. The measures' scores live on different scales (A-LTK and AMSS: a mean similarity per
// path cell; DTW: minus a mean distance; engine/score.h), so a weight uses only score
// differences within the neighbour list, relative to its spread: with s_1 >= ... >= s_n the
// neighbours' scores, w_i = exp(-(s_1 - s_i) / (s_1 - s_n)): the best neighbour weighs 1, the
// n-th e^-1 = 0.37, and the weights are the same under any shift or positive scaling of the
// scores, hence comparable across measures. Equal scores (or one neighbour) weigh 1 each.
// Confidence = (sum of the weights voting for the winner) / (sum of all weights), in (0, 1];
// ties between values go to the value with the best-scored neighbour. Suggested labels never
// vote (only given labels: `labels` in the --where of the neighbour query), so suggestions
// cannot reinforce themselves.
//
// Thread safety: the pure functions are; SuggestLabels uses the session (one thread).
#ifndef MOCAPDB_SEARCH_LABEL_VOTE_H_
#define MOCAPDB_SEARCH_LABEL_VOTE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "engine/score.h"
#include "model/status.h"
#include "search/search_session.h"

namespace mocapdb::search {

// One neighbour of a vote: a motion with a given value of the key.
struct VoteNeighbour {
  int64_t motion_id = 0;
  std::string name;
  std::string value;  // its given label of the key
  double score = 0;   // the measure's ranking score (engine/score.h)
  double weight = 0;  // set by VoteOf
};

struct Vote {
  std::string value;      // the winner; empty when there were no neighbours
  double confidence = 0;  // the winner's share of the weight, in (0, 1]; 0 without neighbours
  std::vector<VoteNeighbour> neighbours;  // best score first, weights set
};

// The vote of `neighbours` (any order; ties in score by id), with the weights of the file
// comment. No neighbours: an empty vote. Non-finite scores (DTW of a degenerate pair: -inf)
// weigh 0 unless every score is non-finite (then 1 each). Pure. Cost: O(n log n).
Vote VoteOf(std::vector<VoteNeighbour> neighbours);

struct SuggestOptions {
  std::string key;    // the label key, non-empty
  std::string where;  // which motions get a suggestion; blank = those without a given `key`
  int k = 10;         // neighbours that vote, >= 1
  engine::Measure measure = engine::Measure::kAltk;
  int candidates = 0;  // QueryOptions::candidates (0 = the session's default)
  bool exact = false;  // QueryOptions::exact
  int threads = 0;     // 0 = all cores
};

struct Suggestion {
  int64_t motion_id = 0;
  std::string name;
  std::string given;  // the motion's given value of the key ("" when it has none)
  Vote vote;          // vote.value empty: no motion with a given `key` to vote
};

// For each motion passing `where` (or, for a blank where, each lacking a given label `key`), by
// id: the vote of its k nearest motions (the motion itself excluded) among those with a given
// label `key`. A target that has a given value (possible with --where) is voted on as if it
// had none: that is the leave-one-out calibration. Errors: InvalidArgument "suggest: empty
// --label" / "suggest: -k must be >= 1" / "suggest: no motion has a given label \"x\" to vote
// with"; the filter's and the query's errors (NotSupported for a stale archive: run reindex).
// Cost: one query per target.
Result<std::vector<Suggestion>> SuggestLabels(SearchSession& session,
                                              const SuggestOptions& options);

// The method text stored with an applied suggestion: "knn altk k=10 configuration 2".
std::string SuggestMethod(const SuggestOptions& options, int64_t configuration_id);

// A proportion's 95 % Wilson score interval (z = 1.96) for `hits` of `trials`; {0, 1} for no
// trials. Pure.
struct Proportion {
  double value = 0;  // hits / trials (0 for no trials)
  double lower = 0;
  double upper = 1;
};
Proportion WilsonInterval(int64_t hits, int64_t trials);

// One calibration point: a suggestion for a motion whose given value is known.
struct CalibrationPoint {
  double confidence = 0;
  bool correct = false;
  std::string fold;  // the value of the fold key (e.g. style), for ChooseThreshold
};

struct CalibrationRow {
  double threshold = 0;  // suggestions with confidence >= threshold are applied
  int64_t applied = 0;
  int64_t correct = 0;
  Proportion precision;  // correct / applied
  Proportion coverage;   // applied / all points
};

// The precision and coverage at each of `thresholds` (ascending, in [0, 1]) over `points`.
// Pure. Cost: O(points x thresholds).
std::vector<CalibrationRow> Calibrate(const std::vector<CalibrationPoint>& points,
                                      const std::vector<double>& thresholds);

// How a threshold is chosen from calibration points.
enum class ThresholdRule {
  // The precision's 95 % Wilson lower bound reaches the target: the target is met with
  // confidence, not just on average (the default of `suggest --calibrate --folds`).
  kLowerBound,
  // The observed precision reaches the target (new clips then fall short about half the time).
  kPoint,
};

// The lowest of `thresholds` (ascending) at which some point is applied and the precision over
// `points` reaches `target_precision` by `rule` (the lowest such threshold covers most); the
// highest threshold when none does. Pure.
double ChooseThreshold(const std::vector<CalibrationPoint>& points,
                       const std::vector<double>& thresholds, double target_precision,
                       ThresholdRule rule = ThresholdRule::kLowerBound);

// The honest choice of the threshold: for each fold (distinct `fold` value), the threshold
// is chosen on the other folds' points (ChooseThreshold) and applied to the fold's own points;
// the held-out row pools every fold's applied and correct counts. `chosen` holds each fold's
// threshold, in fold order (sorted). Pure.
struct HeldOutCalibration {
  std::vector<std::string> folds;
  std::vector<double> chosen;
  CalibrationRow held_out;  // threshold = the median of `chosen`
};
HeldOutCalibration CalibrateOnFolds(const std::vector<CalibrationPoint>& points,
                                    const std::vector<double>& thresholds, double target_precision,
                                    ThresholdRule rule = ThresholdRule::kLowerBound);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_LABEL_VOTE_H_
