// File: storage/internal/pg_connection.h
//
// Private to storage/: thin RAII wrappers over libpq, so that the PostgreSQL backend reads as a
// sequence of checked steps like the SQLite one (statement.h). PgConnection owns one PGconn;
// PgResult one PGresult whose rows are read in binary format (integers, doubles, text, bytea);
// PgParams holds the parameters of one statement, sent in binary where it matters (bytea);
// PgTransaction owns BEGIN ... COMMIT and rolls back when it goes out of scope uncommitted.
// Every statement is sent with PQexecParams (the extended protocol: exactly one statement per
// call, parameters never spliced into text). libpq-fe.h stays in the .cc (house rule 2).
// Not thread-safe: a connection belongs to one thread.
#ifndef MOCAPDB_STORAGE_INTERNAL_PG_CONNECTION_H_
#define MOCAPDB_STORAGE_INTERNAL_PG_CONNECTION_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "model/status.h"

typedef struct pg_conn PGconn;      // libpq's connection type
typedef struct pg_result PGresult;  // libpq's result type

namespace mocapdb::storage::internal {

// The parameters of one statement ($1, $2, ... in the order added).
class PgParams {
 public:
  PgParams& Int64(int64_t value);
  PgParams& Double(double value);
  PgParams& Text(std::string_view value);
  // Sent as binary bytea; the bytes are copied.
  PgParams& Bytes(std::string_view value);
  // A bigint[] in its text form ("{1,2,3}").
  PgParams& Int64Array(const std::vector<int64_t>& values);

  int size() const { return static_cast<int>(values_.size()); }
  const char* const* values() const { return pointers_.data(); }
  const int* lengths() const { return lengths_.data(); }
  const int* formats() const { return formats_.data(); }

 private:
  void Add(std::string bytes, int format);
  std::vector<std::string> values_;
  std::vector<const char*> pointers_;
  std::vector<int> lengths_;
  std::vector<int> formats_;
};

// One result in binary format. Accessors check the column's type and REQUIRE a valid row and
// column; a NULL reads as 0, "" or empty.
class PgResult {
 public:
  PgResult() = default;
  explicit PgResult(PGresult* result);
  int rows() const;
  bool IsNull(int row, int column) const;
  // int2, int4 or int8.
  int64_t Int64(int row, int column) const;
  // float4 or float8.
  double Double(int row, int column) const;
  // text, varchar, name: the bytes as sent (UTF-8).
  std::string Text(int row, int column) const;
  // bytea: the raw bytes, without a copy; valid while this result lives.
  std::string_view Bytes(int row, int column) const;
  // The command tag ("INSERT 0 1", "COMMIT", "ROLLBACK").
  std::string command_tag() const;

 private:
  struct Clear {
    void operator()(PGresult* result) const;
  };
  std::unique_ptr<PGresult, Clear> result_;
};

// What a failed statement reports: its SQLSTATE ("23505") and the server's primary message.
struct PgError {
  std::string sqlstate;
  std::string message;
};

// Maps a SQLSTATE to a Status "place: message": connection errors (class 08, 57P0x) -> IOError;
// serialization failure, deadlock, lock_not_available, query_canceled -> Busy;
// insufficient_privilege and read_only_sql_transaction -> NotSupported; data corruption (XX001,
// XX002) -> Corruption; integrity and data exceptions (classes 22, 23) -> InvalidArgument;
// anything else (a bad statement of ours) -> Internal.
Status PgStatus(const PgError& error, std::string_view place);

// PgConnection::Exec on a connection this code does not own (Archive::postgres_handle()).
Result<PgResult> PgExec(PGconn* conn, std::string_view sql, const PgParams& params,
                        std::string_view place, PgError* error = nullptr);

// What a conninfo asks of its servers, read without connecting (PQconninfoParse).
struct PgHostList {
  // Entries of its host (or hostaddr) list: "host=a,b" or "postgresql://a:1,b:2/db" give 2;
  // 1 when it names none (libpq's default host).
  int hosts = 1;
  // Its target_session_attrs as given ("prefer-standby", "read-write", ...); empty if absent.
  std::string target_session_attrs;
};
// InvalidArgument "postgresql: malformed connection string: ..." when libpq cannot parse it.
Result<PgHostList> ParsePgHosts(std::string_view conninfo);

class PgConnection {
 public:
  // Connects to `conninfo` (a URI or keyword/value string, libpq's environment and service
  // files applying) with a connect_timeout of 10 s unless it names one. A non-empty
  // `target_session_attrs` overrides the conninfo's (libpq tries the hosts of a list in order
  // until one has the asked attributes). `display` receives the location to name in messages:
  // "postgresql://user@host:port/dbname" of the server connected to (before connecting, or on
  // failure, every host of the list: "postgresql://user@a:5432,b:5433/db"), never the password.
  // IOError "<display>: could not connect: <libpq's message>" when no server answers, refuses,
  // has the asked attributes, or the credentials fail; InvalidArgument for a malformed conninfo.
  static Result<PgConnection> Connect(std::string_view conninfo, std::string* display,
                                      std::string_view target_session_attrs = {});

  PgConnection(PgConnection&&) noexcept;
  PgConnection& operator=(PgConnection&&) noexcept;
  ~PgConnection();

  // Runs one statement with `params`; results in binary format. On failure the SQLSTATE and
  // message go to `error` when given, and the Status is PgStatus(error, place).
  Result<PgResult> Exec(std::string_view sql, const PgParams& params, std::string_view place,
                        PgError* error = nullptr) const;
  Result<PgResult> Exec(std::string_view sql, std::string_view place,
                        PgError* error = nullptr) const {
    return Exec(sql, PgParams(), place, error);
  }

  PGconn* get() const { return conn_.get(); }

 private:
  struct Finish {
    void operator()(PGconn* conn) const;
  };
  explicit PgConnection(PGconn* conn);
  std::unique_ptr<PGconn, Finish> conn_;
};

// BEGIN ... COMMIT. A read transaction is REPEATABLE READ READ ONLY: every statement of it
// sees one snapshot of committed data, as a SQLite read transaction does. A write transaction
// is READ COMMITTED: constraints and row locks, not snapshots, keep concurrent writers
// consistent. Rolls back on destruction unless committed.
class PgTransaction {
 public:
  enum class Kind { kRead, kWrite };
  static Result<PgTransaction> Begin(const PgConnection& conn, Kind kind, std::string_view place);
  PgTransaction(PgTransaction&& other) noexcept;
  PgTransaction& operator=(PgTransaction&&) = delete;
  ~PgTransaction();
  Status Commit();

 private:
  PgTransaction(const PgConnection* conn, std::string place) : conn_(conn), place_(place) {}
  const PgConnection* conn_;
  std::string place_;
};

// `text` as an SQL string literal ('it''s') or a quoted identifier ("a""b"). Pure.
std::string PgLiteral(std::string_view text);
std::string PgIdentifier(std::string_view text);

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_PG_CONNECTION_H_
