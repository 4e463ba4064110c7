"""Parse + forward kinematics speed on real CMU files, against a naive per-frame reference.

    python benchmarks/bench_io_fk.py [--repeat N]

For each file prints the median over N runs of: parse (ASF + AMC), FK (all frames), their sum,
the naive pure-Python parse and per-frame FK run in the same process, the ratio, and the peak
memory of load+FK (tracemalloc) against the size of the arrays returned.
Targets (issue 2): parse + FK of 135_06 within 30 ms, 07_01 within 5 ms; peak <= 3x returned;
(issue 17) 135_06 within 15 ms in a warm process (kernels loaded, both cores).
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from mocapviewer.core.kinematics import forward_kinematics  # noqa: E402
from mocapviewer.io.amc import read_amc  # noqa: E402
from mocapviewer.io.asf import read_asf  # noqa: E402
from mocapviewer.io.loader import warm_up  # noqa: E402
from reference_fk import reference_positions  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import median_seconds  # noqa: E402

SHARED = ROOT.parent / "shared" / "data" / "cmu"
FILES = [("07/07.asf", "07/07_01.amc"), ("01/01.asf", "01/01_01.amc"), ("135/135.asf", "135/135_06.amc")]


def naive_parse(path, skel):
    """Line by line, float() per value, one Python list per frame."""
    frames = []
    cur = None
    with open(path, encoding="latin-1") as fh:
        for line in fh:
            t = line.split()
            if not t or t[0].startswith(("#", ":")):
                continue
            if len(t) == 1 and t[0].isdigit():
                cur = [0.0] * skel.n_channels
                frames.append(cur)
                continue
            o = skel.channel_offset[skel.index(t[0])]
            for k, v in enumerate(t[1:]):
                cur[o + k] = float(v)
    return np.array(frames)


def median_time(fn, repeat):
    return median_seconds(fn, repeat, warm=0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--naive-frames", type=int, default=300, help="frames of naive FK timed (scaled up)")
    a = ap.parse_args()
    if not SHARED.is_dir():
        print("../shared/data is not present: nothing to measure")
        return 0
    warm_up()  # a warm process: the compiled kernels are loaded (a fresh one-off command uses numpy)
    print(f"{'file':12s} {'frames':>6s} {'parse ms':>9s} {'fk ms':>8s} {'total ms':>9s} | "
          f"{'naive parse':>11s} {'naive fk':>9s} {'naive tot':>9s} {'ratio':>7s} | {'peak MB':>7s} {'out MB':>6s} {'x':>5s}")
    for asf_rel, amc_rel in FILES:
        asf, amc = SHARED / asf_rel, SHARED / amc_rel
        skel, _ = read_asf(asf)
        parse = median_time(lambda: (read_asf(asf), read_amc(amc, skel)), a.repeat)
        ch, _ = read_amc(amc, skel)
        fk = median_time(lambda: forward_kinematics(skel, ch), a.repeat)
        n_parse = median_time(lambda: naive_parse(amc, skel), 1)
        nf = min(a.naive_frames, ch.shape[0])
        n_fk = median_time(lambda: reference_positions(skel, ch, range(nf)), 1) * ch.shape[0] / nf
        tracemalloc.start()
        s2, _ = read_asf(asf)
        c2, _ = read_amc(amc, s2)
        r = forward_kinematics(s2, c2)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        out = c2.nbytes + r.positions.nbytes + r.rotations.nbytes + r.starts.nbytes
        total, n_total = parse + fk, n_parse + n_fk
        print(f"{Path(amc_rel).stem:12s} {ch.shape[0]:6d} {parse*1e3:9.1f} {fk*1e3:8.1f} {total*1e3:9.1f} | "
              f"{n_parse*1e3:11.0f} {n_fk*1e3:9.0f} {n_total*1e3:9.0f} {n_total/total:6.0f}x | "
              f"{peak/2**20:7.1f} {out/2**20:6.1f} {peak/out:5.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
