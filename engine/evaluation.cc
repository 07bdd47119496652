// The paper's experiments 1 and 2: see evaluation.h for the definitions, the composite
// construction and why results do not depend on the thread count.
#include "engine/evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "engine/parallel.h"

namespace mocapdb::engine {
namespace {

constexpr char kLooPlace[] = "leave-one-out";
constexpr char kCompositePlace[] = "composites";
constexpr int kPartsPerComposite = 3;

// A uniform draw from [0, n) by rejection: the same on every platform, unlike the library's
// distributions. REQUIRES n > 0.
uint64_t Below(std::mt19937_64* gen, uint64_t n) {
  const uint64_t limit = std::mt19937_64::max() - std::mt19937_64::max() % n;
  uint64_t v = (*gen)();
  while (v >= limit) v = (*gen)();
  return v % n;
}

int FrameLength(const FeatureSequence& s) {
  if (s.source_frames > 0) return s.source_frames;
  return s.empty() ? 0 : s.frames.back() + 1;
}

Status CheckDimensions(const std::vector<LabelledMotion>& motions, Measure measure,
                       std::string_view place) {
  for (size_t i = 1; i < motions.size(); ++i) {
    const int d0 = SequenceFor(motions[0].prepared, measure).dims();
    const int di = SequenceFor(motions[i].prepared, measure).dims();
    if (di != d0) {
      return Status::InvalidArgument(place, "motion " + std::to_string(i) + " has " +
                                                std::to_string(di) + " dimensions, motion 0 has " +
                                                std::to_string(d0));
    }
  }
  return Status::Ok();
}

// Fills accuracy, confusions and per-label figures from query_indices, the truth labels and the
// predicted labels.
void Summarize(const std::vector<std::string>& truth, const std::vector<std::string>& predicted,
               const std::vector<bool>& right, int max_confusions, ExperimentResult* out) {
  std::map<std::string, LabelAccuracy> per_label;
  std::map<std::pair<std::string, std::string>, int> mistakes;
  out->queries = static_cast<int>(truth.size());
  out->correct = 0;
  for (size_t q = 0; q < truth.size(); ++q) {
    LabelAccuracy& l = per_label[truth[q]];
    l.label = truth[q];
    ++l.queries;
    if (right[q]) {
      ++l.correct;
      ++out->correct;
    } else {
      ++mistakes[{truth[q], predicted[q]}];
    }
  }
  out->accuracy = out->queries > 0 ? static_cast<double>(out->correct) / out->queries : 0.0;
  out->right = right;
  for (auto& [label, l] : per_label) {
    l.accuracy = static_cast<double>(l.correct) / l.queries;
    out->per_label.push_back(l);
  }
  for (const auto& [pair, count] : mistakes) {
    out->confusions.push_back(Confusion{pair.first, pair.second, count});
  }
  std::stable_sort(out->confusions.begin(), out->confusions.end(),
                   [](const Confusion& a, const Confusion& b) { return a.count > b.count; });
  if (static_cast<int>(out->confusions.size()) > max_confusions) {
    out->confusions.resize(std::max(0, max_confusions));
  }
}

// Frames shared by the inclusive frame ranges [a0, a1] and [b0, b1].
int Overlap(int a0, int a1, int b0, int b1) {
  return std::max(0, std::min(a1, b1) - std::max(a0, b0) + 1);
}

// Whether more than half of the frames start..end (inclusive) lie in first..last.
bool MostlyInside(int start, int end, int first, int last) {
  return 2 * Overlap(start, end, first, last) > end - start + 1;
}

// The first and last frame of part `p` of `c`, a composite of `frames` frames.
std::pair<int, int> PartFrames(const Composite& c, size_t p, int frames) {
  const int next = p + 1 < c.starts.size() ? c.starts[p + 1] : frames;
  return {c.starts[p], next - 1};
}

// The strict criterion (ExperimentResult::strict_right) for the segment start..end of `c`.
bool StrictlyRight(const Composite& c, int frames, int start, int end,
                   const std::vector<LabelledMotion>& motions, const std::string& label) {
  for (size_t p = 0; p < c.parts.size(); ++p) {
    if (motions[c.parts[p]].label != label) continue;
    const auto [first, last] = PartFrames(c, p, frames);
    if (MostlyInside(start, end, first, last)) return true;
  }
  return false;
}

// The chance that a segment of `query_frames` frames at a uniformly random start in `c` (of
// `frames` frames) is strictly right: see ExperimentResult::strict_chance_accuracy. A query
// longer than the composite is matched against all of it. Cost: O(frames).
double StrictChance(const Composite& c, int frames, int query_frames,
                    const std::vector<LabelledMotion>& motions, const std::string& label) {
  if (query_frames >= frames) return StrictlyRight(c, frames, 0, frames - 1, motions, label);
  const int positions = frames - query_frames + 1;
  int hits = 0;
  for (int start = 0; start < positions; ++start) {
    hits += StrictlyRight(c, frames, start, start + query_frames - 1, motions, label);
  }
  return static_cast<double>(hits) / positions;
}

void Append(FeatureSequence* to, const FeatureSequence& from, int frame_offset) {
  const Eigen::Index rows = to->features.rows();
  if (rows == 0) {
    to->features = from.features;
    to->norms = from.norms;
  } else {
    to->features.conservativeResize(rows + from.features.rows(), Eigen::NoChange);
    to->features.bottomRows(from.features.rows()) = from.features;
    to->norms.conservativeResize(rows + from.norms.size());
    to->norms.tail(from.norms.size()) = from.norms;
  }
  for (int f : from.frames) to->frames.push_back(f + frame_offset);
  to->source_frames += from.source_frames;
  if (to->frame_rate_hz == 0) to->frame_rate_hz = from.frame_rate_hz;
}

}  // namespace

Result<ExperimentResult> LeaveOneOut(Measure measure, const std::vector<LabelledMotion>& motions,
                                     const ExperimentOptions& options) {
  std::map<std::string, int> members;
  for (const LabelledMotion& m : motions) ++members[m.label];
  ExperimentResult out;
  out.measure = measure;
  for (size_t i = 0; i < motions.size(); ++i) {
    if (members[motions[i].label] >= 2) out.query_indices.push_back(static_cast<int>(i));
  }
  if (out.query_indices.empty()) {
    return Status::InvalidArgument(kLooPlace, "no label has 2 or more motions (" +
                                                  std::to_string(motions.size()) + " motions, " +
                                                  std::to_string(members.size()) + " labels)");
  }
  MOCAPDB_RETURN_IF_ERROR(CheckDimensions(motions, measure, kLooPlace));
  MOCAPDB_RETURN_IF_ERROR(ValidateBootstrap(options.bootstrap));

  ScoreOptions score_options = options.score;
  score_options.want_path = false;
  const int n = static_cast<int>(motions.size());
  const int queries = static_cast<int>(out.query_indices.size());
  std::vector<int> best(queries, -1);
  std::vector<double> micros(queries, 0.0);
  std::vector<std::vector<double>> scores(
      queries, std::vector<double>(n, std::numeric_limits<double>::quiet_NaN()));
  ParallelFor(static_cast<size_t>(queries), options.threads, [&](size_t qi) {
    const int q = static_cast<int>(qi);
    const int i = out.query_indices[q];
    const FeatureSequence& query = SequenceFor(motions[i].prepared, measure);
    double best_score = 0;
    double us = 0;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const auto start = std::chrono::steady_clock::now();
      const MatchScore s =
          ScoreSequences(measure, query, SequenceFor(motions[j].prepared, measure), score_options);
      us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
                .count();
      scores[q][j] = s.score;
      if (best[q] < 0 || s.score > best_score) {  // strict: ties keep the lower index
        best[q] = j;
        best_score = s.score;
      }
    }
    micros[q] = us;
  });

  std::vector<std::string> truth, predicted;
  std::vector<bool> right;
  double total_us = 0;
  for (int q = 0; q < queries; ++q) {
    const std::string& t = motions[out.query_indices[q]].label;
    const std::string& p = motions[best[q]].label;
    truth.push_back(t);
    predicted.push_back(p);
    right.push_back(t == p);
    total_us += micros[q];
  }
  out.predictions = best;
  out.predicted_motions = best;
  out.pairs = static_cast<int64_t>(queries) * (n - 1);
  out.us_per_pair = out.pairs > 0 ? total_us / static_cast<double>(out.pairs) : 0.0;
  Summarize(truth, predicted, right, options.max_confusions, &out);

  // The ranked lists: every other motion by descending score, ties by the lower index.
  std::vector<int> everyone(n);
  for (int j = 0; j < n; ++j) everyone[j] = j;
  for (int q = 0; q < queries; ++q) {
    const int i = out.query_indices[q];
    std::vector<int> others;
    for (int j : everyone) {
      if (j != i) others.push_back(j);
    }
    std::vector<bool> relevance;
    for (int j : RankByScore(scores[q], std::move(others))) {
      relevance.push_back(motions[j].label == motions[i].label);
    }
    out.rankings.push_back(MeasureRanking(relevance));
    out.ranking_chance.push_back(ChanceRanking(n - 1, members[motions[i].label] - 1));
  }
  out.ranking = SummarizeRankings(out.rankings, out.ranking_chance, truth, options.bootstrap);
  if (options.keep_scores) {
    out.scores.queries = out.query_indices;
    out.scores.scores = std::move(scores);
  }
  return out;
}

Composite Concatenate(const std::vector<LabelledMotion>& motions, const std::vector<int>& parts) {
  Composite c;
  c.parts = parts;
  for (int index : parts) {
    MOCAPDB_DCHECK(index >= 0 && index < static_cast<int>(motions.size()),
                   "Concatenate: part index out of range");
    const Prepared& p = motions[index].prepared;
    MOCAPDB_DCHECK(c.prepared.poses.empty() || c.prepared.poses.dims() == p.poses.dims(),
                   "Concatenate: parts of different dimensions");
    const int offset = c.prepared.poses.source_frames;
    c.starts.push_back(offset);
    if (c.prepared.joints.empty()) c.prepared.joints = p.joints;
    Append(&c.prepared.poses, p.poses, offset);
    Append(&c.prepared.features, p.features, offset);
  }
  return c;
}

Result<std::vector<Composite>> BuildComposites(const std::vector<LabelledMotion>& motions,
                                               int count, uint64_t seed) {
  if (count < 1) return Status::InvalidArgument(kCompositePlace, "count must be >= 1");
  std::map<std::string, std::vector<int>> unused;  // by label, ascending indices
  for (size_t i = 0; i < motions.size(); ++i) {
    unused[motions[i].label].push_back(static_cast<int>(i));
  }
  std::mt19937_64 gen(seed);
  std::vector<Composite> out;
  for (int c = 0; c < count; ++c) {
    std::vector<const std::string*> eligible;  // labels that can give a motion, sorted
    for (const auto& [label, free] : unused) {
      if (free.size() >= 2) eligible.push_back(&label);
    }
    if (static_cast<int>(eligible.size()) < kPartsPerComposite) {
      return Status::InvalidArgument(
          kCompositePlace,
          "only built " + std::to_string(c) + " of " + std::to_string(count) +
              ": fewer than 3 labels still have 2 or more motions outside the composites (" +
              std::to_string(motions.size()) + " motions, " + std::to_string(unused.size()) +
              " labels)");
    }
    std::vector<int> parts;
    for (int k = 0; k < kPartsPerComposite; ++k) {
      const size_t pick = static_cast<size_t>(Below(&gen, eligible.size()));
      std::vector<int>& free = unused[*eligible[pick]];
      eligible.erase(eligible.begin() + static_cast<std::ptrdiff_t>(pick));
      const size_t which = static_cast<size_t>(Below(&gen, free.size()));
      parts.push_back(free[which]);
      free.erase(free.begin() + static_cast<std::ptrdiff_t>(which));
    }
    out.push_back(Concatenate(motions, parts));
  }
  return out;
}

namespace {

// Experiment 2's four intervals of `r` from its per-query vectors (no queries: all {0, 0}).
void SetCompositeIntervals(const BootstrapOptions& bootstrap, ExperimentResult* r) {
  const size_t n = r->right.size();
  if (n == 0) return;
  std::vector<std::vector<double>> columns(4, std::vector<double>(n));
  for (size_t q = 0; q < n; ++q) {
    columns[0][q] = r->right[q] ? 1.0 : 0.0;
    columns[1][q] = r->strict_right[q] ? 1.0 : 0.0;
    columns[2][q] = r->overlap_frames[q];
    columns[3][q] = r->overlap_fraction[q];
  }
  const std::vector<Interval> intervals = BootstrapMeans(columns, bootstrap);
  r->accuracy_interval = intervals[0];
  r->strict_interval = intervals[1];
  r->overlap_frames_interval = intervals[2];
  r->overlap_fraction_interval = intervals[3];
}

}  // namespace

Result<ExperimentResult> CompositeExperiment(Measure measure,
                                             const std::vector<LabelledMotion>& motions,
                                             const std::vector<Composite>& composites,
                                             const ExperimentOptions& options) {
  if (options.partial.mode == PartialMode::kSlidingWindow && options.partial.slide <= 0) {
    return Status::InvalidArgument(
        kCompositePlace, "slide must be > 0, got " + std::to_string(options.partial.slide));
  }
  MOCAPDB_RETURN_IF_ERROR(ValidateBootstrap(options.bootstrap));
  MOCAPDB_RETURN_IF_ERROR(CheckDimensions(motions, measure, kCompositePlace));
  std::set<int> inside;
  std::set<std::string> composite_labels;
  for (const Composite& c : composites) {
    for (int p : c.parts) {
      inside.insert(p);
      composite_labels.insert(motions[p].label);
    }
  }
  ExperimentResult out;
  out.measure = measure;
  for (size_t i = 0; i < motions.size(); ++i) {
    if (inside.count(static_cast<int>(i)) == 0 && composite_labels.count(motions[i].label) > 0) {
      out.query_indices.push_back(static_cast<int>(i));
    }
  }
  if (out.query_indices.empty()) {
    return Status::InvalidArgument(
        kCompositePlace, "no query: every motion of the composites' labels is inside a composite");
  }

  ScoreOptions score_options = options.score;
  score_options.want_path = false;
  const int queries = static_cast<int>(out.query_indices.size());
  const int k = static_cast<int>(composites.size());
  std::vector<int> best(queries, -1);
  std::vector<int> best_start(queries, 0);  // the best segment's frames in its composite
  std::vector<int> best_end(queries, 0);
  std::vector<double> micros(queries, 0.0);
  std::vector<Status> errors(queries);
  ParallelFor(static_cast<size_t>(queries), options.threads, [&](size_t qi) {
    const int q = static_cast<int>(qi);
    const FeatureSequence& query = SequenceFor(motions[out.query_indices[q]].prepared, measure);
    double best_score = 0;
    double us = 0;
    for (int c = 0; c < k; ++c) {
      const FeatureSequence& target = SequenceFor(composites[c].prepared, measure);
      const auto start = std::chrono::steady_clock::now();
      MatchScore s;
      if (FrameLength(query) > FrameLength(target)) {
        s = ScoreSequences(measure, query, target, score_options);
        s.start_frame = 0;
        s.end_frame = FrameLength(target) - 1;
      } else {
        Result<MatchScore> r = PartialMatch(measure, query, target, options.partial, score_options);
        if (!r.ok()) {
          errors[q] = r.status();
          return;
        }
        s = std::move(r).value();
      }
      us += std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
                .count();
      if (best[q] < 0 || s.score > best_score) {  // strict: ties keep the lower index
        best[q] = c;
        best_score = s.score;
        best_start[q] = s.start_frame;
        best_end[q] = s.end_frame;
      }
    }
    micros[q] = us;
  });
  for (const Status& e : errors) {
    if (!e.ok()) return e.WithContext(kCompositePlace);
  }

  std::vector<std::string> truth, predicted;
  std::vector<bool> right;
  double total_us = 0, chance = 0, strict_chance = 0;
  for (int q = 0; q < queries; ++q) {
    const std::string& t = motions[out.query_indices[q]].label;
    const Composite& c = composites[best[q]];
    const int frames = FrameLength(SequenceFor(c.prepared, measure));
    bool hit = false;
    for (int p : c.parts) hit = hit || motions[p].label == t;
    // The predicted label: the part holding the middle of the best segment.
    const int middle = (best_start[q] + best_end[q]) / 2;
    int part = 0;
    for (size_t s = 0; s < c.starts.size(); ++s) {
      if (middle >= c.starts[s]) part = static_cast<int>(s);
    }
    truth.push_back(t);
    predicted.push_back(motions[c.parts[part]].label);
    out.predicted_motions.push_back(c.parts[part]);
    right.push_back(hit);
    int overlap = 0;
    double fraction = 0;
    for (size_t p = 0; p < c.parts.size(); ++p) {
      if (motions[c.parts[p]].label != t) continue;
      const auto [first, last] = PartFrames(c, p, frames);
      overlap = Overlap(best_start[q], best_end[q], first, last);
      fraction = static_cast<double>(overlap) / (last - first + 1);
    }
    out.overlap_frames.push_back(overlap);
    out.overlap_fraction.push_back(fraction);
    out.mean_overlap_frames += overlap;
    out.mean_overlap_fraction += fraction;
    const bool strict = StrictlyRight(c, frames, best_start[q], best_end[q], motions, t);
    out.strict_right.push_back(strict);
    out.strict_correct += strict;
    total_us += micros[q];
    // What a random answer gets for this query, over every composite.
    const int query_frames =
        FrameLength(SequenceFor(motions[out.query_indices[q]].prepared, measure));
    double holds = 0, inside = 0;
    for (const Composite& other : composites) {
      bool has = false;
      for (int p : other.parts) has = has || motions[p].label == t;
      if (!has) continue;
      holds += 1;
      inside += StrictChance(other, FrameLength(SequenceFor(other.prepared, measure)), query_frames,
                             motions, t);
    }
    chance += holds / k;
    strict_chance += inside / k;
  }
  out.predictions = best;
  out.pairs = static_cast<int64_t>(queries) * k;
  out.us_per_pair = out.pairs > 0 ? total_us / static_cast<double>(out.pairs) : 0.0;
  Summarize(truth, predicted, right, options.max_confusions, &out);
  out.strict_accuracy = static_cast<double>(out.strict_correct) / queries;
  out.chance_accuracy = chance / queries;
  out.strict_chance_accuracy = strict_chance / queries;
  out.mean_overlap_frames /= queries;
  out.mean_overlap_fraction /= queries;
  SetCompositeIntervals(options.bootstrap, &out);
  return out;
}

Result<RepeatedExperiment> RepeatedCompositeExperiment(Measure measure,
                                                       const std::vector<LabelledMotion>& motions,
                                                       int count,
                                                       const std::vector<uint64_t>& seeds,
                                                       const ExperimentOptions& options) {
  if (seeds.empty()) return Status::InvalidArgument(kCompositePlace, "no seed");
  RepeatedExperiment out;
  out.seeds = seeds;
  ExperimentResult& pooled = out.pooled;
  pooled.measure = measure;
  std::vector<std::string> truth, predicted;
  double total_us = 0, chance = 0, strict_chance = 0;  // chance levels weighted by queries
  double overlap_frames = 0, overlap_fraction = 0;     // likewise
  for (uint64_t seed : seeds) {
    const std::string context = "seed " + std::to_string(seed);
    Result<std::vector<Composite>> composites = BuildComposites(motions, count, seed);
    if (!composites.ok()) return composites.status().WithContext(context);
    Result<ExperimentResult> run = CompositeExperiment(measure, motions, *composites, options);
    if (!run.ok()) return run.status().WithContext(context);
    for (size_t i = 0; i < run->query_indices.size(); ++i) {
      truth.push_back(motions[run->query_indices[i]].label);
      predicted.push_back(motions[run->predicted_motions[i]].label);
    }
    pooled.query_indices.insert(pooled.query_indices.end(), run->query_indices.begin(),
                                run->query_indices.end());
    pooled.predictions.insert(pooled.predictions.end(), run->predictions.begin(),
                              run->predictions.end());
    pooled.predicted_motions.insert(pooled.predicted_motions.end(), run->predicted_motions.begin(),
                                    run->predicted_motions.end());
    pooled.right.insert(pooled.right.end(), run->right.begin(), run->right.end());
    pooled.strict_right.insert(pooled.strict_right.end(), run->strict_right.begin(),
                               run->strict_right.end());
    pooled.overlap_frames.insert(pooled.overlap_frames.end(), run->overlap_frames.begin(),
                                 run->overlap_frames.end());
    pooled.overlap_fraction.insert(pooled.overlap_fraction.end(), run->overlap_fraction.begin(),
                                   run->overlap_fraction.end());
    overlap_frames += run->mean_overlap_frames * run->queries;
    overlap_fraction += run->mean_overlap_fraction * run->queries;
    pooled.strict_correct += run->strict_correct;
    chance += run->chance_accuracy * run->queries;
    strict_chance += run->strict_chance_accuracy * run->queries;
    pooled.pairs += run->pairs;
    total_us += run->us_per_pair * static_cast<double>(run->pairs);
    out.runs.push_back(std::move(run).value());
  }
  pooled.us_per_pair = pooled.pairs > 0 ? total_us / static_cast<double>(pooled.pairs) : 0.0;
  const std::vector<bool> right = pooled.right;
  Summarize(truth, predicted, right, options.max_confusions, &pooled);
  if (pooled.queries > 0) {
    pooled.strict_accuracy = static_cast<double>(pooled.strict_correct) / pooled.queries;
    pooled.chance_accuracy = chance / pooled.queries;
    pooled.strict_chance_accuracy = strict_chance / pooled.queries;
    pooled.mean_overlap_frames = overlap_frames / pooled.queries;
    pooled.mean_overlap_fraction = overlap_fraction / pooled.queries;
    SetCompositeIntervals(options.bootstrap, &pooled);
  }

  double sum = 0, squares = 0;
  out.min_accuracy = out.max_accuracy = out.runs.front().accuracy;
  for (const ExperimentResult& r : out.runs) {
    sum += r.accuracy;
    squares += r.accuracy * r.accuracy;
    out.min_accuracy = std::min(out.min_accuracy, r.accuracy);
    out.max_accuracy = std::max(out.max_accuracy, r.accuracy);
  }
  const double n = static_cast<double>(out.runs.size());
  out.mean_accuracy = sum / n;
  out.sd_accuracy = std::sqrt(std::max(0.0, squares / n - out.mean_accuracy * out.mean_accuracy));
  return out;
}

}  // namespace mocapdb::engine
