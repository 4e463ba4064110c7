"""The skeleton model: joints in topological order, their rest geometry and their channels.

Joint 0 is the root; joints 1.. are the ASF bones in topological order (parent index <
child index).  A joint's "position" in this package is the root's position for the root and
the bone's END point for a bone, as in the Acclaim convention.

Angles are kept in degrees everywhere (axis angles, limits, rotation channels); an ASF or
AMC in radians is converted on reading.  Lengths are in the file's units; ``metres_per_unit``
converts them.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np

from .rotations import euler_matrices

ROT_DOFS = ("rx", "ry", "rz")
TRANS_DOFS = ("tx", "ty", "tz")
ALL_DOFS = ROT_DOFS + TRANS_DOFS + ("l",)
INCH = 0.0254


@dataclass
class Joint:
    name: str
    parent: int  # -1 for the root
    dofs: tuple[str, ...]  # channel names in file order, e.g. ("rx", "ry", "rz")
    direction: np.ndarray = field(default_factory=lambda: np.zeros(3))  # unit vector, world rest frame
    length: float = 0.0
    axis: np.ndarray = field(default_factory=lambda: np.zeros(3))  # degrees
    axis_order: str = "XYZ"  # order of the axis angles (and of the root's rotation)
    limits: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (len(dofs), 2), degrees for rotations
    bone_id: int | None = None
    extra: dict = field(default_factory=dict)  # unparsed ASF fields kept for writing back
    direction_file: np.ndarray | None = None  # the direction as written in the file (before normalising)

    @property
    def rotation_order(self) -> str:
        """Euler order (lowercase, extrinsic, first listed applied first) of the rotation dofs."""
        if self.parent < 0:
            # The root: its `axis` line names the order of its rotation.
            present = [d for d in self.dofs if d in ROT_DOFS]
            return "".join(c for c in self.axis_order.lower() if f"r{c}" in present)
        return "".join(d[1] for d in self.dofs if d in ROT_DOFS)


class Skeleton:
    """Joints (root first, then bones in topological order) and the channel layout."""

    def __init__(self, joints: list[Joint], *, name: str = "", units: dict | None = None,
                 version: str = "1.10", documentation: str = "", root_position=None,
                 root_orientation=None, source: str | None = None, angle_unit: str = "deg"):
        self.joints = joints
        self.name = name
        self.units = dict(units or {"mass": 1.0, "length": 1.0, "angle": "deg"})
        self.version = version
        self.documentation = documentation
        self.root_position = np.zeros(3) if root_position is None else np.asarray(root_position, float)
        self.root_orientation = np.zeros(3) if root_orientation is None else np.asarray(root_orientation, float)
        self.source = source
        self.angle_unit = angle_unit
        for i, j in enumerate(joints):
            if i == 0 and j.parent != -1:
                raise ValueError("joint 0 must be the root")
            if i > 0 and not (0 <= j.parent < i):
                raise ValueError(f"joint {j.name} is not in topological order")
        self._index = {j.name: i for i, j in enumerate(joints)}
        # Channel layout: joints in order, each joint's dofs in its file order.
        self.channel_names: list[tuple[str, str]] = []
        self.channel_offset = np.zeros(len(joints), dtype=np.int64)
        self.channel_count = np.zeros(len(joints), dtype=np.int64)
        for i, j in enumerate(joints):
            self.channel_offset[i] = len(self.channel_names)
            self.channel_count[i] = len(j.dofs)
            self.channel_names.extend((j.name, d) for d in j.dofs)
        self.parents = np.array([j.parent for j in joints], dtype=np.int64)
        self._precompute()

    def __deepcopy__(self, memo):  # treated as immutable once built
        return self

    # ----------------------------------------------------------------- lookups
    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def n_channels(self) -> int:
        return len(self.channel_names)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"unknown joint {name!r}") from None

    def has_joint(self, name: str) -> bool:
        return name in self._index

    def channel_index(self, joint: str, dof: str) -> int:
        j = self.joints[self.index(joint)]
        dof = dof.lower()
        if dof not in j.dofs:
            raise KeyError(f"joint {joint!r} has no dof {dof!r} (it has {' '.join(j.dofs) or 'none'})")
        return int(self.channel_offset[self.index(joint)] + j.dofs.index(dof))

    def children(self, i: int) -> list[int]:
        return [k for k, j in enumerate(self.joints) if j.parent == i]

    def subtree(self, i: int) -> list[int]:
        """Joint i and all its descendants (topological order)."""
        out = [i]
        member = np.zeros(self.n_joints, bool)
        member[i] = True
        for k in range(i + 1, self.n_joints):
            if member[self.joints[k].parent]:
                member[k] = True
                out.append(k)
        return out

    def limits_array(self) -> np.ndarray:
        """(n_channels, 2) lower/upper limits; +-inf where the ASF gives none."""
        out = np.tile(np.array([-np.inf, np.inf]), (self.n_channels, 1))
        for i, j in enumerate(self.joints):
            if len(j.limits):
                o = self.channel_offset[i]
                out[o:o + len(j.dofs)] = j.limits
        return out

    # ----------------------------------------------------------------- units
    @property
    def length_unit(self) -> float:
        return float(self.units.get("length", 1.0))

    @property
    def metres_per_unit(self) -> float:
        """Scale from file units to metres.

        The Acclaim/VICON rule (CMU FAQ): file value = inches * ``length``, so metres =
        value / length * 0.0254 (``length 0.45`` -> 0.056444).  Some exporters (NaturalMotion
        endorphin, ``length 0.01``) write metres directly; when the inch rule would make the
        rest skeleton implausibly tall (over 3 m or under 0.3 m) while taking the values as
        metres gives a human size, the values are taken as metres.
        """
        cached = getattr(self, "_mpu", None)
        if cached is None:
            inch_rule = INCH / self.length_unit if self.length_unit > 0 else INCH
            h = self.rest_height()
            cached = 1.0 if (h > 0 and not (0.3 <= h * inch_rule <= 3.0) and 0.3 <= h <= 3.0) else inch_rule
            self._mpu = cached
        return cached

    def with_metres_per_unit(self, mpu: float) -> "Skeleton":
        """A copy of this skeleton whose file units are ``mpu`` metres each (a BVH's guessed unit,
        ``set_units``); its ``length`` unit follows the Acclaim rule, so an ASF written from it
        reads back in the same unit."""
        if not (mpu > 0 and np.isfinite(mpu)):
            raise ValueError(f"metres per unit must be a positive number, got {mpu}")
        new = copy.copy(self)
        new.units = {**self.units, "length": INCH / mpu}
        new._mpu = float(mpu)
        return new

    def rest_height(self) -> float:
        """Vertical (y) extent of the rest pose, in file units."""
        if self.n_joints < 2:
            return 0.0
        y = self._rest_positions[:, 1]
        return float(y.max() - y.min())

    # ----------------------------------------------------------------- geometry
    def _precompute(self):
        n = self.n_joints
        self.C = np.zeros((n, 3, 3))
        axes = np.array([j.axis if i > 0 else self.root_orientation for i, j in enumerate(self.joints)], float)
        orders = [j.axis_order.lower() for j in self.joints]
        for order in set(orders):  # one call per axis order (usually all "xyz")
            ids = [i for i, o in enumerate(orders) if o == order]
            self.C[ids] = euler_matrices(order, axes[ids])
        self.Cinv = np.transpose(self.C, (0, 2, 1)).copy()
        self.offsets = np.array([j.direction * j.length for j in self.joints])
        pos = np.zeros((n, 3))
        for i in range(1, n):
            pos[i] = pos[self.joints[i].parent] + self.offsets[i]
        self._rest_positions = pos

    def rest_positions(self) -> np.ndarray:
        return self._rest_positions.copy()

    def size(self) -> float:
        """A characteristic size (file units): the largest extent of the rest pose."""
        p = self._rest_positions
        return float(np.max(p.max(0) - p.min(0))) if len(p) > 1 else 1.0

    def bone_lengths(self) -> np.ndarray:
        return np.array([j.length for j in self.joints])

    def __repr__(self) -> str:
        return f"Skeleton({self.name!r}, {self.n_joints} joints, {self.n_channels} channels)"
