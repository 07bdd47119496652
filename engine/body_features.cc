// Body-frame columns: see body_features.h.
#include "engine/body_features.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "engine/canonical_skeleton.h"
#include "engine/joint_selection.h"
#include "engine/normalize.h"

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "body features";

Status CheckInput(const Skeleton& skeleton, const PoseMatrix& positions, int up_axis) {
  return CheckPositions(kPlace, skeleton, positions, up_axis);
}

Result<std::pair<int, int>> Sides(const Skeleton& skeleton) {
  std::pair<int, int> sides = FindHipPair(skeleton);
  if (sides.first < 0 || sides.second < 0) sides = FindShoulderPair(skeleton);
  if (sides.first < 0 || sides.second < 0) {
    return Status::InvalidArgument(kPlace, "needs a left and a right hip or shoulder joint");
  }
  return sides;
}

// Skeleton joint index per canonical joint.
Result<std::array<int, kCanonicalJointCount>> CanonicalJoints(const Skeleton& skeleton) {
  std::array<int, kCanonicalJointCount> out{};
  bool canonical = true;
  for (int k = 0; k < kCanonicalJointCount && canonical; ++k) {
    out[k] = skeleton.FindJoint(CanonicalJointName(static_cast<CanonicalJoint>(k)));
    canonical = out[k] >= 0;
  }
  if (canonical) return out;
  Result<CanonicalMapping> mapping = MapToCanonical(skeleton);
  if (!mapping.ok()) return mapping.status().WithContext(kPlace);
  return mapping->joints;
}

Eigen::Vector3f At(const PoseMatrix& positions, Eigen::Index f, int joint) {
  return positions.row(f).segment<3>(3 * joint).transpose();
}

// Unit horizontal left vector of frame f (world h2 axis when the hips are vertical).
Eigen::Vector3f Left(const PoseMatrix& positions, Eigen::Index f, std::pair<int, int> sides,
                     int up) {
  Eigen::Vector3f left = At(positions, f, sides.first) - At(positions, f, sides.second);
  left[up] = 0;
  if (left.norm() > 0) return left.normalized();
  left.setZero();
  left[(up + 2) % 3] = 1.0f;
  return left;
}

}  // namespace

std::vector<int> BodyFeatureJoints(const Skeleton& skeleton) {
  std::vector<int> out;
  for (const auto& [l, r] : {FindHipPair(skeleton), FindShoulderPair(skeleton)}) {
    if (l >= 0) out.push_back(l);
    if (r >= 0) out.push_back(r);
  }
  Result<std::array<int, kCanonicalJointCount>> joints = CanonicalJoints(skeleton);
  if (joints.ok()) out.insert(out.end(), joints->begin(), joints->end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

Result<PoseMatrix> ClipHeadingRotated(const Skeleton& skeleton, const PoseMatrix& positions,
                                      int up_axis) {
  MOCAPDB_RETURN_IF_ERROR(CheckInput(skeleton, positions, up_axis));
  MOCAPDB_ASSIGN_OR_RETURN(const auto sides, Sides(skeleton));
  const int h1 = (up_axis + 1) % 3;
  const int h2 = (up_axis + 2) % 3;
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (Eigen::Index f = 0; f < positions.rows(); ++f) mean += Left(positions, f, sides, up_axis);
  if (mean.norm() <= 0) return positions;
  // Turn by the angle that takes `mean` onto +h2: (c, s) rotates (h1, h2) coordinates.
  const double angle = std::atan2(mean[h1], mean[h2]);
  const float c = static_cast<float>(std::cos(angle));
  const float s = static_cast<float>(std::sin(angle));
  const int pelvis = FindPelvis(skeleton, positions);
  const Eigen::Vector3f origin = At(positions, 0, pelvis);
  PoseMatrix out = positions;
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    for (int j = 0; j < skeleton.joint_count(); ++j) {
      const float p1 = positions(f, 3 * j + h1) - origin[h1];
      const float p2 = positions(f, 3 * j + h2) - origin[h2];
      out(f, 3 * j + h1) = origin[h1] + c * p1 - s * p2;
      out(f, 3 * j + h2) = origin[h2] + s * p1 + c * p2;
    }
  }
  return out;
}

Result<PoseMatrix> EffectorSpeeds(const Skeleton& skeleton, const PoseMatrix& positions,
                                  double frame_rate_hz, int up_axis) {
  MOCAPDB_RETURN_IF_ERROR(CheckInput(skeleton, positions, up_axis));
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0) {
    return Status::InvalidArgument(
        kPlace, "frame rate must be positive, not " + std::to_string(frame_rate_hz) + " Hz");
  }
  MOCAPDB_ASSIGN_OR_RETURN(const auto joints, CanonicalJoints(skeleton));
  const CanonicalJoint effectors[kEffectorSpeedColumns] = {
      CanonicalJoint::kHead, CanonicalJoint::kLeftWrist, CanonicalJoint::kRightWrist,
      CanonicalJoint::kLeftAnkle, CanonicalJoint::kRightAnkle};
  const Eigen::Index frames = positions.rows();
  PoseMatrix out = PoseMatrix::Zero(frames, kEffectorSpeedColumns);
  const float rate = static_cast<float>(frame_rate_hz);
  for (Eigen::Index f = 1; f < frames; ++f) {
    for (int k = 0; k < kEffectorSpeedColumns; ++k) {
      const int j = joints[static_cast<int>(effectors[k])];
      out(f, k) = rate * (At(positions, f, j) - At(positions, f - 1, j)).norm();
    }
  }
  if (frames > 1) out.row(0) = out.row(1);
  return out;
}

Result<PoseMatrix> HandsInBodyFrame(const Skeleton& skeleton, const PoseMatrix& positions,
                                    int up_axis) {
  MOCAPDB_RETURN_IF_ERROR(CheckInput(skeleton, positions, up_axis));
  MOCAPDB_ASSIGN_OR_RETURN(const auto sides, Sides(skeleton));
  MOCAPDB_ASSIGN_OR_RETURN(const auto joints, CanonicalJoints(skeleton));
  const auto J = [&joints](CanonicalJoint k) { return joints[static_cast<int>(k)]; };
  const std::pair<int, int> pairs[3] = {{J(CanonicalJoint::kLeftWrist), J(CanonicalJoint::kChest)},
                                        {J(CanonicalJoint::kRightWrist), J(CanonicalJoint::kChest)},
                                        {J(CanonicalJoint::kHead), J(CanonicalJoint::kPelvis)}};
  Eigen::Vector3f up = Eigen::Vector3f::Zero();
  up[up_axis] = 1.0f;
  const Eigen::Index frames = positions.rows();
  PoseMatrix out(frames, kHandsInBodyFrameColumns);
  for (Eigen::Index f = 0; f < frames; ++f) {
    const Eigen::Vector3f left = Left(positions, f, sides, up_axis);
    const Eigen::Vector3f forward = left.cross(up);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f d =
          At(positions, f, pairs[k].first) - At(positions, f, pairs[k].second);
      out(f, 3 * k) = d.dot(forward);
      out(f, 3 * k + 1) = d.dot(left);
      out(f, 3 * k + 2) = d[up_axis];
    }
  }
  return out;
}

Result<PoseMatrix> BodyRelations(const Skeleton& skeleton, const PoseMatrix& positions,
                                 int up_axis) {
  MOCAPDB_RETURN_IF_ERROR(CheckInput(skeleton, positions, up_axis));
  MOCAPDB_ASSIGN_OR_RETURN(const auto joints, CanonicalJoints(skeleton));
  const int lw = joints[static_cast<int>(CanonicalJoint::kLeftWrist)];
  const int rw = joints[static_cast<int>(CanonicalJoint::kRightWrist)];
  const int head = joints[static_cast<int>(CanonicalJoint::kHead)];
  const Eigen::Index frames = positions.rows();
  PoseMatrix out(frames, kBodyRelationColumns);
  for (Eigen::Index f = 0; f < frames; ++f) {
    const Eigen::Vector3f l = At(positions, f, lw);
    const Eigen::Vector3f r = At(positions, f, rw);
    const Eigen::Vector3f h = At(positions, f, head);
    out(f, 0) = (l - r).norm();
    out(f, 1) = (l - h).norm();
    out(f, 2) = (r - h).norm();
    out(f, 3) = l[up_axis] - h[up_axis];
    out(f, 4) = r[up_axis] - h[up_axis];
  }
  return out;
}

}  // namespace mocapdb::engine
