"""Synthesis on a motion graph (Kovar, Gleicher and Pighin 2002): walks and their motions.

``random_walk`` (a given duration) and ``follow_path`` (branch and bound over graph walks on
the squared distance between the walk's root path and the target path at equal arc length,
re-planned every few choice points as in Kovar 2002) produce a ``Walk``: pieces of source
motions joined by transitions.  ``render_walk`` turns it into a Motion: each piece placed by
its accumulated ground-plane transform, the transitions blended over the window (slerp of
the local rotations, lerp of the root position, weights 2(t/k)^3 - 3(t/k)^2 + 1 as in Kovar
2002), and the foot plants carried along.  ``cleanup_footskate`` applies the footskate
clean-up to a rendered walk.  The graph itself (frame distances, transitions, components)
is built by ``analysis/graph.py``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.graph import GraphError, MotionGraph
from ..core.bodyparts import PLANT_PARTS
from ..core.intervals import mask_to_intervals
from ..core.kinematics import channels_from_local_rotations, local_rotations
from ..core.motion import Motion
from ..core.rotations import matrices_to_quats, quat_slerp, quats_to_matrices, yaw_matrices


# ------------------------------------------------------------------------------------------
# walks
# ------------------------------------------------------------------------------------------
@dataclass
class Walk:
    """Pieces of source motions joined by transitions.  ``pieces[p] = (motion, a, b)``: frames
    a..b (inclusive; empty when b < a) shown unblended; ``trans[p]`` (index into the graph's
    transitions) joins piece p to piece p + 1: the blend window starts at A's frame b + 1."""
    pieces: list
    trans: list

    def n_frames(self, window: int) -> int:
        return int(sum(max(0, b - a + 1) for _, a, b in self.pieces) + window * len(self.trans))


def _rng(seed):
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


def _pick(g: MotionGraph, opts: np.ndarray, m: int, rng, prefer_other: float) -> int:
    w = np.where(g.dst_motion[opts] != m, prefer_other, 1.0)
    return int(rng.choice(opts, p=w / w.sum()))


def random_walk(g: MotionGraph, seconds: float, seed=None, prefer_other: float = 4.0,
                p_transition: float = 0.3, start: tuple[int, int] | None = None,
                min_piece_s: float = 0.25) -> Walk:
    """A random walk of ``seconds`` (rounded up to whole frames).

    The loop runs over choice points (frames with transitions leaving them), never over
    frames.  At each one the walk takes a transition with probability ``p_transition``
    (always when going on would leave the component); transitions to another motion are
    ``prefer_other`` times as likely as ones within the same motion; after a transition at
    least ``min_piece_s`` of the target motion plays unblended when the component allows."""
    if g.n_transitions == 0:
        raise GraphError("the graph has no transitions (raise the threshold or add motions)")
    if not seconds > 0:
        raise GraphError(f"the duration must be positive, found {seconds}")
    rng = _rng(seed)
    need = int(math.ceil(seconds * g.fps - 1e-9))
    comp = g.in_component
    tf = g.transitions_from()
    nxt = g.next_choice()
    if start is None:
        cur = int(rng.choice(np.flatnonzero(comp)))
    else:
        cur = int(g.global_frame(*start))
        if not comp[cur]:
            raise GraphError("the start frame is not in the graph's strongly connected component")
    m = int(g.split(cur)[0])
    end_of = g.offsets + np.array([mm.n_frames for mm in g.motions])  # one past each motion
    k = g.window
    min_piece = int(round(min_piece_s * g.fps))
    pieces, trans, total = [], [], 0
    c = int(nxt[cur])
    while True:
        off = int(g.offsets[m])
        if c < 0:
            raise GraphError("internal: the walk left the component")
        if total + (c - cur + 1) >= need:
            pieces.append((m, cur - off, cur - off + (need - total) - 1))
            break
        go_on = c + 1 < end_of[m] and comp[c + 1]
        if go_on and (c - cur + 1 < min_piece or rng.random() >= p_transition):
            c = int(nxt[c + 1])
            continue
        t = _pick(g, tf[c], m, rng, prefer_other)
        pieces.append((m, cur - off, c - off))
        trans.append(t)
        total += c - cur + 1 + k
        m = int(g.dst_motion[t])
        v = int(g.offsets[m] + g.dst_frame[t] + k - 1)
        cur = v + 1
        if total >= need:
            pieces.append((m, cur - int(g.offsets[m]), cur - int(g.offsets[m]) - 1))
            break
        c = int(nxt[v])
    return Walk(pieces, trans)


# ------------------------------------------------------------------------------------------
# rendering a walk
# ------------------------------------------------------------------------------------------
def transition_weights(k: int) -> np.ndarray:
    """Weight of B over the k blend frames: 1 - (2 s^3 - 3 s^2 + 1), s = (p + 1) / k (Kovar 2002);
    the last blend frame is B exactly."""
    s = (np.arange(k) + 1.0) / k
    return 1.0 - (2 * s ** 3 - 3 * s ** 2 + 1)


def compose(W, T):
    """W o T for ground-plane transforms (theta, x, z): first T, then W."""
    th, x, z = W
    c, s = math.cos(th), math.sin(th)
    return (th + T[0], x + c * T[1] + s * T[2], z - s * T[1] + c * T[2])


def _wrap180(a):
    return (a + 180.0) % 360.0 - 180.0


def root_channels(skel, L0: np.ndarray, template: np.ndarray) -> np.ndarray:
    """Root rotation channels (F, ndof) for root rotations ``L0`` (F, 3, 3), continuous over
    frames: of the two Euler solutions the one with the smaller tilt angles (the axes that are
    not vertical) is taken, then each angle is unwrapped and put on the branch of the
    template's first frame."""
    from scipy.spatial.transform import Rotation
    root = skel.joints[0]
    order = root.rotation_order
    cols = [int(skel.channel_offset[0]) + root.dofs.index("r" + c) for c in order]
    if len(order) != 3:
        out = channels_from_local_rotations(skel, np.broadcast_to(L0[:, None], (len(L0), skel.n_joints, 3, 3)),
                                            template, joints=[0])
        return out[:, cols]
    M = skel.Cinv[0][None] @ L0 @ skel.C[0][None]
    e1 = Rotation.from_matrix(M).as_euler(order, degrees=True)
    e2 = np.stack([e1[:, 0] + 180.0, 180.0 - e1[:, 1], e1[:, 2] + 180.0], 1)
    up = skel.Cinv[0] @ np.array([0.0, 1.0, 0.0])
    vert = "xyz"[int(np.argmax(np.abs(up)))]
    tilt = [n for n, c in enumerate(order) if c != vert]
    c1 = np.abs(_wrap180(e1[:, tilt])).sum(1)
    c2 = np.abs(_wrap180(e2[:, tilt])).sum(1)
    e = np.where((c2 < c1)[:, None], e2, e1)
    e = np.unwrap(e, period=360.0, axis=0)
    ref = template[0, cols]
    e += 360.0 * np.round((ref - e[0]) / 360.0)[None, :]
    return e


def _all_channels(g: MotionGraph) -> np.ndarray:
    a = g.stats.get("_channels")
    if a is None:
        a = np.concatenate([m.channels for m in g.motions])
        g.stats["_channels"] = a
    return a


def _root_xz_m(g: MotionGraph) -> np.ndarray:
    a = g.stats.get("_rootxz")
    if a is None:
        a = np.concatenate([m.global_positions(metres=True)[:, 0, :][:, [0, 2]] for m in g.motions])
        g.stats["_rootxz"] = a
    return a


@dataclass
class Rendered:
    motion: Motion
    footplants: dict | None     # {part: [[s, e], ...]} carried over from the sources
    source: np.ndarray          # (F, 2) (motion, frame) each output frame mostly comes from
    blend_starts: list          # output frame where each transition's blend window starts
    transitions: list           # graph transition indices used, in order


@dataclass
class _WalkFrames:
    """Per output frame of a walk: the global source frames of A and B (equal outside blend
    windows), the piece whose transform places each, B's blend weight (0 outside blend
    windows); and the output frame where each blend window starts."""
    src_a: np.ndarray
    src_b: np.ndarray
    piece_a: np.ndarray
    piece_b: np.ndarray
    alpha: np.ndarray
    starts: list


def _walk_frames(g: MotionGraph, walk: Walk, frames: int | None) -> _WalkFrames:
    k = g.window
    alpha_k = transition_weights(k)
    srcA, srcB, wA, wB, al, starts = [], [], [], [], [], []
    n = 0
    for p, (m, a, b) in enumerate(walk.pieces):
        off = int(g.offsets[m])
        if b >= a:
            r = off + np.arange(a, b + 1)
            srcA.append(r); srcB.append(r); wA.append(np.full(len(r), p)); wB.append(np.full(len(r), p))
            al.append(np.zeros(len(r)))
            n += len(r)
        if p < len(walk.trans):
            t = walk.trans[p]
            if int(g.src_motion[t]) != m or int(g.src_frame[t]) != b + 1:
                raise GraphError("internal: a walk piece does not end where its transition starts")
            ra = off + int(g.src_frame[t]) + np.arange(k)
            rb = int(g.offsets[g.dst_motion[t]]) + int(g.dst_frame[t]) + np.arange(k)
            srcA.append(ra); srcB.append(rb); wA.append(np.full(k, p)); wB.append(np.full(k, p + 1))
            al.append(alpha_k)
            starts.append(n)
            n += k
    cols = [np.concatenate(x) for x in (srcA, srcB, wA, wB, al)]
    if frames is not None:
        cols = [x[:frames] for x in cols]
        starts = [s for s in starts if s < frames]
    return _WalkFrames(*cols, starts)


def _piece_transforms(g: MotionGraph, walk: Walk, start_transform) -> np.ndarray:
    """(pieces, 3) ground-plane transform (theta, x, z; file units) placing each piece."""
    W = [tuple(start_transform)]
    for t in walk.trans:
        W.append(compose(W[-1], (float(g.theta[t]), float(g.x0[t]), float(g.z0[t]))))
    return np.array(W)


def _root_translation_cols(skel) -> list:
    root = skel.joints[0]
    o0 = int(skel.channel_offset[0])
    return [o0 + root.dofs.index(d) if d in root.dofs else -1 for d in ("tx", "ty", "tz")]


def _placed(skel, ch: np.ndarray, W: np.ndarray):
    """Local rotations of ``ch`` with the root turned by each frame's transform W (F, 3), and
    the root positions moved by it."""
    L = local_rotations(skel, ch)
    R = yaw_matrices(W[:, 0])
    L[:, 0] = R @ L[:, 0]
    pos = np.zeros((len(ch), 3))
    for kk, c in enumerate(_root_translation_cols(skel)):
        if c >= 0:
            pos[:, kk] = ch[:, c]
    pos = np.einsum("fij,fj->fi", R, pos) + np.stack([W[:, 1], np.zeros(len(ch)), W[:, 2]], 1)
    return L, pos


def _blended_channels(skel, fr: _WalkFrames, chA: np.ndarray, chB: np.ndarray, W: np.ndarray):
    """Channels of the walk's frames: A placed, and inside blend windows A and B placed and
    blended (slerp of the local rotations, lerp of the root position)."""
    LA, pA = _placed(skel, chA, W[fr.piece_a])
    bl = fr.alpha > 0
    out = np.array(chA)
    L0 = LA[:, 0].copy()
    pos = pA
    if bl.any():
        LB, pB = _placed(skel, chB[bl], W[fr.piece_b[bl]])
        t = fr.alpha[bl]
        q = quat_slerp(matrices_to_quats(LA[bl]), matrices_to_quats(LB), t[:, None])
        Lb = quats_to_matrices(q)
        tmpl = np.where((t >= 0.5)[:, None], chB[bl], chA[bl])
        out[bl] = channels_from_local_rotations(skel, Lb, tmpl, joints=range(1, skel.n_joints))
        L0[bl] = Lb[:, 0]
        pos = pA.copy()
        pos[bl] = (1 - t)[:, None] * pA[bl] + t[:, None] * pB
    root = skel.joints[0]
    if root.rotation_order:
        o0 = int(skel.channel_offset[0])
        cols = [o0 + root.dofs.index("r" + c) for c in root.rotation_order]
        out[:, cols] = root_channels(skel, L0, chA)
    for kk, c in enumerate(_root_translation_cols(skel)):
        if c >= 0:
            out[:, c] = pos[:, kk]
    return out


def _carried_plants(g: MotionGraph, main_src: np.ndarray) -> dict | None:
    """Foot plants of the output frames, taken from the frame each mostly comes from (the
    drags too: a walk made of a dragging foot keeps it a drag, not a hold)."""
    if not any(p is not None for p in g.plants):
        return None
    allp = np.concatenate([p if p is not None else np.zeros((m.n_frames, len(PLANT_PARTS)), bool)
                           for p, m in zip(g.plants, g.motions)])
    P = allp[main_src]
    return {part: mask_to_intervals(P[:, n]) for n, part in enumerate(PLANT_PARTS)}


def render_walk(g: MotionGraph, walk: Walk, name: str = "graph_walk", frames: int | None = None,
                start_transform=(0.0, 0.0, 0.0)) -> Rendered:
    """Channels of a walk on the graph's skeleton (see the module docstring).

    ``start_transform`` (theta, x, z in file units) places the first piece; ``frames`` trims."""
    fr = _walk_frames(g, walk, frames)
    allch = _all_channels(g)
    out = _blended_channels(g.skeleton, fr, allch[fr.src_a], allch[fr.src_b],
                            _piece_transforms(g, walk, start_transform))
    motion = Motion(g.skeleton, out, fps=g.fps, name=name)
    main_src = np.where(fr.alpha < 0.5, fr.src_a, fr.src_b)
    ms, fs = g.split(main_src)
    return Rendered(motion, _carried_plants(g, main_src), np.stack([ms, fs], 1), fr.starts,
                    list(walk.trans[:len(fr.starts)]))


# ------------------------------------------------------------------------------------------
# path following (branch and bound on the path error)
# ------------------------------------------------------------------------------------------
class _Path:
    def __init__(self, pts: np.ndarray):
        pts = np.asarray(pts, float)
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        keep = np.concatenate([[True], seg > 1e-9])
        self.p = pts[keep]
        self.s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.p, axis=0), axis=1))])
        self.length = float(self.s[-1])

    def at(self, s):
        s = np.clip(s, 0.0, self.length)
        return np.stack([np.interp(s, self.s, self.p[:, 0]), np.interp(s, self.s, self.p[:, 1])], -1)


def _xz(W, p):
    th, x, z = W
    c, s = math.cos(th), math.sin(th)
    return np.stack([c * p[:, 0] + s * p[:, 1] + x, -s * p[:, 0] + c * p[:, 1] + z], 1)



class _PathSearch:
    """Branch and bound over graph walks that follow a ground path (see ``follow_path``).

    A state is (node, W, motion): the last frame shown (global), the ground-plane transform
    (theta, x, z; metres) placing the current piece, and its motion.  An action goes on to the
    next choice point or takes a transition; its frames' root positions are scored against
    the path."""

    def __init__(self, g: MotionGraph, P: _Path, horizon_s, max_branch, progress_weight, min_speed, min_go_s):
        self.g, self.P = g, P
        self.max_branch, self.progress_weight = max_branch, progress_weight
        self.mpu = g.skeleton.metres_per_unit
        self.rx = _root_xz_m(g)
        self.comp, self.tf, self.nxt = g.in_component, g.transitions_from(), g.next_choice()
        self.end_of = g.offsets + np.array([mm.n_frames for mm in g.motions])
        self.k = g.window
        sp = np.linalg.norm(np.diff(self.rx, axis=0), axis=1)
        sp[self.end_of[:-1] - 1] = 0.0  # no step across motions
        self.vmax_dt = float(sp.max()) * 1.05 + 1e-6
        moving = sp[sp > 0.2 * np.median(sp[sp > 0])] if np.any(sp > 0) else sp
        self.vmin_dt = min_speed * float(np.median(moving)) if len(moving) else 0.0
        self.alpha_k = transition_weights(self.k)
        self.horizon = int(round(horizon_s * g.fps))
        self.look_n = int(0.5 * g.fps)
        self.min_go = int(round(min_go_s * g.fps))

    def placed(self, s0: int):
        """The state starting at global frame s0, placed at the path's start heading along it,
        and its root position there."""
        g, P, rx = self.g, self.P, self.rx
        m0 = int(g.split(s0)[0])
        look = min(int(self.end_of[m0]) - 1, s0 + self.look_n)
        hd = rx[look] - rx[s0]
        pd = P.at(min(P.length, 0.5)) - P.p[0]
        th = math.atan2(pd[0], pd[1]) - math.atan2(hd[0], hd[1])  # R_y(th) adds th to atan2(x, z)
        c, s = math.cos(th), math.sin(th)
        r0 = rx[s0]
        W0 = (th, P.p[0, 0] - (c * r0[0] + s * r0[1]), P.p[0, 1] - (-s * r0[0] + c * r0[1]))
        return (s0, W0, m0), _xz(W0, rx[s0:s0 + 1])[0]

    def cost_of(self, xz, prev, L0, n0):
        """(cost, arc length after, last position) of root positions ``xz`` after ``prev``,
        arc length L0 and n0 frames."""
        d = np.linalg.norm(np.diff(np.vstack([prev[None], xz]), axis=0), axis=1)
        L = L0 + np.cumsum(d)
        # the target runs ahead at least at v_min: standing still or lagging costs
        s_t = np.maximum(L, self.vmin_dt * (n0 + np.arange(1, len(xz) + 1)))
        e = np.sum((self.P.at(s_t) - xz) ** 2) + self.progress_weight * np.sum(np.maximum(0.0, self.vmax_dt - d))
        return float(e), (L[-1] if len(L) else L0), (xz[-1] if len(xz) else prev)

    def _go_on(self, c_node, Wm, mcur):
        """Going on to the next choice point at least min_go frames ahead (fewer, longer
        actions: a deeper effective horizon for the same number of expansions)."""
        comp, nxt, end = self.comp, self.nxt, self.end_of[mcur]
        if not (c_node + 1 < end and comp[c_node + 1]):
            return None
        c2 = int(nxt[c_node + 1])
        while c2 >= 0 and c2 - c_node < self.min_go and c2 + 1 < end and comp[c2 + 1] and nxt[c2 + 1] >= 0:
            c2 = int(nxt[c2 + 1])
        return ("go", -1, _xz(Wm, self.rx[c_node + 1:c2 + 1]), c2, Wm, mcur) if c2 >= 0 else None

    def actions(self, state):
        """(kind, transition, frames xz (n, 2) world metres, new node, new W, new motion)."""
        g, rx, k, a = self.g, self.rx, self.k, self.alpha_k
        c_node, Wm, mcur = state
        go = self._go_on(c_node, Wm, mcur)
        out = [go] if go is not None else []
        for t in self.tf.get(c_node, np.zeros(0, int)):
            t = int(t)
            W2 = compose(Wm, (float(g.theta[t]), float(g.x0[t]) * self.mpu, float(g.z0[t]) * self.mpu))
            m2 = int(g.dst_motion[t])
            ra = int(g.offsets[mcur]) + int(g.src_frame[t]) + np.arange(k)
            rb = int(g.offsets[m2]) + int(g.dst_frame[t]) + np.arange(k)
            blend = (1 - a)[:, None] * _xz(Wm, rx[ra]) + a[:, None] * _xz(W2, rx[rb])
            v = int(rb[-1])
            c2 = int(self.nxt[v])
            out.append(("tr", t, np.vstack([blend, _xz(W2, rx[v + 1:c2 + 1])]), c2, W2, m2))
        return out

    def plan(self, state, prev, Lc, budget, n_done=0):
        """[cost, actions] of the best walk of ``horizon`` frames from ``state`` (at most
        ``budget`` expansions); actions None when nothing was found."""
        self._best, self._exp, self._budget = [math.inf, None], 0, budget
        self._dfs(state, prev, Lc, 0.0, self.horizon, [], n_done)
        return self._best

    def _dfs(self, st, prv, L0, e0, left, seq, n0):
        if e0 >= self._best[0] or self._exp > self._budget:
            return
        self._exp += 1
        scored = []
        for act in self.actions(st):
            e, L1, p1 = self.cost_of(act[2][:left], prv, L0, n0)
            scored.append((e + e0, L1, p1, act))
        # best first; going on is always kept, of the transitions the max_branch - 1 best
        scored.sort(key=lambda x: x[0])
        go = [x for x in scored if x[3][0] == "go"]
        scored = go + [x for x in scored if x[3][0] != "go"][:self.max_branch - 1]
        scored.sort(key=lambda x: x[0])
        for e, L1, p1, (kind, t, xz, node, W2, m2) in scored:
            if e >= self._best[0]:
                continue
            step = seq + [(kind, t, node, len(xz), W2, m2, xz)]
            if len(xz) >= left or L1 >= self.P.length:
                self._best = [e, step]
            else:
                self._dfs((node, W2, m2), p1, L1, e, left - len(xz), step, n0 + len(xz))


def _start_frames(S: _PathSearch, n_starts: int) -> list:
    """Choice points to plan from: the ``n_starts`` whose own next ``horizon`` frames (no
    transition), placed at the path's start, follow the path best, and as many spread over
    the moving ones, for variety."""
    cps = np.array(sorted(S.tf), dtype=np.int64)
    ends = S.end_of[S.g.split(cps)[0]] - 1
    score = np.full(len(cps), np.inf)
    for n_, c0 in enumerate(cps):  # loop over choice points (not frames)
        seg = S.rx[c0:min(int(ends[n_]), c0 + S.horizon) + 1]
        if len(seg) < S.look_n:
            continue
        st, pv = S.placed(int(c0))
        e, _, _ = S.cost_of(_xz(st[1], seg[1:]), pv, 0.0, 0)
        score[n_] = (e + S.progress_weight * S.vmax_dt * (S.horizon - len(seg) + 1)) / S.horizon
    order = np.argsort(score)
    starts = [int(cps[x]) for x in order[:n_starts] if np.isfinite(score[x])]
    ok = np.isfinite(score)
    pool = cps[ok] if ok.any() else cps
    starts += [int(x) for x in pool[np.linspace(0, len(pool) - 1, min(n_starts, len(pool))).astype(int)]]
    return starts


def _best_start(S: _PathSearch, starts: list, budget: int):
    """(state, root position) of the start whose first plan costs least."""
    best = None
    for s0 in starts:
        st, pv = S.placed(s0)
        b = S.plan(st, pv, 0.0, budget)
        if b[1] is not None and (best is None or b[0] < best[0]):
            best = (b[0], st, pv)
    if best is None:
        raise GraphError("no walk can start on the path")
    return best[1], best[2]


def _committed_actions(S: _PathSearch, state, prev, max_expansions: int) -> list:
    """Plan, keep the first half of the best plan, and plan again from its end, until the
    walk's arc length reaches the end of the path: [(kind, transition, node, frames)]."""
    committed = []
    Lc = 0.0
    nframes = 1
    max_frames = int(S.P.length / S.vmax_dt * 6 + 10 * S.g.fps)
    while Lc < S.P.length and nframes < max_frames:
        best = S.plan(state, prev, Lc, max_expansions, nframes - 1)
        if best[1] is None:
            break
        got = 0
        for kind, t, node, nf, W2, m2, xz in best[1]:
            committed.append((kind, t, node, nf))
            _, Lc, prev = S.cost_of(xz, prev, Lc, nframes - 1)
            nframes += nf
            got += nf
            state = (node, W2, m2)
            if got >= S.horizon // 2 or Lc >= S.P.length:
                break
    return committed


def _as_walk(g: MotionGraph, s0: int, m0: int, committed: list) -> Walk:
    """The committed actions, starting at global frame s0 of motion m0, as a Walk."""
    pieces, trans = [], []
    mcur = m0
    a = s0 - int(g.offsets[m0])
    b = a
    for kind, t, node, nf in committed:
        if kind == "go":
            b = node - int(g.offsets[mcur])
        else:
            pieces.append((mcur, a, b))
            trans.append(t)
            mcur = int(g.dst_motion[t])
            a = int(g.dst_frame[t]) + g.window
            b = node - int(g.offsets[mcur])
    pieces.append((mcur, a, b))
    return Walk(pieces, trans)


def follow_path(g: MotionGraph, path_xz_m: np.ndarray, horizon_s: float = 2.0, max_branch: int = 4,
                progress_weight: float = 0.05, max_expansions: int = 3000, start: tuple | None = None,
                n_starts: int = 8, min_speed: float = 0.6, min_go_s: float = 0.25):
    """A walk whose root follows the ground path ``path_xz_m`` ((M, 2) x, z in metres).

    Kovar-style: branch and bound over graph walks of ``horizon_s`` seconds minimising

        sum_f |P(s_f) - r_f|^2  +  progress_weight * sum_f (v_max dt - |r_f - r_f-1|)

    (r the walk's root, s its arc length so far, P the path at that arc length).  The second
    term is never negative (v_max is above every root speed of the data), so partial costs
    only grow and bounding is exact; it stops the search from standing still at the start,
    where the first term alone is zero.  The first half of the best walk is kept and the
    search runs again, until the walk's arc length reaches the end of the path.  The start:
    every choice point is placed at the path's start heading along it and scored by how well
    its own next frames follow the path; the best first plan of the ``n_starts`` best wins.
    Returns ``(walk, start_transform, frames)`` for ``render_walk`` (the transform in file
    units)."""
    if g.n_transitions == 0:
        raise GraphError("the graph has no transitions (raise the threshold or add motions)")
    P = _Path(path_xz_m)
    if P.length <= 0:
        raise GraphError("the path has no length")
    S = _PathSearch(g, P, horizon_s, max_branch, progress_weight, min_speed, min_go_s)
    if start is not None:
        s0 = int(g.global_frame(*start))
        if not S.comp[s0]:
            raise GraphError("the start frame is not in the graph's strongly connected component")
        starts = [s0]
    else:
        starts = _start_frames(S, n_starts)
    state, prev = _best_start(S, starts, max_expansions // 4)
    s0, W0, m0 = state
    walk = _as_walk(g, s0, m0, _committed_actions(S, state, prev, max_expansions))
    mpu = S.mpu
    return walk, (W0[0], W0[1] / mpu, W0[2] / mpu), None


def path_error(motion: Motion, path_xz_m: np.ndarray) -> dict:
    """Distance (metres) from each root position of ``motion`` to the polyline path: mean, max,
    and the fraction of the path's length covered."""
    P = _Path(path_xz_m)
    r = motion.global_positions(metres=True)[:, 0][:, [0, 2]]
    a, b = P.p[:-1], P.p[1:]
    ab = b - a
    ll = np.maximum((ab * ab).sum(1), 1e-12)
    t = np.clip(((r[:, None, :] - a[None]) * ab[None]).sum(-1) / ll[None], 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    d = np.linalg.norm(r[:, None, :] - proj, axis=-1)
    best = np.argmin(d, 1)
    dmin = d[np.arange(len(r)), best]
    s_proj = P.s[best] + t[np.arange(len(r)), best] * np.sqrt(ll[best])
    return {"mean": float(dmin.mean()), "max": float(dmin.max()), "covered": float(s_proj.max() / P.length)}


def cleanup_footskate(motion: Motion, footplants: dict | None):
    """The footskate clean-up of a rendered walk (editing.footskate.cleanup_or_keep):
    (motion, applied, message)."""
    from .footskate import cleanup_or_keep
    return cleanup_or_keep(motion, footplants)
