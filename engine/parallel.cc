// ParallelFor on a oneTBB task arena: see parallel.h.
#include "engine/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace mocapdb::engine {

void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& body) {
  if (threads == 1 || n < 2) {
    for (size_t i = 0; i < n; ++i) body(i);
    return;
  }
  tbb::task_arena arena(threads <= 0 ? tbb::task_arena::automatic : threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1),
                      [&](const tbb::blocked_range<size_t>& r) {
                        for (size_t i = r.begin(); i != r.end(); ++i) body(i);
                      });
  });
}

}  // namespace mocapdb::engine
