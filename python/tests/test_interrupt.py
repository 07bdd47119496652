"""Ctrl-C and timeouts stop the engine itself (issue 20): a long exact query interrupted by a
real SIGINT raises KeyboardInterrupt soon after the signal, the engine does no more work once
the call has returned, the archive is untouched and the next query runs normally; a query with
`timeout=` raises mocapdb.Cancelled. Every bound is relative to a full run of the same query
measured in the same test (the machine's speed and load vary), never an absolute time."""

import hashlib
import os
import signal
import threading
import time

import pytest

import mocapdb

# Partial exact DTW in sliding windows (every frame a window start): every motion of the archive
# is aligned (no coarse filter), in rerank batches of 32 motions between which the engine asks
# whether to stop (search/rerank.cc). 1.5-5 s on a loaded 2-core machine.
QUERY = dict(measure="dtw", partial=True, slide=2, exact=True, k=5)


@pytest.fixture(scope="module")
def big_archive(tmp_path_factory, bandai):
    """Every Bandai clip twice (348 motions): the files and copies of them with one newline
    more at the end (other bytes, so not skipped as duplicates; the same motion)."""
    root = tmp_path_factory.mktemp("big")
    copies = root / "copies"
    copies.mkdir()
    files = sorted(bandai.glob("*.bvh"))
    for f in files:
        (copies / ("copy_" + f.name)).write_bytes(f.read_bytes() + b"\n")
    path = root / "big.mocapdb"
    db = mocapdb.open(path, create=True)
    report = db.import_files([*files, copies])
    assert report["inserted"] == 2 * len(files), report["failed"]
    db.close()
    return path


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _ranking(hits):
    return [(h["motion_id"], h["score"], h["segment"]) for h in hits]


@pytest.fixture(scope="module")
def warm(big_archive):
    """The archive open with its sequences loaded, and one full run of QUERY measured:
    (db, ranking, wall seconds, engine CPU seconds per wall second)."""
    db = mocapdb.open(big_archive)
    db.query(1, **QUERY)  # opens the session and decodes the stored sequences
    wall, cpu = time.perf_counter(), time.process_time()
    hits = db.query(1, **QUERY)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    assert hits.exact and len(hits) == 5
    yield db, _ranking(hits), wall, cpu / wall
    db.close()


def test_ctrl_c_stops_a_long_query(big_archive, warm):
    db, full, full_wall, cpu_rate = warm
    before = _digest(big_archive)

    # A real SIGINT to the process, as Ctrl-C sends, a sixth into the query.
    sent = []

    def ctrl_c():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    timer = threading.Timer(full_wall / 6, ctrl_c)
    start = time.perf_counter()
    timer.start()
    try:
        db.query(1, **QUERY)
    except KeyboardInterrupt:
        returned = time.perf_counter()
    else:
        timer.cancel()
        timer.join()
        if sent:  # the signal came too late for the call: take it here, then fail
            try:
                time.sleep(1)
            except KeyboardInterrupt:
                pass
        pytest.fail("the query ended without KeyboardInterrupt")
    timer.join()
    latency = returned - sent[0]
    # The engine answers between two batches of 32 motions (about a seventh of the
    # query each); half the query is a wide margin, yet far less than the rest of it.
    assert latency < full_wall / 2, f"KeyboardInterrupt {latency:.3f} s after the signal, " \
        f"the full query takes {full_wall:.3f} s"
    assert returned - start < 0.75 * full_wall

    # The engine stopped: over the next third of a query the process burns (almost) no CPU,
    # where an engine left running would burn its rate.
    quiet = full_wall / 3
    cpu = time.process_time()
    time.sleep(quiet)
    spent = time.process_time() - cpu
    assert spent < 0.2 * cpu_rate * quiet, \
        f"{spent:.3f} CPU s in {quiet:.3f} s after the interrupt (the engine runs at " \
        f"{cpu_rate:.2f} CPU s per s): it kept working"

    assert _digest(big_archive) == before
    assert _ranking(db.query(1, **QUERY)) == full


def test_a_timeout_raises_cancelled(warm):
    db, full, full_wall, _ = warm
    timeout = round(full_wall / 8, 3)
    start = time.perf_counter()
    with pytest.raises(mocapdb.Cancelled) as caught:
        db.query(1, timeout=timeout, **QUERY)
    elapsed = time.perf_counter() - start
    assert str(caught.value) == f"query(): timeout of {timeout:g} s: query: cancelled"
    assert caught.value.code == "Cancelled"
    assert isinstance(caught.value, mocapdb.Error)
    assert elapsed < timeout + full_wall / 2, (elapsed, full_wall)
    # A timeout longer than the query changes nothing.
    assert _ranking(db.query(1, timeout=600, **QUERY)) == full
    with pytest.raises(mocapdb.InvalidInput, match=r"query\(\): timeout 0\.000000: expected a "
                       "positive number of seconds"):
        db.query(1, timeout=0, **QUERY)


def test_ctrl_c_interrupts_sqlite_sql(big_archive):
    # A recursive count, timed first on a thousandth of its size: the whole would take a
    # thousand times as long. A SIGINT once the small run's time has passed interrupts the
    # statement (sqlite3_progress_handler) well before that.
    db = mocapdb.open(big_archive, read_only=True)
    count = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c WHERE x < {n}) " \
            "SELECT count(*) AS n FROM c"
    start = time.perf_counter()
    assert db.sql(count.format(n=200_000)) == [{"n": 200_000}]
    small = time.perf_counter() - start
    timer = threading.Timer(small, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        db.sql(count.format(n=200_000_000))
    elapsed = time.perf_counter() - start
    timer.join()
    # The whole statement would take about 1000 x small; the interrupt comes after small.
    assert elapsed < 20 * small + 0.5, f"KeyboardInterrupt after {elapsed:.2f} s ({small:.3f} s " \
        "for a thousandth of the statement)"
    assert db.sql("SELECT count(*) AS n FROM motions") == [{"n": 348}]
