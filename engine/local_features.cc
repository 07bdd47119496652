// A-LTK local features (7), (8), (9): see local_features.h for the definitions.
#include "engine/local_features.h"

#include <algorithm>
#include <cctype>
#include <string>

namespace mocapdb::engine {
namespace {

int DifferenceCount(int width) { return width == 0 ? 1 : 2 * width; }

}  // namespace

std::string_view FeatureKindName(FeatureKind kind) {
  switch (kind) {
    case FeatureKind::kPositions:
      return "positions";
    case FeatureKind::kDifferences:
      return "differences";
    case FeatureKind::kBoth:
      return "both";
  }
  return "?";
}

Result<FeatureKind> ParseFeatureKind(std::string_view name) {
  std::string lower(name);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "7" || lower == "positions") return FeatureKind::kPositions;
  if (lower == "8" || lower == "differences") return FeatureKind::kDifferences;
  if (lower == "9" || lower == "both") return FeatureKind::kBoth;
  return Status::InvalidArgument("feature kind",
                                 "unknown feature '" + std::string(name) +
                                     "' (expected 7/positions, 8/differences or 9/both)");
}

int LocalFeatureDims(FeatureKind kind, int width, int dims) {
  const int positions = (2 * width + 1) * dims;
  const int differences = DifferenceCount(width) * dims;
  switch (kind) {
    case FeatureKind::kPositions:
      return positions;
    case FeatureKind::kDifferences:
      return differences;
    case FeatureKind::kBoth:
      return positions + differences;
  }
  return 0;
}

FeatureMatrix LocalFeatures(const Eigen::Ref<const PoseMatrix>& poses,
                            const std::vector<int>& keypoints, FeatureKind kind, int width) {
  MOCAPDB_DCHECK(width >= 0, "LocalFeatures: negative width");
  const int n = static_cast<int>(poses.rows());
  const int d = static_cast<int>(poses.cols());
  const bool with_positions = kind != FeatureKind::kDifferences;
  const bool with_differences = kind != FeatureKind::kPositions;
  FeatureMatrix out(static_cast<Eigen::Index>(keypoints.size()), LocalFeatureDims(kind, width, d));
  const auto clamp = [n](int f) { return std::clamp(f, 0, n - 1); };
  for (size_t r = 0; r < keypoints.size(); ++r) {
    const int i = keypoints[r];
    MOCAPDB_DCHECK(i >= 0 && i < n, "LocalFeatures: keypoint outside the poses");
    auto row = out.row(static_cast<Eigen::Index>(r));
    int col = 0;
    if (with_positions) {
      for (int j = -width; j <= width; ++j, col += d) row.segment(col, d) = poses.row(clamp(i + j));
    }
    if (with_differences) {
      // Differences v_{i+j} - v_{i+j-1} for j = -t+1..t (t > 0), or j = 0 alone (t = 0).
      for (int j = width == 0 ? 0 : 1 - width; j <= width; ++j, col += d) {
        row.segment(col, d) = poses.row(clamp(i + j)) - poses.row(clamp(i + j - 1));
      }
    }
  }
  return out;
}

}  // namespace mocapdb::engine
