// JSON of stored motions: see motion_json.h.
#include "cli/motion_json.h"

#include <nlohmann/json.hpp>

namespace mocapdb::cli {

nlohmann::json MotionInfoJson(const MotionInfo& info) {
  nlohmann::json labels = nlohmann::json::object();
  for (const auto& [key, value] : info.labels) labels[key] = value;
  return {{"id", info.id},
          {"name", info.name},
          {"format", info.format},
          {"frames", info.frame_count},
          {"fps", info.frame_rate_hz},
          {"duration", info.duration_s},
          {"joints", info.joint_count},
          {"labels", std::move(labels)},
          {"source", info.source},
          {"content_hash", info.content_hash},
          {"imported_at", info.imported_at}};
}

Result<Archive> OpenArchiveForCommand(const std::string& path, bool writable) {
  OpenOptions options;
  options.read_only = !writable;
  return Archive::Open(path, options);
}

}  // namespace mocapdb::cli
