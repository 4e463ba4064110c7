"""Footskate acceptance report (issue 7): bent paths of 07_01, 35_01 and 16_11, measured on the
SAVED AMC.

    python benchmarks/report_footskate.py

Per motion (committed files: assets/, tests/data/) and bend (the middle control point moved
0.5 m and 1.0 m sideways, duration mode, detected plants), the edited motion is written with
``write_amc`` and read back, and from the file it prints: the worst slide of a planted heel or
toe without and with the clean-up (mm, limit 2 after), the worst bone-length change (limit
3 %), the worst joint angle-step ratio against the original (limit 1.5), the refit of the
edited path from the saved root (cm, limit 2) and the root translation of the clean-up.
Then the unchanged path on the raw capture: the largest channel change and how far the root
was lowered.  tests/test_footskate.py asserts the limits; this prints the figures of
docs/path.md.
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import make_lsq_spline

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mocapviewer as mv  # noqa: E402
from mocapviewer.analysis.footplants import detect_footplants  # noqa: E402
from mocapviewer.core.kinematics import local_rotations  # noqa: E402
from mocapviewer.editing import path as P  # noqa: E402
from mocapviewer.editing.footskate import foot_slides, footskate_cleanup, repair_glitches  # noqa: E402
from mocapviewer.io.amc import write_amc  # noqa: E402

CASES = {
    "07_01": (ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc"),
    "35_01": (ROOT / "tests" / "data" / "35.asf", ROOT / "tests" / "data" / "35_01.amc"),
    "16_11": (ROOT / "tests" / "data" / "16.asf", ROOT / "tests" / "data" / "16_11.amc"),
}


def angle_steps(m):
    """Per joint the largest frame-to-frame change of its local rotation (degrees)."""
    L = local_rotations(m.skeleton, m.channels)
    R = np.einsum("fjik,fjil->fjkl", L[:-1], L[1:])
    return np.degrees(np.arccos(np.clip((np.trace(R, axis1=2, axis2=3) - 1) / 2, -1, 1))).max(axis=0)


def bone_lengths(m):
    fk = m.fk()
    return np.linalg.norm(fk.positions - fk.starts, axis=2)


def saved(asf, motion, folder):
    p = Path(folder) / "out.amc"
    write_amc(motion.skeleton, motion.channels, p)
    return mv.load(str(asf), str(p))


def worst(slides):
    return max(max(v) for v in slides.values() if v) * 1000.0


def main() -> int:
    print("| motion | bend | slide before (mm) | slide after (mm) | bone length change (%) "
          "| angle-step ratio (joint) | path refit (cm) | root moved (cm) |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, (asf, amc) in CASES.items():
            m = mv.load(str(asf), str(amc))
            fp = detect_footplants(m)
            mpu = m.skeleton.metres_per_unit
            c = P.fit_path(m)
            for metres in (0.5, 1.0):
                i = c.n_ctrl // 2
                d = c(c.control_frames()[i:i + 1], 1)[0]
                n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
                new = c.moved(i, c.ctrl[i] + n * metres / mpu)
                e = P.edit_path(m, c, new)
                r = footskate_cleanup(e.motion, fp)
                before = worst(foot_slides(saved(asf, e.motion, tmp), fp))
                back = saved(asf, r.motion, tmp)
                after = worst(foot_slides(back, fp))
                L0, L1 = bone_lengths(m), bone_lengths(back)
                ok = L0 > 1e-9
                dl = float(np.abs(L1[ok] - L0[ok]).max() / L0[ok].min() * 100)
                s0, s1 = angle_steps(m), angle_steps(back)
                ratio = s1 / np.maximum(s0, 1e-9)
                j = int(np.argmax(ratio))
                sp = make_lsq_spline(e.path_u, P.root_xz(back), new.knots, 3)
                u = np.linspace(0, new.u_max, 800)
                refit = np.linalg.norm(sp(u) - new(u), axis=1).max() * mpu * 100
                moved = np.linalg.norm(r.root_offset, axis=1).max() * mpu * 100
                print(f"| {name} | {metres} m | {before:.1f} | {after:.2f} | {dl:.2g} | "
                      f"{ratio[j]:.2f} ({m.skeleton.joint_names[j]}) | {refit:.2f} | {moved:.1f} |")
        print()
        print("Unchanged path on the raw capture (vs the glitch-repaired base):")
        print("| motion | largest rotation change (channel) | median leg change (deg) | root lowered (cm) |")
        print("|---|---|---|---|")
        for name, (asf, amc) in CASES.items():
            m = mv.load(str(asf), str(amc))
            fp = detect_footplants(m)
            base, _ = repair_glitches(m, fp)
            c = P.fit_path(base)
            out = footskate_cleanup(P.edit_path(base, c, c).motion, fp).motion
            sk = m.skeleton
            rot = [k for k, (_, dof) in enumerate(sk.channel_names) if dof in ("rx", "ry", "rz")]
            d = np.abs(out.channels - base.channels)
            k = rot[int(np.argmax(d[:, rot].max(axis=0)))]
            legs = [sk.channel_index(jn, dof) for jn in ("lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot")
                    for dof in sk.joints[sk.index(jn)].dofs]
            ty = sk.channel_index(sk.joints[0].name, "ty")
            drop = (base.channels[:, ty] - out.channels[:, ty]).max() * sk.metres_per_unit * 100
            print(f"| {name} | {d[:, k].max():.1f} deg ({'.'.join(sk.channel_names[k])}) | "
                  f"{np.median(d[:, legs]):.2f} | {drop:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
