// File: storage/postgres_queries.h
//
// The reads of a PostgreSQL archive (schema `mocapdb`, internal/postgres_schema.h) as SQL text,
// shared by the two readers that run them: the libpq backend (internal/postgres_backend.h) and
// the PostgreSQL extension's reader of the calling transaction (sql/postgres/), so that both
// read the same rows the same way. Parameters are $1, $2, ...; an id list is one text
// parameter in bigint[] form ("{1,2,3}"). Column order is part of each contract. Pure data.
#ifndef MOCAPDB_STORAGE_POSTGRES_QUERIES_H_
#define MOCAPDB_STORAGE_POSTGRES_QUERIES_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"
#include "storage/archive.h"

namespace mocapdb::storage::postgres {

// MotionInfo rows of ids $1 (bigint[]), by id: id, name, source, format, content_hash,
// frame_rate_hz, frame_count, joint_count, duration_s, skeleton_id, imported_at.
inline constexpr std::string_view kInfoRows =
    "SELECT id, name, source, format, content_hash, frame_rate_hz, frame_count, joint_count, "
    "duration_s, skeleton_id, imported_at FROM mocapdb.motions WHERE id = ANY ($1::bigint[]) "
    "ORDER BY id";
// Labels of ids $1 (bigint[]): motion_id, key, value, by motion and key.
inline constexpr std::string_view kLabelRows =
    "SELECT motion_id, key, value FROM mocapdb.labels WHERE motion_id = ANY ($1::bigint[]) "
    "ORDER BY motion_id, key";
// Suggested labels of ids $1 (bigint[]), schema v5: motion_id, key, value, confidence, method,
// suggested_at, by motion and key.
inline constexpr std::string_view kSuggestedLabelRows =
    "SELECT motion_id, key, value, confidence, method, suggested_at FROM mocapdb.suggested_labels "
    "WHERE motion_id = ANY ($1::bigint[]) ORDER BY motion_id, key";
// Ids of the motions named $1, ascending.
inline constexpr std::string_view kIdsByName =
    "SELECT id FROM mocapdb.motions WHERE name = $1 ORDER BY id";
// One motion $1 with its skeleton and frames: name, source, format, frame_rate_hz, frame_count,
// joint_count, channel_count, definition, positions, channels (frames NULL when missing).
inline constexpr std::string_view kMotionRow =
    "SELECT m.name, m.source, m.format, m.frame_rate_hz, m.frame_count, m.joint_count, "
    "m.channel_count, s.definition, f.positions, f.channels FROM mocapdb.motions AS m JOIN "
    "mocapdb.skeletons AS s ON s.id = m.skeleton_id LEFT JOIN mocapdb.frames AS f ON "
    "f.motion_id = m.id WHERE m.id = $1::bigint";
// Every distinct (key, value) of the labels, sorted.
inline constexpr std::string_view kLabelValues =
    "SELECT DISTINCT key, value FROM mocapdb.labels ORDER BY key, value";
inline constexpr std::string_view kLabelKeys =
    "SELECT DISTINCT key FROM mocapdb.labels ORDER BY key";
inline constexpr std::string_view kMotionCount = "SELECT count(*) FROM mocapdb.motions";
// meta.current_configuration as bigint (no row before the first configuration).
inline constexpr std::string_view kCurrentConfigurationId =
    "SELECT value::bigint FROM mocapdb.meta WHERE key = 'current_configuration'";
// Configuration rows (id, key, created_at, prepared count): append "WHERE c.id = $1" or
// "ORDER BY c.id".
inline constexpr std::string_view kConfigurationRows =
    "SELECT c.id, c.key, c.created_at, (SELECT count(*) FROM mocapdb.prepared AS p WHERE "
    "p.configuration_id = c.id) FROM mocapdb.configurations AS c ";
// Ids of motions without a prepared row of configuration $1, ascending.
inline constexpr std::string_view kMissingPreparations =
    "SELECT m.id FROM mocapdb.motions AS m WHERE NOT EXISTS (SELECT 1 FROM mocapdb.prepared AS p "
    "WHERE p.configuration_id = $1::bigint AND p.motion_id = m.id) ORDER BY m.id";

// Prepared rows of configuration $1 (motion_id, summary[, sequences]), by motion id; with
// `by_ids`, only the motions of $2 (bigint[]).
std::string PreparedRows(bool with_sequences, bool by_ids);
// The stored index row (fingerprint, points, data, saved_at) of configuration $1 in `table`
// ("coarse_index", or "window_index" with part $2 when `part`).
std::string IndexRow(std::string_view table, bool part);
// The --where filter over the view of motion fields and label columns (storage/backend.h
// LabelColumnNames), yielding ids in ascending order; `label_keys` sorted and distinct, as
// kLabelKeys returns them. The user's text is spliced in on lines of its own: run the result
// in a read-only transaction (it is the user's own SQL, with the user's privileges). With
// `suggestions` (the reader knows the archive is of schema v5) the relation suggested_labels is
// offered too; without, a filter naming it fails as for any unknown relation.
std::string MotionFilter(const std::vector<std::string>& label_keys, std::string_view where_sql,
                         bool suggestions = false);

// The columns of one kMotionRow row, as a reader got them.
struct MotionRowView {
  std::string_view name, source, format;
  double frame_rate_hz = 0;
  int64_t frames = 0, joints = 0, channel_count = 0;
  std::string_view definition;  // the skeleton's canonical JSON
  bool has_frames = false;      // false when the frames row is missing (NULL columns)
  std::string_view positions, channels;
};

// The Motion of a kMotionRow row (labels not included: kLabelRows has them). Corruption naming
// `place` when the skeleton does not decode or disagrees with the counts, the frames row is
// missing, or a blob's size is wrong. Pure.
Result<Motion> DecodeMotionRow(const MotionRowView& row, std::string_view place);

// The StoredIndex of an IndexRow row (fingerprint as 16 hex digits: an unreadable one reads as
// 0, which matches nothing, so the reader rebuilds); NotFound "<place>: no stored index for
// configuration 3" (or "... window index part 2 ...", part >= 0) when there was no row.
struct IndexRowView {
  bool found = false;
  std::string_view fingerprint;
  int64_t points = 0;
  std::string_view data, saved_at;
};
Result<StoredIndex> DecodeIndexRow(const IndexRowView& row, int64_t configuration_id, int part,
                                   std::string_view place);

// `rows` (one per motion) in the order of `ids`, as LoadPreparations returns them; ids without
// a row are left out. O(rows + ids).
std::vector<StoredPreparation> InOrderOf(std::vector<StoredPreparation> rows,
                                         const std::vector<int64_t>& ids);

}  // namespace mocapdb::storage::postgres

#endif  // MOCAPDB_STORAGE_POSTGRES_QUERIES_H_
