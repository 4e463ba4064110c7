"""Foot-plant console commands (issue: foot-plant detection). Owned by the foot-plant feature."""
from __future__ import annotations

from .registry import CommandError, NotAvailable, command

METHODS = ("threshold", "knee", "auto")


def on_load(ctx, entry) -> None:
    """Called by `load` for every new motion: detect its foot plants (not yet available)."""
    return None


@command("detect_footplants", "detect_footplants MOTION [threshold|knee|auto]",
         "Detect heel and toe plant intervals (user overrides still win).", "detect_footplants 07_01.amc auto",
         mutates=True, complete=("motion",))
def cmd_detect(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [METHOD]")
    ctx.entry(args[0])
    if len(args) == 2 and args[1] not in METHODS:
        raise CommandError(f"expected a method among {', '.join(METHODS)}, found {args[1]!r}")
    raise NotAvailable("foot-plant detection")


@command("print_footplants", "print_footplants MOTION", "Print the four plant interval lists of a motion.",
         "print_footplants 07_01.amc", complete=("motion",))
def cmd_print(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    ctx.entry(args[0])
    raise NotAvailable("foot-plant detection")
