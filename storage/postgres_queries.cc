// The reads of a PostgreSQL archive as SQL text: see postgres_queries.h.
#include "storage/postgres_queries.h"

#include <cstdlib>
#include <unordered_map>

#include "storage/backend.h"
#include "storage/internal/codec.h"
#include "storage/internal/motion_filter.h"
#include "storage/internal/pg_connection.h"

namespace mocapdb::storage::postgres {

std::string PreparedRows(bool with_sequences, bool by_ids) {
  return std::string("SELECT motion_id, summary") + (with_sequences ? ", sequences" : "") +
         " FROM mocapdb.prepared WHERE configuration_id = $1::bigint" +
         (by_ids ? " AND motion_id = ANY ($2::bigint[])" : "") + " ORDER BY motion_id";
}

std::string IndexRow(std::string_view table, bool part) {
  return "SELECT fingerprint, points, data, saved_at FROM mocapdb." + std::string(table) +
         " WHERE configuration_id = $1::bigint" + (part ? " AND part = $2::integer" : "");
}

std::string MotionFilter(const std::vector<std::string>& label_keys, std::string_view where_sql,
                         bool suggestions) {
  if (where_sql.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    return "SELECT id FROM mocapdb.motions ORDER BY id";
  }
  const std::vector<std::string> columns = LabelColumnNames(label_keys);
  // CTEs named as the archive's tables shadow any table of those names on the search path, so
  // a subquery of the user's ("id IN (SELECT motion_id FROM labels ...)") reads the archive as
  // it does in the SQLite archive, whatever the session's search_path.
  // NOT MATERIALIZED: each reference reads the table through its indexes (a materialized
  // labels CTE made every label column scan all labels: 104 ms against 0.7 ms in SQLite at 1,000
  // motions, bench/search/backends_bench).
  std::string sql =
      "WITH motions AS NOT MATERIALIZED (SELECT * FROM mocapdb.motions), labels AS NOT "
      "MATERIALIZED (SELECT * FROM mocapdb.labels), ";
  if (suggestions) {
    sql.append("suggested_labels AS NOT MATERIALIZED (SELECT * FROM mocapdb.suggested_labels), ");
  }
  sql.append("motion_fields AS (SELECT ");
  for (const auto& [expr, alias] : internal::kFilterFieldColumns) {
    sql.append(expr).append(" AS ").append(alias).append(", ");
  }
  for (size_t i = 0; i < label_keys.size(); ++i) {
    sql.append("(SELECT l.value FROM labels AS l WHERE l.motion_id = m.id AND l.key = ")
        .append(internal::PgLiteral(label_keys[i]))
        .append(") AS ")
        .append(internal::PgIdentifier(columns[i]))
        .append(", ");
  }
  sql.resize(sql.size() - 2);
  // The user text sits on lines of its own, so a trailing "-- comment" ends at its newline.
  sql.append(" FROM motions AS m)\nSELECT id FROM motion_fields WHERE (\n")
      .append(where_sql)
      .append("\n) ORDER BY id");
  return sql;
}

Result<Motion> DecodeMotionRow(const MotionRowView& row, std::string_view place) {
  Motion motion;
  motion.name = row.name;
  motion.source = row.source;
  motion.format = row.format;
  motion.frame_rate_hz = row.frame_rate_hz;
  MOCAPDB_ASSIGN_OR_RETURN(motion.skeleton, internal::DecodeSkeleton(row.definition, place));
  if (motion.skeleton.joint_count() != row.joints ||
      motion.skeleton.channel_count() != row.channel_count) {
    return Status::Corruption(
        place, "the skeleton has " + std::to_string(motion.skeleton.joint_count()) +
                   " joints and " + std::to_string(motion.skeleton.channel_count()) +
                   " channels, the row says " + std::to_string(row.joints) + " and " +
                   std::to_string(row.channel_count));
  }
  if (!row.has_frames || row.frames < 0) return Status::Corruption(place, "no frames row");
  motion.frame_count = static_cast<int>(row.frames);
  MOCAPDB_ASSIGN_OR_RETURN(motion.positions,
                           internal::DecodePositions(row.positions, motion.frame_count,
                                                     static_cast<int>(3 * row.joints), place));
  MOCAPDB_ASSIGN_OR_RETURN(
      motion.channels,
      internal::DecodeChannels(row.channels, static_cast<size_t>(row.frames * row.channel_count),
                               place));
  return motion;
}

Result<StoredIndex> DecodeIndexRow(const IndexRowView& row, int64_t configuration_id, int part,
                                   std::string_view place) {
  if (!row.found) {
    return Status::NotFound(
        place, part >= 0 ? "no stored window index part " + std::to_string(part) +
                               " for configuration " + std::to_string(configuration_id)
                         : "no stored index for configuration " + std::to_string(configuration_id));
  }
  StoredIndex out;
  out.configuration_id = configuration_id;
  const std::string hex(row.fingerprint);
  char* end = nullptr;
  out.fingerprint = std::strtoull(hex.c_str(), &end, 16);
  if (hex.size() != 16 || end != hex.c_str() + hex.size()) out.fingerprint = 0;
  out.points = row.points;
  out.data = std::string(row.data);
  out.saved_at = std::string(row.saved_at);
  return out;
}

std::vector<StoredPreparation> InOrderOf(std::vector<StoredPreparation> rows,
                                         const std::vector<int64_t>& ids) {
  std::unordered_map<int64_t, size_t> at;
  for (size_t i = 0; i < rows.size(); ++i) at.emplace(rows[i].motion_id, i);
  std::vector<StoredPreparation> out;
  out.reserve(ids.size());
  for (int64_t id : ids) {
    const auto it = at.find(id);
    if (it != at.end()) out.push_back(rows[it->second]);
  }
  return out;
}

}  // namespace mocapdb::storage::postgres
