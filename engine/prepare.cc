// engine::Prepare, the presets and the validation of the options: see prepare.h. The options
// key (their text codec) is prepare_options_key.cc.
#include "engine/prepare.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>

#include "engine/body_features.h"

namespace mocapdb::engine {
namespace {

// The factor body_scale applies to coordinates: Normalize divides every coordinate by the body's
// height, so the ratio of the first frame's norms after and before is 1 / height (1 for a zero
// first frame).
Result<float> BodyScaleUnit(const Skeleton& skeleton, const PoseMatrix& positions, double rate_hz,
                            int up_axis) {
  NormalizeOptions only_scale;
  only_scale.root_relative = false;
  only_scale.body_scale = true;
  only_scale.up_axis = up_axis;
  std::vector<int> all(static_cast<size_t>(skeleton.joint_count()));
  for (size_t j = 0; j < all.size(); ++j) all[j] = static_cast<int>(j);
  const PoseMatrix first = positions.topRows(1);
  MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix scaled, Normalize(skeleton, first, rate_hz, all, only_scale));
  const float before = first.norm();
  return before > 0 ? scaled.norm() / before : 1.0f;
}

constexpr char kPlace[] = "prepare";

// Shortest text that reads back exactly (as PrepareOptionsKey writes numbers).
std::string FormatDouble(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, end) : std::string("nan");
}

// ----- validation -----

Status CheckFinite(const Skeleton& skeleton, const PoseMatrix& positions,
                   const std::vector<int>& joints) {
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    for (int j : joints) {
      for (int a = 0; a < 3; ++a) {
        const float v = positions(f, 3 * j + a);
        if (std::isfinite(v)) continue;
        return Status::InvalidArgument(kPlace, "frame " + std::to_string(f) + ", joint " +
                                                   skeleton.joints[j].name + ": " +
                                                   (std::isnan(v) ? "NaN" : "inf"));
      }
    }
  }
  return Status::Ok();
}

FeatureSequence SequenceAt(FeatureMatrix rows, std::vector<int> frames, int source_frames,
                           double frame_rate_hz) {
  FeatureSequence seq;
  seq.features = std::move(rows);
  seq.frames = std::move(frames);
  seq.source_frames = source_frames;
  seq.frame_rate_hz = frame_rate_hz;
  ComputeNorms(&seq);
  return seq;
}

bool WeightOk(double w) { return std::isfinite(w) && w >= 0; }

// Appends the extension columns of `options` to the normalised `poses` (see PrepareOptions).
Result<PoseMatrix> Extend(const Skeleton& skeleton, const PoseMatrix& positions, double rate_hz,
                          const std::vector<int>& joints, const PrepareOptions& options,
                          PoseMatrix poses) {
  if (options.arm_weight != 1) {
    Result<std::vector<int>> arms = ResolveJoints(skeleton, JointSelection{JointGroup::kArms, {}});
    if (arms.ok()) {
      const float w = static_cast<float>(options.arm_weight);
      for (size_t k = 0; k < joints.size(); ++k) {
        if (std::binary_search(arms->begin(), arms->end(), joints[k])) {
          poses.middleCols(3 * static_cast<Eigen::Index>(k), 3) *= w;
        }
      }
    }
  }
  if (options.center == CenterMode::kMean) {
    poses.rowwise() -= poses.colwise().mean();
  } else if (options.center == CenterMode::kFirstFrame && poses.rows() > 0) {
    poses.rowwise() -= Eigen::RowVectorXf(poses.row(0));
  }
  const Eigen::Index frames = poses.rows();
  const Eigen::Index d = poses.cols();
  const Eigen::Index extra = (options.velocity_weight > 0 ? d : 0) +
                             (options.trajectory_weight > 0 ? 3 : 0) +
                             (options.speed_weight > 0 ? kEffectorSpeedColumns : 0) +
                             (options.hands_weight > 0 ? kHandsInBodyFrameColumns : 0) +
                             (options.relation_weight > 0 ? kBodyRelationColumns : 0);
  if (extra == 0) return poses;
  PoseMatrix out(frames, d + extra);
  out.leftCols(d) = poses;
  Eigen::Index col = d;
  if (options.velocity_weight > 0) {
    const float w = static_cast<float>(options.velocity_weight * rate_hz);
    auto v = out.middleCols(col, d);
    v.row(0).setZero();
    if (frames > 1) {
      v.bottomRows(frames - 1) = w * (poses.bottomRows(frames - 1) - poses.topRows(frames - 1));
      v.row(0) = v.row(1);
    }
    col += d;
  }
  if (options.trajectory_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(
        PoseMatrix root,
        RootVelocityInHeadingFrame(skeleton, positions, rate_hz, options.normalize.up_axis));
    float scale = static_cast<float>(options.trajectory_weight);
    if (options.normalize.body_scale) {
      MOCAPDB_ASSIGN_OR_RETURN(
          const float unit, BodyScaleUnit(skeleton, positions, rate_hz, options.normalize.up_axis));
      scale *= unit;
    }
    out.middleCols(col, 3) = scale * root;
    col += 3;
  }
  // The body-frame columns, in the positions' units (times 1 / height with body_scale).
  float unit = 1.0f;
  if (options.normalize.body_scale &&
      (options.speed_weight > 0 || options.hands_weight > 0 || options.relation_weight > 0)) {
    MOCAPDB_ASSIGN_OR_RETURN(
        unit, BodyScaleUnit(skeleton, positions, rate_hz, options.normalize.up_axis));
  }
  const int up = options.normalize.up_axis;
  if (options.speed_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix v, EffectorSpeeds(skeleton, positions, rate_hz, up));
    out.middleCols(col, v.cols()) = static_cast<float>(options.speed_weight) * unit * v;
    col += v.cols();
  }
  if (options.hands_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix v, HandsInBodyFrame(skeleton, positions, up));
    out.middleCols(col, v.cols()) = static_cast<float>(options.hands_weight) * unit * v;
    col += v.cols();
  }
  if (options.relation_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix v, BodyRelations(skeleton, positions, up));
    out.middleCols(col, v.cols()) = static_cast<float>(options.relation_weight) * unit * v;
    col += v.cols();
  }
  return out;
}

// The rig without the joints `dead` (ascending): parents re-pointed to the nearest kept
// ancestor, positions without their columns, and `kept` the original index of each kept joint.
struct LiveRig {
  Skeleton skeleton;
  PoseMatrix positions;
  std::vector<int> kept;
};
LiveRig WithoutJoints(const Skeleton& skeleton, const PoseMatrix& positions,
                      const std::vector<int>& dead) {
  LiveRig out;
  std::vector<int> new_index(skeleton.joint_count(), -1);
  for (int j = 0, d = 0; j < skeleton.joint_count(); ++j) {
    if (d < static_cast<int>(dead.size()) && dead[d] == j) {
      ++d;
      continue;
    }
    new_index[j] = static_cast<int>(out.kept.size());
    out.kept.push_back(j);
  }
  for (int j : out.kept) {
    Joint joint = skeleton.joints[j];
    int parent = joint.parent;
    while (parent >= 0 && new_index[parent] < 0) parent = skeleton.joints[parent].parent;
    joint.parent = parent >= 0 ? new_index[parent] : -1;
    out.skeleton.joints.push_back(std::move(joint));
  }
  out.positions.resize(positions.rows(), 3 * static_cast<Eigen::Index>(out.kept.size()));
  for (size_t k = 0; k < out.kept.size(); ++k) {
    out.positions.middleCols(3 * k, 3) = positions.middleCols(3 * out.kept[k], 3);
  }
  return out;
}

}  // namespace

PrepareOptions PositionsPreset() {
  PrepareOptions o;
  o.joints = JointSelection{};
  o.normalize = NormalizeOptions{};
  o.normalize.root_relative = true;
  o.keypoints = KeypointOptions{};
  o.keypoints.keep_fraction = 0.5;
  o.keypoints.spacing = KeypointSpacing::kDeviation;
  o.feature = FeatureKind::kPositions;
  o.width = 0;
  o.arm_weight = 1;
  o.center = CenterMode::kNone;
  o.velocity_weight = 0;
  o.trajectory_weight = 0;
  o.clip_heading = false;
  o.speed_weight = 0;
  o.hands_weight = 0;
  o.relation_weight = 0;
  o.rotation_weight = 0;
  return o;
}

PrepareOptions PaperPreset() {
  PrepareOptions o;
  o.joints = JointSelection{};
  o.normalize.root_relative = false;
  o.normalize.face_forward = false;
  o.normalize.body_scale = false;
  o.normalize.resample_hz = 0;
  o.keypoints.delta = 1.0;
  o.keypoints.epsilon = 0.1;
  o.keypoints.keep_fraction = 0;
  o.keypoints.literal_rule2 = false;
  o.keypoints.spacing = KeypointSpacing::kDeviation;
  o.feature = FeatureKind::kPositions;
  o.width = 0;
  o.arm_weight = 1;
  o.center = CenterMode::kNone;
  o.velocity_weight = 0;
  o.trajectory_weight = 0;
  o.clip_heading = false;
  o.speed_weight = 0;
  o.hands_weight = 0;
  o.relation_weight = 0;
  o.rotation_weight = 0;
  return o;
}

Status ValidatePrepareOptions(const PrepareOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateNormalizeOptions(options.normalize));
  MOCAPDB_RETURN_IF_ERROR(ValidateKeypointOptions(options.keypoints));
  const int kind = static_cast<int>(options.feature);
  if (kind < static_cast<int>(FeatureKind::kPositions) ||
      kind > static_cast<int>(FeatureKind::kBoth)) {
    return Status::InvalidArgument(kPlace, "unknown feature kind " + std::to_string(kind));
  }
  if (options.width < 0 || options.width > kMaxFeatureWidth) {
    return Status::InvalidArgument(kPlace, "width must be in 0.." +
                                               std::to_string(kMaxFeatureWidth) + ", not " +
                                               std::to_string(options.width));
  }
  const int gaps = static_cast<int>(options.gaps);
  if (gaps < 0 || gaps > 1) {
    return Status::InvalidArgument(kPlace, "unknown gap policy " + std::to_string(gaps));
  }
  const int center = static_cast<int>(options.center);
  if (center < 0 || center > 2) {
    return Status::InvalidArgument(kPlace, "unknown center mode " + std::to_string(center));
  }
  const int rotation_frame = static_cast<int>(options.rotation_frame);
  if (rotation_frame < 0 || rotation_frame > 2) {
    return Status::InvalidArgument(kPlace,
                                   "unknown rotation frame " + std::to_string(rotation_frame));
  }
  const std::pair<const char*, double> weights[] = {
      {"arm_weight", options.arm_weight},
      {"velocity_weight", options.velocity_weight},
      {"trajectory_weight", options.trajectory_weight},
      {"speed_weight", options.speed_weight},
      {"hands_weight", options.hands_weight},
      {"relation_weight", options.relation_weight},
      {"rotation_weight", options.rotation_weight}};
  for (const auto& [name, w] : weights) {
    if (!WeightOk(w)) {
      return Status::InvalidArgument(
          kPlace, std::string(name) + " must be finite and >= 0, not " + FormatDouble(w));
    }
  }
  return Status::Ok();
}

const FeatureSequence& SequenceFor(const Prepared& prepared, Measure measure) {
  return measure == Measure::kAltk ? prepared.features : prepared.poses;
}

Result<Prepared> Prepare(const Motion& motion, const PrepareOptions& options) {
  if (motion.positions.rows() != motion.frame_count) {
    return Status::InvalidArgument(
               kPlace, "positions have " + std::to_string(motion.positions.rows()) + " rows for " +
                           std::to_string(motion.frame_count) + " frames")
        .WithContext(motion.name);
  }
  Result<Prepared> out =
      Prepare(motion.skeleton, motion.positions, motion.channels, motion.frame_rate_hz, options);
  if (!out.ok() && !motion.name.empty()) return out.status().WithContext(motion.name);
  return out;
}

bool HasRotationColumns(const Skeleton& skeleton, const PrepareOptions& options) {
  if (options.rotation_weight <= 0 || options.canonical) return false;
  Result<std::vector<int>> joints = ResolveJoints(skeleton, options.rotation_joints);
  return joints.ok() && !RotatedJoints(skeleton, *joints).empty();
}

Result<Prepared> Prepare(const Skeleton& skeleton, const PoseMatrix& positions,
                         double frame_rate_hz, const PrepareOptions& options) {
  static const std::vector<double> kNoChannels;
  return Prepare(skeleton, positions, kNoChannels, frame_rate_hz, options);
}

Result<Prepared> Prepare(const Skeleton& rig_skeleton, const PoseMatrix& rig_positions,
                         const std::vector<double>& channels, double frame_rate_hz,
                         const PrepareOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidatePrepareOptions(options));
  if (rig_positions.cols() != 3 * rig_skeleton.joint_count()) {
    return Status::InvalidArgument(
        kPlace, "positions have " + std::to_string(rig_positions.cols()) +
                    " columns, the skeleton's " + std::to_string(rig_skeleton.joint_count()) +
                    " joints need " + std::to_string(3 * rig_skeleton.joint_count()));
  }
  // Dead joints (markers the capture never saw) are left out: see prepare.h.
  if (options.gaps == GapFill::kInterpolate && options.joints.names.empty() && !options.canonical) {
    const std::vector<int> dead = JointsWithoutValidFrame(rig_positions);
    if (!dead.empty()) {
      if (static_cast<int>(dead.size()) == rig_skeleton.joint_count()) {
        return Status::InvalidArgument(kPlace, "no joint has a valid frame (all " +
                                                   std::to_string(dead.size()) +
                                                   " joints are gaps in every frame)");
      }
      const LiveRig live = WithoutJoints(rig_skeleton, rig_positions, dead);
      const bool dead_channels = std::any_of(dead.begin(), dead.end(), [&](int j) {
        return !rig_skeleton.joints[j].channels.empty();
      });
      static const std::vector<double> kNoChannels;
      MOCAPDB_ASSIGN_OR_RETURN(
          Prepared out, Prepare(live.skeleton, live.positions,
                                dead_channels ? kNoChannels : channels, frame_rate_hz, options));
      for (int& j : out.joints) j = live.kept[j];
      for (int j : dead) out.left_out.push_back(rig_skeleton.joints[j].name);
      return out;
    }
  }
  // The canonical rig replaces the motion's own one before anything else looks at it.
  PoseMatrix canonical_positions;
  if (options.canonical) {
    Result<CanonicalMapping> mapping = MapToCanonical(rig_skeleton, options.rig_tables);
    if (!mapping.ok()) return mapping.status().WithContext(kPlace);
    canonical_positions = CanonicalPositions(rig_positions, *mapping);
  }
  const Skeleton& skeleton = options.canonical ? CanonicalSkeleton() : rig_skeleton;
  const PoseMatrix* input = options.canonical ? &canonical_positions : &rig_positions;
  const int joint_count = skeleton.joint_count();
  if (input->rows() == 0) return Status::InvalidArgument(kPlace, "the motion has 0 frames");
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0) {
    return Status::InvalidArgument(
        kPlace, "frame rate must be positive, not " + std::to_string(frame_rate_hz) + " Hz");
  }
  MOCAPDB_DCHECK(input->cols() == 3 * joint_count, "Prepare: positions do not match");
  Prepared out;
  MOCAPDB_ASSIGN_OR_RETURN(out.joints, ResolveJoints(skeleton, options.joints));
  // The joints whose rotations are appended (none without channels or rotation channels).
  std::vector<int> rotated;
  if (options.rotation_weight > 0 && !options.canonical && !channels.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int> listed,
                             ResolveJoints(skeleton, options.rotation_joints));
    rotated = RotatedJoints(skeleton, listed);
  }

  // Every joint whose values reach the output: the selected ones and those normalisation uses.
  std::vector<int> used = out.joints;
  if (options.normalize.root_relative) used.push_back(FindPelvis(skeleton, *input));
  const bool heading_rotations =
      !rotated.empty() && options.rotation_frame == RotationFrame::kHeading;
  if (options.normalize.face_forward || options.trajectory_weight > 0 || heading_rotations) {
    if (options.trajectory_weight > 0) used.push_back(FindPelvis(skeleton, *input));
    for (const auto& [l, r] : {FindHipPair(skeleton), FindShoulderPair(skeleton)}) {
      if (l >= 0) used.push_back(l);
      if (r >= 0) used.push_back(r);
    }
  }
  if (options.clip_heading || options.speed_weight > 0 || options.hands_weight > 0 ||
      options.relation_weight > 0) {
    const std::vector<int> body = BodyFeatureJoints(skeleton);
    used.insert(used.end(), body.begin(), body.end());
    if (options.clip_heading) used.push_back(FindPelvis(skeleton, *input));
  }
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  PoseMatrix filled;
  if (options.gaps == GapFill::kInterpolate && HasGaps(*input, used)) {
    filled = *input;
    Result<int> count = FillGaps(skeleton, used, &filled);
    if (!count.ok()) return count.status().WithContext(kPlace);
    input = &filled;
  }
  MOCAPDB_RETURN_IF_ERROR(CheckFinite(skeleton, *input, used));
  // The rotations, from the motion's own channels at its own rate (the heading from the
  // positions before clip_heading turns them, as the channels are).
  PoseMatrix rotations;
  if (!rotated.empty()) {
    Result<PoseMatrix> r = JointRotationColumns(skeleton, channels, *input, rotated,
                                                options.rotation_frame, options.normalize.up_axis);
    if (!r.ok()) return r.status().WithContext(kPlace);
    rotations = std::move(r).value();
    rotations *= static_cast<float>(options.rotation_weight);
  }
  PoseMatrix turned;
  if (options.clip_heading) {
    Result<PoseMatrix> r = ClipHeadingRotated(skeleton, *input, options.normalize.up_axis);
    if (!r.ok()) return r.status().WithContext(kPlace);
    turned = std::move(r).value();
    input = &turned;
  }
  const PoseMatrix& positions = *input;

  // Resample first (Normalize would do it too), so the extensions see the same frames.
  const double rate_hz =
      options.normalize.resample_hz > 0 ? options.normalize.resample_hz : frame_rate_hz;
  PoseMatrix resampled;
  const bool resample = rate_hz != frame_rate_hz;
  if (resample) resampled = Resampled(positions, frame_rate_hz, rate_hz);
  const PoseMatrix& src = resample ? resampled : positions;
  NormalizeOptions normalize = options.normalize;
  normalize.resample_hz = 0;
  Result<PoseMatrix> normalized = Normalize(skeleton, src, rate_hz, out.joints, normalize);
  if (!normalized.ok()) return normalized.status().WithContext(kPlace);
  Result<PoseMatrix> extended =
      Extend(skeleton, src, rate_hz, out.joints, options, std::move(normalized).value());
  if (!extended.ok()) return extended.status().WithContext(kPlace);
  PoseMatrix poses = std::move(extended).value();
  if (rotations.cols() > 0) {
    if (resample) rotations = Resampled(rotations, frame_rate_hz, rate_hz);
    PoseMatrix with(poses.rows(), poses.cols() + rotations.cols());
    with << poses, rotations;
    poses = std::move(with);
  }

  const int frames = static_cast<int>(poses.rows());
  std::vector<int> keypoints = SelectKeypoints(poses, options.keypoints);
  FeatureMatrix features = LocalFeatures(poses, keypoints, options.feature, options.width);
  out.features = SequenceAt(std::move(features), std::move(keypoints), frames, rate_hz);
  out.poses = MakeSequence(std::move(poses), rate_hz);
  return out;
}

}  // namespace mocapdb::engine
