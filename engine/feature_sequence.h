// File: engine/feature_sequence.h
//
// The input every scorer takes: a sequence of feature rows, each tagged with the frame of the
// original motion it stands for, with its L2 norm precomputed. engine::Prepare (prepare.h) makes
// two of them per motion: the normalised poses of every frame (what DTW and AMSS compare) and the
// A-LTK local features at the keypoints (what A-LTK compares). Plain data, cheap to serialise.
//
// Invariants (checked by MOCAPDB_DCHECK in the scorers, they are programmer errors):
// features.rows() == frames.size() == norms.size(); frames strictly increasing, in
// [0, source_frames); every value finite.
#ifndef MOCAPDB_ENGINE_FEATURE_SEQUENCE_H_
#define MOCAPDB_ENGINE_FEATURE_SEQUENCE_H_

#include <Eigen/Core>
#include <vector>

#include "model/motion.h"

namespace mocapdb::engine {

// One row per element of a sequence, row-major (house rule 12).
using FeatureMatrix = PoseMatrix;

struct FeatureSequence {
  FeatureMatrix features;    // length() x dims()
  std::vector<int> frames;   // original frame index of each row (0-based)
  Eigen::VectorXf norms;     // L2 norm of each row of `features`
  int source_frames = 0;     // frame count of the motion the sequence came from
  double frame_rate_hz = 0;  // frame rate of `frames` (after any resampling)

  int length() const { return static_cast<int>(features.rows()); }
  int dims() const { return static_cast<int>(features.cols()); }
  bool empty() const { return features.rows() == 0; }
};

// A read-only view of a sequence's rows, what the whole-sequence scorers read (DtwScore,
// AltkScore, AmssScore, ScoreSequences). A FeatureSequence converts to one implicitly, without a
// copy; so does a caller's own buffer of contiguous row-major floats (a C-contiguous float32
// numpy array, say), given the row norms A-LTK needs and, optionally, the frames the rows stand
// for (null: row i is frame i). The view owns nothing: the data must outlive it and must not
// change while a scorer reads it. Cheap to copy (three pointers and three sizes).
struct SequenceView {
  // NOLINTNEXTLINE(google-explicit-constructor): the scorers take sequences as views.
  SequenceView(const FeatureSequence& s)
      : features(s.features.data(), s.features.rows(), s.features.cols()),
        norms(s.norms.data(), s.norms.size()),
        frames(s.frames.empty() ? nullptr : s.frames.data()) {}
  // `length` x `dims` floats at `rows` (row-major, rows contiguous), `norms[i]` = L2 norm of row
  // i (REQUIRES length entries), `frames` null or `length` strictly increasing frame indices.
  SequenceView(const float* rows, int length, int dims, const float* norms_of_rows,
               const int* frames_of_rows = nullptr)
      : features(rows, length, dims), norms(norms_of_rows, length), frames(frames_of_rows) {}

  Eigen::Map<const FeatureMatrix> features;  // length() x dims()
  Eigen::Map<const Eigen::VectorXf> norms;   // L2 norm of each row
  const int* frames;                         // original frame of each row, or null

  int Frame(int i) const { return frames != nullptr ? frames[i] : i; }
  int length() const { return static_cast<int>(features.rows()); }
  int dims() const { return static_cast<int>(features.cols()); }
  bool empty() const { return features.rows() == 0; }
};

// Builds a sequence over all rows of `rows` (frames 0..n-1) with norms computed.
FeatureSequence MakeSequence(FeatureMatrix rows, double frame_rate_hz);

// Recomputes `seq->norms` from `seq->features`.
void ComputeNorms(FeatureSequence* seq);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_FEATURE_SEQUENCE_H_
