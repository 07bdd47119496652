// Joint rotation columns: see joint_rotations.h.
#include "engine/joint_rotations.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "engine/joint_selection.h"

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "joint rotations";
constexpr double kDegToRad = std::numbers::pi / 180.0;

// The rotation about one axis (0 = X, 1 = Y, 2 = Z) by `angle_rad`, column vectors.
Eigen::Matrix3d AxisRotation(int axis, double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  const int a = (axis + 1) % 3;
  const int b = (axis + 2) % 3;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  r(a, a) = c;
  r(a, b) = -s;
  r(b, a) = s;
  r(b, b) = c;
  return r;
}

// The unit horizontal left vector of frame f from the hip (or shoulder) pair, or the world's
// h2 axis.
Eigen::Vector3d Left(const PoseMatrix& positions, Eigen::Index f, std::pair<int, int> sides,
                     int up) {
  Eigen::Vector3d left = Eigen::Vector3d::Zero();
  if (sides.first >= 0 && sides.second >= 0) {
    left = (positions.row(f).segment<3>(3 * sides.first) -
            positions.row(f).segment<3>(3 * sides.second))
               .transpose()
               .cast<double>();
    left[up] = 0;
  }
  if (left.norm() > 0) return left.normalized();
  left.setZero();
  left[(up + 2) % 3] = 1.0;
  return left;
}

// The product of joint `joint`'s rotation channels, `values` pointing at its first channel.
Eigen::Matrix3d ChannelRotation(const Joint& joint, const double* values) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k < joint.channels.size(); ++k) {
    if (IsPosition(joint.channels[k])) continue;
    r = r * AxisRotation(ChannelAxis(joint.channels[k]), values[k] * kDegToRad);
  }
  return r;
}

void Write(const Eigen::Matrix3d& r, float* out) {
  for (int c = 0; c < 2; ++c) {
    for (int row = 0; row < 3; ++row) out[3 * c + row] = static_cast<float>(r(row, c));
  }
}

}  // namespace

std::string_view RotationFrameName(RotationFrame frame) {
  switch (frame) {
    case RotationFrame::kHeading:
      return "heading";
    case RotationFrame::kTrunk:
      return "trunk";
    default:
      return "local";
  }
}

Result<RotationFrame> ParseRotationFrame(std::string_view name) {
  if (name == "local") return RotationFrame::kLocal;
  if (name == "heading") return RotationFrame::kHeading;
  if (name == "trunk") return RotationFrame::kTrunk;
  return Status::InvalidArgument(kPlace, "unknown rotation frame '" + std::string(name) +
                                             "' (expected local, heading or trunk)");
}

std::vector<int> RotatedJoints(const Skeleton& skeleton, const std::vector<int>& joints) {
  std::vector<int> out;
  for (int j : joints) {
    if (j < 0 || j >= skeleton.joint_count()) continue;
    for (ChannelType t : skeleton.joints[j].channels) {
      if (!IsPosition(t)) {
        out.push_back(j);
        break;
      }
    }
  }
  return out;
}

Eigen::Matrix3d LocalRotation(const Skeleton& skeleton, int joint, const double* frame_channels) {
  MOCAPDB_DCHECK(joint >= 0 && joint < skeleton.joint_count(), "LocalRotation: bad joint");
  return ChannelRotation(skeleton.joints[joint], frame_channels + skeleton.channel_offset(joint));
}

Result<PoseMatrix> JointRotationColumns(const Skeleton& skeleton,
                                        const std::vector<double>& channels,
                                        const PoseMatrix& positions, const std::vector<int>& joints,
                                        RotationFrame frame, int up_axis) {
  const Eigen::Index frames = positions.rows();
  const int joint_count = skeleton.joint_count();
  const size_t per_frame = static_cast<size_t>(skeleton.channel_count());
  if (positions.cols() != 3 * joint_count) {
    return Status::InvalidArgument(kPlace, "positions have " + std::to_string(positions.cols()) +
                                               " columns, the skeleton needs " +
                                               std::to_string(3 * joint_count));
  }
  if (channels.size() != per_frame * static_cast<size_t>(frames)) {
    return Status::InvalidArgument(kPlace, std::to_string(channels.size()) +
                                               " channel values for " + std::to_string(frames) +
                                               " frames of " + std::to_string(per_frame));
  }
  if (up_axis < 0 || up_axis > 2) {
    return Status::InvalidArgument(kPlace,
                                   "up_axis must be 0, 1 or 2, not " + std::to_string(up_axis));
  }
  if (frame != RotationFrame::kLocal && frame != RotationFrame::kHeading &&
      frame != RotationFrame::kTrunk) {
    return Status::InvalidArgument(
        kPlace, "unknown rotation frame " + std::to_string(static_cast<int>(frame)));
  }
  // The joints whose local rotations are needed: the listed ones, and for kHeading and kTrunk
  // their ancestors too.
  std::vector<char> needed(static_cast<size_t>(joint_count), 0);
  std::vector<int> offset(static_cast<size_t>(joint_count), 0);
  for (int j = 1; j < joint_count; ++j) {
    offset[j] = offset[j - 1] + static_cast<int>(skeleton.joints[j - 1].channels.size());
  }
  for (int j : joints) {
    if (j < 0 || j >= joint_count) {
      return Status::InvalidArgument(kPlace, "joint index " + std::to_string(j) +
                                                 " out of range (" + std::to_string(joint_count) +
                                                 " joints)");
    }
    for (int a = j; a >= 0; a = frame == RotationFrame::kLocal ? -1 : skeleton.joints[a].parent) {
      needed[a] = 1;
    }
  }
  for (Eigen::Index f = 0; f < frames; ++f) {
    const double* row = channels.data() + per_frame * static_cast<size_t>(f);
    for (int j = 0; j < joint_count; ++j) {
      if (!needed[j]) continue;
      const int first = offset[j];
      for (size_t k = 0; k < skeleton.joints[j].channels.size(); ++k) {
        const double v = row[first + k];
        if (std::isfinite(v)) continue;
        return Status::InvalidArgument(kPlace, "frame " + std::to_string(f) + ", joint " +
                                                   skeleton.joints[j].name + ": " +
                                                   (std::isnan(v) ? "NaN" : "inf"));
      }
    }
  }

  const Eigen::Index cols = kRotationColumnsPerJoint * static_cast<Eigen::Index>(joints.size());
  PoseMatrix out(frames, cols);
  std::pair<int, int> sides = FindHipPair(skeleton);
  if (sides.first < 0 || sides.second < 0) sides = FindShoulderPair(skeleton);
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  up[up_axis] = 1.0;
  std::vector<Eigen::Matrix3d> world(static_cast<size_t>(joint_count));
  // kTrunk: each joint's nearest proper ancestor with two or more children, or -1.
  std::vector<int> children(static_cast<size_t>(joint_count), 0);
  for (const Joint& joint : skeleton.joints) {
    if (joint.parent >= 0) ++children[joint.parent];
  }
  std::vector<int> trunk;
  for (int j : joints) {
    int a = skeleton.joints[j].parent;
    while (a >= 0 && children[a] < 2) a = skeleton.joints[a].parent;
    trunk.push_back(a);
  }
  for (Eigen::Index f = 0; f < frames; ++f) {
    const double* row = channels.data() + per_frame * static_cast<size_t>(f);
    float* dst = out.row(f).data();
    if (frame == RotationFrame::kLocal) {
      for (size_t k = 0; k < joints.size(); ++k) {
        const int j = joints[k];
        Write(ChannelRotation(skeleton.joints[j], row + offset[j]),
              dst + kRotationColumnsPerJoint * k);
      }
      continue;
    }
    for (int j = 0; j < joint_count; ++j) {
      if (!needed[j]) continue;
      const int parent = skeleton.joints[j].parent;
      const Eigen::Matrix3d local = ChannelRotation(skeleton.joints[j], row + offset[j]);
      world[j] = parent >= 0 ? Eigen::Matrix3d(world[parent] * local) : local;
    }
    if (frame == RotationFrame::kTrunk) {
      for (size_t k = 0; k < joints.size(); ++k) {
        const int t = trunk[k];
        const Eigen::Matrix3d& w = world[joints[k]];
        Write(t >= 0 ? Eigen::Matrix3d(world[t].transpose() * w) : w,
              dst + kRotationColumnsPerJoint * k);
      }
      continue;
    }
    const Eigen::Vector3d left = Left(positions, f, sides, up_axis);
    Eigen::Matrix3d heading;  // columns: forward, left, up in world coordinates
    heading.col(0) = left.cross(up);
    heading.col(1) = left;
    heading.col(2) = up;
    for (size_t k = 0; k < joints.size(); ++k) {
      Write(heading.transpose() * world[joints[k]], dst + kRotationColumnsPerJoint * k);
    }
  }
  return out;
}

}  // namespace mocapdb::engine
