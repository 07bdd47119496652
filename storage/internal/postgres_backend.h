// File: storage/internal/postgres_backend.h
//
// Private to storage/: the archive in a PostgreSQL database (schema `mocapdb`,
// postgres_schema.h), through libpq. Every contract is Archive's (archive.h); what is
// PostgreSQL's own:
// - Reads run in REPEATABLE READ READ ONLY transactions (one snapshot of committed data);
//   writes in READ COMMITTED transactions, several at once from any number of clients.
// - Put's deduplication is the UNIQUE constraint on content_hash (INSERT ... ON CONFLICT DO
//   NOTHING), so two clients storing the same bytes at the same moment store them once: the
//   second gets kSkipped, never a duplicate or an error.
// - Saves of one configuration's indexes take the advisory lock (kPgAdvisoryLockClass,
//   configuration id) inside their transaction: concurrent rebuilds replace the stored index
//   one after the other, and a reader sees one whole save (its fingerprint says whether it
//   matches the summaries it read).
// - --where runs in a read-only transaction under statement_timeout (kFilterTimeoutMs): the
//   server refuses any write, and a runaway expression ends as InvalidArgument "--where: ...".
// - A read-only open sets default_transaction_read_only; busy_timeout_ms is lock_timeout.
// - Privileges are the server's: a role without INSERT on mocapdb.motions opens as a read-only
//   handle (NotSupported "...: role alice may only read this archive (permission denied for
//   table motions; ...)" from a write); any other missing privilege is the server's
//   NotSupported "permission denied for table ..." and nothing is written.
#ifndef MOCAPDB_STORAGE_INTERNAL_POSTGRES_BACKEND_H_
#define MOCAPDB_STORAGE_INTERNAL_POSTGRES_BACKEND_H_

#include <memory>
#include <string>

#include "storage/backend.h"
#include "storage/internal/pg_connection.h"

namespace mocapdb::storage::internal {

// How long a --where filter may run on the server before it is cancelled.
inline constexpr int kFilterTimeoutMs = 30'000;

class PostgresBackend final : public Backend {
 public:
  // Archive::Open for a PostgreSQL location; `display` receives the location to name in
  // messages and Archive::path() (no password).
  static Result<std::unique_ptr<Backend>> Open(std::string_view location,
                                               const OpenOptions& options, std::string* display);
  ~PostgresBackend() override;

  Result<PutResult> Put(const Motion& motion, std::string_view content_hash,
                        const StoredPreparation* preparation) override;
  Result<Configuration> SetCurrentConfiguration(std::string_view key) override;
  Result<Configuration> CurrentConfiguration() const override;
  Result<std::vector<Configuration>> Configurations() const override;
  Status PutPreparations(const std::vector<StoredPreparation>& rows) override;
  Result<std::vector<int64_t>> MissingPreparations(int64_t configuration_id) const override;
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
  ArchiveKind kind() const override { return ArchiveKind::kPostgres; }
  void* postgres_handle() const override { return conn_.get(); }

 private:
  PostgresBackend(PgConnection conn, std::string display, bool read_only, int schema_version);

  Status CheckWritable() const;
  // The ids passing `where_sql`, inside the caller's read transaction.
  Result<std::vector<int64_t>> RunFilter(std::string_view where_sql) const;
  // The rows of `ids` (ascending), with labels, inside the caller's read transaction.
  Result<std::vector<MotionInfo>> ReadInfos(const std::vector<int64_t>& ids) const;
  Status WritePreparation(const StoredPreparation& row, std::string_view place);
  Status LockIndexes(int64_t configuration_id, std::string_view place);

  PgConnection conn_;
  std::string place_;
  bool read_only_ = false;
  std::string reader_role_;  // set when the role has no INSERT on the motions: it only reads
  int schema_version_ = 0;
};

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_POSTGRES_BACKEND_H_
