// File: engine/parallel.h
//
// ParallelFor: the one loop over an index range on a oneTBB task arena, shared by batch scoring
// (batch.h), the experiments (evaluation.h) and the search session (search/search_session.h), so
// that "how many threads" means the same everywhere: 0 = all cores, 1 = the calling thread
// only, n = at most n threads.
#ifndef MOCAPDB_ENGINE_PARALLEL_H_
#define MOCAPDB_ENGINE_PARALLEL_H_

#include <cstddef>
#include <functional>

namespace mocapdb::engine {

// Calls body(i) once for every i in [0, n), on at most `threads` threads (<= 0: all cores;
// 1: in order on the calling thread). n of 0 calls nothing; n of 1 runs on the calling thread.
// Returns when every call has returned. Calls run concurrently and in no fixed order, so `body`
// must be safe to call from several threads at once (e.g. each i writes only its own slot);
// results then do not depend on `threads`. `body` must not throw. A call from inside a body
// runs on the enclosing call's threads. Each calling thread keeps one arena per thread count,
// made on first use (a few microseconds) and kept until the thread ends; a call costs one
// indirect call per index beyond that.
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& body);

// Runs `work` (which may use oneTBB's algorithms, e.g. parallel_pipeline) on the calling
// thread's arena of at most `threads` threads (<= 0: all cores; 1: the calling thread), as
// ParallelFor does; an exception of `work` reaches the caller.
void RunInArena(int threads, const std::function<void()>& work);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PARALLEL_H_
