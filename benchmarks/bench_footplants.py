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
import statistics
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
    pts = fp.foot_points(motion, tips=True)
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
        result[p] = ivs
    if params.refine:
        for side in ("left", "right"):  # the toe tips, smoothed, against the ball's level
            p = f"{side}_tip"
            sm[p] = _smooth(pts[p].tolist(), kern, r)
            height[p] = [(q[1] - levels[f"{side}_toe"] - b * q[0] - c * q[2]) * mpu for q in sm[p]]
        for side, end in fp.toe_ends(motion).items():  # the toes bone's ends, the same way
            if end is not None:
                q = f"{side}_toes"
                sm[q] = _smooth(end.tolist(), kern, r)
                height[q] = [(v[1] - levels[f"{side}_toe"] - b * v[0] - c * v[2]) * mpu for v in sm[q]]
        sm["root"] = _smooth(motion.fk().positions[:, 0].tolist(), kern, r)  # the body's speed: a drag's bound
        hsp = {p: _hspeed(sm[p], fps, mpu) for p in sm}
        result = naive_read(result, height, vspeed, hsp, sm, sp, params, n, fps, mpu)
    return result


def _smooth(x, kern, r):
    n = len(x)
    out = []
    for f in range(n):
        acc = [0.0, 0.0, 0.0]
        for k, w in enumerate(kern):
            g = min(n - 1, max(0, f + k - r))
            for d in range(3):
                acc[d] += w * x[g][d]
        out.append(acc)
    return out


def _hspeed(sm_p, fps, mpu):
    """Horizontal speed (m/s) by central differences (one-sided at the ends)."""
    n = len(sm_p)
    out = []
    for f in range(n):
        a, b = (0, 1) if f == 0 else ((f - 1, f) if f == n - 1 else (f - 1, f + 1))
        div = 1.0 if f in (0, n - 1) else 2.0
        out.append(math.hypot(sm_p[b][0] - sm_p[a][0], sm_p[b][2] - sm_p[a][2]) / div * fps * mpu)
    return out


# ------------------------------------------------------------------ naive read_steps
def _win_max(h, j, w):
    return max(h[j:j + w])


def _level_at(h, s, e, hold, front, have_rmax):
    """(level, first frame of its hold): the lowest height held ``hold`` frames over the
    first ``front`` share of [s, e]."""
    k = min(e - s + 1, max(hold, int(round((e - s + 1) * front))))
    if k < hold or not have_rmax:
        return max(h[s:s + k]), s
    best, at = None, s
    for j in range(s, s + k - hold + 1):
        v = _win_max(h, j, hold)
        if best is None or v < best:
            best, at = v, j
    return best, at


def _rise_onset(x, lo, k, step):
    if k <= lo:
        return lo
    last = None
    for i in range(lo, k):
        if x[i + 1] - x[i] <= step:
            last = i
    return lo if last is None else last + 1


def _off_anchor(h, level, kl, hi, up_h, lift, clear, moving, n, rise_from=None, slides=None):
    base = level if rise_from is None else rise_from
    k = None
    for f in range(kl, hi + 1):
        if h[f] > base + up_h or (moving is not None and moving[f]):
            k = f
            break
    if clear and k is not None:
        return k
    end = k if k is not None else hi + 1
    last = kl
    for f in range(kl, end):
        if h[f] <= base + lift and not (slides is not None and slides[f]):
            last = f
    if last + 1 <= hi:
        return last + 1
    return None if hi == n - 1 else hi


def _early(h, a, kl, level, up, hold):
    """A clear lift between the strike and the level's frame: (level held since the strike,
    its frame, the lift's first frame) or None."""
    best, at = None, a
    for j in range(a, kl - hold + 1):
        v = _win_max(h, j, hold)
        if best is None or v < best:
            best, at = v, j
        f = j + hold
        if h[f] > max(best, level) + up:
            return best, at, f
    return None


def _strike(h, vy, level, lo, kl, c0, R, hs=None, body=None):
    if c0 == 0 and (vy[0] >= -R["rest_v"] or h[0] <= level + R["lift"]):
        return None
    down = [f for f in range(lo, kl + 1) if vy[f] < -R["fast"]] or \
        [f for f in range(lo, kl + 1) if vy[f] < -R["rest_v"]]
    ups = [f for f in range(lo, kl + 1) if h[f] > level + R["lift"]]
    j_up = ups[-1] + 1 if ups else lo
    cands = [f for f in range(j_up, kl + 1) if h[f] <= level + R["arrive"]][:1]
    if down:
        last = len(h) - 1
        for f in range(down[-1] + 1, kl + 1):
            if hs is None:  # the ball: it no longer sinks
                settled = h[f] - min(h[min(f + 1, last)], h[min(f + 2, last)]) <= 2 * R["rest"]
            else:  # the heel: it no longer slides faster than a planted heel and half the body
                settled = hs[f] <= R["heel_speed"] or hs[f] < fp.LANDING_SKID * body[f]
            if settled and h[f] <= level + R["lift"]:
                cands.append(f)
                break
    return min(cands) if cands else kl


def _toe_off(side, bo, hi, tip_level, H, HS, SM, R, n, fps, mpu, slide, cut=False):
    ball, tip = SM[f"{side}_toe"], SM[f"{side}_tip"]
    fwd = [tip[bo][d] - ball[bo][d] for d in range(3)]
    toe_len = math.sqrt(sum(v * v for v in fwd))
    fwd[1] = 0.0
    nf = math.sqrt(sum(v * v for v in fwd))
    ends = []
    if nf > 1e-9:
        t0 = [ball[bo][d] + fwd[d] * toe_len / nf for d in range(3)]
        ex = [(math.dist(ball[f], t0) - toe_len) * mpu for f in range(bo, hi + 1)]
        away = next((i for i, v in enumerate(ex) if v > R["lift"]), None)
        ends.append(None if away is None else bo + _rise_onset(ex, 0, away, R["rest"]))
    ht = H[f"{side}_tip"]
    # the tip of toes bent up at the lifted ball (under its level, the ball above): not sliding
    hb = H[f"{side}_toe"]
    mov = [v > slide and not (h < tip_level - R["lift"] and b > tip_level) for v, h, b in zip(HS[f"{side}_tip"], ht, hb)]
    k = _off_anchor(ht, tip_level, bo, hi, R["up_toe"], R["lift"], False, mov, n)
    ends.append(None if k is None else max(bo, min(_rise_onset(ht, bo, k, R["rest"]), k - 1)))
    # toes bent at the ball to the floor: the meeting point stays put, the heel above the ball
    L = toe_len * mpu
    meet, gone = [], None
    for f in range(bo, hi + 1):
        hx, hz = tip[f][0] - ball[f][0], tip[f][2] - ball[f][2]
        nh = max(math.hypot(hx, hz), 1e-12)
        drop = H[f"{side}_toe"][f] - tip_level
        reach = math.sqrt(max(0.0, L * L - drop * drop))
        meet.append((ball[f][0] * mpu + hx / nh * reach, ball[f][2] * mpu + hz / nh * reach))
        if f > bo:
            v = math.dist(meet[-1], meet[-2]) * fps
            tilt = H[f"{side}_heel"][f] - H[f"{side}_toe"][f]
            if drop > L or v > slide or tilt <= 0:
                gone = f - 1
                break
    ends.append(gone if gone is not None else (None if hi == n - 1 else hi))
    found = [e for e in ends if e is not None]
    if len(found) < len(ends):  # one reading held up to the foot's next landing, another ended
        return max(found) if found and hi < n - 1 else (None if hi == n - 1 else hi)
    toes = H.get(f"{side}_toes")
    if toes is not None and not cut:  # the toes bone's end: its final rise, between the middle and latest reading
        low, k = math.inf, None
        for f in range(bo, hi + 1):
            low = min(low, toes[f])
            if toes[f] > low + R["toes_up"]:
                k = f - bo
                break
        if k is not None:
            r = bo + _rise_onset(toes[bo:hi + 1], 0, k, R["rest"])
            return min(max(r, sorted(ends)[(len(ends) - 1) // 2]), max(ends))
        slid = next((f for f in range(bo, hi + 1) if mov[f]), None)
        if slid is not None and slid > bo and nf > 1e-9:  # no rise (toes skimming the floor): reading 1
            ends[0] = min(ends[0], slid)  # ... not past the first frame the tip, held at ball off, slides
    return max(ends)


def naive_read(coarse, H, VY, HS, SM, sp, params, n, fps, mpu):
    """read_steps frame by frame in plain Python (the coarse intervals in, the read ones out)."""
    scale = sp.size
    lift = params.lift * scale
    rest_v = params.rest_speed * math.sqrt(scale)
    hold = max(2, int(round(fp.LEVEL_HOLD_S * fps)))
    R = {"arrive": params.arrive * scale, "lift": lift, "rest": rest_v / fps, "rest_v": rest_v,
         "fast": params.fast_speed * math.sqrt(scale), "heel_speed": sp.heel_speed, "up_heel": sp.heel_height, "up_toe": fp.BALL_UP_LIFTS * lift,
         "toes_up": fp.TOES_SWING_M * scale}
    reach = max(1, int(round(fp.STRIKE_REACH_S * fps)))
    land = max(hold, int(round(fp.LANDING_S * fps)))
    have = n >= hold
    out = {}
    for side in ("left", "right"):
        masks = {w: [False] * n for w in ("heel", "toe")}
        for w in ("heel", "toe"):
            for a, b in coarse[f"{side}_{w}"]:
                for f in range(a, b + 1):
                    masks[w][f] = True
        win = _runs_of([masks["heel"][f] or masks["toe"][f] for f in range(n)])
        cores = {w: _naive_cores(masks[w], win, H[f"{side}_{w}"], hold, have, lift, n, fps) for w in ("heel", "toe")}
        moving = {"heel": None, "toe": [v > sp.speed for v in HS[f"{side}_toe"]]}
        heel_slides = [v > R["heel_speed"] for v in HS[f"{side}_heel"]]
        res = {w: [False] * n for w in ("heel", "toe", "drag", "skid")}
        for k, (a, b) in enumerate(win):
            lo = max(win[k - 1][1] + 1 if k else 0, a - reach)
            hi = win[k + 1][0] - 1 if k + 1 < len(win) else n - 1
            ts = None
            flat = cores["heel"][k] is not None and cores["heel"][k][0] == 0  # the foot flat at the clip's start
            for w in ("toe", "heel"):
                h, vy, c, start = H[f"{side}_{w}"], VY[f"{side}_{w}"], cores[w][k], lo
                first = True
                while c is not None:
                    c0, c1 = c
                    level, kl = _level_at(h, c0, c1, hold, fp.LEVEL_FRONT, have)
                    kl = max(kl, start)
                    s_lv, s_kl = _level_at(h, c0, min(c1, c0 + land), hold, 1.0, have)
                    if w == "heel" and s_lv > level + fp.HOVER_LIFTS * lift:  # landed high: higher than the ball, it hovers
                        down = next((f for f in range(s_kl, c1 + 1) if h[f] <= level + lift), None)
                        if down is not None and down > s_kl and \
                                statistics.median(h[f] - H[f"{side}_toe"][f] for f in range(s_kl, down)) > 0.0:
                            s_lv, s_kl = level, kl
                    st = _strike(h, vy, s_lv, start, max(s_kl, start), c0, R, HS[f"{side}_heel"] if w == "heel" else None,
                                 HS["root"])
                    held = st  # the heel's hold: from its first frame after the strike no faster than a planted heel
                    if w == "heel" and st is not None:
                        held = next((f for f in range(st, n) if not heel_slides[f] and h[f] <= s_lv + R["lift"]), n)
                    early = _early(h, start if st is None else st, kl, level, R[f"up_{w}"], hold) if have else None
                    if early is None:
                        heel = w == "heel"
                        anc = _off_anchor(h, level, kl, hi, R[f"up_{w}"], lift, heel, moving[w], n,
                                          max(level, 0.0) if heel else None,
                                          heel_slides if heel else None)
                    else:
                        level, kl, up_at = early
                        anc = up_at if w == "heel" else _off_anchor(h, level, kl, up_at, R[f"up_{w}"], lift, False, None, n)
                    e = None
                    if anc is not None:
                        ats = [f for f in range(kl, anc) if h[f] <= level]
                        e = max(_rise_onset(h, kl, anc, R["rest"]), ats[-1] if ats else kl)
                    to = None
                    if w == "heel" and e is not None and first and ts is not None and (st is None or st <= ts):
                        e = max(e, min(ts, anc - 1))
                    if w == "toe" and e is not None:
                        tip_level = _level_at(H[f"{side}_tip"], c0, c1, hold, fp.LEVEL_FRONT, have)[0]
                        to = _toe_off(side, e, hi, tip_level, H, HS, SM, R, n, fps, mpu, sp.speed,
                                    cut=c0 == 0 and not flat)
                    if w == "toe" and to is not None:  # a drag: the ball on the floor, slower than the body
                        f = to + 1
                        while f <= hi and H[f"{side}_toe"][f] <= lift and HS[f"{side}_toe"][f] < HS["root"][f]:
                            res["drag"][f] = True
                            f += 1
                        if f == n - 1 and f <= hi:  # off at the clip's last frame only: the clip cuts it
                            res["drag"][f] = True
                            f += 1
                        if f - 1 > to:
                            to = None if f - 1 == n - 1 else f - 1
                    if w == "toe" and first:
                        ts = st
                    first = False
                    last = to if w == "toe" else e
                    end = n - 1 if last is None else last
                    for f in range(0 if st is None else st, end + 1):
                        res[w][f] = True
                    if w == "heel" and st is not None and held is not None:  # the landing's skid
                        for f in range(st, min(held, end + 1)):
                            res["skid"][f] = True
                    start, c = end + 1, _naive_next(masks[w], h, c, end, hold, have, R[f"up_{w}"], lift, moving[w])
        for w in ("heel", "toe", "drag", "skid"):
            out[f"{side}_{w}"] = _runs_of(res[w])
    return out


def _naive_cores(mask, win, h, hold, have, lift, n, fps):
    cores = []
    for a, b in win:
        idx = [f for f in range(a, b + 1) if mask[f]]
        cores.append((idx[0], idx[-1]) if idx else None)
    inner = [_level_at(h, c[0], c[1], hold, fp.LEVEL_FRONT, have)[0] for c in cores if c and c[0] > 0 and c[1] < n - 1]
    usual = _median(inner) if inner else None
    for k, c in enumerate(cores):
        if c and (c[0] == 0 or c[1] == n - 1) and c[1] - c[0] + 1 < fps * fp.EDGE_LEVEL_S:
            seg = h[c[0]:c[1] + 1]
            still = _held_still(seg, hold, 0.5 * lift) if have else max(seg) - min(seg) <= 0.5 * lift
            if not still and not (usual is not None and min(seg) <= usual + lift):
                cores[k] = None
    return cores


def _naive_next(mask, h, core, end, hold, have, up_h, lift, moving):
    c0, c1 = core
    if end + 2 > c1:
        return None
    level = _level_at(h, c0, c1, hold, fp.LEVEL_FRONT, have)[0]
    f = next((g for g in range(end + 1, c1 + 1) if h[g] > level + up_h or (moving is not None and moving[g])), None)
    if f is None:
        return None
    g = next((g for g in range(f, c1 + 1) if mask[g] and h[g] <= level + lift and not (moving is not None and moving[g])),
             None)
    return None if g is None else (g, c1)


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
