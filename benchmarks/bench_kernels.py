"""When the compiled kernels pay off: the costs behind ``core/_jit.py``'s choice.

    python benchmarks/bench_kernels.py [--runs 7]

In fresh processes (medians of ``--runs``): importing numba, numba's first dispatch of a
cached kernel (its runtime and LLVM start), and loading a further cached kernel.  In this
process (warm, medians): the numpy and the compiled paths per frame, for the AMC parser
(``_fast`` vs ``_fast_jit``) and FK, on 135_06 (``../shared/data``) or the bundled 137_16.
The frames to pay are the work after which a fresh process switches: (import + first
dispatch + load) / time saved per frame.  The constants in ``core/_jit.py`` are printed
beside the measured values.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import median_seconds  # noqa: E402
from mocapviewer.core import _jit  # noqa: E402
from mocapviewer.core import kinematics as K  # noqa: E402
from mocapviewer.io import amc as A  # noqa: E402
from mocapviewer.io.asf import read_asf  # noqa: E402
from mocapviewer.io.errors import read_text  # noqa: E402
from mocapviewer.io.loader import warm_up  # noqa: E402

SHARED = ROOT.parent / "shared" / "data" / "cmu"
LOAD = {"fk": "from mocapviewer.core import _fk_jit as k", "amc": "from mocapviewer.io import _amc_jit as k"}


def fresh(code: str, runs: int) -> float:
    """Median of a time (seconds) a fresh process prints."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = [float(subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True,
                                check=True).stdout.split()[-1]) for _ in range(runs)]
    return statistics.median(out)


def per_frame(asf, amc, repeat: int) -> dict:
    """Seconds per frame of the numpy and the compiled paths, warm, for parsing and FK."""
    skel, _ = read_asf(asf)
    data, _ = read_text(amc, decode=False)
    start = A._header(str(amc), data[:1 << 16].decode("latin-1"), skel)[0]
    ch = A._fast(data, start, skel, False)
    F = len(ch)
    out = {"frames": F}
    out["amc_numpy"] = median_seconds(lambda: A._fast(data, start, skel, False), repeat) / F
    out["amc_jit"] = median_seconds(lambda: A._fast_jit(data, start, skel, False), repeat) / F
    out["fk_numpy"] = median_seconds(lambda: K.forward_kinematics_numpy(skel, ch), repeat) / F
    os.environ["MOCAPVIEWER_JIT"] = "1"
    out["fk_jit"] = median_seconds(lambda: K.forward_kinematics(skel, ch), repeat) / F
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--repeat", type=int, default=15)
    a = ap.parse_args()
    warm_up()
    t_numba = fresh("import time, numpy; t = time.perf_counter(); import numba; print(time.perf_counter() - t)",
                    a.runs)
    first = fresh(f"import time, numba; {LOAD['amc']}; t = time.perf_counter(); k.ensure_loaded(); "
                  f"print(time.perf_counter() - t)", a.runs)
    second = fresh(f"import time, numba; {LOAD['amc']}; k.ensure_loaded(); {LOAD['fk']}; t = time.perf_counter(); "
                   f"k.ensure_loaded(); print(time.perf_counter() - t)", a.runs)
    if (SHARED / "135" / "135_06.amc").exists():
        asf, amc = SHARED / "135" / "135.asf", SHARED / "135" / "135_06.amc"
    else:
        asf, amc = ROOT / "assets" / "137.asf", ROOT / "assets" / "137_16.amc"
    pf = per_frame(asf, amc, a.repeat)
    first_dispatch = first - second
    print(f"{amc.name}, {pf['frames']} frames, {_jit.cores()} cores, load average {os.getloadavg()[0]:.1f}")
    print(f"{'':22s} {'measured':>10s} {'core/_jit.py':>12s}")
    print(f"{'import numba':22s} {t_numba:9.3f}s {_jit.IMPORT_S:11.3f}s")
    print(f"{'first dispatch':22s} {first_dispatch:9.3f}s {_jit.FIRST_DISPATCH_S:11.3f}s")
    print(f"{'a further kernel':22s} {second:9.3f}s {_jit.LOAD_S:11.3f}s")
    for k in ("amc", "fk"):
        saving = pf[f"{k}_numpy"] - pf[f"{k}_jit"]
        pay = (t_numba + first_dispatch + second) / saving if saving > 0 else float("inf")
        print(f"{k + ' saved per frame':22s} {saving * 1e6:8.2f}us {_jit.SAVED_PER_FRAME_S[k] * 1e6:10.2f}us"
              f"   (numpy {pf[f'{k}_numpy'] * 1e6:.2f} us, kernel {pf[f'{k}_jit'] * 1e6:.2f} us per frame)")
        print(f"{k + ' frames to pay':22s} {pay:10.0f} {_jit.frames_to_pay(k):12d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
