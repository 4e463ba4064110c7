"""Length units of a skeleton's file values: guessed for BVH from the rest size, set by hand.

An ASF states its unit (``length``, the Acclaim inch rule: ``Skeleton.metres_per_unit``).  A
BVH states none: its values are taken in the unit that makes the rest skeleton closest to a
1.7 m human (on a log scale) among metres, centimetres, millimetres and inches, plus the CMU
unit (0.45 inch: ``length 0.45`` of the CMU ASFs, which the cgspeed conversions keep) for a
skeleton with CMU-BVH or CMU ASF joint names.  ``set_units`` overrides the guess.
"""
from __future__ import annotations

import math

from .skeleton import INCH, Skeleton

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "inch": INCH, "cmu": INCH / 0.45}
MPU_RANGE = (1e-6, 1e3)  # metres per unit a file may mean: a micrometre to a kilometre (beyond, squares overflow)
HUMAN_M = 1.7  # the size the guess aims for


def unit_metres(unit) -> float:
    """Metres per file unit of a unit name (``UNITS``; ``in``/``inches`` too) or a positive number."""
    if isinstance(unit, str):
        u = unit.strip().lower()
        u = {"in": "inch", "inches": "inch", "metres": "m", "meters": "m"}.get(u, u)
        if u in UNITS:
            return UNITS[u]
        try:
            unit = float(u)
        except ValueError:
            raise ValueError(f"unknown unit {unit!r} (expected {', '.join(UNITS)} or metres per unit)") from None
    v = float(unit)
    if not (MPU_RANGE[0] <= v <= MPU_RANGE[1]):
        raise ValueError(f"metres per unit must lie in [{MPU_RANGE[0]:g}, {MPU_RANGE[1]:g}], got {unit!r}")
    return v


def unit_name(skel: Skeleton) -> str:
    """The name of the skeleton's unit (``cm``, ...) or its metres per unit as text."""
    mpu = skel.metres_per_unit
    for name, v in UNITS.items():
        if math.isclose(mpu, v, rel_tol=1e-9):
            return name
    return f"{mpu:g} m"


def guess_metres_per_unit(skel: Skeleton) -> float:
    """Metres per file unit of a skeleton whose file states no unit (see the module doc)."""
    from .bodyparts import naming_scheme
    size = skel.size()
    if not (size > 0 and math.isfinite(size)):
        return 1.0
    # the CMU unit for CMU joint names: the cgspeed conversions' and an ASF's own (a BVH written
    # from a CMU or HDM05 AMC keeps its names and its numbers)
    names = ["m", "cm", "mm", "inch"] + (["cmu"] if naming_scheme(skel) in ("cmu-bvh", "cmu") else [])
    best = min(names, key=lambda u: abs(math.log(size * UNITS[u] / HUMAN_M)))
    return UNITS[best]


def set_units(motion, unit):
    """The motion with its file values taken in ``unit`` (a name of ``UNITS`` or metres per
    unit).  The numbers do not change, only what they mean: metric thresholds, the viewer's
    scale, ``--metres`` output.  A new Motion (and skeleton copy): the old one is kept for undo."""
    from .motion import Motion
    skel = motion.skeleton.with_metres_per_unit(unit_metres(unit))
    return Motion(skel, motion.channels, fps=motion.fps, name=motion.name, source=motion.source,
                  warnings=motion.warnings)
