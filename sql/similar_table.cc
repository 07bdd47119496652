// The `similar` eponymous virtual table of sql/sqlite_functions.h: a table-valued function whose
// hidden columns are the arguments of a `mocapdb query` and whose rows are its ranked hits.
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

// Result columns, then the hidden argument columns in the order of the function's arguments.
enum Column : int {
  kRank,
  kMotionId,
  kName,
  kScore,
  kRawScore,
  kStartFrame,
  kEndFrame,
  kPath,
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

constexpr const char* kSchema =
    "CREATE TABLE x(rank INTEGER, motion_id INTEGER, name TEXT, score REAL, raw_score REAL, "
    "start_frame INTEGER, end_frame INTEGER, path TEXT, query HIDDEN, measure HIDDEN, k HIDDEN, "
    "mode HIDDEN, slide HIDDEN, filter HIDDEN, candidates HIDDEN, exact HIDDEN, "
    "with_path HIDDEN)";

constexpr const char* kUsage =
    "similar(query [, measure [, k [, mode [, slide [, filter [, candidates [, exact "
    "[, with_path]]]]]]]])";

struct Table {
  sqlite3_vtab base{};  // first: SQLite casts between the two
  FunctionContext* context = nullptr;
};

struct Cursor {
  sqlite3_vtab_cursor base{};
  std::vector<search::SearchHit> hits;
  bool partial = false;
  bool with_path = false;
  size_t row = 0;
};

void SetError(sqlite3_vtab* vtab, const std::string& message) {
  sqlite3_free(vtab->zErrMsg);
  vtab->zErrMsg = sqlite3_mprintf("%s", message.c_str());
}

int Connect(sqlite3* db, void* aux, int, const char* const*, sqlite3_vtab** out, char**) {
  const int rc = sqlite3_declare_vtab(db, kSchema);
  if (rc != SQLITE_OK) return rc;
  auto* table = new Table;
  table->context = static_cast<FunctionContext*>(aux);
  *out = &table->base;
  return SQLITE_OK;
}

int Disconnect(sqlite3_vtab* vtab) {
  delete reinterpret_cast<Table*>(vtab);
  return SQLITE_OK;
}

// Every argument column takes '=' only; query is required. A plan in which some argument's
// value is not available yet (a join order) is refused with SQLITE_CONSTRAINT, so that the
// planner picks another order. idxNum: bit a set = argument a is passed, in argv order.
int BestIndex(sqlite3_vtab* vtab, sqlite3_index_info* info) {
  std::array<int, kArguments> constraint;
  constraint.fill(-1);
  bool unusable = false;
  for (int i = 0; i < info->nConstraint; ++i) {
    const auto& c = info->aConstraint[i];
    if (c.iColumn < kFirstArgument) continue;  // result columns: SQLite filters them itself
    const int a = c.iColumn - kFirstArgument;
    if (c.op != SQLITE_INDEX_CONSTRAINT_EQ) {
      SetError(vtab, std::string("similar: the argument column '") + kArgumentNames[a] +
                         "' takes '=' only (it is an argument of " + kUsage + ")");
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
    SetError(vtab, std::string("similar: the query argument is required: ") + kUsage +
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
  if (info->nOrderBy == 1) {
    const auto& o = info->aOrderBy[0];
    if ((o.iColumn == kRank && !o.desc) || (o.iColumn == kScore && o.desc)) {
      info->orderByConsumed = 1;
    }
  }
  info->estimatedCost = 1000;
  info->estimatedRows = 10;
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
  cursor->hits = std::move(result->hits);
  return Status::Ok();
}

int Filter(sqlite3_vtab_cursor* cur, int mask, const char*, int, sqlite3_value** argv) {
  auto* cursor = reinterpret_cast<Cursor*>(cur);
  auto* table = reinterpret_cast<Table*>(cur->pVtab);
  cursor->hits.clear();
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
  return cursor->row >= cursor->hits.size();
}

std::string PathJson(const std::vector<std::pair<int, int>>& path) {
  std::string out = "[";
  for (size_t i = 0; i < path.size(); ++i) {
    if (i) out += ',';
    out += '[' + std::to_string(path[i].first) + ',' + std::to_string(path[i].second) + ']';
  }
  return out + ']';
}

int ColumnValue(sqlite3_vtab_cursor* cur, sqlite3_context* ctx, int column) {
  auto* cursor = reinterpret_cast<Cursor*>(cur);
  const search::SearchHit& hit = cursor->hits[cursor->row];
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
    default:
      sqlite3_result_null(ctx);  // the hidden arguments read back as NULL
  }
  return SQLITE_OK;
}

int Rowid(sqlite3_vtab_cursor* cur, sqlite3_int64* rowid) {
  *rowid = static_cast<sqlite3_int64>(reinterpret_cast<Cursor*>(cur)->row) + 1;
  return SQLITE_OK;
}

sqlite3_module MakeModule() {
  sqlite3_module m{};
  m.iVersion = 0;
  m.xCreate = nullptr;  // eponymous only: no CREATE VIRTUAL TABLE
  m.xConnect = Connect;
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

const sqlite3_module kModule = MakeModule();

}  // namespace

int RegisterSimilarTable(sqlite3* db, FunctionContext* context) {
  return sqlite3_create_module_v2(db, "similar", &kModule, context,
                                  [](void* p) { delete static_cast<FunctionContext*>(p); });
}

}  // namespace mocapdb::sql::internal
