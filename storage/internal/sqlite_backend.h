// File: storage/internal/sqlite_backend.h
//
// Private to storage/: the archive in one SQLite file (the embedded default). Every contract is
// Archive's (archive.h); what is SQLite's own: the file is in WAL mode (readers never block, one
// writer at a time, BEGIN IMMEDIATE), the schema version is PRAGMA user_version (schema.h), and
// a read-only file system is read as immutable. sqlite_backend.cc holds motions and labels,
// sqlite_prepared_store.cc configurations, prepared rows and indexes.
#ifndef MOCAPDB_STORAGE_INTERNAL_SQLITE_BACKEND_H_
#define MOCAPDB_STORAGE_INTERNAL_SQLITE_BACKEND_H_

#include <filesystem>
#include <memory>
#include <string>

#include "storage/backend.h"
#include "storage/internal/codec.h"
#include "storage/internal/wal_checkpointer.h"

namespace mocapdb::storage::internal {

class SqliteBackend final : public Backend {
 public:
  // Archive::Open for a file path (its SQLite errors).
  static Result<std::unique_ptr<Backend>> Open(const std::filesystem::path& path,
                                               const OpenOptions& options);
  ~SqliteBackend() override;

  Result<PutResult> Put(const Motion& motion, std::string_view content_hash,
                        const StoredPreparation* preparation) override;
  Result<std::vector<PutGroupResult>> PutGroups(
      const std::vector<std::vector<PutRequest>>& groups) override;
  Result<Configuration> SetCurrentConfiguration(std::string_view key) override;
  Result<Configuration> CurrentConfiguration() const override;
  Result<std::vector<Configuration>> Configurations() const override;
  Status PutPreparations(const std::vector<StoredPreparation>& rows) override;
  Result<std::vector<int64_t>> MissingPreparations(int64_t configuration_id) const override;
  Result<std::vector<StoredPreparation>> LoadSequencePrefixes(
      int64_t configuration_id, const std::vector<int64_t>& ids, size_t head_bytes,
      const Archive::PrefixLength& prefix_length) const override;
  Result<std::vector<StoredPreparation>> LoadPreparations(int64_t configuration_id,
                                                          const std::vector<int64_t>* ids,
                                                          bool with_sequences) const override;
  Status SaveIndex(const StoredIndex& index) override;
  Result<StoredIndex> LoadIndex(int64_t configuration_id) const override;
  Status SaveWindowIndex(const std::vector<StoredIndex>& parts) override;
  Result<StoredIndex> LoadWindowIndexPart(int64_t configuration_id, int part) const override;
  Result<std::vector<MotionInfo>> List(std::string_view where_sql) const override;
  Result<std::vector<int64_t>> ListIds(std::string_view where_sql) const override;
  Result<std::map<std::string, std::vector<std::string>>> LabelValues() const override;
  Result<int64_t> MotionCount() const override;
  Result<MotionInfo> Info(int64_t id) const override;
  Result<MotionInfo> Resolve(std::string_view id_or_name) const override;
  Result<Motion> Load(int64_t id) const override;
  Status Remove(const std::vector<int64_t>& ids) override;
  Status SetLabel(int64_t id, std::string_view key, std::string_view value) override;
  Result<int64_t> PutSuggestedLabels(const std::vector<LabelSuggestion>& rows) override;
  Result<std::string> AcceptSuggestedLabel(int64_t id, std::string_view key) override;
  Status RejectSuggestedLabel(int64_t id, std::string_view key) override;
  int schema_version() const override { return schema_version_; }
  ArchiveKind kind() const override { return ArchiveKind::kSqlite; }
  sqlite3* sqlite_handle() const override { return db_.get(); }

 private:
  struct Closer {
    void operator()(sqlite3* db) const;
  };
  SqliteBackend(std::filesystem::path path, std::unique_ptr<sqlite3, Closer> db, bool read_only,
                int schema_version);

  Status CheckWritable() const override;
  std::string Place() const;
  // Put's writes inside an open write transaction, the frames encoded in `blobs`; writes
  // nothing for a skip. The caller commits or rolls back.
  Result<PutResult> PutInTransaction(const Motion& motion, std::string_view content_hash,
                                     const StoredPreparation* preparation,
                                     const MotionBlobs& blobs);

  std::filesystem::path path_;
  std::unique_ptr<sqlite3, Closer> db_;
  bool read_only_ = false;
  int schema_version_ = 0;
  // PutGroups' checkpoints, started by its first call; after db_ so that it closes first and the
  // writer's close is the last (which copies what is left of the WAL and removes it).
  std::unique_ptr<WalCheckpointer> checkpointer_;
  int wal_frames_ = 0;  // the WAL's frames after PutGroups' last commit
};

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_SQLITE_BACKEND_H_
