"""Path editing speed: dragging a control point on a 1000-frame walk.

    python benchmarks/bench_path.py [--repeat N]

Walk: the first 1000 frames of CMU 137_29 (normal walk, ../shared/data) when present, else
16_11 (tests/data, veering walk, 534 frames) resampled to 1000 frames.  Foot plants from the
detection, the path fit and the one-off repair of capture glitches near the plants are done
once (not timed: they happen on ``root_path``).

Timed, median over N drags (each to a new position of the middle control point, 0.5 to
1.0 m sideways), wall clock and process CPU time (the machine is shared):
  * rebuild: ``edit_path`` (arc-length map, new root, root yaw about the vertical);
  * clean-up: ``footskate_cleanup`` (targets, root placement, leg IK, blending, write-back);
  * FK: forward kinematics of the result (what the viewer draws);
  * total (target: within 30 ms, so dragging stays live).
Naive reference: the same leg IK called frame by frame (one-frame arrays, same iterations)
and the root rebuild with one scipy Rotation per frame, on the first 100 frames, scaled to
1000; the ratio naive / vectorized and the largest difference of the knee angles they give.
Also prints the planted feet's slide before and after the clean-up.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mocapviewer as mv  # noqa: E402
from mocapviewer.analysis.footplants import detect_footplants  # noqa: E402
from mocapviewer.editing import ik  # noqa: E402
from mocapviewer.editing import path as P  # noqa: E402
from mocapviewer.editing.footskate import foot_slides, footskate_cleanup, repair_glitches  # noqa: E402


def load_walk():
    shared = ROOT.parent / "shared" / "data" / "cmu" / "137"
    if (shared / "137_29.amc").exists():
        w = mv.load(shared / "137.asf", shared / "137_29.amc")
        return w.with_channels(w.channels[:1000], name="137_29[:1000]")
    w = mv.load(ROOT / "tests" / "data" / "16.asf", ROOT / "tests" / "data" / "16_11.amc")
    return P.resample_motion(w, np.linspace(0, w.n_frames - 1, 1000)).with_channels(
        P.resample_motion(w, np.linspace(0, w.n_frames - 1, 1000)).channels, name="16_11 resampled to 1000")


def sideways(curve, index, metres, mpu):
    d = curve(curve.control_frames()[index:index + 1], 1)[0]
    n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
    return curve.moved(index, curve.ctrl[index] + n * metres / mpu)


def naive_ik(motion, plants, frames=100):
    """Frame-by-frame leg IK (the same solver, one-frame arrays) for the first frames."""
    sk = motion.skeleton
    fk = motion.fk()
    out = []
    t0 = time.perf_counter()
    for c in ik.leg_chains(motion):
        for f in range(frames):
            hipR = fk.rotations[f:f + 1, c.hip]
            Lf = hipR[0].T @ fk.rotations[f, c.femur]
            T = fk.positions[f:f + 1, c.tibia] + np.array([[0.3, -0.2, 0.4]])
            s = ik.solve_leg(sk, c, hipR, fk.starts[f:f + 1, c.femur], Lf[None],
                             motion.channels[f:f + 1, c.knee_col], T, 0.0)
            out.append(s.knee[0])
    t = time.perf_counter() - t0
    # the vectorized call on the same frames, for the comparison
    t1 = time.perf_counter()
    vec = []
    for c in ik.leg_chains(motion):
        hipR = fk.rotations[:frames, c.hip]
        Lf = np.matmul(np.transpose(hipR, (0, 2, 1)), fk.rotations[:frames, c.femur])
        T = fk.positions[:frames, c.tibia] + np.array([[0.3, -0.2, 0.4]])
        vec.append(ik.solve_leg(sk, c, hipR, fk.starts[:frames, c.femur], Lf, motion.channels[:frames, c.knee_col],
                                T, 0.0).knee)
    tv = time.perf_counter() - t1
    return t, tv, float(np.abs(np.array(out) - np.concatenate(vec)).max())


def naive_rebuild(motion, old, new, frames=100):
    """The root rebuild frame by frame with scipy Rotation (what a per-pose loop would do)."""
    sk = motion.skeleton
    e = P.edit_path(motion, old, new)  # for the arc-length map and the heading change
    root = sk.joints[0]
    cols = [sk.channel_index("root", "r" + a) for a in root.rotation_order]
    out = np.array(motion.channels[:frames])
    t0 = time.perf_counter()
    for f in range(frames):
        R = Rotation.from_euler(root.rotation_order, motion.channels[f, cols], degrees=True)
        Ry = Rotation.from_rotvec([0.0, e.dtheta[f], 0.0])
        C = Rotation.from_matrix(sk.C[0])
        out[f, cols] = (C.inv() * (Ry * (C * R * C.inv())) * C).as_euler(root.rotation_order, degrees=True)
    t = time.perf_counter() - t0
    diff = np.abs(((out[:, cols] - e.motion.channels[:frames, cols]) + 180) % 360 - 180).max()
    return t, float(diff)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    a = ap.parse_args(argv)
    walk = load_walk()
    mpu = walk.skeleton.metres_per_unit
    plants = detect_footplants(walk)
    curve = P.fit_path(walk)
    base, _ = repair_glitches(walk, plants)
    mid = curve.n_ctrl // 2
    print(f"walk: {walk.name}, {walk.n_frames} frames, path {curve.n_ctrl} control points")
    rows = {"rebuild": [], "cleanup": [], "fk": [], "total": []}
    cpu = []
    offs = np.linspace(0.5, 1.0, a.repeat + 1)
    last = None
    for k, off in enumerate(offs):
        new = sideways(curve, mid, off, mpu)
        c0 = time.process_time()
        t0 = time.perf_counter()
        e = P.edit_path(base, curve, new)
        t1 = time.perf_counter()
        r = footskate_cleanup(e.motion, plants, repair=False)
        t2 = time.perf_counter()
        r.motion.fk()
        t3 = time.perf_counter()
        c1 = time.process_time()
        if k == 0:
            continue  # warm-up
        rows["rebuild"].append(t1 - t0)
        rows["cleanup"].append(t2 - t1)
        rows["fk"].append(t3 - t2)
        rows["total"].append(t3 - t0)
        cpu.append(c1 - c0)
        last = (e, r)
    med = {k: statistics.median(v) * 1000 for k, v in rows.items()}
    print(f"drag (median of {a.repeat}): rebuild {med['rebuild']:.1f} ms, clean-up {med['cleanup']:.1f} ms, "
          f"FK {med['fk']:.1f} ms, total {med['total']:.1f} ms wall / {statistics.median(cpu) * 1000:.1f} ms CPU "
          f"(target 30 ms: {'met' if med['total'] <= 30 else 'NOT met'})")
    e, r = last
    before = foot_slides(e.motion, plants)
    after = foot_slides(r.motion, plants)
    print("slide within plants, worst per part (mm) before -> after: " + ", ".join(
        f"{p} {1000 * max(before[p] or [0]):.1f} -> {1000 * max(after[p] or [0]):.2f}" for p in before))
    print(f"root adjustment up to {r.report['root_offset_max_m'] * 100:.1f} cm; legs {r.report['legs']}")
    tn, tv, dk = naive_ik(walk, plants)
    print(f"naive leg IK frame by frame: {tn * 10 * 1000:.1f} ms per 1000 frames and leg pair "
          f"(vectorized {tv * 10 * 1000:.2f} ms): ratio {tn / tv:.0f}x; knee difference {dk:.2e} deg")
    tr, dr = naive_rebuild(walk, curve, sideways(curve, mid, 1.0, mpu))
    print(f"naive root rebuild (scipy Rotation per frame): {tr * 10 * 1000:.1f} ms per 1000 frames vs "
          f"{med['rebuild']:.1f} ms for the whole vectorized rebuild: ratio {tr * 10 * 1000 / med['rebuild']:.0f}x; "
          f"root angle difference {dr:.1e} deg")


if __name__ == "__main__":
    main()
