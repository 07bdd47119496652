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
    # While the main thread is in the engine, another Python thread keeps counting; had the call
    # kept the GIL, the count could not move during it (it would change by one at most). On a
    # loaded machine the counting thread may get no core during one call of a few ms, so each
    # shape has up to 20 calls to show it: a held GIL would keep every one of them under 10.
    a = np.random.default_rng(2).random((3000, 3), dtype=np.float32)  # 9e6 cells, a worker call
    b = a[:1800].copy()  # with b[:1500]: 2.7e6 cells, on the calling thread
    count = [0]
    stop = threading.Event()

    def counter():
        while not stop.is_set():
            count[0] += 1
            time.sleep(0)

    thread = threading.Thread(target=counter)
    thread.start()
    try:
        for x, y in ((a, a), (b, b[:1500].copy())):
            moved = []
            while len(moved) < 20 and max(moved, default=0) < 10:
                before = count[0]
                mocapdb.dtw(x, y)
                moved.append(count[0] - before)
            assert max(moved) >= 10, (len(x), len(y), moved)
    finally:
        stop.set()
        thread.join()
