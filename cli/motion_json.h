// File: cli/motion_json.h
//
// The JSON shape of a stored motion, shared by list, info, query and the SQL surface's output:
// {id, name, format, frames, fps, duration, joints, labels, source, content_hash, imported_at}.
#ifndef MOCAPDB_CLI_MOTION_JSON_H_
#define MOCAPDB_CLI_MOTION_JSON_H_

#include <nlohmann/json_fwd.hpp>

#include "storage/archive.h"

namespace mocapdb::cli {

nlohmann::json MotionInfoJson(const MotionInfo& info);

// Opens `path` for a command; prints the error and returns nullopt-like Result on failure.
Result<Archive> OpenArchiveForCommand(const std::string& path, bool writable);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_MOTION_JSON_H_
