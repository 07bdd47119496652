// File: sql/postgres/spi_reader.h
//
// Private to the PostgreSQL extension: a read-only storage::Backend (storage/backend.h) over the
// Server Programming Interface, so that a search session inside the server reads the archive of
// the calling database in the calling transaction (its snapshot, its role's privileges), with
// the same SQL as the libpq backend (storage/postgres_queries.h).
//
// Error discipline (PostgreSQL errors longjmp; C++ must never be unwound by one, and no C++
// exception may cross PostgreSQL's frames): every SPI call and every conversion of its results
// runs inside PG_TRY in a frame holding only trivially destructible locals. A PostgreSQL error
// there is copied, flushed and turned into a Status; the reader is then poisoned (every later
// call fails at once, making no PostgreSQL call) and the caller, once its C++ objects are gone,
// re-raises the error with RethrowIfFailed. Writes are NotSupported. Single-threaded: only the
// backend's main thread may call it.
#ifndef MOCAPDB_SQL_POSTGRES_SPI_READER_H_
#define MOCAPDB_SQL_POSTGRES_SPI_READER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "storage/backend.h"

namespace mocapdb::sql::postgres {

// One value of a result row: integers (int2/4/8, bool), floating point (float4/8) or bytes
// (text, bytea).
struct SpiCell {
  bool null = true;
  int64_t integer = 0;
  double real = 0;
  std::string bytes;
};

// A result, row after row.
struct SpiRows {
  int columns = 0;
  std::vector<SpiCell> cells;  // rows() x columns
  int rows() const { return columns == 0 ? 0 : static_cast<int>(cells.size()) / columns; }
  const SpiCell& at(int row, int column) const { return cells[row * columns + column]; }
};

class SpiReader final : public storage::Backend {
 public:
  // REQUIRES: SPI_connect() was called by the caller, which calls SPI_finish() after this
  // reader is gone (when no error was raised).
  SpiReader() = default;

  // Runs `sql` read-only with text parameters. Errors: a PostgreSQL error as Status
  // ("<place>: <message>", InvalidArgument for the user's SQL, Cancelled for a cancel or
  // timeout, IOError otherwise); once one happened, every call returns it again.
  Result<SpiRows> Query(std::string_view sql, const std::vector<std::string>& params,
                        std::string_view place) const;

  Status CheckWritable() const override { return ReadOnly(); }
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
  int schema_version() const override;
  ArchiveKind kind() const override { return ArchiveKind::kPostgres; }

 private:
  Result<std::vector<MotionInfo>> ReadInfos(const std::vector<int64_t>& ids) const;
  Status ReadOnly() const;
};

// Raises the PostgreSQL error a reader caught, if any (ereport(ERROR) with its SQLSTATE and
// message); returns otherwise. Call with no C++ object of the extension alive on the stack.
void RethrowIfFailed();

// Forgets a caught error without raising it (the start of each SQL function call).
void ClearFailure();

}  // namespace mocapdb::sql::postgres

#endif  // MOCAPDB_SQL_POSTGRES_SPI_READER_H_
