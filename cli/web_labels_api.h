// File: cli/web_labels_api.h
//
// The browser view's endpoints for suggested labels (issue 21): a person accepts a suggestion
// (it becomes a given label with the same value) or rejects it (it is removed), one at a time,
// through the writable session of cli/session_pool.h. Both need a server started with --write
// (else 403, the archive untouched) and, under --tokens, a write token (the route's role; the
// HTTP layer answers 403 before the handler runs).
//
//   POST /api/motions/ID/suggested_labels/KEY/accept
//   POST /api/motions/ID/suggested_labels/KEY/reject
//
// KEY is percent-encoded in the path (the HTTP layer decodes it before matching; a key may hold
// any character, "/" included). The answer: {action ("accepted" | "rejected"), key, value, motion
// (the motion as GET /api/motions/ID gives it afterwards)}. Errors: 404 "motion 99: no such
// motion" for an unknown motion, 404 "<archive>: motion 3 has no suggested label \"style\""
// (Archive::AcceptSuggestedLabel) when the motion has no suggestion of that key, and then the
// archive is unchanged; 503 when the writable session stays busy past the request's deadline.
//
// Thread safety: as WebApi (every write holds the one writable session).
#ifndef MOCAPDB_CLI_WEB_LABELS_API_H_
#define MOCAPDB_CLI_WEB_LABELS_API_H_

#include <cstdint>
#include <string_view>
#include <vector>

#include "cli/web_api.h"

namespace mocapdb::cli {

// Accepts (accept = true) or rejects the suggestion of `key` on motion `id`: see above.
ApiResponse DecideSuggestedLabel(WebApi& api, int64_t id, std::string_view key, bool accept);

// The two routes above, with the write role, for ApiRoutes.
std::vector<ApiRoute> SuggestedLabelRoutes();

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_WEB_LABELS_API_H_
