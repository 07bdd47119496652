// File: storage/archive_check.h
//
// The archive's own consistency check (`mocapdb check DB`): everything SQLite and mocapdb can
// verify about an archive without its source files, reported as a list of findings rather than a
// first error, so that one run says everything that is wrong. It checks, in this order:
//   1. PRAGMA integrity_check and PRAGMA foreign_key_check (SQLite's own structure);
//   2. every motion: its skeleton row decodes and agrees with the row's counts, its frames row
//      exists and its positions and channels blobs have the right sizes and finite values, its
//      content hash is 32 lower-case hex digits (and, with verify_sources, still equals the hash
//      of its source file when that file exists);
//   3. the current configuration: every motion has a stored row for it, summaries all have one
//      length and finite values, and the caller's hooks accept each row and the key;
//   4. the persisted coarse index of the current configuration: its point count and (through the
//      hook) its decoded content against the stored summaries.
// storage/ cannot decode prepared sequences or FLANN indexes (engine/ is not below it), so those
// checks are hooks the caller supplies (cli/check_command.cc wires engine::DecodePrepared,
// search::PrepareForStorage and engine::CoarseIndex). Without hooks the storage-level checks still
// run.
//
// Severity: an error is damage (exit 5 in the CLI); a warning is a state the next writer repairs
// by itself (a motion not yet prepared for a new configuration, a stored index older than the
// summaries it covers, as after an interrupted import or reindex) or a fact outside the archive
// (a source file changed since import).
//
// Thread safety: CheckArchive uses the Archive's connection, so it has the Archive's rules (one
// thread). It only reads, in one snapshot per motion; a concurrent writer is never blocked.
#ifndef MOCAPDB_STORAGE_ARCHIVE_CHECK_H_
#define MOCAPDB_STORAGE_ARCHIVE_CHECK_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "model/motion.h"
#include "model/status.h"
#include "storage/archive.h"

namespace mocapdb {

// How bad a finding is. Values may be printed ("error", "warning"); not persistent.
enum class CheckSeverity { kError, kWarning };

// One thing wrong with the archive. Plain data.
struct CheckFinding {
  CheckSeverity severity = CheckSeverity::kError;
  // What was checked, one of: "integrity", "foreign_key", "motion", "frames", "content_hash",
  // "source", "configuration", "preparation", "index", "window_index". Stable: scripts may match on
  // it.
  std::string check;
  int64_t motion_id = 0;    // the motion concerned; 0 when the finding is about no one motion
  std::string motion_name;  // its name when known
  std::string message;      // what is wrong, e.g. "positions blob has 1000 bytes, expected 1024"
};

// The outcome of CheckArchive. Plain data.
struct CheckReport {
  int64_t motions = 0;                 // motions examined
  int64_t configuration_id = 0;        // the current configuration; 0 when there is none
  std::string configuration_key;       // its key text
  int64_t preparations_checked = 0;    // stored rows of the current configuration examined
  bool index_checked = false;          // a stored index existed and was examined
  bool window_index_checked = false;   // a stored window index existed and was examined
  std::vector<CheckFinding> findings;  // in check order, then by motion id
  bool truncated = false;              // more than ArchiveCheckOptions::max_findings were found

  // No finding of severity kError.
  bool healthy() const;
  int errors() const;
  int warnings() const;
};

// Hooks and limits of CheckArchive. Behaviour first, then performance.
struct ArchiveCheckOptions {
  // Called once with the current configuration (when there is one); a non-OK Status becomes an
  // error finding "configuration" with its message. Use: does the key parse.
  std::function<Status(const Configuration& configuration)> check_configuration;
  // Called for each motion's stored row of the current configuration, with the motion as Load
  // returns it (only for motions whose own data passed); a non-OK Status becomes an error
  // finding "preparation" naming the motion. Use: the sequences decode and equal a fresh
  // preparation of the motion with the configuration.
  std::function<Status(const Motion& motion, const StoredPreparation& row)> check_preparation;
  // Called when the current configuration has a stored index, with the ids and summaries of
  // every stored row (ascending id). Return an error Status for damage (the index does not
  // decode, or disagrees with its own stored fingerprint) and set *stale for an index that is
  // intact but older than the summaries (the next search session updates it); *stale becomes a
  // warning finding "index" with `stale_note`.
  std::function<Status(const StoredIndex& index, const std::vector<int64_t>& ids,
                       const std::vector<std::vector<float>>& summaries, bool* stale,
                       std::string* stale_note)>
      check_index;
  // The same for the window index of partial queries, when the current configuration has one:
  // `parts` are its stored parts in order (part 0, the header, first). A missing window index is
  // no finding (the first partial query builds it). Findings "window_index".
  std::function<Status(const std::vector<StoredIndex>& parts, const std::vector<int64_t>& ids,
                       const std::vector<std::vector<float>>& summaries, bool* stale,
                       std::string* stale_note)>
      check_window_index;
  // Re-hash each motion's source file when it still exists and warn when it changed. Default
  // false: source files are outside the archive. Cost: reading every source file.
  bool verify_sources = false;
  // Stop collecting after this many findings (the report says truncated). Default 1000.
  int max_findings = 1000;
};

// Runs every check above on `archive` and returns the findings (an empty list for a healthy
// archive). Damage is never an error of this function: it is a finding. Errors only when the
// check itself cannot run: IOError/Busy from SQLite when the file cannot be read at all.
// A read-only Archive is fine. Cost: reads every blob once, O(archive bytes), plus the hooks'
// cost (re-preparing every motion is about a millisecond each).
Result<CheckReport> CheckArchive(const Archive& archive, const ArchiveCheckOptions& options = {});

// "error" or "warning".
const char* CheckSeverityName(CheckSeverity severity);

}  // namespace mocapdb

#endif  // MOCAPDB_STORAGE_ARCHIVE_CHECK_H_
