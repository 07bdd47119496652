// File: storage/archive.h
//
// The archive: motions (skeleton, raw channels, joint world positions), their labels, their
// prepared sequences and summary vectors per search configuration, and the persisted coarse and
// window indexes. It lives in one SQLite file (the embedded default) or in a PostgreSQL database
// (a location such as "postgresql://user@host:5432/dbname"; see IsPostgresLocation), behind this
// one interface: callers never know which. Archive is the only way in: it owns one connection,
// creates and migrates the schema, and makes every write one transaction, so a failed or
// interrupted write leaves the archive as it was.
//
// Concurrency: an Archive is move-only and NOT thread-safe (one per thread). Many Archives, in
// one process or many (on PostgreSQL: on many machines), may open the same archive: readers never
// block and see a consistent snapshot (a List or Load sees either none or all of a concurrent
// Put), and a writer waits up to OpenOptions::busy_timeout_ms for another writer's lock before
// failing with Busy. SQLite: the file is in WAL mode and one writer runs at a time. PostgreSQL:
// writers run concurrently; content-hash deduplication is a UNIQUE constraint, so two machines
// importing the same bytes at once store them once; index saves of one configuration serialise
// on an advisory lock (postgres_backend.cc).
//
// Usage:
//   OpenOptions options;
//   options.create_if_missing = true;
//   MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open("dance.mocapdb", options));
//   MOCAPDB_ASSIGN_OR_RETURN(PutResult put, archive.Put(motion, ContentHash(file_bytes)));
//   MOCAPDB_ASSIGN_OR_RETURN(auto walks, archive.List("content = 'walk' AND frames > 100"));
#ifndef MOCAPDB_STORAGE_ARCHIVE_H_
#define MOCAPDB_STORAGE_ARCHIVE_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

struct sqlite3;  // SQLite's connection type; sqlite3.h stays out of headers (house rule 2)

namespace mocapdb {

namespace storage {
class Backend;
}

// Which implementation holds an archive.
enum class ArchiveKind { kSqlite, kPostgres };

// True when `location` names a PostgreSQL database rather than a file: a URI beginning
// "postgresql://" or "postgres://", or a libpq keyword/value string ("service=team",
// "host=db dbname=mocap", as libpq parses it). Everything else is a path. Pure.
bool IsPostgresLocation(std::string_view location);

// `location` as messages and JSON name it: a path as it is; a PostgreSQL location as
// "postgresql://user@host:port/dbname" (what libpq parses of it; never its password). Pure.
std::string ArchiveDisplayName(std::string_view location);

// How to open an archive. Behaviour first, then performance.
struct OpenOptions {
  // Create the file (and an empty archive in it) when it does not exist, or initialise an empty
  // (zero-byte) file. Default false: a missing file is NotFound "<path>: no such archive".
  // PostgreSQL: the database must exist (mocapdb never creates databases); this creates the
  // archive's schema `mocapdb` in it. Without it a database lacking that schema is NotFound.
  bool create_if_missing = false;
  // Open with SQLITE_OPEN_READONLY: Put, Remove and SetLabel fail with NotSupported, and an
  // archive of an older schema is refused (it cannot be migrated). On a read-only file system
  // (where SQLite cannot create the WAL's PATH-shm) the file is read as immutable instead, when
  // no PATH-wal with unfinished commits lies beside it. Default false.
  bool read_only = false;
  // How long a write waits for another connection's write lock, in milliseconds, before
  // failing with Busy. Readers never wait (WAL; PostgreSQL's MVCC). Default 5000; 0 fails at
  // once (PostgreSQL: lock_timeout; a server that does not answer fails after connect_timeout).
  int busy_timeout_ms = 5000;
};

// "file:/absolute/path?immutable=1", percent-encoded: the URI (for SQLITE_OPEN_READONLY |
// SQLITE_OPEN_URI) that reads an archive on read-only media without creating PATH-shm.
std::string ImmutableArchiveUri(const std::filesystem::path& path);

// A label value proposed by `mocapdb suggest` (search/label_vote.h) rather than given: kept
// apart from the given labels (MotionInfo::suggested; the --where relation suggested_labels) until
// a person accepts it (then it is a given label) or rejects it. Plain data.
struct SuggestedLabel {
  std::string value;
  double confidence = 0;     // in [0, 1]: the share of the neighbours' weight voting for value
  std::string method;        // how it was made, e.g. "knn altk k=10 configuration 2"
  std::string suggested_at;  // when it was stored, ISO 8601 UTC (set by the archive)
};

// A motion's row without its frames: what List, Info and Resolve return. Plain data.
struct MotionInfo {
  int64_t id = 0;            // stable: never reused, kept by an update in place
  std::string name;          // display name; not unique
  std::string source;        // where it came from (a path)
  std::string format;        // "bvh", ...
  std::string content_hash;  // ContentHash of the source bytes
  double frame_rate_hz = 0;
  int frame_count = 0;
  int joint_count = 0;
  double duration_s = 0;
  int64_t skeleton_id = 0;  // motions with equal skeletons share one id
  std::string imported_at;  // when the row was last written, ISO 8601 UTC "2024-05-01T12:00:00Z"
  Labels labels;            // the given labels (a person's or an import's); never suggestions
  // Suggested labels (SuggestedLabel), by key; a key is never in both maps. Empty for an
  // archive older than schema v5 read as it is.
  std::map<std::string, SuggestedLabel> suggested;
};

// One suggestion to store (Archive::PutSuggestedLabels). Plain data.
struct LabelSuggestion {
  int64_t motion_id = 0;
  std::string key;
  SuggestedLabel label;  // label.suggested_at is ignored (the archive sets it)
};

// A search configuration as stored: the canonical text the sql/ layer builds (preparation and
// summary options) and the id that keys every row derived with it. Plain data.
struct Configuration {
  int64_t id = 0;          // never reused
  std::string key;         // canonical text; UNIQUE in the archive
  std::string created_at;  // ISO 8601 UTC
  bool current = false;    // the archive's current configuration (exactly one, once set)
  int64_t prepared = 0;    // motions with stored rows for it (Configurations() only)
};

// What a motion keeps per configuration: opaque to storage (the sql/ layer encodes it with
// engine::EncodePrepared), and the fixed-length summary vector the coarse index is built from.
struct StoredPreparation {
  int64_t motion_id = 0;         // ignored by Put (the row goes to the motion it writes)
  int64_t configuration_id = 0;  // must name a stored configuration (else nothing is written)
  std::string sequences;         // engine::EncodePrepared bytes
  std::vector<float> summary;    // stored as float32 little-endian
};

// A persisted coarse index of one configuration: engine::CoarseIndex::Serialize bytes, the
// fingerprint of the summaries it was built over, and its point count.
struct StoredIndex {
  int64_t configuration_id = 0;
  uint64_t fingerprint = 0;
  int64_t points = 0;
  std::string data;
  std::string saved_at;  // ISO 8601 UTC
};

// What Put did. Persistent in no way; values may be printed.
enum class PutKind { kInserted, kUpdated, kSkipped };

struct PutResult {
  int64_t id = 0;  // the stored motion (for kSkipped: the one already there)
  PutKind kind = PutKind::kInserted;
  std::string note;  // for kSkipped: "same content as motion 12 (name)"
};

// One motion for Archive::PutGroups: what Put takes. Plain data; the pointed-to motion and
// preparation (null for none) must outlive the call.
struct PutRequest {
  const Motion* motion = nullptr;
  std::string_view content_hash;
  const StoredPreparation* preparation = nullptr;
};

// What Archive::PutGroups did with one group. Plain data.
struct PutGroupResult {
  Status status;                // OK, or why nothing of the group is stored
  size_t failed_motion = 0;     // when !status.ok(): the index in the group of the failed motion
  std::vector<PutResult> puts;  // when status.ok(): one per motion, in order
};

// A handle on one archive. Move-only RAII: the connection closes with the handle.
class Archive {
 public:
  // Opens (and with create_if_missing, creates) the archive at `path`, migrating an older
  // schema to the current one (each step one transaction). A `path` for which
  // IsPostgresLocation holds is a PostgreSQL connection (its password never appears in
  // path() or messages); its errors: IOError "<host:port/db>: could not connect: ..." for a
  // server that is down or refuses, NotFound "<db>: no such archive (no schema mocapdb)",
  // NotSupported for a newer schema, as below. SQLite errors:
  //   NotFound "<path>: no such archive" when missing and !create_if_missing;
  //   Corruption "<path>: not a mocapdb archive: file is not a database" for a non-SQLite file;
  //   InvalidArgument "<path>: not a mocapdb archive (...)" for a SQLite file of another program
  //     (or an empty file opened without create_if_missing); such files are never modified;
  //   NotSupported "<path>: archive schema v9 is newer than v2 ..." for a newer schema;
  //   NotSupported "<path>: archive schema v1 is older than v5: open it writable once to
  //     migrate" for a read-only open of a schema older than v3 (v3 lacks only the window
  //     index table and is read as it is; a writable open migrates it);
  //   Busy / IOError from SQLite, with its message and the path.
  // Cost: a few small queries; a migration may rewrite tables. Thread-safe (distinct handles).
  static Result<Archive> Open(const std::filesystem::path& path, const OpenOptions& options);
  // An archive over any implementation of storage/backend.h (the PostgreSQL extension's reader
  // of its own transaction), named `location` in messages. REQUIRES: backend is not null.
  static Archive FromBackend(std::filesystem::path location,
                             std::unique_ptr<storage::Backend> backend);

  Archive(Archive&& other) noexcept;
  Archive& operator=(Archive&& other) noexcept;
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;
  ~Archive();

  // Ok when this handle may write; else why not, as its first write would say it: NotSupported
  // naming the archive for a read-only open, a PostgreSQL role that may only read or a hot
  // standby named alone. A replicated PostgreSQL location connects to its primary here (IOError
  // naming the hosts when none answers), so a command that only reads should not ask.
  // Lets a command refuse before its work rather than fail every item of it.
  Status CheckWritable() const;

  // Stores `motion` (skeleton, channels, positions, labels) under `content_hash` in ONE write
  // transaction:
  //   - a motion with the same content_hash is already stored -> kSkipped, nothing written,
  //     id = that motion, note "same content as motion 12 (name)";
  //   - else a motion with the same non-empty source is stored -> kUpdated in place: the id is
  //     kept; name, format, frames, labels, skeleton, hash, counts and imported_at are replaced
  //     (the oldest such motion when several share the source);
  //   - else kInserted with a new id.
  // The motion is validated before anything is written: InvalidArgument "<name>: ..." when the
  // hash is empty, the frame rate is not finite and positive, there are no joints, a parent
  // does not precede its child, an offset is not finite, positions are not frame_count x 3J,
  // or channels are not frame_count x channel_count values. Positions and channels are stored
  // as float32 (BVH prints 6 significant digits). Any failure rolls back: the archive is as
  // before. NotSupported when read-only; Busy when another writer holds the lock too long.
  // Cost: O(frames x values) to encode, one transaction (one fsync of the WAL at checkpoints).
  Result<PutResult> Put(const Motion& motion, std::string_view content_hash);
  // The same, and in the SAME transaction stores `preparation` for the written motion (inserted
  // or updated: an update first deletes the motion's rows of every configuration, which were
  // made from the old frames). For kSkipped nothing is written. When the preparation cannot be
  // written (InvalidArgument "...: preparation: no configuration 7" for an unknown
  // configuration id, an empty summary) the whole Put rolls back: no motion row either.
  Result<PutResult> Put(const Motion& motion, std::string_view content_hash,
                        const StoredPreparation& preparation);
  // Stores groups of motions (a group: the motions of one file), each group all or none. Every
  // motion is stored as Put stores it (skipped, updated in place or inserted; a later motion
  // sees the earlier ones), and a group one of whose motions fails leaves nothing of itself:
  // its status is that motion's error, the other groups are stored. Returns one PutGroupResult
  // per group, in order. An error of the whole call (NotSupported
  // when read-only, Busy, IOError, a failed commit) means no group was stored.
  // SQLite: ONE write transaction, a savepoint per group; its commit and the WAL checkpoint it
  // may run are paid once for all groups (what makes `import` fast). PostgreSQL: each motion in
  // its own transaction as Put; a failed group's inserted motions are removed again, and a
  // motion it updated before the failure keeps its new frames (the error says so).
  Result<std::vector<PutGroupResult>> PutGroups(const std::vector<std::vector<PutRequest>>& groups);

  // --- Configurations (see Configuration) ---
  // Finds or inserts the configuration with this exact `key` and makes it current, in one
  // transaction; returns it. Rows of other configurations stay but are no longer current.
  // InvalidArgument when key is empty; NotSupported when read-only. Cost: two indexed writes.
  Result<Configuration> SetCurrentConfiguration(std::string_view key);
  // The current configuration, or NotFound "<path>: no current configuration" before the
  // first SetCurrentConfiguration. `prepared` is filled. Cost: O(motions) for the count.
  Result<Configuration> CurrentConfiguration() const;
  // Every stored configuration, by id, with its `prepared` counts.
  Result<std::vector<Configuration>> Configurations() const;

  // --- Stored preparations ---
  // Writes (insert or replace) every row in ONE transaction. InvalidArgument naming the motion
  // for an unknown motion or configuration or an empty summary; nothing is written then.
  // NotSupported when read-only. Cost: O(total bytes).
  Status PutPreparations(const std::vector<StoredPreparation>& rows);
  // Ids of motions with no row for `configuration_id`, ascending. O(motions) indexed lookups.
  Result<std::vector<int64_t>> MissingPreparations(int64_t configuration_id) const;
  // Rows of `configuration_id` for `ids` (in the order of `ids`; ids without a row are left out),
  // or for every motion when `ids` is null (ascending id). With with_sequences false the
  // `sequences` bytes are not read (summaries only: what the index needs). Corruption naming the
  // motion when a summary blob's size is not a multiple of 4. One read snapshot.
  Result<std::vector<StoredPreparation>> LoadPreparations(int64_t configuration_id,
                                                          const std::vector<int64_t>* ids,
                                                          bool with_sequences) const;
  // How many leading bytes of a `size`-byte sequences blob a reader needs, from its first
  // min(size, head_bytes) bytes (`head`); at most `size`.
  using PrefixLength = std::function<size_t(std::string_view head, size_t size)>;
  // The rows of `configuration_id` for `ids` (in their order; ids without a row left out) with
  // only the first prefix_length(head, size) bytes of each `sequences` blob read, and no summary:
  // what a reader of one section of the blob needs (engine::PreparedPrefixBytes: an A-LTK rerank
  // reads the features alone). SQLite reads the blob incrementally and leaves the pages past the
  // prefix unread; PostgreSQL reads the whole value and cuts it. One read snapshot.
  Result<std::vector<StoredPreparation>> LoadSequencePrefixes(
      int64_t configuration_id, const std::vector<int64_t>& ids, size_t head_bytes,
      const PrefixLength& prefix_length) const;

  // --- The persisted coarse index (one per configuration) ---
  // Replaces the stored index of index.configuration_id. NotSupported when read-only;
  // InvalidArgument for an unknown configuration.
  Status SaveIndex(const StoredIndex& index);
  // The stored index of `configuration_id`, or NotFound "<path>: no stored index for
  // configuration 3". The bytes are returned as stored; checking them is the reader's job.
  Result<StoredIndex> LoadIndex(int64_t configuration_id) const;
  // The window index of partial queries (search/search_session.h), in parts (schema.cc): replaces
  // every stored part of the configuration by `parts` (part i = parts[i], all with one
  // configuration_id and fingerprint) in ONE transaction. NotSupported when read-only;
  // InvalidArgument for an unknown configuration or no parts.
  Status SaveWindowIndex(const std::vector<StoredIndex>& parts);
  // Part `part` of the stored window index, or NotFound "<path>: no stored window index part 2
  // for configuration 3" (also for a v3 archive opened read-only, which has no such table).
  Result<StoredIndex> LoadWindowIndexPart(int64_t configuration_id, int part) const;

  // Motions passing `where_sql`, ordered by id, with their labels. The filter is an SQL
  // expression over a view with one column per motion field:
  //   id, name, source, format, frames, fps, duration, joints, imported_at
  // and one TEXT column per label key present in the archive (NULL where a motion lacks the
  // label); a key that collides (case-insensitively) with a field or an earlier key is named
  // label_<key>. Example: "content = 'walk' AND frames > 100". Empty (or blank) = all motions.
  // The label columns and the relation `labels` (motion_id, key, value) hold GIVEN labels only,
  // so "style = 'x'" never matches a suggestion; suggestions are the relation
  // `suggested_labels` (motion_id, key, value, confidence, method, suggested_at), e.g.
  // "id IN (SELECT motion_id FROM suggested_labels WHERE key = 'style' AND confidence >= 0.9)"
  // (schema v5; an older archive read as it is has no such relation).
  // The filter is compiled as exactly one read-only statement: an authorizer allows only reads
  // and function calls, and text after a ';' ending the statement is refused. Errors:
  // InvalidArgument "--where: <SQLite's text>" ("--where: no such column: contnt",
  // "--where: not authorized"), InvalidArgument "--where: only one statement is allowed".
  // All reads happen in one snapshot. Cost: O(motions x label keys) plus the filter's own cost.
  Result<std::vector<MotionInfo>> List(std::string_view where_sql = {}) const;
  // The ids List would return, without reading the rows. Same filter and errors.
  Result<std::vector<int64_t>> ListIds(std::string_view where_sql = {}) const;
  // Every label key with its distinct values, both sorted: what a browser's filter offers. One
  // indexed scan of the labels table (no motion rows are read). Cost: O(labels).
  Result<std::map<std::string, std::vector<std::string>>> LabelValues() const;
  // The number of stored motions. Cost: one count.
  Result<int64_t> MotionCount() const;

  // One motion's row. NotFound "<path>: motion 99". Cost: two indexed lookups.
  Result<MotionInfo> Info(int64_t id) const;
  // `id_or_name` as a decimal id when it is one and such a motion exists, else as an exact
  // (case-sensitive) name. NotFound "<path>: no motion with id or name \"x\""; InvalidArgument
  // "<path>: name \"x\" is ambiguous: motions 3, 7" when several motions have that name.
  Result<MotionInfo> Resolve(std::string_view id_or_name) const;

  // The full motion as stored: skeleton, channels and positions (float32 values widened back),
  // labels, name, source, format, frame rate. NotFound "<path>: motion 99"; Corruption
  // "<path>: motion 12: positions blob has 1000 bytes, expected 1024" (or a bad skeleton) when
  // the stored data fails its checks. One read snapshot. Cost: O(frames x values).
  Result<Motion> Load(int64_t id) const;

  // Removes the motions (frames, labels and prepared rows with them) and skeletons no longer used,
  // in one transaction. Duplicate ids count once; an empty list does nothing. NotFound
  // "<path>: motion 99" when any id is unknown, and then nothing is removed. NotSupported when
  // read-only.
  Status Remove(const std::vector<int64_t>& ids);

  // Sets label `key` of motion `id` to `value`, replacing any previous value, and removes a
  // suggestion of that key (a given label replaces a suggested one), in one transaction.
  // InvalidArgument when key is empty; NotFound "<path>: motion 99"; NotSupported when read-only.
  Status SetLabel(int64_t id, std::string_view key, std::string_view value);

  // --- Suggested labels (schema v5; see SuggestedLabel) ---
  // Stores `rows` as suggested labels in ONE transaction and returns how many were stored. A row
  // whose motion has a given label of that key is not stored (a suggestion never replaces a
  // given label); one whose motion has a suggestion of that key replaces it. Errors, and then
  // nothing is written: InvalidArgument "<path>: motion 3: suggested label: ..." for an empty
  // key or value or a confidence outside [0, 1] (or not finite); NotFound "<path>: no motion 99";
  // NotSupported when read-only (or for a backend without suggestions). A later Put that updates
  // a motion in place drops its suggestions (they were made from its old frames); Remove drops
  // them with the motion. Cost: two indexed lookups and one write per row.
  Result<int64_t> PutSuggestedLabels(const std::vector<LabelSuggestion>& rows);
  // Accepts the suggestion of `key` on motion `id`: it becomes a given label with the same value
  // and the suggestion is removed, in one transaction; returns the value. NotFound "<path>:
  // motion 3 has no suggested label \"style\"" (also for an unknown motion); NotSupported when
  // read-only.
  Result<std::string> AcceptSuggestedLabel(int64_t id, std::string_view key);
  // Rejects (removes) the suggestion of `key` on motion `id`; given labels are untouched. Errors
  // as AcceptSuggestedLabel.
  Status RejectSuggestedLabel(int64_t id, std::string_view key);

  // The schema version: after a successful Open always the current one.
  int schema_version() const;
  // The location given to Open (a PostgreSQL URI without its password).
  const std::filesystem::path& path() const { return path_; }
  // Which backend holds the archive.
  ArchiveKind kind() const;
  // Number of stored motions; -1 if the count query fails (only on I/O errors). O(motions).
  int64_t motion_count() const;
  // The SQLite connection, for the sql/ layer (registering functions, running user SQL), or
  // null for a PostgreSQL archive. Owned by the Archive: never close it. Same thread rules.
  struct sqlite3* raw_handle() const;
  // The libpq connection (a PGconn*) of a PostgreSQL archive, or null. Owned by the Archive.
  void* postgres_handle() const;

 private:
  Archive(std::filesystem::path path, std::unique_ptr<storage::Backend> backend);

  std::filesystem::path path_;
  std::unique_ptr<storage::Backend> backend_;
};

}  // namespace mocapdb

#endif  // MOCAPDB_STORAGE_ARCHIVE_H_
