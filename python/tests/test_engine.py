"""mocapdb.prepare / dtw / altk / amss / partial: hand-checked small inputs, and equality with
`mocapdb compare --json` on real Bandai clips (same preparation, same scorers)."""

import numpy as np
import pytest

import mocapdb

WALK = "dataset-1_walk_active_001.bvh"
BOW = "dataset-1_bow_active_001.bvh"
RUN = "dataset-1_run_normal_001.bvh"


def test_dtw_of_two_hand_checked_rows():
    # d(0,0)=0, d(1,2)=1 on the diagonal: raw 1 over 2 cells.
    s = mocapdb.dtw(np.array([[0.0], [1.0]]), np.array([[0.0], [2.0]]), path=True)
    assert (s.raw_score, s.score, s.path_cells) == (1.0, -0.5, 2)
    assert s.path.tolist() == [[0, 0], [1, 1]]
    assert s.path.dtype == np.int64 and s.segment is None


def test_altk_of_orthogonal_rows_is_their_cosines():
    a = np.array([[1, 0], [0, 1]], dtype=np.float32)
    s = mocapdb.altk(a, a)
    assert (s.raw_score, s.score, s.path_cells) == (2.0, 1.0, 2)
    # Reversed: cos 0 at (0, 0), then "rest of a" (ties: diagonal, rest of a, rest of b) reaches
    # cos 1 at (1, 0) and stops: raw 1 over 2 cells.
    s = mocapdb.altk(a, a[::-1].copy(), path=True)
    assert (s.raw_score, s.score, s.path.tolist()) == (1.0, 0.5, [[0, 0], [1, 0]])


def test_amss_of_hand_checked_differences():
    # a's differences (1,0), (1,0); b's (0,1), (1,0): s = [[0, 1], [0, 1]]; the best path
    # (1,1) -> (1,2) -> (2,2) sums 2 over 3 cells.
    a = np.array([[0, 0], [1, 0], [2, 0]], dtype=np.float64)
    b = np.array([[0, 0], [0, 1], [1, 1]], dtype=np.float64)
    s = mocapdb.amss(a, b, path=True)
    assert s.raw_score == 2.0 and s.path_cells == 3
    assert s.score == pytest.approx(2 / 3, rel=1e-12)
    assert s.path.tolist() == [[0, 0], [0, 1], [1, 1]]


@pytest.fixture(scope="module")
def clips(bandai):
    return {name: mocapdb.read(bandai / name) for name in (WALK, BOW, RUN)}


@pytest.mark.parametrize("a,b", [(WALK, BOW), (BOW, RUN), (RUN, WALK)])
def test_scores_equal_the_cli_compare(bandai, cli, clips, a, b):
    expected = {r["measure"]: r for r in
                cli("compare", bandai / a, bandai / b, "--measure", "all", "--json")["results"]}
    pa, pb = mocapdb.prepare(clips[a]), mocapdb.prepare(clips[b])
    for measure, function in (("altk", mocapdb.altk), ("dtw", mocapdb.dtw),
                              ("amss", mocapdb.amss)):
        for got in (function(pa, pb), function(*(
                (p.features if measure == "altk" else p.poses) for p in (pa, pb)))):
            want = expected[measure]
            assert (got.score, got.raw_score, got.path_cells) == (
                want["score"], want["raw_score"], want["path_cells"]), measure


def test_float64_arrays_score_as_their_float32_values(clips):
    p = mocapdb.prepare(clips[WALK])
    q = mocapdb.prepare(clips[BOW])
    assert mocapdb.dtw(p.poses.astype(np.float64), q.poses).score == mocapdb.dtw(p, q).score


def test_paths_equal_the_cli_compare_paths(bandai, cli, clips):
    expected = cli("compare", bandai / WALK, bandai / BOW, "--measure", "all", "--path",
                   "--json")["results"]
    pa, pb = mocapdb.prepare(clips[WALK]), mocapdb.prepare(clips[BOW])
    for want in expected:
        got = getattr(mocapdb, want["measure"])(pa, pb, path=True)
        assert got.path.tolist() == want["path"], want["measure"]


def test_partial_equals_the_cli_partial_compare(bandai, cli, clips):
    # The shorter clip is the query; the CLI reports frames of the longer one.
    for slide in (None, 20):
        flags = ["--partial"] + (["--slide", str(slide)] if slide else [])
        expected = cli("compare", bandai / BOW, bandai / RUN, "--measure", "all", *flags,
                       "--json")["results"]
        short, long = sorted((clips[BOW], clips[RUN]), key=lambda m: m.frames)
        pq, pm = mocapdb.prepare(short), mocapdb.prepare(long)
        for want in expected:
            got = mocapdb.partial(pq, pm, measure=want["measure"], slide=slide)
            assert (got.score, got.raw_score) == (want["score"], want["raw_score"])
            assert got.segment == (want["start_frame"], want["end_frame"])


def test_prepare_presets_and_keys(bandai, cli, clips):
    paper = mocapdb.prepare(clips[WALK], preset="paper")
    expected = cli("compare", bandai / WALK, bandai / BOW, "--preset", "paper", "--json")
    assert paper.key == expected["configuration"]
    again = mocapdb.prepare(clips[WALK], key=paper.key)
    assert np.array_equal(again.poses, paper.poses)
    p = mocapdb.prepare(clips[WALK])
    assert p.poses.shape == (146, 69) and p.features.shape == (73, 69)
    assert p.features.shape[0] == len(p.keypoints) and p.poses.dtype == np.float32
    assert not p.poses.flags.writeable


def test_motion_from_arrays_prepares_like_the_file(clips):
    m = clips[WALK]
    copy = mocapdb.Motion(np.array(m.positions), m.joints, m.parents, m.fps, name="copy")
    assert (copy.frames, copy.joints, copy.parents) == (m.frames, m.joints, m.parents)
    a, b = mocapdb.prepare(m), mocapdb.prepare(copy)
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.features, b.features)
