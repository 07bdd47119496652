// File: engine/joint_rotations.h
//
// Joint rotation columns from a motion's rotation channels, for PrepareOptions' pose row
// extensions (key version 5; docs/accuracy.md has the measurements). Joint positions leave
// out what turns a joint about its own bone and, where an End Site has zero length (163 of the
// 174 Bandai Namco files), the orientation of the hands, head and toes: "fingers up" and "fingers
// forward" give the same wrist position. The rotation channels carry it.
//
// A joint's rotation is the product of its rotation channels in file order, intrinsic, in
// degrees (importers/forward_kinematics.h: R = R_first * R_second * R_third, column vectors);
// position channels are ignored. It is expressed in one of two frames (RotationFrame):
// - kLocal: relative to the parent joint, the channels themselves (the wrist relative to the
//   forearm, the forearm relative to the upper arm, ...). Invariant under any motion of the
//   parent.
// - kHeading: the joint's world rotation (the product down the chain from the root) seen from
//   the body's heading frame of that frame (forward, left, up; the heading is the horizontal
//   part of left hip - right hip as RootVelocityInHeadingFrame takes it). Invariant under turns
//   about the up axis: a hand held palm down reads the same whichever way the performer faces.
// - kTrunk: relative to the trunk joint the limb hangs from, the joint's nearest proper ancestor
//   with two or more children (Bandai: the chest for the hands, arms, neck and head; the hips for
//   the legs and the spine), i.e. the product of the local rotations below it. Invariant under
//   the trunk's lean and turn (a hunched or an upright performer's hand reads the same). A joint
//   without such an ancestor (the root) gives its world rotation.
// Each rotation is encoded continuously by the first two columns of its matrix (6 values:
// R(0,0), R(1,0), R(2,0), R(0,1), R(1,1), R(2,1)); the third column is their cross product.
// Unlike Euler angles or a rotation vector this has no jump anywhere, and its Euclidean distance
// grows with the angle between two rotations (0 for equal ones, 2 sqrt(2) for a half turn about
// an axis orthogonal to both columns). The rotations are taken as the file's channels give them:
// exact for BVH; for ASF/AMC, whose bones turn in their own axis frames, the world rotations
// compose the channels without those frames, so they are consistent among motions of one rig
// only. Rotations of different rigs do not compare (their rest poses differ).
//
// Stateless; every function is thread-safe.
#ifndef MOCAPDB_ENGINE_JOINT_ROTATIONS_H_
#define MOCAPDB_ENGINE_JOINT_ROTATIONS_H_

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// Columns per joint of JointRotationColumns.
inline constexpr int kRotationColumnsPerJoint = 6;

// In which frame a joint's rotation is expressed. Persistent (stored in PrepareOptionsKey),
// never renumber.
enum class RotationFrame : int {
  kLocal = 0,    // relative to the parent joint
  kHeading = 1,  // the world rotation in the body's heading frame
  kTrunk = 2,    // relative to the trunk joint the limb hangs from
};

// "local", "heading" or "trunk"; ParseRotationFrame reads these (InvalidArgument "joint
// rotations: unknown rotation frame 'X' (expected local, heading or trunk)" otherwise).
std::string_view RotationFrameName(RotationFrame frame);
Result<RotationFrame> ParseRotationFrame(std::string_view name);

// The joints of `joints` (indices of `skeleton`) that have at least one rotation channel, in
// the order given. Empty for marker data (C3D, TRC, CSV: no channels). Cost: O(joints).
std::vector<int> RotatedJoints(const Skeleton& skeleton, const std::vector<int>& joints);

// The rotation of `joint` relative to its parent in one frame: `frame_channels` points at the
// frame's skeleton.channel_count() values. The identity for a joint without rotation channels.
// REQUIRES 0 <= joint < joint_count (asserted). Cost: O(channels of the joint).
Eigen::Matrix3d LocalRotation(const Skeleton& skeleton, int joint, const double* frame_channels);

// frames x (kRotationColumnsPerJoint * joints.size()): the 6 values of each joint of `joints`
// (in that order) in `frame`, for every frame of `channels` (frames x skeleton.channel_count(),
// row-major, degrees). `positions` (frames x 3 * joints, world positions of the same frames)
// gives the heading for kHeading; a frame whose horizontal hip vector has zero length, or a
// skeleton without a left/right hip or shoulder pair, uses the world axes (left = the world's
// (up_axis + 2) % 3 axis). An empty `joints` gives frames x 0.
// Errors (InvalidArgument, place "joint rotations"): channels.size() not a multiple of frames *
// channel_count, positions of another shape, a joint index out of range, a bad up_axis, an
// unknown frame, a non-finite channel value of a used joint ("frame 3, joint Hand_L: NaN").
// Cost: O(frames * (joints + chain length)) with one sin/cos pair per used rotation channel.
Result<PoseMatrix> JointRotationColumns(const Skeleton& skeleton,
                                        const std::vector<double>& channels,
                                        const PoseMatrix& positions, const std::vector<int>& joints,
                                        RotationFrame frame, int up_axis);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_JOINT_ROTATIONS_H_
