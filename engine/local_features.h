// File: engine/local_features.h
//
// A-LTK local features at keypoints (Fang et al. 2015, equations 7-9; DESIGN.md "Local
// features"). For a keypoint at frame i and width t, with neighbour frames clamped to [0, n-1]:
//   (7) f'_i   = (v_{i-t}, ..., v_i, ..., v_{i+t})                       (2t+1) * D values
//   (8) f''_i  = (v_{i-t+1} - v_{i-t}, ..., v_{i+t} - v_{i+t-1})        2t * D values
//       for t = 0 (where the paper's 2t differences would be none) the single backward
//       difference v_i - v_{i-1}, D values; at frame 0 it is 0 (clamping gives v_0 - v_0)
//   (9) f'''_i = (f'_i, f''_i)
// The paper ran t = 0, where f' is the pose itself. Stateless, thread-safe.
#ifndef MOCAPDB_ENGINE_LOCAL_FEATURES_H_
#define MOCAPDB_ENGINE_LOCAL_FEATURES_H_

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "engine/feature_sequence.h"
#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// Which local feature. Persistent (the paper's equation numbers; stored in PrepareOptionsKey).
enum class FeatureKind : int { kPositions = 7, kDifferences = 8, kBoth = 9 };

// "positions", "differences", "both".
std::string_view FeatureKindName(FeatureKind kind);

// Parses "7"/"positions", "8"/"differences", "9"/"both" (names case-insensitive).
// InvalidArgument naming the input otherwise.
Result<FeatureKind> ParseFeatureKind(std::string_view name);

// Columns of one feature row for poses of `dims` columns: (2t+1)D, max(2t, 1)D or their sum.
int LocalFeatureDims(FeatureKind kind, int width, int dims);

// One row per keypoint (in the given order), LocalFeatureDims(kind, width, poses.cols())
// columns, as in the file comment. REQUIRES width >= 0, keypoints in [0, poses.rows()) (asserted).
// Empty keypoints give a 0-row matrix. Cost: O(keypoints * (2t+1) * D). Thread-safe.
FeatureMatrix LocalFeatures(const Eigen::Ref<const PoseMatrix>& poses,
                            const std::vector<int>& keypoints, FeatureKind kind, int width);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_LOCAL_FEATURES_H_
