// libpq wrappers of the PostgreSQL backend: see internal/pg_connection.h.
#include "storage/internal/pg_connection.h"

#include <libpq-fe.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <type_traits>
#include <utility>
#include <vector>

namespace mocapdb::storage::internal {
namespace {

// Type OIDs of pg_type (stable across PostgreSQL versions).
constexpr Oid kBool = 16, kBytea = 17, kName = 19, kInt8 = 20, kInt2 = 21, kInt4 = 23, kText = 25,
              kFloat4 = 700, kFloat8 = 701, kVarchar = 1043;

static_assert(std::endian::native == std::endian::little, "binary results are big-endian");

uint16_t Swap(uint16_t v) { return __builtin_bswap16(v); }
uint32_t Swap(uint32_t v) { return __builtin_bswap32(v); }
uint64_t Swap(uint64_t v) { return __builtin_bswap64(v); }

// A big-endian (network order) integer of type T read from `bytes`.
template <typename T>
T ReadBigEndian(const char* bytes) {
  std::make_unsigned_t<T> value;
  std::memcpy(&value, bytes, sizeof(T));
  return static_cast<T>(Swap(value));
}

std::string Trimmed(const char* text) {
  std::string out = text != nullptr ? text : "";
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

// The comma-separated items of a libpq host or port list ("a,b" -> {"a", "b"}; "" -> {}).
std::vector<std::string> ListItems(const char* list) {
  std::vector<std::string> items;
  if (list == nullptr || *list == '\0') return items;
  std::string_view rest = list;
  while (true) {
    const size_t comma = rest.find(',');
    items.emplace_back(rest.substr(0, comma));
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return items;
}

// "postgresql://user@host:port/dbname" from libpq's parsed options (no password). A host list
// pairs each host with its port, as libpq does (one port serves every host):
// "postgresql://user@a:5432,b:5433/db".
std::string DisplayOf(const char* user, const char* host, const char* port, const char* db) {
  std::string out = "postgresql://";
  if (user != nullptr && *user != '\0') out += std::string(user) + "@";
  const std::vector<std::string> hosts = ListItems(host);
  const std::vector<std::string> ports = ListItems(port);
  if (hosts.empty()) {
    out += "localhost";
    if (!ports.empty()) out += ":" + ports[0];
  }
  for (size_t i = 0; i < hosts.size(); ++i) {
    if (i > 0) out += ",";
    out += hosts[i].empty() ? "localhost" : hosts[i];
    const std::string& p = ports.size() == hosts.size() ? ports[i] : ports.empty() ? "" : ports[0];
    if (!p.empty()) out += ":" + p;
  }
  if (db != nullptr && *db != '\0') out += std::string("/") + db;
  return out;
}

void IgnoreNotice(void* /*arg*/, const char* /*message*/) noexcept {}

}  // namespace

void PgParams::Add(std::string bytes, int format) {
  values_.push_back(std::move(bytes));
  formats_.push_back(format);
  pointers_.clear();
  lengths_.clear();
  for (const std::string& v : values_) {
    pointers_.push_back(v.data());
    lengths_.push_back(static_cast<int>(v.size()));
  }
}

PgParams& PgParams::Int64(int64_t value) {
  Add(std::to_string(value), 0);
  return *this;
}

PgParams& PgParams::Double(double value) {
  // Binary float8: exact, no text round trip.
  const uint64_t bits = Swap(std::bit_cast<uint64_t>(value));
  std::string bytes(sizeof(bits), '\0');
  std::memcpy(bytes.data(), &bits, sizeof(bits));
  Add(std::move(bytes), 1);
  return *this;
}

PgParams& PgParams::Text(std::string_view value) {
  Add(std::string(value), 0);
  return *this;
}

PgParams& PgParams::Bytes(std::string_view value) {
  Add(std::string(value), 1);
  return *this;
}

PgParams& PgParams::Int64Array(const std::vector<int64_t>& values) {
  std::string text = "{";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i > 0) text += ',';
    text += std::to_string(values[i]);
  }
  Add(text + "}", 0);
  return *this;
}

void PgResult::Clear::operator()(PGresult* result) const { PQclear(result); }

PgResult::PgResult(PGresult* result) : result_(result) {}

int PgResult::rows() const { return result_ ? PQntuples(result_.get()) : 0; }

bool PgResult::IsNull(int row, int column) const {
  return PQgetisnull(result_.get(), row, column) != 0;
}

int64_t PgResult::Int64(int row, int column) const {
  if (IsNull(row, column)) return 0;
  const char* value = PQgetvalue(result_.get(), row, column);
  switch (PQftype(result_.get(), column)) {
    case kInt8:
      return ReadBigEndian<int64_t>(value);
    case kInt4:
      return ReadBigEndian<int32_t>(value);
    case kInt2:
      return ReadBigEndian<int16_t>(value);
    case kBool:
      return value[0] != 0;
    default:
      return 0;
  }
}

double PgResult::Double(int row, int column) const {
  if (IsNull(row, column)) return 0;
  const char* value = PQgetvalue(result_.get(), row, column);
  switch (PQftype(result_.get(), column)) {
    case kFloat8:
      return std::bit_cast<double>(ReadBigEndian<uint64_t>(value));
    case kFloat4:
      return std::bit_cast<float>(ReadBigEndian<uint32_t>(value));
    default:
      return static_cast<double>(Int64(row, column));
  }
}

std::string PgResult::Text(int row, int column) const {
  if (IsNull(row, column)) return {};
  const Oid type = PQftype(result_.get(), column);
  if (type != kText && type != kVarchar && type != kName && type != kBytea) return {};
  return std::string(Bytes(row, column));
}

std::string_view PgResult::Bytes(int row, int column) const {
  if (IsNull(row, column)) return {};
  return std::string_view(PQgetvalue(result_.get(), row, column),
                          static_cast<size_t>(PQgetlength(result_.get(), row, column)));
}

std::string PgResult::command_tag() const {
  return result_ ? std::string(PQcmdStatus(result_.get())) : std::string();
}

Status PgStatus(const PgError& error, std::string_view place) {
  const std::string& s = error.sqlstate;
  const std::string& m = error.message;
  if (s.starts_with("08") || s == "57P01" || s == "57P02" || s == "57P03" || s.empty()) {
    return Status::IOError(place, m);
  }
  if (s == "40001" || s == "40P01" || s == "55P03" || s == "57014") return Status::Busy(place, m);
  if (s == "42501" || s == "25006") return Status::NotSupported(place, m);
  if (s == "XX001" || s == "XX002") return Status::Corruption(place, m);
  if (s.starts_with("22") || s.starts_with("23")) return Status::InvalidArgument(place, m);
  return Status::Internal(place, m + " (SQLSTATE " + s + ")");
}

void PgConnection::Finish::operator()(PGconn* conn) const { PQfinish(conn); }

PgConnection::PgConnection(PGconn* conn) : conn_(conn) {}
PgConnection::PgConnection(PgConnection&&) noexcept = default;
PgConnection& PgConnection::operator=(PgConnection&&) noexcept = default;
PgConnection::~PgConnection() = default;

Result<PgHostList> ParsePgHosts(std::string_view conninfo) {
  char* parse_error = nullptr;
  PQconninfoOption* options = PQconninfoParse(std::string(conninfo).c_str(), &parse_error);
  if (options == nullptr) {
    const std::string message = Trimmed(parse_error);
    PQfreemem(parse_error);
    return Status::InvalidArgument("postgresql", "malformed connection string: " + message);
  }
  PgHostList list;
  size_t hosts = 0, addresses = 0;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    const std::string_view key = o->keyword;
    if (key == "host") hosts = ListItems(o->val).size();
    if (key == "hostaddr") addresses = ListItems(o->val).size();
    if (key == "target_session_attrs" && o->val != nullptr) list.target_session_attrs = o->val;
  }
  PQconninfoFree(options);
  list.hosts = static_cast<int>(std::max<size_t>(1, std::max(hosts, addresses)));
  return list;
}

Result<PgConnection> PgConnection::Connect(std::string_view conninfo, std::string* display,
                                           std::string_view target_session_attrs) {
  const std::string info(conninfo);
  // What to name before connecting: the parsed options, without the password.
  char* parse_error = nullptr;
  PQconninfoOption* options = PQconninfoParse(info.c_str(), &parse_error);
  if (options == nullptr) {
    const std::string message = Trimmed(parse_error);
    PQfreemem(parse_error);
    return Status::InvalidArgument("postgresql", "malformed connection string: " + message);
  }
  const char* user = nullptr;
  const char* host = nullptr;
  const char* port = nullptr;
  const char* db = nullptr;
  bool has_timeout = false;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    const std::string_view key = o->keyword;
    if (key == "user") user = o->val;
    if (key == "host") host = o->val;
    if (key == "port") port = o->val;
    if (key == "dbname") db = o->val;
    if (key == "connect_timeout" && o->val != nullptr) has_timeout = true;
  }
  *display = DisplayOf(user, host, port, db);
  PQconninfoFree(options);

  // Options named earlier are overridden by the expanded conninfo, later ones override it.
  const std::string attrs(target_session_attrs);
  const char* keywords[] = {"connect_timeout", "dbname", "fallback_application_name",
                            attrs.empty() ? nullptr : "target_session_attrs", nullptr};
  const char* values[] = {has_timeout ? nullptr : "10", info.c_str(), "mocapdb",
                          attrs.empty() ? nullptr : attrs.c_str(), nullptr};
  const char* const* k = has_timeout ? keywords + 1 : keywords;
  const char* const* v = has_timeout ? values + 1 : values;
  PGconn* raw = PQconnectdbParams(k, v, /*expand_dbname=*/1);
  PgConnection conn(raw);
  if (raw == nullptr) return Status::IOError(*display, "could not connect: out of memory");
  if (PQstatus(raw) != CONNECTION_OK) {
    std::string why = Trimmed(PQerrorMessage(raw));
    if (!attrs.empty()) why += " (target_session_attrs=" + attrs + ")";
    return Status::IOError(*display, "could not connect: " + why);
  }
  *display = DisplayOf(PQuser(raw), PQhost(raw), PQport(raw), PQdb(raw));
  PQsetNoticeProcessor(raw, IgnoreNotice, nullptr);
  return conn;
}

Result<PgResult> PgConnection::Exec(std::string_view sql, const PgParams& params,
                                    std::string_view place, PgError* error) const {
  return PgExec(conn_.get(), sql, params, place, error);
}

Result<PgResult> PgExec(PGconn* conn, std::string_view sql, const PgParams& params,
                        std::string_view place, PgError* error) {
  const std::string text(sql);
  PGresult* raw = PQexecParams(conn, text.c_str(), params.size(), nullptr, params.values(),
                               params.lengths(), params.formats(), /*resultFormat=*/1);
  PgResult result(raw);
  const ExecStatusType status = raw != nullptr ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return result;
  PgError failure;
  const char* state = raw != nullptr ? PQresultErrorField(raw, PG_DIAG_SQLSTATE) : nullptr;
  failure.sqlstate = state != nullptr ? state : "";
  const char* primary = raw != nullptr ? PQresultErrorField(raw, PG_DIAG_MESSAGE_PRIMARY) : nullptr;
  failure.message = primary != nullptr ? primary : Trimmed(PQerrorMessage(conn));
  if (PQstatus(conn) == CONNECTION_BAD) {
    failure.sqlstate = "08006";  // the server went away: name it as a connection failure
    failure.message = "lost the connection to the server: " + failure.message;
  }
  if (error != nullptr) *error = failure;
  return PgStatus(failure, place);
}

Result<PgTransaction> PgTransaction::Begin(const PgConnection& conn, Kind kind,
                                           std::string_view place) {
  MOCAPDB_RETURN_IF_ERROR(
      conn.Exec(kind == Kind::kRead ? "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY" : "BEGIN",
                place)
          .status());
  return PgTransaction(&conn, std::string(place));
}

PgTransaction::PgTransaction(PgTransaction&& other) noexcept
    : conn_(std::exchange(other.conn_, nullptr)), place_(std::move(other.place_)) {}

PgTransaction::~PgTransaction() {
  if (conn_ != nullptr) (void)conn_->Exec("ROLLBACK", place_);
}

Status PgTransaction::Commit() {
  const PgConnection* conn = std::exchange(conn_, nullptr);
  MOCAPDB_ASSIGN_OR_RETURN(const PgResult done, conn->Exec("COMMIT", place_));
  // COMMIT of a transaction that failed earlier rolls back without an error: never a success.
  if (done.command_tag() != "COMMIT") {
    return Status::Internal(place_, "the transaction was rolled back (" + done.command_tag() + ")");
  }
  return Status::Ok();
}

std::string PgLiteral(std::string_view text) {
  std::string out = "'";
  for (char c : text) {
    out.push_back(c);
    if (c == '\'') out.push_back('\'');
  }
  return out + "'";
}

std::string PgIdentifier(std::string_view text) {
  std::string out = "\"";
  for (char c : text) {
    out.push_back(c);
    if (c == '"') out.push_back('"');
  }
  return out + "\"";
}

}  // namespace mocapdb::storage::internal
