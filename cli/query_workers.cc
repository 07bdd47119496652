// Lower-priority threads for queries: see query_workers.h.
#include "cli/query_workers.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <utility>

namespace mocapdb::cli {

QueryWorkers::QueryWorkers(int threads, int nice_increment) {
  for (int i = 0; i < threads; ++i) {
    threads_.emplace_back([this, nice_increment] { Loop(nice_increment); });
  }
}

QueryWorkers::~QueryWorkers() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  ready_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void QueryWorkers::Loop(int nice_increment) {
  if (nice_increment > 0) {
    // This thread only (Linux: PRIO_PROCESS with a thread id). Raising a nice value needs no
    // privilege; failing to, the work runs at the callers' priority.
    const id_t self = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int now = getpriority(PRIO_PROCESS, self);
    if (errno == 0) setpriority(PRIO_PROCESS, self, std::min(19, now + nice_increment));
  }
  for (;;) {
    std::packaged_task<ApiResponse()> task;
    {
      std::unique_lock<std::mutex> lock(mu_);
      ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;
      task = std::move(queue_.front());
      queue_.pop_front();
    }
    task();
  }
}

ApiResponse QueryWorkers::Run(std::function<ApiResponse()> work) {
  std::packaged_task<ApiResponse()> task(std::move(work));
  std::future<ApiResponse> answer = task.get_future();
  {
    std::lock_guard<std::mutex> lock(mu_);
    queue_.push_back(std::move(task));
  }
  ready_.notify_one();
  return answer.get();
}

}  // namespace mocapdb::cli
