// ParallelFor and RunInArena on oneTBB task arenas: see parallel.h.
#include "engine/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <map>
#include <memory>

namespace mocapdb::engine {
namespace {

// How many ParallelFor bodies this thread is running (a body may call ParallelFor again).
thread_local int body_depth = 0;

// The calling thread's arena of `threads` threads, made on its first use and kept until the
// thread ends: oneTBB 2021.8 (Debian 12) keeps about 7 KB of every arena it destroys, so an
// arena per call grew a long-running process (a server, a notebook) by 40 MB in 10,000 queries.
tbb::task_arena& ArenaFor(int threads) {
  thread_local std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  const int key = threads <= 0 ? 0 : threads;
  std::unique_ptr<tbb::task_arena>& arena = arenas[key];
  if (!arena) {
    // The default concurrency is every core (task_arena::automatic).
    arena = key == 0 ? std::make_unique<tbb::task_arena>() : std::make_unique<tbb::task_arena>(key);
  }
  return *arena;
}

}  // namespace

void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& body) {
  if (threads == 1 || n < 2) {
    for (size_t i = 0; i < n; ++i) body(i);
    return;
  }
  const auto loop = [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        ++body_depth;
                        for (size_t i = r.begin(); i != r.end(); ++i) body(i);
                        --body_depth;
                      });
  };
  // Nested in another ParallelFor: the enclosing arena's threads, no arena of its own (which
  // the worker thread would keep).
  if (body_depth > 0) {
    loop();
    return;
  }
  ArenaFor(threads).execute(loop);
}

void RunInArena(int threads, const std::function<void()>& work) { ArenaFor(threads).execute(work); }

}  // namespace mocapdb::engine
