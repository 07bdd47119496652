// File: importers/forward_kinematics.h
//
// Forward kinematics for channel-based skeletons (BVH): turns a skeleton plus raw channel values
// into world positions of every joint, End Sites included.
//
// Rules (DESIGN: importers; the Bandai Namco files confirm them):
//  - Local translation of a joint: its OFFSET, except that each position channel it has REPLACES
//    the OFFSET on that axis (position channels are the full local translation, never added).
//  - Local rotation: the joint's rotation channels in file order, intrinsic, in degrees:
//    R = R_first * R_second * R_third (column vectors).
//  - local = translate(t) * R; world = parent_world * local.
// Computed in double precision with a per-joint channel plan made once; the result is float.
// Stateless and thread-safe.
#ifndef MOCAPDB_IMPORTERS_FORWARD_KINEMATICS_H_
#define MOCAPDB_IMPORTERS_FORWARD_KINEMATICS_H_

#include <vector>

#include "model/motion.h"

namespace mocapdb {

// Returns frame_count x (3 * joint_count) world positions: row f holds (x, y, z) of every joint,
// in joint order, for frame f. `channels` holds frame_count rows of skeleton.channel_count()
// values (row-major, the joints' channels in joint order, rotations in degrees).
// REQUIRES (checked, programmer error): frame_count >= 0, channels.size() == frame_count *
// channel_count, every parent index < its joint's index. frame_count 0 gives a 0-row matrix.
// Cost: O(frame_count * channel_count) time with one sin/cos pair per rotation channel;
// O(joint_count) scratch memory beyond the result.
PoseMatrix ComputeWorldPositions(const Skeleton& skeleton, const std::vector<double>& channels,
                                 int frame_count);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_FORWARD_KINEMATICS_H_
