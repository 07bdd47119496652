// WAL checkpoints on a thread of their own: see internal/wal_checkpointer.h.
#include "storage/internal/wal_checkpointer.h"

#include <sqlite3.h>

namespace mocapdb::storage::internal {

Result<std::unique_ptr<WalCheckpointer>> WalCheckpointer::Start(const std::string& path) {
  sqlite3* db = nullptr;
  const int rc =
      sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string why = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    sqlite3_close(db);
    return Status::IOError(path, "checkpoint connection: " + why);
  }
  // Waits briefly for the checkpoint lock rather than giving the checkpoint up at once.
  sqlite3_busy_timeout(db, 100);
  // A connection opens the WAL at its first read; until then it has nothing to checkpoint.
  if (sqlite3_exec(db, "SELECT count(*) FROM sqlite_schema", nullptr, nullptr, nullptr) !=
      SQLITE_OK) {
    const std::string why = sqlite3_errmsg(db);
    sqlite3_close(db);
    return Status::IOError(path, "checkpoint connection: " + why);
  }
  return std::unique_ptr<WalCheckpointer>(new WalCheckpointer(db));
}

WalCheckpointer::WalCheckpointer(sqlite3* db) : db_(db), thread_([this] { Run(); }) {}

WalCheckpointer::~WalCheckpointer() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  thread_.join();
  sqlite3_close(db_);
}

void WalCheckpointer::Request() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++requested_;
  }
  changed_.notify_all();
}

void WalCheckpointer::WaitForCheckpoint() {
  std::unique_lock<std::mutex> lock(mutex_);
  const uint64_t mine = ++requested_;
  changed_.notify_all();
  changed_.wait(lock, [&] { return done_ >= mine || stop_; });
}

void WalCheckpointer::Run() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    changed_.wait(lock, [&] { return stop_ || requested_ > done_; });
    if (stop_) return;
    const uint64_t covered = requested_;  // every frame committed before now is copied
    lock.unlock();
    sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    lock.lock();
    done_ = covered;
    changed_.notify_all();
  }
}

}  // namespace mocapdb::storage::internal
