// The `similar` and `similar_stats` eponymous virtual tables of sql/sqlite_functions.h: table-
// valued functions whose hidden columns are the arguments of a `mocapdb query`; similar's rows are
// its ranked hits, similar_stats's one row is what the query compared and left out (the counts the
// CLI prints under its table), so that a result of fewer than k rows, or of none, says why.
#include <sqlite3.h>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "importers/motion_files.h"
#include "sql/internal/function_context.h"
#include "storage/archive.h"

namespace mocapdb::sql::internal {
namespace {

// similar's result columns, then the hidden argument columns in the order of the function's
// arguments. The counts (passed_filter .. coarse_filter) repeat on every row.
enum Column : int {
  kRank,
  kMotionId,
  kName,
  kScore,
  kRawScore,
  kStartFrame,
  kEndFrame,
  kPath,
  kPassedFilter,
  kScored,
  kSkippedShort,
  kOtherLayouts,
  kCoarseFilter,
  kQuery,  // first argument
  kMeasure,
  kK,
  kMode,
  kSlide,
  kFilter,
  kCandidates,
  kExact,
  kWithPath,
  kColumnCount,
};
constexpr int kFirstArgument = kQuery;
constexpr int kArguments = kColumnCount - kFirstArgument;
constexpr std::array<const char*, kArguments> kArgumentNames = {
    "query", "measure", "k", "mode", "slide", "filter", "candidates", "exact", "with_path"};

// similar_stats's result columns; its hidden arguments follow, as similar's.
enum StatsColumn : int {
  kStatsHits,
  kStatsPassedFilter,
  kStatsScored,
  kStatsSkippedShort,
  kStatsOtherLayouts,
  kStatsCoarseFilter,
  kStatsComparison,
  kStatsFirstArgument,
};

// The hidden argument columns close both schemas, in the same order.
constexpr const char* kSchema =
    "CREATE TABLE x(rank INTEGER, motion_id INTEGER, name TEXT, score REAL, raw_score REAL, "
    "start_frame INTEGER, end_frame INTEGER, path TEXT, passed_filter INTEGER, scored INTEGER, "
    "skipped_short INTEGER, other_layouts INTEGER, coarse_filter TEXT, query HIDDEN, "
    "measure HIDDEN, k HIDDEN, mode HIDDEN, slide HIDDEN, filter HIDDEN, candidates HIDDEN, "
    "exact HIDDEN, with_path HIDDEN)";
constexpr const char* kStatsSchema =
    "CREATE TABLE x(hits INTEGER, passed_filter INTEGER, scored INTEGER, skipped_short INTEGER, "
    "other_layouts INTEGER, coarse_filter TEXT, comparison TEXT, query HIDDEN, measure HIDDEN, "
    "k HIDDEN, mode HIDDEN, slide HIDDEN, filter HIDDEN, candidates HIDDEN, exact HIDDEN, "
    "with_path HIDDEN)";

constexpr const char* kUsage =
    "(query [, measure [, k [, mode [, slide [, filter [, candidates [, exact "
    "[, with_path]]]]]]]])";

struct Table {
  sqlite3_vtab base{};  // first: SQLite casts between the two
  FunctionContext* context = nullptr;
  bool stats = false;  // similar_stats: one row of counts
  const char* name() const { return stats ? "similar_stats" : "similar"; }
  int first_argument() const { return stats ? kStatsFirstArgument : kFirstArgument; }
};

struct Cursor {
  sqlite3_vtab_cursor base{};
  search::SearchResult result;  // the hits and the counts
  bool partial = false;
  bool with_path = false;
  size_t row = 0;
};

void SetError(sqlite3_vtab* vtab, const std::string& message) {
  sqlite3_free(vtab->zErrMsg);
  vtab->zErrMsg = sqlite3_mprintf("%s", message.c_str());
}

int ConnectAs(bool stats, sqlite3* db, void* aux, sqlite3_vtab** out) {
  const int rc = sqlite3_declare_vtab(db, stats ? kStatsSchema : kSchema);
  if (rc != SQLITE_OK) return rc;
  auto* table = new Table;
  table->context = static_cast<FunctionContext*>(aux);
  table->stats = stats;
  *out = &table->base;
  return SQLITE_OK;
}

int Connect(sqlite3* db, void* aux, int, const char* const*, sqlite3_vtab** out, char**) {
  return ConnectAs(false, db, aux, out);
}

int ConnectStats(sqlite3* db, void* aux, int, const char* const*, sqlite3_vtab** out, char**) {
  return ConnectAs(true, db, aux, out);
}

int Disconnect(sqlite3_vtab* vtab) {
  delete reinterpret_cast<Table*>(vtab);
  return SQLITE_OK;
}

// Every argument column takes '=' only; query is required. A plan in which some argument's
// value is not available yet (a join order) is refused with SQLITE_CONSTRAINT, so that the
// planner picks another order. idxNum: bit a set = argument a is passed, in argv order.
int BestIndex(sqlite3_vtab* vtab, sqlite3_index_info* info) {
  const Table& table = *reinterpret_cast<Table*>(vtab);
  const int first = table.first_argument();
  const std::string usage = std::string(table.name()) + kUsage;
  std::array<int, kArguments> constraint;
  constraint.fill(-1);
  bool unusable = false;
  for (int i = 0; i < info->nConstraint; ++i) {
    const auto& c = info->aConstraint[i];
    if (c.iColumn < first) continue;  // result columns: SQLite filters them itself
    const int a = c.iColumn - first;
    if (c.op != SQLITE_INDEX_CONSTRAINT_EQ) {
      SetError(vtab, std::string(table.name()) + ": the argument column '" + kArgumentNames[a] +
                         "' takes '=' only (it is an argument of " + usage + ")");
      return SQLITE_ERROR;
    }
    if (!c.usable) {
      unusable = true;
      continue;
    }
    constraint[a] = i;
  }
  if (constraint[0] < 0) {
    if (unusable) return SQLITE_CONSTRAINT;
    SetError(vtab, std::string(table.name()) + ": the query argument is required: " + usage +
                       ", with query a motion id, a motion name or a motion file's path");
    return SQLITE_ERROR;
  }
  if (unusable) return SQLITE_CONSTRAINT;
  int next = 1, mask = 0;
  for (int a = 0; a < kArguments; ++a) {
    if (constraint[a] < 0) continue;
    info->aConstraintUsage[constraint[a]].argvIndex = next++;
    info->aConstraintUsage[constraint[a]].omit = 1;
    mask |= 1 << a;
  }
  info->idxNum = mask;
  // Hits come out best first: that is ORDER BY rank or ORDER BY score DESC.
  if (info->nOrderBy == 1 && !table.stats) {
    const auto& o = info->aOrderBy[0];
    if ((o.iColumn == kRank && !o.desc) || (o.iColumn == kScore && o.desc)) {
      info->orderByConsumed = 1;
    }
  }
  info->estimatedCost = 1000;
  info->estimatedRows = table.stats ? 1 : 10;
  return SQLITE_OK;
}

int Open(sqlite3_vtab*, sqlite3_vtab_cursor** out) {
  auto* cursor = new Cursor;
  *out = &cursor->base;
  return SQLITE_OK;
}

int Close(sqlite3_vtab_cursor* cur) {
  delete reinterpret_cast<Cursor*>(cur);
  return SQLITE_OK;
}

// Runs the query of the arguments into the cursor's hits.
// Argument errors name similar() for either table (the same arguments, one reader).
Status RunQuery(FunctionContext* context, int mask, sqlite3_value** argv, Cursor* cursor) {
  constexpr const char* kName = "similar";
  std::array<sqlite3_value*, kArguments> arg{};
  for (int a = 0, next = 0; a < kArguments; ++a) {
    if (mask & (1 << a)) arg[a] = argv[next++];
  }
  search::QueryOptions options;
  if (arg[kMeasure - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(options.measure, MeasureArg(arg[kMeasure - kFirstArgument], kName, 1));
  }
  if (arg[kK - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(const int64_t k, IntegerArg(arg[kK - kFirstArgument], kName, 2, "k"));
    if (k < 1 || k > 1'000'000) {
      return Status::InvalidArgument("similar(): argument 3 (k)",
                                     "must be between 1 and 1000000, got " + std::to_string(k));
    }
    options.k = static_cast<int>(k);
  }
  if (arg[kMode - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(auto mode, ModeArg(arg[kMode - kFirstArgument], kName, 3));
    options.partial = mode.has_value();
    if (mode) options.partial_options.mode = *mode;
  }
  if (arg[kSlide - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(const int64_t slide,
                             IntegerArg(arg[kSlide - kFirstArgument], kName, 4, "the slide"));
    if (slide < 1 || slide > 1'000'000) {
      return Status::InvalidArgument("similar(): argument 5 (the slide)",
                                     "must be between 1 and 1000000, got " + std::to_string(slide));
    }
    options.partial_options.slide = static_cast<int>(slide);
  }
  if (arg[kFilter - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(options.where,
                             TextArg(arg[kFilter - kFirstArgument], kName, 5, "the filter"));
  }
  if (arg[kCandidates - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(const int64_t n,
                             IntegerArg(arg[kCandidates - kFirstArgument], kName, 6, "candidates"));
    if (n < 0 || n > 100'000'000) {
      return Status::InvalidArgument("similar(): argument 7 (candidates)",
                                     "must be >= 0 (0 = the default), got " + std::to_string(n));
    }
    options.candidates = static_cast<int>(n);
  }
  if (arg[kExact - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(const int64_t exact,
                             IntegerArg(arg[kExact - kFirstArgument], kName, 7, "exact"));
    options.exact = exact != 0;
  }
  if (arg[kWithPath - kFirstArgument]) {
    MOCAPDB_ASSIGN_OR_RETURN(const int64_t with_path,
                             IntegerArg(arg[kWithPath - kFirstArgument], kName, 8, "with_path"));
    options.want_path = with_path != 0;
  }
  cursor->partial = options.partial;
  cursor->with_path = options.want_path;

  MOCAPDB_ASSIGN_OR_RETURN(search::SearchSession * session, context->Session());
  sqlite3_value* query = arg[0];
  Result<search::SearchResult> result = Status::Internal("similar");
  if (sqlite3_value_numeric_type(query) == SQLITE_INTEGER) {
    result = session->QueryStored(sqlite3_value_int64(query), -1, -1, options);
  } else if (sqlite3_value_type(query) == SQLITE_TEXT) {
    const std::string text(reinterpret_cast<const char*>(sqlite3_value_text(query)),
                           static_cast<size_t>(sqlite3_value_bytes(query)));
    Result<MotionInfo> stored = session->archive().Resolve(text);
    if (stored.ok()) {
      result = session->QueryStored(stored->id, -1, -1, options);
    } else if (stored.status().code() == StatusCode::kNotFound) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(text, ec)) {
        return Status::NotFound("similar(): argument 1 (the query)",
                                "no stored motion with id or name '" + text + "' and no such file");
      }
      MOCAPDB_ASSIGN_OR_RETURN(Motion clip, ReadMotionFile(text));
      result = session->Query(clip, options);
    } else {
      return stored.status();
    }
  } else {
    return Status::InvalidArgument(
        "similar(): argument 1 (the query)",
        "must be a motion id, a motion name or a file path, got " + DescribeValue(query));
  }
  if (!result.ok()) return result.status();
  cursor->result = std::move(result).value();
  return Status::Ok();
}

int Filter(sqlite3_vtab_cursor* cur, int mask, const char*, int, sqlite3_value** argv) {
  auto* cursor = reinterpret_cast<Cursor*>(cur);
  auto* table = reinterpret_cast<Table*>(cur->pVtab);
  cursor->result = search::SearchResult();
  cursor->row = 0;
  Status status = RunQuery(table->context, mask, argv, cursor);
  if (!status.ok()) {
    SetError(cur->pVtab, std::string(status.message()));
    return SQLITE_ERROR;
  }
  return SQLITE_OK;
}

int Next(sqlite3_vtab_cursor* cur) {
  ++reinterpret_cast<Cursor*>(cur)->row;
  return SQLITE_OK;
}

int Eof(sqlite3_vtab_cursor* cur) {
  auto* cursor = reinterpret_cast<Cursor*>(cur);
  const bool stats = reinterpret_cast<Table*>(cur->pVtab)->stats;
  return cursor->row >= (stats ? 1 : cursor->result.hits.size());
}

std::string PathJson(const std::vector<std::pair<int, int>>& path) {
  std::string out = "[";
  for (size_t i = 0; i < path.size(); ++i) {
    if (i) out += ',';
    out += '[' + std::to_string(path[i].first) + ',' + std::to_string(path[i].second) + ']';
  }
  return out + ']';
}

// coarse_filter as SQL: the filter's name, NULL when every passing motion was scored.
void CoarseFilterValue(sqlite3_context* ctx, const search::SearchResult& r) {
  if (!r.coarse_used()) return sqlite3_result_null(ctx);
  sqlite3_result_text(ctx, r.coarse_filter.c_str(), -1, SQLITE_TRANSIENT);
}

int StatsColumnValue(const Cursor& cursor, sqlite3_context* ctx, int column) {
  const search::SearchResult& r = cursor.result;
  switch (column) {
    case kStatsHits:
      sqlite3_result_int64(ctx, static_cast<int64_t>(r.hits.size()));
      break;
    case kStatsPassedFilter:
      sqlite3_result_int(ctx, r.passed_filter);
      break;
    case kStatsScored:
      sqlite3_result_int(ctx, r.candidates);
      break;
    case kStatsSkippedShort:
      sqlite3_result_int(ctx, r.skipped_short);
      break;
    case kStatsOtherLayouts:
      sqlite3_result_int(ctx, r.other_layouts);
      break;
    case kStatsCoarseFilter:
      CoarseFilterValue(ctx, r);
      break;
    case kStatsComparison:
      sqlite3_result_text(ctx, r.comparison.c_str(), -1, SQLITE_TRANSIENT);
      break;
    default:
      sqlite3_result_null(ctx);  // the hidden arguments read back as NULL
  }
  return SQLITE_OK;
}

int ColumnValue(sqlite3_vtab_cursor* cur, sqlite3_context* ctx, int column) {
  auto* cursor = reinterpret_cast<Cursor*>(cur);
  if (reinterpret_cast<Table*>(cur->pVtab)->stats) return StatsColumnValue(*cursor, ctx, column);
  const search::SearchHit& hit = cursor->result.hits[cursor->row];
  const search::SearchResult& r = cursor->result;
  switch (column) {
    case kRank:
      sqlite3_result_int64(ctx, static_cast<int64_t>(cursor->row) + 1);
      break;
    case kMotionId:
      sqlite3_result_int64(ctx, hit.motion_id);
      break;
    case kName:
      sqlite3_result_text(ctx, hit.name.c_str(), -1, SQLITE_TRANSIENT);
      break;
    case kScore:
      sqlite3_result_double(ctx, hit.score.score);
      break;
    case kRawScore:
      sqlite3_result_double(ctx, hit.score.raw_score);
      break;
    case kStartFrame:
    case kEndFrame:
      if (cursor->partial) {
        sqlite3_result_int(ctx,
                           column == kStartFrame ? hit.score.start_frame : hit.score.end_frame);
      } else {
        sqlite3_result_null(ctx);
      }
      break;
    case kPath:
      if (cursor->with_path) {
        const std::string json = PathJson(hit.score.path);
        sqlite3_result_text(ctx, json.c_str(), static_cast<int>(json.size()), SQLITE_TRANSIENT);
      } else {
        sqlite3_result_null(ctx);
      }
      break;
    case kPassedFilter:
      sqlite3_result_int(ctx, r.passed_filter);
      break;
    case kScored:
      sqlite3_result_int(ctx, r.candidates);
      break;
    case kSkippedShort:
      sqlite3_result_int(ctx, r.skipped_short);
      break;
    case kOtherLayouts:
      sqlite3_result_int(ctx, r.other_layouts);
      break;
    case kCoarseFilter:
      CoarseFilterValue(ctx, r);
      break;
    default:
      sqlite3_result_null(ctx);  // the hidden arguments read back as NULL
  }
  return SQLITE_OK;
}

int Rowid(sqlite3_vtab_cursor* cur, sqlite3_int64* rowid) {
  *rowid = static_cast<sqlite3_int64>(reinterpret_cast<Cursor*>(cur)->row) + 1;
  return SQLITE_OK;
}

sqlite3_module MakeModule(bool stats) {
  sqlite3_module m{};
  m.iVersion = 0;
  m.xCreate = nullptr;  // eponymous only: no CREATE VIRTUAL TABLE
  m.xConnect = stats ? ConnectStats : Connect;
  m.xBestIndex = BestIndex;
  m.xDisconnect = Disconnect;
  m.xDestroy = Disconnect;
  m.xOpen = Open;
  m.xClose = Close;
  m.xFilter = Filter;
  m.xNext = Next;
  m.xEof = Eof;
  m.xColumn = ColumnValue;
  m.xRowid = Rowid;
  return m;
}

const sqlite3_module kModule = MakeModule(false);
const sqlite3_module kStatsModule = MakeModule(true);

}  // namespace

int RegisterSimilarTable(sqlite3* db, FunctionContext* context) {
  // `similar` owns the context (SQLite frees it also when this registration fails); the tables
  // never use it after their connection closes, so `similar_stats` may share it.
  const int rc = sqlite3_create_module_v2(db, "similar", &kModule, context,
                                          [](void* p) { delete static_cast<FunctionContext*>(p); });
  if (rc != SQLITE_OK) return rc;
  return sqlite3_create_module_v2(db, "similar_stats", &kStatsModule, context, nullptr);
}

}  // namespace mocapdb::sql::internal
