// The extension's read-only storage backend over SPI: see spi_reader.h. The PostgreSQL calls
// sit in RunGuarded and CopyRows, whose locals are all trivially destructible; everything else
// is plain C++ over the copied rows.
#include "sql/postgres/spi_reader.h"

// clang-format off
extern "C" {
#include <postgres.h>
#include <catalog/pg_type.h>
#include <executor/spi.h>
#include <fmgr.h>
#include <utils/builtins.h>
#include <utils/elog.h>
#include <utils/memutils.h>
}
// clang-format on

#include <algorithm>
#include <cinttypes>
#include <cstdlib>
#include <cstring>
#include <unordered_map>
#include <utility>

#include "storage/postgres_queries.h"

namespace mocapdb::sql::postgres {
namespace {

namespace queries = storage::postgres;

// The error the last guarded call caught (copied out of the error context), kept until
// RethrowIfFailed raises it or ClearFailure forgets it. A backend runs one statement at a time
// on one thread, so one slot is enough.
ErrorData* caught_error = nullptr;
constexpr int kMaxParams = 4;

// Copies the rows of SPI_tuptable into `out`. Only trivially destructible locals: a PostgreSQL
// error (detoasting, out of memory) longjmps through this frame to RunGuarded's PG_TRY. A C++
// allocation failure is caught here and reported through `cxx_failed`, never thrown through
// PostgreSQL's frames.
void CopyRows(SpiRows* out, bool* cxx_failed) {
  SPITupleTable* table = SPI_tuptable;
  if (table == nullptr) return;
  const TupleDesc desc = table->tupdesc;
  const int columns = desc->natts;
  const uint64 rows = SPI_processed;
  try {
    out->columns = columns;
    out->cells.assign(static_cast<size_t>(rows) * static_cast<size_t>(columns), SpiCell());
  } catch (...) {
    *cxx_failed = true;
    return;
  }
  for (uint64 r = 0; r < rows; ++r) {
    for (int c = 0; c < columns; ++c) {
      bool is_null = false;
      const Datum value = SPI_getbinval(table->vals[r], desc, c + 1, &is_null);
      SpiCell& cell = out->cells[static_cast<size_t>(r) * columns + c];
      if (is_null) continue;
      cell.null = false;
      switch (SPI_gettypeid(desc, c + 1)) {
        case INT8OID:
          cell.integer = DatumGetInt64(value);
          break;
        case INT4OID:
          cell.integer = DatumGetInt32(value);
          break;
        case INT2OID:
          cell.integer = DatumGetInt16(value);
          break;
        case BOOLOID:
          cell.integer = DatumGetBool(value) ? 1 : 0;
          break;
        case FLOAT8OID:
          cell.real = DatumGetFloat8(value);
          break;
        case FLOAT4OID:
          cell.real = DatumGetFloat4(value);
          break;
        default: {  // text, varchar, bytea: a varlena
          struct varlena* bytes =
              pg_detoast_datum_packed(reinterpret_cast<struct varlena*>(DatumGetPointer(value)));
          try {
            cell.bytes.assign(VARDATA_ANY(bytes), VARSIZE_ANY_EXHDR(bytes));
          } catch (...) {
            *cxx_failed = true;
            return;
          }
        }
      }
    }
  }
}

// Runs one read-only statement and copies its rows. False when PostgreSQL raised an error,
// which is then in caught_error (flushed from the error state: the caller re-raises it later).
bool RunGuarded(const char* sql, const char* const* params, int count, SpiRows* out,
                bool* cxx_failed) {
  const MemoryContext caller = CurrentMemoryContext;
  volatile bool ok = true;
  PG_TRY();
  {
    Oid types[kMaxParams];
    Datum values[kMaxParams];
    for (int i = 0; i < count; ++i) {
      types[i] = TEXTOID;
      values[i] = CStringGetTextDatum(params[i]);
    }
    const int rc = SPI_execute_with_args(sql, count, types, values, nullptr, /*read_only=*/true, 0);
    if (rc < 0) elog(ERROR, "mocapdb: SPI_execute_with_args: %s", SPI_result_code_string(rc));
    CopyRows(out, cxx_failed);
    SPI_freetuptable(SPI_tuptable);
  }
  PG_CATCH();
  {
    MemoryContextSwitchTo(caller);
    caught_error = CopyErrorData();
    FlushErrorState();
    ok = false;
  }
  PG_END_TRY();
  return ok;
}

Status StatusOfCaught(std::string_view place) {
  const std::string message = caught_error->message != nullptr ? caught_error->message : "error";
  const int code = caught_error->sqlerrcode;
  if (code == ERRCODE_QUERY_CANCELED) return Status::Cancelled(place, message);
  // Class 42 (syntax, undefined names, privileges) and 22 (data): the user's SQL or role.
  const int category = ERRCODE_TO_CATEGORY(code);
  if (code == ERRCODE_INSUFFICIENT_PRIVILEGE) return Status::NotSupported(place, message);
  if (category == ERRCODE_TO_CATEGORY(ERRCODE_SYNTAX_ERROR) ||
      category == ERRCODE_TO_CATEGORY(ERRCODE_DATA_EXCEPTION)) {
    return Status::InvalidArgument(place, message);
  }
  return Status::IOError(place, message);
}

std::string IdArray(const std::vector<int64_t>& ids) {
  std::string text = "{";
  for (size_t i = 0; i < ids.size(); ++i) text += (i ? "," : "") + std::to_string(ids[i]);
  return text + "}";
}

Status MotionNotFound(int64_t id) {
  return Status::NotFound("mocapdb", "no motion " + std::to_string(id));
}

}  // namespace

void ClearFailure() { caught_error = nullptr; }

void RethrowIfFailed() {
  if (caught_error == nullptr) return;
  ErrorData* error = caught_error;
  caught_error = nullptr;
  ReThrowError(error);
}

Result<SpiRows> SpiReader::Query(std::string_view sql, const std::vector<std::string>& params,
                                 std::string_view place) const {
  if (caught_error != nullptr) return StatusOfCaught(place);  // poisoned: no more SPI calls
  if (params.size() > kMaxParams) return Status::Internal(place, "too many parameters");
  const std::string text(sql);
  const char* values[kMaxParams] = {};
  for (size_t i = 0; i < params.size(); ++i) values[i] = params[i].c_str();
  SpiRows rows;
  bool cxx_failed = false;
  if (!RunGuarded(text.c_str(), values, static_cast<int>(params.size()), &rows, &cxx_failed)) {
    return StatusOfCaught(place);
  }
  if (cxx_failed) return Status::Internal(place, "out of memory copying a result");
  return rows;
}

Status SpiReader::ReadOnly() const {
  return Status::NotSupported("mocapdb",
                              "the extension reads the archive only (import and "
                              "remove with the mocapdb command)");
}

Result<PutResult> SpiReader::Put(const Motion&, std::string_view, const StoredPreparation*) {
  return ReadOnly();
}
Result<Configuration> SpiReader::SetCurrentConfiguration(std::string_view) { return ReadOnly(); }
Status SpiReader::PutPreparations(const std::vector<StoredPreparation>&) { return ReadOnly(); }
Status SpiReader::SaveIndex(const StoredIndex&) { return ReadOnly(); }
Status SpiReader::SaveWindowIndex(const std::vector<StoredIndex>&) { return ReadOnly(); }
Status SpiReader::Remove(const std::vector<int64_t>&) { return ReadOnly(); }
Status SpiReader::SetLabel(int64_t, std::string_view, std::string_view) { return ReadOnly(); }

int SpiReader::schema_version() const {
  Result<SpiRows> r =
      Query("SELECT value::bigint FROM mocapdb.meta WHERE key = 'schema_version'", {}, "mocapdb");
  return r.ok() && r->rows() == 1 ? static_cast<int>(r->at(0, 0).integer) : 0;
}

namespace {

std::vector<Configuration> ConfigurationsOf(const SpiRows& r, int64_t current) {
  std::vector<Configuration> out;
  for (int i = 0; i < r.rows(); ++i) {
    Configuration c;
    c.id = r.at(i, 0).integer;
    c.key = r.at(i, 1).bytes;
    c.created_at = r.at(i, 2).bytes;
    c.prepared = r.at(i, 3).integer;
    c.current = c.id == current;
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace

Result<Configuration> SpiReader::CurrentConfiguration() const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows id,
                           Query(queries::kCurrentConfigurationId, {}, "mocapdb"));
  if (id.rows() == 0) return Status::NotFound("mocapdb", "no current configuration");
  const int64_t current = id.at(0, 0).integer;
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows rows, Query(std::string(queries::kConfigurationRows) +
                                                         "WHERE c.id = $1::bigint",
                                                     {std::to_string(current)}, "mocapdb"));
  std::vector<Configuration> configs = ConfigurationsOf(rows, current);
  if (configs.size() != 1) {
    return Status::Corruption(
        "mocapdb", "the current configuration " + std::to_string(current) + " is not stored");
  }
  return configs[0];
}

Result<std::vector<Configuration>> SpiReader::Configurations() const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows id,
                           Query(queries::kCurrentConfigurationId, {}, "mocapdb"));
  const int64_t current = id.rows() > 0 ? id.at(0, 0).integer : 0;
  MOCAPDB_ASSIGN_OR_RETURN(
      const SpiRows rows,
      Query(std::string(queries::kConfigurationRows) + "ORDER BY c.id", {}, "mocapdb"));
  return ConfigurationsOf(rows, current);
}

Result<std::vector<int64_t>> SpiReader::MissingPreparations(int64_t configuration_id) const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows r, Query(queries::kMissingPreparations,
                                                  {std::to_string(configuration_id)}, "mocapdb"));
  std::vector<int64_t> ids(r.rows());
  for (int i = 0; i < r.rows(); ++i) ids[i] = r.at(i, 0).integer;
  return ids;
}

Result<std::vector<StoredPreparation>> SpiReader::LoadPreparations(int64_t configuration_id,
                                                                   const std::vector<int64_t>* ids,
                                                                   bool with_sequences) const {
  std::vector<std::string> params = {std::to_string(configuration_id)};
  if (ids != nullptr) params.push_back(IdArray(*ids));
  MOCAPDB_ASSIGN_OR_RETURN(
      const SpiRows r,
      Query(queries::PreparedRows(with_sequences, ids != nullptr), params, "mocapdb"));
  std::vector<StoredPreparation> rows;
  rows.reserve(r.rows());
  for (int i = 0; i < r.rows(); ++i) {
    StoredPreparation row;
    row.motion_id = r.at(i, 0).integer;
    row.configuration_id = configuration_id;
    const std::string& summary = r.at(i, 1).bytes;
    if (summary.size() % sizeof(float) != 0) {
      return Status::Corruption(
          "mocapdb: motion " + std::to_string(row.motion_id),
          "summary blob has " + std::to_string(summary.size()) + " bytes, not a multiple of 4");
    }
    row.summary.resize(summary.size() / sizeof(float));
    if (!summary.empty()) std::memcpy(row.summary.data(), summary.data(), summary.size());
    if (with_sequences) row.sequences = r.at(i, 2).bytes;
    rows.push_back(std::move(row));
  }
  if (ids == nullptr) return rows;
  return queries::InOrderOf(std::move(rows), *ids);
}

namespace {

Result<StoredIndex> IndexOf(const SpiRows& r, int64_t configuration_id, int part) {
  queries::IndexRowView row;
  row.found = r.rows() > 0;
  if (row.found) {
    row.fingerprint = r.at(0, 0).bytes;
    row.points = r.at(0, 1).integer;
    row.data = r.at(0, 2).bytes;
    row.saved_at = r.at(0, 3).bytes;
  }
  return queries::DecodeIndexRow(row, configuration_id, part, "mocapdb");
}

}  // namespace

Result<StoredIndex> SpiReader::LoadIndex(int64_t configuration_id) const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows r, Query(queries::IndexRow("coarse_index", false),
                                                  {std::to_string(configuration_id)}, "mocapdb"));
  return IndexOf(r, configuration_id, -1);
}

Result<StoredIndex> SpiReader::LoadWindowIndexPart(int64_t configuration_id, int part) const {
  MOCAPDB_ASSIGN_OR_RETURN(
      const SpiRows r, Query(queries::IndexRow("window_index", true),
                             {std::to_string(configuration_id), std::to_string(part)}, "mocapdb"));
  return IndexOf(r, configuration_id, part);
}

Result<std::vector<int64_t>> SpiReader::ListIds(std::string_view where_sql) const {
  std::vector<std::string> keys;
  bool suggestions = false;
  if (where_sql.find_first_not_of(" \t\r\n") != std::string_view::npos) {
    MOCAPDB_ASSIGN_OR_RETURN(const SpiRows key_rows, Query(queries::kLabelKeys, {}, "mocapdb"));
    for (int i = 0; i < key_rows.rows(); ++i) keys.push_back(key_rows.at(i, 0).bytes);
    // A schema-v5 archive offers the filter the relation suggested_labels, as the CLI's --where
    // does (storage/postgres_backend.cc); the label columns stay the given labels only.
    suggestions = schema_version() >= 5;
  }
  Result<SpiRows> r = Query(queries::MotionFilter(keys, where_sql, suggestions), {}, "--where");
  if (!r.ok()) return r.status();
  std::vector<int64_t> ids(r->rows());
  for (int i = 0; i < r->rows(); ++i) ids[i] = r->at(i, 0).integer;
  return ids;
}

Result<std::vector<MotionInfo>> SpiReader::ReadInfos(const std::vector<int64_t>& ids) const {
  const std::vector<std::string> array = {IdArray(ids)};
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows rows, Query(queries::kInfoRows, array, "mocapdb"));
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows labels, Query(queries::kLabelRows, array, "mocapdb"));
  std::vector<MotionInfo> infos;
  std::unordered_map<int64_t, size_t> at;
  for (int i = 0; i < rows.rows(); ++i) {
    MotionInfo info;
    info.id = rows.at(i, 0).integer;
    info.name = rows.at(i, 1).bytes;
    info.source = rows.at(i, 2).bytes;
    info.format = rows.at(i, 3).bytes;
    info.content_hash = rows.at(i, 4).bytes;
    info.frame_rate_hz = rows.at(i, 5).real;
    info.frame_count = static_cast<int>(rows.at(i, 6).integer);
    info.joint_count = static_cast<int>(rows.at(i, 7).integer);
    info.duration_s = rows.at(i, 8).real;
    info.skeleton_id = rows.at(i, 9).integer;
    info.imported_at = rows.at(i, 10).bytes;
    at.emplace(info.id, infos.size());
    infos.push_back(std::move(info));
  }
  for (int i = 0; i < labels.rows(); ++i) {
    const auto it = at.find(labels.at(i, 0).integer);
    if (it != at.end()) {
      infos[it->second].labels.emplace(labels.at(i, 1).bytes, labels.at(i, 2).bytes);
    }
  }
  return infos;
}

Result<std::vector<MotionInfo>> SpiReader::List(std::string_view where_sql) const {
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> ids, ListIds(where_sql));
  return ReadInfos(ids);
}

Result<std::map<std::string, std::vector<std::string>>> SpiReader::LabelValues() const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows r, Query(queries::kLabelValues, {}, "mocapdb"));
  std::map<std::string, std::vector<std::string>> out;
  for (int i = 0; i < r.rows(); ++i) out[r.at(i, 0).bytes].push_back(r.at(i, 1).bytes);
  return out;
}

Result<int64_t> SpiReader::MotionCount() const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows r, Query(queries::kMotionCount, {}, "mocapdb"));
  return r.rows() > 0 ? r.at(0, 0).integer : 0;
}

Result<MotionInfo> SpiReader::Info(int64_t id) const {
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({id}));
  if (infos.empty()) return MotionNotFound(id);
  return std::move(infos[0]);
}

Result<MotionInfo> SpiReader::Resolve(std::string_view id_or_name) const {
  int64_t id = 0;
  if (storage::ParseMotionId(id_or_name, &id)) {
    MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({id}));
    if (!infos.empty()) return std::move(infos[0]);
  }
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows r,
                           Query(queries::kIdsByName, {std::string(id_or_name)}, "mocapdb"));
  const std::string quoted = "\"" + std::string(id_or_name) + "\"";
  if (r.rows() == 0) return Status::NotFound("mocapdb", "no motion with id or name " + quoted);
  if (r.rows() > 1) {
    std::string list;
    for (int i = 0; i < r.rows(); ++i) list += (i ? ", " : "") + std::to_string(r.at(i, 0).integer);
    return Status::InvalidArgument("mocapdb", "name " + quoted + " is ambiguous: motions " + list);
  }
  return Info(r.at(0, 0).integer);
}

Result<Motion> SpiReader::Load(int64_t id) const {
  MOCAPDB_ASSIGN_OR_RETURN(const SpiRows r,
                           Query(queries::kMotionRow, {std::to_string(id)}, "mocapdb"));
  if (r.rows() == 0) return MotionNotFound(id);
  queries::MotionRowView row;
  row.name = r.at(0, 0).bytes;
  row.source = r.at(0, 1).bytes;
  row.format = r.at(0, 2).bytes;
  row.frame_rate_hz = r.at(0, 3).real;
  row.frames = r.at(0, 4).integer;
  row.joints = r.at(0, 5).integer;
  row.channel_count = r.at(0, 6).integer;
  row.definition = r.at(0, 7).bytes;
  row.has_frames = !r.at(0, 8).null;
  row.positions = r.at(0, 8).bytes;
  row.channels = r.at(0, 9).bytes;
  MOCAPDB_ASSIGN_OR_RETURN(Motion motion,
                           queries::DecodeMotionRow(row, "mocapdb: motion " + std::to_string(id)));
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<MotionInfo> infos, ReadInfos({id}));
  if (!infos.empty()) motion.labels = std::move(infos[0].labels);
  return motion;
}

}  // namespace mocapdb::sql::postgres
