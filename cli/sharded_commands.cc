// `mocapdb import NAME.shards PATH...`, `mocapdb query NAME.shards ...` and `mocapdb rebalance
// NAME.shards` on a sharded archive (storage/shard_set.h, search/sharded_search.h; docs/scale.md
// "Shards"). Import places each file on the shard ShardOf(ContentHash(its bytes)) names and
// imports it there as into any archive (one transaction per motion on its shard); query sends
// the prepared query to every shard's similar(bytea) at once and merges the shards' top k.
// Results name the shard of each motion (its index in the list) and its id there. Rebalance
// moves each motion not on the shard its stored content hash maps to (cli/commands.h
// RunRebalance; docs/scale.md).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <tuple>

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
    Result<Motion> motion = ReadQueryClip(options, &first_frame);
    if (!motion.ok()) return Fail(motion.status());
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

namespace mocapdb::cli {
namespace {

// A motion of a scene file holding several animations (search/import_batch.h): named
// "<stem>#<animation>" from the source "<path>#<animation>". Its content hash is that of
// "<file's hash>#<animation>", while import places it by the file's hash, which is not stored.
bool IsSceneAnimation(const MotionInfo& info) {
  const size_t hash = info.name.rfind('#');
  if (hash == std::string::npos || hash + 1 == info.name.size()) return false;
  const std::string suffix = info.name.substr(hash);
  return info.source.size() > suffix.size() &&
         info.source.compare(info.source.size() - suffix.size(), suffix.size(), suffix) == 0;
}

struct ShardState {
  std::string location;
  std::optional<Archive> archive;                  // none for a new shard's database in a dry run
  std::optional<Configuration> config;             // its current configuration, when it has one
  std::vector<MotionInfo> motions;                 // as listed before the pass
  std::set<std::string> hashes;                    // content hashes held now
  std::map<std::string, std::string> source_hash;  // a source it holds -> that motion's hash
  int64_t before = 0, kept = 0, moved_out = 0, moved_in = 0, duplicates = 0, unplaced = 0;
};

// Moves `info` from shard `from` to shard `to`: the copy (or nothing when `to` holds its hash),
// its suggestions there, then its removal from `from`. Counts it on both.
Status MoveMotion(const MotionInfo& info, ShardState* from, ShardState* to,
                  const std::string& config_key) {
  const bool there = to->hashes.count(info.content_hash) > 0;
  if (!there) {
    // A motion of the same source and other content on the target would be replaced in place
    // by Put (archive.h): refuse rather than lose it.
    const auto same_source = to->source_hash.find(info.source);
    if (!info.source.empty() && same_source != to->source_hash.end()) {
      return Status::InvalidArgument(ArchiveDisplayName(from->location) + ": motion " +
                                         std::to_string(info.id) + " (" + info.name + ")",
                                     "the target shard " + ArchiveDisplayName(to->location) +
                                         " holds other content of the same source " + info.source +
                                         " (content hash " + same_source->second +
                                         "); left where it is");
    }
  }
  MOCAPDB_ASSIGN_OR_RETURN(Motion motion, from->archive->Load(info.id));
  std::optional<StoredPreparation> row;
  if (from->config.has_value()) {
    const std::vector<int64_t> ids = {info.id};
    MOCAPDB_ASSIGN_OR_RETURN(std::vector<StoredPreparation> rows,
                             from->archive->LoadPreparations(from->config->id, &ids, true));
    if (!rows.empty()) row = std::move(rows.front());
    if (!to->config.has_value()) {
      MOCAPDB_ASSIGN_OR_RETURN(Configuration made,
                               to->archive->SetCurrentConfiguration(config_key));
      to->config = made;
    }
  }
  PutResult put;
  if (row.has_value()) {
    row->configuration_id = to->config->id;
    MOCAPDB_ASSIGN_OR_RETURN(put, to->archive->Put(motion, info.content_hash, *row));
  } else {
    MOCAPDB_ASSIGN_OR_RETURN(put, to->archive->Put(motion, info.content_hash));
  }
  // Again on a motion already there: a pass that stopped after the copy may not have stored
  // them (PutSuggestedLabels replaces a suggestion of the same key, never a given label).
  std::vector<LabelSuggestion> suggestions;
  for (const auto& [key, label] : info.suggested) {
    suggestions.push_back(LabelSuggestion{put.id, key, label});
  }
  if (!suggestions.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(int64_t stored, to->archive->PutSuggestedLabels(suggestions));
    (void)stored;
  }
  to->hashes.insert(info.content_hash);
  if (!info.source.empty()) to->source_hash.emplace(info.source, info.content_hash);
  // Only after the copy's commit: a stop before this line leaves a duplicate the next pass
  // removes here, never a loss.
  MOCAPDB_RETURN_IF_ERROR(from->archive->Remove({info.id}));
  from->hashes.erase(info.content_hash);
  const auto held = from->source_hash.find(info.source);
  if (held != from->source_hash.end() && held->second == info.content_hash) {
    from->source_hash.erase(held);
  }
  ++from->moved_out;
  if (there || put.kind == PutKind::kSkipped) {
    ++from->duplicates;
  } else {
    ++to->moved_in;
  }
  return Status::Ok();
}

}  // namespace

int RunRebalance(const RebalanceOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Result<storage::ShardSet> set = storage::ReadShardSet(options.shards);
  if (!set.ok()) return Fail(set.status());
  const int n = static_cast<int>(set->locations.size());
  // Every shard opened (a new one's schema created, but in a dry run) and listed before anything
  // moves, so a shard that is down stops the pass before its first write.
  std::vector<ShardState> shards;
  for (const std::string& location : set->locations) {
    OpenOptions open;
    open.create_if_missing = !options.dry_run;  // a new shard's empty database gets its schema
    Result<Archive> archive = Archive::Open(location, open);
    if (options.dry_run && !archive.ok() && archive.status().code() == StatusCode::kNotFound) {
      shards.push_back(ShardState{location, std::nullopt, {}, {}, {}, {}});  // empty: no schema
      continue;
    }
    if (!archive.ok()) return Fail(archive.status());
    if (!options.dry_run) {
      const Status writable = archive->CheckWritable();
      if (!writable.ok()) return Fail(writable);
    }
    ShardState s{location, std::move(archive).value(), {}, {}, {}, {}};
    Result<Configuration> config = s.archive->CurrentConfiguration();
    if (config.ok()) {
      s.config = *config;
    } else if (config.status().code() != StatusCode::kNotFound) {
      return Fail(config.status());
    }
    Result<std::vector<MotionInfo>> motions = s.archive->List();
    if (!motions.ok()) return Fail(motions.status());
    s.motions = std::move(motions).value();
    s.before = static_cast<int64_t>(s.motions.size());
    for (const MotionInfo& m : s.motions) {
      s.hashes.insert(m.content_hash);
      if (!m.source.empty()) s.source_hash.emplace(m.source, m.content_hash);
    }
    shards.push_back(std::move(s));
  }
  // One configuration on every shard that has one (the sharded query needs it too).
  std::string config_key;
  for (int i = 0; i < n; ++i) {
    if (!shards[i].config.has_value()) continue;
    if (config_key.empty()) {
      config_key = shards[i].config->key;
    } else if (shards[i].config->key != config_key) {
      return Fail(Status::InvalidArgument(
          ArchiveDisplayName(shards[i].location),
          "its current configuration differs from the first shard's that has one; set one "
          "configuration on every shard (`mocapdb config`) before rebalancing"));
    }
  }

  int64_t moved = 0, kept = 0, duplicates = 0, unplaced = 0;
  for (int i = 0; i < n; ++i) {
    for (const MotionInfo& info : shards[i].motions) {
      if (IsSceneAnimation(info)) {
        ++shards[i].unplaced;
        continue;
      }
      const int target = storage::ShardOf(info.content_hash, n);
      if (target == i) {
        ++shards[i].kept;
        continue;
      }
      if (options.dry_run) {
        ++shards[i].moved_out;
        if (shards[target].hashes.count(info.content_hash) > 0) {
          ++shards[i].duplicates;
        } else {
          ++shards[target].moved_in;
        }
        continue;
      }
      const Status s = MoveMotion(info, &shards[i], &shards[target], config_key);
      if (!s.ok()) {
        return Fail(s.WithContext("rebalance: moving motion " + std::to_string(info.id) + " (" +
                                  info.name + ") of shard " + std::to_string(i) + " to shard " +
                                  std::to_string(target)));
      }
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  nlohmann::json per_shard = nlohmann::json::array();
  std::vector<std::string> header = {"shard", "location", "before", "kept", "out", "in", "after"};
  Table table(header, {0, 2, 3, 4, 5, 6});
  for (int i = 0; i < n; ++i) {
    const ShardState& s = shards[i];
    moved += s.moved_in;
    kept += s.kept;
    duplicates += s.duplicates;
    unplaced += s.unplaced;
    const int64_t after = s.before - s.moved_out + s.moved_in;
    per_shard.push_back({{"location", ArchiveDisplayName(s.location)},
                         {"before", s.before},
                         {"kept", s.kept},
                         {"moved_out", s.moved_out},
                         {"moved_in", s.moved_in},
                         {"duplicates_removed", s.duplicates},
                         {"scene_animations_kept", s.unplaced},
                         {"after", after}});
    table.AddRow({std::to_string(i), ArchiveDisplayName(s.location), std::to_string(s.before),
                  std::to_string(s.kept), std::to_string(s.moved_out), std::to_string(s.moved_in),
                  std::to_string(after)});
  }
  Status written;
  if (options.output.json) {
    written = WriteJson({{"shards", per_shard},
                         {"dry_run", options.dry_run},
                         {"moved", moved},
                         {"kept", kept},
                         {"duplicates_removed", duplicates},
                         {"scene_animations_kept", unplaced},
                         {"seconds", seconds}},
                        options.output.out);
  } else {
    std::string line = std::string(options.dry_run ? "would move " : "moved ") +
                       std::to_string(moved) + ", kept " + std::to_string(kept);
    if (duplicates > 0) {
      line += ", " + std::string(options.dry_run ? "would remove " : "removed ") +
              std::to_string(duplicates) + " duplicates";
    }
    if (unplaced > 0) {
      line += "; " + std::to_string(unplaced) +
              " motions of scene files kept where they are (placed by their file's hash)";
    }
    line += "; " + FormatNumber(seconds, 1) + " s\n";
    written = WriteOutput(table.Render() + line, options.output.out);
  }
  if (!written.ok()) return Fail(written);
  return kExitOk;
}

}  // namespace mocapdb::cli
