// Accepting and rejecting suggested labels from the browser view: see web_labels_api.h.
#include "cli/web_labels_api.h"

#include <cstdlib>
#include <string>
#include <utility>

#include "cli/motion_json.h"
#include "storage/archive.h"

namespace mocapdb::cli {

using nlohmann::json;

ApiResponse DecideSuggestedLabel(WebApi& api, int64_t id, std::string_view key, bool accept) {
  if (!api.options().writable) {
    return {403, json{{"error", ArchiveDisplayName(api.pool().path()) +
                                    ": the archive is served read-only; start `mocapdb serve` "
                                    "with --write to accept or reject suggested labels"}}};
  }
  Result<SessionPool::Lease> lease = api.pool().Acquire(SessionPool::Lane::kWrite, api.Deadline());
  if (!lease.ok()) return ErrorResponse(lease.status());
  Archive& archive = lease->session().archive();
  // An unknown motion says so (the archive's own message names only the suggestion).
  Result<MotionInfo> before = archive.Info(id);
  if (!before.ok()) {
    if (before.status().IsNotFound()) {
      return {404, json{{"error", "motion " + std::to_string(id) + ": no such motion"}}};
    }
    return ErrorResponse(before.status());
  }
  std::string value;
  if (accept) {
    Result<std::string> accepted = archive.AcceptSuggestedLabel(id, key);
    if (!accepted.ok()) return ErrorResponse(accepted.status());
    value = std::move(accepted).value();
  } else {
    auto it = before->suggested.find(std::string(key));
    if (it != before->suggested.end()) value = it->second.value;
    Status rejected = archive.RejectSuggestedLabel(id, key);
    if (!rejected.ok()) return ErrorResponse(rejected);
  }
  // No session reopens (SessionPool::Lease::Written): labels are no part of what a session
  // loads at its start (summaries, index); every listing and --where reads them afresh.
  Result<MotionInfo> after = archive.Info(id);
  if (!after.ok()) return ErrorResponse(after.status());
  return {200, json{{"action", accept ? "accepted" : "rejected"},
                    {"key", std::string(key)},
                    {"value", value},
                    {"motion", MotionInfoJson(*after)}}};
}

std::vector<ApiRoute> SuggestedLabelRoutes() {
  const auto id_of = [](const ApiRequest& r) {
    return static_cast<int64_t>(std::strtoll(r.captures.at(0).c_str(), nullptr, 10));
  };
  return {
      {"POST", R"(/api/motions/(\d+)/suggested_labels/(.+)/accept)", Role::kWrite,
       [id_of](WebApi& api, const ApiRequest& r) {
         return DecideSuggestedLabel(api, id_of(r), r.captures.at(1), /*accept=*/true);
       }},
      {"POST", R"(/api/motions/(\d+)/suggested_labels/(.+)/reject)", Role::kWrite,
       [id_of](WebApi& api, const ApiRequest& r) {
         return DecideSuggestedLabel(api, id_of(r), r.captures.at(1), /*accept=*/false);
       }},
  };
}

}  // namespace mocapdb::cli
