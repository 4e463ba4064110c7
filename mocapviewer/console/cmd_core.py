"""Core console commands: files, selection, time, undo, help, foot-plant overrides."""
from __future__ import annotations

import os
from pathlib import Path

from ..io.atomic import OverwriteError
from ..io.errors import ParseError
from ..io.loader import load as load_motion, subject_asf  # noqa: F401 (subject_asf: also used by callers)
from ..store import FOOT_PARTS
from .registry import ALIASES, COMMANDS, CommandError, Context, Reply, command, to_float, to_frame


def _path(ctx: Context, p: str) -> str:
    p = os.path.expanduser(p)
    if ctx.cwd and not os.path.isabs(p):
        p = os.path.join(ctx.cwd, p)
    return p


def store_sources(ctx: Context) -> tuple:
    """Every file a motion in the store was loaded from: none of them is ever replaced unless
    the user asks (a blend's own motion has none, but its sources are in the store too)."""
    out = []
    for e in ctx.store.motions.values():
        out += [p for p in (e.amc_path, e.asf_path) if p]
    return tuple(out)


@command("load", "load ASF AMC [as NAME]   (or: load AMC, when SUBJECT.asf lies beside it)",
         "Load a motion; it is named after its AMC file unless 'as NAME' is given.",
         "load 07.asf 07_01.amc", mutates=True, complete=("file", "file"))
def cmd_load(ctx: Context, args):
    name = None
    if len(args) >= 2 and args[-2] == "as":
        name, args = args[-1], args[:-2]
        if not name.strip():
            raise CommandError("the name after 'as' is empty")
    if len(args) == 1:
        amc = _path(ctx, args[0])
        asf = subject_asf(amc)
        if asf is None:
            raise CommandError(f"no ASF found beside {args[0]} (give ASF and AMC)")
    elif len(args) == 2:
        asf, amc = _path(ctx, args[0]), _path(ctx, args[1])
    else:
        raise CommandError("expected ASF AMC [as NAME]")
    try:
        motion = load_motion(asf, amc)
    except ParseError as exc:
        raise CommandError(str(exc)) from None
    entry = ctx.store.add_motion(motion, name or Path(amc).name, asf_path=asf, amc_path=amc)
    ctx.store.selected = entry.name
    from . import cmd_footplants
    cmd_footplants.on_load(ctx, entry)  # automatic foot-plant detection
    if ctx.extra.get("after_load"):
        ctx.extra["after_load"](ctx, entry)
    w = [str(x) for x in motion.warnings]
    text = f"loaded {entry.name}: {motion.n_frames} frames, {motion.duration:.2f} s"
    if w:
        text += "\n" + "\n".join("warning: " + x for x in w)
    return Reply({"name": entry.name, "frames": motion.n_frames, "fps": motion.fps, "warnings": w}, text)


@command("close", "close MOTION", "Remove a motion from the scene (undoable).", "close 07_01.amc",
         mutates=True, complete=("motion",))
def cmd_close(ctx, args):
    if len(args) != 1:
        raise CommandError("expected one motion name")
    ctx.entry(args[0])
    ctx.store.remove_motion(args[0])
    return f"closed {args[0]}"


@command("list", "list", "List the loaded motions.", "list")
def cmd_list(ctx, args):
    if args:
        raise CommandError("list takes no arguments")
    rows = []
    for e in ctx.store.motions.values():
        m = e.motion
        rows.append({"name": e.name, "frames": m.n_frames, "fps": m.fps, "duration": round(m.duration, 4),
                     "edited": e.edited, "visible": e.display.get("visible", True),
                     "selected": e.name == ctx.store.selected})
    text = "\n".join(f"{'*' if r['selected'] else ' '} {r['name']}  {r['frames']} frames  {r['duration']:.2f} s"
                     f"{'  (edited)' if r['edited'] else ''}" for r in rows) or "no motion is loaded"
    return Reply(rows, text)


@command("select", "select MOTION", "Select a motion (the one panels and edits act on).", "select 07_01.amc",
         complete=("motion",))
def cmd_select(ctx, args):
    if len(args) != 1:
        raise CommandError("expected one motion name")
    ctx.entry(args[0])
    ctx.store.selected = args[0]
    ctx.store.notify("selected", args[0])
    return f"selected {args[0]}"


@command("save", "save MOTION PATH.amc [overwrite]",
         "Write the current (edited) motion as AMC, atomically; never over its source unless 'overwrite'.",
         "save 07_01.amc /tmp/07_01_edited.amc", complete=("motion", "file"))
def cmd_save(ctx, args):
    from ..io.amc import write_amc
    if len(args) not in (2, 3) or (len(args) == 3 and args[2] != "overwrite"):
        raise CommandError("expected MOTION PATH.amc [overwrite]")
    e = ctx.entry(args[0])
    path = _path(ctx, args[1])
    if not path.lower().endswith(".amc"):
        raise CommandError(f"expected a path ending in .amc, found {args[1]!r}")
    try:
        write_amc(e.motion.skeleton, e.motion.channels, path, protect=store_sources(ctx),
                  overwrite_source=len(args) == 3)
    except (OverwriteError, OSError) as exc:
        raise CommandError(str(exc)) from None
    return f"saved {e.name} to {path}"


@command("export_bvh", "export_bvh MOTION PATH.bvh", "Export the current motion as BVH (Blender, MotionBuilder).",
         "export_bvh 07_01.amc /tmp/07_01.bvh", complete=("motion", "file"))
def cmd_export_bvh(ctx, args):
    from ..io.bvh import write_bvh
    if len(args) != 2:
        raise CommandError("expected MOTION PATH.bvh")
    e = ctx.entry(args[0])
    path = _path(ctx, args[1])
    if not path.lower().endswith(".bvh"):
        raise CommandError(f"expected a path ending in .bvh, found {args[1]!r}")
    try:
        write_bvh(e.motion, path, protect=store_sources(ctx))
    except (OverwriteError, OSError) as exc:
        raise CommandError(str(exc)) from None
    return f"exported {e.name} to {path}"


@command("undo", "undo", "Undo the last change.", "undo")
def cmd_undo(ctx, args):
    if args:
        raise CommandError("undo takes no arguments")
    if not ctx.store.can_undo():
        raise CommandError("nothing to undo")
    return f"undid: {ctx.store.undo()}"


@command("redo", "redo", "Redo the last undone change.", "redo")
def cmd_redo(ctx, args):
    if args:
        raise CommandError("redo takes no arguments")
    if not ctx.store.can_redo():
        raise CommandError("nothing to redo")
    return f"redid: {ctx.store.redo()}"


@command("help", "help [COMMAND]", "List the commands, or show one command's usage and an example.", "help blend_motion")
def cmd_help(ctx, args):
    if not args:
        lines = [f"{c.name:24s} {c.help}" for c in sorted(COMMANDS.values(), key=lambda c: c.name)]
        return Reply(sorted(COMMANDS), "\n".join(lines))
    if len(args) != 1:
        raise CommandError("expected at most one command name")
    from .registry import lookup
    c = lookup(args[0])
    text = f"{c.name}: {c.help}\nusage: {c.usage}"
    if c.example:
        text += f"\nexample: {c.example}"
    al = [a for a, n in ALIASES.items() if n == c.name]
    if al:
        text += f"\naliases: {', '.join(al)}"
    return Reply({"name": c.name, "usage": c.usage, "help": c.help, "example": c.example}, text)


@command("frame", "frame N [MOTION]", "Go to frame N (0-based) of the selected motion (or of MOTION).", "frame 120",
         complete=("", "motion"))
def cmd_frame(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected N [MOTION]")
    name = args[1] if len(args) == 2 else ctx.store.selected
    if name is None:
        raise CommandError("no motion is loaded")
    e = ctx.entry(name)
    f = to_frame(e, args[0])
    ctx.store.transport["time"] = f / e.motion.fps
    ctx.store.notify("time", name)
    return Reply({"frame": f, "time": ctx.store.transport["time"]}, f"frame {f} ({ctx.store.transport['time']:.3f} s)")


@command("play", "play", "Start playback.", "play")
def cmd_play(ctx, args):
    if args:
        raise CommandError("play takes no arguments")
    ctx.store.transport["playing"] = True
    ctx.store.notify("transport", None)
    return "playing"


@command("pause", "pause", "Pause playback.", "pause")
def cmd_pause(ctx, args):
    if args:
        raise CommandError("pause takes no arguments")
    ctx.store.transport["playing"] = False
    ctx.store.notify("transport", None)
    return "paused"


@command("speed", "speed FACTOR", "Playback speed, 0.1 to 4.", "speed 0.5")
def cmd_speed(ctx, args):
    if len(args) != 1:
        raise CommandError("expected one number")
    s = to_float(args[0], "the speed")
    if not 0.1 <= s <= 4.0:
        raise CommandError(f"speed {args[0]} is outside 0.1..4")
    ctx.store.transport["speed"] = s
    ctx.store.notify("transport", None)
    return f"speed {s:g}x"


@command("set_fps", "set_fps MOTION FPS", "Set a motion's frame rate (CMU and HDM05 files store none: 120).",
         "set_fps 07_01.amc 60", mutates=True, complete=("motion",))
def cmd_set_fps(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION FPS")
    e = ctx.entry(args[0])
    fps = to_float(args[1], "fps")
    if fps <= 0:
        raise CommandError("fps must be positive")
    was_edited = e.edited
    e.original = e.original.with_fps(fps)
    e.motion = e.motion.with_fps(fps) if was_edited else e.original
    ctx.store.notify("edited", e.name)
    return f"{e.name}: {fps:g} fps"


@command("show", "show MOTION on|off", "Show or hide a motion in the 3D view.", "show 07_01.amc off",
         mutates=True, complete=("motion",))
def cmd_show(ctx, args):
    if len(args) != 2 or args[1] not in ("on", "off"):
        raise CommandError("expected MOTION on|off")
    e = ctx.entry(args[0])
    e.display["visible"] = args[1] == "on"
    ctx.store.notify("display", e.name)
    return f"{e.name} {'shown' if e.display['visible'] else 'hidden'}"


@command("color", "color MOTION R G B", "Set a character's colour (0..1 each).", "color 07_01.amc 1 0.5 0.2",
         mutates=True, complete=("motion",))
def cmd_color(ctx, args):
    if len(args) != 4:
        raise CommandError("expected MOTION R G B")
    e = ctx.entry(args[0])
    rgb = [to_float(a, "a colour component") for a in args[1:]]
    if not all(0.0 <= c <= 1.0 for c in rgb):
        raise CommandError("colour components must be in 0..1")
    e.display["color"] = rgb
    ctx.store.notify("display", e.name)
    return f"{e.name} colour {rgb[0]:.3g} {rgb[1]:.3g} {rgb[2]:.3g}"


@command("offset", "offset MOTION X Z", "Place a motion's character at an offset on the ground (metres for CMU).",
         "offset 07_02.amc 0 1.5", mutates=True, complete=("motion",))
def cmd_offset(ctx, args):
    if len(args) != 3:
        raise CommandError("expected MOTION X Z")
    e = ctx.entry(args[0])
    x, z = to_float(args[1], "X"), to_float(args[2], "Z")
    e.display["offset"] = [x, 0.0, z]
    ctx.store.notify("display", e.name)
    return f"{e.name} offset ({x:g}, {z:g})"


# ------------------------------------------------------------------ foot-plant overrides
def parse_intervals(entry, toks) -> list[list[int]]:
    if len(toks) % 2:
        raise CommandError(f"expected pairs of frames (start end), found an odd number ({len(toks)}) of bounds")
    ivs = []
    for i in range(0, len(toks), 2):
        s, e = to_frame(entry, toks[i]), to_frame(entry, toks[i + 1])
        if e < s:
            raise CommandError(f"interval {s} {e} is reversed (start after end)")
        ivs.append([s, e])
    ivs.sort()
    for a, b in zip(ivs, ivs[1:]):
        if b[0] <= a[1]:
            raise CommandError(f"intervals {a[0]} {a[1]} and {b[0]} {b[1]} overlap")
    return ivs


def _strikes(part):
    def fn(ctx, args):
        if not args:
            raise CommandError("expected MOTION [s1 e1 s2 e2 ...]")
        e = ctx.entry(args[0])
        if len(args) == 1:
            ivs = e.effective_footplants()[part]
            src = "user" if part in e.footplant_overrides else ("detected" if e.footplants else "none")
            return Reply({"motion": e.name, "part": part, "intervals": ivs, "source": src},
                         f"{e.name} {part}: " + (" ".join(f"{s}-{t}" for s, t in ivs) or "no intervals") + f" ({src})")
        ivs = parse_intervals(e, args[1:])
        e.footplant_overrides[part] = ivs
        ctx.store.notify("footplants", e.name)
        return Reply({"motion": e.name, "part": part, "intervals": ivs},
                     f"{e.name} {part}: " + " ".join(f"{s}-{t}" for s, t in ivs))
    return fn


for _part in FOOT_PARTS:
    _side, _what = _part.split("_")
    _name = f"{_side}_{_what}_strikes"
    command(_name, f"{_name} MOTION [s1 e1 s2 e2 ...]",
            f"Set the {_side} {_what} plant intervals (0-based, inclusive), overriding detection; "
            "with only MOTION, print them.",
            f"{_name} 07_01.amc 0 30 105 135", mutates=lambda args: len(args) > 1, aliases=(f"{_side}_{_what}_strike",),
            complete=("motion",))(_strikes(_part))


@command("clear_strikes", "clear_strikes MOTION [PART]",
         "Drop the user's foot-plant overrides (all, or one of left_heel left_toe right_heel right_toe).",
         "clear_strikes 07_01.amc left_heel", mutates=True, complete=("motion",))
def cmd_clear_strikes(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [PART]")
    e = ctx.entry(args[0])
    if len(args) == 2:
        if args[1] not in FOOT_PARTS:
            raise CommandError(f"expected one of {', '.join(FOOT_PARTS)}, found {args[1]!r}")
        e.footplant_overrides.pop(args[1], None)
    else:
        e.footplant_overrides.clear()
    ctx.store.notify("footplants", e.name)
    return f"{e.name}: overrides cleared"

