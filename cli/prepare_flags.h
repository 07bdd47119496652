// File: cli/prepare_flags.h
//
// The preparation flags every similarity command shares (compare now; query, eval and config
// later), as a plain struct that main.cc fills from CLI11 and ToPrepareOptions() validates.
#ifndef MOCAPDB_CLI_PREPARE_FLAGS_H_
#define MOCAPDB_CLI_PREPARE_FLAGS_H_

#include <string>

#include "engine/prepare.h"
#include "importers/status.h"

namespace mocapdb::cli {

struct PrepareFlags {
  std::string preset;          // "" or "default" (measured best), "paper" or "positions"
  std::string joints;          // "all", "full", "upper", "lower", "arms", "legs" or "Name,Name,..."
  bool world = false;          // raw world coordinates (no root-relative)
  bool face_forward = false;   // rotate each frame to face +Z about the vertical axis
  bool body_scale = false;     // divide by body height
  double resample_hz = -1;     // < 0: keep the preset's; 0: the motion's own rate
  double keep_fraction = -1;   // < 0: keep the preset's; (0, 1]: keep about this fraction
  double delta = -1;           // >= 0: absolute rule-1 threshold (sets keep_fraction to 0)
  double epsilon = -1;         // >= 0: absolute rule-2 threshold (sets keep_fraction to 0)
  bool literal_rule2 = false;  // the paper's printed rule-2 formula
  std::string feature;         // "", "7"/"positions", "8"/"differences", "9"/"both"
  int width = -1;              // t; < 0: keep the preset's
  double arm_weight = -1;      // >= 0: weight of the arm joints' coordinates
  int center = -1;             // 0 none, 1 the clip's mean pose, 2 its first frame; < 0: preset's
  double velocity_weight = -1;    // >= 0: weight of appended joint velocities (0 = none)
  double trajectory_weight = -1;  // >= 0: weight of the appended root trajectory (0 = none)
};

// The engine options these flags describe. InvalidArgument naming the flag for a bad value.
Result<engine::PrepareOptions> ToPrepareOptions(const PrepareFlags& flags);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_PREPARE_FLAGS_H_
