// File: storage/backend.h
//
// The one storage interface behind Archive (archive.h). Two implementations live in storage/:
// SqliteBackend (internal/sqlite_backend.h, the embedded default) and PostgresBackend
// (internal/postgres_backend.h, over libpq); a third, read-only one lives where only it can
// run: the PostgreSQL extension's reader of the calling transaction (sql/postgres/). Archive
// forwards every call (Archive::FromBackend wraps any implementation); each method's contract
// (errors, transactions, costs) is the Archive method's of the same name, and the storage
// implementations are held to it by one parametrised suite (tests/storage). Not thread-safe
// (one per thread), like Archive.
#ifndef MOCAPDB_STORAGE_BACKEND_H_
#define MOCAPDB_STORAGE_BACKEND_H_

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"
#include "storage/archive.h"

struct sqlite3;

namespace mocapdb::storage {

class Backend {
 public:
  virtual ~Backend() = default;

  // Archive::CheckWritable.
  virtual Status CheckWritable() const = 0;

  // `preparation` may be null (Archive::Put without one).
  virtual Result<PutResult> Put(const Motion& motion, std::string_view content_hash,
                                const StoredPreparation* preparation) = 0;
  // The default stores each motion by Put and undoes a failed group by Remove (PostgreSQL's
  // behaviour as Archive::PutGroups documents it); SqliteBackend overrides it.
  virtual Result<std::vector<PutGroupResult>> PutGroups(
      const std::vector<std::vector<PutRequest>>& groups);

  virtual Result<Configuration> SetCurrentConfiguration(std::string_view key) = 0;
  virtual Result<Configuration> CurrentConfiguration() const = 0;
  virtual Result<std::vector<Configuration>> Configurations() const = 0;

  virtual Status PutPreparations(const std::vector<StoredPreparation>& rows) = 0;
  virtual Result<std::vector<int64_t>> MissingPreparations(int64_t configuration_id) const = 0;
  virtual Result<std::vector<StoredPreparation>> LoadPreparations(int64_t configuration_id,
                                                                  const std::vector<int64_t>* ids,
                                                                  bool with_sequences) const = 0;
  // Default: LoadPreparations of the whole rows, each blob then cut to its prefix.
  virtual Result<std::vector<StoredPreparation>> LoadSequencePrefixes(
      int64_t configuration_id, const std::vector<int64_t>& ids, size_t head_bytes,
      const Archive::PrefixLength& prefix_length) const;

  virtual Status SaveIndex(const StoredIndex& index) = 0;
  virtual Result<StoredIndex> LoadIndex(int64_t configuration_id) const = 0;
  virtual Status SaveWindowIndex(const std::vector<StoredIndex>& parts) = 0;
  virtual Result<StoredIndex> LoadWindowIndexPart(int64_t configuration_id, int part) const = 0;

  virtual Result<std::vector<MotionInfo>> List(std::string_view where_sql) const = 0;
  virtual Result<std::vector<int64_t>> ListIds(std::string_view where_sql) const = 0;
  virtual Result<std::map<std::string, std::vector<std::string>>> LabelValues() const = 0;
  virtual Result<int64_t> MotionCount() const = 0;
  virtual Result<MotionInfo> Info(int64_t id) const = 0;
  virtual Result<MotionInfo> Resolve(std::string_view id_or_name) const = 0;
  virtual Result<Motion> Load(int64_t id) const = 0;
  virtual Status Remove(const std::vector<int64_t>& ids) = 0;
  virtual Status SetLabel(int64_t id, std::string_view key, std::string_view value) = 0;
  // Suggested labels (schema v5). A backend that cannot write them (a read-only reader) keeps
  // these defaults: NotSupported "suggested labels: read-only archive".
  virtual Result<int64_t> PutSuggestedLabels(const std::vector<LabelSuggestion>& rows);
  virtual Result<std::string> AcceptSuggestedLabel(int64_t id, std::string_view key);
  virtual Status RejectSuggestedLabel(int64_t id, std::string_view key);

  virtual int schema_version() const = 0;
  virtual ArchiveKind kind() const = 0;
  // The SQLite connection, or null for other backends.
  virtual sqlite3* sqlite_handle() const { return nullptr; }
  // The libpq connection (PGconn*), or null for other backends.
  virtual void* postgres_handle() const { return nullptr; }
};

// Checks a Motion before anything is written, for every backend: InvalidArgument "<name>: ..."
// as Archive::Put documents. Pure.
Status ValidateForPut(const Motion& motion, std::string_view content_hash);

// The checks of Archive::PutSuggestedLabels on one row: InvalidArgument "<place>: motion 3:
// suggested label: ..." for an empty key or value or a confidence outside [0, 1]. Pure.
Status ValidateSuggestion(const LabelSuggestion& row, std::string_view place);

// Parses `id_or_name` as Resolve reads it: true and the id when it is a decimal number.
bool ParseMotionId(std::string_view id_or_name, int64_t* id);

// The view columns of label keys for --where filters (sorted, distinct keys): the key itself,
// or "label_<key>" when it equals a motion field or an earlier column case-insensitively, with
// "_2", "_3", ... appended while still taken. Every backend names them so. Pure.
std::vector<std::string> LabelColumnNames(const std::vector<std::string>& keys);

}  // namespace mocapdb::storage

#endif  // MOCAPDB_STORAGE_BACKEND_H_
