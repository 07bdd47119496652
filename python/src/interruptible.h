// File: python/src/interruptible.h
//
// Long calls without the GIL, interruptible by Ctrl-C. RunInterruptible(work) runs `work` on a
// worker thread while the calling thread, without the GIL, waits for it in slices of 20 ms and
// between slices takes the GIL to run PyErr_CheckSignals. When a signal handler raises
// (KeyboardInterrupt on Ctrl-C) the call returns at once with that exception; the worker is left
// to finish on its own and its result is dropped. Nothing of the engine can be stopped midway,
// so `work` must own (or share) everything it touches: capture shared_ptrs and values, never
// references to the caller's stack or to Python objects. A writer that is interrupted still
// finishes (each write is one transaction: it commits whole or not at all).
//
// RunWithoutGil(work) is the cheap form for short calls: `work` on the calling thread with the
// GIL released (no thread start, about 1 us; RunInterruptible costs a thread start, ~20 us).
//
// At interpreter exit the module waits for workers still running (WaitForWorkers, registered
// with atexit), so that no worker runs engine code while the process tears down its statics.
//
// Both return work()'s value or rethrow its exception (StatusError, std::bad_alloc) on the
// calling thread with the GIL held. REQUIRES the GIL on entry.
#ifndef MOCAPDB_PYTHON_SRC_INTERRUPTIBLE_H_
#define MOCAPDB_PYTHON_SRC_INTERRUPTIBLE_H_

#include <pybind11/pybind11.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

namespace mocapdb::python {

// Workers started by RunInterruptible and not yet finished.
struct WorkerCount {
  std::mutex mutex;
  std::condition_variable idle;
  int running = 0;
};
inline WorkerCount& Workers() {
  static auto* count = new WorkerCount;  // never destroyed: workers may outlive main's statics
  return *count;
}

// Waits (without the GIL) until no worker runs. REQUIRES the GIL.
inline void WaitForWorkers() {
  pybind11::gil_scoped_release release;
  WorkerCount& w = Workers();
  std::unique_lock<std::mutex> lock(w.mutex);
  w.idle.wait(lock, [&] { return w.running == 0; });
}

template <typename F>
auto RunWithoutGil(F&& work) -> decltype(work()) {
  pybind11::gil_scoped_release release;
  return work();
}

template <typename F>
auto RunInterruptible(F work) -> decltype(work()) {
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
  auto job = std::make_unique<F>(std::move(work));
  {
    std::lock_guard<std::mutex> lock(Workers().mutex);
    ++Workers().running;
  }
  std::thread([shared, job = std::move(job)]() mutable {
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
    std::lock_guard<std::mutex> count_lock(Workers().mutex);
    if (--Workers().running == 0) Workers().idle.notify_all();
  }).detach();
  {
    pybind11::gil_scoped_release release;
    std::unique_lock<std::mutex> lock(shared->mutex);
    while (!shared->done_cv.wait_for(lock, std::chrono::milliseconds(20),
                                     [&] { return shared->done; })) {
      lock.unlock();
      {
        pybind11::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) throw pybind11::error_already_set();
      }
      lock.lock();
    }
  }
  if (shared->error) std::rethrow_exception(shared->error);
  return std::move(*shared->value);
}

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_INTERRUPTIBLE_H_
