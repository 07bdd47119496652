// Keypoint thinning, A-LTK rules 1-2: see keypoints.h for the rules and the fraction mode.
#include "engine/keypoints.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "keypoints";

bool NonNegativeFinite(double v) { return std::isfinite(v) && v >= 0; }

}  // namespace

Status ValidateKeepFraction(double keep_fraction) {
  if (!(keep_fraction >= 0 && keep_fraction <= 1)) {
    return Status::InvalidArgument(
        kPlace, "keep_fraction must be in [0, 1], not " + std::to_string(keep_fraction));
  }
  return Status::Ok();
}

Status ValidateKeypointOptions(const KeypointOptions& options) {
  if (!NonNegativeFinite(options.delta)) {
    return Status::InvalidArgument(kPlace,
                                   "delta must be >= 0, not " + std::to_string(options.delta));
  }
  if (!NonNegativeFinite(options.epsilon)) {
    return Status::InvalidArgument(kPlace,
                                   "epsilon must be >= 0, not " + std::to_string(options.epsilon));
  }
  const int spacing = static_cast<int>(options.spacing);
  if (spacing < 0 || spacing > 2) {
    return Status::InvalidArgument(kPlace, "unknown keypoint spacing " + std::to_string(spacing));
  }
  return ValidateKeepFraction(options.keep_fraction);
}

std::vector<int> SelectKeypoints(const Eigen::Ref<const PoseMatrix>& poses,
                                 const KeypointOptions& options) {
  const int n = static_cast<int>(poses.rows());
  std::vector<int> kept;
  if (n == 0) return kept;
  MOCAPDB_DCHECK(ValidateKeepFraction(options.keep_fraction).ok(),
                 "SelectKeypoints: keep_fraction outside [0, 1]: validate the options first");
  const double fraction = options.keep_fraction;
  if (n <= 2 || fraction >= 1) {
    kept.resize(n);
    std::iota(kept.begin(), kept.end(), 0);
    return kept;
  }

  if (fraction > 0 && options.spacing == KeypointSpacing::kEven) {
    // Frame k is k (n - 1) / (target - 1) rounded half up, in integers (exact everywhere).
    // target <= n, so the step is >= 1 and the frames are distinct and ascending, 0 to n - 1.
    const int target = std::max(2, static_cast<int>(std::lround(fraction * n)));
    const int64_t gaps = target - 1;
    kept.reserve(static_cast<size_t>(target));
    for (int64_t k = 0; k < target; ++k) {
      kept.push_back(static_cast<int>((2 * k * (n - 1) + gaps) / (2 * gaps)));
    }
    return kept;
  }
  if (fraction > 0 && options.spacing == KeypointSpacing::kSlots) {
    // Interior frames 1..n-2 in `slots` runs [1 + k (n-2) / slots, 1 + (k+1) (n-2) / slots)
    // (integer division); slots <= n - 2, so no run is empty. Deviation compared squared.
    const int target = std::max(2, static_cast<int>(std::lround(fraction * n)));
    const int64_t slots = target - 2;
    kept.reserve(static_cast<size_t>(target));
    kept.push_back(0);
    for (int64_t k = 0; k < slots; ++k) {
      const int lo = 1 + static_cast<int>(k * (n - 2) / slots);
      const int hi = 1 + static_cast<int>((k + 1) * (n - 2) / slots);
      int best = lo;
      float best_deviation = -1.0f;
      for (int i = lo; i < hi; ++i) {
        const float d = (poses.row(i - 1) - 2.0f * poses.row(i) + poses.row(i + 1)).squaredNorm();
        if (d > best_deviation) {
          best = i;
          best_deviation = d;
        }
      }
      kept.push_back(best);
    }
    kept.push_back(n - 1);
    return kept;
  }
  if (fraction > 0) {
    // Rank interior frames by ||u_i - v_i|| = ||v_{i-1} - 2 v_i + v_{i+1}|| / 3 (the factor 1/3
    // does not change the order, so it is left out).
    const int target = std::max(2, static_cast<int>(std::lround(fraction * n)));
    std::vector<float> deviation(n, 0.0f);
    for (int i = 1; i + 1 < n; ++i) {
      deviation[i] = (poses.row(i - 1) - 2.0f * poses.row(i) + poses.row(i + 1)).squaredNorm();
    }
    std::vector<int> interior(n - 2);
    std::iota(interior.begin(), interior.end(), 1);
    const auto by_rank = [&deviation](int a, int b) {
      return deviation[a] > deviation[b] || (deviation[a] == deviation[b] && a < b);
    };
    const int take = target - 2;
    std::nth_element(interior.begin(), interior.begin() + take, interior.end(), by_rank);
    kept.assign(interior.begin(), interior.begin() + take);
    kept.push_back(0);
    kept.push_back(n - 1);
    std::sort(kept.begin(), kept.end());
    return kept;
  }

  // Threshold mode: the union of rules 1 and 2 (compared squared, to skip the square roots).
  const double delta_sq = options.delta * options.delta;
  const double epsilon_sq = options.epsilon * options.epsilon;
  kept.push_back(0);
  for (int i = 1; i + 1 < n; ++i) {
    const auto second = poses.row(i - 1) - 2.0f * poses.row(i) + poses.row(i + 1);
    const double second_sq = second.squaredNorm();
    const bool rule1 = second_sq / 9.0 > delta_sq;  // u_i - v_i = (v_{i-1} - 2v_i + v_{i+1}) / 3
    const double rule2_sq =
        options.literal_rule2 ? (poses.row(i + 1) - poses.row(i)).squaredNorm() : second_sq;
    const bool rule2 = rule2_sq < epsilon_sq;
    if (rule1 || rule2) kept.push_back(i);
  }
  kept.push_back(n - 1);
  return kept;
}

}  // namespace mocapdb::engine
