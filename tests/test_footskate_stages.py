"""The stages of the footskate clean-up on their own: plant targets, ankle targets and pivots,
root placement, leg solve, blending in and out (editing/footskate.py, editing/ik.py)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import mocapviewer
from mocapviewer.analysis.footplants import detect_footplants
from mocapviewer.editing import footskate as fs
from mocapviewer.editing import ik
from mocapviewer.editing import path as P

from conftest import ASSETS

F = 80


def synthetic_input(F=F, fps=120.0, W=12, sigma=0.0):
    """An _Input for the stages that only read the frame count, rate, units and windows."""
    return fs._Input(None, F, fps, 1.0, None, None, None, None, W, sigma, 1e-9)


def level_foot(heel_xz, ht=0.2, height=0.05):
    """A level foot pointing along +z: heel at heel_xz (F, 2), toe ht further."""
    heel = np.column_stack([heel_xz[:, 0], np.full(len(heel_xz), height), heel_xz[:, 1]])
    toe = heel + [0.0, 0.0, ht]
    return fs._Foot(heel, toe, ht, 1.0)


@pytest.fixture(scope="module")
def walk():
    m = mocapviewer.load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    return m, detect_footplants(m)


@pytest.fixture(scope="module")
def bent(walk):
    """07_01 with its path bent 1 m sideways: its legs built (stages 1-2) and the root placed
    and the legs solved (stages 3-4)."""
    m, fp = walk
    c = P.fit_path(m)
    i = c.n_ctrl // 2
    d = c(c.control_frames()[i:i + 1], 1)[0]
    n = np.array([d[1], -d[0]]) / np.linalg.norm(d)
    e = P.edit_path(m, c, c.moved(i, c.ctrl[i] + n * 1.0 / m.skeleton.metres_per_unit)).motion
    inp = fs._Input.of(e, fs.DEFAULT_BLEND_S, fs.DEFAULT_SMOOTH_S)
    skipped = fs.LetGo()
    legs = [fs._build_leg(inp, c, fp, fs.DEFAULT_MAX_SLIDE, fs.DEFAULT_MARGIN, fs.DEFAULT_STRETCH, skipped)
            for c in ik.leg_chains(e)]
    before = [leg.Astar.copy() for leg in legs]
    d = fs._place_root_and_solve(inp, legs)
    return SimpleNamespace(motion=e, inp=inp, legs=legs, d=d, astar_before=before, skipped=skipped)


# ------------------------------------------------------------------ stage 1: plant targets
def test_pinnable_lets_go_far_sliding_plants_and_bridges_short_breaks():
    inp = synthetic_input()
    x = np.zeros(F)
    x[50:71] = np.linspace(0.0, 0.5, 21)  # the third plant slides 0.5 m
    x[71:] = 0.5
    pts = np.column_stack([x, np.zeros(F), np.zeros(F)])
    skipped = fs.LetGo()
    ivs = fs._pinnable(inp, {"left_heel": [[0, 20], [23, 40], [50, 70], [75, 200]]}, "left_heel", pts, 0.3, skipped)
    ivs = fs._bridger(inp)(ivs, pts)  # (the clean-up bridges them once it has judged the spins)
    assert ivs == [(0, 40), (75, 79)]  # a 2-frame break with the point still: one plant; clipped to F
    assert skipped == [["left_heel", [50, 70]]]


def _circle_foot(pivot: str, turn_deg: float, ht=0.2):
    """A foot turning by turn_deg over the frames about its heel (pivot "heel") or toe."""
    a = np.radians(np.linspace(0.0, turn_deg, F))
    fixed = np.zeros((F, 3))
    moving = np.column_stack([ht * np.sin(a), np.zeros(F), ht * np.cos(a)])
    return fs._Foot(fixed, moving, ht, 1.0) if pivot == "heel" else fs._Foot(moving, fixed, ht, 1.0)


def test_spin_verdict_lets_go_the_point_travelling_round_the_other():
    assert fs._spin_verdict(_circle_foot("heel", 90.0), (0, F - 1), (0, F - 1), 0, F - 1) == "toe"
    assert fs._spin_verdict(_circle_foot("toe", 90.0), (0, F - 1), (0, F - 1), 0, F - 1) == "heel"
    assert fs._spin_verdict(_circle_foot("heel", 30.0), (0, F - 1), (0, F - 1), 0, F - 1) is None


def test_plant_targets_place_the_toe_from_the_heel_and_the_next_heel_from_the_toe():
    inp = synthetic_input()
    # the whole foot slides 2 cm along x over the clip: no plant holds
    foot = level_foot(np.column_stack([np.linspace(0.0, 0.02, F), np.zeros(F)]))
    hiv, tiv = [(0, 30), (35, 60)], [(10, 40)]
    Th, Tt = fs._plant_targets(inp, foot, hiv, tiv)
    outside = np.ones(F, bool)
    outside[0:61] = False
    assert np.isnan(Th[outside]).all() and np.isnan(Tt[:10]).all() and np.isnan(Tt[41:]).all()
    # heel: one horizontal place (its still place), the input's own height
    xz0 = fs._still_xz(foot.heel, hiv[:1], inp.fps)[0]
    assert np.allclose(Th[0:31][:, [0, 2]], xz0, atol=0, rtol=0)
    held = fs.intervals_to_mask(hiv, F)
    assert np.array_equal(Th[held, 1], foot.heel[held, 1]) and np.isnan(Th[31:35]).all()
    # toe: at the foot's heel-toe distance from the heel target, along the foot
    assert np.allclose(Tt[10:41][:, [0, 2]], xz0 + [0.0, foot.ht], atol=1e-12)
    # the second heel plant the toe overlaps: placed from the toe target, so the toe keeps one place
    assert np.allclose(Th[35:61][:, [0, 2]], Tt[10, [0, 2]] - [0.0, foot.ht], atol=1e-12)


def test_plant_targets_keep_plants_that_already_hold():
    inp = synthetic_input()
    foot = level_foot(np.column_stack([np.full(F, 0.3), np.full(F, -0.1)]))
    foot.heel[:, 1] = np.linspace(0.05, 0.06, F)  # rising: the height is the input's
    Th, Tt = fs._plant_targets(inp, foot, [(5, 50)], [(20, 70)])
    assert np.array_equal(Th[5:51], foot.heel[5:51])
    assert np.array_equal(Tt[20:71], foot.toe[20:71])


def test_join_verdict_lets_go_the_shorter_plant_of_targets_the_foot_cannot_join():
    foot = level_foot(np.zeros((F, 2)))
    Th = np.tile([0.0, 0.05, 0.0], (F, 1))
    for gap, want in ((0.2, None), (0.21, None), (0.35, "heel")):
        Tt = np.tile([0.0, 0.05, gap], (F, 1))
        assert fs._join_verdict(foot, Th, Tt, (20, 30), (0, 60), 20, 30) == want
    Tt = np.tile([0.0, 0.05, 0.35], (F, 1))
    assert fs._join_verdict(foot, Th, Tt, (0, 60), (20, 30), 20, 30) == "toe"


def test_join_heel_and_toe_splits_the_mismatch_and_eases_it_out():
    inp = synthetic_input()
    foot = level_foot(np.zeros((F, 2)))
    mh = np.zeros(F, bool)
    mh[0:40] = True
    mt = np.zeros(F, bool)
    mt[20:70] = True
    Th = np.where(mh[:, None], [0.0, 0.05, 0.0], np.nan)
    Tt = np.where(mt[:, None], [0.0, 0.05, 0.201], np.nan)  # 1 mm too long for the foot
    fs._join_heel_and_toe(inp, foot, Th, Tt, mh, mt)
    both = mh & mt
    assert np.allclose(np.linalg.norm(Tt[both] - Th[both], axis=1), foot.ht, atol=1e-12)
    assert np.allclose(Th[both, 2], 0.0005) and np.allclose(Tt[both, 2], 0.2005)
    # the toe held alone after frame 39: the half millimetre eases out over the blend window
    dz = Tt[40:70, 2] - 0.201
    assert np.all(np.diff(dz) >= -1e-15) and dz[0] < 0 and np.all(dz[inp.W + 1:] == 0.0)
    dz = Th[:20, 2]  # the heel alone before: eased in the same way
    assert np.all(np.diff(dz) >= -1e-15) and np.all(dz[:20 - inp.W - 1] == 0.0) and 0 < dz[-1] < 0.0005


# ------------------------------------------------------------------ stage 2: ankle targets, pivots
def test_wanted_foot_turns_the_heel_toe_line_onto_the_targets():
    inp = synthetic_input()
    foot = level_foot(np.zeros((F, 2)))
    both = np.zeros(F, bool)
    both[30:50] = True
    ang = np.radians(10.0)
    Th = np.where(both[:, None], [0.0, 0.05, 0.0], np.nan)
    Tt = np.where(both[:, None], [0.2 * np.sin(ang), 0.05, 0.2 * np.cos(ang)], np.nan)
    Gf = np.tile(np.eye(3), (F, 1, 1))
    Gdes = fs._wanted_foot(inp, foot, Gf, Th, Tt, both)
    line = Gdes @ np.array([0.0, 0.0, 1.0])
    assert np.allclose(line[both], (Tt[both] - Th[both]) / 0.2, atol=1e-12)
    far = np.ones(F, bool)
    far[30 - inp.W - 1:50 + inp.W + 1] = False
    assert np.array_equal(Gdes[far], Gf[far])
    assert fs._wanted_foot(inp, foot, Gf, Th, Tt, np.zeros(F, bool)) is Gf


def test_pivot_about_the_toe_keeps_the_foot_length_and_meets_the_hip_distance():
    inp = synthetic_input()
    chain = SimpleNamespace(toe_offset=np.array([0.0, -0.05, 0.14]))
    tl = np.linalg.norm(chain.toe_offset)
    mt = np.ones(F, bool)
    mh = np.zeros(F, bool)
    mh[:10] = True  # a heel plant before: next to it the ankle stays rigid
    Tt = np.zeros((F, 3))
    H = np.tile([0.0, 0.85, -0.05], (F, 1))
    A0 = Tt + [0.0, 0.1, -np.sqrt(tl ** 2 - 0.01)]  # the rigid place, on the toe's sphere
    Dnow = np.linalg.norm(A0 - H, axis=1) + 0.005  # the input's hip-ankle distance, 5 mm longer
    R = np.full(F, 1.0)
    A = A0.copy()
    fs._pivot_about_toe(inp, chain, A, mh, mt, Tt, H, Dnow, R)
    assert np.array_equal(A[:10], A0[:10])  # not toe-only: untouched
    assert np.allclose(np.linalg.norm(A[10:] - Tt[10:], axis=1), tl, atol=1e-12)
    d = np.linalg.norm(A - H, axis=1)
    assert abs(d[10] - np.linalg.norm(A0[10] - H[10])) < 1e-4  # eased from the rigid place
    assert np.allclose(d[60:], Dnow[60:], atol=2e-4)  # then the input's own distance


def test_built_leg_records_are_consistent(bent):
    for leg in bent.legs:
        c = leg.chain
        assert np.isnan(leg.Th[~leg.mh]).all() and not np.isnan(leg.Th[leg.mh]).any()
        assert np.isnan(leg.Tt[~leg.mt]).all() and not np.isnan(leg.Tt[leg.mt]).any()
        assert np.array_equal(fs.intervals_to_mask(leg.hiv, bent.inp.F), leg.mh)
        assert np.array_equal(fs.intervals_to_mask(leg.tiv, bent.inp.F), leg.mt)
        assert np.all(leg.R <= leg.Dmax + 1e-12) and np.all(leg.R >= fs.DEFAULT_MARGIN * leg.Dmax - 1e-12)
        toe_only = leg.mt & ~leg.mh
        a0 = bent.astar_before[bent.legs.index(leg)]
        assert np.allclose(np.linalg.norm(a0[toe_only] - leg.Tt[toe_only], axis=1), np.linalg.norm(c.toe_offset))


# ------------------------------------------------------------------ stage 3: root placement
def _ball_legs(rng, F=F):
    """Two legs with reach 0.6 whose targets lie within 0.9 of the hips and near each other
    (the reach spheres meet), some constrained, some out of reach."""
    base = rng.normal(size=(F, 3))
    base *= (0.9 * rng.random(F) / np.linalg.norm(base, axis=1))[:, None]
    return [SimpleNamespace(cons=rng.random(F) < 0.7, Astar=base + rng.uniform(-0.1, 0.1, (F, 3)),
                            H=np.zeros((F, 3)), R=np.full(F, 0.6)) for _ in range(2)]


def test_root_need_brings_every_constrained_hip_within_reach():
    rng = np.random.default_rng(3)
    legs = _ball_legs(rng)
    strict = np.zeros(F, bool)
    e = fs._root_need(legs, np.zeros((F, 3)), strict)
    for leg in legs:
        d = np.linalg.norm(leg.Astar - leg.H - e, axis=1)
        assert np.all(d[leg.cons] <= leg.R[leg.cons] * (1 + fs.REACH_SLACK) + 1e-9)
    inside = np.ones(F, bool)
    for leg in legs:
        inside &= ~leg.cons | (np.linalg.norm(leg.Astar - leg.H, axis=1) <= leg.R * (1 + fs.REACH_SLACK))
    assert np.all(e[inside] == 0.0) and np.any(e[~inside] != 0.0)
    # a target straight below and out of reach: the root only goes down
    one = [SimpleNamespace(cons=np.ones(1, bool), Astar=np.array([[0.0, -0.7, 0.0]]), H=np.zeros((1, 3)),
                           R=np.full(1, 0.6)) for _ in range(2)]
    e1 = fs._root_need(one, np.zeros((1, 3)), np.zeros(1, bool))
    assert e1[0, 0] == 0.0 and e1[0, 2] == 0.0 and e1[0, 1] == pytest.approx(-0.7 + 0.6 * (1 - fs.PLACE_MARGIN))


def test_root_need_compiled_agrees_with_numpy():
    """The compiled _root_need gives the numpy one's answer: targets in and out of reach,
    balls that meet, that do not, one inside the other, strict frames."""
    if not ik.HAVE_JIT:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(11)
    for spread, reach in ((0.9, 0.6), (1.6, 0.5), (0.6, 0.45), (-1.0, 0.3)):
        legs = _ball_legs(rng)
        for leg, sign in zip(legs, (1.0, np.sign(spread))):  # spread < 0: the targets on both sides (balls apart)
            leg.Astar = leg.Astar * sign * abs(spread) / 0.9
            leg.R = np.full(F, reach) * rng.uniform(0.8, 1.2, F)
        d = rng.normal(scale=0.05, size=(F, 3))
        strict = rng.random(F) < 0.2  # the strict frames in reach get a move too
        fast, slow = fs._root_need(legs, d, strict), fs._root_need(legs, d, strict, jit=False)
        assert np.any(slow != 0.0) and np.any(slow == 0.0)
        assert np.abs(fast - slow).max() < 1e-12


def test_root_step_is_eased_out_where_no_foot_is_constrained():
    inp = synthetic_input(W=10, sigma=0.0)
    cons = np.zeros(F, bool)
    cons[30:40] = True
    legs = [SimpleNamespace(cons=cons, Astar=np.tile([0.0, -0.7, 0.0], (F, 1)), H=np.zeros((F, 3)),
                            R=np.full(F, 0.6)) for _ in range(2)]
    x = fs._root_step(inp, legs, np.zeros((F, 3)), np.zeros(F, bool), cons)
    assert np.allclose(x[cons, 1], -0.7 + 0.6 * (1 - fs.PLACE_MARGIN))
    assert np.all(x[:30 - inp.W - 1] == 0.0) and np.all(x[40 + inp.W + 1:] == 0.0)
    assert np.all(np.diff(x[18:31, 1]) <= 0.0)  # easing in: monotone


# ------------------------------------------------------------------ stage 4: leg solve
@pytest.mark.parametrize("jit", [True, False])
def test_fixed_point_meets_reachable_targets(walk, jit):
    if jit and not ik.HAVE_JIT:
        pytest.skip("numba is not available")
    m, _ = walk
    fk = m.fk()
    c = ik.leg_chains(m)[0]
    idx = np.arange(60, 110)
    legin = ik.LegInput.at(c, fk.rotations, m.channels, idx)
    Gf = fk.rotations[idx, c.foot]
    ankle = fk.positions[idx, c.tibia]
    shift = np.array([0.1, 0.0, 0.15])  # file units (~1 cm)
    Th, Tt = ankle + Gf @ c.heel_offset + shift, ankle + Gf @ c.toe_offset + shift
    mh = np.ones(idx.size, bool)
    mt = np.ones(idx.size, bool)
    v = ik.unit(Tt - (ankle + shift))
    tol = 1e-9 * m.skeleton.size()
    res = ik.fixed_point(m.skeleton, c, legin, fk.starts[idx, c.femur], ankle + shift, v, mh, mt, Th, Tt, 0.0,
                         tol, 12, jit)
    assert res.err.max() <= tol and 1 <= res.iterations <= 12
    assert np.linalg.norm(res.ankle - ankle - shift, axis=1).max() < 0.3 * np.linalg.norm(shift)
    if jit:  # the compiled kernel and the numpy reference agree
        ref = ik.fixed_point(m.skeleton, c, legin, fk.starts[idx, c.femur], ankle + shift, v, mh, mt, Th, Tt, 0.0,
                             tol, 12, False)
        assert np.abs(ref.sol.knee - res.sol.knee).max() < 1e-8
        assert np.abs(ref.foot - res.foot).max() < 1e-8
        assert np.abs(ref.sol.L_femur - res.sol.L_femur).max() < 1e-10


def test_solved_legs_meet_their_targets_within_reach(bent):
    for leg in bent.legs:
        assert leg.info["constrained_frames"] == int(leg.cons.sum()) > 0
        assert leg.info["max_error_m"] < 1e-6
        reach = np.linalg.norm(leg.Astar - leg.H - bent.d, axis=1)
        assert np.all(reach[leg.cons] <= leg.R[leg.cons] * (1 + fs.REACH_SLACK) + 1e-9)


# ------------------------------------------------------------------ stage 5: blending in and out
def test_ease_weights_ease_from_the_plants():
    mask = np.zeros(100, bool)
    mask[20:30] = True
    mask[38:40] = True  # a gap shorter than two windows: cross-faded
    ip, wp, inx, wn = fs.ease_weights(mask, 10)
    assert np.all(wp[mask] == 1.0) and np.all(wn[mask] == 0.0)
    tot = wp + wn
    assert np.all(tot <= 1.0 + 1e-12) and np.all(tot[:9] == 0.0) and np.all(tot[51:] == 0.0)
    assert np.abs(np.diff(tot)).max() < 0.2
    assert np.all(mask[ip[wp > 0]]) and np.all(mask[inx[wn > 0]])


def test_blend_leg_eases_the_solution_into_the_input(bent):
    inp = bent.inp
    out = np.array(inp.ch)
    L_full = np.empty((inp.F, inp.skel.n_joints, 3, 3))
    for leg in bent.legs:
        rotated = fs._blend_leg(inp, leg, out, L_full)
        c, s = leg.chain, leg.solve
        assert [j for j, _ in rotated] == [c.femur]
        Wl = leg.info["blend_frames"]
        assert Wl >= inp.W
        # the knee: the solution at the constrained frames, the input further than the width away
        assert np.allclose(out[s.idx, c.knee_col], s.result.sol.knee, atol=1e-9)
        near = np.convolve(leg.cons.astype(float), np.ones(2 * Wl + 3), mode="same") > 0
        assert np.array_equal(out[~near, c.knee_col], inp.ch[~near, c.knee_col])
        # the femur: the solved local rotation at the constrained frames
        assert np.allclose(L_full[s.idx, c.femur], s.result.sol.L_femur, atol=1e-9)
        assert rotated[0][1].sum() < inp.F and np.all(rotated[0][1][leg.cons])


def test_write_back_moves_the_root_by_the_placement(bent):
    inp = bent.inp
    out = fs._write_back(inp, bent.legs, bent.d)
    sk = inp.skel
    for k, dof in enumerate(("tx", "ty", "tz")):
        col = sk.channel_index(sk.joints[0].name, dof)
        assert np.allclose(out[:, col] - inp.ch[:, col], bent.d[:, k], atol=1e-12)
    arms = [sk.channel_index(j, dof) for j in ("lhumerus", "rhumerus") for dof in sk.joints[sk.index(j)].dofs]
    assert np.array_equal(out[:, arms], inp.ch[:, arms])


def test_forefoot_split_hands_over_from_the_ball_to_the_tip():
    """forefoot_split: over a toe plant from frame 10 the ball holds up to the hand-over and the
    toe tip after it.  The ball is still up to its ball off (40) and then moves (the pivot), the
    tip is still from 30 to 60 (toe off 55-57): measured, the hand-over where both travel least,
    nearest the ball off; in the clean-up (``hold``) the same hand-over, the tip on while it still
    holds up to its end; where nothing holds, the ball off and the tip's end; where a heel
    plant holds after the ball off, the ball holds on with it."""
    from mocapviewer.analysis.footplants import ToePivot
    F = 80
    ball, tip = np.zeros((F, 3)), np.zeros((F, 3))
    ball[41:, 0] = 0.003 * np.arange(1, F - 40)
    tip[:, 0] = 0.1
    tip[:30, 0] += 0.003 * (np.arange(30) - 30)
    tip[61:, 0] += 0.003 * np.arange(1, F - 60)
    piv, free = ToePivot(40, 42, 55, 57), np.ones(F, bool)
    assert fs.forefoot_split(ball, tip, 10, piv, free) == (40, 55)
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015) == (40, 57)
    ball[:, 0] = 0.001 * np.arange(F)  # both slide throughout: pin what may hold
    tip[:, 0] = 0.1 + 0.001 * np.arange(F)
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015) == (40, 57)
    # the ball moving from 35 on: measured, the hand-over before it moves; a heel holding up to
    # frame 45 holds the ball with it, so the tip counts only after the ball off
    ball[:, 0] = np.where(np.arange(F) > 34, 0.003 * (np.arange(F) - 34), 0.0)
    tip[:, 0] = 0.1
    assert fs.forefoot_split(ball, tip, 10, piv, free) == (34, 55)
    free[:46] = False
    assert fs.forefoot_split(ball, tip, 10, piv, free) == (40, 55)
    # in the clean-up (given the toe plant's end) the ball holds with the heel past its ball
    # off, to the heel plant's end (45) or the toe plant's (43), whichever comes first
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015) == (40, 57)
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015, 70) == (45, 57)
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015, 43) == (43, 57)
    ball[:, 0], tip[:, 0] = 0.0, 0.1  # both still: a cleaned plant, the hand-over nearest the ball off
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015) == (40, 57)
    assert fs.forefoot_split(ball, tip, 10, piv, free, 0.0015, 70) == (45, 57)


def test_a_toe_plant_the_join_check_lets_go_is_not_pinned(walk, monkeypatch):
    """The join check (stage 1) lets a toe plant go: it is reported and no longer pinned (its
    frames are free of the toe mask but where a kept plant covers them), and the targets are
    those of the plants that remain."""
    m, fp = walk
    calls = []

    def verdict(foot, Th, Tt, hv, tv, a, b):  # the first overlapping pair of the left foot: "toe"
        calls.append(tv)
        return "toe" if len(calls) == 1 else None
    monkeypatch.setattr(fs, "_join_verdict", verdict)
    inp = fs._Input.of(m, fs.DEFAULT_BLEND_S, fs.DEFAULT_SMOOTH_S)
    skipped = fs.LetGo()
    leg = fs._build_leg(inp, ik.leg_chains(m)[0], fp, fs.DEFAULT_MAX_SLIDE, fs.DEFAULT_MARGIN,
                        fs.DEFAULT_STRETCH, skipped)
    gone = [iv for part, iv in skipped if part == "left_toe"]
    assert calls and len(gone) == 1, skipped
    kept = fs.intervals_to_mask(leg.tiv, inp.F)
    s, e = calls[0]
    assert not kept[s:e + 1].any() and not leg.mt[s:e + 1].any()
    assert np.isnan(leg.Tt[s:e + 1]).all()


def test_a_jointed_midfoot_is_held_at_the_points_that_move_on_it():
    """The NaturalMotion rig's ball and toe tip hang on a midfoot and a toes joint with
    rotation channels of their own: over its walk they move 1-2.5 mm on the foot.  The leg
    chains read them at every frame, and the cleaned motion has the true points (those of
    footplants.foot_points, read off its joints) on the clean-up's targets wherever the solve
    holds them, to a micrometre (with the rest pose's offsets they miss by up to a millimetre)."""
    from mocapviewer.analysis.footplants import foot_points
    from conftest import DATA
    m = mocapviewer.load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")
    fp = detect_footplants(m)
    chains = ik.leg_chains(m)
    assert [c.per_frame for c in chains] == [True, True] and chains[0].toe_offset.shape == (m.n_frames, 3)
    inp = fs._Input.of(m, fs.DEFAULT_BLEND_S, fs.DEFAULT_SMOOTH_S)
    skipped = fs.LetGo()
    legs = [fs._build_leg(inp, c, fp, fs.DEFAULT_MAX_SLIDE, fs.DEFAULT_MARGIN, fs.DEFAULT_STRETCH, skipped)
            for c in chains]
    d = fs._place_root_and_solve(inp, legs)
    pts = foot_points(m.with_channels(fs._write_back(inp, legs, d)), tips=True)
    assert not skipped
    for leg in legs:
        side = leg.chain.side
        held = [(leg.mh, leg.Th, "heel"), (leg.mt, leg.Tt, "toe"), (leg.mp, leg.Tp, "tip")]
        assert all(mask.sum() > 100 for mask, _, _ in held)  # every point is held somewhere
        for mask, T, what in held:
            miss = np.linalg.norm(pts[f"{side}_{what}"][mask] - T[mask], axis=1).max() * m.skeleton.metres_per_unit
            assert miss < 1e-6, (side, what, miss)
        # the pivot after ball off goes on from where the hand-over frame has the tip
        tip = pts[f"{side}_tip"][:, [0, 2]]
        assert leg.follow
        jump = max(np.linalg.norm(tip[s] - tip[s - 1]) for s, _ in leg.follow) * m.skeleton.metres_per_unit
        assert jump < 1e-6, (side, jump)
