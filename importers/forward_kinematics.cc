// Forward kinematics: see forward_kinematics.h. The rotation chain is applied to the parent's
// world rotation one axis at a time (a multiply by an axis rotation only mixes two columns),
// which avoids building and multiplying full 3x3 matrices per channel.
#include "importers/forward_kinematics.h"

#include <array>
#include <cmath>
#include <numbers>

#include "model/status.h"

namespace mocapdb {
namespace {

// What FK needs of one joint, resolved once from the skeleton.
struct JointPlan {
  int parent = -1;
  std::array<double, 3> offset{0, 0, 0};
  std::array<int, 3> position_channel{-1, -1, -1};  // index in the frame row per axis, or -1
  std::array<int, 6> rotation_channel{};            // index in the frame row, in file order
  std::array<int, 6> rotation_axis{};               // 0 = X, 1 = Y, 2 = Z
  int rotation_count = 0;
};

// Column-major 3x3 rotation plus translation: the world transform of one joint.
struct Frame3 {
  std::array<double, 9> r{1, 0, 0, 0, 1, 0, 0, 0, 1};  // r[3 * col + row]
  std::array<double, 3> p{0, 0, 0};
};

// m = m * R_axis(angle): only the two columns orthogonal to the axis change.
inline void RotateColumns(std::array<double, 9>& m, int axis, double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  // For R_x the columns (1, 2) mix, for R_y (2, 0), for R_z (0, 1): new_a = c*a + s*b,
  // new_b = -s*a + c*b, with (a, b) in that cyclic order.
  const int a = (axis + 1) % 3;
  const int b = (axis + 2) % 3;
  for (int row = 0; row < 3; ++row) {
    const double va = m[3 * a + row];
    const double vb = m[3 * b + row];
    m[3 * a + row] = c * va + s * vb;
    m[3 * b + row] = -s * va + c * vb;
  }
}

std::vector<JointPlan> MakePlan(const Skeleton& skeleton) {
  std::vector<JointPlan> plan(skeleton.joints.size());
  int next_channel = 0;
  for (size_t j = 0; j < plan.size(); ++j) {
    const Joint& joint = skeleton.joints[j];
    MOCAPDB_DCHECK(joint.parent < static_cast<int>(j), "parents must come before children");
    MOCAPDB_DCHECK(joint.channels.size() <= 6, "a joint has at most 6 channels");
    JointPlan& p = plan[j];
    p.parent = joint.parent;
    p.offset = joint.offset;
    for (ChannelType type : joint.channels) {
      const int index = next_channel++;
      if (IsPosition(type)) {
        p.position_channel[ChannelAxis(type)] = index;
      } else {
        p.rotation_channel[p.rotation_count] = index;
        p.rotation_axis[p.rotation_count] = ChannelAxis(type);
        ++p.rotation_count;
      }
    }
  }
  return plan;
}

}  // namespace

PoseMatrix ComputeWorldPositions(const Skeleton& skeleton, const std::vector<double>& channels,
                                 int frame_count) {
  MOCAPDB_DCHECK(frame_count >= 0, "frame_count must not be negative");
  const size_t per_frame = static_cast<size_t>(skeleton.channel_count());
  MOCAPDB_DCHECK(channels.size() == per_frame * static_cast<size_t>(frame_count),
                 "channels must hold frame_count * channel_count values");
  const std::vector<JointPlan> plan = MakePlan(skeleton);
  const int joint_count = skeleton.joint_count();
  PoseMatrix positions(frame_count, 3 * joint_count);
  std::vector<Frame3> world(plan.size());
  constexpr double kDegToRad = std::numbers::pi / 180.0;

  for (int f = 0; f < frame_count; ++f) {
    const double* row = channels.data() + per_frame * static_cast<size_t>(f);
    float* out = positions.row(f).data();
    for (int j = 0; j < joint_count; ++j) {
      const JointPlan& p = plan[j];
      std::array<double, 3> t = p.offset;
      for (int axis = 0; axis < 3; ++axis) {
        if (p.position_channel[axis] >= 0) t[axis] = row[p.position_channel[axis]];
      }
      Frame3& w = world[j];
      if (p.parent < 0) {
        w.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        w.p = t;
      } else {
        const Frame3& pw = world[p.parent];
        w.r = pw.r;
        for (int i = 0; i < 3; ++i) {
          w.p[i] = pw.p[i] + pw.r[i] * t[0] + pw.r[3 + i] * t[1] + pw.r[6 + i] * t[2];
        }
      }
      for (int k = 0; k < p.rotation_count; ++k) {
        RotateColumns(w.r, p.rotation_axis[k], row[p.rotation_channel[k]] * kDegToRad);
      }
      out[3 * j + 0] = static_cast<float>(w.p[0]);
      out[3 * j + 1] = static_cast<float>(w.p[1]);
      out[3 * j + 2] = static_cast<float>(w.p[2]);
    }
  }
  return positions;
}

}  // namespace mocapdb
