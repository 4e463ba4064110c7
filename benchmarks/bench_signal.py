"""Signal-editing speed: multiresolution bands of a 3000-frame motion and one slider step.

    python benchmarks/bench_signal.py

Prints, for each case, the median time of repeated runs, the target, and the ratio to a
naive reference:

1. bands of all DOFs of a 3000-frame motion (target 50 ms); naive = ``ndimage.convolve1d``
   with the explicitly dilated kernels (up to 4097 taps at the top level).
2. one band-gain change on one joint plus the FK of the frame shown (target 5 ms): the
   ``apply_signal`` path the ``band_gain`` command uses (cached bands of the original, only
   the edited channels recomputed) + forward kinematics of the current frame; naive =
   decompose and rebuild every channel and run FK over all frames.  The full console command
   (undo snapshot, store notification, new Motion) is timed too.
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mocapviewer as mv  # noqa: E402
from mocapviewer.console import Context, execute  # noqa: E402
from mocapviewer.core.kinematics import forward_kinematics  # noqa: E402
from mocapviewer.editing import signal as sig  # noqa: E402
from mocapviewer.store import MotionStore  # noqa: E402


sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import median_seconds  # noqa: E402


def timeit(fn, repeat=15, warm=2):
    return median_seconds(fn, repeat, warm)


def motion_3000():
    amc = ROOT / "tests" / "data" / "137_33.amc"
    m = mv.load(ROOT / "assets" / "137.asf", amc)
    return m.with_channels(m.channels[:3000])


def main():
    m = motion_3000()
    F, C = m.channels.shape
    print(f"motion: {m.name} cut to {F} frames, {C} channels, {sig.n_bands(F)} bands")

    t_fast = timeit(lambda: sig.bands(m.channels))
    t_naive = timeit(lambda: sig.bands_reference(m.channels), repeat=3, warm=1)
    assert np.abs(sig.bands(m.channels) - sig.bands_reference(m.channels)).max() < 1e-9
    print(f"bands of all DOFs:      {t_fast * 1e3:8.2f} ms (target 50 ms)   naive ndimage {t_naive * 1e3:8.1f} ms"
          f"   ratio x{t_naive / t_fast:.1f}")

    sig.original_bands(m)  # the cache a loaded motion gets on its first band edit
    nb = sig.n_bands(F)
    frame = 1500
    state = sig.empty_state()
    g = [1.0] * nb

    def slider_step(value=[1.0]):
        value[0] = 3.0 - value[0]  # alternate 1 <-> 2 like a drag
        gg = list(g)
        gg[6] = value[0]
        state["bands"] = {f"lowerback.{d}": gg for d in ("rx", "ry", "rz")}
        edited, _ = sig.apply_signal(m, state)
        forward_kinematics(m.skeleton, edited.channels[frame:frame + 1])

    def naive_step():
        b = sig.bands(m.channels)
        gains = np.ones((nb, C))
        gains[6, m.skeleton.channel_index("lowerback", "ry")] = 2.0
        ch = sig.reconstruct(b, gains)
        forward_kinematics(m.skeleton, ch)

    t_step = timeit(slider_step, repeat=40)
    t_nstep = timeit(naive_step, repeat=5, warm=1)
    print(f"band gain + FK 1 frame: {t_step * 1e3:8.2f} ms (target 5 ms)    naive all-channels+all-frames "
          f"{t_nstep * 1e3:8.1f} ms   ratio x{t_nstep / t_step:.1f}")

    ctx = Context(MotionStore())
    ctx.store.add_motion(m, "m")
    sig.original_bands(ctx.store.get("m").original)
    flip = [1.0]

    def command_step():
        flip[0] = 3.0 - flip[0]
        execute(ctx, f"band_gain m lowerback 6 {flip[0]}")
        forward_kinematics(m.skeleton, ctx.store.get("m").motion.channels[frame:frame + 1])

    t_cmd = timeit(command_step, repeat=40)
    print(f"band_gain command + FK: {t_cmd * 1e3:8.2f} ms (undo snapshot and store notification included)")
    ok = t_fast < 0.050 and t_step < 0.005
    print("targets met" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
