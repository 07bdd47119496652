// Pose normalisation: see normalize.h for the steps and their order.
#include "engine/normalize.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/joint_selection.h"

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "normalize";
// Guards floor() against a source position that lands a rounding error below an integer.
constexpr double kPositionSlack = 1e-9;

// Height of the body in frame `row`: the extent along `up` of every body joint and End Site.
float BodyHeight(const Skeleton& skeleton, const Eigen::Ref<const PoseMatrix>& poses, int up) {
  std::vector<int> joints;
  Result<std::vector<int>> body =
      ResolveJoints(skeleton, JointSelection{JointGroup::kFullBody, {}});
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const bool in_body = !body.ok() || std::binary_search(body->begin(), body->end(), j) ||
                         skeleton.joints[j].end_site;
    if (in_body) joints.push_back(j);
  }
  float lo = INFINITY;
  float hi = -INFINITY;
  for (int j : joints) {
    const float v = poses(0, 3 * j + up);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  return hi - lo;
}

}  // namespace

Status CheckPositions(std::string_view place, const Skeleton& skeleton, const PoseMatrix& positions,
                      int up_axis) {
  if (up_axis < 0 || up_axis > 2) {
    return Status::InvalidArgument(
        place, "up_axis must be 0 (X), 1 (Y) or 2 (Z), not " + std::to_string(up_axis));
  }
  if (positions.cols() != 3 * skeleton.joint_count()) {
    return Status::InvalidArgument(
        place, "positions have " + std::to_string(positions.cols()) + " columns, the skeleton's " +
                   std::to_string(skeleton.joint_count()) + " joints need " +
                   std::to_string(3 * skeleton.joint_count()));
  }
  if (positions.rows() == 0) return Status::InvalidArgument(place, "the motion has 0 frames");
  return Status::Ok();
}

Status ValidateNormalizeOptions(const NormalizeOptions& options) {
  if (!std::isfinite(options.resample_hz) || options.resample_hz < 0) {
    return Status::InvalidArgument(kPlace, "resample_hz must be 0 or a positive rate, not " +
                                               std::to_string(options.resample_hz));
  }
  if (options.up_axis < 0 || options.up_axis > 2) {
    return Status::InvalidArgument(
        kPlace, "up_axis must be 0 (X), 1 (Y) or 2 (Z), not " + std::to_string(options.up_axis));
  }
  return Status::Ok();
}

Result<PoseMatrix> RootVelocityInHeadingFrame(const Skeleton& skeleton, const PoseMatrix& positions,
                                              double frame_rate_hz, int up_axis) {
  MOCAPDB_RETURN_IF_ERROR(CheckPositions(kPlace, skeleton, positions, up_axis));
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0) {
    return Status::InvalidArgument(
        kPlace, "frame rate must be positive, not " + std::to_string(frame_rate_hz) + " Hz");
  }
  std::pair<int, int> sides = FindHipPair(skeleton);
  if (sides.first < 0 || sides.second < 0) sides = FindShoulderPair(skeleton);
  if (sides.first < 0 || sides.second < 0) {
    return Status::InvalidArgument(
        kPlace, "the root trajectory needs a left and a right hip or shoulder joint");
  }
  const int pelvis = FindPelvis(skeleton, positions);
  const Eigen::Index frames = positions.rows();
  Eigen::Vector3f up = Eigen::Vector3f::Zero();
  up[up_axis] = 1.0f;
  PoseMatrix out = PoseMatrix::Zero(frames, 3);
  const float rate = static_cast<float>(frame_rate_hz);
  for (Eigen::Index f = 1; f < frames; ++f) {
    const Eigen::Vector3f v = rate * (positions.row(f).segment<3>(3 * pelvis) -
                                      positions.row(f - 1).segment<3>(3 * pelvis))
                                         .transpose();
    Eigen::Vector3f left = (positions.row(f).segment<3>(3 * sides.first) -
                            positions.row(f).segment<3>(3 * sides.second))
                               .transpose();
    left[up_axis] = 0;
    if (left.norm() > 0) {
      left.normalize();
    } else {
      left = Eigen::Vector3f::Zero();
      left[(up_axis + 2) % 3] = 1.0f;  // world axes: left = the axis that makes forward h1
    }
    const Eigen::Vector3f forward = left.cross(up);
    out(f, 0) = v.dot(forward);
    out(f, 1) = v.dot(left);
    out(f, 2) = v[up_axis];
  }
  if (frames > 1) out.row(0) = out.row(1);
  return out;
}

PoseMatrix Resampled(const Eigen::Ref<const PoseMatrix>& poses, double from_hz, double to_hz) {
  MOCAPDB_DCHECK(from_hz > 0 && to_hz > 0 && poses.rows() > 0, "Resampled: bad rates or no rows");
  const Eigen::Index n = poses.rows();
  const double step = from_hz / to_hz;
  const Eigen::Index m = static_cast<Eigen::Index>(std::floor((n - 1) / step + kPositionSlack)) + 1;
  PoseMatrix out(m, poses.cols());
  for (Eigen::Index k = 0; k < m; ++k) {
    const double s = k * step;
    const Eigen::Index i0 = static_cast<Eigen::Index>(std::floor(s + kPositionSlack));
    const double frac = s - i0;
    if (i0 >= n - 1 || std::abs(frac) <= kPositionSlack) {
      out.row(k) = poses.row(std::min(i0, n - 1));
    } else {
      const float w = static_cast<float>(frac);
      out.row(k) = (1.0f - w) * poses.row(i0) + w * poses.row(i0 + 1);
    }
  }
  return out;
}

Result<PoseMatrix> Normalize(const Skeleton& skeleton, const PoseMatrix& positions,
                             double frame_rate_hz, const std::vector<int>& joints,
                             const NormalizeOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateNormalizeOptions(options));
  const int joint_count = skeleton.joint_count();
  if (positions.cols() != 3 * joint_count) {
    return Status::InvalidArgument(kPlace, "positions have " + std::to_string(positions.cols()) +
                                               " columns, the skeleton's " +
                                               std::to_string(joint_count) + " joints need " +
                                               std::to_string(3 * joint_count));
  }
  if (positions.rows() == 0) return Status::InvalidArgument(kPlace, "the motion has 0 frames");
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0) {
    return Status::InvalidArgument(
        kPlace, "frame rate must be positive, not " + std::to_string(frame_rate_hz) + " Hz");
  }
  for (int j : joints) {
    if (j < 0 || j >= joint_count) {
      return Status::InvalidArgument(
          kPlace,
          "joint index " + std::to_string(j) + " is outside 0.." + std::to_string(joint_count - 1));
    }
  }

  PoseMatrix resampled;
  const bool resample = options.resample_hz > 0 && options.resample_hz != frame_rate_hz;
  if (resample) resampled = Resampled(positions, frame_rate_hz, options.resample_hz);
  const PoseMatrix& src = resample ? resampled : positions;

  const int up = options.up_axis;
  const int h1 = (up + 1) % 3;  // the axis the body faces after face_forward
  const int h2 = (up + 2) % 3;
  const int pelvis = FindPelvis(skeleton, positions);
  std::pair<int, int> sides{-1, -1};
  if (options.face_forward) {
    sides = FindHipPair(skeleton);
    if (sides.first < 0 || sides.second < 0) sides = FindShoulderPair(skeleton);
    if (sides.first < 0 || sides.second < 0) {
      return Status::InvalidArgument(kPlace,
                                     "face_forward needs a left and a right hip or shoulder joint");
    }
  }
  float scale = 1.0f;
  if (options.body_scale) {
    const float height = BodyHeight(skeleton, src, up);
    if (!std::isfinite(height) || height <= 0) {
      return Status::InvalidArgument(
          kPlace, "body_scale: the body's height in the first frame is " + std::to_string(height));
    }
    scale = 1.0f / height;
  }

  const Eigen::Index frames = src.rows();
  const int out_joints = static_cast<int>(joints.size());
  PoseMatrix out(frames, 3 * out_joints);
  Eigen::Vector3f up_vector = Eigen::Vector3f::Zero();
  up_vector[up] = 1.0f;
  for (Eigen::Index f = 0; f < frames; ++f) {
    const auto row = src.row(f);
    Eigen::Vector3f origin = Eigen::Vector3f::Zero();
    if (options.root_relative) origin = row.segment<3>(3 * pelvis).transpose();
    float c = 1.0f;
    float s = 0.0f;
    if (options.face_forward) {
      const Eigen::Vector3f across =
          (row.segment<3>(3 * sides.first) - row.segment<3>(3 * sides.second)).transpose();
      const Eigen::Vector3f forward = across.cross(up_vector);
      const double angle = std::atan2(forward[h2], forward[h1]);
      c = static_cast<float>(std::cos(angle));
      s = static_cast<float>(std::sin(angle));
    }
    for (int k = 0; k < out_joints; ++k) {
      Eigen::Vector3f p = row.segment<3>(3 * joints[k]).transpose() - origin;
      if (options.face_forward) {
        const float p1 = c * p[h1] + s * p[h2];
        const float p2 = -s * p[h1] + c * p[h2];
        p[h1] = p1;
        p[h2] = p2;
      }
      out.row(f).segment<3>(3 * k) = (scale * p).transpose();
    }
  }
  return out;
}

}  // namespace mocapdb::engine
