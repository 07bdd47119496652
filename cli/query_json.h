// File: cli/query_json.h
//
// The JSON of a similarity query's answer, shared by `mocapdb query --json` and the browser
// view's POST /api/query (cli/web_api.h), so both say the same thing in the same shape:
// {query, configuration, measure, k, where, partial, results: [{rank, motion_id, name, labels,
// score, raw_score, start_frame/end_frame (partial), path (when asked)}], timing, passed_filter,
// candidates, skipped_short, other_layouts, comparison, coarse, coarse_filter ("coarse index",
// "window index", "banded AMSS estimate", "subsequence AMSS estimate" or null), exact}.
#ifndef MOCAPDB_CLI_QUERY_JSON_H_
#define MOCAPDB_CLI_QUERY_JSON_H_

#include <nlohmann/json.hpp>

#include "search/search_session.h"

namespace mocapdb::cli {

// Labels as a JSON object {key: value}.
nlohmann::json LabelsJson(const Labels& labels);

// `query_json` describes the query clip; `first_frame` is where the query's frames start in its
// own clip (path query frames are shifted by it so that they number the clip's frames).
nlohmann::json QueryResultJson(const search::SearchSession& session, const search::QueryOptions& q,
                               const search::SearchResult& r, nlohmann::json query_json,
                               int first_frame);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_QUERY_JSON_H_
