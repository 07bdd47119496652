#include "search/sharded_search.h"

#include <algorithm>
#include <cstdlib>

#include "engine/prepared_codec.h"
#include "search/configuration.h"
#include "storage/archive.h"

namespace mocapdb::search {
namespace {

// similar(bytea) of the extension (sql/postgres/mocapdb--0.1.0--0.2.0.sql), its columns in order.
constexpr const char* kSimilarSql =
    "SELECT rank, motion_id, name, score, raw_score, start_frame, end_frame, path, passed_filter, "
    "scored, skipped_short, other_layouts, coarse_filter FROM similar($1::bytea, $2::text, "
    "$3::bigint, $4::text, $5::integer, $6::text, $7::integer, $8::text, $9::integer, "
    "$10::boolean, $11::boolean)";

int ToInt(const std::optional<std::string>& v) {
  return v ? static_cast<int>(std::strtol(v->c_str(), nullptr, 10)) : -1;
}

// The query's prepared sequences (EncodePrepared bytes) and the configuration key they belong to.
struct PreparedQuery {
  std::string bytes;
  std::string configuration;
  std::string name;
  int frames = 0;
};

Result<PreparedQuery> PrepareQuery(const storage::ShardSet& set, const ShardedQuery& query) {
  const int shards = static_cast<int>(set.locations.size());
  const int shard = query.clip != nullptr ? 0 : query.shard;
  if (shard < 0 || shard >= shards) {
    return Status::InvalidArgument("--shard " + std::to_string(query.shard),
                                   set.file.string() + " lists " + std::to_string(shards) +
                                       " shards (0 to " + std::to_string(shards - 1) + ")");
  }
  OpenOptions open;
  open.read_only = true;
  MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(set.locations[shard], open));
  MOCAPDB_ASSIGN_OR_RETURN(CurrentConfig config,
                           EnsureCurrentConfiguration(&archive, /*writable=*/false));
  PreparedQuery out;
  out.configuration = config.stored.key;
  Motion motion;
  if (query.clip != nullptr) {
    motion = *query.clip;
  } else {
    MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, archive.Info(query.id));
    out.name = info.name;
    out.frames = info.frame_count;
    if (query.first_frame < 0) {
      // The stored row itself: bit-identical to what the single server compares with.
      const std::vector<int64_t> ids = {query.id};
      MOCAPDB_ASSIGN_OR_RETURN(std::vector<StoredPreparation> rows,
                               archive.LoadPreparations(config.stored.id, &ids, true));
      if (rows.empty()) {
        return Status::NotSupported(archive.path().string(),
                                    "motion " + std::to_string(query.id) +
                                        " has no prepared sequences for the current "
                                        "configuration: run `mocapdb reindex " +
                                        archive.path().string() + "`");
      }
      out.bytes = std::move(rows.front().sequences);
      return out;
    }
    MOCAPDB_ASSIGN_OR_RETURN(Motion stored, archive.Load(query.id));
    MOCAPDB_ASSIGN_OR_RETURN(motion, SliceFrames(stored, query.first_frame, query.last_frame));
  }
  if (out.name.empty()) out.name = motion.name;
  out.frames = motion.frame_count;
  const MotionPreparation how = PreparationFor(motion.skeleton, config.config.prepare);
  Result<engine::Prepared> prepared = engine::Prepare(motion, how.options);
  if (!prepared.ok()) return prepared.status().WithContext("query");
  out.bytes = engine::EncodePrepared(*prepared);
  return out;
}

}  // namespace

Result<ShardedResult> QuerySharded(const storage::ShardSet& set, const ShardedQuery& query,
                                   const QueryOptions& options, bool allow_partial) {
  if (options.k < 1) {
    return Status::InvalidArgument("query",
                                   "k must be at least 1, got " + std::to_string(options.k));
  }
  MOCAPDB_ASSIGN_OR_RETURN(PreparedQuery prepared, PrepareQuery(set, query));
  std::string mode = "whole";
  if (options.partial) {
    mode = options.partial_options.mode == engine::PartialMode::kSlidingWindow ? "window"
                                                                               : "subsequence";
  }
  using storage::ShardParam;
  std::vector<std::vector<ShardParam>> params;
  for (size_t i = 0; i < set.locations.size(); ++i) {
    const bool own = query.clip == nullptr && static_cast<int>(i) == query.shard;
    params.push_back({
        ShardParam::Bytes(prepared.bytes),
        ShardParam::Text(prepared.configuration),
        own ? ShardParam::Text(std::to_string(query.id)) : ShardParam::Null(),
        ShardParam::Text(std::string(engine::MeasureName(options.measure))),
        ShardParam::Text(std::to_string(options.k)),
        ShardParam::Text(mode),
        options.partial && options.partial_options.mode == engine::PartialMode::kSlidingWindow
            ? ShardParam::Text(std::to_string(options.partial_options.slide))
            : ShardParam::Null(),
        options.where.find_first_not_of(" \t\r\n") == std::string::npos
            ? ShardParam::Null()
            : ShardParam::Text(options.where),
        ShardParam::Text(std::to_string(options.candidates)),
        ShardParam::Text(options.exact ? "true" : "false"),
        ShardParam::Text(options.want_path ? "true" : "false"),
    });
  }
  std::vector<Result<storage::ShardAnswer>> answers =
      storage::QueryShards(set.locations, kSimilarSql, params);

  ShardedResult result;
  result.query_name = prepared.name;
  result.query_frames = prepared.frames;
  result.query_bytes = static_cast<int64_t>(prepared.bytes.size());
  Status first_failure;
  int answered = 0;
  for (size_t i = 0; i < answers.size(); ++i) {
    ShardReport report;
    report.location = set.locations[i];
    if (!answers[i].ok()) {
      Status failed = answers[i].status();
      if (failed.message().find("similar(") != std::string_view::npos &&
          failed.message().find("does not exist") != std::string_view::npos) {
        failed = Status::NotSupported(
            std::string(failed.message()),
            "the shard's mocapdb extension lacks similar(bytea): CREATE EXTENSION mocapdb, or "
            "ALTER EXTENSION mocapdb UPDATE, in its database");
      }
      report.error = std::string(failed.message());
      if (first_failure.ok()) first_failure = failed;
      result.shards.push_back(std::move(report));
      continue;
    }
    ++answered;
    report.answered = true;
    report.bytes_sent = answers[i]->bytes_sent;
    report.bytes_received = answers[i]->bytes_received;
    report.ms = answers[i]->ms;
    for (const auto& row : answers[i]->rows) {
      ShardedHit hit;
      hit.shard = static_cast<int>(i);
      hit.motion_id = std::strtoll(row[1]->c_str(), nullptr, 10);
      hit.name = *row[2];
      hit.score = std::strtod(row[3]->c_str(), nullptr);
      hit.raw_score = std::strtod(row[4]->c_str(), nullptr);
      hit.start_frame = ToInt(row[5]);
      hit.end_frame = ToInt(row[6]);
      if (row[7]) hit.path = *row[7];
      result.hits.push_back(std::move(hit));
    }
    if (!answers[i]->rows.empty()) {
      const auto& row = answers[i]->rows.front();
      report.passed_filter = ToInt(row[8]);
      report.scored = ToInt(row[9]);
      report.skipped_short = ToInt(row[10]);
      report.other_layouts = ToInt(row[11]);
      if (row[12]) report.coarse_filter = *row[12];
    }
    result.shards.push_back(std::move(report));
  }
  if (!first_failure.ok() && (!allow_partial || answered == 0)) return first_failure;
  result.partial = !first_failure.ok();
  // Best first; a tie of scores by name, then by shard (ids are per shard).
  std::sort(result.hits.begin(), result.hits.end(), [](const ShardedHit& a, const ShardedHit& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.name != b.name) return a.name < b.name;
    return a.shard < b.shard;
  });
  if (result.hits.size() > static_cast<size_t>(options.k)) result.hits.resize(options.k);
  return result;
}

}  // namespace mocapdb::search
