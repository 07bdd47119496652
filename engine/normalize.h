// File: engine/normalize.h
//
// Pose normalisation before keypoints and features (DESIGN.md, "Normalisation"): root-relative
// positions (subtract the pelvis), facing direction (rotate every frame about the vertical axis so
// the hips face one way), body scale (divide by the skeleton's height) and resampling to a common
// frame rate. Each is an option so experiments can switch them; the defaults are the measured
// best on the Bandai Namco data (root-relative on, facing off: the facing direction of these
// captures is consistent and informative). Stateless, thread-safe.
//
// Order of the steps: resample (all joints, linear), then per frame subtract the pelvis, rotate
// about the up axis through the origin (the pelvis, when root-relative), divide by the height.
#ifndef MOCAPDB_ENGINE_NORMALIZE_H_
#define MOCAPDB_ENGINE_NORMALIZE_H_

#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

struct NormalizeOptions {
  // Subtract the pelvis position (FindPelvis) in every frame. Default on: measured best for every
  // measure (DESIGN.md). The pelvis is found in the full skeleton, selected or not.
  bool root_relative = true;
  // Rotate each frame about the up axis so that the hips face +Z (Y up; in general the axis
  // (up_axis + 1) % 3). The facing direction is (left hip - right hip) x up, from the hips of
  // FindHipPair, else the shoulders of FindShoulderPair. Default off: measured to hurt here.
  bool face_forward = false;
  // Divide by the body's height: the extent along up_axis of all body joints (End Sites included,
  // a static non-body ROOT excluded) in the first frame. Makes thresholds unit-free. Default off.
  bool body_scale = false;
  // 0 = keep the motion's rate; else resample by linear interpolation to this rate (Hz). The
  // result has floor((n - 1) * resample_hz / frame_rate_hz) + 1 frames; frame k is at k / rate s.
  double resample_hz = 0;
  // The vertical axis: 0 = X, 1 = Y (BVH default), 2 = Z.
  int up_axis = 1;

  bool operator==(const NormalizeOptions&) const = default;
};

// Checks option values: InvalidArgument "normalize: ..." for resample_hz < 0 or not finite, or an
// up_axis outside 0..2.
Status ValidateNormalizeOptions(const NormalizeOptions& options);

// The normalised poses of `joints` (indices into `skeleton`, any order, output columns in that
// order): frames x 3*joints.size(), after resampling frames' = the resampled count. The pelvis,
// hips and shoulders come from the full skeleton even when they are not selected.
// Errors (InvalidArgument, place "normalize"): positions.cols() != 3 * joints of the skeleton, 0
// frames, frame_rate_hz <= 0 or not finite, a joint index out of range, bad options, face_forward
// without a left/right hip or shoulder pair, body_scale with a zero or non-finite height.
// NaN/inf values are not checked here (Prepare does) and propagate. Cost: O(frames * joints).
Result<PoseMatrix> Normalize(const Skeleton& skeleton, const PoseMatrix& positions,
                             double frame_rate_hz, const std::vector<int>& joints,
                             const NormalizeOptions& options);

// OK when `positions` fit `skeleton` (3 columns per joint), have frames, and up_axis is 0..2;
// else InvalidArgument with place `place` saying which. Shared by the feature extractors.
Status CheckPositions(std::string_view place, const Skeleton& skeleton, const PoseMatrix& positions,
                      int up_axis);

// The pelvis (FindPelvis) velocity of every frame in the body's heading frame: frames x 3
// columns (forward, left, up), units per second. The heading is the horizontal part of
// (left hip - right hip), from FindHipPair, else FindShoulderPair: "left" is along it, "forward"
// is left x up (so +Z for a Y-up body whose left hip is at +X), "up" along up_axis. Velocities are
// backward differences v_i - v_{i-1} times the frame rate, frame 0 repeating frame 1's (0 for a
// 1-frame motion); the heading is that of frame i (a zero horizontal hip vector keeps the world
// axes). Invariant under rotations about the up axis and translations of the whole motion.
// Errors (InvalidArgument, place "normalize"): wrong column count, 0 frames, a bad frame rate or
// up_axis, no left/right hip or shoulder pair. Cost: O(frames). Thread-safe.
Result<PoseMatrix> RootVelocityInHeadingFrame(const Skeleton& skeleton, const PoseMatrix& positions,
                                              double frame_rate_hz, int up_axis);

// Linear resampling of `poses` (frames x any columns) from `from_hz` to `to_hz`: frame k of the
// result is the interpolation at source position k * from_hz / to_hz. REQUIRES rates > 0 and at
// least 1 row (asserted). Cost: O(result rows * cols).
PoseMatrix Resampled(const Eigen::Ref<const PoseMatrix>& poses, double from_hz, double to_hz);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_NORMALIZE_H_
