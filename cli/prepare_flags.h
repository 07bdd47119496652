// File: cli/prepare_flags.h
//
// The preparation flags every similarity command shares (compare now; query, eval and config
// later), as a plain struct that main.cc fills from CLI11 and ToPrepareOptions() validates.
// The mixed-rig flags (issue 6): --canonical, --gaps interpolate|reject and --joint-map FILE.json,
// a user rig table {"rig": "name", "joints": {"pelvis": "Hips", ...}} (or an array of them) read
// by ReadJointMapFile into PrepareOptions::rig_tables.
#ifndef MOCAPDB_CLI_PREPARE_FLAGS_H_
#define MOCAPDB_CLI_PREPARE_FLAGS_H_

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "engine/prepare.h"
#include "model/status.h"

namespace mocapdb::cli {

struct PrepareFlags {
  std::string preset;          // "" or "default" (measured best), "paper" or "positions"
  std::string joints;          // "all", "full", "upper", "lower", "arms", "legs" or "Name,Name,..."
  bool world = false;          // raw world coordinates (no root-relative)
  bool face_forward = false;   // rotate each frame to face +Z about the vertical axis
  bool body_scale = false;     // divide by body height
  double resample_hz = -1;     // < 0: keep the preset's; 0: the motion's own rate
  double keep_fraction = -1;   // < 0: keep the preset's; [0, 1]: kept fraction, 0 = thresholds
  double delta = -1;           // >= 0: absolute rule-1 threshold (sets keep_fraction to 0)
  double epsilon = -1;         // >= 0: absolute rule-2 threshold (sets keep_fraction to 0)
  bool literal_rule2 = false;  // the paper's printed rule-2 formula
  std::string keypoint_spacing;  // "", "slots" (default), "even" or "deviation" (rule 1's rank)
  std::string feature;           // "", "7"/"positions", "8"/"differences", "9"/"both"
  int width = -1;                // t; < 0: keep the preset's
  double arm_weight = -1;        // >= 0: weight of the arm joints' coordinates
  int center = -1;               // 0 none, 1 the clip's mean pose, 2 its first frame; < 0: preset's
  double velocity_weight = -1;   // >= 0: weight of appended joint velocities (0 = none)
  double trajectory_weight = -1;  // >= 0: weight of the appended root trajectory (0 = none)
  int clip_heading = -1;          // 0/1: turn each clip to face forward by its mean heading
  double speed_weight = -1;       // >= 0: weight of the head, wrist and ankle speeds (0 = none)
  double hands_weight = -1;       // >= 0: weight of the hands in the body's frame (0 = none)
  double relation_weight = -1;    // >= 0: weight of the hand distances and heights (0 = none)
  double rotation_weight = -1;    // >= 0: weight of the appended joint rotations (0 = none)
  std::string rotation_joints;    // "": the preset's; a group or "Name,Name,...", as `joints`
  std::string rotation_frame;     // "": the preset's; "local", "heading" or "trunk"
  bool canonical = false;         // compare on the canonical joints (cross-rig)
  std::string gaps;               // "", "interpolate" (default) or "reject"
  std::string joint_map;          // "" or a user rig table file (JSON); implies canonical
};

// User rig tables from JSON text: one object {"rig": "name", "joints": {"<canonical>": "<joint>",
// ...}} or an array of such objects. Canonical names are those of engine::CanonicalJointName
// ("pelvis", "left_knee", ...); a joint left out keeps the built-in table's entry when the rig
// name is a built-in one. Errors, InvalidArgument with place `source`: not JSON (with the parser's
// byte position), a table that is not an object, a missing or empty "rig", "joints" missing or not
// an object, an unknown canonical name, a joint name that is not a non-empty string.
// Cost: O(text). Thread-safe.
Result<std::vector<engine::RigTable>> ParseJointMap(std::string_view json_text,
                                                    std::string_view source);

// ReadFileBytes (IOError naming the path) and ParseJointMap with the path as the place.
Result<std::vector<engine::RigTable>> ReadJointMapFile(const std::filesystem::path& path);

// The engine options these flags describe. InvalidArgument naming the flag for a bad value;
// --joint-map reads its file (the errors of ReadJointMapFile, with "--joint-map" as context) and
// sets canonical.
Result<engine::PrepareOptions> ToPrepareOptions(const PrepareFlags& flags);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_PREPARE_FLAGS_H_
