// File: cli/sweep.h
//
// `eval --sweep FILE`: a JSON array of configurations, each an object of preparation options
// named as the preparation flags are, without the dashes and with '_' (or '-') between words:
// {"name": "arm5", "arm_weight": 5, "trajectory_weight": 2}. "name" (a non-empty string,
// unique in the file) is required. Each configuration starts from the command line's
// preparation flags and sets the options it names, so `eval --sweep f.json` with an entry
// {"name": "x", "arm_weight": 5} prepares as `eval --arm-weight 5` does; the resulting flags go
// through ToPrepareOptions (cli/prepare_flags.h), the one place flags become PrepareOptions, so
// the values are checked as the flags' are.
//
// Keys and their JSON types: preset, joints, keypoint_spacing, rotation_joints,
// rotation_frame, gaps, joint_map (strings); feature (a string or a number: 7, 8, 9); world,
// face_forward, body_scale, literal_rule2, canonical (booleans); resample, keep_fraction,
// delta, epsilon and the weights arm_weight, velocity_weight, trajectory_weight, speed_weight,
// hands_weight, relation_weight, rotation_weight (numbers >= 0); width (an integer >= 0),
// center (0, 1 or 2), clip_heading (0 or 1, or a boolean).
#ifndef MOCAPDB_CLI_SWEEP_H_
#define MOCAPDB_CLI_SWEEP_H_

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cli/prepare_flags.h"
#include "engine/prepare.h"
#include "model/status.h"

namespace mocapdb::cli {

struct SweepEntry {
  std::string name;
  std::string json;  // the entry as written (compact JSON), for the output
  PrepareFlags flags;
  engine::PrepareOptions options;  // ToPrepareOptions(flags)
};

// The configurations of `json_text`, each on top of `base`. Errors, InvalidArgument with place
// `source` (the file) and the entry's position and name: not JSON (with the byte), not an
// array, an empty array, an entry that is not an object, a missing/empty/duplicate name, an
// unknown key ("unknown key \"arm_wieght\""), a value of the wrong type or range (naming the
// key and the value), and ToPrepareOptions's errors (naming the flag and the value).
// Cost: O(text + entries x ToPrepareOptions). Thread-safe.
Result<std::vector<SweepEntry>> ParseSweep(std::string_view json_text, std::string_view source,
                                           const PrepareFlags& base);

// ReadFileBytes (IOError naming the path) and ParseSweep with the path as the place.
Result<std::vector<SweepEntry>> ReadSweepFile(const std::filesystem::path& path,
                                              const PrepareFlags& base);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_SWEEP_H_
