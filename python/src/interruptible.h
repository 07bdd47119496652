// File: python/src/interruptible.h
//
// Long calls without the GIL, interruptible by Ctrl-C. RunInterruptible(work) runs `work` on a
// worker thread while the calling thread, without the GIL, waits for it in slices of 20 ms and
// between slices takes the GIL to run PyErr_CheckSignals. `work` must own (or share) everything
// it touches: capture shared_ptrs and values, never references to the caller's stack or to
// Python objects.
//
// What a signal does depends on whether the engine can be told to stop:
// - RunInterruptible(work, stop) with a StopFlag that `work` hands to the engine (the query's
//   QueryOptions::cancelled, checked between rerank batches): a pending signal sets the flag,
//   the caller keeps waiting for the worker, which ends promptly with Cancelled, and then the
//   signal's exception (KeyboardInterrupt) is raised. The engine's own result or error is
//   dropped; nothing was written. A second signal while it winds down returns at once, as below.
// - Without a flag (or on that second signal), the call returns at once with the signal's
//   exception; the worker is left to finish on its own and its result is dropped. A writer
//   that is interrupted so still finishes (each write is one transaction: it commits whole or
//   not at all).
//
// RunWithoutGil(work) is the cheap form for short calls: `work` on the calling thread with the
// GIL released (about 1 us; RunInterruptible hands the work to a worker thread and back).
//
// At interpreter exit the module waits for workers still running (WaitForWorkers, registered
// with atexit), so that no worker runs engine code while the process tears down its statics.
//
// Both return work()'s value or rethrow its exception (StatusError, std::bad_alloc) on the
// calling thread with the GIL held. REQUIRES the GIL on entry.
#ifndef MOCAPDB_PYTHON_SRC_INTERRUPTIBLE_H_
#define MOCAPDB_PYTHON_SRC_INTERRUPTIBLE_H_

#include <pthread.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

namespace mocapdb::python {

// Set by RunInterruptible when a signal is pending; read by the worker's engine (any thread).
using StopFlag = std::shared_ptr<std::atomic<bool>>;

inline StopFlag MakeStopFlag() { return std::make_shared<std::atomic<bool>>(false); }

// The worker threads of RunInterruptible: started when no idle one is waiting, then kept for
// the next calls. A thread per call would cost a thread start each time and, worse, oneTBB
// (Debian 12's 2021.8) keeps about 8 KB for every exited thread that ran a parallel algorithm,
// so 10,000 queries grew the process by 40 MB; reused threads keep it flat
// (python/tests/test_resources.py).
struct WorkerPool {
  std::mutex mutex;
  std::condition_variable wake;  // a job was queued
  std::condition_variable idle;  // no job queued or running
  std::deque<std::function<void()>> queue;
  int waiting = 0;  // threads waiting for a job
  int running = 0;  // jobs queued or running
};

// A child of fork() has none of the parent's threads: it starts with an empty pool (the old
// one is left as it was, its mutex possibly held by a thread that does not exist there).
inline WorkerPool*& WorkerPoolPointer() {
  static WorkerPool* pool = [] {
    pthread_atfork(nullptr, nullptr, [] { WorkerPoolPointer() = new WorkerPool; });
    return new WorkerPool;  // never destroyed: workers may outlive main's statics
  }();
  return pool;
}
inline WorkerPool& Workers() { return *WorkerPoolPointer(); }

// Queues `job` (which must not throw) for a worker, starting one if none is idle.
inline void RunOnWorker(std::function<void()> job) {
  WorkerPool& w = Workers();
  std::lock_guard<std::mutex> lock(w.mutex);
  ++w.running;
  w.queue.push_back(std::move(job));
  if (w.waiting >= static_cast<int>(w.queue.size())) {
    w.wake.notify_one();
    return;
  }
  std::thread([&w] {
    std::unique_lock<std::mutex> lock(w.mutex);
    for (;;) {
      ++w.waiting;
      w.wake.wait(lock, [&] { return !w.queue.empty(); });
      --w.waiting;
      std::function<void()> next = std::move(w.queue.front());
      w.queue.pop_front();
      lock.unlock();
      next();
      next = nullptr;  // its captures go before the job counts as done
      lock.lock();
      if (--w.running == 0) w.idle.notify_all();
    }
  }).detach();
}

// Waits (without the GIL) until no worker runs. REQUIRES the GIL.
inline void WaitForWorkers() {
  pybind11::gil_scoped_release release;
  WorkerPool& w = Workers();
  std::unique_lock<std::mutex> lock(w.mutex);
  w.idle.wait(lock, [&] { return w.running == 0; });
}

template <typename F>
auto RunWithoutGil(F&& work) -> decltype(work()) {
  pybind11::gil_scoped_release release;
  return work();
}

template <typename F>
auto RunInterruptible(F work, StopFlag stop = nullptr) -> decltype(work()) {
  using R = decltype(work());
  struct Shared {
    std::mutex mutex;
    std::condition_variable done_cv;
    bool done = false;
    std::optional<R> value;
    std::exception_ptr error;
  };
  auto shared = std::make_shared<Shared>();
  // The work lives behind one pointer, destroyed on the worker before the caller hears of the
  // result: what it holds (an archive handle, say) is released by then, so that a close() right
  // after the call really closes (a moved lambda would still hold copies of its const captures).
  auto job = std::make_shared<F>(std::move(work));
  RunOnWorker([shared, job = std::move(job)]() mutable {
    std::optional<R> value;
    std::exception_ptr error;
    try {
      value.emplace((*job)());
    } catch (...) {
      error = std::current_exception();
    }
    job.reset();
    std::lock_guard<std::mutex> lock(shared->mutex);
    shared->value = std::move(value);
    shared->error = error;
    shared->done = true;
    shared->done_cv.notify_all();
  });
  // The signal's exception, once taken while the engine winds down (a stop flag was set).
  std::optional<pybind11::error_already_set> interrupted;
  {
    pybind11::gil_scoped_release release;
    std::unique_lock<std::mutex> lock(shared->mutex);
    while (!shared->done_cv.wait_for(lock, std::chrono::milliseconds(20),
                                     [&] { return shared->done; })) {
      lock.unlock();
      {
        pybind11::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) {
          // The first signal with a stop flag: ask the engine to stop and wait for it; without
          // a flag, or on a second signal, leave the worker.
          if (!stop || interrupted) throw pybind11::error_already_set();
          interrupted.emplace();  // takes the pending exception (KeyboardInterrupt)
          stop->store(true);
        }
      }
      lock.lock();
    }
  }
  if (interrupted) throw std::move(*interrupted);
  if (shared->error) std::rethrow_exception(shared->error);
  return std::move(*shared->value);
}

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_INTERRUPTIBLE_H_
