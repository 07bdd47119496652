// Partial matching: see partial.h.
#include "engine/partial.h"

#include <algorithm>
#include <string>
#include <vector>

#include "engine/internal/dinkelbach.h"
#include "engine/internal/dp.h"
#include "engine/internal/local_cost.h"

namespace mocapdb::engine {
namespace {

constexpr const char* kPlace = "partial matching";

int FrameLength(const FeatureSequence& s) {
  if (s.source_frames > 0) return s.source_frames;
  return s.empty() ? 0 : s.frames.back() + 1;
}

// Rows of `s` whose frames lie in [first, last], frames kept.
FeatureSequence Window(const FeatureSequence& s, int first, int last) {
  const auto lo = std::lower_bound(s.frames.begin(), s.frames.end(), first);
  const auto hi = std::upper_bound(s.frames.begin(), s.frames.end(), last);
  const int begin = static_cast<int>(lo - s.frames.begin());
  const int count = static_cast<int>(hi - lo);
  FeatureSequence w;
  w.features = s.features.middleRows(begin, count);
  w.norms = s.norms.segment(begin, count);
  w.frames.assign(lo, hi);
  w.source_frames = s.source_frames;
  w.frame_rate_hz = s.frame_rate_hz;
  return w;
}

MatchScore SlidingWindow(Measure measure, const FeatureSequence& query,
                         const FeatureSequence& motion, int query_frames, int motion_frames,
                         int slide, const ScoreOptions& score_options) {
  std::vector<int> starts;
  for (int s = 0; s + query_frames <= motion_frames; s += slide) starts.push_back(s);
  if (starts.back() != motion_frames - query_frames) starts.push_back(motion_frames - query_frames);
  MatchScore best;
  bool have = false;
  for (int s : starts) {
    FeatureSequence w = Window(motion, s, s + query_frames - 1);
    if (w.empty()) continue;
    MatchScore score = ScoreSequences(measure, query, w, score_options);
    if (!have || score.score > best.score) {
      best = std::move(score);
      best.start_frame = s;
      best.end_frame = s + query_frames - 1;
      have = true;
    }
  }
  return best;
}

// Open-begin/open-end alignment of the whole query against a free segment of the motion.
// `maximize` selects the Dinkelbach mean criterion (internal/dinkelbach.h), else minimum summed
// cost.
internal::DpResult Subsequence(const internal::RowMatrixF& cost, bool maximize, double* mean_out) {
  if (maximize) {
    return internal::DinkelbachSubsequence(cost, kMaxDinkelbachPasses, cost.minCoeff(),
                                           /*want_path=*/true, mean_out);
  }
  const int n = static_cast<int>(cost.rows()), m = static_cast<int>(cost.cols());
  internal::MatrixRows rows(cost);
  internal::DpSpec spec;
  spec.border = internal::Border::kFreeColumns;
  spec.end = internal::End::kBestLastRow;
  spec.want_path = true;
  internal::DpResult dp = internal::RunDp(n, m, spec, rows);
  *mean_out = dp.value / dp.cells;
  return dp;
}

}  // namespace

Result<MatchScore> PartialMatch(Measure measure, const FeatureSequence& query,
                                const FeatureSequence& motion, const PartialOptions& options,
                                const ScoreOptions& score_options) {
  if (query.empty() || motion.empty()) {
    return Status::InvalidArgument(kPlace,
                                   query.empty() ? "the query is empty" : "the motion is empty");
  }
  MOCAPDB_DCHECK(query.dims() == motion.dims(), "PartialMatch: sequences of different dimensions");
  const int query_frames = FrameLength(query), motion_frames = FrameLength(motion);
  if (query_frames > motion_frames) {
    return Status::InvalidArgument(
        kPlace, "query has " + std::to_string(query_frames) + " frames, motion has " +
                    std::to_string(motion_frames) +
                    ": partial matching needs a motion at least as long");
  }
  const bool want_path = score_options.want_path ||
                         (measure == Measure::kAltk && score_options.altk.want_path) ||
                         (measure == Measure::kDtw && score_options.dtw.want_path) ||
                         (measure == Measure::kAmss && score_options.amss.want_path);
  if (options.mode == PartialMode::kSlidingWindow) {
    if (options.slide <= 0) {
      return Status::InvalidArgument(kPlace,
                                     "slide must be > 0, got " + std::to_string(options.slide));
    }
    return SlidingWindow(measure, query, motion, query_frames, motion_frames, options.slide,
                         score_options);
  }
  // Subsequence alignment.
  internal::RowMatrixF cost;
  bool amss = measure == Measure::kAmss;
  if (measure == Measure::kDtw) {
    internal::EuclideanRows rows(query.features, motion.features);
    cost = internal::FullCost(query.length(), motion.length(), rows);
  } else if (measure == Measure::kAltk) {
    internal::CosineRows rows(internal::CosineRows::kRows, query, motion, /*reversed=*/false,
                              /*clamp_at_zero=*/false);
    cost = internal::FullCost(query.length(), motion.length(), rows);
  } else {
    MatchScore none;
    if (query.length() < 2 || motion.length() < 2) return none;  // no differences: score 0
    internal::CosineRows rows(internal::CosineRows::kDifferences, query.features, motion.features,
                              /*clamp_at_zero=*/true);
    cost = internal::FullCost(query.length() - 1, motion.length() - 1, rows);
  }
  double mean = 0;
  internal::DpResult dp = Subsequence(cost, measure != Measure::kDtw, &mean);
  MatchScore result;
  result.raw_score = dp.value;
  result.path_cells = dp.cells;
  result.score = measure == Measure::kDtw ? -mean : mean;
  result.start_frame = motion.frames[dp.path.front().second];
  result.end_frame = motion.frames[dp.path.back().second + (amss ? 1 : 0)];
  if (want_path) {
    result.path.reserve(dp.path.size());
    for (const auto& [i, j] : dp.path) result.path.emplace_back(query.frames[i], motion.frames[j]);
  }
  return result;
}

}  // namespace mocapdb::engine
