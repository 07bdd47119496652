// File: storage/shard_set.h
//
// A sharded archive (issue 18, docs/scale.md "Shards"): several PostgreSQL archives, each one an
// ordinary archive of its own server, that together hold one collection of motions. Its location
// is a text file whose name ends in ".shards", listing one PostgreSQL location per line (a URI
// or keyword/value conninfo; blank lines and lines starting with '#' are ignored), in a fixed
// order: a motion's shard is its place in that list.
//
// Placement: ShardOf(content hash, N) is the jump consistent hash (Lamping and Veach, 2014) of
// the hash's first 16 hex digits, so motions spread evenly, the same file always lands on the
// same shard, and appending shard N+1 to the list moves only the motions that now map to it
// (about 1/(N+1) of them, all onto the new shard).
//
// Fan-out: QueryShards sends one statement to every shard at once (connect to each at once, send
// to each with libpq's asynchronous API, then read each result), so the shards compute in
// parallel.
// Not thread-safe; no state is kept between calls.
#ifndef MOCAPDB_STORAGE_SHARD_SET_H_
#define MOCAPDB_STORAGE_SHARD_SET_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"
#include "storage/archive.h"

namespace mocapdb::storage {

struct ShardSet {
  std::filesystem::path file;
  std::vector<std::string> locations;  // in the file's order; at least one
};

// True when `location` names a shard list (ends in ".shards"). Pure.
bool IsShardSetLocation(std::string_view location);

// Reads a shard list. NotFound "<file>: no such shard list"; InvalidArgument "<file>:3: ..." for
// a line that is not a PostgreSQL location (postgresql:// or postgres:// URI, or a conninfo with
// '='), "<file>: lists no shard", or "<file>:4: shard listed twice (line 2)". Cost: the file.
Result<ShardSet> ReadShardSet(const std::filesystem::path& file);

// The shard (0 .. shards-1) of a motion whose content hash (storage/content_hash.h, 32 hex
// characters) is `content_hash`: jump consistent hash of its first 16 hex digits. REQUIRES
// shards >= 1; a hash with fewer or non-hex digits uses what parses (never fails). Pure.
int ShardOf(std::string_view content_hash, int shards);

// One parameter of a statement: text, NULL, or binary bytes (bytea).
struct ShardParam {
  static ShardParam Text(std::string value) { return {false, false, std::move(value)}; }
  static ShardParam Bytes(std::string value) { return {false, true, std::move(value)}; }
  static ShardParam Null() { return {true, false, {}}; }
  bool null = false;
  bool binary = false;
  std::string value;
};

// What one shard answered: rows of text values (nullopt for NULL), the bytes its statement sent
// and received (parameters and values), and the time from send to the last row.
struct ShardAnswer {
  std::vector<std::vector<std::optional<std::string>>> rows;
  int64_t bytes_sent = 0;
  int64_t bytes_received = 0;
  double ms = 0;
};

// Runs `sql` on every location at once, shard i with params[i], and waits for every answer.
// One result per shard, in order: its rows, or IOError "<location as libpq names it, no
// password>: could not connect: ..." for a shard that does not answer, or the statement's error
// (PgStatus: "<location>: <server's message>"). REQUIRES params.size() == locations.size().
// Cost: one connection per shard (made in parallel, a thread each; connect_timeout 10 s unless
// the location names one), the statements in parallel.
std::vector<Result<ShardAnswer>> QueryShards(const std::vector<std::string>& locations,
                                             std::string_view sql,
                                             const std::vector<std::vector<ShardParam>>& params);

// Every motion of every shard of `shards` (for `eval`): List's rows (ids per shard) and, in
// `motions`, each one loaded, ordered by source, then name, then content hash (the order of ids
// in one archive imported from a sorted folder), a motion on two shards once (a stopped
// rebalance's copy), so a computation over them equals one over one archive holding them. Each
// shard is opened read-only; the first shard's error stops it (IOError naming a shard that is
// down). Cost: every motion of every shard read once, all held in memory.
Result<std::vector<MotionInfo>> ListShardedMotions(const std::filesystem::path& shards,
                                                   std::vector<Motion>* motions);

}  // namespace mocapdb::storage

#endif  // MOCAPDB_STORAGE_SHARD_SET_H_
