// File: tests/testing/demo_archive.h
//
// A small generated archive for search tests: the demo motions of cli/demo_motions.h stored
// through the archive API with their prepared rows under the default configuration, the way
// `mocapdb import` stores them. Keeps, per motion, the id and the decoded prepared sequences the
// search will compare, so tests can compute expected answers with the engine directly.
#ifndef MOCAPDB_TESTS_TESTING_DEMO_ARCHIVE_H_
#define MOCAPDB_TESTS_TESTING_DEMO_ARCHIVE_H_

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "cli/demo_motions.h"
#include "engine/prepared_codec.h"
#include "search/configuration.h"
#include "search/search_session.h"
#include "storage/archive.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::testing {

struct DemoArchive {
  search::CurrentConfig config;
  std::map<std::string, int64_t> ids;            // by motion name
  std::map<int64_t, engine::Prepared> prepared;  // as stored, decoded
};

// Creates the archive at `path` holding `demo` (labels content and style, and take when
// `with_take`). Use with ASSERT_NO_FATAL_FAILURE.
inline void WriteDemoArchive(const std::filesystem::path& path,
                             const std::vector<cli::DemoMotion>& demo, bool with_take,
                             DemoArchive* out) {
  OpenOptions create;
  create.create_if_missing = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, create));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(out->config, search::EnsureCurrentConfiguration(&archive, true));
  for (const cli::DemoMotion& d : demo) {
    Motion m = d.motion;
    m.labels = {{"content", d.content}, {"style", d.style}};
    if (with_take) m.labels["take"] = std::to_string(d.take);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        search::PreparedForStorage p,
        search::PrepareForStorage(m, out->config.config, out->config.stored.id));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(m, m.name, p.row));
    out->ids[m.name] = put.id;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(out->prepared[put.id], engine::DecodePrepared(p.row.sequences));
  }
}

// A read-only search session on the archive at `path`.
inline Result<search::SearchSession> OpenReadOnlySession(const std::filesystem::path& path) {
  OpenOptions options;
  options.read_only = true;
  MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(path, options));
  search::SessionOptions session;
  session.writable = false;
  return search::SearchSession::Open(std::move(archive), session);
}

}  // namespace mocapdb::testing

#endif  // MOCAPDB_TESTS_TESTING_DEMO_ARCHIVE_H_
