#include "cli/query_options.h"

#include <string>

#include "cli/frame_range.h"
#include "engine/scorer.h"
#include "importers/motion_files.h"

namespace mocapdb::cli {

Result<search::QueryOptions> SearchOptionsOf(const QueryOptions& options) {
  if (options.k < 1) {
    return Status::InvalidArgument("-k " + std::to_string(options.k), "must be at least 1");
  }
  if (options.candidates < 0) {
    return Status::InvalidArgument("--candidates " + std::to_string(options.candidates),
                                   "must be 0 (the default count) or more");
  }
  Result<engine::Measure> measure = engine::ParseMeasure(options.measure);
  if (!measure.ok()) return measure.status().WithContext("--measure");
  search::QueryOptions q;
  q.measure = *measure;
  q.k = options.k;
  q.where = options.where;
  q.partial = options.partial;
  if (options.slide > 0) {
    q.partial_options.mode = engine::PartialMode::kSlidingWindow;
    q.partial_options.slide = options.slide;
  }
  q.candidates = options.candidates;
  q.exact = options.exact;
  q.want_path = options.path;
  return q;
}

Result<Motion> ReadQueryClip(const QueryOptions& options, int* first_frame) {
  *first_frame = 0;
  MOCAPDB_ASSIGN_OR_RETURN(Motion motion, ReadMotionFile(options.clip));
  if (options.frames.empty()) return motion;
  MOCAPDB_ASSIGN_OR_RETURN(auto range, ParseFrameRange(options.frames, motion.frame_count));
  *first_frame = range.first;
  return SliceFrames(motion, range.first, range.second);
}

}  // namespace mocapdb::cli
