"""Array inputs of the scorers (issue 20: "zero-copy where the layout allows"): dtw, altk and
amss read a C-contiguous float32 array where it lies; float64 arrays (the engine's kernels are
float32) and other layouts are converted once. Scores are the same either way, to the bit.

The proof of "no copy" is a measurement, not a flag of the module: the peak resident memory of
a scorer call on large arrays (VmHWM, reset just before the call) in a fresh process. The
engine's own working memory is the same for every input; a converted input adds one float32
matrix per argument. So the call on float32 C-contiguous arrays must peak lower than the same
call on float64 arrays by (nearly) the size of those matrices, and a strided float32 array (a
view of every other column: converted) must cost as much as float64."""

import json
import subprocess
import sys

import numpy as np
import pytest

import mocapdb

# Each run: a fresh interpreter makes two (2, DIMS) arrays of `kind`, warms the module up on a
# tiny call, resets the peak RSS (/proc/self/clear_refs, 5) and reports how far one `measure`
# call raises it above the resident size before the call, in bytes.
PROBE = r"""
import json, sys
import numpy as np
import mocapdb

kind, measure, dims = sys.argv[1], sys.argv[2], int(sys.argv[3])
rng = np.random.default_rng(7)
def make():
    if kind == "float32":
        return rng.random((2, dims), dtype=np.float32)
    if kind == "float64":
        return rng.random((2, dims))
    wide = rng.random((2, 2 * dims), dtype=np.float32)
    return wide[:, ::2]                       # float32, not contiguous
a, b = make(), make()
getattr(mocapdb, measure)(np.ones((2, 3), np.float32), np.ones((2, 3), np.float32))

def status(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")                               # VmHWM := VmRSS
before = status("VmRSS")
score = getattr(mocapdb, measure)(a, b).raw_score
print(json.dumps({"peak": status("VmHWM") - before, "score": score}))
"""

DIMS = 4_000_000  # a float32 (2, DIMS) matrix is 32 MB


def _probe(kind, measure):
    done = subprocess.run([sys.executable, "-c", PROBE, kind, measure, str(DIMS)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize("measure", ["dtw", "altk", "amss"])
def test_float32_c_contiguous_arrays_are_not_copied(measure):
    copies = 2 * 2 * DIMS * 4  # one float32 matrix per argument
    in_place = _probe("float32", measure)["peak"]
    converted = _probe("float64", measure)["peak"]
    strided = _probe("strided", measure)["peak"]
    assert converted - in_place > 0.75 * copies, \
        f"{measure}: float32 in place peaked at {in_place / 2**20:.1f} MiB, float64 at " \
        f"{converted / 2**20:.1f} MiB: the difference should be the {copies / 2**20:.0f} MiB " \
        "of the two converted copies"
    assert strided - in_place > 0.75 * copies, (measure, in_place, strided)


def test_every_layout_scores_the_same(bandai):
    a = mocapdb.prepare(mocapdb.read(bandai / "dataset-1_walk_active_001.bvh"))
    b = mocapdb.prepare(mocapdb.read(bandai / "dataset-1_walk_angry_001.bvh"))
    x, y = np.array(a.poses), np.array(b.poses)  # float32, C-contiguous, writable copies
    assert x.dtype == np.float32 and x.flags.c_contiguous
    layouts = {
        "float32": (x, y),
        "float64": (x.astype(np.float64), y.astype(np.float64)),
        "fortran": (np.asfortranarray(x), np.asfortranarray(y)),
        "strided": (np.repeat(x, 2, axis=1)[:, ::2], np.repeat(y, 2, axis=1)[:, ::2]),
    }
    for measure in (mocapdb.dtw, mocapdb.amss, mocapdb.altk):
        reference = measure(*layouts["float32"], path=True)
        for name, (p, q) in layouts.items():
            s = measure(p, q, path=True)
            assert (s.score, s.raw_score, s.path_cells) == \
                (reference.score, reference.raw_score, reference.path_cells), name
            assert np.array_equal(s.path, reference.path), name
    # The array's poses equal the Prepared's own: the same DTW as on the Prepared.
    assert mocapdb.dtw(x, y).raw_score == mocapdb.dtw(a, b).raw_score


def test_an_array_read_in_place_is_checked_and_kept_alive():
    a = np.random.default_rng(3).random((40, 6), dtype=np.float32)
    b = a.copy()
    b[7, 2] = np.inf
    with pytest.raises(mocapdb.InvalidInput, match=r"^dtw\(\): argument b: value at row 7, "
                       r"column 2 is inf \(finite values are needed\)$"):
        mocapdb.dtw(a, b)
    # A long call (a worker thread) on arrays whose only reference is the call's own.
    s = mocapdb.dtw(np.random.default_rng(4).random((2500, 3), dtype=np.float32),
                    np.random.default_rng(5).random((2500, 3), dtype=np.float32))
    assert np.isfinite(s.raw_score)
