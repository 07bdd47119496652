"""Resources: 10,000 queries in a loop do not grow the process (RSS and tracemalloc), a long
call is interrupted by Ctrl-C (KeyboardInterrupt within the 20 ms polling slices, not when the
engine finishes), and long calls release the GIL."""

import _thread
import threading
import time
import tracemalloc

import numpy as np
import pytest

import mocapdb


def _rss_kib():
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    import resource
    return pages * resource.getpagesize() // 1024


def test_ten_thousand_queries_do_not_grow_the_process(archive_path):
    db = mocapdb.open(archive_path, read_only=True)
    where = "content = 'walk' AND style IN ('active', 'angry', 'childish')"

    def run(n):
        for i in range(n):
            hits = db.query(142 + i % 3, where=where, k=2, path=(i % 2 == 0))
            assert len(hits) == 2

    run(1000)  # caches, index, thread pools and allocator arenas reach their working size
    tracemalloc.start()
    rss_before = _rss_kib()
    python_before = tracemalloc.get_traced_memory()[0]
    run(10_000)
    python_growth = tracemalloc.get_traced_memory()[0] - python_before
    rss_growth = _rss_kib() - rss_before
    tracemalloc.stop()
    # A leak of one result (about 1 KB) per query would show as 10 MB.
    assert python_growth < 64 * 1024, f"Python heap grew by {python_growth} bytes"
    assert rss_growth < 4 * 1024, f"RSS grew by {rss_growth} KiB"


def test_ctrl_c_interrupts_a_long_call():
    # 2.25e8 cells: 2-5 s of DTW (about 10-20 ns per cell); Ctrl-C after 0.1 s must end the call
    # within the 20 ms polling slices, not when the engine is done. The worker then finishes in
    # the background (the module waits for it at exit).
    a = np.random.default_rng(1).random((15_000, 3), dtype=np.float32)
    start = time.perf_counter()
    threading.Timer(0.1, _thread.interrupt_main).start()
    with pytest.raises(KeyboardInterrupt):
        mocapdb.dtw(a, a)
    elapsed = time.perf_counter() - start
    assert elapsed < 0.6, f"KeyboardInterrupt came after {elapsed:.2f} s"


def test_a_long_call_releases_the_gil():
    a = np.random.default_rng(2).random((6000, 3), dtype=np.float32)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    time.sleep(0.01)
    before = len(ticks)
    start = time.perf_counter()
    mocapdb.dtw(a, a)
    spent = time.perf_counter() - start
    during = len(ticks) - before
    stop.set()
    counter.join()
    # The other thread ran during the call: at least a third of a tick per millisecond.
    assert during > spent * 1000 / 3, (during, spent)
