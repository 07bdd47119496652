// A user's SQL text on a PostgreSQL archive's connection: see postgres_sql.h.
#include "storage/postgres_sql.h"

#include <libpq-fe.h>
#include <poll.h>

#include <cstdlib>
#include <memory>

namespace mocapdb {
namespace {

struct ResultClear {
  void operator()(PGresult* r) const { PQclear(r); }
};
using ResultPtr = std::unique_ptr<PGresult, ResultClear>;

// A setting's current value (SHOW), or "" when it cannot be read.
std::string Setting(PGconn* conn, const char* name) {
  const std::string sql = std::string("SHOW ") + name;
  ResultPtr r(PQexec(conn, sql.c_str()));
  if (PQresultStatus(r.get()) != PGRES_TUPLES_OK || PQntuples(r.get()) != 1) return "";
  return PQgetvalue(r.get(), 0, 0);
}

// set_config(name, value, false): the value as a parameter, never spliced into the text.
bool SetSetting(PGconn* conn, const char* name, const std::string& value) {
  const char* params[] = {name, value.c_str()};
  ResultPtr r(PQexecParams(conn, "SELECT set_config($1, $2, false)", 2, nullptr, params, nullptr,
                           nullptr, 0));
  return PQresultStatus(r.get()) == PGRES_TUPLES_OK;
}

// A value (text format) as the cell SQLite would give for it (postgres_sql.h).
SqlCell Cell(const PGresult* result, int row, int column) {
  SqlCell v;
  if (PQgetisnull(result, row, column)) return v;
  const char* text = PQgetvalue(result, row, column);
  switch (PQftype(result, column)) {
    case 20:  // int8
    case 21:  // int2
    case 23:  // int4
      v.type = SqlCell::Type::kInteger;
      v.integer = std::strtoll(text, nullptr, 10);
      return v;
    case 700:   // float4
    case 701:   // float8
    case 1700:  // numeric
      v.type = SqlCell::Type::kReal;
      v.real = std::strtod(text, nullptr);
      return v;
    case 16:  // bool
      v.type = SqlCell::Type::kInteger;
      v.integer = text[0] == 't';
      return v;
    case 17: {  // bytea, "\x..." in text format
      size_t length = 0;
      unsigned char* bytes = PQunescapeBytea(reinterpret_cast<const unsigned char*>(text), &length);
      v.type = SqlCell::Type::kBlob;
      if (bytes != nullptr) v.text.assign(reinterpret_cast<const char*>(bytes), length);
      PQfreemem(bytes);
      return v;
    }
    default:
      v.type = SqlCell::Type::kText;
      v.text.assign(text, static_cast<size_t>(PQgetlength(result, row, column)));
      return v;
  }
}

// Cancels the connection's running statement on the server (best effort: the server answers
// the statement with SQLSTATE 57014, or it had finished already).
void CancelOnServer(PGconn* conn) {
  PGcancel* cancel = PQgetCancel(conn);
  if (cancel == nullptr) return;
  char error[256];
  PQcancel(cancel, error, sizeof error);
  PQfreeCancel(cancel);
}

// The next result of the running text, waiting in 20 ms slices and asking `cancelled` between
// them; null when the text is done.
PGresult* NextResult(PGconn* conn, const PostgresSqlOptions& options, bool* cancel_sent) {
  while (options.cancelled && PQisBusy(conn)) {
    if (!*cancel_sent && options.cancelled()) {
      CancelOnServer(conn);
      *cancel_sent = true;
    }
    pollfd socket{PQsocket(conn), POLLIN, 0};
    poll(&socket, 1, 20);
    if (PQconsumeInput(conn) == 0) break;  // a lost connection: PQgetResult reports it
  }
  return PQgetResult(conn);
}

Status StatementError(PGconn* conn, const PGresult* result, int number, std::string_view archive,
                      const PostgresSqlOptions& options, bool cancel_sent) {
  const char* state = PQresultErrorField(result, PG_DIAG_SQLSTATE);
  const char* primary = PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY);
  const std::string sqlstate = state != nullptr ? state : "";
  std::string message = "statement " + std::to_string(number) + ": " +
                        (primary != nullptr ? primary : PQerrorMessage(conn));
  if (sqlstate == "57014" && cancel_sent) return Status::Cancelled("sql", "cancelled");
  if (sqlstate == "57014") return Status::Cancelled("sql", message);
  if (sqlstate == "25006" && !options.write && !options.read_only_hint.empty()) {
    message += " " + options.read_only_hint;
  }
  if (sqlstate.starts_with("08") || PQstatus(conn) == CONNECTION_BAD) {
    return Status::IOError(archive, message);
  }
  if (sqlstate == "40001" || sqlstate == "40P01" || sqlstate == "55P03") {
    return Status::Busy(archive, message);
  }
  // A role that may not write: the status every other command gives it (pg_connection.h).
  if (sqlstate == "42501") return Status::NotSupported("sql", message);
  return Status::InvalidArgument("sql", message);
}

}  // namespace

Result<SqlScriptOutput> RunPostgresSql(const Archive& archive, std::string_view location,
                                       std::string_view sql, const PostgresSqlOptions& options) {
  const std::string display = ArchiveDisplayName(location);
  auto* conn = static_cast<PGconn*>(archive.postgres_handle());
  if (conn == nullptr) {
    return Status::InvalidArgument(display, "not a PostgreSQL archive (RunPostgresSql)");
  }
  const std::string search_path = Setting(conn, "search_path");
  const std::string read_only = Setting(conn, "default_transaction_read_only");
  SetSetting(conn, "search_path", "mocapdb, public");
  if (!options.write) SetSetting(conn, "default_transaction_read_only", "on");

  SqlScriptOutput out;
  Status failure;
  const std::string text(sql);
  bool cancel_sent = false;
  if (PQsendQuery(conn, text.c_str()) == 0) {
    failure = Status::IOError(display, PQerrorMessage(conn));
  } else {
    int number = 0;
    while (PGresult* raw = NextResult(conn, options, &cancel_sent)) {
      ResultPtr result(raw);
      ++number;
      const ExecStatusType status = PQresultStatus(raw);
      if (!failure.ok()) continue;  // read the rest: the connection must end idle
      if (status == PGRES_TUPLES_OK) {
        SqlResultSet set;
        for (int c = 0; c < PQnfields(raw); ++c) set.columns.push_back(PQfname(raw, c));
        for (int r = 0; r < PQntuples(raw); ++r) {
          std::vector<SqlCell> row;
          for (int c = 0; c < PQnfields(raw); ++c) row.push_back(Cell(raw, r, c));
          set.rows.push_back(std::move(row));
        }
        out.sets.push_back(std::move(set));
      } else if (status == PGRES_COMMAND_OK) {
        out.changes += std::strtoll(PQcmdTuples(raw), nullptr, 10);
      } else if (status != PGRES_EMPTY_QUERY) {
        failure = StatementError(conn, raw, number, display, options, cancel_sent);
      }
    }
  }
  if (PQstatus(conn) == CONNECTION_OK && PQtransactionStatus(conn) != PQTRANS_IDLE) {
    ResultPtr rollback(PQexec(conn, "ROLLBACK"));
    if (failure.ok()) {
      failure = Status::InvalidArgument(
          "sql", "the statements left a transaction open (rolled back): end it with COMMIT");
    }
  }
  if (PQstatus(conn) == CONNECTION_OK) {
    if (!search_path.empty()) SetSetting(conn, "search_path", search_path);
    if (!read_only.empty()) SetSetting(conn, "default_transaction_read_only", read_only);
  }
  if (!failure.ok()) return failure;
  return out;
}

}  // namespace mocapdb
