// File: fuzz/import_path.h
//
// The whole import path for the per-format fuzz targets (issue 24): what `mocapdb import` does
// with one file, on arbitrary bytes, then a query. For each of the default and the canonical
// configuration: search::PrepareFileBytes (parse, labels, prepare) -> Archive::PutGroups (as
// search::ImportFiles stores a file) into an in-memory archive, with a second motion made of the
// first half of the frames so that a query has a candidate -> a search session -> a top-3 query
// with the stored motion under every measure, and a partial query with the half. Any input must end
// in an OK result or an error Status whose message names the file; a crash, a sanitizer report, an
// exception (libFuzzer reports it as a deadly signal) or an error without the file's name is a
// finding. Header-only; each target includes it once.
#ifndef MOCAPDB_FUZZ_IMPORT_PATH_H_
#define MOCAPDB_FUZZ_IMPORT_PATH_H_

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "search/configuration.h"
#include "search/import_batch.h"
#include "search/search_session.h"
#include "storage/archive.h"
#include "storage/content_hash.h"

namespace mocapdb::fuzz {

// Aborts unless `status` is OK or an error whose message is non-empty and contains `name`.
inline void CheckNamed(const Status& status, std::string_view name) {
  if (status.ok()) return;
  if (status.message().empty() || status.message().find(name) == std::string_view::npos) {
    std::abort();
  }
}

inline void RunImportPath(const uint8_t* data, size_t size, const char* file_name) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  for (const bool canonical : {false, true}) {
    OpenOptions open;
    open.create_if_missing = true;
    Result<Archive> archive = Archive::Open(":memory:", open);
    if (!archive.ok()) std::abort();
    search::SearchConfig config = search::DefaultSearchConfig();
    config.prepare.canonical = canonical;
    Result<search::CurrentConfig> current = search::SetConfiguration(&*archive, config);
    if (!current.ok()) std::abort();
    search::ImportBatchOptions options;
    options.sidecars = false;  // nothing beside an in-memory input
    search::PreparedFile file = search::PrepareFileBytes(bytes, file_name, options, *current);
    CheckNamed(file.outcome.status, file_name);
    if (!file.outcome.status.ok()) continue;
    Result<std::vector<PutGroupResult>> stored =
        archive->PutGroups({{PutRequest{&file.motion, file.hash, &file.preparation}}});
    if (!stored.ok()) std::abort();  // one group: its own error, never the whole call's
    const PutGroupResult& group = stored->front();
    if (!group.status.ok()) CheckNamed(group.status.WithContext(file_name), file_name);
    if (!group.status.ok()) continue;
    const int64_t id = group.puts.front().id;
    int64_t half_id = 0;
    if (file.motion.frame_count >= 4) {
      Result<Motion> half = SliceFrames(file.motion, 0, file.motion.frame_count / 2 - 1);
      if (!half.ok()) std::abort();
      half->name += "_half";
      half->source += "#half";
      Result<search::PreparedForStorage> prepared =
          search::PrepareForStorage(*half, current->config, current->stored.id);
      if (prepared.ok()) {
        Result<PutResult> put =
            archive->Put(*half, ContentHash(std::string(bytes) + "#half"), prepared->row);
        if (!put.ok()) std::abort();  // the whole motion stored, its half must too
        half_id = put->id;
      }
    }
    search::SessionOptions session_options;
    Result<search::SearchSession> session =
        search::SearchSession::Open(std::move(archive).value(), session_options);
    if (!session.ok()) std::abort();
    for (const engine::Measure measure :
         {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
      search::QueryOptions query;
      query.measure = measure;
      query.k = 3;
      Result<search::SearchResult> result = session->QueryStored(id, -1, -1, query);
      if (!result.ok() && result.status().message().empty()) std::abort();
      if (half_id != 0) {
        query.partial = true;
        result = session->QueryStored(half_id, -1, -1, query);
        if (!result.ok() && result.status().message().empty()) std::abort();
      }
    }
  }
}

}  // namespace mocapdb::fuzz

#endif  // MOCAPDB_FUZZ_IMPORT_PATH_H_
