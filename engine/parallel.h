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
// results then do not depend on `threads`. `body` must not throw. Cost: one arena per call (a
// few microseconds) plus one indirect call per index.
void ParallelFor(size_t n, int threads, const std::function<void(size_t)>& body);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PARALLEL_H_
