"""Motion blending speed: averaging a style, blending it into a walk, the ratio slider.

    python benchmarks/bench_blend.py [--repeat N]

Style: 1000 frames of CMU 137_16 (drunk walk, assets/) from frame 300, with its strike frames.
Walk: 1000 frames of CMU 137_29 (normal walk, ../shared/data) when present, else 07_01
(assets/) with its cycle repeated to 1000 frames; its stances from the foot-plant detection
(not timed: the blend assumes known stances).

Prints the median over N runs of
  * average: ``average_motion`` of the style;
  * blend: ``BlendPlan`` (style track, heading frames, step ratios) + ``channels(0.5)``;
  * average + blend (target: within 100 ms);
  * slider: ``channels(r)`` for a new ratio on a prepared plan + forward kinematics of the
    result (the exact result), and ``preview(r)`` (FK straight from the blended rotations,
    what the Blend panel draws on every slider move; target: within 30 ms);
  * the foot-skate clean-up after the blend, when its module is there (reported, not part of
    the targets: the thesis runs it once, on apply);
and a naive reference (per frame and joint: scipy Rotation from Euler, Slerp, back to Euler),
timed on the first 100 frames of the same blend and scaled to 1000, with the ratio naive /
vectorized and the largest channel difference between the two (they must agree).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mocapviewer as mv  # noqa: E402
from mocapviewer.core.kinematics import forward_kinematics  # noqa: E402
from mocapviewer.editing import averaging as A  # noqa: E402
from mocapviewer.editing import blend as B  # noqa: E402

S16 = {"left": [376, 512, 621, 702, 799, 927, 1109, 1264], "right": [328, 442, 575, 663, 748, 854, 1007, 1194]}


def load_inputs():
    d = mv.load(ROOT / "assets" / "137.asf", ROOT / "assets" / "137_16.amc")
    style = d.with_channels(d.channels[300:1300], name="137_16[300:1300]")
    s_strikes = {k: [f - 300 for f in v if 300 <= f < 1300] for k, v in S16.items()}
    shared = ROOT.parent / "shared" / "data" / "cmu" / "137"
    if (shared / "137_29.amc").exists():
        w = mv.load(shared / "137.asf", shared / "137_29.amc")
        walk = w.with_channels(w.channels[:1000], name="137_29[:1000]")
    else:
        w = mv.load(ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc")
        sk = w.skeleton
        tx, tz = sk.channel_index("root", "tx"), sk.channel_index("root", "tz")
        cyc = np.array(w.channels[63:195])
        adv = w.channels[195, [tx, tz]] - w.channels[63, [tx, tz]]
        reps = []
        for r in range(8):
            c = cyc.copy()
            c[:, [tx, tz]] += r * adv
            reps.append(c)
        walk = w.with_channels(np.concatenate(reps)[:1000], name="07_01 cycle x8")
    from mocapviewer.analysis.footplants import detect_footplants, stances
    fp = detect_footplants(walk)
    w_strikes = A.strikes_from_stances(stances(fp))
    return style, s_strikes, walk, w_strikes, fp


def naive_blend(walk, avg, ratio, phase, n_frames):
    """Per frame and joint: Euler -> Rotation, pick the averaged samples, Slerp, back to Euler."""
    skel = walk.skeleton
    out = np.array(walk.channels)
    cyc = (avg.left, avg.right)
    for f in range(n_frames):
        side = int(phase.side[f])
        c = cyc[side]
        x = phase.u[f] * c.n
        i0 = min(int(x), c.n - 1)
        t = x - i0
        for j, joint in enumerate(skel.joints):
            order = joint.rotation_order
            if not order or j == 0:
                continue
            cols = [int(skel.channel_offset[j] + joint.dofs.index("r" + a)) for a in order]
            Cm = Rotation.from_matrix(skel.C[j])
            L = Cm * Rotation.from_euler(order, walk.channels[f, cols], degrees=True) * Cm.inv()
            key = Rotation.from_quat([c.quats[i0, j], c.quats[i0 + 1, j]])
            target = Slerp([0, 1], key)([t])[0]
            res = Slerp([0, 1], Rotation.concatenate([L, target]))([ratio])[0]
            full = order + "".join(a for a in "xyz" if a not in order)
            ang = (Cm.inv() * res * Cm).as_euler(full, degrees=True)[:len(order)]
            out[f, cols] = ang
    return out


CPU = {}


def med(fn, n):
    """Median wall time (ms) over n runs; the median CPU time of the process is kept in CPU
    (less sensitive to other work on a shared machine)."""
    ts, cs = [], []
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    CPU[fn] = statistics.median(cs) * 1000.0
    return statistics.median(ts) * 1000.0


def cpu(fn) -> str:
    return f"(cpu {CPU.get(fn, float('nan')):.1f} ms)"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args(argv)
    style, s_strikes, walk, w_strikes, fp = load_inputs()
    print(f"style {style.name}: {style.n_frames} frames; walk {walk.name}: {walk.n_frames} frames")
    avg = A.average_motion(style, s_strikes)
    t_avg = med(lambda: A.average_motion(style, s_strikes), args.repeat)

    def do_blend():
        B.BlendPlan(walk, avg, "ALL", w_strikes).channels(0.5)

    t_blend = med(do_blend, args.repeat)

    def both():
        a = A.average_motion(style, s_strikes)
        B.BlendPlan(walk, a, "ALL", w_strikes).channels(0.5)

    t_both = med(both, args.repeat)
    plan = B.BlendPlan(walk, avg, "ALL", w_strikes)
    ratios = iter(np.linspace(0.05, 0.95, 10000))

    def slider():
        ch = plan.channels(float(next(ratios)))
        forward_kinematics(walk.skeleton, ch)

    t_slider = med(slider, args.repeat * 3)
    t_slider_ch = med(lambda: plan.channels(float(next(ratios))), args.repeat * 3)
    avg_fn = [k for k in CPU][0]
    print(f"average_motion            {t_avg:7.1f} ms   {cpu(avg_fn)}")
    print(f"blend (plan + channels)   {t_blend:7.1f} ms   {cpu(do_blend)}")
    print(f"average + blend           {t_both:7.1f} ms   {cpu(both)}   target 100 ms  "
          f"{'OK' if t_both <= 100 else 'OVER'}")
    print(f"slider: channels + FK     {t_slider:7.1f} ms   {cpu(slider)}   target  30 ms  "
          f"{'OK' if t_slider <= 30 else 'OVER'}   (channels alone {t_slider_ch:.1f} ms)")
    t_prev = med(lambda: plan.preview(float(next(ratios))), args.repeat * 3)
    print(f"slider preview (Blend panel: FK from the blended rotations) {t_prev:5.1f} ms   target 30 ms  "
          f"{'OK' if t_prev <= 30 else 'OVER'}")
    print("(wall times; a loaded shared machine can double them: compare the cpu figures)")
    try:
        import mocapviewer.editing.footskate  # noqa: F401  (is the clean-up there?)
        m = plan.motion_at(0.5)
        t_fs = med(lambda: B.footskate_cleanup(m, fp), max(1, args.repeat // 3))
        print(f"foot-skate clean-up       {t_fs:7.1f} ms   (on apply only)")

        def full():
            a = A.average_motion(style, s_strikes)
            B.blend(walk, a, "ALL", 0.5, w_strikes, footplants=fp)

        t_full = med(full, max(1, args.repeat // 3))
        print(f"average + blend + clean-up{t_full:7.1f} ms   (what blend_motion does after averaging)")
    except ImportError:
        print("foot-skate clean-up       not available")
    # naive reference, on the non-root joints of the same blend (same phase mapping); timed on
    # the first 100 frames and scaled to the walk's length (it is linear in the frames)
    nn = 100
    t0 = time.perf_counter()
    ref = naive_blend(walk, avg, 0.5, plan.phase, nn)
    t_naive = (time.perf_counter() - t0) * 1000.0 * walk.n_frames / nn
    # the same computation vectorized: the track without seam smoothing, non-root joints
    p0 = B.BlendPlan(walk, avg, "ALL", w_strikes, seam=0)
    ch = p0.channels(0.5)
    cols = [c for c in range(walk.skeleton.n_channels) if walk.skeleton.channel_names[c][0] != "root"]
    diff = np.abs(ch[:nn, cols] - ref[:nn, cols]).max()
    print(f"naive per-frame reference {t_naive:7.1f} ms   ratio naive / vectorized channels = "
          f"{t_naive / t_slider_ch:.0f}x   (max channel difference {diff:.2g} deg)")


if __name__ == "__main__":
    main()
