// FeatureSequence helpers: see feature_sequence.h.
#include "engine/feature_sequence.h"

#include <numeric>
#include <utility>

namespace mocapdb::engine {

FeatureSequence MakeSequence(FeatureMatrix rows, double frame_rate_hz) {
  FeatureSequence seq;
  seq.features = std::move(rows);
  seq.frames.resize(seq.features.rows());
  std::iota(seq.frames.begin(), seq.frames.end(), 0);
  seq.source_frames = static_cast<int>(seq.features.rows());
  seq.frame_rate_hz = frame_rate_hz;
  ComputeNorms(&seq);
  return seq;
}

void ComputeNorms(FeatureSequence* seq) { seq->norms = seq->features.rowwise().norm(); }

}  // namespace mocapdb::engine
