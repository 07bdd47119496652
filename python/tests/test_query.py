"""Archive.query: ranks and scores equal `mocapdb query --json` on the same archive, for every
measure, whole and partial, with filters, candidates, exact and paths; and the clip forms
(stored id, file, Motion, positions)."""

import numpy as np
import pytest

import mocapdb

CASES = [
    ([], {}),
    (["--measure", "dtw", "-k", "5"], {"measure": "dtw", "k": 5}),
    (["--measure", "amss"], {"measure": "amss"}),
    (["--where", "style = 'angry'"], {"where": "style = 'angry'"}),
    (["--exact", "-k", "20"], {"exact": True, "k": 20}),
    (["--candidates", "30"], {"candidates": 30}),
    (["--partial"], {"partial": True}),
    (["--partial", "--slide", "20", "--measure", "dtw"],
     {"partial": True, "slide": 20, "measure": "dtw"}),
    (["--partial", "--measure", "amss", "-k", "3"], {"partial": True, "measure": "amss", "k": 3}),
]

FIELDS = ("rank", "motion_id", "name", "labels", "score", "raw_score")


def _same(got, want):
    assert [tuple(r[f] for f in FIELDS) for r in got] == \
        [tuple(r[f] for f in FIELDS) for r in want["results"]]
    for g, w in zip(got, want["results"]):
        if "start_frame" in w:
            assert g["segment"] == (w["start_frame"], w["end_frame"])
        else:
            assert g["segment"] is None
    for key in ("passed_filter", "candidates", "skipped_short", "other_layouts", "comparison",
                "coarse", "coarse_filter", "exact", "measure", "k", "where", "partial",
                "configuration", "query"):
        assert getattr(got, key) == want[key], key
    assert set(got.timing) == set(want["timing"])


@pytest.fixture(scope="module")
def db(archive_path):
    return mocapdb.open(archive_path, read_only=True)


@pytest.mark.parametrize("flags,kwargs", CASES)
def test_stored_query_equals_the_cli(db, archive_path, cli, flags, kwargs):
    want = cli("query", archive_path, "--id", 12, *flags, "--json")
    got = db.query(12, **kwargs)
    _same(got, want)
    assert len(got) == want["k"] or kwargs.get("where")
    if not flags:  # an id as numpy gives it (a DataFrame's column) is an id too
        _same(db.query(np.int64(12)), want)
    assert got[0]["motion_id"] != 12  # the query motion is left out


def test_the_coarse_filter_is_exercised(db):
    # 155 motions pass: more than max(4k, 64), so the coarse index chooses the candidates.
    assert db.query(12).coarse_filter == "coarse index"
    assert db.query(12, measure="dtw").coarse_filter == "coarse index"
    assert db.query(12, partial=True).coarse_filter == "window index"
    assert db.query(12, exact=True).coarse_filter is None


def test_file_query_with_frames_and_paths_equals_the_cli(db, archive_path, cli, bandai):
    clip = bandai / "dataset-1_walk_active_002.bvh"
    want = cli("query", archive_path, clip, "--frames", "10:80", "--path", "-k", 3, "--json")
    got = db.query(clip, frames=(10, 80), path=True, k=3)
    _same(got, want)
    for g, w in zip(got, want["results"]):
        assert g["path"].tolist() == w["path"] and g["path"].dtype == np.int64


def test_motion_and_positions_queries_equal_the_file_query(db, bandai):
    path = bandai / "dataset-1_punch_normal_002.bvh"
    by_file = db.query(path)
    motion = mocapdb.read(path)
    by_motion = db.query(motion)
    by_array = db.query(np.array(motion.positions), fps=motion.fps)
    for other in (by_motion, by_array):
        assert [(r["motion_id"], r["score"]) for r in other] == \
            [(r["motion_id"], r["score"]) for r in by_file]


def test_results_turn_into_a_dataframe(db):
    pandas = pytest.importorskip("pandas")
    frame = db.query(12, k=4).to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame["rank"]) == [1, 2, 3, 4]
    assert "labels.content" in frame.columns
    as_dict = db.query(12, k=4).as_dict()
    assert [r["rank"] for r in as_dict["results"]] == [1, 2, 3, 4]
