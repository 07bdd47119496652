// The JSON of a query's answer: see query_json.h.
#include "cli/query_json.h"

namespace mocapdb::cli {

nlohmann::json LabelsJson(const Labels& labels) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [key, value] : labels) out[key] = value;
  return out;
}

nlohmann::json QueryResultJson(const search::SearchSession& session, const search::QueryOptions& q,
                               const search::SearchResult& r, nlohmann::json query_json,
                               int first_frame) {
  nlohmann::json results = nlohmann::json::array();
  int rank = 1;
  for (const search::SearchHit& hit : r.hits) {
    nlohmann::json entry = {{"rank", rank++},           {"motion_id", hit.motion_id},
                            {"name", hit.name},         {"labels", LabelsJson(hit.labels)},
                            {"score", hit.score.score}, {"raw_score", hit.score.raw_score}};
    if (q.partial) {
      entry["start_frame"] = hit.score.start_frame;
      entry["end_frame"] = hit.score.end_frame;
    }
    if (q.want_path) {
      // (query frame, motion frame) pairs; query frames in the query clip's own numbering.
      nlohmann::json path = nlohmann::json::array();
      for (const auto& [i, j] : hit.score.path) path.push_back({i + first_frame, j});
      entry["path"] = std::move(path);
    }
    results.push_back(std::move(entry));
  }
  return {
      {"query", std::move(query_json)},
      {"configuration",
       {{"id", session.stored_configuration().id}, {"key", session.stored_configuration().key}}},
      {"measure", std::string(engine::MeasureName(q.measure))},
      {"k", q.k},
      {"where", q.where},
      {"partial", q.partial},
      {"results", std::move(results)},
      {"timing",
       {{"prepare_ms", r.timing.prepare_ms},
        {"filter_ms", r.timing.filter_ms},
        {"coarse_ms", r.timing.coarse_ms},
        {"rerank_ms", r.timing.rerank_ms},
        {"total_ms", r.timing.total_ms}}},
      {"passed_filter", r.passed_filter},
      {"candidates", r.candidates},
      {"skipped_short", r.skipped_short},
      {"other_layouts", r.other_layouts},
      {"comparison", r.comparison},
      {"coarse", r.coarse_used()},
      {"coarse_filter", r.coarse_used() ? nlohmann::json(r.coarse_filter) : nlohmann::json()},
      {"exact", !r.coarse_used()}};
}

}  // namespace mocapdb::cli
