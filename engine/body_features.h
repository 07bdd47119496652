// File: engine/body_features.h
//
// Columns that describe the body in its own frame, for PrepareOptions' pose row extensions (key
// version 4; docs/accuracy.md has the measurements). Root-relative positions are expressed
// in the world's axes, so the same gesture by a performer who stands turned by 40 degrees gives
// other coordinates, and an arm's gesture is mixed with the trunk's lean; these columns are
// invariant under rotations about the up axis and translations of the whole motion:
//
// - ClipHeadingRotated: the whole clip turned about the up axis by ONE angle, so that its mean
//   heading faces forward (the world's h1 axis, +Z for Y up). Unlike NormalizeOptions::
//   face_forward (every frame turned by its own hip direction, which also removes the turns
//   within a clip and adds the hips' swing during gait) it keeps every motion within the clip.
// - EffectorSpeeds: the speed (units/s) of the head, the wrists and the ankles.
// - HandsInBodyFrame: each wrist relative to the chest, in the heading frame of its frame
//   (forward, left, up), and the head relative to the pelvis likewise.
// - BodyRelations: distances between the wrists and from each wrist to the head, and each
//   wrist's height over the head (along the up axis).
//
// Joints come from the canonical mapping (canonical_skeleton.h: a skeleton already canonical is
// used as it is, else MapToCanonical with the built-in tables). The heading of a frame is the
// horizontal part of (left hip - right hip), as RootVelocityInHeadingFrame takes it.
// Stateless; every function is thread-safe.
#ifndef MOCAPDB_ENGINE_BODY_FEATURES_H_
#define MOCAPDB_ENGINE_BODY_FEATURES_H_

#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// Columns of EffectorSpeeds, HandsInBodyFrame and BodyRelations.
inline constexpr int kEffectorSpeedColumns = 5;
inline constexpr int kHandsInBodyFrameColumns = 9;
inline constexpr int kBodyRelationColumns = 5;

// The joints the functions below read (the hips or shoulders of the heading, the canonical
// joints), ascending, so that Prepare checks and fills their gaps; the canonical joints are left
// out when the skeleton does not map (the functions then give NotFound). Cost: as DetectRig.
std::vector<int> BodyFeatureJoints(const Skeleton& skeleton);

// `positions` (frames x 3 * joints of `skeleton`) turned about `up_axis` through the first
// frame's pelvis so that the clip's mean heading (the sum over frames of the unit horizontal
// hip vectors; FindHipPair, else FindShoulderPair) becomes left = the world's h2 axis
// ((up_axis + 2) % 3), i.e. forward = h1. A mean of zero length leaves the clip as it is.
// Errors (InvalidArgument, place "body features"): wrong column count, 0 frames, bad up_axis,
// no left/right hip or shoulder pair. Cost: O(frames * joints).
Result<PoseMatrix> ClipHeadingRotated(const Skeleton& skeleton, const PoseMatrix& positions,
                                      int up_axis);

// frames x kEffectorSpeedColumns: the speeds of head, left wrist, right wrist, left ankle, right
// ankle (|p_i - p_{i-1}| * frame rate; frame 0 repeats frame 1's, 0 for one frame).
// Errors: as ClipHeadingRotated, a bad frame rate, and NotFound from MapToCanonical.
Result<PoseMatrix> EffectorSpeeds(const Skeleton& skeleton, const PoseMatrix& positions,
                                  double frame_rate_hz, int up_axis);

// frames x kHandsInBodyFrameColumns: (forward, left, up) of left wrist - chest, right wrist -
// chest and head - pelvis in the frame's heading frame. Errors as EffectorSpeeds.
Result<PoseMatrix> HandsInBodyFrame(const Skeleton& skeleton, const PoseMatrix& positions,
                                    int up_axis);

// frames x kBodyRelationColumns: |left wrist - right wrist|, |left wrist - head|, |right wrist -
// head|, left wrist height - head height, right wrist height - head height. Errors as
// EffectorSpeeds.
Result<PoseMatrix> BodyRelations(const Skeleton& skeleton, const PoseMatrix& positions,
                                 int up_axis);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_BODY_FEATURES_H_
