"""mocapdb's scorers from Python against what a Python user writes otherwise (issue 20).

What it measures, all in one run on the same pairs of Bandai Namco clips (take 001, prepared
once with mocapdb.prepare's default, so every DTW compares the same pose rows):
  - mocapdb.dtw / altk / amss on Prepared objects (no copy) and mocapdb.dtw on the numpy arrays
    of the same poses (one copy per call), microseconds per pair;
  - the baselines: a numba-compiled DTW (Debian's python3-numba; compile time reported apart)
    and a plain numpy DTW (the distance matrix by broadcasting, the recurrence in Python loops),
    both in float64, with the largest relative difference of their raw DTW sums from mocapdb's
    (mocapdb computes distances in float32);
  - the cost of a call itself: each function on tiny (2, 3) arrays.
Timing is reported, never asserted (house rule 15).

Run (after scripts/install_python.sh or scripts/python_test.sh):
    build-python/venv/bin/python bench/python/bench_scorers.py [--pairs 20] [--numpy-pairs 5]
"""

import argparse
import glob
import os
import pathlib
import time

import numpy as np

import mocapdb

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = pathlib.Path(os.environ.get("MOCAPDB_SHARED_DATA") or ROOT.parent / "shared" / "data")


def numpy_dtw(a, b):
    """Plain numpy DTW: Euclidean frame distances, steps (i-1,j), (i,j-1), (i-1,j-1)."""
    cost = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2))
    n, m = cost.shape
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        row, prev = acc[i], acc[i - 1]
        c = cost[i - 1]
        for j in range(1, m + 1):
            row[j] = c[j - 1] + min(prev[j - 1], prev[j], row[j - 1])
    return acc[n, m]


def make_numba_dtw():
    import numba

    @numba.njit(cache=False)
    def dtw(a, b):
        n, m = a.shape[0], b.shape[0]
        prev = np.full(m + 1, np.inf)
        row = np.full(m + 1, np.inf)
        prev[0] = 0.0
        for i in range(1, n + 1):
            row[0] = np.inf
            for j in range(1, m + 1):
                d = 0.0
                for k in range(a.shape[1]):
                    t = a[i - 1, k] - b[j - 1, k]
                    d += t * t
                row[j] = np.sqrt(d) + min(prev[j - 1], prev[j], row[j - 1])
            prev, row = row, prev
        return prev[m]

    return dtw


def per_call_us(function, args, repeat):
    start = time.perf_counter()
    for _ in range(repeat):
        function(*args)
    return (time.perf_counter() - start) / repeat * 1e6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--numpy-pairs", type=int, default=5,
                        help="pairs for the (slow) plain numpy DTW")
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()

    files = sorted(glob.glob(str(DATA / "bandai-namco-1" / "data" / "dataset-1_*_001.bvh")))
    clips = [mocapdb.prepare(mocapdb.read(f)) for f in files[: args.pairs + 1]]
    pairs = list(zip(clips[:-1], clips[1:]))
    cells = np.mean([len(a.poses) * len(b.poses) for a, b in pairs])
    dims = clips[0].poses.shape[1]
    print(f"{len(pairs)} pairs of Bandai clips (take 001), {dims} dims per pose, "
          f"{cells:.0f} cells per pair on average")

    start = time.perf_counter()
    numba_dtw = make_numba_dtw()
    numba_dtw(np.zeros((2, 3)), np.zeros((2, 3)))
    compile_s = time.perf_counter() - start

    poses64 = [(a.poses.astype(np.float64), b.poses.astype(np.float64)) for a, b in pairs]
    ours = [mocapdb.dtw(a, b).raw_score for a, b in pairs]
    theirs = [numba_dtw(a, b) for a, b in poses64]
    plain = [numpy_dtw(a, b) for a, b in poses64[: args.numpy_pairs]]
    rel = lambda x, y: max(abs(p - q) / abs(q) for p, q in zip(x, y))  # noqa: E731

    rows = []
    for name, function, work in (
            ("mocapdb.dtw (Prepared)", mocapdb.dtw, pairs),
            ("mocapdb.dtw (float32 arrays)", mocapdb.dtw, [(a.poses, b.poses) for a, b in pairs]),
            ("mocapdb.altk (Prepared)", mocapdb.altk, pairs),
            ("mocapdb.amss (Prepared)", mocapdb.amss, pairs),
            ("numba DTW (float64)", numba_dtw, poses64),
            ("plain numpy DTW (float64)", numpy_dtw, poses64[: args.numpy_pairs])):
        repeat = 1 if function is numpy_dtw else args.repeat
        start = time.perf_counter()
        for _ in range(repeat):
            for a, b in work:
                function(a, b)
        rows.append((name, (time.perf_counter() - start) / repeat / len(work) * 1e6))

    base = rows[0][1]
    print(f"\n{'function':32} {'us/pair':>10} {'x mocapdb.dtw':>14}")
    for name, us in rows:
        print(f"{name:32} {us:10.1f} {us / base:14.2f}")
    print(f"\nraw DTW sums: numba vs mocapdb max relative difference {rel(theirs, ours):.2e}; "
          f"numpy vs numba {rel(plain, theirs[: len(plain)]):.2e} ({len(plain)} pairs)")
    print(f"numba compile time (first call): {compile_s:.2f} s")

    tiny = np.zeros((2, 3))
    tiny_prepared = clips[0]
    print("\ncost of a call on tiny (2, 3) float64 arrays, us:")
    for name, function, call_args in (
            ("mocapdb.dtw", mocapdb.dtw, (tiny, tiny)),
            ("mocapdb.altk", mocapdb.altk, (tiny, tiny)),
            ("mocapdb.amss", mocapdb.amss, (tiny, tiny)),
            ("numba DTW", numba_dtw, (tiny, tiny)),
            ("plain numpy DTW", numpy_dtw, (tiny, tiny))):
        print(f"  {name:18} {per_call_us(function, call_args, 20000):8.2f}")
    print(f"  {'mocapdb.dtw, a clip with itself (for scale)':18} "
          f"{per_call_us(mocapdb.dtw, (tiny_prepared, tiny_prepared), 200):8.2f}")


if __name__ == "__main__":
    main()
