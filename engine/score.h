// File: engine/score.h
//
// What every scorer returns: the ranking score (larger = more similar, for every measure), the
// measure's raw value, and on request the alignment path and the matched segment.
#ifndef MOCAPDB_ENGINE_SCORE_H_
#define MOCAPDB_ENGINE_SCORE_H_

#include <string_view>
#include <utility>
#include <vector>

namespace mocapdb::engine {

// Persistent: stored in archive configurations, never renumber.
enum class Measure : int { kAltk = 0, kDtw = 1, kAmss = 2 };

// "altk", "dtw", "amss".
std::string_view MeasureName(Measure m);

struct MatchScore {
  double score = 0;      // the normalised score used for ranking; larger = more similar
  double raw_score = 0;  // the measure's own value (A-LTK: raw SIM sum; DTW: summed distance; ...)
  int path_cells = 0;    // number of cells on the best path (0 when there is no path)
  // Alignment path as pairs of original frame indices (a's frame, b's frame), in order; filled
  // only when requested.
  std::vector<std::pair<int, int>> path;
  // Matched segment in the longer (searched) motion's original frames, 0-based, inclusive;
  // -1 for whole-motion matching.
  int start_frame = -1;
  int end_frame = -1;
};

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_SCORE_H_
