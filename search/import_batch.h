// File: search/import_batch.h
//
// Importing a batch of motion files into an archive: each file is read, hashed, parsed
// (importers/motion_files.h), labelled (file name pattern, sidecar, tags) and prepared for the
// archive's current configuration (PrepareForStorage) on worker threads, then stored by one
// thread in input order (SQLite has one writer), up to 32 files (32 MiB, or what a second
// brought) at a time in one Archive::PutGroups call: on SQLite one transaction for the batch
// and a savepoint per file, so a batch pays one commit and the files are still stored or not
// one by one. Shared by `mocapdb import` and Python's Archive.import_files; `serve`'s
// upload parses one motion itself (ParseMotion) and stores it with Archive::Put.
//
// A scene file holding several animations (FBX takes, glTF animations; ParseMotions) gives one
// motion per animation, named "<stem>#<animation>", each stored as its own motion: its source is
// "<path>#<animation>" (so that a re-import updates each in place), its content hash the hash of
// "<file's hash>#<animation>" (so that the same file again is skipped motion by motion), and the
// labels of the file (pattern, sidecar, tags) apply to each. ParseOptions::animation (`import
// --animation NAME`) imports that one animation alone, under the same source and hash. None-or-all
// per file: a file whose parse, any animation's preparation or any animation's store fails stores
// nothing (Archive::PutGroups; on PostgreSQL a motion the file updated before a later one failed
// keeps its new frames, and the message says so).
//
// Decisions (issue 24: one bad file must never end a batch):
// - Whatever a file holds, its outcome is a value: a Status naming the file, never an exception
//   and never an abort. An exception escaping a parser, the preparation or the store (a defect)
//   becomes that file's Internal error "<path>: unexpected error: <what>", and the batch goes on.
// - The workers are oneTBB's parallel_pipeline (parse stage parallel, store stage serial in
//   order, at most 2 x jobs files in flight), so every worker has finished when ImportFiles
//   returns, on every path.
// - A file that fails leaves nothing of itself in the archive (see above). A batch whose
//   transaction fails as a whole is stored again file by file, so only a file that cannot be
//   stored fails. A file is reported (on_file) once its batch is committed.
//
// Thread safety: ImportFiles uses `archive` from one pipeline thread at a time; the caller must
// not use it concurrently. `on_file` runs on that thread, in input order.
#ifndef MOCAPDB_SEARCH_IMPORT_BATCH_H_
#define MOCAPDB_SEARCH_IMPORT_BATCH_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "importers/motion_files.h"
#include "model/motion.h"
#include "model/status.h"
#include "search/configuration.h"
#include "storage/archive.h"

namespace mocapdb::search {

struct ImportBatchOptions {
  ParseOptions parse;          // AMC frame rate and skeleton
  std::string labels_pattern;  // labels from the file stem ('{dataset}_{content}_...'); "" = none
  bool sidecars = true;        // labels from NAME.json beside the file
  Labels tags;                 // applied to every file, over the others
  int jobs = 1;                // parsing threads, >= 1
  // Test hook (tests/search/import_batch_test.cc): called on the worker before file i is read; an
  // exception it throws stands for a defect in that file's parse. Empty in production.
  std::function<void(size_t)> before_parse;
  // Test hook: called on the store thread before motion k (0-based, per file) of file i is
  // stored; an exception it throws stands for a failed store. Empty in production.
  std::function<void(size_t i, size_t k)> before_store;
};

// What became of one motion of a file (of the file, when it failed).
struct ImportedFile {
  std::filesystem::path path;
  size_t file = 0;                    // index of `path` in ImportFiles' input
  std::string animation;              // when the file holds several: this motion's animation
  Status status;                      // OK, or why nothing of the file was stored (names the file)
  PutKind kind = PutKind::kInserted;  // when status is OK
  int64_t motion_id = 0;              // when status is OK
  std::string name;                   // the motion's name (when parsed)
  int frames = 0;
  std::string format;    // what the content is ("bvh", "c3d", ...), empty when unreadable
  std::string skeleton;  // AMC: the ASF file used
  std::string note;      // Archive::Put's note (an update, a skip)
  std::vector<std::string> warnings;  // sidecar warnings, joints left out ("<path>: ...")
};

// One file's worker part on its bytes: hash, parse, label (sidecar read from beside `path` when
// options.sidecars) and prepare for `config`. Every failure is a Status in outcome (naming the
// file); what to store is set when outcome.status is OK. Exceptions of a defect are not caught
// here (ImportFiles catches them; the fuzz targets want to see them). Thread-safe.
struct PreparedFile {
  ImportedFile outcome;
  Motion motion;
  std::string hash;
  StoredPreparation preparation;
};
PreparedFile PrepareFileBytes(std::string_view bytes, const std::filesystem::path& path,
                              const ImportBatchOptions& options, const CurrentConfig& config);
// The same for every motion of the file (ParseMotions): one PreparedFile per animation of a
// scene file holding several, in file order (outcome.animation set, source, hash and messages as
// the header comment says), else one. When the file or any of its animations fails: exactly one
// element, whose outcome.status says why ("<path>#<animation>: ..." for an animation), and
// nothing to store. PrepareFileBytes is its first element. Thread-safe.
std::vector<PreparedFile> PrepareFileMotions(std::string_view bytes,
                                             const std::filesystem::path& path,
                                             const ImportBatchOptions& options,
                                             const CurrentConfig& config);

// Imports `files` into `archive` prepared for `config`, calling `on_file(i, outcome)` with each
// outcome and the index i of its file, in input order, once its batch is stored (may be empty).
// A file gets one outcome per stored motion (several for a scene file holding several
// animations, in file order), or one failed outcome; the returned vector holds them all in input
// order. Never fails as a whole: per-file errors are in the outcomes. REQUIRES options.jobs >= 1.
// Cost: parse and prepare on `jobs` threads, one write transaction per batch of files.
std::vector<ImportedFile> ImportFiles(
    Archive* archive, const CurrentConfig& config, const std::vector<std::filesystem::path>& files,
    const ImportBatchOptions& options,
    const std::function<void(size_t, const ImportedFile&)>& on_file);

// The warning for joints that Prepare left out ("left out 33 of 66 joints with no valid frame:
// marker_34, marker_35, ..."; at most 8 names listed), or "" when none were.
std::string LeftOutWarning(const engine::Prepared& prepared, int joint_count);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_IMPORT_BATCH_H_
