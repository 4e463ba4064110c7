"""The 3D scene shared by the GUI and the headless renderer: camera, per-motion GPU-ready
arrays, and a moderngl renderer (instanced bones and joints, ground grid, contact shadow,
overlay lines and points).

Per motion, ``MotionArrays`` precomputes ONCE (vectorized over frames) the (F, B, 16) bone
instance matrices (a unit cylinder scaled to the bone and placed in world metres) and the
(F, J, 3) joint positions in metres.  Per displayed frame the renderer only picks one frame of
every character, adds its offset and colour, and uploads one small array per primitive type:
one instanced draw call for all bones, one for their contact shadow, one point-sprite draw for
all joint spheres (impostors: cheap under software GL); no Python work per bone.
"""
from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.cache import memo
from ..core.kinematics import forward_kinematics

BONE_RADIUS = 0.022  # metres
JOINT_RADIUS = 0.03
FULL_AFTER = 24  # MotionArrays.at: frame changes of one motion after which its whole clip is built
SELECT_COLOR = (1.0, 1.0, 0.5)  # the selected character's rim (never a character colour: store.PALETTE)
OUTLINE_SCALE = 1.7  # the rim: the selected bones and joints drawn this much thicker behind them


def shader_dir() -> Path:
    here = Path(__file__).resolve()
    for cand in (here.parent.parent / "shaders", here.parent.parent.parent / "shaders"):
        if (cand / "mesh.vert").exists():
            return cand
    raise FileNotFoundError("cannot find the shaders/ folder (mesh.vert) beside the mocapviewer package")


def load_shader(name: str) -> str:
    return (shader_dir() / name).read_text(encoding="utf-8")


# ---------------------------------------------------------------------------------- camera
def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f) or 1.0
    if abs(np.dot(f, up)) > 0.999:
        up = np.array([0.0, 0.0, -1.0]) if f[1] < 0 else np.array([0.0, 0.0, 1.0])
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = f / max(aspect, 1e-6)
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


MIN_PITCH = -5.0  # degrees: the orbit's lowest view, just under the floor's level


@dataclass
class Camera:
    """Orbit camera around ``target`` (metres); yaw 0 looks from +z (front), pitch > 0 from above."""
    target: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.9, 0.0]))
    distance: float = 5.0
    yaw: float = 20.0  # degrees
    pitch: float = 15.0
    fovy: float = 45.0

    def eye(self) -> np.ndarray:
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        d = np.array([math.sin(y) * math.cos(p), math.sin(p), math.cos(y) * math.cos(p)])
        return np.asarray(self.target, dtype=np.float64) + self.distance * d

    def view_matrix(self) -> np.ndarray:
        return look_at(self.eye(), self.target)

    def proj_matrix(self, aspect: float) -> np.ndarray:
        return perspective(self.fovy, aspect, max(0.01, self.distance * 0.01), max(200.0, self.distance * 20))

    def view_proj(self, aspect: float) -> np.ndarray:
        return self.proj_matrix(aspect) @ self.view_matrix()

    # interaction -------------------------------------------------------------------------
    def orbit(self, dx: float, dy: float) -> None:
        self.yaw = (self.yaw - dx * 0.3) % 360.0
        # from straight above down to a little under the floor's level (to see the soles on
        # it), not below it, where the floor hides the characters
        self.pitch = float(np.clip(self.pitch + dy * 0.3, MIN_PITCH, 89.0))

    def pan(self, dx: float, dy: float, height_px: float) -> None:
        v = self.view_matrix()
        right, up = v[0, :3], v[1, :3]
        scale = 2 * self.distance * math.tan(math.radians(self.fovy) / 2) / max(height_px, 1.0)
        self.target = np.asarray(self.target, dtype=np.float64) + (-dx * right + dy * up) * scale

    def zoom(self, steps: float) -> None:
        self.distance = float(np.clip(self.distance * (0.88 ** steps), 0.2, 500.0))

    def set_view(self, name: str) -> None:
        self.yaw, self.pitch = {"front": (0.0, 5.0), "side": (90.0, 5.0), "top": (0.0, 89.0),
                                "back": (180.0, 5.0)}.get(name, (self.yaw, self.pitch))

    def frame_box(self, lo, hi, aspect: float = 16 / 9) -> None:
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        self.target = (lo + hi) / 2
        radius = max(0.5, float(np.linalg.norm(hi - lo)) / 2)
        half = math.radians(self.fovy) / 2
        half = min(half, math.atan(math.tan(half) * max(aspect, 1e-3)))
        self.distance = radius / math.sin(half) * 1.3

    def fit_box(self, lo, hi, aspect: float = 16 / 9, fill: float = 0.7) -> None:
        """Aim at the box's centre from the current yaw and pitch, at the distance where its
        eight corners span ``fill`` of the view's height or width, whichever is tighter."""
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        self.target = (lo + hi) / 2
        corners = np.array(np.meshgrid(*zip(lo, hi), indexing="ij")).reshape(3, -1).T - self.target
        c = corners @ self.view_matrix()[:3, :3].T  # camera axes: x right, y up, z towards the eye
        ty = math.tan(math.radians(self.fovy) / 2) * fill
        tx = ty * max(aspect, 1e-3)
        d = np.maximum(np.abs(c[:, 0]) / tx, np.abs(c[:, 1]) / ty) + c[:, 2]
        self.distance = float(np.clip(d.max(), 0.5, 500.0))

    def ray(self, x: float, y: float, width: float, height: float):
        """World-space ray (origin, unit direction) through window pixel (x, y) (top-left origin)."""
        aspect = width / max(height, 1.0)
        inv = np.linalg.inv(self.view_proj(aspect))
        nx, ny = 2 * x / max(width, 1.0) - 1, 1 - 2 * y / max(height, 1.0)
        a = inv @ np.array([nx, ny, -1.0, 1.0])
        b = inv @ np.array([nx, ny, 1.0, 1.0])
        a, b = a[:3] / a[3], b[:3] / b[3]
        d = b - a
        return a, d / np.linalg.norm(d)

    def project(self, pts, width: float, height: float):
        """Window pixels (N, 2) and a visibility mask of world points (N, 3)."""
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
        vp = self.view_proj(width / max(height, 1.0))
        h = np.c_[pts, np.ones(len(pts))] @ vp.T
        w = h[:, 3]
        ok = w > 1e-6
        ndc = h[:, :2] / np.where(ok, w, 1.0)[:, None]
        px = np.c_[(ndc[:, 0] + 1) * 0.5 * width, (1 - ndc[:, 1]) * 0.5 * height]
        return px, ok


def ground_point(origin, direction):
    """(x, z) where a ray meets y = 0, or None."""
    if direction[1] >= -1e-9:
        return None
    t = -origin[1] / direction[1]
    p = origin + t * direction
    return float(p[0]), float(p[2])


# ---------------------------------------------------------------------------------- per-motion arrays
def _basis_from_y(d: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose y column is the unit vector d."""
    d = d / (np.linalg.norm(d) or 1.0)
    a = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(d, a)
    x /= np.linalg.norm(x)
    z = np.cross(x, d)
    return np.stack([x, d, z], axis=1)


def _bone_bases(sk, scale: float):
    """(the joints drawn as bones, their rest bases (B, 3, 3)) of a skeleton: the same for
    every motion on it, so an edit's new Motion costs its FK only."""
    lengths = np.array([j.length for j in sk.joints], dtype=np.float64) * scale
    bones = np.array([i for i in range(1, sk.n_joints) if lengths[i] > 1e-9], dtype=np.int64)
    A = np.stack([_basis_from_y(np.asarray(sk.joints[i].direction, dtype=np.float64))
                  for i in bones]) if len(bones) else np.zeros((0, 3, 3))
    return bones, A


class MotionArrays:
    """GPU-ready arrays of one Motion (immutable, so computed once per Motion object).

    The whole-clip arrays (``bone_mats``, ``joint_centres``, ``positions``, ``starts``,
    ``bounds``) are built on first use; ``at(frame)`` gives one frame's arrays and, until the
    whole clip is needed, computes just that frame (FK of one frame takes microseconds), so a
    slider that re-derives a long motion on every step stays at display rate (a drag while it
    plays too); after FULL_AFTER frame changes (it plays, or is scrubbed) it builds the whole
    clip, and each frame after is a look-up."""

    def __init__(self, motion):
        sk = motion.skeleton
        self._skel = sk
        self._channels = motion.channels  # the Motion itself is not kept (weak-keyed cache)
        self._motion = weakref.ref(motion)
        s = float(sk.metres_per_unit or 1.0)
        self.scale = s
        J = sk.n_joints
        self.bone_joints, self._A = memo(sk, ("scene_bones", s), lambda: _bone_bases(sk, s))
        # joints: point-sprite spheres (centre, radius); the root a little larger
        self.joint_radius = np.full(J, JOINT_RADIUS, dtype=np.float32)
        self.joint_radius[0] = JOINT_RADIUS * 1.4
        self.n_frames = int(motion.n_frames)
        self._full = None
        self._one = (-1, None)
        self._frames_asked = 0  # frame changes asked one at a time (FULL_AFTER: the whole clip)

    def _build(self, G, starts, ends):
        """Arrays for the frames of (G, starts, ends) (already in metres)."""
        bones = self.bone_joints
        F = ends.shape[0]
        seg = ends[:, bones] - starts[:, bones]  # actual lengths per frame (bones with an 'l' dof stretch)
        seglen = np.linalg.norm(seg, axis=-1) if len(bones) else np.zeros((F, 0))
        R = np.einsum("fbij,bjk->fbik", G[:, bones], self._A)  # (F, B, 3, 3), y column along the bone
        M = np.zeros((F, len(bones), 4, 4), dtype=np.float64)
        M[..., :3, 0] = R[..., :, 0] * BONE_RADIUS
        M[..., :3, 1] = R[..., :, 1] * seglen[..., None]
        M[..., :3, 2] = R[..., :, 2] * BONE_RADIUS
        M[..., :3, 3] = starts[:, bones]
        M[..., 3, 3] = 1.0
        # column-major flattening: element [row, col] at col*4 + row
        mats = np.ascontiguousarray(M.transpose(0, 1, 3, 2).reshape(F, len(bones), 16), dtype=np.float32)
        return mats, np.ascontiguousarray(ends, dtype=np.float32), ends, starts

    def _clip_fk(self):
        """The whole clip's forward kinematics: the motion's own (cached on it), or from the
        channels kept once the motion is gone."""
        m = self._motion()
        return m.fk() if m is not None else forward_kinematics(self._skel, self._channels)

    def _ensure_full(self):
        if self._full is None:
            fk, s = self._clip_fk(), self.scale
            self._full = self._build(fk.rotations, fk.starts * s, fk.positions * s)
        return self._full

    def clip_ends(self) -> np.ndarray:
        """(F, J, 3) every frame's joint end points, metres: the clip's arrays' once built, else
        the forward kinematics alone (no bone matrices: a drag re-derives the motion at every
        step, and framing or a root path needs only these)."""
        return self._full[2] if self._full is not None else self._clip_fk().positions * self.scale

    def at(self, frame: int):
        """(bone matrices (B, 16), joint centres (J, 3) float32, end points (J, 3), starts (J, 3)) of one frame."""
        f = min(max(int(frame), 0), self.n_frames - 1)
        if self._full is not None:
            return tuple(x[f] for x in self._full)
        if self._one[0] != f:
            self._frames_asked += 1
            if self._frames_asked >= FULL_AFTER:  # played or scrubbed a while: the clip
                return tuple(x[f] for x in self._ensure_full())
            fk = forward_kinematics(self._skel, self._channels[f:f + 1])
            s = self.scale
            self._one = (f, tuple(x[0] for x in self._build(fk.rotations, fk.starts * s, fk.positions * s)))
        return self._one[1]

    @property
    def bone_mats(self):
        return self._ensure_full()[0]

    @property
    def joint_centres(self):
        return self._ensure_full()[1]

    @property
    def positions(self):
        """(F, J, 3) metres, without the character offset."""
        return self._ensure_full()[2]

    @property
    def starts(self):
        return self._ensure_full()[3]

    @property
    def bounds(self):
        """(lo, hi) of the joints over the whole clip, metres (``clip_ends``)."""
        ends = self.clip_ends()
        return ends.min(axis=(0, 1)), ends.max(axis=(0, 1))


class ArrayCache:
    """MotionArrays per Motion object (weak keys: dropped when the Motion is gone)."""

    def __init__(self):
        self._cache: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
        self.computed = 0

    def get(self, motion) -> MotionArrays:
        a = self._cache.get(motion)
        if a is None:
            a = MotionArrays(motion)
            self._cache[motion] = a
            self.computed += 1
        return a

    def clear(self) -> None:
        self._cache.clear()


@dataclass
class CharacterDraw:
    arrays: MotionArrays
    frame: int
    offset: np.ndarray
    color: tuple
    highlight: float = 0.0


def gather_instances(chars: list[CharacterDraw]):
    """(bone instances (N, 20): model matrix + colour, joints (M, 8): centre, colour, radius)
    float32 arrays for one displayed frame of every character.  The colour's alpha is 0 (the
    shaders' highlight term): the selection is a rim drawn apart (``outline_instances``)."""
    nb = sum(len(c.arrays.bone_joints) for c in chars)
    nj = sum(len(c.arrays.joint_radius) for c in chars)
    bones = np.empty((nb, 20), dtype=np.float32)
    joints = np.empty((nj, 8), dtype=np.float32)
    kb = kj = 0
    for c in chars:
        a = c.arrays
        mats, centres, _, _ = a.at(c.frame)
        b = len(a.bone_joints)
        j = len(a.joint_radius)
        bones[kb:kb + b, :16] = mats
        bones[kb:kb + b, 12:15] += c.offset
        bones[kb:kb + b, 16:20] = (c.color[0], c.color[1], c.color[2], 0.0)
        joints[kj:kj + j, 0:3] = centres
        joints[kj:kj + j, 0:3] += c.offset
        joints[kj:kj + j, 3:7] = (min(1.0, c.color[0] * 0.6 + 0.4), min(1.0, c.color[1] * 0.6 + 0.4),
                                  min(1.0, c.color[2] * 0.6 + 0.4), 0.0)
        joints[kj:kj + j, 7] = a.joint_radius
        kb += b
        kj += j
    return bones, joints


def outline_instances(chars: list[CharacterDraw], bones: np.ndarray, joints: np.ndarray):
    """The rim of the highlighted characters: their rows of ``gather_instances``' arrays with
    bones and joints ``OUTLINE_SCALE`` times thicker, in ``SELECT_COLOR`` (drawn behind the
    character without writing depth, so only the silhouette's border shows)."""
    rows_b, rows_j = [], []
    kb = kj = 0
    for c in chars:
        b, j = len(c.arrays.bone_joints), len(c.arrays.joint_radius)
        if c.highlight > 0:
            rows_b.append(np.arange(kb, kb + b))
            rows_j.append(np.arange(kj, kj + j))
        kb += b
        kj += j
    if not rows_b:
        return bones[:0], joints[:0]
    hb, hj = bones[np.concatenate(rows_b)], joints[np.concatenate(rows_j)]
    hb[:, 0:3] *= OUTLINE_SCALE  # the cylinder's x and z axes: its radius
    hb[:, 8:11] *= OUTLINE_SCALE
    hb[:, 16:20] = (*SELECT_COLOR, 1.0)
    hj[:, 3:7] = (*SELECT_COLOR, 1.0)
    hj[:, 7] *= OUTLINE_SCALE
    return hb, hj


# ---------------------------------------------------------------------------------- meshes
def cylinder_mesh(n: int = 12):
    """Unit cylinder (radius 1, y 0..1), open ends: (vertices (V, 6) pos+normal, indices)."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c, s = np.cos(a), np.sin(a)
    verts = []
    for y in (0.0, 1.0):
        verts.append(np.c_[c, np.full(n, y), s, c, np.zeros(n), s])
    v = np.concatenate(verts)
    idx = []
    for i in range(n):
        k = (i + 1) % n
        idx += [i, k, n + i, k, n + k, n + i]
    return v.astype(np.float32), np.array(idx, dtype=np.int32)




# ---------------------------------------------------------------------------------- renderer
class SceneRenderer:
    """Draws the scene with a moderngl context (the app's window context or an EGL one)."""

    CLEAR = (0.20, 0.22, 0.25)

    def __init__(self, ctx):
        import moderngl
        self.mgl = moderngl
        self.ctx = ctx
        self.mesh_prog = ctx.program(vertex_shader=load_shader("mesh.vert"), fragment_shader=load_shader("mesh.frag"))
        self.ground_prog = ctx.program(vertex_shader=load_shader("ground.vert"),
                                       fragment_shader=load_shader("ground.frag"))
        self.line_prog = ctx.program(vertex_shader=load_shader("line.vert"), fragment_shader=load_shader("line.frag"))
        try:  # lines wider than a pixel as quads (a GL without geometry shaders: one-pixel lines)
            self.wide_prog = ctx.program(vertex_shader=load_shader("line.vert"), fragment_shader=load_shader("line.frag"),
                                         geometry_shader=load_shader("line_wide.geom"))
        except Exception:  # noqa: BLE001 - (moderngl raises its own Error kinds)
            self.wide_prog = None
        self.joint_prog = ctx.program(vertex_shader=load_shader("joint.vert"),
                                      fragment_shader=load_shader("joint.frag"))
        self._meshes = {}
        v, i = cylinder_mesh()
        vbo, ibo = ctx.buffer(v.tobytes()), ctx.buffer(i.tobytes())
        inst = ctx.buffer(reserve=20 * 4 * 64)
        vao = ctx.vertex_array(self.mesh_prog, [(vbo, "3f 3f", "in_pos", "in_normal"),
                                                (inst, "16f 4f/i", "in_model", "in_color")], ibo)
        self._meshes["bone"] = {"vbo": vbo, "ibo": ibo, "inst": inst, "vao": vao, "cap": 64, "stride": 80}
        jb = ctx.buffer(reserve=8 * 4 * 64)
        jvao = ctx.vertex_array(self.joint_prog, [(jb, "3f 4f 1f", "in_center", "in_color", "in_radius")])
        self._meshes["joint"] = {"inst": jb, "vao": jvao, "cap": 64, "stride": 32}
        hb, hjb = ctx.buffer(reserve=20 * 4 * 64), ctx.buffer(reserve=8 * 4 * 64)
        self._meshes["bone_rim"] = {"inst": hb, "cap": 64, "stride": 80, "vao": ctx.vertex_array(
            self.mesh_prog, [(vbo, "3f 3f", "in_pos", "in_normal"), (hb, "16f 4f/i", "in_model", "in_color")], ibo)}
        self._meshes["joint_rim"] = {"inst": hjb, "cap": 64, "stride": 32, "vao": ctx.vertex_array(
            self.joint_prog, [(hjb, "3f 4f 1f", "in_center", "in_color", "in_radius")])}
        quad = np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], dtype=np.float32)
        self._ground_vbo = ctx.buffer(quad.tobytes())
        self._ground_vao = ctx.vertex_array(self.ground_prog, [(self._ground_vbo, "2f", "in_xz")])
        self._line_cache: dict = {}  # id(points) -> (points ref, vbo, vao)
        self.show_ground = True
        self.show_shadows = True
        self.last_gather_ms = 0.0

    # ------------------------------------------------------------------ instances
    def _upload(self, name: str, data: np.ndarray) -> int:
        m = self._meshes[name]
        n = len(data)
        if n == 0:
            return 0
        if n > m["cap"]:
            cap = max(n, m["cap"] * 2)
            m["inst"].orphan(cap * m["stride"])
            m["cap"] = cap
        m["inst"].write(data.tobytes())
        return n

    def _overlay_vao(self, pts: np.ndarray, prog=None):
        """(the vertex array of ``pts`` for ``prog`` (the line program by default), its vertices)."""
        prog = prog or self.line_prog
        key = id(pts)
        hit = self._line_cache.get(key)
        if hit is None or hit[0] is not pts:
            data = np.ascontiguousarray(pts, dtype=np.float32).reshape(-1, 3)
            hit = self._line_cache[key] = [pts, self.ctx.buffer(data.tobytes()), {}, True, len(data)]
        hit[3] = True
        vao = hit[2].get(id(prog))
        if vao is None:
            vao = hit[2][id(prog)] = self.ctx.vertex_array(prog, [(hit[1], "3f", "in_pos")])
        return vao, hit[4]

    def _sweep_overlays(self) -> None:
        for key in [k for k, v in self._line_cache.items() if not v[3]]:
            _, vbo, vaos, _, _ = self._line_cache.pop(key)
            for vao in vaos.values():
                vao.release()
            vbo.release()
        for v in self._line_cache.values():
            v[3] = False

    # ------------------------------------------------------------------ draw
    def render(self, camera: Camera, size: tuple, chars: list[CharacterDraw], overlays=(), clear=True,
               errors: list | None = None, origin=(0, 0)) -> None:
        """Draw into the currently bound framebuffer, in the viewport of ``size`` = (w, h) pixels
        whose lower-left corner is ``origin`` (GL window coordinates)."""
        ctx, mgl = self.ctx, self.mgl
        w, h = int(size[0]), int(size[1])
        if clear:
            ctx.clear(*self.CLEAR, 1.0, depth=1.0)
        ctx.viewport = (int(origin[0]), int(origin[1]), w, h)
        vp = camera.view_proj(w / max(h, 1)).astype("f4")
        vp_bytes = vp.T.tobytes()  # column-major
        eye = tuple(float(x) for x in camera.eye())
        ctx.enable(mgl.DEPTH_TEST)
        ctx.depth_func = "<"
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)
        if self.show_ground:
            self.ground_prog["u_view_proj"].write(vp_bytes)
            self.ground_prog["u_eye"].value = eye
            self.ground_prog["u_extent"].value = 80.0
            tgt = np.asarray(camera.target)
            self.ground_prog["u_center"].value = (float(round(tgt[0])), float(round(tgt[2])))
            self._ground_vao.render()
        t0 = time.perf_counter()
        bones, joints = gather_instances(chars)
        rim_b, rim_j = outline_instances(chars, bones, joints)
        self.last_gather_ms = (time.perf_counter() - t0) * 1000
        nb = self._upload("bone", bones)
        nj = self._upload("joint", joints)
        self.mesh_prog["u_view_proj"].write(vp_bytes)
        self.mesh_prog["u_eye"].value = eye
        if nj or len(rim_j):
            self._joint_uniforms(camera, w, h)
        if nb and self.show_shadows:
            # contact shadow: the bones flattened onto the ground, drawn opaque and dark
            self.mesh_prog["u_shadow"].value = 1.0
            self._meshes["bone"]["vao"].render(instances=nb)
        self.mesh_prog["u_shadow"].value = 0.0
        if len(rim_b):
            # the selection's rim: thicker copies without depth writes, covered by the body
            ctx.fbo.depth_mask = False
            self._meshes["bone_rim"]["vao"].render(instances=self._upload("bone_rim", rim_b))
            self._draw_points("joint_rim", self._upload("joint_rim", rim_j))
            ctx.fbo.depth_mask = True
        if nb:
            self._meshes["bone"]["vao"].render(instances=nb)
        self._draw_points("joint", nj)
        if overlays:
            self._draw_overlays(vp_bytes, overlays, errors, (w, h))
        self._sweep_overlays()

    def _joint_uniforms(self, camera: Camera, w: int, h: int) -> None:
        view = camera.view_matrix()
        proj = camera.proj_matrix(w / max(h, 1))
        jp = self.joint_prog
        jp["u_view"].write(view.astype("f4").T.tobytes())
        jp["u_proj"].write(proj.astype("f4").T.tobytes())
        jp["u_view_inv"].write(view[:3, :3].T.astype("f4").T.tobytes())
        jp["u_viewport_h"].value = float(h)

    def _draw_points(self, name: str, n: int) -> None:
        if n:
            self.ctx.enable(self.mgl.PROGRAM_POINT_SIZE)
            self._meshes[name]["vao"].render(self.mgl.POINTS, vertices=n)
            self.ctx.disable(self.mgl.PROGRAM_POINT_SIZE)

    def _draw_overlays(self, vp_bytes, overlays, errors, viewport=(1.0, 1.0)) -> None:
        ctx, mgl = self.ctx, self.mgl
        for p in (self.line_prog, self.wide_prog):
            if p is not None:
                p["u_view_proj"].write(vp_bytes)
        viewport = (float(viewport[0]), float(viewport[1]))
        ctx.enable(mgl.BLEND | mgl.PROGRAM_POINT_SIZE)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        for prim in overlays:
            try:
                kind = prim.get("kind", "lines")
                pts = prim["points"]
                if pts is None or len(pts) == 0:
                    continue
                width = float(prim.get("width", 2.0))
                prog = self.wide_prog if kind != "points" and width > 1.0 and self.wide_prog is not None \
                    else self.line_prog
                vao, n = self._overlay_vao(pts, prog)
                col = tuple(float(c) for c in prim.get("color", (1, 1, 0, 1)))
                if len(col) == 3:
                    col = col + (1.0,)
                prog["u_color"].value = col
                if prim.get("depth", True):
                    ctx.enable(mgl.DEPTH_TEST)
                else:
                    ctx.disable(mgl.DEPTH_TEST)
                if kind == "points":
                    prog["u_point_size"].value = float(prim.get("size", 6.0))
                    prog["u_round"].value = 1.0
                    vao.render(mgl.POINTS, vertices=n)
                    continue
                prog["u_round"].value = 0.0
                if prog is self.wide_prog:
                    prog["u_viewport"].value = viewport
                    prog["u_width"].value = width
                else:
                    prog["u_point_size"].value = 1.0
                mode = mgl.LINES if kind == "segments" else mgl.LINE_STRIP
                vao.render(mode, vertices=n - (n % 2) if kind == "segments" else n)
            except Exception as exc:  # a bad primitive from a plugin never breaks the frame
                if errors is not None:
                    errors.append(f"overlay primitive: {type(exc).__name__}: {exc}")
        ctx.enable(mgl.DEPTH_TEST)
        ctx.disable(mgl.BLEND | mgl.PROGRAM_POINT_SIZE)


# ---------------------------------------------------------------------------------- store -> draw list
def root_path_points(arrays: MotionArrays, offset) -> np.ndarray:
    """(F, 3) root trajectory on the ground (y = 0.005) in world metres (``clip_ends``)."""
    p = arrays.clip_ends()[:, 0, :].astype(np.float32)
    p += np.asarray(offset, dtype=np.float32)
    p[:, 1] = 0.005
    return p


def entry_offset(entry) -> np.ndarray:
    off = entry.display.get("offset", (0.0, 0.0, 0.0))
    return np.asarray(off, dtype=np.float32).reshape(3)


def characters_from_store(store, cache: ArrayCache, time: float | None = None,
                          highlight_selected: bool = True, offsets: dict | None = None) -> list[CharacterDraw]:
    """One CharacterDraw per visible motion; ``offsets`` {name: (3,)} overrides (drag preview)."""
    out = []
    for name, e in store.motions.items():
        if not e.display.get("visible", True):
            continue
        a = cache.get(e.motion)
        off = entry_offset(e) if not offsets or name not in offsets else \
            np.asarray(offsets[name], dtype=np.float32).reshape(3)
        out.append(CharacterDraw(a, store.frame_of(name, time), off,
                                 tuple(e.display.get("color", (0.8, 0.8, 0.8))),
                                 1.0 if (highlight_selected and name == store.selected) else 0.0))
    return out


def scene_bounds(chars: list[CharacterDraw], whole_clip: bool = False):
    """(lo, hi) world box of the characters at their frames (or over their whole motion)."""
    if not chars:
        return np.array([-1.0, 0.0, -1.0]), np.array([1.0, 1.8, 1.0])
    los, his = [], []
    for c in chars:
        if whole_clip:
            lo, hi = c.arrays.bounds
        else:
            p = c.arrays.at(c.frame)[2]
            lo, hi = p.min(0), p.max(0)
        los.append(lo + c.offset)
        his.append(hi + c.offset)
    lo, hi = np.min(los, 0), np.max(his, 0)
    lo[1] = min(lo[1], 0.0)
    return lo, hi


def pick(chars: list[CharacterDraw], names: list[str], origin, direction, tol: float = 0.06):
    """The name of the character whose bone segment passes nearest the ray (within tol metres)."""
    best, best_d = None, tol
    for c, name in zip(chars, names):
        a = c.arrays
        _, _, ends, starts = a.at(c.frame)
        P0 = starts[a.bone_joints] + c.offset
        P1 = ends[a.bone_joints] + c.offset
        if len(P0) == 0:
            continue
        d = dist_ray_segments(np.asarray(origin), np.asarray(direction), P0, P1)
        m = float(d.min())
        if m < best_d:
            best, best_d = name, m
    return best


def dist_ray_segments(o, u, P0, P1) -> np.ndarray:
    """Distance between a ray (o, unit u) and each segment [P0, P1] (vectorized)."""
    v = P1 - P0
    w0 = o - P0
    a = 1.0
    b = v @ u
    c = np.einsum("ij,ij->i", v, v)
    d = w0 @ u
    e = np.einsum("ij,ij->i", v, w0)
    den = a * c - b * b
    sc = np.where(den > 1e-12, (b * e - c * d) / np.where(den > 1e-12, den, 1), 0.0)
    tc = np.where(den > 1e-12, (a * e - b * d) / np.where(den > 1e-12, den, 1), e / np.maximum(c, 1e-12))
    tc = np.clip(tc, 0.0, 1.0)
    sc = np.maximum((tc * b - d), 0.0)  # re-solve the ray parameter for the clamped segment point
    diff = (o + sc[:, None] * u) - (P0 + tc[:, None] * v)
    return np.linalg.norm(diff, axis=1)
