"""Path-editing and footskate console commands (issue: path editing). Owned by that feature."""
from __future__ import annotations

from .registry import CommandError, NotAvailable, command, to_float, to_int


@command("root_path", "root_path MOTION", "Fit the smoothed root path and its control points.", "root_path 07_01.amc",
         mutates=True, complete=("motion",))
def cmd_root_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    ctx.entry(args[0])
    raise NotAvailable("path editing")


@command("display_root_path", "display_root_path MOTION", "Toggle the display of a motion's root path.",
         "display_root_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_display_root_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    ctx.entry(args[0])
    raise NotAvailable("path editing")


@command("path_control_points", "path_control_points MOTION", "Print the path's control points [x, z].",
         "path_control_points 07_01.amc", complete=("motion",))
def cmd_pcp(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    ctx.entry(args[0])
    raise NotAvailable("path editing")


@command("move_control_point", "move_control_point MOTION INDEX X Z", "Move one path control point.",
         "move_control_point 07_01.amc 2 0.5 1.0", mutates=True, complete=("motion",))
def cmd_move_cp(ctx, args):
    if len(args) != 4:
        raise CommandError("expected MOTION INDEX X Z")
    ctx.entry(args[0]); to_int(args[1], "the index"); to_float(args[2], "X"); to_float(args[3], "Z")
    raise NotAvailable("path editing")


@command("reset_path", "reset_path MOTION", "Return the path to the original.", "reset_path 07_01.amc",
         mutates=True, complete=("motion",))
def cmd_reset_path(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    ctx.entry(args[0])
    raise NotAvailable("path editing")


@command("footskate_cleanup", "footskate_cleanup MOTION [STRETCH]", "Remove foot sliding (Kovar et al. 2002).",
         "footskate_cleanup 07_01.amc 0.03", mutates=True, complete=("motion",))
def cmd_footskate(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [STRETCH]")
    ctx.entry(args[0])
    if len(args) == 2:
        to_float(args[1], "the stretch")
    raise NotAvailable("footskate clean-up")
