// `mocapdb import NAME.shards PATH...` and `mocapdb query NAME.shards ...` on a sharded archive
// (storage/shard_set.h, search/sharded_search.h; docs/scale.md "Shards"). Import places each
// file on the shard ShardOf(ContentHash(its bytes)) names and imports it there as into any
// archive (one transaction per motion on its shard); query sends the prepared query to every
// shard's similar(bytea) at once and merges the shards' top k. Results name the shard of each
// motion (its index in the list) and its id there.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/frame_range.h"
#include "cli/output.h"
#include "cli/query_options.h"
#include "importers/motion_files.h"
#include "search/sharded_search.h"
#include "storage/archive.h"
#include "storage/content_hash.h"
#include "storage/shard_set.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;

Result<std::string> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IOError(path.string(), "cannot open the file");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::IOError(path.string(), "read failed");
  return bytes;
}

}  // namespace

int RunShardedImport(const ImportOptions& options) {
  Result<storage::ShardSet> set = storage::ReadShardSet(options.archive);
  if (!set.ok()) return Fail(set.status());
  if (options.output.json || !options.output.out.empty()) {
    return Fail(Status::NotSupported(options.archive,
                                     "import into a shard list writes each "
                                     "shard's summary line; --json and --out "
                                     "are not supported there"));
  }
  std::vector<fs::path> inputs(options.paths.begin(), options.paths.end());
  Result<FoundFiles> found = FindMotionFiles(inputs);
  if (!found.ok()) return Fail(found.status());
  const int shards = static_cast<int>(set->locations.size());
  std::vector<std::vector<std::string>> placed(shards);
  for (const fs::path& file : found->motions) {
    Result<std::string> bytes = ReadBytes(file);
    if (!bytes.ok()) return Fail(bytes.status());
    placed[storage::ShardOf(ContentHash(*bytes), shards)].push_back(file.string());
  }
  int exit_code = kExitOk;
  for (int i = 0; i < shards; ++i) {
    if (placed[i].empty()) continue;
    if (!options.output.quiet) {
      std::fprintf(stderr, "mocapdb: shard %d (%s): %zu files\n", i,
                   ArchiveDisplayName(set->locations[i]).c_str(), placed[i].size());
    }
    ImportOptions part = options;
    part.archive = set->locations[i];
    part.paths = placed[i];
    const int code = RunImport(part);
    if (code != kExitOk && exit_code == kExitOk) exit_code = code;
  }
  return exit_code;
}

int RunShardedQuery(const QueryOptions& options) {
  Result<storage::ShardSet> set = storage::ReadShardSet(options.archive);
  if (!set.ok()) return Fail(set.status());
  if (options.clip.empty() == (options.id == 0)) {
    return Fail(Status::InvalidArgument("query", "give either a CLIP file or --id ID --shard S"));
  }
  if (options.reindex) {
    return Fail(Status::NotSupported("--reindex",
                                     "run `mocapdb reindex` on each shard of " + options.archive));
  }
  Result<search::QueryOptions> search_options = SearchOptionsOf(options);
  if (!search_options.ok()) return Fail(search_options.status());
  const search::QueryOptions& q = *search_options;

  search::ShardedQuery query;
  Motion clip;
  int first_frame = 0;
  if (options.id != 0) {
    const int shards = static_cast<int>(set->locations.size());
    if (options.shard < 0 && shards > 1) {
      return Fail(Status::InvalidArgument(
          "--id " + std::to_string(options.id),
          "ids are per shard: give the motion's shard with --shard S (0 to " +
              std::to_string(shards - 1) + ", as query results show it)"));
    }
    query.shard = std::max(0, options.shard);
    query.id = options.id;
    if (!options.frames.empty()) {
      if (query.shard >= shards) {
        return Fail(Status::InvalidArgument(
            "--shard " + std::to_string(query.shard),
            options.archive + " lists " + std::to_string(shards) + " shards"));
      }
      OpenOptions open;
      open.read_only = true;
      Result<Archive> archive = Archive::Open(set->locations[query.shard], open);
      if (!archive.ok()) return Fail(archive.status());
      Result<MotionInfo> info = archive->Info(options.id);
      if (!info.ok()) return Fail(info.status());
      Result<std::pair<int, int>> range = ParseFrameRange(options.frames, info->frame_count);
      if (!range.ok()) return Fail(range.status());
      query.first_frame = range->first;
      query.last_frame = range->second;
      first_frame = range->first;
    }
  } else {
    Result<Motion> motion = ReadMotionFile(options.clip);
    if (!motion.ok()) return Fail(motion.status());
    if (!options.frames.empty()) {
      Result<std::pair<int, int>> range = ParseFrameRange(options.frames, motion->frame_count);
      if (!range.ok()) return Fail(range.status());
      first_frame = range->first;
      Result<Motion> cut = SliceFrames(*motion, range->first, range->second);
      if (!cut.ok()) return Fail(cut.status());
      motion = std::move(cut);
    }
    clip = std::move(*motion);
    query.clip = &clip;
  }
  const auto start = std::chrono::steady_clock::now();
  Result<search::ShardedResult> result =
      search::QuerySharded(*set, query, q, options.partial_shards);
  if (!result.ok()) return Fail(result.status());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const search::ShardedResult& r = *result;

  int passed = 0, scored = 0, skipped = 0, other = 0;
  std::vector<std::string> missing;
  for (size_t i = 0; i < r.shards.size(); ++i) {
    const search::ShardReport& s = r.shards[i];
    passed += s.passed_filter;
    scored += s.scored;
    skipped += s.skipped_short;
    other += s.other_layouts;
    if (!s.answered) missing.push_back("shard " + std::to_string(i) + ": " + s.error);
  }
  if (r.partial && !options.output.quiet) {
    for (const std::string& m : missing) {
      std::fprintf(stderr, "mocapdb: warning: partial answer, without %s\n", m.c_str());
    }
  }
  Status written;
  if (options.output.json) {
    nlohmann::json hits = nlohmann::json::array();
    int rank = 1;
    for (const search::ShardedHit& hit : r.hits) {
      nlohmann::json h = {{"rank", rank++},   {"shard", hit.shard}, {"motion_id", hit.motion_id},
                          {"name", hit.name}, {"score", hit.score}, {"raw_score", hit.raw_score}};
      if (options.partial) {
        h["start_frame"] = hit.start_frame;
        h["end_frame"] = hit.end_frame;
      }
      if (options.path && !hit.path.empty()) h["path"] = nlohmann::json::parse(hit.path);
      hits.push_back(std::move(h));
    }
    nlohmann::json shards = nlohmann::json::array();
    for (const search::ShardReport& s : r.shards) {
      nlohmann::json j = {{"location", ArchiveDisplayName(s.location)}, {"answered", s.answered}};
      if (s.answered) {
        j.update({{"passed_filter", s.passed_filter},
                  {"scored", s.scored},
                  {"skipped_short", s.skipped_short},
                  {"coarse_filter", s.coarse_filter.empty() ? "all" : s.coarse_filter},
                  {"bytes_sent", s.bytes_sent},
                  {"bytes_received", s.bytes_received},
                  {"ms", s.ms}});
      } else {
        j["error"] = s.error;
      }
      shards.push_back(std::move(j));
    }
    nlohmann::json query_json = {{"name", r.query_name},
                                 {"first_frame", first_frame},
                                 {"frames", r.query_frames},
                                 {"prepared_bytes", r.query_bytes}};
    if (options.id != 0) {
      query_json["motion_id"] = options.id;
      query_json["shard"] = query.shard;
    } else {
      query_json["source"] = options.clip;
    }
    nlohmann::json out = {{"query", query_json},
                          {"measure", engine::MeasureName(q.measure)},
                          {"k", q.k},
                          {"partial", q.partial},
                          {"partial_shards", r.partial},
                          {"passed_filter", passed},
                          {"candidates", scored},
                          {"shards", shards},
                          {"results", hits},
                          {"ms", ms}};
    written = WriteJson(out, options.output.out);
  } else {
    std::vector<std::string> header = {"rank", "shard", "id", "name", "score"};
    if (options.partial) header.push_back("segment");
    Table table(header, {0, 1, 2, 4});
    int rank = 1;
    for (const search::ShardedHit& hit : r.hits) {
      std::vector<std::string> row = {std::to_string(rank++), std::to_string(hit.shard),
                                      std::to_string(hit.motion_id), hit.name,
                                      FormatNumber(hit.score, 4)};
      if (options.partial) {
        row.push_back(std::to_string(hit.start_frame) + ":" + std::to_string(hit.end_frame));
      }
      table.AddRow(std::move(row));
    }
    std::string line = std::string(engine::MeasureName(q.measure)) +
                       ", k = " + std::to_string(q.k) + ", " + std::to_string(r.shards.size()) +
                       " shards: " + std::to_string(passed) + " passed the filter, " +
                       std::to_string(scored) + " reranked";
    if (other > 0) line += ", " + std::to_string(other) + " of other rigs not compared";
    if (skipped > 0) line += ", " + std::to_string(skipped) + " shorter than the query skipped";
    if (r.partial) {
      line += "; PARTIAL: " + std::to_string(missing.size()) + " of " +
              std::to_string(r.shards.size()) + " shards did not answer";
    }
    line += "; " + FormatNumber(ms, 1) + " ms\n";
    written = WriteOutput(table.Render() + line, options.output.out);
  }
  if (!written.ok()) return Fail(written);
  return r.partial ? kExitSomeFailed : kExitOk;
}

}  // namespace mocapdb::cli
