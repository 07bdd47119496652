// `mocapdb sql DB "SQL"`: any SQL against the archive with the similarity functions loaded
// (cli/commands.h has the contract). The archive is checked by Archive::Open first, so a missing,
// foreign or newer file gets the same message as every other command; the SQL then runs on a
// plain connection of its own, opened read-only unless --write.
#include <libpq-fe.h>
#include <sqlite3.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "sql/sqlite_functions.h"
#include "storage/archive.h"

namespace mocapdb::cli {
namespace {

struct Value {
  int type = SQLITE_NULL;
  int64_t integer = 0;
  double real = 0;
  std::string text;  // text, or the bytes of a blob
};

struct ResultSet {
  std::vector<std::string> columns;
  std::vector<std::vector<Value>> rows;
};

std::string Hex(const std::string& bytes) {
  static const char* kDigits = "0123456789abcdef";
  std::string out = "X'";
  for (unsigned char c : bytes) {
    out += kDigits[c >> 4];
    out += kDigits[c & 15];
  }
  return out + "'";
}

std::string RealText(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

// A value as a table cell (NULL spelled out, long blobs summarised) or a CSV field.
std::string Cell(const Value& v, bool csv) {
  switch (v.type) {
    case SQLITE_NULL:
      return csv ? "" : "NULL";
    case SQLITE_INTEGER:
      return std::to_string(v.integer);
    case SQLITE_FLOAT:
      return RealText(v.real);
    case SQLITE_BLOB:
      if (!csv && v.text.size() > 32)
        return "<blob of " + std::to_string(v.text.size()) + " bytes>";
      return Hex(v.text);
    default:
      return v.text;
  }
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

nlohmann::ordered_json JsonValue(const Value& v) {
  switch (v.type) {
    case SQLITE_NULL:
      return nullptr;
    case SQLITE_INTEGER:
      return v.integer;
    case SQLITE_FLOAT:
      return v.real;
    case SQLITE_BLOB:
      return Hex(v.text);
    default:
      return v.text;
  }
}

std::string Render(const std::vector<ResultSet>& sets, const SqlOptions& options) {
  std::string text;
  for (size_t s = 0; s < sets.size(); ++s) {
    const ResultSet& set = sets[s];
    if (options.output.json) {
      nlohmann::ordered_json rows = nlohmann::ordered_json::array();
      for (const auto& row : set.rows) {
        nlohmann::ordered_json object = nlohmann::ordered_json::object();
        for (size_t c = 0; c < row.size(); ++c) object[set.columns[c]] = JsonValue(row[c]);
        rows.push_back(std::move(object));
      }
      text += rows.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    } else if (options.csv) {
      if (s > 0) text += "\n";
      for (size_t c = 0; c < set.columns.size(); ++c) {
        text += (c ? "," : "") + CsvField(set.columns[c]);
      }
      text += "\r\n";
      for (const auto& row : set.rows) {
        for (size_t c = 0; c < row.size(); ++c)
          text += (c ? "," : "") + CsvField(Cell(row[c], true));
        text += "\r\n";
      }
    } else {
      if (s > 0) text += "\n";
      std::vector<int> numeric;
      for (size_t c = 0; c < set.columns.size(); ++c) {
        bool all = !set.rows.empty();
        for (const auto& row : set.rows) {
          all = all && (row[c].type == SQLITE_INTEGER || row[c].type == SQLITE_FLOAT ||
                        row[c].type == SQLITE_NULL);
        }
        if (all) numeric.push_back(static_cast<int>(c));
      }
      Table table(set.columns, numeric);
      for (const auto& row : set.rows) {
        std::vector<std::string> cells;
        for (const Value& v : row) cells.push_back(Cell(v, false));
        table.AddRow(std::move(cells));
      }
      text += table.Render();
      text += std::to_string(set.rows.size()) + " row" + (set.rows.size() == 1 ? "" : "s") + "\n";
    }
  }
  return text;
}

// BEGIN, COMMIT, END, ROLLBACK, SAVEPOINT, RELEASE: the statements that would fight the one
// transaction a --write script runs in.
bool IsTransactionControl(std::string_view sql) {
  size_t i = 0;
  while (i < sql.size() && std::isspace(static_cast<unsigned char>(sql[i]))) ++i;
  std::string word;
  while (i < sql.size() && std::isalpha(static_cast<unsigned char>(sql[i]))) {
    word += static_cast<char>(std::toupper(static_cast<unsigned char>(sql[i++])));
  }
  return word == "BEGIN" || word == "COMMIT" || word == "END" || word == "ROLLBACK" ||
         word == "SAVEPOINT" || word == "RELEASE";
}

Status SqlError(sqlite3* db, int rc, int statement, const SqlOptions& options) {
  std::string message = "sql: statement " + std::to_string(statement) + ": " + sqlite3_errmsg(db);
  if ((rc & 0xff) == SQLITE_BUSY || (rc & 0xff) == SQLITE_LOCKED) {
    return Status::Busy(ArchiveDisplayName(options.archive), message.substr(5));
  }
  if ((rc & 0xff) == SQLITE_READONLY && !options.write) {
    message += " (mocapdb sql opens the archive read-only; pass --write to change it)";
  }
  if ((rc & 0xff) == SQLITE_CORRUPT || (rc & 0xff) == SQLITE_NOTADB) {
    return Status::Corruption(ArchiveDisplayName(options.archive), message.substr(5));
  }
  if ((rc & 0xff) == SQLITE_IOERR || (rc & 0xff) == SQLITE_FULL) {
    return Status::IOError(ArchiveDisplayName(options.archive), message.substr(5));
  }
  return Status::InvalidArgument("sql", message.substr(5));
}

// Runs every statement of the script, collecting the result sets. `statements_run` counts the
// statements that finished. On an error the caller rolls back.
Status RunScript(sqlite3* db, const SqlOptions& options, bool wrapped, std::vector<ResultSet>* sets,
                 int64_t* changes) {
  const char* tail = options.sql.c_str();
  const char* end = tail + options.sql.size();
  int number = 0;
  while (tail < end) {
    sqlite3_stmt* stmt = nullptr;
    const char* next = nullptr;
    const int rc = sqlite3_prepare_v2(db, tail, static_cast<int>(end - tail), &stmt, &next);
    if (rc != SQLITE_OK) return SqlError(db, rc, number + 1, options);
    if (stmt == nullptr) break;  // only whitespace or comments were left
    ++number;
    tail = next;
    if (wrapped && IsTransactionControl(sqlite3_sql(stmt))) {
      sqlite3_finalize(stmt);
      return Status::InvalidArgument(
          "sql", "statement " + std::to_string(number) +
                     ": a --write script runs as one transaction (all or nothing); leave out "
                     "BEGIN, COMMIT, ROLLBACK and SAVEPOINT, or run statements one at a time");
    }
    const int columns = sqlite3_column_count(stmt);
    ResultSet set;
    for (int c = 0; c < columns; ++c) set.columns.push_back(sqlite3_column_name(stmt, c));
    int step;
    while ((step = sqlite3_step(stmt)) == SQLITE_ROW) {
      std::vector<Value> row(columns);
      for (int c = 0; c < columns; ++c) {
        Value& v = row[c];
        v.type = sqlite3_column_type(stmt, c);
        if (v.type == SQLITE_INTEGER) v.integer = sqlite3_column_int64(stmt, c);
        if (v.type == SQLITE_FLOAT) v.real = sqlite3_column_double(stmt, c);
        if (v.type == SQLITE_TEXT || v.type == SQLITE_BLOB) {
          const void* data = v.type == SQLITE_TEXT
                                 ? static_cast<const void*>(sqlite3_column_text(stmt, c))
                                 : sqlite3_column_blob(stmt, c);
          v.text.assign(static_cast<const char*>(data),
                        static_cast<size_t>(sqlite3_column_bytes(stmt, c)));
        }
      }
      set.rows.push_back(std::move(row));
    }
    if (step != SQLITE_DONE) {
      Status error = SqlError(db, step, number, options);
      sqlite3_finalize(stmt);
      return error;
    }
    if (columns > 0) {
      sets->push_back(std::move(set));
    } else {
      *changes += sqlite3_changes64(db);
    }
    sqlite3_finalize(stmt);
  }
  return Status::Ok();
}

int Exec(sqlite3* db, const char* sql) { return sqlite3_exec(db, sql, nullptr, nullptr, nullptr); }

// A PostgreSQL value (text format) as the cell SQLite would give for it: integers and floating
// point as numbers, booleans as 1/0, bytea as a blob, everything else as its text.
Value PostgresValue(const PGresult* result, int row, int column) {
  Value v;
  if (PQgetisnull(result, row, column)) return v;
  const char* text = PQgetvalue(result, row, column);
  switch (PQftype(result, column)) {
    case 20:  // int8
    case 21:  // int2
    case 23:  // int4
      v.type = SQLITE_INTEGER;
      v.integer = std::strtoll(text, nullptr, 10);
      return v;
    case 700:   // float4
    case 701:   // float8
    case 1700:  // numeric
      v.type = SQLITE_FLOAT;
      v.real = std::strtod(text, nullptr);
      return v;
    case 16:  // bool
      v.type = SQLITE_INTEGER;
      v.integer = text[0] == 't';
      return v;
    case 17: {  // bytea, "\x..." in text format
      size_t length = 0;
      unsigned char* bytes = PQunescapeBytea(reinterpret_cast<const unsigned char*>(text), &length);
      v.type = SQLITE_BLOB;
      if (bytes != nullptr) v.text.assign(reinterpret_cast<const char*>(bytes), length);
      PQfreemem(bytes);
      return v;
    }
    default:
      v.type = SQLITE_TEXT;
      v.text.assign(text, static_cast<size_t>(PQgetlength(result, row, column)));
      return v;
  }
}

// The script on a PostgreSQL archive's connection, sent as one simple query: the server runs
// its statements in one implicit transaction (all or nothing) unless the script controls its
// own, and returns one result per statement. Unqualified names find the archive's tables
// (schema mocapdb) first, then the user's (public).
Status RunPostgresScript(PGconn* conn, const SqlOptions& options, std::vector<ResultSet>* sets,
                         int64_t* changes) {
  PGresult* path = PQexec(conn, "SET search_path = mocapdb, public");
  PQclear(path);
  if (PQsendQuery(conn, options.sql.c_str()) == 0) {
    return Status::IOError(ArchiveDisplayName(options.archive), PQerrorMessage(conn));
  }
  Status failure;
  int number = 0;
  while (PGresult* result = PQgetResult(conn)) {
    ++number;
    const ExecStatusType status = PQresultStatus(result);
    if (status == PGRES_TUPLES_OK && failure.ok()) {
      ResultSet set;
      for (int c = 0; c < PQnfields(result); ++c) set.columns.push_back(PQfname(result, c));
      for (int r = 0; r < PQntuples(result); ++r) {
        std::vector<Value> row;
        for (int c = 0; c < PQnfields(result); ++c) row.push_back(PostgresValue(result, r, c));
        set.rows.push_back(std::move(row));
      }
      sets->push_back(std::move(set));
    } else if (status == PGRES_COMMAND_OK && failure.ok()) {
      *changes += std::strtoll(PQcmdTuples(result), nullptr, 10);
    } else if (failure.ok() && status != PGRES_EMPTY_QUERY) {
      const char* state = PQresultErrorField(result, PG_DIAG_SQLSTATE);
      const char* primary = PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY);
      const std::string sqlstate = state != nullptr ? state : "";
      std::string message = "statement " + std::to_string(number) + ": " +
                            (primary != nullptr ? primary : PQerrorMessage(conn));
      if (sqlstate == "25006" && !options.write) {
        message += " (mocapdb sql opens the archive read-only; pass --write to change it)";
      }
      if (sqlstate.starts_with("08") || PQstatus(conn) == CONNECTION_BAD) {
        failure = Status::IOError(ArchiveDisplayName(options.archive), message);
      } else if (sqlstate == "40001" || sqlstate == "40P01" || sqlstate == "55P03") {
        failure = Status::Busy(ArchiveDisplayName(options.archive), message);
      } else {
        failure = Status::InvalidArgument("sql", message);
      }
    }
    PQclear(result);
  }
  return failure;
}

int RunPostgresSql(const SqlOptions& options) {
  Result<Archive> archive = OpenArchiveForCommand(options.archive, options.write);
  if (!archive.ok()) return Fail(archive.status());
  auto* conn = static_cast<PGconn*>(archive->postgres_handle());
  std::vector<ResultSet> sets;
  int64_t changes = 0;
  const Status status = RunPostgresScript(conn, options, &sets, &changes);
  if (!status.ok()) {
    if (options.write) {
      return Fail(Status(status.code(), status.message(),
                         "nothing was changed (the script was rolled back)"));
    }
    return Fail(status);
  }
  if (options.write && !options.output.quiet && !options.output.json) {
    std::fprintf(stderr, "%lld row%s changed\n", static_cast<long long>(changes),
                 changes == 1 ? "" : "s");
  }
  Status written = WriteOutput(Render(sets, options), options.output.out);
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace

int RunSql(const SqlOptions& options) {
  if (IsPostgresLocation(options.archive)) return RunPostgresSql(options);
  {
    // The same checks and messages as every command (missing, foreign, newer, corrupt file).
    Result<Archive> archive = OpenArchiveForCommand(options.archive, options.write);
    if (!archive.ok()) return Fail(archive.status());
  }
  sqlite3* db = nullptr;
  const int flags =
      (options.write ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY) | SQLITE_OPEN_NOMUTEX;
  int rc = sqlite3_open_v2(options.archive.c_str(), &db, flags, nullptr);
  if (rc == SQLITE_OK && !options.write &&
      sqlite3_exec(db, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr) ==
          SQLITE_CANTOPEN) {
    // A read-only file system: read the file as immutable, as Archive::Open does.
    sqlite3_close(db);
    db = nullptr;
    rc = sqlite3_open_v2(ImmutableArchiveUri(options.archive).c_str(), &db, flags | SQLITE_OPEN_URI,
                         nullptr);
  }
  if (rc != SQLITE_OK) {
    const Status s = Status::IOError(options.archive, db ? sqlite3_errmsg(db) : "cannot open");
    sqlite3_close(db);
    return Fail(s);
  }
  struct Closer {
    sqlite3* db;
    ~Closer() { sqlite3_close(db); }
  } closer{db};
  sqlite3_busy_timeout(db, 5000);
  sqlite3_extended_result_codes(db, 1);
  // Defensive: no writable_schema tricks or other ways of corrupting the file from SQL.
  sqlite3_db_config(db, SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr);
  Exec(db, "PRAGMA foreign_keys = ON");
  if (!options.write) Exec(db, "PRAGMA query_only = ON");
  if (Status s = sql::RegisterSqlFunctions(db); !s.ok()) return Fail(s);

  // A --write script with several statements runs as one transaction: all of it or nothing.
  bool several = false;
  {
    sqlite3_stmt* first = nullptr;
    const char* rest = nullptr;
    if (sqlite3_prepare_v2(db, options.sql.c_str(), static_cast<int>(options.sql.size()), &first,
                           &rest) == SQLITE_OK &&
        rest != nullptr) {
      several = std::string_view(rest).find_first_not_of(" \t\r\n;") != std::string_view::npos;
    }
    sqlite3_finalize(first);
  }
  const bool wrapped = options.write && several;
  if (wrapped) {
    const int rc = Exec(db, "BEGIN IMMEDIATE");
    if (rc != SQLITE_OK) return Fail(SqlError(db, rc, 0, options));
  }
  std::vector<ResultSet> sets;
  int64_t changes = 0;
  Status status = RunScript(db, options, wrapped, &sets, &changes);
  if (!status.ok()) {
    if (!sqlite3_get_autocommit(db)) Exec(db, "ROLLBACK");
    if (wrapped) {
      return Fail(Status(status.code(), status.message(),
                         "nothing was changed (the script was rolled back)"));
    }
    return Fail(status);
  }
  if (wrapped) {
    const int rc = Exec(db, "COMMIT");
    if (rc != SQLITE_OK) {
      Exec(db, "ROLLBACK");
      return Fail(SqlError(db, rc, 0, options));
    }
  }
  if (options.write && !options.output.quiet && !options.output.json) {
    std::fprintf(stderr, "%lld row%s changed\n", static_cast<long long>(changes),
                 changes == 1 ? "" : "s");
  }
  Status written = WriteOutput(Render(sets, options), options.output.out);
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
