// The pool of search sessions behind `mocapdb serve`: see session_pool.h.
#include "cli/session_pool.h"

#include <utility>

#include "cli/motion_json.h"
#include "storage/archive.h"

namespace mocapdb::cli {

Result<std::unique_ptr<search::SearchSession>> SessionPool::OpenSession(bool writable) const {
  MOCAPDB_ASSIGN_OR_RETURN(mocapdb::Archive archive, OpenArchiveForCommand(path_, writable));
  search::SessionOptions session_options;
  session_options.writable = writable;
  session_options.cache_bytes = options_.cache_bytes_per_session;
  MOCAPDB_ASSIGN_OR_RETURN(search::SearchSession session,
                           search::SearchSession::Open(std::move(archive), session_options));
  return std::make_unique<search::SearchSession>(std::move(session));
}

Result<std::unique_ptr<SessionPool>> SessionPool::Open(const std::string& path,
                                                       const SessionPoolOptions& options) {
  if (options.query_sessions < 1 || options.browse_sessions < 1) {
    return Status::InvalidArgument("server", "query and browse sessions must be >= 1");
  }
  std::unique_ptr<SessionPool> pool(new SessionPool(path, options));
  if (options.writable) {
    MOCAPDB_ASSIGN_OR_RETURN(auto session, pool->OpenSession(true));
    pool->write_.push_back(Slot{std::move(session), 0, false});
  }
  for (int i = 0; i < options.query_sessions + options.browse_sessions; ++i) {
    MOCAPDB_ASSIGN_OR_RETURN(auto session, pool->OpenSession(false));
    (i < options.query_sessions ? pool->query_ : pool->browse_)
        .push_back(Slot{std::move(session), 0, false});
  }
  return pool;
}

SessionPool::~SessionPool() = default;

std::vector<SessionPool::Slot>& SessionPool::SlotsOf(Lane lane) {
  return lane == Lane::kBrowse ? browse_ : lane == Lane::kQuery ? query_ : write_;
}

int SessionPool::sessions(Lane lane) const {
  return static_cast<int>((lane == Lane::kBrowse  ? browse_
                           : lane == Lane::kQuery ? query_
                                                  : write_)
                              .size());
}

Result<SessionPool::Lease> SessionPool::Acquire(Lane lane, Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mu_);
  std::vector<Slot>& slots = SlotsOf(lane);
  if (slots.empty()) {
    return Status::NotSupported(ArchiveDisplayName(path_),
                                "the archive is served read-only; start `mocapdb serve` with "
                                "--write to change it");
  }
  int found = -1;
  const auto free_slot = [&] {
    for (size_t i = 0; i < slots.size(); ++i) {
      if (!slots[i].busy) {
        found = static_cast<int>(i);
        return true;
      }
    }
    return false;
  };
  if (!freed_.wait_until(lock, deadline, free_slot)) {
    const char* name = lane == Lane::kBrowse ? " browse" : lane == Lane::kQuery ? " query" : "";
    return Status::Busy("server", "all " + std::to_string(slots.size()) + name +
                                      " sessions stayed busy until the request's time limit");
  }
  Slot& slot = slots[found];
  slot.busy = true;
  Lease lease(this, lane, found);
  if (slot.generation < generation_) {
    const int64_t generation = generation_;
    lock.unlock();  // the reopen reads the archive: other requests go on meanwhile
    Result<std::unique_ptr<search::SearchSession>> fresh = OpenSession(lane == Lane::kWrite);
    if (!fresh.ok()) return fresh.status();  // the lease gives the old session back
    lock.lock();
    slot.session = std::move(fresh).value();
    slot.generation = generation;
  }
  return lease;
}

void SessionPool::Release(Lane lane, int slot) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    SlotsOf(lane)[slot].busy = false;
  }
  freed_.notify_all();
}

SessionPool::Lease::Lease(Lease&& other) noexcept
    : pool_(std::exchange(other.pool_, nullptr)), lane_(other.lane_), slot_(other.slot_) {}

SessionPool::Lease::~Lease() {
  if (pool_ != nullptr) pool_->Release(lane_, slot_);
}

search::SearchSession& SessionPool::Lease::session() {
  // The slot is busy (ours), so no other thread touches its session pointer.
  std::lock_guard<std::mutex> lock(pool_->mu_);
  return *pool_->SlotsOf(lane_)[slot_].session;
}

Status SessionPool::Lease::Written() {
  int64_t generation = 0;
  {
    std::lock_guard<std::mutex> lock(pool_->mu_);
    generation = ++pool_->generation_;
  }
  MOCAPDB_ASSIGN_OR_RETURN(auto fresh, pool_->OpenSession(lane_ == Lane::kWrite));
  std::lock_guard<std::mutex> lock(pool_->mu_);
  Slot& slot = pool_->SlotsOf(lane_)[slot_];
  slot.session = std::move(fresh);
  slot.generation = generation;
  return Status::Ok();
}

}  // namespace mocapdb::cli
