"""Motion-graph frame distances: speed, scaling, and single process vs a Dask cluster.

    nice -n 15 python benchmarks/bench_graph.py [--quick] [--no-dask] [--database]

1. All-pairs Kovar distances of 10,000 frames in one process (target 5 s): point-cloud
   features, then every symmetric float32 block (2048 rows) of the distance matrix.
2. The naive loop (one pair at a time in Python, the closed form with numpy over the
   points) on a subset, extrapolated to the 10,000-frame matrix; and the direct
   minimisation over theta (``naive_distance``) on a few pairs, extrapolated.
3. Scaling: seconds for N frames (N = 1,000 .. 10,000, more with the shared data) and the
   fitted exponent (2 expected).
4. The same 10,000-frame job as blocked tasks (``block_summary``: distances + candidates +
   per-motion-pair minima) in one process vs on a local multi-process Dask cluster.
5. ``--database``: ``mocapviewer batch ../shared/data --task graph-distances`` on the whole
   shared database (the largest set this machine handled), with its frame count and time.

Frames come from ../shared/data (walks, runs, stylized walks) when present, else the bundled
assets repeated.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from mocapviewer.analysis import graph as mg  # noqa: E402
from mocapviewer.io.loader import load  # noqa: E402

SHARED = ROOT.parent / "shared" / "data"
SET = ["07/07_01", "07/07_02", "07/07_04", "07/07_07", "07/07_12", "08/08_04", "09/09_01", "09/09_06",
       "16/16_11", "35/35_01", "35/35_17", "74/74_01", "02/02_01", "137/137_04", "137/137_16", "137/137_29",
       "137/137_33", "135/135_06", "01/01_01", "126/126_10", "131/131_04", "05/05_13", "05/05_10"]


def motions():
    ms = []
    if SHARED.is_dir():
        for rel in SET:
            s, t = rel.split("/")
            ms.append(load(SHARED / "cmu" / s / f"{s}.asf", SHARED / "cmu" / s / f"{t}.amc"))
    else:
        a = ROOT / "assets"
        base = [load(a / "07.asf", a / "07_01.amc"), load(a / "07.asf", a / "07_02.amc"),
                load(a / "09.asf", a / "09_01.amc"), load(a / "137.asf", a / "137_16.amc")]
        while sum(m.n_frames for m in ms) < 12000:
            ms.extend(base)
    return ms


def features(ms, n=None):
    jw = mg.joint_weights(ms[0].skeleton.joint_names)
    parts = [mg.cloud_features(m.global_positions(metres=True), 40, mg.DEFAULT_SAMPLES, jw, k)
             for k, m in enumerate(ms)]
    f = mg.concat_features(parts)
    return f if n is None else f.take(np.arange(min(n, f.n)))


def all_pairs(f, block=mg.DEFAULT_BLOCK):
    t0 = time.perf_counter()
    dmin = np.inf
    for _, _, D in mg.distance_blocks(f, block):
        dmin = min(dmin, float(D.max()))
    return time.perf_counter() - t0


def naive_loop(f, pairs):
    """One pair at a time: the same closed form, numpy over the points only."""
    t0 = time.perf_counter()
    for i, j in pairs:
        a = float(f.U[i] @ f.U[j])
        b = float(f.U[i] @ f.V[j])
        y = float(f.Y[i] @ f.Y[j])
        _ = np.sqrt(max(0.0, f.norm[i] + f.norm[j] - 2 * y - 2 * np.hypot(a, b)))
    return (time.perf_counter() - t0) / len(pairs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--database", action="store_true")
    a = ap.parse_args()
    ms = motions()
    total = sum(m.n_frames for m in ms)
    print(f"data: {len(ms)} motions, {total} frames ({'shared' if SHARED.is_dir() else 'assets'})")
    N = 2000 if a.quick else 10000
    t0 = time.perf_counter()
    f_all = features(ms)
    tf = time.perf_counter() - t0
    f = f_all.take(np.arange(min(N, f_all.n)))
    pairs_total = f.n * (f.n + 1) / 2
    print(f"features of {f_all.n} windows: {tf:.2f} s ({f.U.shape[1] // 2} points per cloud)")
    t = min(all_pairs(f) for _ in range(2 if a.quick else 1))
    print(f"1. all-pairs distances, {f.n} frames, one process: {t:.2f} s "
          f"({pairs_total / t / 1e6:.0f} M pairs/s; target 5 s: {'OK' if t <= 5 or f.n < 10000 else 'SLOW'})")
    rng = np.random.default_rng(0)
    sub = rng.integers(0, f.n, (3000, 2))
    per = naive_loop(f, sub)
    print(f"2. naive loop: {per * 1e6:.1f} us per pair -> {per * pairs_total / 3600:.2f} h for {f.n} frames "
          f"(x{per * pairs_total / t:.0f} the blocked products)")
    pa = ms[0].global_positions(metres=True)
    jw = mg.joint_weights(ms[0].skeleton.joint_names)
    t0 = time.perf_counter()
    for i in range(20):
        ca, w = mg.window_cloud(pa, i, 40, mg.DEFAULT_SAMPLES, jw)
        cb, _ = mg.window_cloud(pa, 100 + i, 40, mg.DEFAULT_SAMPLES, jw)
        mg.naive_distance(ca, cb, w)
    pm = (time.perf_counter() - t0) / 20
    print(f"   direct minimisation over theta: {pm * 1e3:.1f} ms per pair -> {pm * pairs_total / 3600:.0f} h")
    print("3. scaling (frames -> seconds):")
    sizes = [1000, 2000, 4000] + ([] if a.quick else [8000, 10000] + [n for n in (16000, 24000) if n <= f_all.n])
    ts = []
    for n in sizes:
        ff = f_all.take(np.arange(n))
        ts.append(all_pairs(ff))
        print(f"   {n:6d} frames: {ts[-1]:7.2f} s")
    k = np.polyfit(np.log(sizes[1:]), np.log(ts[1:]), 1)[0]
    print(f"   fitted exponent: {k:.2f}")
    if not a.no_dask:
        from mocapviewer import batch
        print("4. blocked tasks (distances + candidates + per-pair minima): one process vs Dask")
        t0 = time.perf_counter()
        with batch.Engine(None, 2) as eng:
            t_up = time.perf_counter() - t0
            print(f"   local cluster: 2 worker processes x 1 thread, start-up {t_up:.1f} s")
            for n in ([2000] if a.quick else [4000, 10000] + [x for x in (16000,) if x <= f_all.n]):
                ff = f_all.take(np.arange(n))
                rngs = mg.block_ranges(ff.n, mg.DEFAULT_BLOCK)
                jobs = [(r0, r1, c0, c1) for bi, (r0, r1) in enumerate(rngs) for (c0, c1) in rngs[bi:]]
                t0 = time.perf_counter()
                for j in jobs:
                    mg.block_summary(ff, *j, mg.DEFAULT_THRESHOLD)
                t_one = time.perf_counter() - t0
                t1 = time.perf_counter()
                fut = eng.scatter(ff)
                futs = [eng.submit(batch.summary_task, fut, *j, mg.DEFAULT_THRESHOLD) for j in jobs]
                for x in eng.as_completed(futs):
                    x.result()
                t_dask = time.perf_counter() - t1
                print(f"   {n:6d} frames, {len(jobs):3d} blocks: one process {t_one:6.2f} s, Dask {t_dask:6.2f} s")
    if a.database and SHARED.is_dir():
        from mocapviewer import batch
        t0 = time.perf_counter()
        res = batch.run_batch(SHARED, "graph-distances", None, None, 2, progress=False)
        st = res["stats"]
        print(f"5. whole shared database: {st['frames']} frames in {st['groups']} skeleton groups, "
              f"{st['blocks']} blocks, {len(res['rows'])} motion pairs, {len(res['errors'])} file errors: "
              f"{time.perf_counter() - t0:.1f} s on {st['engine']}")


if __name__ == "__main__":
    main()
