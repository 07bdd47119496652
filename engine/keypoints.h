// File: engine/keypoints.h
//
// Keypoint thinning, A-LTK rules 1-2 (Fang et al. 2015, section 3.1; DESIGN.md "Keypoints"). A
// motion V = v_1..v_n keeps the frames that the rules select, first and last always:
//   rule 1: u_i = (v_{i-1} + v_i + v_{i+1}) / 3, keep v_i when ||u_i - v_i|| > delta;
//   rule 2: Δv_i = v_i - v_{i-1}, Δ²v_i = Δv_{i+1} - Δv_i, keep v_i when ||Δ²v_i|| < epsilon.
// Rule 2 follows the paper's sentence, not its misprinted formula Δ²v_i = v_{i+1} - v_i, which is
// KeypointOptions::literal_rule2. Both rules need both neighbours, so they judge interior frames.
//
// Note: in the sentence form u_i - v_i = Δ²v_i / 3, so rule 1 keeps frames of large curvature and
// rule 2 frames of small curvature: the union drops the frames in between.
//
// Target fraction (keep_fraction > 0, the default): the thresholds are ignored and the interior
// frames are ranked by rule 1's deviation ||u_i - v_i||, largest first (ties: earlier frame
// first); the top round(keep_fraction * n) - 2 are kept with the first and last frame, so exactly
// max(min(n, 2), round(keep_fraction * n)) frames remain. Rule 1 is the thinning rule: a dropped
// frame is the one its neighbours predict best. Rule 2's "small curvature" would pull the other
// way, so it takes no part in the fraction mode.
//
// KeypointOptions::spacing picks how the target fraction is met: by rule 1's deviation over the
// whole clip (above), by evenly spaced frames, or by equal slots of time, each giving its frame
// of largest deviation. The last two keep the time structure of the whole motion (a held pose
// keeps its share of keypoints); slots also keep keypoints on the motion's own features, so a
// piece cut from a clip gets mostly the clip's keypoints, as with rule 1, and finds its source
// in a partial query. Slots are PrepareOptions' default (measured: engine/README.md, Decisions).
//
// Stateless, thread-safe.
#ifndef MOCAPDB_ENGINE_KEYPOINTS_H_
#define MOCAPDB_ENGINE_KEYPOINTS_H_

#include <Eigen/Core>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// How keep_fraction chooses its frames. Persistent (stored in PrepareOptionsKey), never renumber.
enum class KeypointSpacing : int {
  kDeviation = 0,  // the interior frames of largest rule-1 deviation (see the file comment)
  kEven = 1,       // evenly spaced frames: frame round(k (n - 1) / (target - 1)), k = 0..target-1
  kSlots = 2,      // the interior cut into target - 2 equal runs, from each its frame of largest
                   // rule-1 deviation (ties: the earliest)
};

struct KeypointOptions {
  // Rule 1 threshold on ||u_i - v_i||, in pose units (paper: 1.0, its data's units). Used only
  // when keep_fraction is 0.
  double delta = 1.0;
  // Rule 2 threshold on ||Δ²v_i|| (paper: 0.1). Used only when keep_fraction is 0.
  double epsilon = 0.1;
  // In (0, 1]: ignore delta and epsilon and keep about this fraction of the frames (see the file
  // comment); 1 keeps every frame; 0 uses the thresholds. Cost of the later A-LTK comparison
  // grows with the square of the kept fraction; accuracy measured no better for fewer frames.
  double keep_fraction = 0.5;
  // Rule 2 with the paper's printed Δ²v_i = v_{i+1} - v_i instead of its sentence.
  bool literal_rule2 = false;
  // With keep_fraction > 0: which frames make the fraction (first and last always among them,
  // exactly max(min(n, 2), round(keep_fraction * n)) frames in every mode). Default kDeviation
  // (rule 1; PrepareOptions' default is kSlots). Ignored in threshold mode.
  KeypointSpacing spacing = KeypointSpacing::kDeviation;

  bool operator==(const KeypointOptions&) const = default;
};

// The one rule for KeypointOptions::keep_fraction, wherever the value comes from (options in
// code, a stored options key, the CLI's --keep-fraction): in [0, 1], NaN excluded (0 = use the
// delta and epsilon thresholds; (0, 1] = keep about that fraction of the frames).
// InvalidArgument "keypoints: keep_fraction must be in [0, 1], not 1.500000" otherwise.
Status ValidateKeepFraction(double keep_fraction);

// InvalidArgument "keypoints: ..." for delta or epsilon negative or not finite, keep_fraction
// outside [0, 1] (ValidateKeepFraction), or an unknown spacing.
Status ValidateKeypointOptions(const KeypointOptions& options);

// Frame indices kept, ascending, the first (0) and the last (n - 1) always included.
// 0 frames -> {}; 1 frame -> {0}; 2 frames -> {0, 1}. REQUIRES valid options
// (ValidateKeypointOptions; a keep_fraction that ValidateKeepFraction rejects is a programmer
// error: MOCAPDB_DCHECK). Cost: O(n * cols) time, O(n) memory. Thread-safe.
std::vector<int> SelectKeypoints(const Eigen::Ref<const PoseMatrix>& poses,
                                 const KeypointOptions& options);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_KEYPOINTS_H_
