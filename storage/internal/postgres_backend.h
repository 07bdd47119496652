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
// - Replicas: a hot standby (pg_is_in_recovery) opens as a read-only handle (NotSupported
//   "...: the server is a hot standby ..." from a write). A location listing several hosts
//   (host=a,b or postgresql://a:5432,b:5433/db) whose target_session_attrs is absent, any,
//   prefer-standby, standby or read-only is replicated: every open connects to a standby
//   (target_session_attrs prefer-standby, or the one asked; a primary when no standby
//   answers) and reads there; a writable handle connects to the primary (read-write) at its
//   first write (or at open, to create or migrate the schema), and from its first write of
//   data (Put, Remove, SetLabel, preparations, configuration) reads its own writes there.
//   No primary reachable: the write fails with IOError naming every host, and an index save
//   with NotSupported (the index stays in memory). Index saves go to the primary and do not move
//   the reads; the indexes a standby reads carry the fingerprint of the summaries they were built
//   from, so a reader uses one only if it matches the summaries it read there. Every message names
//   the server it came from. target_session_attrs read-write or primary: one connection, as
//   for a single host. After a failover the same host list finds the promoted server.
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
  // The connection for the handle's kind: a read-only handle's (a standby's when replicated),
  // a writable one's primary (connected now if it was not yet).
  void* postgres_handle() const override;

 private:
  PostgresBackend(PgConnection conn, std::string display, bool read_only, int schema_version);

  // Ok, or why this handle may not write: the reader role, a standby named alone, a read-only
  // open, or (IOError) no primary reachable for a replicated handle's first write.
  Status CheckWritable() const override;
  // CheckWritable for an index save, with no primary reachable as NotSupported (the session
  // then keeps its index in memory, as on a read-only handle).
  Status CheckIndexWritable() const;
  // A replicated writable handle's primary, connected at its first write: the standby's
  // connection becomes read_. Ok at once when connected already.
  Status ConnectPrimary() const;
  // Where reads go: the standby's connection of a replicated writable handle until its first
  // write of data, else the main one.
  const PgConnection& reader() const { return read_ != nullptr && !wrote_ ? *read_ : conn_; }
  const std::string& read_place() const {
    return read_ != nullptr && !wrote_ ? read_place_ : place_;
  }
  // The ids passing `where_sql`, inside the caller's read transaction.
  Result<std::vector<int64_t>> RunFilter(std::string_view where_sql) const;
  // The rows of `ids` (ascending), with labels, inside the caller's read transaction.
  Result<std::vector<MotionInfo>> ReadInfos(const std::vector<int64_t>& ids) const;
  Status WritePreparation(const StoredPreparation& row, std::string_view place);
  Status LockIndexes(int64_t configuration_id, std::string_view place);

  // Mutable: a replicated writable handle connects to its primary at its first write
  // (ConnectPrimary, from the const CheckWritable and postgres_handle).
  mutable PgConnection conn_;  // writes, and every read of a handle without read_
  mutable std::string place_;
  mutable std::unique_ptr<PgConnection> read_;  // a standby's, for reads (replicated handles)
  mutable std::string read_place_;
  mutable bool deferred_ = false;  // conn_ is the standby's; the primary is not yet connected
  std::string location_;           // the conninfo, while deferred_
  std::string lock_timeout_;       // the primary's session setting, while deferred_
  bool wrote_ = false;             // a write of data was made: reads go to conn_ from then on
  bool standby_ = false;           // conn_ is a hot standby: a read-only handle
  bool read_only_ = false;
  std::string reader_role_;  // set when the role has no INSERT on the motions: it only reads
  int schema_version_ = 0;
};

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_POSTGRES_BACKEND_H_
