"""BVH parse + forward kinematics against the same take as ASF/AMC, and a naive BVH reader.

    python benchmarks/bench_bvh.py [--repeat N]

Reads the shared cgspeed 01_01.bvh (2752 frames, 96 channels, 2.0 MB) and the CMU 01.asf +
01_01.amc it was converted from (2751 frames, 2.2 MB), each into a Motion and through FK, and
prints the median over N runs (the two interleaved, so a busy machine slows both alike), the
ratio BVH / AMC (target: at most 1.5), and a plain line-by-line ``float()`` BVH reader (the
naive reference, checked to give the same numbers) with the model's FK.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mocapviewer as mv  # noqa: E402
from mocapviewer.core.kinematics import forward_kinematics  # noqa: E402
from mocapviewer.io.bvh import bvh_channels, load_bvh, read_bvh, skeleton_from_bvh  # noqa: E402

SHARED = ROOT.parent / "shared" / "data"
BVH_FILE = SHARED / "cmu-bvh-cgspeed" / "01" / "01_01.bvh"
ASF_FILE, AMC_FILE = SHARED / "cmu" / "01" / "01.asf", SHARED / "cmu" / "01" / "01_01.amc"


def naive_rows(path) -> np.ndarray:
    """The MOTION rows, line by line, one float() per value."""
    rows, body = [], False
    with open(path, encoding="latin-1") as fh:
        for line in fh:
            if body:
                if line.strip():
                    rows.append([float(v) for v in line.split()])
            elif line.strip().startswith("Frame Time"):
                body = True
    return np.array(rows)


def naive_load(path):
    """The naive rows through the model (the hierarchy and FK are the library's)."""
    b = read_bvh(path)
    b.data = naive_rows(path)
    sk = skeleton_from_bvh(b)
    return forward_kinematics(sk, bvh_channels(b, sk))


def timed(fn) -> tuple[float, float]:
    """Wall and CPU seconds of one call (CPU time is steadier when other jobs share the cores)."""
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()
    if not BVH_FILE.exists():
        print("../shared/data is not present: nothing to measure")
        return 0
    assert naive_rows(BVH_FILE).tobytes() == read_bvh(BVH_FILE).data.tobytes(), "the readers disagree"
    runs = {"bvh": lambda: load_bvh(BVH_FILE).fk(), "amc": lambda: mv.load(ASF_FILE, AMC_FILE).fk(),
            "naive": lambda: naive_load(BVH_FILE)}
    for fn in runs.values():  # warm: numba caches, file cache
        fn()
    times = {k: [] for k in runs}
    for _ in range(a.repeat):
        for k, fn in runs.items():
            times[k].append(timed(fn))
    med = {k: [statistics.median(t[i] for t in v) * 1e3 for i in (0, 1)] for k, v in times.items()}
    print(f"parse + FK, median of {a.repeat}    wall ms   CPU ms")
    for k, label in (("amc", "01_01.amc (+ 01.asf)"), ("bvh", "01_01.bvh"), ("naive", "01_01.bvh, naive float()")):
        print(f"{label:28s} {med[k][0]:8.1f} {med[k][1]:8.1f}")
    for i, what in enumerate(("wall", "CPU")):
        print(f"{what:4s}: BVH / AMC {med['bvh'][i] / med['amc'][i]:.2f} (target <= 1.5), "
              f"naive / BVH {med['naive'][i] / med['bvh'][i]:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
