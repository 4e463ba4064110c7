"""Foot-plant console commands (issue: foot-plant detection). Owned by the foot-plant feature.

``detect_footplants MOTION [threshold|knee|auto]`` runs a detection (user overrides from
``left_heel_strikes ...`` still win and calibrate it) and stores it in the entry (undoable);
``print_footplants MOTION`` prints the effective intervals: the same object as
``mocapviewer footplants ASF AMC --json``.
"""
from __future__ import annotations

from ..analysis import footplants as fpm
from ..store import FOOT_PARTS
from .registry import CommandError, Reply, command

METHODS = fpm.METHODS


def on_load(ctx, entry) -> None:
    """Called by `load` for every new motion: run the automatic detection and store it in
    ``entry.footplants``.  Never raises: on failure it stores nothing and leaves a warning
    (in the motion's warnings, which `load` prints)."""
    try:
        entry.footplants = fpm.detect_footplants(entry.motion, "auto",
                                                 seeds=dict(entry.footplant_overrides) or None)
    except Exception as exc:  # noqa: BLE001 - loading must not fail because of detection
        entry.footplants = None
        msg = f"foot-plant detection failed: {exc}"
        try:
            entry.motion.warnings.append(msg)
        except Exception:  # noqa: BLE001
            pass
        entry.state["footplants_warning"] = msg


def result_of(entry) -> dict:
    """The printed object: effective intervals (overrides win), the method and frame count."""
    eff = entry.effective_footplants()
    det = entry.footplants or {}
    out = {p: [[int(s), int(e)] for s, e in eff[p]] for p in FOOT_PARTS}
    out["method"] = det.get("method", "none")
    out["frames"] = int(entry.motion.n_frames)
    return out


@command("detect_footplants", "detect_footplants MOTION [threshold|knee|auto]",
         "Detect heel and toe plant intervals (user overrides still win).", "detect_footplants 07_01.amc auto",
         mutates=True, complete=("motion",))
def cmd_detect(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [METHOD]")
    e = ctx.entry(args[0])
    method = args[1] if len(args) == 2 else "auto"
    if method not in METHODS:
        raise CommandError(f"expected a method among {', '.join(METHODS)}, found {method!r}")
    try:
        e.footplants = fpm.detect_footplants(e.motion, method, seeds=dict(e.footplant_overrides) or None)
    except fpm.KneeNotApplicable as exc:
        raise CommandError(f"the knee method does not apply to {e.name}: {exc} (try threshold)") from None
    except fpm.FootplantError as exc:
        raise CommandError(f"{e.name}: {exc}") from None
    e.state.pop("footplants_warning", None)
    ctx.store.notify("footplants", e.name)
    r = result_of(e)
    return Reply(r, fpm.format_table(r, e.name, tuple(e.footplant_overrides)))


@command("print_footplants", "print_footplants MOTION", "Print the four plant interval lists of a motion.",
         "print_footplants 07_01.amc", complete=("motion",))
def cmd_print(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    r = result_of(e)
    return Reply(r, fpm.format_table(r, e.name, tuple(e.footplant_overrides)))


@command("set_footplants", "set_footplants MOTION PART [s1 e1 s2 e2 ...]",
         "Set one plant lane (left_heel left_toe right_heel right_toe) to the given intervals, "
         "overriding detection; with no intervals the lane is set EMPTY (unlike the strikes commands, "
         "which print it).", "set_footplants 07_01.amc left_toe 68 134 199 262", mutates=True,
         complete=("motion", "part"))
def cmd_set(ctx, args):
    if len(args) < 2:
        raise CommandError("expected MOTION PART [s1 e1 ...]")
    e = ctx.entry(args[0])
    part = args[1]
    if part not in FOOT_PARTS:
        raise CommandError(f"expected one of {', '.join(FOOT_PARTS)}, found {part!r}")
    from .cmd_core import parse_intervals
    ivs = parse_intervals(e, args[2:])
    e.footplant_overrides[part] = ivs
    ctx.store.notify("footplants", e.name)
    return Reply({"motion": e.name, "part": part, "intervals": ivs},
                 f"{e.name} {part}: " + (" ".join(f"{s}-{t}" for s, t in ivs) or "no intervals") + " (user)")
