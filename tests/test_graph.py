"""Motion graphs: Kovar frame distance (closed form vs direct minimisation), blocked all-pairs,
transition candidates, the strongly connected component, walks, rendering, console."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mocapviewer.analysis import graph as mg
from mocapviewer.editing import synthesis as syn
from mocapviewer.io.loader import load

from conftest import ASSETS


@pytest.fixture(scope="module")
def motions():
    return [load(ASSETS / "07.asf", ASSETS / "07_01.amc"), load(ASSETS / "07.asf", ASSETS / "07_02.amc"),
            load(ASSETS / "09.asf", ASSETS / "09_01.amc")]


@pytest.fixture(scope="module")
def graph(motions):
    return mg.build_graph(motions, threshold=0.08)


def _feat(positions_list, window=40, samples=10, skel=None):
    w = None if skel is None else mg.joint_weights(skel.joint_names)
    return mg.concat_features([mg.cloud_features(p, window, samples, w, k) for k, p in enumerate(positions_list)])


def _ry(th):
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


# ------------------------------------------------------------------ distance
def test_closed_form_matches_direct_minimisation(motions):
    a, b = motions[0], motions[2]
    sk = a.skeleton
    w = mg.joint_weights(sk.joint_names)
    pa, pb = a.global_positions(metres=True), b.global_positions(metres=True)
    fa = mg.cloud_features(pa, 40, 10, w)
    fb = mg.cloud_features(pb, 40, 10, w)
    rng = np.random.default_rng(0)
    ii = rng.integers(0, fa.n, 12)
    jj = rng.integers(0, fb.n, 12)
    D = mg.block_distance(fa, slice(None), fb, slice(None))
    for i, j in zip(ii, jj):
        ca, wa = mg.window_cloud(pa, i, 40, 10, w)
        cb, _ = mg.window_cloud(pb, j, 40, 10, w)
        ref = mg.naive_distance(ca, cb, wa)
        assert D[i, j] == pytest.approx(ref, rel=2e-3, abs=2e-4)


def test_alignment_recovers_a_rigid_ground_transform(motions):
    m = motions[0]
    p = m.global_positions(metres=True)
    th, t = 0.7, np.array([1.5, 0.0, -2.0])
    q = p @ _ry(th).T + t
    f = _feat([p, q])
    n = f.n // 2
    A, B = f.take(np.arange(n)), f.take(np.arange(n, 2 * n))
    D = mg.block_distance(A, slice(None), B, slice(None))
    assert np.abs(np.diag(D)).max() < 2e-3  # same poses, moved: distance 0 (float32 noise)
    D0 = mg.block_distance(A, slice(None), A, slice(None))
    assert np.abs(D - D0).max() < 2e-3  # invariant to the ground transform
    # T maps B's window onto A's: applying it to B's points gives A's points
    i = np.arange(0, n, 37)
    th_, x0, z0 = mg.block_alignment(A, i, B, i)
    for k, fr in enumerate(i):
        R = _ry(th_[k])
        moved = q[fr] @ R.T + np.array([x0[k], 0, z0[k]])
        assert np.abs(moved - p[fr]).max() < 1e-3
    assert np.allclose(np.mod(th_ + th + np.pi, 2 * np.pi) - np.pi, 0, atol=1e-3)


def test_blocked_matrix_equals_one_block_and_is_symmetric(motions):
    f = _feat([m.global_positions(metres=True) for m in motions[:2]], skel=motions[0].skeleton)
    full = mg.distance_matrix(f, block=100000)
    blocked = mg.distance_matrix(f, block=97)
    assert full.dtype == np.float32 and full.shape == (f.n, f.n)
    assert np.abs(full - blocked).max() < 5e-4  # float32 sums in another order
    assert np.abs(full - full.T).max() < 1e-5
    assert np.abs(np.diag(full)).max() < 2e-3
    assert full.max() > 0.1  # different poses are far apart


def test_distance_matrix_into_a_memmap(motions, tmp_path):
    f = _feat([motions[0].global_positions(metres=True)], skel=motions[0].skeleton)
    mm = np.lib.format.open_memmap(tmp_path / "d.npy", mode="w+", dtype=np.float32, shape=(f.n, f.n))
    mg.distance_matrix(f, block=64, out=mm)
    mm.flush()
    back = np.load(tmp_path / "d.npy", mmap_mode="r")
    assert np.abs(np.asarray(back) - mg.distance_matrix(f)).max() < 5e-4  # float32: ~0.1 mm near 0


def test_candidates_are_the_local_minima_below_threshold(motions):
    f = _feat([m.global_positions(metres=True) for m in motions[:2]], skel=motions[0].skeleton)
    thr = 0.08
    i1, j1, d1 = mg.find_candidates(f, thr, block=100000)
    i2, j2, d2 = mg.find_candidates(f, thr, block=61)  # block edges everywhere: halo must be exact
    assert np.array_equal(i1, i2) and np.array_equal(j1, j2)
    assert len(i1) > 10
    D = mg.distance_matrix(f)
    assert np.all(d1 < thr) and np.allclose(d1, D[i1, j1], atol=1e-6)
    # every candidate is <= its neighbours of the same motion pair; pairs are symmetric
    assert set(zip(i1.tolist(), j1.tolist())) == set(zip(j1.tolist(), i1.tolist()))
    mot = f.motion
    for i, j in zip(i1[::7], j1[::7]):
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if 0 <= a < f.n and 0 <= b < f.n and mot[a] == mot[i] and mot[b] == mot[j]:
                    assert D[i, j] <= D[a, b] + 1e-7
    # completeness: a cell strictly below all its neighbours and the threshold is found
    got = set(zip(i1.tolist(), j1.tolist()))
    rng = np.random.default_rng(1)
    Dp = np.pad(D, 1, constant_values=np.inf)
    mp = np.pad(mot, 1, constant_values=-1)
    strict = np.ones_like(D, bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == dj == 0:
                continue
            nb = Dp[1 + di:1 + di + f.n, 1 + dj:1 + dj + f.n]
            same = (mp[1 + di:1 + di + f.n] == mot)[:, None] & (mp[1 + dj:1 + dj + f.n] == mot)[None, :]
            strict &= (D < nb) | ~same
    far = (mot[:, None] != mot[None, :]) | (np.abs(f.frame[:, None] - f.frame[None, :]) > f.window)
    want = np.argwhere(strict & (D < thr) & far)
    assert len(want) > 0
    for i, j in want[rng.permutation(len(want))[:200]]:
        assert (int(i), int(j)) in got


# ------------------------------------------------------------------ graph
def test_graph_keeps_one_strongly_connected_component(graph):
    from scipy.sparse.csgraph import connected_components
    from scipy.sparse import coo_matrix
    g = graph
    assert g.n_transitions > 0
    comp = g.in_component
    u, v = g.edge_u, g.edge_v
    assert comp[u].all() and comp[v].all()
    # the kept graph restricted to the component is strongly connected
    N = g.n_frames
    last = np.zeros(N, bool)
    last[g.offsets + np.array([m.n_frames for m in g.motions]) - 1] = True
    nu = np.flatnonzero(~last & comp & np.roll(comp, -1))
    rows, cols = np.concatenate([nu, u]), np.concatenate([nu + 1, v])
    G = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(N, N)).tocsr()
    idx = np.flatnonzero(comp)
    n, lab = connected_components(G[idx][:, idx], directed=True, connection="strong")
    assert n == 1
    # transitions start after frame 0 and their windows fit in both motions
    assert np.all(g.src_frame >= 1)
    for arr_m, arr_f in ((g.src_motion, g.src_frame), (g.dst_motion, g.dst_frame)):
        nf = np.array([g.motions[m].n_frames for m in arr_m])
        assert np.all(arr_f + g.window <= nf)


def test_graph_retargets_onto_the_first_skeleton(graph, motions):
    assert all(m.skeleton is motions[0].skeleton for m in graph.motions)
    # the run (09) keeps its joint angles; only the root translation is scaled
    sk = motions[0].skeleton
    rot = [c for c, (j, d) in enumerate(sk.channel_names) if d.startswith("r")]
    assert np.allclose(graph.motions[2].channels[:, rot], motions[2].channels[:, rot])


def test_stance_matching_when_footplants_are_known(motions):
    from mocapviewer.analysis.footplants import detect_footplants
    fps = [detect_footplants(m) for m in motions]
    g = mg.build_graph(motions, threshold=0.08, footplants=fps)
    assert g.stance_used and g.n_transitions > 0
    lab = [mg.stance_labels(mg.plant_masks(fp, m.n_frames), m.n_frames) for fp, m in zip(fps, motions)]
    h = g.window // 2
    si = np.array([lab[m][f + h] for m, f in zip(g.src_motion, g.src_frame)])
    sj = np.array([lab[m][f + h] for m, f in zip(g.dst_motion, g.dst_frame)])
    assert np.all(si == sj)
    g0 = mg.build_graph(motions, threshold=0.08)
    assert g0.n_candidates > g.n_candidates  # the stance test removed some


def _steps(motion):
    p = motion.global_positions(metres=True)
    return np.linalg.norm(np.diff(p, axis=0), axis=2).max(1)


def rot_steps(motion):
    """(J,) largest frame-to-frame change (degrees) of each joint's local rotation."""
    from mocapviewer.core.kinematics import local_rotations
    from mocapviewer.core.rotations import matrices_to_quats
    q = matrices_to_quats(local_rotations(motion.skeleton, motion.channels))
    d = np.abs(np.sum(q[1:] * q[:-1], -1)).clip(0, 1)
    return np.degrees(2 * np.arccos(d)).max(0)


def check_continuity(g, r, motion=None):
    """Continuity as in the blending issue: each joint's frame-to-frame local rotation at most
    1.5x the largest of the sources, the root speed at most 1.5x the sources'; and the joint
    displacement inside each blend window at most 1.3x the larger of the two source windows'
    own steps (+2 mm), everywhere at most 1.25x the fastest source step."""
    m = r.motion if motion is None else motion
    bound = np.max([rot_steps(x) for x in g.motions], axis=0)
    assert np.all(rot_steps(m) <= 1.5 * bound + 1e-6)
    sp = lambda x: np.linalg.norm(np.diff(x.global_positions()[:, 0], axis=0), axis=1)  # noqa: E731
    assert sp(m).max() <= 1.5 * max(sp(x).max() for x in g.motions)
    out = _steps(m)
    src = [_steps(m) for m in g.motions]
    assert out.max() <= 1.25 * max(s.max() for s in src) + 1e-3
    k = g.window
    for s, t in zip(r.blend_starts, r.transitions):
        a = src[g.src_motion[t]][max(0, g.src_frame[t] - 1):g.src_frame[t] + k]
        b = src[g.dst_motion[t]][max(0, g.dst_frame[t] - 1):g.dst_frame[t] + k]
        seg = out[max(0, s - 1):s + k]
        assert seg.max() <= 1.3 * max(a.max(), b.max()) + 2e-3, (s, t)


def test_random_walk_is_continuous_and_mixes_motions(graph):
    g = graph
    w = syn.random_walk(g, 10.0, seed=3)
    r = syn.render_walk(g, w, frames=1200)
    assert r.motion.n_frames == 1200
    assert len(r.transitions) >= 3
    assert any(g.src_motion[t] != g.dst_motion[t] for t in r.transitions)
    assert len(set(r.source[:, 0].tolist())) >= 2
    check_continuity(g, r)
    # the walk travels (the pieces are placed end to end, not reset to their origins)
    root = r.motion.global_positions(metres=True)[:, 0]
    assert np.linalg.norm(root[-1, [0, 2]] - root[0, [0, 2]]) > 5.0


def test_render_places_pieces_by_the_transition_alignment(graph):
    g = graph
    cross = np.flatnonzero(g.src_motion != g.dst_motion)
    t = int(cross[0])
    i, j, k = int(g.src_frame[t]), int(g.dst_frame[t]), g.window
    ma, mb = int(g.src_motion[t]), int(g.dst_motion[t])
    a0 = max(0, i - 30)
    nb = g.motions[mb].n_frames
    w = syn.Walk([(ma, a0, i - 1), (mb, j + k, min(nb - 1, j + k + 30))], [t])
    r = syn.render_walk(g, w)
    P = r.motion.global_positions()
    PA = g.motions[ma].global_positions()
    PB = g.motions[mb].global_positions()
    n0 = i - a0
    assert np.allclose(P[:n0], PA[a0:i], atol=1e-6)  # before: A unchanged
    R = _ry(g.theta[t])
    tr = np.array([g.x0[t], 0.0, g.z0[t]])
    after = PB[j + k:j + k + (len(P) - n0 - k)] @ R.T + tr
    assert np.allclose(P[n0 + k:], after, atol=1e-5)  # after: B moved by T
    # the last blend frame is B's frame j + k - 1 moved by T
    assert np.allclose(P[n0 + k - 1], PB[j + k - 1] @ R.T + tr, atol=1e-5)
    assert r.blend_starts == [n0]


def test_walk_without_transitions_reproduces_the_source(graph):
    g = graph
    w = syn.Walk([(0, 10, 200)], [])
    r = syn.render_walk(g, w, start_transform=(0.4, 3.0, -1.0))
    P = r.motion.global_positions()
    ref = g.motions[0].global_positions()[10:201] @ _ry(0.4).T + np.array([3.0, 0, -1.0])
    assert np.allclose(P, ref, atol=1e-6)
    ch = r.motion.channels
    assert np.abs(np.diff(ch, axis=0)).max() < 30  # no Euler branch flips


def test_follow_a_straight_path(graph):
    path = np.stack([np.linspace(0.0, 6.0, 30), np.linspace(0.0, 1.0, 30)], 1)
    w, W0, _ = syn.follow_path(graph, path, max_expansions=1500, n_starts=6)
    r = syn.render_walk(graph, w, start_transform=W0)
    err = syn.path_error(r.motion, path)
    assert err["covered"] > 0.95
    assert err["mean"] < 0.15


def test_errors(motions):
    with pytest.raises(mg.GraphError):
        mg.build_graph([], threshold=0.1)
    with pytest.raises(mg.GraphError):
        mg.build_graph(motions, threshold=-1)
    from conftest import DATA
    other = load(DATA / "endorphin" / "skeleton.asf", DATA / "endorphin" / "walking.amc")
    with pytest.raises(mg.GraphError, match="87 channels, not 62"):
        mg.build_graph([motions[0], other], threshold=0.1)
    g = mg.build_graph(motions[:1], threshold=1e-4)
    assert g.n_transitions == 0
    with pytest.raises(mg.GraphError):
        syn.random_walk(g, 5)


# ------------------------------------------------------------------ console
def test_console_build_walk_print_undo():
    from mocapviewer.console import Context, run_line
    from mocapviewer.store import MotionStore
    ctx = Context(MotionStore())
    for f in ("07_01.amc", "07_02.amc", "09_01.amc"):
        assert run_line(ctx, f"load {ASSETS / f}")["ok"]
    r = run_line(ctx, "graph_walk 5")
    assert not r["ok"] and "build_graph" in r["error"]
    r = run_line(ctx, "build_graph 07_01.amc 07_02.amc 09_01.amc -1")
    assert not r["ok"] and "positive" in r["error"]
    r = run_line(ctx, "build_graph 07_01.amc nosuch.amc")
    assert not r["ok"] and "nosuch.amc" in r["error"]
    r = run_line(ctx, "build_graph 07_01.amc 07_02.amc 09_01.amc 0.08")
    assert r["ok"], r
    assert r["result"]["transitions"] > 0 and ctx.store.graph is not None
    p = run_line(ctx, "print_graph")
    assert p["ok"] and len(p["result"]["edge_list"]) == r["result"]["transitions"]
    assert "->" in p["text"]
    w = run_line(ctx, "graph_walk 4 as w4 seed 5")
    assert w["ok"], w
    e = ctx.store.get("w4")
    assert e.motion.n_frames == 480 and e.plants.inherited is not None
    w2 = run_line(ctx, "graph_walk 4 as w4b seed 5")
    np.testing.assert_allclose(ctx.store.get("w4b").motion.channels, e.motion.channels, atol=1e-9)  # seeded (to rounding: FK runs compiled or in numpy as the process warms up)
    assert np.array_equal(ctx.store.get("w4b").source.channels, e.source.channels)
    assert not run_line(ctx, "graph_walk 0")["ok"]
    assert run_line(ctx, "undo")["ok"] and "w4b" not in ctx.store.motions
    assert run_line(ctx, "undo")["ok"] and "w4" not in ctx.store.motions
    assert run_line(ctx, "undo")["ok"] and ctx.store.graph is None
    assert run_line(ctx, "redo")["ok"] and ctx.store.graph is not None
    f = run_line(ctx, "graph_follow_path 07_02.amc as along")
    assert f["ok"], f
    assert f["result"]["path_covered"] > 0.9 and f["result"]["path_error_mean_m"] < 0.3


def test_a_walk_carries_the_drags_of_its_frames():
    """The plants a graph walk inherits come from the frames it plays, the drags with them (a
    dragging forefoot stays a drag, not a hold its clean-up would pin): played frame for frame,
    the carried plants are the source's, drag parts included; the stance labels read the first
    four columns only."""
    from mocapviewer.analysis import footplants as fp
    m = load(ASSETS / "137.asf", ASSETS / "137_16.amc")
    m = m.with_channels(np.ascontiguousarray(m.channels[600:1000]))
    d = fp.detect_footplants(m)
    assert d["left_drag"]
    g = mg.build_graph([m], footplants=[d], threshold=0.08)
    carried = syn._carried_plants(g, np.arange(m.n_frames))
    assert {p: carried[p] for p in fp.PLANT_PARTS} == {p: d[p] for p in fp.PLANT_PARTS}
    masks = mg.plant_masks(d, m.n_frames)
    assert np.array_equal(mg.stance_labels(masks, m.n_frames), mg.stance_labels(masks[:, :4], m.n_frames))


def test_a_build_names_every_motion_unlike_the_first():
    """One error names every motion whose rate or channel layout differs from the first one's
    (a Build press then says all there is to change, not one motion at a time)."""
    from mocapviewer.io.bvh import load_bvh
    from conftest import DATA
    a = load(ASSETS / "07.asf", ASSETS / "07_01.amc")
    slow = a.with_fps(60.0)
    b = load_bvh(DATA / "bvh" / "lafan1.bvh")
    with pytest.raises(mg.GraphError) as e:
        mg.build_graph([a, slow, b], threshold=0.08)
    msg = str(e.value)
    assert "60 fps, not 120" in msg and f"{b.name} (" in msg and "channels, not 62" in msg and "\n" not in msg
