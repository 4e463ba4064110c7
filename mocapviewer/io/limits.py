"""The limits a number must respect wherever it comes in: the readers, the console's commands
and the command line check against the same values, so a rate, a duration or a length that one
door refuses is refused by all."""
from __future__ import annotations

import math

MIN_FPS, MAX_FPS = 1.0, 10000.0  # frame rates (BVH Frame Time, set_fps, --fps)
MAX_SECONDS = 3600.0  # a duration asked for (graph walks)
MAX_VALUE = 1e9  # any number read from a file (lengths, offsets, channel values), in file units
MAX_METRES = 1000.0  # a place, a distance or a spacing asked for, in metres (offsets, path points, thresholds)
MAX_FRAMES = 10_000_000  # frames a motion may have (a day at 120 fps); frame numbers beyond are refused


# numbers as the console and the command line take them: ASCII digits only (float() and int()
# would take 1_0 and other scripts' digits, which the readers refuse)
WHOLE = r"[+-]?[0-9]{1,18}"
DECIMAL = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"


def fps_problem(fps: float) -> str | None:
    """Why a frame rate is refused, or None."""
    if not (math.isfinite(fps) and MIN_FPS <= fps <= MAX_FPS):
        return f"a frame rate must lie in {MIN_FPS:g}..{MAX_FPS:g} fps, found {fps:g}"
    return None


def value_problem(v: float) -> str | None:
    """What a number read from a file should have been ("expected ..."), or None when it is fine."""
    if not math.isfinite(v):
        return "expected a finite number"
    if abs(v) > MAX_VALUE:
        return f"expected a number within ±{MAX_VALUE:g}"
    return None


def nonfinite_at(obj, where: str = "result") -> str | None:
    """Where a JSON-bound value (dicts, lists, floats) holds inf or nan, or None."""
    stack = [(obj, where)]
    while stack:
        x, at = stack.pop()
        if isinstance(x, float) and not math.isfinite(x):
            return f"{at} is {x}"
        if isinstance(x, dict):
            stack.extend((v, f"{at}.{k}") for k, v in x.items())
        elif isinstance(x, (list, tuple)):
            stack.extend((v, f"{at}[{i}]") for i, v in enumerate(x))
    return None


def finite_json(obj, **kw) -> str:
    """``json.dumps`` that never writes Infinity or NaN (not JSON): ValueError naming the place."""
    import json
    try:
        return json.dumps(obj, allow_nan=False, **kw)
    except ValueError:
        where = nonfinite_at(obj) or "a value"
        raise ValueError(f"cannot write the answer as JSON: {where}, not a finite number") from None
