"""A PostgreSQL archive from Python, on a real server (the `postgres` fixture of conftest.py):
mocapdb.open("postgresql://...") imports, lists, loads and queries as a SQLite archive of the
same clips does (same ids, rows, positions, ranks and scores), and Archive.sql() runs SQL on it
through storage/postgres_sql.h, the runner `mocapdb sql` uses: rows as dicts with PostgreSQL's
types mapped to int, float, str, bytes and None, read-only unless write=True, errors naming the
statement, and Ctrl-C cancelling the statement on the server."""

import os
import signal
import threading
import time

import numpy as np
import pytest

import mocapdb

from conftest import PATTERN

CONTENTS = ("bow", "run", "walk")


@pytest.fixture(scope="module")
def pair(postgres, bandai, tmp_path_factory):
    """The take-001 clips of bow, run and walk (45) imported the same way into a PostgreSQL
    archive and a SQLite one: (uri, pg, sqlite)."""
    files = [f for c in CONTENTS for f in sorted(bandai.glob(f"dataset-1_{c}_*_001.bvh"))]
    uri = postgres.database()
    pg = mocapdb.open(uri, create=True)
    lite = mocapdb.open(tmp_path_factory.mktemp("pair") / "pair.mocapdb", create=True)
    for db in (pg, lite):
        report = db.import_files(files, labels=PATTERN)
        assert (report["inserted"], report["failed"]) == (45, 0), report
    yield uri, pg, lite
    pg.close()
    lite.close()


def _without_time(rows):
    return [{k: v for k, v in r.items() if k != "imported_at"} for r in rows]


def _hits(answer):
    return [(h["rank"], h["motion_id"], h["name"], h["labels"], h["score"], h["raw_score"],
             h["segment"]) for h in answer]


def test_list_info_and_motion_equal_sqlite(pair):
    _, pg, lite = pair
    assert _without_time(pg.list()) == _without_time(lite.list())
    where = "content = 'run' AND frames > 100"
    assert _without_time(pg.list(where=where)) == _without_time(lite.list(where=where))
    assert len(pg.list(where=where)) > 0
    assert _without_time([pg.info(7)]) == _without_time([lite.info(7)])
    a, b = pg.motion(7), lite.motion(7)
    assert (a.name, a.fps, a.joints, a.parents, a.labels) == (b.name, b.fps, b.joints, b.parents,
                                                             b.labels)
    assert np.array_equal(a.positions, b.positions)


@pytest.mark.parametrize("options", [
    dict(measure="altk", k=10),
    dict(measure="dtw", k=5, exact=True, path=True),
    dict(measure="amss", k=5, where="style IN ('angry', 'tired', 'active')"),
    dict(measure="dtw", k=5, partial=True, frames=(5, 40)),
])
def test_queries_equal_sqlite(pair, options):
    _, pg, lite = pair
    for clip in (1, 23):
        a, b = pg.query(clip, **options), lite.query(clip, **options)
        assert len(a) > 0
        assert _hits(a) == _hits(b)
        assert a.candidates == b.candidates and a.passed_filter == b.passed_filter
        if options.get("path"):
            assert all(np.array_equal(x["path"], y["path"]) for x, y in zip(a, b))


def test_query_equals_the_cli_on_postgres(pair, cli):
    uri, pg, _ = pair
    answer = cli("query", uri, "--id", 1, "-k", 5, "--json")
    assert [(r["rank"], r["motion_id"], r["score"]) for r in answer["results"]] == \
        [(h["rank"], h["motion_id"], h["score"]) for h in pg.query(1, k=5)]


def test_sql_rows_are_dicts_with_python_types(pair):
    _, pg, lite = pair
    statement = "SELECT id, name, frame_count, frame_rate_hz, duration_s FROM motions " \
                "WHERE id <= 5 ORDER BY id"
    assert pg.sql(statement) == lite.sql(statement)
    row, = pg.sql("SELECT 7::int2 AS i2, 8::int4 AS i4, 9::int8 AS i8, 1.5::float4 AS f4, "
                  "2.25::float8 AS f8, 3.5::numeric AS num, 'walk'::text AS t, "
                  "'x'::varchar AS v, NULL::int AS n, true AS yes, false AS no, "
                  "'\\x00ff'::bytea AS blob, DATE '2026-01-02' AS day, "
                  "ARRAY[1, 2] AS arr")
    assert row == {"i2": 7, "i4": 8, "i8": 9, "f4": 1.5, "f8": 2.25, "num": 3.5, "t": "walk",
                   "v": "x", "n": None, "yes": 1, "no": 0, "blob": b"\x00\xff",
                   "day": "2026-01-02", "arr": "{1,2}"}
    assert [type(v) for v in row.values()] == [int, int, int, float, float, float, str, str,
                                               type(None), int, int, bytes, str, str]
    # The archive's tables come first on the search path, and the last statement's rows return.
    assert pg.sql("SELECT 1 AS a; SELECT count(*) AS n FROM labels WHERE key = 'content'") == \
        [{"n": 45}]
    assert pg.sql("SELECT 1 WHERE false") == []


def test_sql_is_read_only_unless_write(postgres, bandai):
    db = mocapdb.open(postgres.database(), create=True)
    db.import_files(sorted(bandai.glob("dataset-1_walk_*_001.bvh"))[:3], labels=PATTERN)
    before = db.list()
    with pytest.raises(mocapdb.InvalidInput, match=r"^sql: statement 1: cannot execute DELETE in "
                       r"a read-only transaction \(read-only: pass write=True to change the "
                       r"archive\)$"):
        db.sql("DELETE FROM motions")
    assert db.list() == before
    # The connection is the archive's own: its read-only setting is restored after the
    # statement, so a write through the archive still works.
    assert db.sql("SHOW default_transaction_read_only") == [{"default_transaction_read_only": "on"}]
    db.set_label(1, "quality", "good")
    assert db.info(1)["labels"]["quality"] == "good"
    assert db.sql("UPDATE labels SET value = 'bad' WHERE key = 'quality'", write=True) == []
    assert db.info(1)["labels"]["quality"] == "bad"
    assert db.sql("DELETE FROM labels WHERE key = 'quality'", write=True) == []
    assert "quality" not in db.info(1)["labels"]
    # A script is one implicit transaction: a failing statement undoes the ones before it.
    with pytest.raises(mocapdb.InvalidInput, match=r"^sql: statement 2: division by zero$"):
        db.sql("DELETE FROM labels WHERE key = 'style'; SELECT 1 / 0", write=True)
    assert db.list() == before
    with pytest.raises(mocapdb.InvalidInput,
                       match=r'^sql: statement 1: syntax error at or near "SELEC"$'):
        db.sql("SELEC 1")
    with pytest.raises(mocapdb.InvalidInput, match=r"^sql: the statements left a transaction "
                       r"open \(rolled back\): end it with COMMIT$"):
        db.sql("BEGIN; DELETE FROM labels", write=True)
    assert db.list() == before
    db.close()


def test_sql_write_on_a_read_only_postgres_archive_is_not_supported(postgres, bandai):
    uri = postgres.database()
    db = mocapdb.open(uri, create=True)
    db.import_files(sorted(bandai.glob("dataset-1_walk_*_001.bvh"))[:2], labels=PATTERN)
    db.close()
    ro = mocapdb.open(uri, read_only=True)
    with pytest.raises(mocapdb.NotSupported, match="archive opened read-only"):
        ro.sql("DELETE FROM motions", write=True)
    assert [r["n"] for r in ro.sql("SELECT count(*) AS n FROM motions")] == [2]
    ro.close()


def test_ctrl_c_cancels_a_postgres_statement(pair):
    _, pg, _ = pair
    # pg_sleep(60) would hold the call for a minute; a SIGINT after 0.3 s cancels it on the
    # server (PQcancel) and raises KeyboardInterrupt; the connection is then usable at once.
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        pg.sql("SELECT pg_sleep(60)")
    elapsed = time.perf_counter() - start
    timer.join()
    assert elapsed < 6, f"KeyboardInterrupt after {elapsed:.2f} s of a 60 s statement"
    assert pg.sql("SELECT count(*) AS n FROM pg_stat_activity WHERE state = 'active' AND "
                  "query LIKE 'SELECT pg_sleep%'") == [{"n": 0}]
    assert pg.sql("SELECT count(*) AS n FROM motions") == [{"n": 45}]
    assert len(pg.query(1, k=3)) == 3
