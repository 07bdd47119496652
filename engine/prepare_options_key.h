// File: engine/prepare_options_key.h
//
// The text codec of PrepareOptions (engine/prepare.h): PrepareOptionsKey names a configuration
// as stable text, so an archive can store which configuration its prepared sequences were made
// with, and ParsePrepareOptionsKey reads such a text back. The format is persistent: fields are
// only ever added, each time with a new version, and older keys keep their text byte for byte.
// engine/prepare.h includes this header, so its callers see both functions.
//
// Usage:
//   const std::string key = engine::PrepareOptionsKey(options);
//   MOCAPDB_ASSIGN_OR_RETURN(engine::PrepareOptions again, engine::ParsePrepareOptionsKey(key));
//
// Stateless; both functions are thread-safe.
#ifndef MOCAPDB_ENGINE_PREPARE_OPTIONS_KEY_H_
#define MOCAPDB_ENGINE_PREPARE_OPTIONS_KEY_H_

#include <string>
#include <string_view>

#include "model/status.h"

namespace mocapdb::engine {

struct PrepareOptions;  // engine/prepare.h

// Canonical, stable text of `options`, e.g.
// "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;resample_hz=0;
// up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;feature=7;width=0;
// arm_weight=1;center=0;velocity_weight=0;trajectory_weight=0" (one line). Options whose
// version 3 fields (canonical, gaps, rig_tables) have their defaults are written as version 2,
// byte for byte as before those fields existed, so stored keys keep their text; otherwise
// "version=3;...;trajectory_weight=1;canonical=1;gaps=0;rig_tables=" follows, where rig_tables
// is "rig:canonical+joint+canonical+joint..." per table, tables joined by ',', each part
// percent-encoded ('%', ',', ';', '=', ':', '+', '|' and control bytes). Likewise options whose
// version 4 fields (keypoint_spacing, clip_heading, speed_weight, hands_weight,
// relation_weight) are off (kDeviation, false, 0, 0, 0) are written as version 3 (or 2), byte
// for byte; otherwise "version=4;...;rig_tables=;keypoint_spacing=2;clip_heading=0;
// speed_weight=0;hands_weight=0;relation_weight=0" (the default's key is version 4). Likewise
// options whose version 5 fields are off (rotation_weight 0, rotation_joints and rotation_frame
// at their defaults) are written as version 4 or older; otherwise ";rotation_weight=60;
// rotation_joints=all;rotation_names=Hand_L,Hand_R;rotation_frame=1" follows (names escaped as
// `names`).
// Equal options give equal text; numbers use the shortest text that reads back exactly; joint
// names are joined by ',' with '%', ',', ';', '=' and control bytes percent-encoded. Persistent:
// stored in archives, so fields are only ever added (with a new version).
std::string PrepareOptionsKey(const PrepareOptions& options);

// The inverse of PrepareOptionsKey: ParsePrepareOptionsKey(PrepareOptionsKey(o)) == o. Every
// field of the key's version must appear exactly once. Version 1 keys (without arm_weight,
// center, velocity_weight, trajectory_weight) still parse, with those fields at the values
// that reproduce version 1's preparation (1, kNone, 0, 0); version 1 and 2 keys give the
// version 3 fields their defaults (canonical off, kInterpolate, no tables), and keys of versions
// 1 to 3 give the version 4 fields their off values (kDeviation, no clip heading, weights 0);
// keys of versions 1 to 4 give rotation_weight 0 and the rotation fields their defaults.
// InvalidArgument "prepare options key:
// ..." naming the field for a missing, repeated or unknown field, a bad value or an unsupported
// version.
Result<PrepareOptions> ParsePrepareOptionsKey(std::string_view key);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PREPARE_OPTIONS_KEY_H_
