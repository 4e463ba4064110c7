"""Foot-plant detection speed on cmu/01/01_01 (2751 frames; target 20 ms).

    python benchmarks/bench_footplants.py [ASF AMC]

Prints the median time of repeated runs of:

1. ``detect_footplants(motion, "threshold")`` with the motion's forward kinematics already
   cached (the case of ``load``, which has computed FK for display) -- the target case;
2. the same from a fresh Motion (FK included);
3. ``detect_footplants(motion, "knee")`` (on 01_01 it finds no clear stride and stops
   early with KneeNotApplicable: timed all the same) and on 07_01 for a cyclic walk;
4. a naive per-frame Python reference of the threshold method (the same steps -- smoothing,
   speeds, heights above the fitted ground, marks, the window clean-up with its
   displacement check, the runs -- written
   as loops over frames, given the same ground plane) and the ratio; the reference's
   result is checked to be identical to the vectorised one.

Without ../shared/data the 01_01 clip is replaced by assets/137_16 (1532 frames).
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mocapviewer as mv  # noqa: E402
from mocapviewer.analysis import footplants as fp  # noqa: E402

TARGET_MS = 20.0


sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import median_seconds  # noqa: E402


def timeit(fn, repeat=15, warm=2):
    return median_seconds(fn, repeat, warm) * 1000.0


# ------------------------------------------------------------------ naive reference
def _gauss_kernel(sigma):
    r = int(4.0 * sigma + 0.5)
    k = [math.exp(-0.5 * (i / sigma) ** 2) for i in range(-r, r + 1)]
    s = sum(k)
    return [x / s for x in k], r


def naive_threshold(motion, params=fp.DEFAULT_PARAMS):
    """The threshold method frame by frame in plain Python (reference for speed and results)."""
    sig_v = fp.signals(motion, params)  # only for the fitted ground plane and the scaled thresholds
    sp, (b, c), levels = sig_v.scaled, sig_v.slope, sig_v.levels
    pts = fp.foot_points(motion)
    mpu, fps = motion.skeleton.metres_per_unit, motion.fps
    n = motion.n_frames
    pts_m = {p: [[v * mpu for v in row] for row in pts[p].tolist()] for p in fp.FOOT_PARTS}
    kern, r = _gauss_kernel(sp.smooth)
    sm, height, speed, vspeed = {}, {}, {}, {}
    for p in fp.FOOT_PARTS:
        x = pts[p].tolist()
        out = []
        for f in range(n):
            acc = [0.0, 0.0, 0.0]
            for k, w in enumerate(kern):
                g = f + k - r
                g = 0 if g < 0 else (n - 1 if g >= n else g)  # mode="nearest"
                for d in range(3):
                    acc[d] += w * x[g][d]
            out.append(acc)
        sm[p] = out
        hs, vs, vys = [], [], []
        for f in range(n):
            q = out[f]
            hs.append((q[1] - levels[p] - b * q[0] - c * q[2]) * mpu)
            if f == 0:
                dv = [out[1][d] - out[0][d] for d in range(3)]
            elif f == n - 1:
                dv = [out[f][d] - out[f - 1][d] for d in range(3)]
            else:
                dv = [(out[f + 1][d] - out[f - 1][d]) / 2.0 for d in range(3)]
            vs.append(math.sqrt(sum(v * v for v in dv)) * fps * mpu)
            vys.append(dv[1] * fps * mpu)
        height[p], speed[p], vspeed[p] = hs, vs, vys
    result = {}
    for p in fp.FOOT_PARTS:
        h_thr, v_thr = fp.part_thresholds(sp, p)
        other = "right" if p.startswith("left") else "left"
        marks = []
        for f in range(n):
            vo = min(speed[f"{other}_heel"][f], speed[f"{other}_toe"][f])
            low = height[p][f] < h_thr
            ok = low and speed[p][f] < v_thr
            if not ok and sp.relative > 0:
                ok = (low and speed[p][f] < sp.relative_cap * v_thr and speed[p][f] < sp.relative * vo
                      and abs(vspeed[p][f]) < sp.relative_vy)
            marks.append(ok)
        # window fraction (uniform filter, mode="nearest")
        w = sp.window
        lo_off = w // 2
        frac = []
        for f in range(n):
            cnt = 0
            for k in range(w):
                g = f + k - lo_off
                g = 0 if g < 0 else (n - 1 if g >= n else g)
                cnt += marks[g]
            frac.append(cnt / w)
        filled = list(marks)
        f = 0
        while f < n:
            if not marks[f]:
                g = f
                while g < n and not marks[g]:
                    g += 1
                # gap f..g-1
                moved = math.dist(pts_m[p][g], pts_m[p][f - 1]) if 0 < f and g < n else 0.0
                if (f > 0 and g < n and g - f <= sp.max_gap and moved <= sp.max_gap_move
                        and all(frac[k] >= sp.window_ratio - 1e-9 for k in range(f, g))):
                    for k in range(f, g):
                        filled[k] = True
                f = g
            else:
                f += 1
        ivs = []
        f = 0
        while f < n:
            if filled[f]:
                g = f
                while g + 1 < n and filled[g + 1]:
                    g += 1
                if g - f + 1 >= sp.min_length or ((f == 0 or g == n - 1) and g - f + 1 >= sp.edge_min):
                    ivs.append([f, g])
                f = g + 1
            else:
                f += 1
        if params.refine:
            xz = [[q[0], q[2]] for q in sm[p]]
            vh = []
            for f in range(n):
                a, b = (0, 1) if f == 0 else ((f - 1, f) if f == n - 1 else (f - 1, f + 1))
                div = 1.0 if f in (0, n - 1) else 2.0
                vh.append(math.hypot(xz[b][0] - xz[a][0], xz[b][1] - xz[a][1]) / div * fps * mpu)
            ivs = naive_refine(ivs, height[p], vh, vspeed[p], p, sp, params, n, fps)
        result[p] = ivs
    return result


def _step_level(h, s, e, hold, front):
    """The lowest height held for ``hold`` consecutive frames in the first ``front`` of [s, e]."""
    seg = h[s:e + 1]
    seg = seg[:max(hold, int(round(len(seg) * front)))]
    w = max(1, min(hold, len(seg)))
    return min(max(seg[i:i + w]) for i in range(len(seg) - w + 1))


def _held_still(seg, hold, tol):
    """Whether the window of ``hold`` frames with the lowest maximum spans at most ``tol``."""
    w = max(1, min(hold, len(seg)))
    best = None
    for i in range(len(seg) - w + 1):
        win = seg[i:i + w]
        if best is None or max(win) < max(best):
            best = win
    return max(best) - min(best) <= tol


def _median(v):
    v = sorted(v)
    k = len(v)
    return v[k // 2] if k % 2 else 0.5 * (v[k // 2 - 1] + v[k // 2])


def _closing(raw, open_start, open_end):
    """Binary closing with a 3-frame structure; beyond the ends True only where open."""
    pad = [open_start] * 2 + raw + [open_end] * 2
    m = len(pad)
    dil = [(pad[i - 1] or pad[i] or pad[i + 1]) if 0 < i < m - 1 else pad[i] for i in range(m)]
    ero = [(dil[i - 1] and dil[i] and dil[i + 1]) if 0 < i < m - 1 else dil[i] for i in range(m)]
    return ero[2:-2]


def _bridge_rocking(d, slow, max_len):
    """Interior breaks of at most max_len frames, slow throughout, closed."""
    d = list(d)
    i, m = 0, len(d)
    while i < m:
        if d[i]:
            i += 1
            continue
        j = i
        while j < m and not d[j]:
            j += 1
        if i > 0 and j < m and j - i <= max_len and all(slow[i:j]):
            for k in range(i, j):
                d[k] = True
        i = j
    return d


def _refine_once(ivs, h, vh, vy, part, sp, params, n, fps):
    """refine_bounds frame by frame in plain Python."""
    scale = sp.size
    lift = params.lift * scale
    vmax = (params.refine_heel_speed if part.endswith("heel") else params.refine_toe_speed) * math.sqrt(scale)
    reach = max(1, int(round(params.refine_reach * fps)))
    trim = max(1, int(round(params.refine_trim * fps)))
    hold = max(2, int(round(fp.LEVEL_HOLD_S * fps)))
    levels = [_step_level(h, s, e, hold, fp.LEVEL_FRONT) for s, e in ivs]
    inner = [lv for (s, e), lv in zip(ivs, levels) if s > 0 and e < n - 1]
    out = [False] * n
    for (s, e), level in zip(ivs, levels):
        lo, hi = max(0, s - reach), min(n - 1, e + reach)
        if (s == 0 or e == n - 1) and e - s + 1 < fps * fp.EDGE_LEVEL_S \
                and not _held_still(h[s:e + 1], hold, 0.5 * lift) \
                and not (inner and min(h[s:e + 1]) <= _median(inner) + lift):
            continue

        def down(lv):
            d = _closing([h[f] <= lv + lift and vh[f] <= vmax for f in range(lo, hi + 1)], lo == 0, hi == n - 1)
            if fp.ROCK_S > 0:
                d = _bridge_rocking(d, [vh[f] <= vmax and h[f] <= lv + fp.ROCK_LIFTS * lift for f in range(lo, hi + 1)],
                                    max(1, int(round(fp.ROCK_S * fps))))
            return d
        ok = ok_a = ok_b = down(level)
        if e - s + 1 > 4 * trim:
            ok_a = down(_step_level(h, s, s + 2 * trim, hold, fp.LEVEL_FRONT))
            ok_b = down(_step_level(h, e - 2 * trim, e, hold, fp.LEVEL_FRONT))
        ka, kb = min(e, s + trim) - lo, max(s, e - trim) - lo
        if ka >= kb or not ok_a[ka] or not ok_b[kb]:
            ok_a = ok_b = ok
            best, core = None, s
            for f in range(s, e + 1):
                key = vh[f] + (1e3 if h[f] > level + lift else 0.0)
                if best is None or key < best:
                    best, core = key, f
            ka = kb = core - lo
            if not ok[ka]:
                for f in range(s, e + 1):
                    out[f] = True
                continue
        a = 0
        for i in range(ka, -1, -1):
            if not ok_a[i]:
                a = i + 1
                break
        b = len(ok) - 1
        for i in range(kb, len(ok)):
            if not ok_b[i]:
                b = i - 1
                break
        if params.settle_speed > 0:
            last_fast = None
            for i in range(0, a + 1):
                if vy[lo + i] < -params.settle_speed * math.sqrt(scale):
                    last_fast = i
            if last_fast is not None:
                f_end = last_fast + 1
                if f_end < a and h[lo + f_end] <= level + params.settle_height * scale and \
                        all(vh[lo + i] <= vmax for i in range(f_end, a)):
                    a = f_end
        for f in range(lo + a, lo + b + 1):
            out[f] = True
    return out


def _runs_of(flags):
    res, f, n = [], 0, len(flags)
    while f < n:
        if flags[f]:
            g = f
            while g + 1 < n and flags[g + 1]:
                g += 1
            res.append([f, g])
            f = g + 1
        else:
            f += 1
    return res


def naive_refine(ivs, h, vh, vy, part, sp, params, n, fps):
    """_refined for one part: REFINE_PASSES passes, then the short runs dropped."""
    for _ in range(fp.REFINE_PASSES):
        ivs = _runs_of(_refine_once(ivs, h, vh, vy, part, sp, params, n, fps))
    return [[f, g] for f, g in ivs
            if g - f + 1 >= sp.min_length or ((f == 0 or g == n - 1) and g - f + 1 >= sp.edge_min)]


def main(argv):
    if len(argv) == 2:
        asf, amc = argv
    else:
        shared = ROOT.parent / "shared" / "data" / "cmu" / "01"
        if (shared / "01_01.amc").exists():
            asf, amc = shared / "01.asf", shared / "01_01.amc"
        else:
            asf, amc = ROOT / "assets" / "137.asf", ROOT / "assets" / "137_16.amc"
            print("(../shared/data absent: using assets/137_16 instead of 01_01)")
    m = mv.load(asf, amc)
    m.fk()
    n = m.n_frames
    print(f"{Path(amc).name}: {n} frames")

    t_thr = timeit(lambda: fp.detect_footplants(m, "threshold"))

    def cold():
        fp.detect_footplants(mv.core.motion.Motion(m.skeleton, m.channels, fps=m.fps), "threshold")
    t_cold = timeit(cold, repeat=7)

    def knee(mm):
        try:
            fp.detect_footplants(mm, "knee")
        except fp.KneeNotApplicable:
            pass
    t_knee = timeit(lambda: knee(m))
    walk = mv.load(ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc")
    walk.fk()
    t_knee_walk = timeit(lambda: knee(walk))

    t0 = time.perf_counter()
    ref = naive_threshold(m)
    t_naive = (time.perf_counter() - t0) * 1000.0
    vec = fp.detect_footplants(m, "threshold")
    same = all(ref[p] == vec[p] for p in fp.FOOT_PARTS)

    print(f"threshold, FK cached      {t_thr:8.2f} ms   target {TARGET_MS:.0f} ms   "
          f"{'OK' if t_thr <= TARGET_MS else 'OVER'}")
    print(f"threshold, FK included    {t_cold:8.2f} ms")
    print(f"knee, same motion         {t_knee:8.2f} ms   (01_01 is no cyclic gait: stops early)")
    print(f"knee on 07_01 (316 fr.)   {t_knee_walk:8.2f} ms")
    print(f"naive per-frame Python    {t_naive:8.1f} ms   ratio {t_naive / t_thr:6.0f}x   "
          f"same result: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
