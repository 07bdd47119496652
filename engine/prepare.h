// File: engine/prepare.h
//
// engine::Prepare: from a motion's joint world positions to what the scorers compare (house rule
// 10: validate once, then compute). It selects joints (joint_selection.h), normalises the poses
// (normalize.h), picks A-LTK keypoints (keypoints.h) and computes local features at them
// (local_features.h), and returns both the normalised pose sequence of every frame (DTW, AMSS)
// and the feature sequence at the keypoints (A-LTK). PrepareOptionsKey (prepare_options_key.h,
// included here) names a configuration as stable text, so an archive can store which
// configuration its prepared sequences were made with.
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(engine::Prepared p, engine::Prepare(motion,
//   engine::PrepareOptions{})); const engine::FeatureSequence& seq = engine::SequenceFor(p,
//   engine::Measure::kAltk);
//
// Stateless; every function is thread-safe.
#ifndef MOCAPDB_ENGINE_PREPARE_H_
#define MOCAPDB_ENGINE_PREPARE_H_

#include <string>
#include <string_view>
#include <vector>

#include "engine/canonical_skeleton.h"
#include "engine/feature_sequence.h"
#include "engine/gaps.h"
#include "engine/joint_rotations.h"
#include "engine/joint_selection.h"
#include "engine/keypoints.h"
#include "engine/local_features.h"
#include "engine/normalize.h"
#include "engine/prepare_options_key.h"
#include "engine/score.h"
#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// Upper bound of PrepareOptions::width: a wider window only repeats clamped end frames.
inline constexpr int kMaxFeatureWidth = 1000;

// What PrepareOptions::center subtracts. Persistent (stored in PrepareOptionsKey).
enum class CenterMode : int { kNone = 0, kMean = 1, kFirstFrame = 2 };

struct PrepareOptions {
  // Default: the measured best on the Bandai Namco clips (engine/README.md, Decisions):
  // root-relative positions of all joints, half the frames kept (one per slot of time), feature
  // (7) at t = 0, arm joints weighted 2, the root trajectory appended with weight 1.
  // PositionsPreset() is the plain version 1 default, PaperPreset() the paper's configuration.
  JointSelection joints;       // which joints (default: all joints of the file but End Sites)
  NormalizeOptions normalize;  // default: root-relative only (measured best)
  // Default: half the frames, one per equal slot of time (KeypointSpacing::kSlots): measured
  // better than rule 1's ranking over the whole clip and as good as every frame (engine/README.md,
  // Decisions). PositionsPreset keeps rule 1's ranking.
  KeypointOptions keypoints{.keep_fraction = 0.5, .spacing = KeypointSpacing::kSlots};
  // Local feature of A-LTK (paper: (7), the pose itself at t = 0; (8), (9) measured no better at
  // a higher cost: engine/README.md, Decisions).
  FeatureKind feature = FeatureKind::kPositions;
  // t, the half width of the local feature window, 0..kMaxFeatureWidth (paper: 0). Feature
  // dimension grows as (2t+1) D.
  int width = 0;

  // --- Pose row extensions (key version 2). Applied after normalisation, in this order, to the
  // pose rows that every measure sees (DTW and AMSS compare them, A-LTK's keypoints and local
  // features are taken from them). Each default reproduces version 1 (plain positions). ---
  // Multiplies the coordinates of the arm joints (JointGroup::kArms, shoulder to fingers) among
  // the selected ones, so hand gestures weigh more against the trunk and legs. 1 = unweighted;
  // must be finite and >= 0; no effect on a rig without arm joints. Cost: O(frames * D).
  // Default 2: measured best on the Bandai clips in both experiments (5 fixes more gesture
  // confusions in Experiment 1 but loses in Experiment 2; engine/README.md, Decisions); 1
  // reproduces version 1.
  double arm_weight = 2;
  // Subtract a reference pose of the motion itself from every position row (per dimension):
  // its mean pose (kMean) or its first frame (kFirstFrame), so the rows say how the body moves
  // away from its own posture (a performer's style: stance, hunch) rather than the posture.
  // Default kNone. Cost: O(frames * D).
  CenterMode center = CenterMode::kNone;
  // > 0: append the joint velocities, (v_i - v_{i-1}) * frame rate * velocity_weight (units/s;
  // frame 0 repeats frame 1's; 1 frame gives 0), of the (weighted, centred) position columns:
  // D more columns. 0 = none (default). Must be finite and >= 0. Cost: O(frames * D) and 2x the
  // scorers' distance cost.
  double velocity_weight = 0;
  // > 0: append the pelvis velocity in the body's own heading frame (RootVelocityInHeadingFrame:
  // forward, leftward and upward speed, units/s) times this weight: 3 more columns. This is the
  // root trajectory that root-relative positions drop (walk vs walk-back vs run). Needs a left
  // and right hip or shoulder joint. 0 = none (version 1). Must be finite and >= 0. Default 1:
  // measured best with arm_weight 2 (it fixes most run/walk confusions; engine/README.md).
  double trajectory_weight = 1;

  // --- Body-frame columns (key version 4; body_features.h). Each default reproduces version
  // 3. ---
  // Measured on the Bandai clips, none of them beats the default (engine/README.md, Decisions):
  // they stay as options so that those measurements can be repeated.
  // Turn the whole clip about the up axis so that its mean heading faces forward
  // (ClipHeadingRotated), before everything else. Default off (measured to hurt: the captures'
  // facing direction is informative, walk-right vs walk). Cost: O(frames * joints).
  bool clip_heading = false;
  // > 0: append the speeds of the head, wrists and ankles (EffectorSpeeds, units/s) times this
  // weight: 5 more columns. 0 = none. Must be finite and >= 0. Cost: O(frames).
  double speed_weight = 0;
  // > 0: append the wrists relative to the chest and the head relative to the pelvis in the
  // body's heading frame (HandsInBodyFrame) times this weight: 9 more columns. 0 = none.
  double hands_weight = 0;
  // > 0: append the wrist-wrist and wrist-head distances and the wrists' heights over the head
  // (BodyRelations) times this weight: 5 more columns. 0 = none.
  double relation_weight = 0;

  // --- Joint rotations (key version 5; joint_rotations.h). Each default reproduces version 4. ---
  // Measured on the Bandai clips (engine/README.md, Decisions): the hands' and head's rotations
  // raise Experiment 1 but lose queries in Experiment 2 with seed 2, so they stay off by default.
  // > 0: append the rotations of the `rotation_joints` that have rotation channels
  // (JointRotationColumns in `rotation_frame`, 6 unitless values per joint, each in [-1, 1])
  // times this weight, after every other column. Only a motion with rotation channels (BVH,
  // ASF/AMC) gets them: marker data (C3D, TRC, CSV), the Skeleton overload of Prepare without
  // channels, and `canonical` (the rigs' rest poses differ) leave them out, which gives another
  // joint layout (search::PreparationFor says "no joint rotations"). 0 = none. Must be finite and
  // >= 0. Cost: O(frames * joints) and 6 columns per joint for the scorers.
  double rotation_weight = 0;
  // Whose rotations: a group or names, as `joints` (default: all joints of the file).
  JointSelection rotation_joints;
  // Relative to the parent (kLocal), the world rotation in the body's heading frame (kHeading,
  // default) or relative to the trunk joint the limb hangs from (kTrunk).
  RotationFrame rotation_frame = RotationFrame::kHeading;

  // --- Mixed rigs (key version 3, issue 6). Each default reproduces version 2. ---
  // Compare on the canonical skeleton (canonical_skeleton.h): the positions of the 19 canonical
  // joints are picked first (MapToCanonical with rig_tables), then everything above applies to
  // that rig, whose joint names are the canonical names ("pelvis", "left_knee", ...), so
  // `joints.names` must use them. Motions of every mapped rig then compare with each other. A
  // skeleton that does not map completely gives NotFound naming the missing joints. Default off:
  // each motion is compared on its own rig's joints. Cost: O(frames * 57) more.
  bool canonical = false;
  // NaN gaps (marker data) in the joints used: filled by linear interpolation in time
  // (kInterpolate, default; gaps.h) or an error (kReject). For a motion without gaps both give
  // the same preparation, so version 2 keys read as kInterpolate. Cost: O(frames * D) when the
  // motion has gaps, one scan otherwise.
  GapFill gaps = GapFill::kInterpolate;
  // User rig tables (a --joint-map file) for `canonical`: tried before the built-in ones, or
  // overriding the built-in table of the same rig name (MergedRigTables). Default none.
  std::vector<RigTable> rig_tables;

  bool operator==(const PrepareOptions&) const = default;
};

// The paper's configuration: all joints, world coordinates (no normalisation), thresholds
// delta = 1.0 and epsilon = 0.1 (keep_fraction 0), rule 2 as the sentence, feature (7), t = 0,
// no pose row extensions.
PrepareOptions PaperPreset();

// The plain configuration that was the default before the measured one (key version 1's
// defaults): root-relative positions of all joints, half the frames kept, feature (7), t = 0,
// no pose row extensions.
PrepareOptions PositionsPreset();

// InvalidArgument for out-of-range options (normalize, keypoints, width, feature kind, a
// negative or non-finite weight).
Status ValidatePrepareOptions(const PrepareOptions& options);

// A motion prepared for comparison.
struct Prepared {
  // Normalised poses of every frame (DTW and AMSS compare these): 3 * joints.size() position
  // columns, then the extension columns PrepareOptions asks for (velocities, trajectory, body
  // frame, the joint rotations last).
  FeatureSequence poses;
  FeatureSequence features;  // A-LTK local features at the keypoints (A-LTK compares these)
  std::vector<int> joints;   // joint indices used, ascending
  // Names of the joints left out because no frame holds a value for them (dead markers; see
  // Prepare). Not stored with the sequences: empty after DecodePrepared.
  std::vector<std::string> left_out;
};

// The sequence a measure compares: features for kAltk, poses for kDtw and kAmss.
const FeatureSequence& SequenceFor(const Prepared& prepared, Measure measure);

// Prepares positions (frames x 3*joints of `skeleton`) recorded at `frame_rate_hz`.
// With options.canonical the skeleton is mapped first (NotFound from MapToCanonical for a rig
// that does not map completely) and everything below concerns the canonical skeleton.
// Errors, all InvalidArgument with place "prepare" (the Motion overload adds the motion's name):
// bad options; 0 frames; a frame rate <= 0 or not finite; positions whose shape does not match
// the skeleton; with kReject, NaN in a selected joint or in a joint normalisation uses (pelvis,
// hips), "frame 12, joint Head: NaN"; with kInterpolate, an explicitly named joint with no valid
// frame ("gaps: joint X has no valid frame ..."); inf in such a joint (either policy); face_forward
// without hips or shoulders; body_scale with zero height.
// NotFound from ResolveJoints; trajectory_weight > 0 or clip_heading without hips or shoulders
// (InvalidArgument); speed_weight, hands_weight or relation_weight > 0 on a rig without a
// complete canonical mapping (NotFound "body features: canonical skeleton: ..."). Edge cases: 1
// frame is valid and gives 1-row sequences. Frames: poses.frames = 0..n-1, features.frames = the
// keypoints, both in the motion's original frames; after resampling, in frames of the new rate
// (frame_rate_hz and source_frames of both sequences say which). Norms are computed. Cost: O(frames
// * D * (2t+1)). Stateless, thread-safe.
// Dead joints (issue 24): with kInterpolate and a joint group (no explicit names), on the rig's
// own joints (not canonical), joints with a coordinate missing in every frame
// (JointsWithoutValidFrame: markers a capture never saw) are left out before anything else, as
// if the rig did not have them; Prepared::left_out names them and Prepared::joints keeps the
// rig's indices. Rotation columns are then only kept when no dead joint has channels. When no
// joint is left: InvalidArgument "no joint has a valid frame (all N joints are gaps in every
// frame)".
// The Motion overload passes the motion's channels; the Skeleton overload without `channels`
// prepares as for a motion without rotation channels (no rotation columns). `channels` empty
// means the same; otherwise it must hold frames x skeleton.channel_count() values
// (InvalidArgument from JointRotationColumns when rotation columns are asked for).
Result<Prepared> Prepare(const Motion& motion, const PrepareOptions& options);
Result<Prepared> Prepare(const Skeleton& skeleton, const PoseMatrix& positions,
                         double frame_rate_hz, const PrepareOptions& options);
Result<Prepared> Prepare(const Skeleton& skeleton, const PoseMatrix& positions,
                         const std::vector<double>& channels, double frame_rate_hz,
                         const PrepareOptions& options);

// Whether Prepare with `options` appends rotation columns for a motion of `skeleton` that has
// its channels: rotation_weight > 0, not canonical, and a joint of rotation_joints with a
// rotation channel. Cost: as ResolveJoints.
bool HasRotationColumns(const Skeleton& skeleton, const PrepareOptions& options);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PREPARE_H_
