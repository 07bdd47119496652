"""mocapdb.open and the Archive methods against the CLI on the same archive: list / info equal
`list --json` / `info --json`, motion positions equal `export --format csv`, import_files gives
`import --json`'s per-file results, sql equals `sql --json`, eval equals `eval --json`; and the
writes (remove, set_label, config, reindex) as the CLI then sees them."""

import csv
import io

import numpy as np
import pytest

import mocapdb

from conftest import PATTERN


@pytest.fixture(scope="module")
def db(archive_path):
    return mocapdb.open(archive_path, read_only=True)


def test_list_and_info_equal_the_cli(db, archive_path, cli):
    assert db.list() == cli("list", archive_path, "--json")
    where = "content = 'walk' AND frames > 100"
    assert db.list(where=where) == cli("list", archive_path, "--where", where, "--json")
    # info() has list()'s fields; `info --json` adds the skeleton, which motion() gives.
    want = cli("info", archive_path, 7, "--json")
    assert "skeleton" in want
    del want["skeleton"]
    assert db.info(7) == want == db.list(where="id = 7")[0]
    by_name = cli("info", archive_path, "dataset-1_walk_active_001", "--json")
    assert db.info("dataset-1_walk_active_001")["id"] == by_name["id"]


def test_motion_positions_equal_the_csv_export(db, archive_path, cli):
    motion = db.motion(42)
    text = cli("export", archive_path, 42, "--format", "csv")
    rows = list(csv.reader(io.StringIO(text)))
    header, values = rows[0], np.array(rows[1:], dtype=np.float32)
    assert (motion.id, motion.frames) == (42, len(values))
    assert header[2::3][1:4] == [f"{j}_x" for j in motion.joints[1:4]]
    assert motion.positions.shape == (motion.frames, len(motion.joints), 3)
    assert np.array_equal(values[:, 2:], motion.positions.reshape(motion.frames, -1))
    info = db.info(42)
    assert (motion.name, motion.fps, motion.labels) == (info["name"], info["fps"], info["labels"])
    assert motion.parents[0] == -1 and all(p < i for i, p in enumerate(motion.parents))


def test_import_results_equal_the_cli_import(tmp_path, bandai, cli):
    broken = tmp_path / "broken.bvh"
    broken.write_text("HIERARCHY\nROOT Hips\n{\n")
    files = sorted(bandai.glob("dataset-1_bow_*_001.bvh"))[:5] + [broken]
    by_cli = tmp_path / "cli.mocapdb"
    want = cli("import", by_cli, *files, "--labels", PATTERN, "--json", status=1)
    db = mocapdb.open(tmp_path / "py.mocapdb", create=True)
    got = db.import_files(files, labels=PATTERN)
    for key in ("files", "inserted", "updated", "skipped", "failed", "formats", "failures"):
        assert got[key] == want[key], key
    assert got["results"] == want["results"]
    failed = [r for r in got["results"] if r["status"] == "failed"]
    assert [r["path"] for r in failed] == [str(broken)] and str(broken) in failed[0]["error"]
    assert db.list() == [dict(m, imported_at=g["imported_at"], source=g["source"])
                         for m, g in zip(cli("list", by_cli, "--json"), db.list())]
    again = db.import_files(files[:2], tags={"session": "2"})
    assert [r["status"] for r in again["results"]] == ["skipped", "skipped"]
    assert again["results"][0]["note"] == "same content as motion 1 (dataset-1_bow_active_001)"


def test_sql_equals_the_cli_sql(db, archive_path, cli):
    statement = ("SELECT m.id, m.name, similarity(12, m.id) AS s FROM motions m "
                 "WHERE m.id IN (3, 5, 8) ORDER BY m.id")
    assert db.sql(statement) == cli("sql", archive_path, statement, "--json")
    top = "SELECT rank, motion_id, score FROM similar(12, 'dtw', 4)"
    assert db.sql(top) == cli("sql", archive_path, top, "--json")
    assert db.sql("SELECT NULL AS n, x'00ff' AS b, 1.5 AS r") == [
        {"n": None, "b": b"\x00\xff", "r": 1.5}]


def test_eval_equals_the_cli_eval(three_contents, cli):
    path = three_contents.path
    keys = ("measure", "accuracy", "queries", "correct", "pairs", "confusions", "per_label")
    for experiment, extra in (("loo", []), ("composite", ["--composites", "4", "--seed", "3"])):
        want = cli("eval", path, "--label", "content", "--measure", "altk,dtw",
                   "--experiment", experiment, *extra, "--json")
        got = three_contents.eval("content", experiment=experiment, measures=("altk", "dtw"),
                                  composites=4, seed=3)
        assert (got["motions"], got["configuration"]) == (want["motions"], want["configuration"])
        for g, w in zip(got["measures"], want["measures"]):
            assert {k: g[k] for k in keys} == {k: w[k] for k in keys}
            # Experiment 1's ranked-list figures with their bootstrap intervals, as the CLI's.
            assert ("ranking" in g) == (experiment == "loo") == ("ranking" in w)
            if experiment == "loo":
                assert g["ranking"] == w["ranking"]
                assert g["ranking"]["p_at_1"]["value"] == g["accuracy"]
                for m in ("map", "p_at_10", "r_at_10", "ndcg_at_10"):
                    r = g["ranking"][m]
                    assert r["lower"] <= r["value"] <= r["upper"], (m, r)
    other = three_contents.eval("content", measures=("dtw",), bootstrap_seed=7)["measures"][0]
    want = cli("eval", path, "--label", "content", "--measure", "dtw", "--bootstrap-seed", "7",
               "--json")["measures"][0]
    assert other["ranking"] == want["ranking"] and other["ranking"]["bootstrap_seed"] == 7


def test_suggested_labels_are_listed_accepted_and_rejected(small_archive, bandai, cli):
    db, path = small_archive, small_archive.path
    runs = sorted(bandai.glob("dataset-1_run_*_001.bvh"))[:3]
    assert db.import_files(runs, sidecars=False)["inserted"] == 3  # no labels: suggest votes
    new = [m["id"] for m in db.list() if "content" not in m["labels"]]
    assert len(new) == 3
    applied = cli("suggest", path, "--label", "content", "--apply", "--min-confidence", "0",
                  "--json")
    assert len(applied["suggestions"]) == 3
    assert db.list() == cli("list", path, "--json")  # suggested_labels apart, as the CLI's
    first, second = (db.info(i) for i in new[:2])
    assert "content" not in first["labels"] and first["suggested_labels"]["content"]["value"]
    value = first["suggested_labels"]["content"]["value"]
    assert db.accept_suggested_label(new[0], "content") == value
    after = db.info(new[0])
    assert after["labels"]["content"] == value and "suggested_labels" not in after
    db.reject_suggested_label(new[1], "content")
    after = db.info(new[1])
    assert "content" not in after["labels"] and "suggested_labels" not in after
    assert cli("list", path, "--where", f"id = {new[1]}", "--json") == [after]
    with pytest.raises(mocapdb.NotFound, match=f'motion {new[1]} has no suggested label "content"'):
        db.reject_suggested_label(new[1], "content")
    before = db.list()
    with pytest.raises(mocapdb.NotFound, match='no suggested label "style"'):
        db.accept_suggested_label(new[2], "style")
    assert db.list() == before


def test_writes_are_seen_by_the_cli(small_archive, cli):
    db, path = small_archive, small_archive.path
    db.set_label(3, "quality", "good")
    assert cli("info", path, 3, "--json")["labels"]["quality"] == "good"
    before = len(db.list())
    db.remove([4, "dataset-1_walk_angry_001"])
    assert [m["id"] for m in cli("list", path, "--json")] == [m["id"] for m in db.list()]
    assert len(db.list()) == before - 2
    assert db.query(3, k=20)[-1]["rank"] == before - 3  # the session saw the removal


def test_config_and_reindex(small_archive, cli):
    db, path = small_archive, small_archive.path
    shown = db.config()
    assert shown["configuration"] == cli("config", path, "--json")["configuration"]
    changed = db.config(preset="positions", summary="statistics")
    assert changed["changed"] and changed["missing"] == changed["motions"] == 15
    with pytest.raises(mocapdb.NotSupported, match="reindex"):
        db.query(1)
    report = db.reindex()
    assert (report["prepared"], report["failures"], report["index_points"]) == (15, [], 15)
    assert db.query(2, k=3).configuration == cli("query", path, "--id", 2, "--json")[
        "configuration"]
    want = cli("query", path, "--id", 2, "-k", 3, "--json")["results"]
    assert [(r["motion_id"], r["score"]) for r in db.query(2, k=3)] == \
        [(r["motion_id"], r["score"]) for r in want]
    assert db.config(default=True)["configuration"]["id"] == shown["configuration"]["id"]
