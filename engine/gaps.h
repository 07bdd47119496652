// File: engine/gaps.h
//
// Gaps in joint positions (issue 6): marker data (C3D, TRC) loses markers for some frames, and the
// importers store those values as NaN, never as zeros (model/motion.h). Before comparison the
// engine either fills them or refuses the motion, as PrepareOptions::gaps says:
//   kInterpolate  per coordinate, linear interpolation in time between the nearest valid frames
//                 before and after; a gap at the start or the end holds the nearest valid value.
//                 A joint with no valid frame at all cannot be filled: InvalidArgument naming it.
//   kReject       any NaN in a joint the preparation uses is an error (the behaviour before gaps
//                 existed).
// Only NaN is a gap: an infinite value is a fault and stays an error. Stateless, thread-safe.
#ifndef MOCAPDB_ENGINE_GAPS_H_
#define MOCAPDB_ENGINE_GAPS_H_

#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// Gap policy. Persistent (stored in PrepareOptionsKey as its number): never renumber.
enum class GapFill : int { kInterpolate = 0, kReject = 1 };

// "interpolate" or "reject".
std::string_view GapFillName(GapFill gaps);

// Parses "interpolate" or "reject" (case-sensitive). InvalidArgument "gaps: unknown gap policy
// 'X' (expected interpolate or reject)" otherwise.
Result<GapFill> ParseGapFill(std::string_view name);

// True when any coordinate of `joints` (indices into the pose columns, 3 per joint) is NaN.
// Cost: O(frames * joints.size()), stops at the first NaN.
bool HasGaps(const PoseMatrix& positions, const std::vector<int>& joints);

// Joints (ascending) with a coordinate that is NaN in every frame: markers the capture never saw
// (a TRC or C3D file with dead columns). Prepare leaves them out under kInterpolate. None for a
// motion without frames. Cost: O(frames * joints), stops early per joint.
std::vector<int> JointsWithoutValidFrame(const PoseMatrix& positions);

// Fills the NaN values of `joints` in `*positions` (frames x 3*joints of `skeleton`) in place by
// kInterpolate's rule; returns how many values it filled (0 leaves `*positions` unchanged).
// Value at frame f between valid frames a < f < b: v_a + (v_b - v_a) * (f - a) / (b - a), in
// double, stored as float. Other joints are not touched. Errors (InvalidArgument, place "gaps",
// nothing changed): a selected joint with a coordinate that is NaN in every frame, "joint LFHD
// has no valid frame (all 120 frames are gaps)"; a joint index out of range. REQUIRES
// positions->cols() == 3 * skeleton.joint_count() (asserted). Cost: O(frames * joints.size()).
Result<int> FillGaps(const Skeleton& skeleton, const std::vector<int>& joints,
                     PoseMatrix* positions);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_GAPS_H_
