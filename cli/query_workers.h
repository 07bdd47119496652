// File: cli/query_workers.h
//
// The threads that run `mocapdb serve`'s queries and comparisons (issue 22): a fixed number of
// threads of their own, each at a lower CPU priority (its nice value raised by
// `nice_increment`; Linux keeps a nice value per thread), so that while queries keep every core
// busy the kernel still runs a listing or a page's poses on the HTTP threads at once: a slow
// query never holds up another user's page (measured by bench/cli/serve_load_bench.cc). A
// query's own rerank then runs on its worker (WebApiOptions::query_threads, default 1), not on
// oneTBB's shared threads, which would not carry the lower priority.
//
// Thread safety: Run is thread-safe; the destructor finishes the queued work and joins.
#ifndef MOCAPDB_CLI_QUERY_WORKERS_H_
#define MOCAPDB_CLI_QUERY_WORKERS_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include "cli/web_api.h"

namespace mocapdb::cli {

class QueryWorkers {
 public:
  // REQUIRES threads >= 1. nice_increment 0: the callers' priority.
  QueryWorkers(int threads, int nice_increment);
  ~QueryWorkers();
  QueryWorkers(const QueryWorkers&) = delete;
  QueryWorkers& operator=(const QueryWorkers&) = delete;

  // Runs `work` on a worker (in arrival order) and returns its answer.
  ApiResponse Run(std::function<ApiResponse()> work);

 private:
  void Loop(int nice_increment);

  std::mutex mu_;
  std::condition_variable ready_;
  std::deque<std::packaged_task<ApiResponse()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_QUERY_WORKERS_H_
