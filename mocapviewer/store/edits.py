"""Edit records: the layers of a motion's edit stack.

A loaded motion is its source plus an ordered tuple of ``Edit`` records; the current motion
is the fold of the enabled records over the source (``store.evaluate``).  A record is small
and immutable: a kind and that kind's parameters (a frozen dataclass of numbers, strings and
tuples), so undo keeps records, caches key on them and project files write them as JSON.

Kinds (one module each does the work: editing/signal.py, editing/path.py, editing/footskate.py):

``signal``    FFT filter/gain and multiresolution band gains per channel, clamped to the
              joint limits when ``clamp`` is on.  One re-tunable layer per motion.
``path``      the root path edit: the path is fitted to the layer's input with the layer's
              knots (relative to the frame range, so it refits on any input), and the
              control points move by ``delta``; ``cleanup`` runs the footskate clean-up on the
              result with the plants of the input.
``footskate`` the footskate clean-up alone (Kovar et al. 2002), plants of its input.
``fps``       the frame rate (CMU and HDM05 store none).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, fields, replace

KINDS = ("signal", "path", "footskate", "fps")
_uids = itertools.count(1)


def new_uid() -> int:
    return next(_uids)


class EditError(ValueError):
    pass


# ------------------------------------------------------------------ parameters
@dataclass(frozen=True)
class SignalParams:
    """``fft``: (label, ratio or None, gain) per channel; ``bands``: (label, gains per band,
    band 0 the finest) per channel; both sorted by label, identity entries dropped."""
    fft: tuple = ()
    bands: tuple = ()
    clamp: bool = True

    def fft_of(self, label: str) -> tuple:
        for k, r, g in self.fft:
            if k == label:
                return r, g
        return None, 1.0

    def gains_of(self, label: str, nb: int) -> list[float]:
        """The label's band gains for a motion with ``nb`` bands (missing bands: 1)."""
        for k, g in self.bands:
            if k == label:
                return (list(g) + [1.0] * nb)[:nb]
        return [1.0] * nb

    def with_fft(self, labels, *, ratio=..., gain=...) -> "SignalParams":
        d = {k: (r, g) for k, r, g in self.fft}
        for k in labels:
            r, g = d.get(k, (None, 1.0))
            d[k] = (r if ratio is ... else (ratio or None), g if gain is ... else float(gain))
        fft = tuple(sorted((k, r, g) for k, (r, g) in d.items() if r or g != 1.0))
        return replace(self, fft=fft)

    def with_bands(self, labels, bands, gain: float, nb: int) -> "SignalParams":
        d = {k: list(g) for k, g in self.bands}
        for k in labels:
            g = (d.get(k, []) + [1.0] * nb)[:max(nb, len(d.get(k, [])))]
            for b in bands:
                g[b] = float(gain)
            d[k] = g
        return replace(self, bands=_clean_bands(d))

    def without(self, labels) -> "SignalParams":
        drop = set(labels)
        return replace(self, fft=tuple(x for x in self.fft if x[0] not in drop),
                       bands=tuple(x for x in self.bands if x[0] not in drop))

    @property
    def empty(self) -> bool:
        return not self.fft and not self.bands

    @property
    def channels(self) -> set:
        """The labels of the channels this layer edits (FFT or band gains)."""
        return {r[0] for r in self.fft + self.bands}

    def state(self, nb: int) -> dict:
        """The dict ``editing.signal.apply_signal`` takes, gains fitted to ``nb`` bands."""
        return {"fft": {k: {"ratio": r, "gain": g} for k, r, g in self.fft},
                "bands": {k: self.gains_of(k, nb) for k, _ in self.bands}}

    def summary(self) -> str:
        parts = []
        if self.fft:
            parts.append(f"FFT on {len(self.fft)} channel(s)")
        if self.bands:
            parts.append(f"band gains on {len(self.bands)} channel(s)")
        return ", ".join(parts) or "no change" + ("" if self.clamp else "")


def _clean_bands(d: dict) -> tuple:
    return tuple(sorted((k, tuple(float(v) for v in g)) for k, g in d.items() if any(v != 1.0 for v in g)))


@dataclass(frozen=True)
class PathParams:
    """``knots``: the path's full clamped knot vector divided by the frame range (0..1), so
    the layer refits on any input; ``delta``: (dx, dz) per control point, file units;
    ``inserted``: the knots of ``knots`` added after the fit (``add_control_point``): the fit is
    made without them and they are inserted into it, so that adding a point changes no curve."""
    knots: tuple
    delta: tuple
    per_second: float = 1.5
    mode: str = "duration"
    turn: str = "auto"
    cleanup: bool = True
    stretch: float = 0.03
    touched: bool = False  # a point was moved (maybe back): the edit and its clean-up run
    inserted: tuple = ()

    @property
    def fit_key(self) -> tuple:
        """What the fitted path depends on (besides its input): a key for what is derived from it."""
        return self.knots, self.inserted

    def fit_knots(self) -> tuple:
        """``knots`` without the ``inserted`` ones: the knots the path is fitted on."""
        rest = list(self.knots)
        for k in self.inserted:
            rest.remove(k)
        return tuple(rest)

    @property
    def n_ctrl(self) -> int:
        return len(self.delta)

    @property
    def moved(self) -> bool:
        """False for a path as fitted (the layer then leaves the motion as it is)."""
        return self.touched or any(dx or dz for dx, dz in self.delta)

    def summary(self) -> str:
        n = sum(1 for dx, dz in self.delta if dx or dz)
        s = f"{self.n_ctrl} control points, {n} moved, {self.mode} mode, turn {self.turn}"
        return s + (", clean-up" if self.cleanup else "")


@dataclass(frozen=True)
class FootskateParams:
    stretch: float = 0.03

    def summary(self) -> str:
        return f"limb stretch up to {self.stretch:g}"


@dataclass(frozen=True)
class FpsParams:
    fps: float

    def summary(self) -> str:
        return f"{self.fps:g} fps"


PARAMS = {"signal": SignalParams, "path": PathParams, "footskate": FootskateParams, "fps": FpsParams}
LABELS = {"signal": "signal", "path": "root path", "footskate": "footskate clean-up", "fps": "frame rate"}


@dataclass(frozen=True)
class Edit:
    kind: str
    params: object
    enabled: bool = True
    uid: int = field(default_factory=new_uid, compare=False)

    def __post_init__(self):
        if self.kind not in PARAMS or not isinstance(self.params, PARAMS[self.kind]):
            raise EditError(f"unknown edit {self.kind!r} or parameters of another kind")

    @property
    def key(self) -> tuple:
        """What the layer's result depends on besides its input (cache key)."""
        return (self.kind, self.params)

    @property
    def leaves_as_is(self) -> bool:
        """The layer is known to leave its input as it is (a root path as fitted, no point
        moved): a motion derived from the stack is not stale for it."""
        return self.kind == "path" and not self.params.moved

    def describe(self) -> str:
        return f"{LABELS[self.kind]}: {self.params.summary()}"


# ------------------------------------------------------------------ JSON (project files)
OMITTED_EMPTY = ("inserted",)  # parameters a file leaves out while empty (readers before them read it)


def to_json(e: Edit) -> dict:
    p = {f.name: _plain(getattr(e.params, f.name)) for f in fields(e.params)
         if not (f.name in OMITTED_EMPTY and getattr(e.params, f.name) == ())}
    return {"kind": e.kind, "enabled": bool(e.enabled), "params": p}


def _plain(v):
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    return v


def _tuples(v):
    if isinstance(v, list):
        return tuple(_tuples(x) for x in v)
    return v


def from_json(d: dict, where: str = "edit") -> Edit:
    """An Edit from its JSON form; EditError naming ``where`` when it is not one."""
    if not isinstance(d, dict) or not isinstance(d.get("kind"), str) or d["kind"] not in PARAMS \
            or not isinstance(d.get("params"), dict):
        raise EditError(f"{where}: expected {{'kind': one of {', '.join(KINDS)}, 'params': {{...}}}}")
    cls = PARAMS[d["kind"]]
    names = {f.name for f in fields(cls)}
    extra = set(d["params"]) - names
    if extra:
        raise EditError(f"{where}: unknown {d['kind']} parameter(s) {', '.join(sorted(extra))}")
    try:
        params = cls(**{k: _tuples(v) for k, v in d["params"].items()})
    except TypeError as exc:
        raise EditError(f"{where}: {exc}") from None
    _check_numbers(params, where)
    problem = CHECKS[d["kind"]](params)
    if problem:
        raise EditError(f"{where}: expected {problem}")
    enabled = d.get("enabled", True)
    if not isinstance(enabled, bool):
        raise EditError(f"{where}: expected \"enabled\": true or false, found {enabled!r}")
    return Edit(d["kind"], params, enabled)


def _check_numbers(params, where: str) -> None:
    def walk(v):
        if isinstance(v, tuple):
            for x in v:
                walk(x)
        elif isinstance(v, bool) or v is None or isinstance(v, str):
            return
        elif not isinstance(v, (int, float)) or not math.isfinite(v):
            raise EditError(f"{where}: expected finite numbers, found {v!r}")
    for f in fields(params):
        walk(getattr(params, f.name))


# what a record read from a file must hold (the commands that make records never make others);
# each returns what was expected, or None
MAX_GAIN = 100.0  # the largest gain's magnitude (band_gain and fft_filter take no more)
MAX_STRETCH = 0.2  # the largest limb stretch the clean-up takes (footskate_cleanup)


def is_number(v) -> bool:
    """A JSON number (not a boolean, which Python counts as an int)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _gain(v) -> bool:
    return is_number(v) and abs(v) <= MAX_GAIN


def _labels(rows) -> bool:
    names = [r[0] for r in rows]
    return all(isinstance(n, str) and n for n in names) and len(set(names)) == len(names)


def _check_signal(p: SignalParams) -> str | None:
    if not isinstance(p.fft, tuple) or not all(isinstance(r, tuple) and len(r) == 3 for r in p.fft) \
            or not _labels(p.fft) or not all((r is None or (is_number(r) and 0 < r <= 1)) and _gain(g) for _, r, g in p.fft):
        return f"\"fft\": [[channel, ratio in (0, 1] or null, gain within ±{MAX_GAIN:g}], ...]"
    if not isinstance(p.bands, tuple) or not all(isinstance(r, tuple) and len(r) == 2 for r in p.bands) \
            or not _labels(p.bands) or not all(isinstance(g, tuple) and g and all(map(_gain, g)) for _, g in p.bands):
        return f"\"bands\": [[channel, [gain within ±{MAX_GAIN:g} per band, ...]], ...]"
    if not isinstance(p.clamp, bool):
        return "\"clamp\": true or false"
    return None


def _check_path(p: PathParams) -> str | None:
    from ..editing.path import MODES, TURNS
    from ..io.limits import MAX_VALUE
    k = p.knots
    if not (isinstance(k, tuple) and len(k) >= 8 and all(map(is_number, k)) and k[0] == 0 and abs(k[-1] - 1) <= 1e-9
            and all(a <= b for a, b in zip(k, k[1:]))):
        return "\"knots\": at least 8 numbers rising from 0 to 1"
    d = p.delta
    if not (isinstance(d, tuple) and len(d) == len(k) - 4
            and all(isinstance(x, tuple) and len(x) == 2 and all(abs(v) <= MAX_VALUE for v in x if is_number(v))
                    and all(map(is_number, x)) for x in d)):
        return f"\"delta\": {len(k) - 4} [dx, dz] pairs within ±{MAX_VALUE:g} (one per control point of the knots)"
    ins, inner = p.inserted, k[4:-4]
    if not (isinstance(ins, tuple) and all(map(is_number, ins)) and len(set(ins)) == len(ins)
            and all(x in inner for x in ins) and len(k) - len(ins) >= 8):
        return "\"inserted\": distinct interior numbers of \"knots\", at least 8 of them left"
    if not (is_number(p.per_second) and 0 < p.per_second <= MAX_VALUE):
        return "\"per_second\": a positive number"
    if p.mode not in MODES or p.turn not in TURNS:
        return f"\"mode\" one of {', '.join(MODES)} and \"turn\" one of {', '.join(TURNS)}"
    if not (isinstance(p.cleanup, bool) and isinstance(p.touched, bool)):
        return "\"cleanup\" and \"touched\": true or false"
    return _check_stretch(p.stretch)


def _check_stretch(v) -> str | None:
    return None if is_number(v) and 0 <= v <= MAX_STRETCH else f"\"stretch\": a number in [0, {MAX_STRETCH:g}]"


def fps_expected(v) -> str | None:
    """What a frame rate read from a file must be, or None when ``v`` is one."""
    from ..io.limits import MAX_FPS, MIN_FPS, fps_problem
    if is_number(v) and fps_problem(v) is None:
        return None
    return f"\"fps\": a frame rate in {MIN_FPS:g}..{MAX_FPS:g}, found {v!r}"


CHECKS = {"signal": _check_signal, "path": _check_path, "footskate": lambda p: _check_stretch(p.stretch),
          "fps": lambda p: fps_expected(p.fps)}
