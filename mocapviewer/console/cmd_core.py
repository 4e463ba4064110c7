"""Core console commands: files, selection, time, display, undo, help, the frame rate."""
from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from ..io.atomic import OverwriteError
from ..io.errors import ParseError, display, quote
from ..io.limits import MAX_METRES
from ..io.loader import load as load_motion
from ..io.loader import asf_beside, describe, hint_of
from ..store import FpsParams, SourceFiles
from .registry import (ALIASES, COMMANDS, CommandError, Context, Reply, command, failed, lookup, to_float, to_fps,
                       to_frame)


def path_arg(ctx: Context, p: str) -> str:
    """A path as the user typed it, relative to the context's folder."""
    p = os.path.expanduser(p)
    if ctx.cwd and not os.path.isabs(p):
        p = os.path.join(ctx.cwd, p)
    return p


def store_sources(ctx: Context) -> tuple:
    """Every file a motion in the store was loaded from: none of them is ever replaced unless
    the user asks."""
    out = []
    for e in ctx.store.motions.values():
        out += [p for p in (e.amc_path, e.asf_path, e.bvh_path) if p]
    return tuple(out)


def split_as(args, ctx: Context | None = None, kept_ok: bool = False) -> tuple[list, str | None]:
    """Split a trailing ``as NAME`` off the arguments; with ``ctx``, NAME names a new motion:
    one a motion has already is refused (a name given is kept as given, or the commands after
    it would work on the other motion), as is a project's motion that could not open unless
    ``kept_ok`` (``load`` under its name opens it again)."""
    if len(args) >= 2 and args[-2] == "as":
        name = args[-1]
        if not name.strip():
            raise CommandError("the name after 'as' is empty")
        if ctx is not None and name in ctx.store.motions:
            raise failed(f"{quote(name)} is the name of a motion already: close it first, or give another name")
        if ctx is not None and not kept_ok and ctx.store.unopened_named(name) is not None:
            raise failed(f"{quote(name)} is the name of a project's motion that could not open: "
                               f"reopen {name} FILES, close it, or give another name")
        return list(args[:-2]), name
    return list(args), None


@command("load", "load ASF AMC [as NAME]   (or: load AMC, when SUBJECT.asf lies beside it; or: load FILE.bvh)",
         "Load a motion; it is named after its AMC or BVH file unless 'as NAME' is given.",
         "load 07.asf 07_01.amc", mutates=True, complete=("file", "file"))
def cmd_load(ctx: Context, args):
    args, name = split_as(args, ctx, kept_ok=True)
    files = source_args(ctx, args)
    path = files.get("bvh") or files["amc"]
    from ..store.project import NotTheSavedFile
    kept = ctx.store.unopened_named(name or display(Path(path).name))
    note = None
    if kept is not None:  # the project's motion of that name, found: it opens with its edits
        try:
            return reopen_kept(ctx, kept, files)
        except NotTheSavedFile as exc:  # another take of that name: loaded beside it
            if name is not None:  # (a name given is kept as given, or refused)
                raise failed(f"{quote(name)} is the name of a project's motion that could not open, and these "
                             f"files are not its own ({exc}): reopen {name} FILES anyway, or give another name") from None
            note = f"not the project's {kept.name}: {exc}"
    try:
        if "bvh" in files:
            from ..io.bvh import load_bvh
            motion = load_bvh(path)
        else:
            motion = load_motion(files["asf"], files["amc"])
    except ParseError as exc:
        raise failed(str(exc)) from None
    entry = ctx.store.add_motion(motion, name or display(Path(path).name), files=SourceFiles.read(**files))
    ctx.store.selected = entry.name
    return _loaded(entry, motion, note)


def source_args(ctx: Context, args) -> dict:
    """The files a command names for a motion, absolute: {"asf", "amc"} from ``ASF AMC`` or an
    AMC with its ASF beside it, or {"bvh"}; CommandError for anything else."""
    if len(args) == 1 and args[0].lower().endswith(".bvh"):
        return {"bvh": os.path.abspath(path_arg(ctx, args[0]))}
    if len(args) == 1:
        if args[0].lower().endswith((".asf", ".mvproj")):
            what = "a skeleton (ASF)" if args[0].lower().endswith(".asf") else "a project (open it with open_project)"
            raise CommandError(f"{quote(args[0])} is {what}: expected ASF AMC, an AMC with its subject's ASF "
                               f"beside it, or a BVH file")
        amc = path_arg(ctx, args[0])
        asf, why = asf_beside(amc)
        if asf is None:
            raise CommandError(f"{quote(args[0])}: {why}{hint_of(why)}")
    elif len(args) == 2:
        kinds = [os.path.splitext(a)[1].lower() for a in args]
        if kinds == [".amc", ".asf"]:
            raise CommandError(f"{quote(args[0])} {quote(args[1])}: expected ASF AMC, the skeleton first")
        if ".bvh" in kinds:
            raise CommandError(f"{quote(args[kinds.index('.bvh')])} is a BVH file: load it alone (it holds its skeleton)")
        asf, amc = path_arg(ctx, args[0]), path_arg(ctx, args[1])
    else:
        raise CommandError("expected ASF AMC [as NAME]")
    return {"asf": os.path.abspath(asf), "amc": os.path.abspath(amc)}


def reopen_kept(ctx: Context, u, files: dict | None = None, anyway: bool = False) -> Reply:
    """Open again a project's motion that could not open (``store.project.reopen``): from its
    own files, or from ``files``; in its place, with its edits, plants and display.
    ``store.project.NotTheSavedFile`` when the files are not the ones saved with it."""
    from ..store import project as pj
    try:
        entry, warns = pj.reopen(ctx.store, u, files, anyway)
    except pj.NotTheSavedFile:
        raise
    except pj.ProjectError as exc:
        raise failed(f"{exc} (it stays kept: open its file from where it is now, or reopen {u.name} FILES)") from None
    ctx.store.reopen_unopened(u, entry)
    ctx.store.selected = entry.name
    n = len(entry.edits)
    text = (f"reopened {entry.name}, the project's motion that could not open, from "
            f"{entry.files.bvh or entry.files.amc}: {n} edit layer{'s' if n != 1 else ''}, its plants and display as saved")
    return Reply({"name": entry.name, "frames": entry.motion.n_frames, "fps": entry.motion.fps, "reopened": True,
                  "warnings": warns}, "\n".join([text] + [f"warning: {w}" for w in warns]))


def _loaded(entry, motion, note: str | None = None) -> Reply:
    w = [str(x) for x in motion.warnings]
    text = f"loaded {entry.name}: {motion.n_frames} frames, {motion.duration:.2f} s"
    if note:
        w.append(note)
    if w:
        text += "\n" + "\n".join("warning: " + x for x in w)
    return Reply({"name": entry.name, "frames": motion.n_frames, "fps": motion.fps, "warnings": w}, text)


@command("close", "close MOTION", "Remove a motion from the scene (undoable).", "close 07_01.amc",
         mutates=True, complete=("motion",))
def cmd_close(ctx, args):
    if len(args) != 1:
        raise CommandError("expected one motion name")
    if args[0] not in ctx.store.motions and ctx.store.forget_unopened(args[0]):
        return f"closed {args[0]} (it could not open: the project no longer keeps it)"
    ctx.entry(args[0])
    ctx.store.remove_motion(args[0])
    return f"closed {args[0]}"


@command("info", "info MOTION", "A motion's frames, rate, duration, bones, channels and units (the current "
         "motion, its edit layers applied), and what the reader repaired in its file.", "info 07_01.amc",
         complete=("motion",))
def cmd_info(ctx, args):
    if len(args) != 1:
        raise CommandError("expected MOTION")
    e = ctx.entry(args[0])
    data, text = describe(e.motion)
    return Reply({**data, "name": e.name, "edit_layers": len(e.edits)}, text)


@command("list", "list", "List the loaded motions.", "list")
def cmd_list(ctx, args):
    if args:
        raise CommandError("list takes no arguments")
    rows, lines = [], []
    for x in ctx.store.listing():  # in the project's order, a record that could not open in its place
        row, line = _list_row(ctx, x)
        rows.append(row)
        lines.append(line)
    return Reply(rows, "\n".join(lines) or "no motion is loaded")


def _list_row(ctx, x) -> tuple[dict, str]:
    """(``list``'s row, its line) of a motion, or of a project's record that could not open."""
    from ..store.recipes import stale_reasons
    if not hasattr(x, "motion"):  # kept, not loaded: the same keys, empty
        return ({"name": x.name, "frames": None, "fps": None, "duration": None, "edited": None, "layers": None,
                 "derived": None, "stale": [], "visible": False, "selected": False, "open": False, "reason": x.reason},
                f"  {x.name or '(unnamed)'}  not open, kept in the project ({x.reason}; reopen it when found)")
    m, stale = x.motion, stale_reasons(ctx.store, x.recipe)
    row = {"name": x.name, "frames": m.n_frames, "fps": m.fps, "duration": round(m.duration, 4), "edited": x.edited,
           "layers": len(x.edits), "derived": x.recipe is not None, "stale": stale, "visible": x.display.visible,
           "selected": x.name == ctx.store.selected, "open": True, "reason": None}
    # ">" the selected one (the Motions panel's "*" marks an edited one; here "(edited)" does)
    line = (f"{'>' if row['selected'] else ' '} {x.name}  {m.n_frames} frames  {m.duration:.2f} s"
            f"{'  (edited)' if x.edited else ''}{'  (stale: ' + '; '.join(stale) + ')' if stale else ''}")
    return row, line


@command("select", "select MOTION", "Select a motion (the one panels and edits act on).", "select 07_01.amc",
         complete=("motion",))
def cmd_select(ctx, args):
    if len(args) != 1:
        raise CommandError("expected one motion name")
    ctx.entry(args[0])
    ctx.store.selected = args[0]
    ctx.store.notify("selected", args[0])
    return f"selected {args[0]}"


@command("save", "save MOTION PATH.amc|PATH.bvh [overwrite]",
         "Write the current (edited) motion as AMC, with its skeleton as PATH.asf beside it unless the ASF "
         "there is the same (or BVH: a motion read from a BVH keeps its own hierarchy), atomically; never over "
         "its source or a read-only file unless 'overwrite'.  Over its own source, the motion then starts from "
         "the file written, its edit layers folded in (undoable).",
         "save 07_01.amc /tmp/07_01_edited.amc", complete=("motion", "file"),
         mutates=lambda args: len(args) == 3 and args[2] == "overwrite")
def cmd_save(ctx, args):
    from ..io.amc import rate_note
    from ..io.bvh import unit_note, write_bvh
    from ..io.loader import write_motion_amc
    if len(args) not in (2, 3) or (len(args) == 3 and args[2] != "overwrite"):
        raise CommandError("expected MOTION PATH.amc|PATH.bvh [overwrite]")
    e = ctx.entry(args[0])
    path = path_arg(ctx, args[1])
    kind = Path(path).suffix.lower()
    if kind not in (".amc", ".bvh"):
        raise CommandError(f"expected a path ending in .amc or .bvh, found {quote(args[1])}")
    m = e.motion
    asked, wrote = len(args) == 3, False
    try:
        if kind == ".bvh":
            write_bvh(m, path, protect=store_sources(ctx), overwrite_source=asked)
        else:  # with its skeleton beside it where the ASF it would load with is another (a BVH-born one's too)
            asf, wrote = write_motion_amc(m, path, protect=store_sources(ctx), overwrite=asked)
    except (OverwriteError, OSError) as exc:
        raise failed(str(exc)) from None
    except ValueError as exc:  # a BVH skeleton an ASF cannot state (a blank in a joint name)
        raise failed(f"{e.name} cannot be written as ASF/AMC: {exc}") from None
    note = rate_note(m.fps) if kind == ".amc" else unit_note(m)
    own = e.bvh_path if kind == ".bvh" else e.amc_path
    rebased = asked and own is not None and os.path.realpath(own) == os.path.realpath(path)
    off = _rebase_on(ctx, e, {"bvh": path} if kind == ".bvh" else {"asf": asf, "amc": path}) if rebased else 0
    return f"saved {e.name} to {path}" + (f" and its skeleton to {asf}" if wrote else "") + \
        (f"; {e.name} now starts from it, its edit layers folded in" if rebased and e.edits else "") + \
        (f" ({off} layer(s) switched off left out: undo brings them back)" if off else "") + \
        (f"\nwarning: {note}" if note else "")


def _rebase_on(ctx: Context, e, files: dict) -> int:
    """A motion saved over its own source starts from the file as written (kept on the old
    source, a project saved next would apply the layers again to the file that holds them):
    in the unit it was shown in, its stack only a frame-rate layer where its rate is not the
    file's (an AMC states none).  The user's or inherited plants go with it, as the edited
    motion has them.  Returns how many layers switched off were left out."""
    from ..core.units import set_units
    from ..io.loader import load_file
    from ..store.edits import Edit
    from ..store.entry import FootplantNotes
    from ..store.evaluate import final_plants
    try:
        src = load_file(files.get("asf"), files.get("bvh") or files["amc"])
    except ParseError as exc:
        raise failed(f"saved, but not read back: {exc}") from None
    mpu = e.source.skeleton.metres_per_unit
    if src.skeleton.metres_per_unit != mpu:
        src = set_units(src, mpu)
    fps = e.motion.fps
    edits = (Edit("fps", FpsParams(fps)),) if abs(fps - src.fps) > 1e-9 else ()
    plants = e.plants
    if plants.overrides or plants.inherited is not None:
        plants = FootplantNotes(method="inherited", inherited=final_plants(e), inherited_from=e.name)
    ctx.store.replace(e.name, source=src, edits=edits, files=SourceFiles.read(**files), plants=plants)
    return sum(1 for x in e.edits if not x.enabled)


@command("export_bvh", "export_bvh MOTION PATH.bvh", "Export the current motion as BVH (Blender, MotionBuilder).",
         "export_bvh 07_01.amc /tmp/07_01.bvh", complete=("motion", "file"))
def cmd_export_bvh(ctx, args):
    from ..io.bvh import unit_note, write_bvh
    if len(args) != 2:
        raise CommandError("expected MOTION PATH.bvh")
    e = ctx.entry(args[0])
    path = path_arg(ctx, args[1])
    if not path.lower().endswith(".bvh"):
        raise CommandError(f"expected a path ending in .bvh, found {quote(args[1])}")
    try:
        write_bvh(e.motion, path, protect=store_sources(ctx))
    except (OverwriteError, OSError) as exc:
        raise failed(str(exc)) from None
    note = unit_note(e.motion)
    return f"exported {e.name} to {path}" + (f"\nwarning: {note}" if note else "")


@command("undo", "undo", "Undo the last change.", "undo")
def cmd_undo(ctx, args):
    if args:
        raise CommandError("undo takes no arguments")
    if not ctx.store.can_undo():
        raise failed("nothing to undo")
    return f"undid: {ctx.store.undo()}"


@command("redo", "redo", "Redo the last undone change.", "redo")
def cmd_redo(ctx, args):
    if args:
        raise CommandError("redo takes no arguments")
    if not ctx.store.can_redo():
        raise failed("nothing to redo")
    return f"redid: {ctx.store.redo()}"


@command("help", "help [COMMAND]", "List the commands, or show one command's usage and an example.", "help blend_motion")
def cmd_help(ctx, args):
    if not args:
        lines = [f"{c.name:24s} {c.help}" for c in sorted(COMMANDS.values(), key=lambda c: c.name)]
        return Reply(sorted(COMMANDS), "\n".join(lines))
    if len(args) != 1:
        raise CommandError("expected at most one command name")
    c = lookup(args[0])
    text = f"{c.name}: {c.help}\nusage: {c.usage}"
    if c.example:
        text += f"\nexample: {c.example}"
    al = [a for a, n in ALIASES.items() if n == c.name]
    if al:
        text += f"\naliases: {', '.join(al)}"
    return Reply({"name": c.name, "usage": c.usage, "help": c.help, "example": c.example}, text)


@command("frame", "frame [N [MOTION]]", "Go to frame N (0-based) of the selected motion (or of MOTION); "
         "without N, say the selected motion's frame.", "frame 120", complete=("", "motion"))
def cmd_frame(ctx, args):
    if len(args) > 2:
        raise CommandError("expected [N [MOTION]]")
    name = args[1] if len(args) == 2 else ctx.store.selected
    if name is None:
        raise CommandError("no motion is loaded")
    e = ctx.entry(name)
    if not args:
        f, t = ctx.store.frame_of(name), ctx.store.transport["time"]
        return Reply({"frame": f, "time": t, "motion": name},
                     f"{name}: frame {f} of 0..{e.motion.n_frames - 1} ({t:.3f} s)")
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


@command("loop", "loop [on|off]", "Loop the timeline (on: each motion repeats at its own end; off: it holds its last "
         "frame and playback stops at the end); without an argument, say which.", "loop off")
def cmd_loop(ctx, args):
    if not args:
        return Reply({"loop": bool(ctx.store.transport["loop"])}, f"loop {'on' if ctx.store.transport['loop'] else 'off'}")
    if len(args) != 1 or args[0] not in ("on", "off"):
        raise CommandError("expected on or off")
    ctx.store.transport["loop"] = args[0] == "on"
    ctx.store.notify("transport", None)
    return f"loop {args[0]}"


@command("set_fps", "set_fps MOTION FPS",
         "Set a motion's frame rate (a layer of its edit stack; CMU and HDM05 files store none: 120).",
         "set_fps 07_01.amc 60", mutates=True, complete=("motion",))
def cmd_set_fps(ctx, args):
    if len(args) != 2:
        raise CommandError("expected MOTION FPS")
    e = ctx.entry(args[0])
    fps = to_fps(args[1])
    i, old = ctx.store.layer(e.name, "fps")
    if fps == e.source.fps and old is not None:
        ctx.store.remove_layer(e.name, i)
    elif fps != e.source.fps or old is not None:
        ctx.store.set_layer(e.name, "fps", FpsParams(fps), index=0)
    return f"{e.name}: {fps:g} fps"


@command("set_units", "set_units MOTION m|cm|mm|inch|cmu|METRES_PER_UNIT",
         "Say what unit a motion's file values are in (BVH files state none: it is guessed from the "
         "skeleton's size); the numbers stay, their meaning changes (metres, thresholds, the viewer's scale).",
         "set_units walk.bvh cm", mutates=True, complete=("motion",))
def cmd_set_units(ctx, args):
    from ..core.units import set_units, unit_name
    if len(args) != 2:
        raise CommandError("expected MOTION UNIT")
    e = ctx.entry(args[0])
    try:
        src = set_units(e.source, args[1])
    except ValueError as exc:
        raise CommandError(str(exc)) from None
    ctx.store.replace(e.name, source=src)
    return Reply({"motion": e.name, "unit": unit_name(src.skeleton), "metres_per_unit": src.skeleton.metres_per_unit},
                 f"{e.name}: values in {unit_name(src.skeleton)} ({src.skeleton.metres_per_unit:g} m per unit)")


def _display(ctx, e, **changes):
    ctx.store.replace(e.name, display=replace(e.display, **changes))


@command("show", "show MOTION on|off", "Show or hide a motion in the 3D view.", "show 07_01.amc off",
         mutates=True, complete=("motion",))
def cmd_show(ctx, args):
    if len(args) != 2 or args[1] not in ("on", "off"):
        raise CommandError("expected MOTION on|off")
    e = ctx.entry(args[0])
    _display(ctx, e, visible=args[1] == "on")
    return f"{e.name} {'shown' if args[1] == 'on' else 'hidden'}"


@command("color", "color MOTION R G B", "Set a character's colour (0..1 each).", "color 07_01.amc 1 0.5 0.2",
         mutates=True, complete=("motion",))
def cmd_color(ctx, args):
    if len(args) != 4:
        raise CommandError("expected MOTION R G B")
    e = ctx.entry(args[0])
    rgb = tuple(to_float(a, "a colour component") for a in args[1:])
    if not all(0.0 <= c <= 1.0 for c in rgb):
        raise CommandError("colour components must be in 0..1")
    _display(ctx, e, color=rgb)
    return f"{e.name} colour {rgb[0]:.3g} {rgb[1]:.3g} {rgb[2]:.3g}"


MAX_OFFSET_M = MAX_METRES  # (io/limits.py) further from the origin is a typing mistake


@command("offset", "offset MOTION X Z", "Place a motion's character at an offset on the ground (metres for CMU).",
         "offset 07_02.amc 0 1.5", mutates=True, complete=("motion",))
def cmd_offset(ctx, args):
    if len(args) != 3:
        raise CommandError("expected MOTION X Z")
    e = ctx.entry(args[0])
    x, z = to_float(args[1], "X"), to_float(args[2], "Z")
    if max(abs(x), abs(z)) > MAX_OFFSET_M:
        raise CommandError(f"({x:g}, {z:g}) is more than {MAX_OFFSET_M:g} m from the origin")
    _display(ctx, e, offset=(x, 0.0, z))
    return f"{e.name} offset ({x:g}, {z:g})"
