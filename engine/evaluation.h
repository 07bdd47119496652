// File: engine/evaluation.h
//
// The paper's two experiments (Fang et al. 2015, section 4; DESIGN.md "Evaluation") over a set of
// prepared, labelled motions, for any measure. Pure computation: the caller loads and prepares
// the motions (cli/eval_command.cc does it from an archive).
//
// - Experiment 1, LeaveOneOut: every motion whose label has at least two members is a query; its
//   most similar OTHER motion (largest MatchScore::score; ties broken by the lower index) is its
//   prediction, right when the labels are equal.
// - Experiment 2, composites: BuildComposites concatenates three motions of three different
//   labels, `count` times, drawn by a seeded generator; CompositeExperiment queries every motion
//   that is in no composite and whose label appears in some composite (so no query sits inside a
//   composite) against every composite with PartialMatch; a query is right when its best
//   composite (ties: the lower composite index) holds a motion of its label (the paper's
//   criterion), and strictly right when, moreover, its best segment lies mostly inside that
//   motion: more than half of the segment's frames fall in the part of the query's label; and
//   the overlap of the best segment with that part (the true clip's span) in frames, and as a
//   fraction of that part's frames (0 when the best composite holds no motion of the label). Each
//   criterion comes with its chance level, the expected accuracy of a scorer that answers at
//   random (ExperimentResult::chance_accuracy, strict_chance_accuracy), so a figure can be read
//   against what guessing gives with the same composites.
//
// Experiment 1 also ranks, for every query, all other motions by descending score (ties: the
// lower index, so the first is the 1-NN prediction) and reports the ranked-list measures of
// engine/ranking.h (mAP, P@k and R@k for k = 1, 5, 10, NDCG@10; relevant = same label) with
// their chance levels, bootstrap intervals over the queries and per-label figures.
//
// Composites concatenate PREPARED rows: the normalised pose rows of the three parts one after
// the other, and their A-LTK feature rows with frames shifted by the parts before them. So every
// part is prepared exactly as it is stored in an archive (keypoints chosen within the part, not
// moved by a neighbour), and a query planted in a composite finds its own rows there unchanged.
// The price: the frames at a junction see no neighbour from the other part (a velocity column
// of the first frame of a part is that part's own), which is what the archive's motions see too.
//
// Both experiments score all pairs on oneTBB (ExperimentOptions::threads); every pair writes its
// own slot and the decisions are made afterwards in index order, so results do not depend on the
// thread count (only the timings do). Thread-safe: no shared state.
#ifndef MOCAPDB_ENGINE_EVALUATION_H_
#define MOCAPDB_ENGINE_EVALUATION_H_

#include <cstdint>
#include <string>
#include <vector>

#include "engine/partial.h"
#include "engine/prepare.h"
#include "engine/ranking.h"
#include "engine/score.h"
#include "engine/scorer.h"
#include "model/status.h"

namespace mocapdb::engine {

// One motion of an experiment: its prepared sequences and its label value (e.g. "walk").
struct LabelledMotion {
  Prepared prepared;
  std::string label;
};

struct ExperimentOptions {
  ScoreOptions score;  // per-measure scorer options (paths are never asked for)
  // Experiment 2 only: how a query is matched against a composite. Default: the paper's sliding
  // window with s = 20 frames; kSubsequence is the faster open-ended alignment.
  PartialOptions partial{PartialMode::kSlidingWindow, 20};
  // 0 = all cores, 1 = the calling thread only, n = at most n threads. Results do not depend on
  // it; only the timings do.
  int threads = 0;
  // How many of the most frequent confusions to report (0 = none).
  int max_confusions = 5;
  // The bootstrap of the intervals (engine/ranking.h): Experiment 1's ranked-list measures,
  // Experiment 2's accuracies and overlaps.
  BootstrapOptions bootstrap;
  // Experiment 1: keep every query's scores of all motions (ExperimentResult::scores), for
  // CrossValidate. Off by default: n x n doubles.
  bool keep_scores = false;
};

// "truth -> predicted" with how many queries made that mistake.
struct Confusion {
  std::string truth;
  std::string predicted;
  int count = 0;

  bool operator==(const Confusion&) const = default;
};

struct LabelAccuracy {
  std::string label;
  int queries = 0;
  int correct = 0;
  double accuracy = 0;  // correct / queries
};

struct ExperimentResult {
  Measure measure = Measure::kAltk;
  int queries = 0;
  int correct = 0;
  double accuracy = 0;     // correct / queries, 0 when there is no query
  int64_t pairs = 0;       // scored pairs (query x candidate, or query x composite)
  double us_per_pair = 0;  // mean time of one pair's scoring, microseconds (per thread)
  // Most frequent mistakes, most frequent first (ties: truth, then predicted, by text); at most
  // ExperimentOptions::max_confusions.
  std::vector<Confusion> confusions;
  std::vector<LabelAccuracy> per_label;  // every queried label, sorted by label
  // Per query, in order: the queried motion's index and the predicted motion's index
  // (LeaveOneOut) or composite index (CompositeExperiment).
  std::vector<int> query_indices;
  std::vector<int> predictions;
  // Per query, in the same order: the motion whose label was predicted (LeaveOneOut: the
  // prediction; CompositeExperiment: the part of the best composite holding the middle of the
  // best segment) and whether the query was answered right (CompositeExperiment: some part of
  // the best composite has the query's label, which may be another part than that motion).
  std::vector<int> predicted_motions;
  std::vector<bool> right;

  // Experiment 1 only (LeaveOneOut; empty for composites): per query, in the same order, the
  // ranked-list figures of its ranking of all other motions and their chance levels
  // (engine/ranking.h), and their summary over the queries. P@1 equals `accuracy`.
  std::vector<QueryRanking> rankings;
  std::vector<QueryRanking> ranking_chance;
  RankingSummary ranking;
  // With ExperimentOptions::keep_scores: queries = query_indices, scores[q][j] query q's score
  // of motion j (its own entry NaN).
  ScoreTable scores;

  // Experiment 2 only (CompositeExperiment; zero and empty for LeaveOneOut).
  // The strict criterion: right, and the best segment (its frames start_frame..end_frame in the
  // best composite; the whole composite for a query longer than it) has more than half of its
  // frames inside the part of the query's label. Per query in the same order as `right`.
  std::vector<bool> strict_right;
  int strict_correct = 0;
  double strict_accuracy = 0;  // strict_correct / queries, 0 when there is no query
  // Chance levels, means over the queries: chance_accuracy is the expected accuracy of a scorer
  // that picks one of the composites uniformly at random (per query: the share of composites
  // holding a motion of its label); strict_chance_accuracy that of a scorer that also picks, in
  // that composite, a segment of the query's frame length at a uniformly random start frame
  // (0 .. composite frames - query frames; the whole composite for a longer query), counted
  // when the strict criterion holds for it.
  double chance_accuracy = 0;
  double strict_chance_accuracy = 0;
  // The overlap of the best segment with the true clip's span: per query (same order), the
  // frames of the segment start_frame..end_frame inside the part of the best composite that has
  // the query's label, and those frames as a fraction of that part's frames; 0 and 0 when no
  // part has it (a wrong answer). The means are over all queries.
  std::vector<int> overlap_frames;
  std::vector<double> overlap_fraction;
  double mean_overlap_frames = 0;
  double mean_overlap_fraction = 0;
  // The percentile bootstrap intervals over the queries (ExperimentOptions::bootstrap, the same
  // draws for all four) of accuracy, strict_accuracy, mean_overlap_frames and
  // mean_overlap_fraction (issue 21, as Experiment 1's ranked-list intervals).
  Interval accuracy_interval, strict_interval, overlap_frames_interval, overlap_fraction_interval;
};

// Experiment 1 over `motions` with `measure` (sequences as SequenceFor picks them).
// Errors: InvalidArgument "leave-one-out: no label has 2 or more motions (N motions, K labels)"
// when there is nothing to query; InvalidArgument naming the motion index when its sequences'
// dimensions differ from motion 0's. Edge cases: motions of singleton labels are candidates but
// not queries. Cost: n (n - 1) scorer calls, divided over the threads.
Result<ExperimentResult> LeaveOneOut(Measure measure, const std::vector<LabelledMotion>& motions,
                                     const ExperimentOptions& options);

// A composite: the indices of its three parts in order and the concatenated sequences.
struct Composite {
  std::vector<int> parts;   // indices into the motions, three distinct labels
  Prepared prepared;        // poses and features of the parts one after the other
  std::vector<int> starts;  // first pose frame of each part in the composite
};

// Concatenates the prepared sequences of `parts` (indices into `motions`) as described in the
// file comment: poses rows in order with frames renumbered 0..total-1, feature rows with frames
// shifted by the frames of the parts before, source_frames the total, norms kept. REQUIRES
// valid, distinct indices of motions with equal dimensions (MOCAPDB_DCHECK). Cost: O(size).
Composite Concatenate(const std::vector<LabelledMotion>& motions, const std::vector<int>& parts);

// `count` composites of three motions each, drawn with a 64-bit Mersenne Twister seeded with
// `seed` (the same seed and motions give the same composites on every platform: the draws use
// no library distribution). Each composite takes three different labels, uniformly among those
// that can still give a motion, and for each an unused motion of that label, uniformly; a label
// gives a motion only while it keeps at least one motion outside every composite (so each
// composite label has a query left). No motion is in two composites.
// Errors: InvalidArgument "composites: count must be >= 1" for count < 1; InvalidArgument
// "composites: only built N of M: ..." when the labels run out (too few labels with 2+ motions).
// Cost: O(count * motions).
Result<std::vector<Composite>> BuildComposites(const std::vector<LabelledMotion>& motions,
                                               int count, uint64_t seed);

// Experiment 2 of `measure` over `composites` (from BuildComposites on the same motions, or
// Concatenate of three motions of three labels each, no motion in two composites).
// A query longer (in frames) than a composite is scored against the whole composite with
// ScoreSequences instead of PartialMatch (PartialMatch needs a motion at least as long).
// Reports both criteria and their chance levels (ExperimentResult). Frame lengths are the
// measure's sequences' source_frames (FeatureSequence).
// Errors: InvalidArgument "composites: no query ..." when every motion of the composites' labels
// is inside a composite; InvalidArgument for a bad slide; dimension mismatch as LeaveOneOut.
// Cost: queries x composites partial matches, divided over the threads.
Result<ExperimentResult> CompositeExperiment(Measure measure,
                                             const std::vector<LabelledMotion>& motions,
                                             const std::vector<Composite>& composites,
                                             const ExperimentOptions& options);

// Experiment 2 repeated with new composites for each seed: one composite draw can move the
// accuracy by several points (engine/README.md, Decisions), so a figure worth comparing is the
// distribution over seeds.
struct RepeatedExperiment {
  std::vector<uint64_t> seeds;         // in run order
  std::vector<ExperimentResult> runs;  // one per seed, as CompositeExperiment returns it
  // Every run's queries together: queries, correct, strict_correct and pairs summed, accuracy =
  // correct / queries and strict_accuracy likewise over all runs, the chance levels and the
  // mean overlaps as means over all runs' queries, us_per_pair over all pairs, confusions and
  // per-label figures over all answers; query_indices, predictions, predicted_motions, right and
  // strict_right (and overlap_frames, overlap_fraction) concatenated in run order.
  ExperimentResult pooled;
  // Over the runs' accuracies (fractions 0-1): mean, standard deviation (population: divided by
  // the number of runs; 0 for one run), smallest and largest.
  double mean_accuracy = 0;
  double sd_accuracy = 0;
  double min_accuracy = 0;
  double max_accuracy = 0;
};

// CompositeExperiment on BuildComposites(motions, count, seed) for every seed of `seeds`.
// Errors: InvalidArgument "composites: no seed" for an empty list; any error of BuildComposites
// or CompositeExperiment with the seed in its context ("seed 3: composites: only built ...").
// Cost: one CompositeExperiment per seed.
Result<RepeatedExperiment> RepeatedCompositeExperiment(Measure measure,
                                                       const std::vector<LabelledMotion>& motions,
                                                       int count,
                                                       const std::vector<uint64_t>& seeds,
                                                       const ExperimentOptions& options);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_EVALUATION_H_
