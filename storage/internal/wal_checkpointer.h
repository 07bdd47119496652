// File: storage/internal/wal_checkpointer.h
//
// Private to storage/: runs the WAL checkpoints of one SQLite archive on a thread of its own,
// over a connection of its own, so that the writer does not wait for them. A checkpoint copies
// the committed WAL frames into the database file and syncs both (two fdatasync calls, the
// slowest part of a bulk import's commits); SQLite runs it on the committing thread by default.
// SqliteBackend::PutGroups turns the writer's automatic checkpoints off for its transaction and
// asks this one instead (PASSIVE: it never blocks the writer, which may append meanwhile). The
// WAL can only start again from its beginning once every frame is copied, so a writer that sees
// the WAL grown beyond its bound asks for a checkpoint and waits for it (WaitForCheckpoint):
// the WAL stays bounded, and most checkpoints still overlap the writer's work.
//
// A failed checkpoint is no loss (the frames stay in the WAL, the next checkpoint or the last
// close copies them), so errors are not reported. Thread-safe: Request and WaitForCheckpoint
// may be called from any thread; the destructor waits for a running checkpoint and closes.
#ifndef MOCAPDB_STORAGE_INTERNAL_WAL_CHECKPOINTER_H_
#define MOCAPDB_STORAGE_INTERNAL_WAL_CHECKPOINTER_H_

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "model/status.h"

struct sqlite3;

namespace mocapdb::storage::internal {

class WalCheckpointer {
 public:
  // Opens a second connection to the archive file at `path` (read-write, no create) and starts
  // the thread. IOError naming the path when the connection cannot be opened.
  static Result<std::unique_ptr<WalCheckpointer>> Start(const std::string& path);
  ~WalCheckpointer();
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

  // Asks for a checkpoint of every frame committed so far; returns at once.
  void Request();
  // Request, then wait until that checkpoint has run.
  void WaitForCheckpoint();

 private:
  explicit WalCheckpointer(sqlite3* db);
  void Run();

  sqlite3* db_;
  std::mutex mutex_;
  std::condition_variable changed_;
  uint64_t requested_ = 0;  // checkpoints asked for, counted
  uint64_t done_ = 0;       // the request count the last finished checkpoint covered
  bool stop_ = false;
  std::thread thread_;  // last: started once the rest is set
};

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_WAL_CHECKPOINTER_H_
