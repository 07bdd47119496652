// File: engine/prepare.h
//
// engine::Prepare: from a motion's joint world positions to what the scorers compare (house rule
// 10: validate once, then compute). It selects joints (joint_selection.h), normalises the poses
// (normalize.h), picks A-LTK keypoints (keypoints.h) and computes local features at them
// (local_features.h), and returns both the normalised pose sequence of every frame (DTW, AMSS)
// and the feature sequence at the keypoints (A-LTK). PrepareOptionsKey names a configuration as
// stable text, so an archive can store which configuration its prepared sequences were made with.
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

#include "engine/feature_sequence.h"
#include "engine/joint_selection.h"
#include "engine/keypoints.h"
#include "engine/local_features.h"
#include "engine/normalize.h"
#include "engine/score.h"
#include "importers/motion.h"
#include "importers/status.h"

namespace mocapdb::engine {

// Upper bound of PrepareOptions::width: a wider window only repeats clamped end frames.
inline constexpr int kMaxFeatureWidth = 1000;

struct PrepareOptions {
  JointSelection joints;       // which joints (default: all joints of the file but End Sites)
  NormalizeOptions normalize;  // default: root-relative only (measured best)
  KeypointOptions keypoints;   // default: keep half the frames
  // Local feature of A-LTK (paper: (7), the pose itself at t = 0; (8), (9) measured no better at
  // 3-10x the cost).
  FeatureKind feature = FeatureKind::kPositions;
  // t, the half width of the local feature window, 0..kMaxFeatureWidth (paper: 0). Feature
  // dimension grows as (2t+1) D.
  int width = 0;

  bool operator==(const PrepareOptions&) const = default;
};

// The paper's configuration: all joints, world coordinates (no normalisation), thresholds
// delta = 1.0 and epsilon = 0.1 (keep_fraction 0), rule 2 as the sentence, feature (7), t = 0.
PrepareOptions PaperPreset();

// Canonical, stable text of `options`, e.g.
// "version=1;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;resample_hz=0;
// up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;feature=7;width=0" (one line).
// Equal options give equal text; numbers use the shortest text that reads back exactly; joint
// names are joined by ',' with '%', ',', ';', '=' and control bytes percent-encoded. Persistent:
// stored in archives, so fields are only ever added (with a new version).
std::string PrepareOptionsKey(const PrepareOptions& options);

// The inverse of PrepareOptionsKey: ParsePrepareOptionsKey(PrepareOptionsKey(o)) == o. Every
// field must appear exactly once. InvalidArgument "prepare options key: ..." naming the field
// for a missing, repeated or unknown field, a bad value or an unsupported version.
Result<PrepareOptions> ParsePrepareOptionsKey(std::string_view key);

// InvalidArgument for out-of-range options (normalize, keypoints, width, feature kind).
Status ValidatePrepareOptions(const PrepareOptions& options);

// A motion prepared for comparison.
struct Prepared {
  FeatureSequence poses;     // normalised poses of every frame (DTW and AMSS compare these)
  FeatureSequence features;  // A-LTK local features at the keypoints (A-LTK compares these)
  std::vector<int> joints;   // joint indices used, ascending
};

// The sequence a measure compares: features for kAltk, poses for kDtw and kAmss.
const FeatureSequence& SequenceFor(const Prepared& prepared, Measure measure);

// Prepares positions (frames x 3*joints of `skeleton`) recorded at `frame_rate_hz`.
// Errors, all InvalidArgument with place "prepare" (the Motion overload adds the motion's name):
// bad options; 0 frames; a frame rate <= 0 or not finite; positions whose shape does not match
// the skeleton; NaN/inf in a selected joint or in a joint normalisation uses (pelvis, hips),
// "frame 12, joint Head: NaN"; face_forward without hips or shoulders; body_scale with zero height.
// NotFound from ResolveJoints. Edge cases: 1 frame is valid and gives 1-row sequences.
// Frames: poses.frames = 0..n-1, features.frames = the keypoints, both in the motion's original
// frames; after resampling, in frames of the new rate (frame_rate_hz and source_frames of both
// sequences say which). Norms are computed. Cost: O(frames * D * (2t+1)). Stateless, thread-safe.
Result<Prepared> Prepare(const Motion& motion, const PrepareOptions& options);
Result<Prepared> Prepare(const Skeleton& skeleton, const PoseMatrix& positions,
                         double frame_rate_hz, const PrepareOptions& options);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PREPARE_H_
