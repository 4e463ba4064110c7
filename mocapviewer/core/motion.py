"""The motion model: a skeleton, one (frames x channels) float64 array, fps and a name.

A Motion is immutable in spirit: edits make a new Motion with ``with_channels``; the store
keeps the old one for undo.  Forward kinematics is computed on first use and cached.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .skeleton import Skeleton

if TYPE_CHECKING:  # FK (and what it imports) loads on first use: reading a file needs none
    from .kinematics import FKResult

DEFAULT_FPS = 120.0  # CMU and HDM05 store no rate; both captured at 120 Hz


class Motion:
    def __init__(self, skeleton: Skeleton, channels: np.ndarray, *, fps: float = DEFAULT_FPS,
                 name: str = "", source: str | None = None, warnings: list | None = None):
        channels = np.array(channels, dtype=np.float64, copy=True)
        if channels.ndim != 2 or channels.shape[1] != skeleton.n_channels:
            raise ValueError(f"channels must be (frames, {skeleton.n_channels}), got {channels.shape}")
        if not fps or fps <= 0 or not np.isfinite(fps):
            raise ValueError(f"fps must be a positive number, got {fps}")
        channels.setflags(write=False)
        self.skeleton = skeleton
        self.channels = channels
        self.fps = float(fps)
        self.name = name
        self.source = source
        self.warnings = list(warnings or [])
        self._fk: "FKResult | None" = None

    def __deepcopy__(self, memo):  # immutable: snapshots share it
        return self

    # ------------------------------------------------------------------ basics
    @property
    def n_frames(self) -> int:
        return int(self.channels.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first to one past the last frame (n_frames / fps)."""
        return self.n_frames / self.fps

    @property
    def joint_names(self) -> list[str]:
        return self.skeleton.joint_names

    def channel(self, joint: str, dof: str) -> np.ndarray:
        return self.channels[:, self.skeleton.channel_index(joint, dof)]

    def with_channels(self, channels: np.ndarray, *, name: str | None = None) -> "Motion":
        return Motion(self.skeleton, channels, fps=self.fps, name=self.name if name is None else name,
                      source=self.source, warnings=self.warnings)

    def with_fps(self, fps: float) -> "Motion":
        return Motion(self.skeleton, self.channels, fps=fps, name=self.name, source=self.source,
                      warnings=self.warnings)

    def cache_nbytes(self) -> int:
        """Bytes a cache holding this motion keeps: its channels and (once computed or
        soon) its forward kinematics (rotations, positions, starts: 15 floats a joint)."""
        F, J = self.n_frames, self.skeleton.n_joints
        return int(self.channels.nbytes + 15 * 8 * F * J)

    # ------------------------------------------------------------------ kinematics
    @property
    def fk_cached(self) -> bool:
        """Whether ``fk()`` has been computed (reading it costs nothing then)."""
        return self._fk is not None

    def fk(self) -> "FKResult":
        if self._fk is None:
            from .kinematics import forward_kinematics
            self._fk = forward_kinematics(self.skeleton, self.channels)
        return self._fk

    def global_positions(self, metres: bool = False) -> np.ndarray:
        """(frames, joints, 3): the root's position and every bone's END point."""
        p = self.fk().positions
        return p * self.skeleton.metres_per_unit if metres else p

    def global_rotations(self) -> np.ndarray:
        """(frames, joints, 3, 3) global rotation matrices."""
        return self.fk().rotations

    def global_quaternions(self) -> np.ndarray:
        """(frames, joints, 4) global rotations as scalar-last unit quaternions."""
        return self.fk().quaternions()

    def summary(self) -> dict:
        sk = self.skeleton
        return {
            "name": self.name,
            "frames": self.n_frames,
            "fps": self.fps,
            "duration": self.duration,
            "bones": sk.n_joints - 1,
            "joints": sk.n_joints,
            "channels": sk.n_channels,
            "units": {"length": sk.length_unit, "mass": sk.units.get("mass", 1.0), "angle": sk.angle_unit,
                      "metres_per_unit": sk.metres_per_unit},
            "warnings": [str(w) for w in self.warnings],
        }

    def __repr__(self) -> str:
        return f"Motion({self.name!r}, {self.n_frames} frames @ {self.fps:g} fps, {self.skeleton!r})"

