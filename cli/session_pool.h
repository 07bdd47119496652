// File: cli/session_pool.h
//
// The search sessions behind `mocapdb serve` (issue 22). A SearchSession and its Archive serve
// one thread at a time (search/search_session.h, storage/archive.h), so the server keeps a pool
// of read-only sessions, each with its own archive connection (SQLite or PostgreSQL alike), in
// two lanes: query sessions for queries and comparisons (seconds of CPU), and browse sessions
// for listings, motions and poses (milliseconds), so that a slow query never keeps another
// user's page waiting for a connection. A server started with --write has one more, writable
// session; writes take it one at a time (serialised), and after a write every read session is
// reopened by the next request that takes it (it reads the summaries and index afresh), so
// queries see the new motion.
//
// Thread safety: Acquire and AcquireWriter are thread-safe; a Lease's session is used by the
// thread holding the lease only.
#ifndef MOCAPDB_CLI_SESSION_POOL_H_
#define MOCAPDB_CLI_SESSION_POOL_H_

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "model/status.h"
#include "search/search_session.h"

namespace mocapdb::cli {

struct SessionPoolOptions {
  int query_sessions = 2;   // concurrent queries and comparisons, >= 1
  int browse_sessions = 2;  // concurrent listings, motions, poses, >= 1
  bool writable = false;    // --write: one writable session for imports
  // Decoded sequences each session may cache (SessionOptions::cache_bytes); the whole pool
  // holds at most (query_sessions + browse_sessions + writable) times this.
  size_t cache_bytes_per_session = size_t{256} << 20;
};

class SessionPool {
 public:
  using Clock = std::chrono::steady_clock;
  enum class Lane { kBrowse, kQuery, kWrite };

  // Opens every session (the writable one first, so that a missing configuration is set before
  // the read-only ones read it). The errors of Archive::Open and SearchSession::Open.
  // Cost: one SearchSession::Open per session.
  static Result<std::unique_ptr<SessionPool>> Open(const std::string& path,
                                                   const SessionPoolOptions& options);
  ~SessionPool();
  SessionPool(const SessionPool&) = delete;
  SessionPool& operator=(const SessionPool&) = delete;

  // A session held by one thread; returned to the pool by the destructor.
  class Lease {
   public:
    Lease(Lease&& other) noexcept;
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    ~Lease();
    search::SearchSession& session();
    // The write lane: the archive changed, so every read session is reopened before its next
    // use, and this one now (its errors).
    Status Written();

   private:
    friend class SessionPool;
    Lease(SessionPool* pool, Lane lane, int slot) : pool_(pool), lane_(lane), slot_(slot) {}
    SessionPool* pool_;
    Lane lane_;
    int slot_;
  };

  // Waits for a free session of `lane` until `deadline`: Busy "server: all 2 query sessions
  // stayed busy until the request's time limit" when none frees in time; NotSupported for the
  // write lane of a read-only pool. A session older than the last write is reopened first (its
  // Open errors).
  Result<Lease> Acquire(Lane lane, Clock::time_point deadline);

  bool writable() const { return options_.writable; }
  const std::string& path() const { return path_; }
  int sessions(Lane lane) const;

 private:
  struct Slot {
    std::unique_ptr<search::SearchSession> session;
    int64_t generation = 0;  // the pool's generation it was opened at
    bool busy = false;
  };
  SessionPool(std::string path, SessionPoolOptions options)
      : path_(std::move(path)), options_(options) {}
  Result<std::unique_ptr<search::SearchSession>> OpenSession(bool writable) const;
  std::vector<Slot>& SlotsOf(Lane lane);
  void Release(Lane lane, int slot);

  std::string path_;
  SessionPoolOptions options_;
  std::mutex mu_;
  std::condition_variable freed_;
  std::vector<Slot> browse_, query_, write_;
  int64_t generation_ = 0;  // writes so far
};

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_SESSION_POOL_H_
