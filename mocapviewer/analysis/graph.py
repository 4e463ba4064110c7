"""Motion graphs (Kovar, Gleicher and Pighin 2002) over a set of motions.

Frame distance
    For a frame i of motion A and j of motion B, take the joint positions (metres) over a
    window of ``k`` frames starting at each (default 1/3 s), sampled at ``samples`` instants,
    as two point clouds p and p' with weights w (sum 1).  The distance is

        D(i, j) = min over (theta, x0, z0) of  sum_n w_n |p_n - T p'_n|^2

    where T rotates about the vertical (y) by theta and translates by (x0, 0, z0).  With the
    x and z coordinates centred on their weighted means (y is left alone: T does not move
    it), the optimum has the closed form

        a = sum w (x x' + z z'),  b = sum w (x z' - z x'),  theta = atan2(b, a)
        D = |p~|^2 + |p~'|^2 - 2 sum w y y' - 2 sqrt(a^2 + b^2)

    (the same theta and translation as Kovar's formula).  a, b and the y term are dot
    products of per-frame feature vectors, so all pairs come from three float32 matrix
    products per block (``distance_blocks``): no Python loop over frame pairs, and memory
    bounded by the block size.  Distances are reported as the RMS point distance in
    metres, ``sqrt(D)``.

Graph
    Transition candidates are the local minima of the distance matrix (3x3 neighbourhood,
    within the same pair of motions) below a threshold; when foot plants are known both
    frames must have the same stance (left, right, double support or flight).  A candidate
    (i, j) means: blend A[i .. i+k-1] into the aligned B[j .. j+k-1], then go on with
    B[j+k].  On the frame graph (a node is "frame f was the last one shown") it is the edge
    (i - 1) -> (j + k - 1); frame f -> f + 1 are the natural edges.  Only the largest strongly
    connected component (scipy.sparse.csgraph) is kept, so no walk dead-ends.

Synthesis
    ``random_walk`` (a given duration) and ``follow_path`` (branch and bound over graph walks
    on the squared distance between the walk's root path and the target path at equal arc
    length, re-planned every few choice points as in Kovar 2002) produce a ``Walk``:
    pieces of source motions joined by transitions.  ``render_walk`` turns it into a Motion:
    each piece placed by its accumulated ground-plane transform, the transitions blended
    over the window (slerp of the local rotations, lerp of the root position, weights
    2(t/k)^3 - 3(t/k)^2 + 1 as in Kovar 2002), and the foot plants carried along.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..core.bodyparts import FOOT_PARTS
from ..core.intervals import mask_to_intervals
from ..core.kinematics import channels_from_local_rotations, local_rotations
from ..core.motion import Motion
from ..core.rotations import matrices_to_quats, quats_to_matrices

DEFAULT_WINDOW_S = 1.0 / 3.0
DEFAULT_SAMPLES = 10          # instants per window (every 4th frame at 120 Hz)
DEFAULT_THRESHOLD = 0.06      # metres, RMS point distance after alignment
DEFAULT_BLOCK = 2048
# end points that are noisy or redundant in CMU/HDM05 skeletons (weight 0)
LOW_WEIGHT = ("lfingers", "rfingers", "lthumb", "rthumb", "lhand", "rhand")
STANCE_NAMES = {0: "unknown", 1: "left", 2: "right", 3: "double", 4: "flight"}


class GraphError(ValueError):
    pass


# ------------------------------------------------------------------------------------------
# point-cloud features
# ------------------------------------------------------------------------------------------
@dataclass
class Features:
    """Per-frame feature vectors of the window point clouds (float32, rows = frames with a
    full window).  ``motion`` and ``frame`` say where each row comes from; ``centroid`` is
    the weighted (x, z) centroid of the window, needed to recover the translation."""
    U: np.ndarray        # (N, 2P)  sqrt(w) * [x~, z~]
    V: np.ndarray        # (N, 2P)  sqrt(w) * [z~, -x~]
    Y: np.ndarray        # (N, P)   sqrt(w) * y
    norm: np.ndarray     # (N,)     |U|^2 + |Y|^2
    centroid: np.ndarray  # (N, 2)  weighted mean x, z (metres)
    motion: np.ndarray   # (N,) int index of the motion
    frame: np.ndarray    # (N,) int frame within the motion
    window: int          # k, frames
    samples: int

    @property
    def n(self) -> int:
        return int(self.U.shape[0])

    def take(self, rows) -> "Features":
        rows = np.asarray(rows)
        return Features(self.U[rows], self.V[rows], self.Y[rows], self.norm[rows], self.centroid[rows],
                        self.motion[rows], self.frame[rows], self.window, self.samples)

    def __deepcopy__(self, memo):
        return self


def joint_weights(joint_names, weights: dict | None = None) -> np.ndarray:
    """Default joint weights: 1, and 0 for fingers, thumbs and hands (noisy end points);
    ``weights`` {name: w} overrides."""
    w = np.array([0.0 if n in LOW_WEIGHT else 1.0 for n in joint_names])
    for n, v in (weights or {}).items():
        if n in joint_names:
            w[list(joint_names).index(n)] = float(v)
    if not np.any(w > 0):
        raise GraphError("every joint weight is zero")
    return w


def window_frames(fps: float, window_s: float = DEFAULT_WINDOW_S) -> int:
    return max(2, int(round(window_s * fps)))


def cloud_features(positions: np.ndarray, window: int, samples: int = DEFAULT_SAMPLES,
                   weights: np.ndarray | None = None, motion_index: int = 0) -> Features:
    """Features of every full window of one motion.

    ``positions`` (F, J, 3) in metres, y up; ``window`` k frames; ``samples`` instants taken
    evenly over the window; ``weights`` (J,) joint weights (normalised here with the sample
    count so that the weights of one cloud sum to 1)."""
    pos = np.asarray(positions, dtype=np.float64)
    F, J = pos.shape[:2]
    nvalid = F - window + 1
    if nvalid <= 0:
        empty = np.zeros((0, 0), np.float32)
        return Features(empty, empty, empty, np.zeros(0, np.float32), np.zeros((0, 2)),
                        np.zeros(0, int), np.zeros(0, int), window, samples)
    samples = max(1, min(int(samples), window))
    offs = np.unique(np.round(np.linspace(0, window - 1, samples)).astype(int))
    S = len(offs)
    jw = np.ones(J) if weights is None else np.asarray(weights, dtype=np.float64)
    keep = np.flatnonzero(jw > 0)
    jw = jw[keep]
    w = np.repeat(jw[None, :], S, axis=0)  # (S, Jk)
    w = (w / w.sum()).reshape(-1)  # (P,)
    idx = np.arange(nvalid)[:, None] + offs[None, :]  # (N, S)
    cloud = pos[idx][:, :, keep, :].reshape(nvalid, -1, 3)  # (N, P, 3)
    x, y, z = cloud[..., 0], cloud[..., 1], cloud[..., 2]
    cx = x @ w
    cz = z @ w
    xt = x - cx[:, None]
    zt = z - cz[:, None]
    sw = np.sqrt(w)[None, :]
    U = np.concatenate([xt * sw, zt * sw], axis=1)
    V = np.concatenate([zt * sw, -xt * sw], axis=1)
    Y = y * sw
    norm = (U * U).sum(1) + (Y * Y).sum(1)
    return Features(U.astype(np.float32), V.astype(np.float32), Y.astype(np.float32), norm.astype(np.float32),
                    np.stack([cx, cz], 1), np.full(nvalid, motion_index), np.arange(nvalid), window, S)


def concat_features(parts: list[Features]) -> Features:
    parts = [p for p in parts if p.n]
    if not parts:
        raise GraphError("no motion is long enough for one window")
    P = {p.U.shape[1] for p in parts}
    if len(P) != 1:
        raise GraphError("the motions give point clouds of different sizes (joint sets differ)")
    return Features(np.concatenate([p.U for p in parts]), np.concatenate([p.V for p in parts]),
                    np.concatenate([p.Y for p in parts]), np.concatenate([p.norm for p in parts]),
                    np.concatenate([p.centroid for p in parts]), np.concatenate([p.motion for p in parts]),
                    np.concatenate([p.frame for p in parts]), parts[0].window, parts[0].samples)


# ------------------------------------------------------------------------------------------
# distances
# ------------------------------------------------------------------------------------------
def block_distance(fa: Features, ra: slice, fb: Features, rb: slice) -> np.ndarray:
    """RMS aligned distance (metres, float32) between rows ``ra`` of ``fa`` and ``rb`` of ``fb``."""
    Ua, Ya, na = fa.U[ra], fa.Y[ra], fa.norm[ra]
    Ub, Vb, Yb, nb = fb.U[rb], fb.V[rb], fb.Y[rb], fb.norm[rb]
    m = Ub.shape[0]
    AB = Ua @ np.concatenate([Ub, Vb]).T  # (na, 2m): a then b
    a, b = AB[:, :m], AB[:, m:]
    D = Ya @ Yb.T
    D *= -2.0
    D += na[:, None]
    D += nb[None, :]
    D -= 2.0 * np.hypot(a, b)
    np.maximum(D, 0.0, out=D)
    np.sqrt(D, out=D)
    return D


def block_alignment(fa: Features, ia, fb: Features, jb):
    """(theta, x0, z0) of the transform T that maps window jb of fb onto window ia of fa
    (rotation about +y by theta, then translation by (x0, z0) metres); vectorized over pairs."""
    ia = np.asarray(ia)
    jb = np.asarray(jb)
    Ua = fa.U[ia].astype(np.float64)
    a = np.einsum("np,np->n", Ua, fb.U[jb].astype(np.float64))
    b = np.einsum("np,np->n", Ua, fb.V[jb].astype(np.float64))
    th = np.arctan2(b, a)
    c, s = np.cos(th), np.sin(th)
    ax, az = fa.centroid[ia, 0], fa.centroid[ia, 1]
    bx, bz = fb.centroid[jb, 0], fb.centroid[jb, 1]
    x0 = ax - (c * bx + s * bz)
    z0 = az - (-s * bx + c * bz)
    return th, x0, z0


def block_ranges(n: int, block: int):
    return [(s, min(n, s + block)) for s in range(0, n, block)]


def distance_blocks(feat: Features, block: int = DEFAULT_BLOCK, symmetric: bool = True):
    """Yield ``(r0, c0, D)`` float32 blocks of the all-pairs distance matrix.  With
    ``symmetric`` only blocks with c0 >= r0 are produced (D is symmetric)."""
    rngs = block_ranges(feat.n, block)
    for bi, (r0, r1) in enumerate(rngs):
        for bj, (c0, c1) in enumerate(rngs):
            if symmetric and bj < bi:
                continue
            yield r0, c0, block_distance(feat, slice(r0, r1), feat, slice(c0, c1))


def distance_matrix(feat: Features, block: int = DEFAULT_BLOCK, out: np.ndarray | None = None) -> np.ndarray:
    """The full (N, N) float32 distance matrix, assembled from symmetric blocks.  ``out`` may
    be a preallocated array or a ``np.memmap`` for sets too large for memory."""
    n = feat.n
    if out is None:
        out = np.empty((n, n), np.float32)
    for r0, c0, D in distance_blocks(feat, block, symmetric=True):
        r1, c1 = r0 + D.shape[0], c0 + D.shape[1]
        out[r0:r1, c0:c1] = D
        if c0 != r0:
            out[c0:c1, r0:r1] = D.T
    return out


def naive_distance(pa: np.ndarray, pb: np.ndarray, w: np.ndarray) -> float:
    """Reference: direct minimisation of sum w |pa - T pb|^2 over theta by dense sampling then
    a local refinement (for tests and the benchmark; one pair at a time)."""
    from scipy.optimize import minimize_scalar
    w = np.asarray(w, float) / np.sum(w)

    def cost(th):
        c, s = math.cos(th), math.sin(th)
        bx = c * pb[:, 0] + s * pb[:, 2]
        bz = -s * pb[:, 0] + c * pb[:, 2]
        x0 = np.sum(w * (pa[:, 0] - bx))
        z0 = np.sum(w * (pa[:, 2] - bz))
        d = (pa[:, 0] - bx - x0) ** 2 + (pa[:, 1] - pb[:, 1]) ** 2 + (pa[:, 2] - bz - z0) ** 2
        return float(np.sum(w * d))

    grid = np.linspace(-math.pi, math.pi, 73)
    best = grid[int(np.argmin([cost(t) for t in grid]))]
    r = minimize_scalar(cost, bounds=(best - 0.1, best + 0.1), method="bounded", options={"xatol": 1e-10})
    return math.sqrt(max(0.0, min(r.fun, cost(best))))


def window_cloud(positions: np.ndarray, start: int, window: int, samples: int, weights: np.ndarray):
    """The point cloud and weights of one window (for ``naive_distance``)."""
    offs = np.unique(np.round(np.linspace(0, window - 1, max(1, min(samples, window)))).astype(int))
    keep = np.flatnonzero(weights > 0)
    pts = positions[start + offs][:, keep].reshape(-1, 3)
    w = np.repeat(weights[keep][None], len(offs), 0).reshape(-1)
    return pts, w


# ------------------------------------------------------------------------------------------
# transition candidates (local minima), block by block
# ------------------------------------------------------------------------------------------
def _block_with_halo(feat: Features, r0: int, r1: int, c0: int, c1: int):
    """The distances of rows [r0, r1) x columns [c0, c1) with a one-cell halo (inf outside the
    matrix) and the motion ids of the halo'd rows/columns (-1 outside)."""
    n = feat.n
    lo_r, hi_r = max(0, r0 - 1), min(n, r1 + 1)
    lo_c, hi_c = max(0, c0 - 1), min(n, c1 + 1)
    D = block_distance(feat, slice(lo_r, hi_r), feat, slice(lo_c, hi_c))
    pr, pc = 1 - (r0 - lo_r), 1 - (c0 - lo_c)
    Dx = np.full((r1 - r0 + 2, c1 - c0 + 2), np.inf, np.float32)
    Dx[pr:pr + D.shape[0], pc:pc + D.shape[1]] = D
    mrow = np.full(r1 - r0 + 2, -1)
    mcol = np.full(c1 - c0 + 2, -1)
    mrow[pr:pr + (hi_r - lo_r)] = feat.motion[lo_r:hi_r]
    mcol[pc:pc + (hi_c - lo_c)] = feat.motion[lo_c:hi_c]
    return Dx, mrow, mcol


def _minima_at(Dx: np.ndarray, mrow: np.ndarray, mcol: np.ndarray, ii: np.ndarray, jj: np.ndarray) -> np.ndarray:
    """Which interior cells (ii, jj) of ``Dx`` ((nr+2, nc+2) with a one-cell halo, inf outside)
    are local minima over their 3x3 neighbourhood; neighbours from another motion (``mrow`` /
    ``mcol``: motion ids including the halo) do not count.  Ties: a cell must be strictly below
    its earlier neighbours and not above its later ones.  Evaluated only at the given cells
    (those below the threshold, few), so it costs O(cells), not O(block)."""
    r, c = ii + 1, jj + 1
    v = Dx[r, c]
    ok = np.ones(len(ii), bool)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            nb = Dx[r + dr, c + dc]
            same = (mrow[r + dr] == mrow[r]) & (mcol[c + dc] == mcol[c])
            earlier = dr < 0 or (dr == 0 and dc < 0)
            better = (v < nb) if earlier else (v <= nb)
            ok &= better | ~same
    return ok


def _candidates_in(feat, Dx, mrow, mcol, r0, c0, threshold, min_gap, stance, also_transpose):
    C = Dx[1:-1, 1:-1]
    ii, jj = np.nonzero(C < threshold)
    if len(ii) == 0:
        z = np.zeros(0, int)
        return z, z, np.zeros(0, np.float32)
    m = _minima_at(Dx, mrow, mcol, ii, jj)
    ii, jj = ii[m], jj[m]
    gi, gj = ii + r0, jj + c0
    keep = (feat.motion[gi] != feat.motion[gj]) | (np.abs(feat.frame[gi] - feat.frame[gj]) > min_gap)
    if stance is not None:
        si, sj = stance[gi], stance[gj]
        keep &= (si == 0) | (sj == 0) | (si == sj)
    gi, gj, d = gi[keep], gj[keep], C[ii[keep], jj[keep]]
    if also_transpose:
        gi, gj, d = np.concatenate([gi, gj]), np.concatenate([gj, gi]), np.concatenate([d, d])
    return gi, gj, d


def block_candidates(feat: Features, r0: int, r1: int, c0: int, c1: int, threshold: float,
                     min_gap: int, stance: np.ndarray | None = None, also_transpose: bool = False):
    """Candidates (rows i, cols j, distance) whose row lies in [r0, r1) and column in [c0, c1).

    Computes the block with a one-row/column halo so that minima on block edges are exact.
    With ``also_transpose`` the mirrored candidates (j, i) are returned too (for symmetric
    off-diagonal blocks)."""
    Dx, mrow, mcol = _block_with_halo(feat, r0, r1, c0, c1)
    return _candidates_in(feat, Dx, mrow, mcol, r0, c0, threshold, min_gap, stance, also_transpose)


def block_summary(feat: Features, r0: int, r1: int, c0: int, c1: int, threshold: float = DEFAULT_THRESHOLD,
                  min_gap: int | None = None) -> list[dict]:
    """Per pair of motions met in one block: the smallest distance and where it is (frames),
    and the number of transition candidates (local minima below ``threshold``).  The unit of
    work of the distributed all-pairs computation (``mocapviewer batch --task graph-distances``)."""
    min_gap = feat.window if min_gap is None else min_gap
    Dx, mrow, mcol = _block_with_halo(feat, r0, r1, c0, c1)
    gi, gj, _ = _candidates_in(feat, Dx, mrow, mcol, r0, c0, threshold, min_gap, None, False)
    up = gi < gj  # count each unordered pair once (diagonal blocks hold both orders)
    gi, gj = gi[up], gj[up]
    C = np.array(Dx[1:-1, 1:-1])
    mr, mc = feat.motion[r0:r1], feat.motion[c0:c1]
    fr, fc = feat.frame[r0:r1], feat.frame[c0:c1]
    # the band around the diagonal of a motion with itself does not count
    same = (mr[:, None] == mc[None, :]) & (np.abs(fr[:, None] - fc[None, :]) <= min_gap)
    C[same] = np.inf
    # motions are contiguous runs of rows/columns: minima per run pair by reduceat
    rs = np.flatnonzero(np.concatenate([[True], mr[1:] != mr[:-1]]))
    cs = np.flatnonzero(np.concatenate([[True], mc[1:] != mc[:-1]]))
    red = np.minimum.reduceat(np.minimum.reduceat(C, rs, axis=0), cs, axis=1)
    ca, cb = feat.motion[gi], feat.motion[gj]
    out = []
    re_ = list(rs[1:]) + [len(mr)]
    ce_ = list(cs[1:]) + [len(mc)]
    for x, (ra0, ra1) in enumerate(zip(rs, re_)):  # loop over motions met in the block
        a = int(mr[ra0])
        for y, (cb0, cb1) in enumerate(zip(cs, ce_)):
            b = int(mc[cb0])
            ncand = int(np.sum((ca == a) & (cb == b)))
            v = float(red[x, y])
            if not math.isfinite(v):
                out.append({"a": a, "b": b, "min": math.inf, "fa": -1, "fb": -1, "candidates": ncand})
                continue
            sub = C[ra0:ra1, cb0:cb1]
            k = int(np.argmin(sub))
            i, j = divmod(k, sub.shape[1])
            out.append({"a": a, "b": b, "min": v, "fa": int(fr[ra0 + i]), "fb": int(fc[cb0 + j]),
                        "candidates": ncand})
    return out


def find_candidates(feat: Features, threshold: float = DEFAULT_THRESHOLD, block: int = DEFAULT_BLOCK,
                    stance: np.ndarray | None = None, min_gap: int | None = None):
    """All transition candidates (i, j, distance) over feature rows, computed in symmetric
    blocks (memory O(block^2)); the pairs within one motion closer than ``min_gap`` frames
    (default: the window) are excluded."""
    min_gap = feat.window if min_gap is None else min_gap
    out_i, out_j, out_d = [], [], []
    rngs = block_ranges(feat.n, block)
    for bi, (r0, r1) in enumerate(rngs):
        for bj in range(bi, len(rngs)):
            c0, c1 = rngs[bj]
            i, j, d = block_candidates(feat, r0, r1, c0, c1, threshold, min_gap, stance, also_transpose=bj != bi)
            out_i.append(i); out_j.append(j); out_d.append(d)
    i, j, d = np.concatenate(out_i), np.concatenate(out_j), np.concatenate(out_d)
    order = np.lexsort((j, i))
    return i[order], j[order], d[order]


# ------------------------------------------------------------------------------------------
# stance labels from foot plants
# ------------------------------------------------------------------------------------------
def plant_masks(footplants: dict | None, n_frames: int) -> np.ndarray | None:
    """(F, 4) bool: is each foot part planted (heel/toe left/right) at each frame."""
    if not footplants or not any(footplants.get(p) for p in FOOT_PARTS):
        return None
    M = np.zeros((n_frames, 4), bool)
    for k, p in enumerate(FOOT_PARTS):
        for s, e in footplants.get(p, []) or []:
            s, e = max(0, int(s)), min(n_frames - 1, int(e))
            if e >= s:
                M[s:e + 1, k] = True
    return M


def stance_labels(masks: np.ndarray | None, n_frames: int) -> np.ndarray:
    """0 unknown, 1 left stance, 2 right stance, 3 double support, 4 flight."""
    if masks is None:
        return np.zeros(n_frames, np.int8)
    left = masks[:, 0] | masks[:, 1]
    right = masks[:, 2] | masks[:, 3]
    out = np.full(n_frames, 4, np.int8)
    out[left & ~right] = 1
    out[right & ~left] = 2
    out[left & right] = 3
    return out


# ------------------------------------------------------------------------------------------
# retargeting onto one skeleton
# ------------------------------------------------------------------------------------------
def _leg_length(skel) -> float:
    r = skel.rest_positions()
    return float(r[0, 1] - r[:, 1].min()) or float(skel.size())


def retarget_channels(motion: Motion, ref_skel) -> np.ndarray:
    """The motion's channels on ``ref_skel`` (same channel layout required); the root
    translation is scaled by the ratio of the leg lengths so the feet stay on the ground."""
    sk = motion.skeleton
    if sk is ref_skel:
        return np.array(motion.channels)
    if [tuple(c) for c in sk.channel_names] != [tuple(c) for c in ref_skel.channel_names]:
        raise GraphError(f"{motion.name}: its skeleton's channels differ from the first motion's "
                         f"({sk.n_channels} vs {ref_skel.n_channels} channels); a graph needs one channel layout")
    ch = np.array(motion.channels)
    scale = _leg_length(ref_skel) / _leg_length(sk)
    root = ref_skel.joints[0]
    for d in ("tx", "ty", "tz"):
        if d in root.dofs:
            ch[:, ref_skel.channel_offset[0] + root.dofs.index(d)] *= scale
    return ch


# ------------------------------------------------------------------------------------------
# the graph
# ------------------------------------------------------------------------------------------
@dataclass
class MotionGraph:
    """An immutable motion graph.  Motions are retargeted onto the first one's skeleton.

    Transitions are arrays over the kept edges: ``src_motion, src_frame`` (i: the first frame
    of A's blend window), ``dst_motion, dst_frame`` (j: the first of B's), ``cost`` (metres),
    ``theta, x0, z0`` (the alignment mapping B onto A; radians, file units of the skeleton)."""
    names: list
    motions: list            # Motion objects on the reference skeleton
    window: int
    threshold: float
    offsets: np.ndarray      # global frame offset of each motion
    src_motion: np.ndarray
    src_frame: np.ndarray
    dst_motion: np.ndarray
    dst_frame: np.ndarray
    cost: np.ndarray
    theta: np.ndarray
    x0: np.ndarray
    z0: np.ndarray
    in_component: np.ndarray  # (total frames,) bool: node in the largest SCC
    plants: list = field(default_factory=list)  # per motion (F, 4) bool or None
    n_candidates: int = 0    # before pruning to the component
    stance_used: bool = False
    samples: int = DEFAULT_SAMPLES
    stats: dict = field(default_factory=dict)

    def __deepcopy__(self, memo):  # immutable: store snapshots share it
        return self

    @property
    def skeleton(self):
        return self.motions[0].skeleton

    @property
    def fps(self) -> float:
        return self.motions[0].fps

    @property
    def n_frames(self) -> int:
        return int(self.offsets[-1] + self.motions[-1].n_frames)

    @property
    def n_transitions(self) -> int:
        return int(len(self.cost))

    # frame-graph edges of the transitions: node u = i - 1 -> node v = j + k - 1 (global)
    @property
    def edge_u(self) -> np.ndarray:
        return self.offsets[self.src_motion] + self.src_frame - 1

    @property
    def edge_v(self) -> np.ndarray:
        return self.offsets[self.dst_motion] + self.dst_frame + self.window - 1

    def global_frame(self, m, f):
        return self.offsets[np.asarray(m)] + np.asarray(f)

    def split(self, g):
        g = np.asarray(g)
        m = np.searchsorted(self.offsets, g, side="right") - 1
        return m, g - self.offsets[m]

    def transitions_from(self):
        """{global node u: indices of the transitions leaving it} (computed once)."""
        cache = self.stats.get("_from")
        if cache is None:
            u = self.edge_u
            order = np.argsort(u, kind="stable")
            keys, starts = np.unique(u[order], return_index=True)
            bounds = list(starts) + [len(order)]
            cache = {int(k): order[bounds[n]:bounds[n + 1]] for n, k in enumerate(keys)}
            self.stats["_from"] = cache
        return cache

    def next_choice(self) -> np.ndarray:
        """For each global frame g: the first node >= g in the same motion with transitions
        leaving it (-1 when none before the motion ends)."""
        nc = self.stats.get("_next")
        if nc is None:
            N = self.n_frames
            big = np.iinfo(np.int64).max
            arr = np.full(N, big, np.int64)
            u = np.unique(self.edge_u)
            arr[u] = u
            out = np.empty(N, np.int64)
            for m, off in enumerate(self.offsets):  # loop over motions, not frames
                n = self.motions[m].n_frames
                seg = arr[off:off + n][::-1]
                out[off:off + n] = np.minimum.accumulate(seg)[::-1]
            out[out == big] = -1
            nc = out
            self.stats["_next"] = nc
        return nc

    def nodes(self) -> list[tuple[int, int]]:
        """Kovar-style graph nodes: (motion, frame) of every transition end point (sorted)."""
        g = np.unique(np.concatenate([self.edge_u, self.edge_v]))
        m, f = self.split(g)
        return [(int(a), int(b)) for a, b in zip(m, f)]

    def summary(self) -> dict:
        comp = self.in_component
        per = []
        for m, name in enumerate(self.names):
            off, n = self.offsets[m], self.motions[m].n_frames
            per.append({"name": name, "frames": int(n), "in_component": int(comp[off:off + n].sum())})
        cross = int(np.sum(self.src_motion != self.dst_motion))
        return {
            "motions": per, "frames": self.n_frames, "window": self.window, "samples": self.samples,
            "threshold": self.threshold, "candidates": self.n_candidates, "transitions": self.n_transitions,
            "transitions_between_motions": cross, "nodes": len(self.nodes()),
            "component_frames": int(comp.sum()), "stance_matched": self.stance_used,
            "seconds": self.stats.get("seconds"),
        }

    def edges(self) -> list[dict]:
        out = []
        for t in range(self.n_transitions):
            out.append({"from": [self.names[self.src_motion[t]], int(self.src_frame[t])],
                        "to": [self.names[self.dst_motion[t]], int(self.dst_frame[t])],
                        "distance": float(self.cost[t]), "theta_deg": float(np.degrees(self.theta[t]))})
        return out


def build_graph(motions: list[Motion], names: list[str] | None = None, threshold: float = DEFAULT_THRESHOLD,
                footplants: list | None = None, window_s: float = DEFAULT_WINDOW_S,
                samples: int = DEFAULT_SAMPLES, block: int = DEFAULT_BLOCK, weights: dict | None = None) -> MotionGraph:
    """Build a motion graph over ``motions`` (retargeted onto the first one's skeleton).

    ``threshold`` is the largest RMS point distance (metres) of a transition; ``footplants``
    (one dict {part: [[s, e], ...]} or None per motion) enables the stance test."""
    import time
    t0 = time.perf_counter()
    if not motions:
        raise GraphError("no motion given")
    if not (threshold > 0):
        raise GraphError(f"the threshold must be positive, found {threshold}")
    names = list(names or [m.name for m in motions])
    ref = motions[0].skeleton
    fps = motions[0].fps
    for m in motions:
        if abs(m.fps - fps) > 1e-9:
            raise GraphError(f"{m.name}: {m.fps:g} fps differs from {fps:g} fps of {motions[0].name}")
    window = window_frames(fps, window_s)
    rt = [Motion(ref, retarget_channels(m, ref), fps=fps, name=n) for m, n in zip(motions, names)]
    jw = joint_weights(ref.joint_names, weights)
    feats = [cloud_features(m.global_positions(metres=True), window, samples, jw, k) for k, m in enumerate(rt)]
    feat = concat_features(feats)
    rootxz = np.concatenate([m.global_positions(metres=True)[:, 0][:, [0, 2]] for m in rt])
    for m in rt:  # these Motion objects are ours: drop their FK caches (tens of MB kept by undo)
        m._fk = None
    offsets = np.concatenate([[0], np.cumsum([m.n_frames for m in rt])[:-1]]).astype(np.int64)
    plants = [plant_masks(fp, m.n_frames) if footplants else None
              for fp, m in zip(footplants or [None] * len(rt), rt)]
    stance_used = any(p is not None for p in plants)
    stance = None
    if stance_used:
        lab = [stance_labels(p, m.n_frames) for p, m in zip(plants, rt)]
        # the stance of a window is that of its middle frame
        stance = np.concatenate([lab[k][np.minimum(f.frame + window // 2, rt[k].n_frames - 1)]
                                 for k, f in enumerate(feats) if f.n])
    ri, rj, d = find_candidates(feat, threshold, block, stance)
    n_cand = len(d)
    sm, sf = feat.motion[ri], feat.frame[ri]
    dm, df = feat.motion[rj], feat.frame[rj]
    ok = sf >= 1  # the transition leaves from node i - 1
    ri, rj, d, sm, sf, dm, df = ri[ok], rj[ok], d[ok], sm[ok], sf[ok], dm[ok], df[ok]
    th, x0, z0 = block_alignment(feat, ri, feat, rj)
    mpu = ref.metres_per_unit
    x0, z0 = x0 / mpu, z0 / mpu
    # strongly connected components of the frame graph
    N = int(offsets[-1] + rt[-1].n_frames)
    last = np.zeros(N, bool)
    last[offsets + np.array([m.n_frames for m in rt]) - 1] = True
    nat_u = np.flatnonzero(~last)
    u = offsets[sm] + sf - 1
    v = offsets[dm] + df + window - 1
    rows = np.concatenate([nat_u, u])
    cols = np.concatenate([nat_u + 1, v])
    G = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(N, N)).tocsr()
    ncomp, labels = connected_components(G, directed=True, connection="strong")
    sizes = np.bincount(labels)
    big = int(np.argmax(sizes))
    comp = labels == big
    if sizes[big] <= 1:
        comp = np.zeros(N, bool)
    keep = comp[u] & comp[v]
    g = MotionGraph(names, rt, window, float(threshold), offsets, sm[keep], sf[keep], dm[keep], df[keep],
                    d[keep].astype(np.float64), th[keep], x0[keep], z0[keep], comp, plants, n_cand, stance_used,
                    feat.samples, {"seconds": round(time.perf_counter() - t0, 3), "components": int(ncomp),
                                   "_rootxz": rootxz})
    return g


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
def blend_weights(k: int) -> np.ndarray:
    """Weight of B over the k blend frames: 1 - (2 s^3 - 3 s^2 + 1), s = (p + 1) / k (Kovar 2002);
    the last blend frame is B exactly."""
    s = (np.arange(k) + 1.0) / k
    return 1.0 - (2 * s ** 3 - 3 * s ** 2 + 1)


def _ry(theta: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros(np.shape(theta) + (3, 3))
    R[..., 0, 0] = c; R[..., 0, 2] = s; R[..., 1, 1] = 1.0; R[..., 2, 0] = -s; R[..., 2, 2] = c
    return R


def compose(W, T):
    """W o T for ground-plane transforms (theta, x, z): first T, then W."""
    th, x, z = W
    c, s = math.cos(th), math.sin(th)
    return (th + T[0], x + c * T[1] + s * T[2], z - s * T[1] + c * T[2])


def slerp(qa: np.ndarray, qb: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Vectorized slerp of (..., 4) unit quaternions with weights t (...,) of qb."""
    dot = np.sum(qa * qb, -1)
    qb = np.where(dot[..., None] < 0, -qb, qb)
    dot = np.abs(dot)
    t = np.broadcast_to(t, dot.shape)
    om = np.arccos(np.clip(dot, -1.0, 1.0))
    so = np.sin(om)
    small = so < 1e-6
    so_safe = np.where(small, 1.0, so)
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * om) / so_safe)
    wb = np.where(small, t, np.sin(t * om) / so_safe)
    q = wa[..., None] * qa + wb[..., None] * qb
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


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


def render_walk(g: MotionGraph, walk: Walk, name: str = "graph_walk", frames: int | None = None,
                start_transform=(0.0, 0.0, 0.0)) -> Rendered:
    """Channels of a walk on the graph's skeleton (see the module docstring).

    ``start_transform`` (theta, x, z in file units) places the first piece; ``frames`` trims."""
    k = g.window
    skel = g.skeleton
    allch = _all_channels(g)
    alpha_k = blend_weights(k)
    W = [tuple(start_transform)]
    for t in walk.trans:
        W.append(compose(W[-1], (float(g.theta[t]), float(g.x0[t]), float(g.z0[t]))))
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
    srcA, srcB = np.concatenate(srcA), np.concatenate(srcB)
    wA, wB, al = np.concatenate(wA), np.concatenate(wB), np.concatenate(al)
    if frames is not None:
        srcA, srcB, wA, wB, al = srcA[:frames], srcB[:frames], wA[:frames], wB[:frames], al[:frames]
        starts = [s for s in starts if s < frames]
    Wa = np.array(W)
    chA, chB = allch[srcA], allch[srcB]
    root = skel.joints[0]
    o0 = int(skel.channel_offset[0])
    tcols = [o0 + root.dofs.index(d) if d in root.dofs else -1 for d in ("tx", "ty", "tz")]
    mpu = 1.0  # transforms are in file units of the reference skeleton

    def world(ch, widx):
        L = local_rotations(skel, ch)
        th = Wa[widx, 0]
        R = _ry(th)
        L[:, 0] = R @ L[:, 0]
        pos = np.zeros((len(ch), 3))
        for kk, c in enumerate(tcols):
            if c >= 0:
                pos[:, kk] = ch[:, c]
        pos = np.einsum("fij,fj->fi", R, pos) + np.stack([Wa[widx, 1], np.zeros(len(ch)), Wa[widx, 2]], 1) * mpu
        return L, pos

    LA, pA = world(chA, wA)
    bl = al > 0
    out = np.array(chA)
    L0 = LA[:, 0].copy()
    pos = pA
    if bl.any():
        LB, pB = world(chB[bl], wB[bl])
        t = al[bl]
        qa = matrices_to_quats(LA[bl])
        qb = matrices_to_quats(LB)
        q = slerp(qa, qb, t[:, None])
        Lb = quats_to_matrices(q)
        tmpl = np.where((t >= 0.5)[:, None], chB[bl], chA[bl])
        out[bl] = channels_from_local_rotations(skel, Lb, tmpl, joints=range(1, skel.n_joints))
        L0[bl] = Lb[:, 0]
        pos = pA.copy()
        pos[bl] = (1 - t)[:, None] * pA[bl] + t[:, None] * pB
    if root.rotation_order:
        cols = [o0 + root.dofs.index("r" + c) for c in root.rotation_order]
        out[:, cols] = root_channels(skel, L0, chA)
    for kk, c in enumerate(tcols):
        if c >= 0:
            out[:, c] = pos[:, kk]
    motion = Motion(skel, out, fps=g.fps, name=name)
    main_src = np.where(al < 0.5, srcA, srcB)
    ms, fs = g.split(main_src)
    plants = None
    if any(p is not None for p in g.plants):
        allp = np.concatenate([p if p is not None else np.zeros((m.n_frames, 4), bool)
                               for p, m in zip(g.plants, g.motions)])
        P = allp[main_src]
        plants = {part: mask_to_intervals(P[:, n]) for n, part in enumerate(FOOT_PARTS)}
    return Rendered(motion, plants, np.stack([ms, fs], 1), starts, list(walk.trans[:len(starts)]))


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
    its own next frames follow the path; the best first plan of the ``n_starts`` best wins.  Returns ``(walk, start_transform, frames)`` for ``render_walk``
    (the transform in file units)."""
    if g.n_transitions == 0:
        raise GraphError("the graph has no transitions (raise the threshold or add motions)")
    P = _Path(path_xz_m)
    if P.length <= 0:
        raise GraphError("the path has no length")
    mpu = g.skeleton.metres_per_unit
    rx = _root_xz_m(g)
    comp = g.in_component
    tf = g.transitions_from()
    nxt = g.next_choice()
    end_of = g.offsets + np.array([mm.n_frames for mm in g.motions])
    k = g.window
    sp = np.linalg.norm(np.diff(rx, axis=0), axis=1)
    sp[end_of[:-1] - 1] = 0.0  # no step across motions
    vmax_dt = float(sp.max()) * 1.05 + 1e-6
    moving = sp[sp > 0.2 * np.median(sp[sp > 0])] if np.any(sp > 0) else sp
    vmin_dt = min_speed * float(np.median(moving)) if len(moving) else 0.0
    alpha_k = blend_weights(k)
    horizon = int(round(horizon_s * g.fps))
    look_n = int(0.5 * g.fps)
    min_go = int(round(min_go_s * g.fps))

    def placed(s0):
        m0 = int(g.split(s0)[0])
        look = min(int(end_of[m0]) - 1, s0 + look_n)
        hd = rx[look] - rx[s0]
        pd = P.at(min(P.length, 0.5)) - P.p[0]
        th = math.atan2(pd[0], pd[1]) - math.atan2(hd[0], hd[1])  # R_y(th) adds th to atan2(x, z)
        c, s = math.cos(th), math.sin(th)
        r0 = rx[s0]
        W0 = (th, P.p[0, 0] - (c * r0[0] + s * r0[1]), P.p[0, 1] - (-s * r0[0] + c * r0[1]))
        return (s0, W0, m0), _xz(W0, rx[s0:s0 + 1])[0]

    def cost_of(xz, prev, L0, n0):
        d = np.linalg.norm(np.diff(np.vstack([prev[None], xz]), axis=0), axis=1)
        L = L0 + np.cumsum(d)
        # the target runs ahead at least at v_min: standing still or lagging costs
        s_t = np.maximum(L, vmin_dt * (n0 + np.arange(1, len(xz) + 1)))
        e = np.sum((P.at(s_t) - xz) ** 2) + progress_weight * np.sum(np.maximum(0.0, vmax_dt - d))
        return float(e), (L[-1] if len(L) else L0), (xz[-1] if len(xz) else prev)

    def actions(state):
        """(kind, transition, frames xz (n, 2) world metres, new node, new W, new motion)."""
        c_node, Wm, mcur = state
        out = []
        if c_node + 1 < end_of[mcur] and comp[c_node + 1]:
            c2 = int(nxt[c_node + 1])
            # go on past choice points closer than min_go (fewer, longer actions: a deeper
            # effective horizon for the same number of expansions)
            while (c2 >= 0 and c2 - c_node < min_go and c2 + 1 < end_of[mcur] and comp[c2 + 1]
                   and nxt[c2 + 1] >= 0):
                c2 = int(nxt[c2 + 1])
            if c2 >= 0:
                out.append(("go", -1, _xz(Wm, rx[c_node + 1:c2 + 1]), c2, Wm, mcur))
        opts = tf.get(c_node, np.zeros(0, int))
        for t in opts:
            t = int(t)
            W2 = compose(Wm, (float(g.theta[t]), float(g.x0[t]) * mpu, float(g.z0[t]) * mpu))
            m2 = int(g.dst_motion[t])
            ra = int(g.offsets[mcur]) + int(g.src_frame[t]) + np.arange(k)
            rb = int(g.offsets[m2]) + int(g.dst_frame[t]) + np.arange(k)
            blend = (1 - alpha_k)[:, None] * _xz(Wm, rx[ra]) + alpha_k[:, None] * _xz(W2, rx[rb])
            v = int(rb[-1])
            c2 = int(nxt[v])
            out.append(("tr", t, np.vstack([blend, _xz(W2, rx[v + 1:c2 + 1])]), c2, W2, m2))
        return out

    def plan(state, prev, Lc, budget, n_done=0):
        best = [math.inf, None]
        exp = [0]

        def dfs(st, prv, L0, e0, left, seq, n0):
            if e0 >= best[0] or exp[0] > budget:
                return
            exp[0] += 1
            scored = []
            for act in actions(st):
                e, L1, p1 = cost_of(act[2][:left], prv, L0, n0)
                scored.append((e + e0, L1, p1, act))
            # best first; going on is always kept, of the transitions the max_branch - 1 best
            scored.sort(key=lambda x: x[0])
            go = [x for x in scored if x[3][0] == "go"]
            scored = go + [x for x in scored if x[3][0] != "go"][:max_branch - 1]
            scored.sort(key=lambda x: x[0])
            for e, L1, p1, (kind, t, xz, node, W2, m2) in scored:
                if e >= best[0]:
                    continue
                step = seq + [(kind, t, node, len(xz), W2, m2, xz)]
                if len(xz) >= left or L1 >= P.length:
                    best[0], best[1] = e, step
                else:
                    dfs((node, W2, m2), p1, L1, e, left - len(xz), step, n0 + len(xz))

        dfs(state, prev, Lc, 0.0, horizon, [], n_done)
        return best

    if start is not None:
        s0 = int(g.global_frame(*start))
        if not comp[s0]:
            raise GraphError("the start frame is not in the graph's strongly connected component")
        starts = [s0]
    else:
        # rank every choice point by how well its own next ``horizon`` frames (no transition),
        # placed at the path's start, follow the path; plan from the best ``n_starts``
        cps = np.array(sorted(tf), dtype=np.int64)
        ends = end_of[g.split(cps)[0]] - 1
        score = np.full(len(cps), np.inf)
        for n_, c0 in enumerate(cps):  # loop over choice points (not frames)
            seg = rx[c0:min(int(ends[n_]), c0 + horizon) + 1]
            if len(seg) < look_n:
                continue
            st, pv = placed(int(c0))
            e, _, _ = cost_of(_xz(st[1], seg[1:]), pv, 0.0, 0)
            score[n_] = (e + progress_weight * vmax_dt * (horizon - len(seg) + 1)) / horizon
        order = np.argsort(score)
        starts = [int(cps[x]) for x in order[:n_starts] if np.isfinite(score[x])]
        # and as many spread over the moving ones, for variety
        ok = np.isfinite(score)
        pool = cps[ok] if ok.any() else cps
        starts += [int(x) for x in pool[np.linspace(0, len(pool) - 1, min(n_starts, len(pool))).astype(int)]]
    best_start = None
    for s0 in starts:
        st, pv = placed(s0)
        b = plan(st, pv, 0.0, max_expansions // 4)
        if b[1] is not None and (best_start is None or b[0] < best_start[0]):
            best_start = (b[0], st, pv)
    if best_start is None:
        raise GraphError("no walk can start on the path")
    _, state, prev = best_start
    s0, W0, m0 = state
    committed = []
    Lc = 0.0
    nframes = 1
    max_frames = int(P.length / vmax_dt * 6 + 10 * g.fps)
    while Lc < P.length and nframes < max_frames:
        best = plan(state, prev, Lc, max_expansions, nframes - 1)
        if best[1] is None:
            break
        got = 0
        for kind, t, node, nf, W2, m2, xz in best[1]:
            committed.append((kind, t, node, nf))
            _, Lc, prev = cost_of(xz, prev, Lc, nframes - 1)
            nframes += nf
            got += nf
            state = (node, W2, m2)
            if got >= horizon // 2 or Lc >= P.length:
                break
    # the committed actions as a walk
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
            a = int(g.dst_frame[t]) + k
            b = node - int(g.offsets[mcur])
    pieces.append((mcur, a, b))
    walk = Walk(pieces, trans)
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
    from ..editing.footskate import cleanup_or_keep
    return cleanup_or_keep(motion, footplants)
