// `mocapdb query DB CLIP`: the similarity search of issue 4 through search::SearchSession. The
// query clip is a motion file or a stored motion (--id), optionally cut with --frames; results come
// as a table (rank, id, name, labels, score, segment) or as JSON. An archive lacking the current
// configuration's sequences is refused with a pointer to `mocapdb reindex DB`, or reindexed first
// with --reindex. The archive is opened writable when possible so that a refreshed coarse index is
// saved for the next query; a read-only file is searched without saving.
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/frame_range.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "cli/query_json.h"
#include "cli/query_options.h"
#include "importers/motion_files.h"
#include "search/search_session.h"
#include "storage/shard_set.h"

namespace mocapdb::cli {
int RunQuery(const QueryOptions& options) {
  if (storage::IsShardSetLocation(options.archive)) return RunShardedQuery(options);
  Result<search::QueryOptions> search_options = SearchOptionsOf(options);
  if (!search_options.ok()) return Fail(search_options.status());
  if (options.clip.empty() == (options.id == 0)) {
    return Fail(Status::InvalidArgument("query", "give either a CLIP file or --id ID"));
  }

  bool writable = true;
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/true);
  if (!archive.ok() && !archive.status().IsNotFound() && !archive.status().IsInvalidArgument() &&
      !archive.status().IsCorruption()) {
    writable = false;
    archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  }
  if (!archive.ok()) return Fail(archive.status());
  search::SessionOptions session_options;
  session_options.writable = writable;
  Result<search::SearchSession> session =
      search::SearchSession::Open(std::move(archive).value(), session_options);
  if (!session.ok() && writable && session.status().IsNotSupported()) {
    // Opened, but not writable after all: a PostgreSQL role that may only read gets a read-only
    // handle from a writable open, and a writable session's first index save is refused. Query
    // as from a read-only file: the indexes in memory, nothing saved.
    archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
    if (!archive.ok()) return Fail(archive.status());
    session_options.writable = false;
    session = search::SearchSession::Open(std::move(archive).value(), session_options);
  }
  if (!session.ok()) return Fail(session.status());
  if (options.reindex && session->missing() > 0) {
    Result<search::ReindexReport> report = session->Reindex({});
    if (!report.ok()) return Fail(report.status());
    if (!options.output.quiet) {
      std::fprintf(stderr, "mocapdb: reindexed %lld motions in %.2f s\n",
                   static_cast<long long>(report->prepared), report->seconds);
    }
  }

  const search::QueryOptions& q = *search_options;

  nlohmann::json query_json;
  Result<search::SearchResult> result = Status::Internal("query");
  int first_frame = 0;
  if (options.id != 0) {
    Result<MotionInfo> info = session->archive().Info(options.id);
    if (!info.ok()) return Fail(info.status());
    int last_frame = -1;
    first_frame = -1;
    if (!options.frames.empty()) {
      Result<std::pair<int, int>> range = ParseFrameRange(options.frames, info->frame_count);
      if (!range.ok()) return Fail(range.status());
      first_frame = range->first;
      last_frame = range->second;
    }
    result = session->QueryStored(options.id, first_frame, last_frame, q);
    query_json = {{"motion_id", options.id},
                  {"name", info->name},
                  {"first_frame", std::max(0, first_frame)},
                  {"frames", first_frame < 0 ? info->frame_count : last_frame - first_frame + 1}};
    first_frame = std::max(0, first_frame);
  } else {
    Result<Motion> motion = ReadQueryClip(options, &first_frame);
    if (!motion.ok()) return Fail(motion.status());
    query_json = {{"source", options.clip},
                  {"name", motion->name},
                  {"first_frame", first_frame},
                  {"frames", motion->frame_count}};
    result = session->Query(*motion, q);
  }
  if (!result.ok()) return Fail(result.status());

  const search::SearchResult& r = *result;
  Status written;
  if (options.output.json) {
    nlohmann::json out = QueryResultJson(*session, q, r, std::move(query_json), first_frame);
    written = WriteJson(out, options.output.out);
  } else {
    std::vector<std::string> header = {"rank", "id", "name", "labels", "score"};
    if (options.partial) header.push_back("segment");
    Table table(header, {0, 1, 4});
    int rank = 1;
    for (const search::SearchHit& hit : r.hits) {
      std::vector<std::string> row = {std::to_string(rank++), std::to_string(hit.motion_id),
                                      hit.name, FormatLabels(hit.labels),
                                      FormatNumber(hit.score.score, 4)};
      if (options.partial) {
        row.push_back(std::to_string(hit.score.start_frame) + ":" +
                      std::to_string(hit.score.end_frame));
      }
      table.AddRow(std::move(row));
    }
    std::string line = std::string(engine::MeasureName(q.measure)) +
                       ", k = " + std::to_string(q.k) + ": " + std::to_string(r.passed_filter) +
                       " passed the filter, " + std::to_string(r.candidates) + " reranked (" +
                       (r.coarse_used() ? r.coarse_filter : std::string("all")) + ")";
    if (!r.comparison.empty() && r.comparison != "rig-only") line += ", " + r.comparison;
    if (r.other_layouts > 0) {
      line += ", " + std::to_string(r.other_layouts) +
              " of other rigs (another joint layout) not compared";
    }
    if (r.skipped_short > 0) {
      line += ", " + std::to_string(r.skipped_short) + " shorter than the query skipped";
    }
    line += "; " + FormatNumber(r.timing.total_ms, 1) + " ms\n";
    written = WriteOutput(table.Render() + line, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
