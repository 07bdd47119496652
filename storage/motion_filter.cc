// The --where filter of Archive::List: see internal/motion_filter.h.
#include "storage/internal/motion_filter.h"

#include <sqlite3.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <set>
#include <utility>

#include "storage/backend.h"

namespace mocapdb::storage::internal {
namespace {

constexpr std::string_view kFilterPlace = "--where";

std::string AsciiLower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) {
    return static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  });
  return out;
}

// `text` quoted with `quote` doubled inside: 'it''s' or "a""b".
std::string Quoted(std::string_view text, char quote) {
  std::string out(1, quote);
  for (char c : text) {
    out.push_back(c);
    if (c == quote) out.push_back(quote);
  }
  out.push_back(quote);
  return out;
}

bool IsBlank(std::string_view text) {
  return std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isspace(c); });
}

// Permits reading and calling functions, nothing else; load_extension is refused even when the
// connection allows extensions (the sql/ layer may enable them), since loading code is not a
// read. A C callback: must not throw.
int ReadOnlyAuthorizer(void* /*unused*/, int action, const char* /*arg1*/, const char* arg2,
                       const char* /*database*/, const char* /*trigger*/) noexcept {
  switch (action) {
    case SQLITE_SELECT:
    case SQLITE_READ:
    case SQLITE_RECURSIVE:
      return SQLITE_OK;
    case SQLITE_FUNCTION:
      return arg2 != nullptr && sqlite3_stricmp(arg2, "load_extension") == 0 ? SQLITE_DENY
                                                                             : SQLITE_OK;
    default:
      return SQLITE_DENY;
  }
}

// A work budget for filters (issue 7): the user's expression may loop ("(WITH RECURSIVE c(x) AS
// (SELECT 1 UNION ALL SELECT x + 1 FROM c) SELECT count(*) FROM c) > 0" never ends), so every
// filter statement's text opens with kBudgetMarker and its budget in SQLite VM steps, and a
// progress handler on the connection interrupts a busy filter statement past its budget: the
// step fails with SQLITE_INTERRUPT, which List reports as InvalidArgument "--where:
// interrupted". Other statements of the connection are never interrupted (the handler looks only
// at statements whose text has the marker). The budget is 10^8 steps plus 10^4 per motion (by
// the highest id): the view's label lookups cost tens of steps per label and motion, so only
// runaway expressions reach it. Measured: the recursive query above stops after about 1 s in
// a release build. Found by hand while writing fuzz/motion_filter_fuzz.cc; regression test in
// tests/storage/motion_filter_budget_test.cc.
constexpr std::string_view kBudgetMarker = "/* mocapdb --where budget ";
constexpr int kProgressPeriodSteps = 10000;
constexpr long long kBaseBudgetSteps = 100'000'000;
constexpr long long kBudgetStepsPerMotion = 10'000;
constexpr long long kMaxBudgetSteps = 2'000'000'000;  // the VM step counter is 32-bit

// The filter statement being counted, and how many progress calls it has had. SQLite's own
// SQLITE_STMTSTATUS_VM_STEP counter is only updated when a step returns, so it reads 0 inside a
// step that never ends: the handler counts its calls instead. Per thread, since a connection
// (an Archive) belongs to one thread; reset by every CompileMotionFilter, so a new statement at
// a finalized one's address starts from zero.
struct FilterRun {
  const sqlite3_stmt* stmt = nullptr;
  long long calls = 0;
};
thread_local FilterRun filter_run;

// A C callback: must not throw. Returns non-zero to interrupt the running statement.
int FilterProgress(void* arg) noexcept {
  sqlite3* db = static_cast<sqlite3*>(arg);
  for (sqlite3_stmt* s = sqlite3_next_stmt(db, nullptr); s != nullptr;
       s = sqlite3_next_stmt(db, s)) {
    if (!sqlite3_stmt_busy(s)) continue;
    const char* text = sqlite3_sql(s);
    if (text == nullptr || std::strncmp(text, kBudgetMarker.data(), kBudgetMarker.size()) != 0) {
      continue;
    }
    const long long budget = std::strtoll(text + kBudgetMarker.size(), nullptr, 10);
    if (filter_run.stmt != s) filter_run = {s, 0};
    if (++filter_run.calls * kProgressPeriodSteps > budget) return 1;
  }
  return 0;
}

Result<long long> FilterBudget(sqlite3* db, std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt, Statement::Prepare(db, "SELECT coalesce(max(id), 0) FROM motions", place));
  MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
  const long long motions = row ? stmt.ColumnInt64(0) : 0;
  return std::min(kMaxBudgetSteps, kBaseBudgetSteps + kBudgetStepsPerMotion * motions);
}

Result<std::vector<std::string>> ReadLabelKeys(sqlite3* db, std::string_view place) {
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db, "SELECT DISTINCT key FROM labels ORDER BY key", place));
  std::vector<std::string> keys;
  while (true) {
    MOCAPDB_ASSIGN_OR_RETURN(const bool row, stmt.Step());
    if (!row) break;
    keys.push_back(stmt.ColumnText(0));
  }
  return keys;
}

}  // namespace

Result<Statement> CompileMotionFilter(sqlite3* db, std::string_view where_sql,
                                      std::string_view place) {
  if (IsBlank(where_sql)) {
    return Statement::Prepare(db, "SELECT id FROM motions ORDER BY id", place);
  }
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<std::string> keys, ReadLabelKeys(db, place));
  const std::vector<std::string> columns = LabelColumnNames(keys);
  MOCAPDB_ASSIGN_OR_RETURN(const long long budget, FilterBudget(db, place));
  std::string sql = std::string(kBudgetMarker) + std::to_string(budget) + " */ ";
  sql.append("WITH motion_fields AS (SELECT ");
  for (const auto& [expr, alias] : kFilterFieldColumns) {
    sql.append(expr).append(" AS ").append(alias).append(", ");
  }
  for (size_t i = 0; i < keys.size(); ++i) {
    sql.append("(SELECT value FROM labels WHERE motion_id = m.id AND key = ")
        .append(Quoted(keys[i], '\''))
        .append(") AS ")
        .append(Quoted(columns[i], '"'))
        .append(", ");
  }
  sql.resize(sql.size() - 2);  // the last ", "
  // The user text sits on lines of its own, so a trailing "-- comment" ends at its newline.
  sql.append(" FROM motions AS m)\nSELECT id FROM motion_fields WHERE (\n")
      .append(where_sql)
      .append("\n) ORDER BY id");

  filter_run = {};
  sqlite3_progress_handler(db, kProgressPeriodSteps, FilterProgress, db);
  sqlite3_set_authorizer(db, ReadOnlyAuthorizer, nullptr);
  sqlite3_stmt* raw = nullptr;
  const char* tail = nullptr;
  const int rc = sqlite3_prepare_v2(db, sql.c_str(), static_cast<int>(sql.size()), &raw, &tail);
  sqlite3_set_authorizer(db, nullptr, nullptr);
  Statement stmt(db, raw, std::string(place));
  if (rc != SQLITE_OK) return Status::InvalidArgument(kFilterPlace, sqlite3_errmsg(db));
  // Our own text ends the statement, so any tail means the user's text closed it with ';'.
  if (tail != nullptr && !IsBlank(std::string_view(tail))) {
    return Status::InvalidArgument(kFilterPlace, "only one statement is allowed");
  }
  if (raw == nullptr || !sqlite3_stmt_readonly(raw)) {
    return Status::InvalidArgument(kFilterPlace, "the filter must be a read-only expression");
  }
  return stmt;
}

}  // namespace mocapdb::storage::internal

namespace mocapdb::storage {

std::vector<std::string> LabelColumnNames(const std::vector<std::string>& keys) {
  std::set<std::string> taken;
  for (const auto& field : internal::kFilterFieldColumns) taken.insert(std::string(field.second));
  std::vector<std::string> names;
  names.reserve(keys.size());
  for (const std::string& key : keys) {
    std::string name = key;
    if (taken.count(internal::AsciiLower(name)) != 0) name = "label_" + key;
    const std::string base = name;
    for (int n = 2; taken.count(internal::AsciiLower(name)) != 0; ++n)
      name = base + "_" + std::to_string(n);
    taken.insert(internal::AsciiLower(name));
    names.push_back(std::move(name));
  }
  return names;
}

}  // namespace mocapdb::storage
