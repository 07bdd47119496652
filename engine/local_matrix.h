// File: engine/local_matrix.h
//
// The local matrix a measure aligns, for people to look at (the browser view's heat map and
// `mocapdb render`): cell (i, j) is what the scorer adds for pairing element i of the query with
// element j of the motion, from the same kernels the scorers use (internal/local_cost.h):
//   A-LTK: cosine of the keypoint features (rows and columns are keypoints);
//   DTW:   Euclidean distance of the normalised poses (every frame);
//   AMSS:  cosine of the normalised frame differences, clamped at 0 (element k stands for the
//          step from frame k to k + 1).
// Large matrices are pooled: rows and columns are split into at most `max_cells` contiguous
// groups each and a cell holds its group's mean, so a 4,000-frame pair is a picture, not 16 M
// numbers. The scorers never call this; it costs one pass over the n x m cells.
#ifndef MOCAPDB_ENGINE_LOCAL_MATRIX_H_
#define MOCAPDB_ENGINE_LOCAL_MATRIX_H_

#include <string_view>
#include <vector>

#include "engine/feature_sequence.h"
#include "engine/score.h"

namespace mocapdb::engine {

struct LocalMatrix {
  // kSimilarity: larger = more alike (A-LTK, AMSS); kDistance: smaller = more alike (DTW).
  enum class Kind { kSimilarity, kDistance };
  Kind kind = Kind::kSimilarity;
  int rows = 0;  // after pooling
  int cols = 0;
  // The first original frame each (pooled) row / column stands for; ascending.
  std::vector<int> row_frames;
  std::vector<int> col_frames;
  std::vector<float> values;  // rows x cols, row-major
  float min = 0;              // over `values`; 0 when empty
  float max = 0;
};

// "similarity" or "distance".
std::string_view LocalMatrixKindName(LocalMatrix::Kind kind);

// The local matrix of `measure` between query `a` and motion `b` (the sequences
// SequenceFor(prepared, measure) gives). REQUIRES a.dims() == b.dims(), max_cells >= 1. An empty
// sequence (or one frame, for AMSS) gives an empty matrix. Cost: O(n m D) time, O(rows cols +
// kernel blocks) memory. Thread-safe.
LocalMatrix ComputeLocalMatrix(Measure measure, const FeatureSequence& a, const FeatureSequence& b,
                               int max_cells);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_LOCAL_MATRIX_H_
