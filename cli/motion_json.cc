// JSON of stored motions: see motion_json.h.
#include "cli/motion_json.h"

#include <nlohmann/json.hpp>

namespace mocapdb::cli {

nlohmann::json MotionInfoJson(const MotionInfo& info) {
  nlohmann::json labels = nlohmann::json::object();
  for (const auto& [key, value] : info.labels) labels[key] = value;
  nlohmann::json out = {{"id", info.id},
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
  // Suggested labels (issue 21) apart from the given ones, only when there are any, so that the
  // JSON of archives without suggestions is as before.
  if (!info.suggested.empty()) {
    nlohmann::json suggested = nlohmann::json::object();
    for (const auto& [key, s] : info.suggested) {
      suggested[key] = {{"value", s.value},
                        {"confidence", s.confidence},
                        {"method", s.method},
                        {"suggested_at", s.suggested_at}};
    }
    out["suggested_labels"] = std::move(suggested);
  }
  return out;
}

Result<Archive> OpenArchiveForCommand(const std::string& path, bool writable) {
  OpenOptions options;
  options.read_only = !writable;
  return Archive::Open(path, options);
}

}  // namespace mocapdb::cli
