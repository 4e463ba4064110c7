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
    Walks on the graph and their motions are in ``editing/synthesis.py``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.bodyparts import FOOT_PARTS, PLANT_PARTS, leg_length
from ..core.motion import Motion

DEFAULT_WINDOW_S = 1.0 / 3.0
DEFAULT_SAMPLES = 10          # instants per window (every 4th frame at 120 Hz)
DEFAULT_THRESHOLD = 0.06      # metres, RMS point distance after alignment
DEFAULT_BLOCK = 2048
# end points that are noisy or redundant in CMU/HDM05 skeletons (weight 0)
LOW_WEIGHT = ("lfingers", "rfingers", "lthumb", "rthumb", "lhand", "rhand")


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
    """(F, len(PLANT_PARTS)) bool: is each foot part planted (heel/toe left/right, FOOT_PARTS)
    at each frame, then is each foot in contact but not held there (UNHELD_PARTS: the forefoot
    sliding, the heel skidding as it lands)."""
    if not footplants or not any(footplants.get(p) for p in FOOT_PARTS):
        return None
    M = np.zeros((n_frames, len(PLANT_PARTS)), bool)
    for k, p in enumerate(PLANT_PARTS):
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
def _check_alike(motions) -> None:
    """Every motion at the first one's rate and channel layout, or one GraphError naming all
    that are not (one Build press says all there is to change)."""
    ref, fps = motions[0].skeleton, motions[0].fps
    layout = [tuple(c) for c in ref.channel_names]
    bad = []
    for m in motions[1:]:
        why = []
        if abs(m.fps - fps) > 1e-9:
            why.append(f"{m.fps:g} fps, not {fps:g}")
        if m.skeleton is not ref and [tuple(c) for c in m.skeleton.channel_names] != layout:
            why.append(f"{m.skeleton.n_channels} channels, not {ref.n_channels}")
        if why:
            bad.append(f"{m.name} ({', '.join(why)})")
    if bad:
        raise GraphError(f"{', '.join(bad)}: unlike {motions[0].name}; a graph needs one frame rate and "
                         "one channel layout")


def retarget_channels(motion: Motion, ref_skel) -> np.ndarray:
    """The motion's channels on ``ref_skel`` (of the same channel layout: ``_check_alike``); the
    root translation is scaled by the ratio of the leg lengths so the feet stay on the ground."""
    sk = motion.skeleton
    if sk is ref_skel:
        return np.array(motion.channels)
    ch = np.array(motion.channels)
    scale = leg_length(ref_skel) / leg_length(sk)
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
    plants: list = field(default_factory=list)  # per motion (F, len(PLANT_PARTS)) bool (plant_masks) or None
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
    _check_alike(motions)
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
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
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
