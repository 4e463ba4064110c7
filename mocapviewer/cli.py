"""The ``mocapviewer`` command line.

    mocapviewer [FILES...]                     open the viewer (bundled samples without arguments); FILES:
                                                ASF AMC pairs, an AMC beside its ASF, BVH files, a .mvproj
    mocapviewer info MOTION [--json]             MOTION: ASF AMC, an AMC beside its ASF (NAME.asf, SUBJECT.asf), or FILE.bvh
    mocapviewer positions MOTION --frame N [--metres] --json
    mocapviewer convert MOTION OUT.(amc|bvh) [--overwrite]  (OUT.amc: OUT.asf beside it where needed)
    mocapviewer footplants MOTION [--method threshold|knee|auto] [--json] [--height M ...]
    mocapviewer period MOTION [--joint J --dof D] [--method fft|autocorr] [--json]
    mocapviewer run SCRIPT|- [--json] [--keep-going]
    mocapviewer send "COMMAND ..."
    mocapviewer render ASF AMC [ASF AMC ...] --frame N --out shot.png [--size WxH] [--camera C]
    mocapviewer batch DIR --task footplants|period|info|graph-distances --out RESULTS.csv [--scheduler ADDR|sync]

info, positions, convert, footplants and period take ``--fps F``, the motion's frame rate (an AMC
states none: readers take 120).  Errors print one line ``error: FILE:LINE: message`` on stderr and
exit with status 2.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .io.atomic import OverwriteError
from .io.errors import ParseError

ASSETS = Path(__file__).resolve().parent.parent / "assets"
SUBCOMMANDS = ("info", "positions", "convert", "footplants", "period", "run", "send", "render", "batch")


class CliError(Exception):
    pass


def _fail(msg: str) -> int:
    from .io.errors import one_line
    sys.stderr.write(f"error: {one_line(msg)}\n")
    return 2


def default_pairs() -> list[tuple[str, str]]:
    """The bundled sample motions: every AMC in assets/ with its subject's ASF."""
    from .io.loader import subject_asf
    pairs = []
    for amc in sorted(ASSETS.glob("*.amc")):
        asf = subject_asf(str(amc))
        if asf:
            pairs.append((asf, str(amc)))
    return pairs


def _json(obj) -> str:
    from .io.limits import finite_json
    try:
        return finite_json(obj)
    except ValueError as exc:
        raise CliError(str(exc)) from None


def _sources(files: list[str]) -> dict:
    """The files of a subcommand's MOTION (``asf``, ``amc``, ``bvh``): ``ASF AMC``, an AMC
    beside its subject's ASF, or ``FILE.bvh``."""
    from .io.loader import asf_beside, hint_of
    if len(files) == 1 and files[0].lower().endswith(".bvh"):
        return {"bvh": files[0]}
    if len(files) == 1 and files[0].lower().endswith(".amc"):
        asf, why = asf_beside(files[0])
        if asf is None:
            raise CliError(f"{files[0]}: {why}{hint_of(why)}")
        return {"asf": asf, "amc": files[0]}
    if len(files) == 2 and files[0].lower().endswith(".asf") and files[1].lower().endswith(".amc"):
        return {"asf": files[0], "amc": files[1]}
    raise CliError(f"expected ASF AMC, an AMC beside SUBJECT.asf, or FILE.bvh; found {' '.join(files)[:120]!r}")


def _load(files, fps=None, say_warnings: bool = True):
    """The motion of a subcommand's files; what the reader repaired (a cut last frame, bones
    missing in a frame...) said on stderr, one line each (``info`` shows it itself)."""
    from .io.loader import load
    src = _sources(files)
    if "bvh" in src:
        from .io.bvh import load_bvh
        m = load_bvh(src["bvh"])
    else:
        m = load(src["asf"], src["amc"])
    if say_warnings:
        for w in m.warnings:
            print(f"warning: {w}", file=sys.stderr)
    if fps is None:
        return m
    _check_fps(fps)
    return m.with_fps(fps)


def _check_fps(fps: float | None) -> None:
    from .io.limits import fps_problem
    if fps is not None and fps_problem(fps):
        raise CliError(f"--fps: {fps_problem(fps)}")


def cmd_info(a) -> int:
    from .io.loader import describe
    data, text = describe(_load(a.motion, a.fps, say_warnings=False))
    print(_json(data) if a.json else text)
    return 0


def cmd_positions(a) -> int:
    m = _load(a.motion, a.fps)
    if not 0 <= a.frame < m.n_frames:
        raise CliError(f"{a.motion[-1]}: frame {a.frame} is outside the motion (0..{m.n_frames - 1})")
    from .io.bvh import bvh_layout, joint_points
    p = m.global_positions(metres=a.metres)[a.frame]
    # an ASF bone's point is its end (the CMU viewer's); a BVH joint's is its own (Blender's)
    points = joint_points(m.skeleton) if bvh_layout(m.skeleton) is not None else list(zip(m.joint_names, range(len(p))))
    out = {"frame": a.frame, "joints": {n: [float(v) for v in p[i]] for n, i in points}}
    if a.json:
        print(_json(out))
    else:
        for n, v in out["joints"].items():
            print(f"{n:12s} {v[0]: .6f} {v[1]: .6f} {v[2]: .6f}")
    return 0


def cmd_convert(a) -> int:
    from .io.amc import rate_note
    from .io.bvh import unit_note, write_bvh
    from .io.loader import write_motion_amc
    if len(a.files) < 2:
        raise CliError("convert: expected the motion's file(s) (ASF AMC, or BVH) and then OUT.amc or OUT.bvh")
    *files, out_path = a.files
    m = _load(files, a.fps)
    out = out_path.lower()
    protect, asked = tuple(files), a.overwrite
    if not asked and os.path.lexists(out_path) and out.endswith((".amc", ".bvh")):
        from .io.atomic import check_writable
        check_writable(out_path, protect=protect)  # (a source, a read-only file: said so first)
        # a file of that name is most often another take (07_01.bvh converted back to 07_01.amc)
        raise CliError(f"{out_path}: exists: not replaced (give --overwrite to replace it)")
    if out.endswith(".bvh"):
        write_bvh(m, out_path, protect=protect, overwrite_source=asked)
        print(f"wrote {out_path}")
        note = unit_note(m)
        if note:
            print(f"warning: {out_path}: {note}", file=sys.stderr)
    elif out.endswith(".amc"):
        # its skeleton beside it where the ASF it would load with is another (07_01 played on
        # 12.asf, units set by hand; a BVH-born motion's as an ASF can state it)
        try:
            asf, wrote = write_motion_amc(m, out_path, protect=protect, overwrite=asked)
        except ValueError as exc:
            raise CliError(f"{files[0]}: cannot be written as ASF/AMC: {exc}") from None
        print(f"wrote {asf} and {out_path}" if wrote else f"wrote {out_path} (its skeleton: {asf}, already there)")
        note = rate_note(m.fps)
        if note:
            print(f"warning: {out_path}: {note}", file=sys.stderr)
    else:
        raise CliError(f"{out_path}: expected an output ending in .amc or .bvh")
    return 0


def _one_command(files, commands: list[list[str]], fps=None):
    """Load a motion into a fresh store and run console commands on it (argument lists; the
    motion's name is put where ``NAME`` stands); return the last result."""
    from .console import Context, execute_argv
    from .console.registry import CommandError
    from .store import MotionStore, SourceFiles
    ctx = Context(MotionStore())
    m = _load(files, fps)
    name = ctx.store.add_motion(m, Path(files[-1]).name, files=SourceFiles(**_sources(files))).name
    result = None
    for argv in commands:
        try:
            result = execute_argv(ctx, [name if a is NAME else a for a in argv])
        except CommandError as exc:  # about this file: named (once), as the readers name theirs
            named = Path(files[-1]).name in exc.message
            raise CliError(exc.message if named else f"{files[-1]}: {exc.message}") from None
    return result


NAME = object()  # stands for the loaded motion's name in _one_command's argument lists


def cmd_footplants(a) -> int:
    from .console.registry import as_text, jsonable
    from .analysis.footplants import TUNABLE
    pairs = [w for k in TUNABLE if getattr(a, k, None) is not None for w in (k, repr(getattr(a, k)))]
    r = _one_command(a.motion, [["detect_footplants", NAME, a.method, *pairs], ["print_footplants", NAME]], a.fps)
    print(_json(jsonable(r)) if a.json else as_text(r))
    return 0


def cmd_period(a) -> int:
    from .console.registry import as_text, jsonable
    argv = ["period", NAME]
    if a.joint or a.dof:
        if not (a.joint and a.dof):
            raise CliError("--joint and --dof go together")
        argv += [a.joint, a.dof]
    if a.method:
        argv.append(a.method)
    r = _one_command(a.motion, [argv], a.fps)
    print(_json(jsonable(r)) if a.json else as_text(r))
    return 0


MAX_SCRIPT_BYTES = 64 << 20


def cmd_run(a) -> int:
    """A script's lines by the readers' line model; bytes that are not UTF-8 stand for
    themselves in file names (os.fsdecode's rule)."""
    from .console import run_script
    from .io.errors import read_bytes, refuse_binary
    if a.script == "-":
        data = sys.stdin.buffer.read(MAX_SCRIPT_BYTES + 1)
        if len(data) > MAX_SCRIPT_BYTES:
            raise CliError(f"<stdin>: a script may have {MAX_SCRIPT_BYTES >> 20} MiB at most")
        src = "<stdin>"
    else:
        data = read_bytes(a.script, limit=MAX_SCRIPT_BYTES, what="a console script")
        src = a.script
    refuse_binary(src, data)
    text = data.decode("utf-8", errors="surrogateescape").removeprefix("\ufeff")
    return run_script(text, json_out=a.json, keep_going=a.keep_going, source=src, cwd=None)


def _send_line(words: list[str]) -> str:
    """The command line to send: one argument is the whole line, several are its words
    (quoted again).  Its relative paths are read in this folder (``cmd_send`` sends it): a
    word is never rewritten (a motion's name, 07_01.amc, is also a file here)."""
    import shlex
    from .io.cmdline import LineError, split_words
    if len(words) == 1:
        try:
            words = split_words(words[0])
        except LineError as exc:
            raise CliError(str(exc)) from None
    return shlex.join(words)


def cmd_send(a) -> int:
    from . import remote
    try:
        res = remote.send(_send_line(a.command), cwd=os.getcwd())
    except remote.RemoteError as exc:
        raise CliError(str(exc)) from None
    if res.get("ok"):
        print(res.get("text", json.dumps(res.get("result"))))
        return 0
    from .io.errors import usage_on_one_line
    return _fail(usage_on_one_line(str(res.get("error", "failed"))))




def cmd_render(a) -> int:
    _check_fps(a.fps)
    from .app.render import RenderError, render_cli
    try:
        return render_cli(a)
    except RenderError as exc:
        raise CliError(str(exc)) from None


def cmd_batch(a) -> int:
    from .batch import batch_cli
    return batch_cli(a)


def _whole(tok: str) -> int:
    """A whole number in ASCII digits, as the console and the readers take them (not ``1_0``, ``٣``)."""
    import re
    from .io.limits import WHOLE
    if not re.fullmatch(WHOLE, tok):
        raise argparse.ArgumentTypeError(f"expected a whole number, found {tok[:80]!r}")
    return int(tok)


def _number(tok: str) -> float:
    """A finite decimal number in ASCII (not ``1_0``, ``٣.٥``, inf or nan)."""
    import re
    from .io.limits import DECIMAL
    if not (len(tok) <= 400 and re.fullmatch(DECIMAL, tok)) or float(tok) in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, found {tok[:80]!r}")
    return float(tok)


class _Parser(argparse.ArgumentParser):
    """argparse with errors as one ``error: ...`` line and status 2 (no usage block)."""

    def error(self, message):
        raise CliError(f"{self.prog}: {message}")


FPS_HELP = "the motion's frame rate (an AMC states none: readers take 120)"

def _not_a_subcommand(word: str) -> None:
    """A first word that is no file, has no file suffix and lies near a subcommand (``inf``)
    is a mistyped subcommand: said so, with the nearest (anything else is a file to view)."""
    import difflib
    if os.path.lexists(word) or "." in os.path.basename(word) or os.sep in word or word.startswith("-"):
        return
    near = difflib.get_close_matches(word, SUBCOMMANDS, n=1, cutoff=0.6)
    if near:
        raise CliError(f"unknown command {word!r} (did you mean {near[0]!r}?)")


MOTION_ARG = "MOTION: ASF AMC, an AMC beside its ASF (NAME.asf, SUBJECT.asf), or FILE.bvh"


def _motion_parser(sub, name: str, usage: str, help: str) -> argparse.ArgumentParser:
    """A subcommand reading one motion (one or two files: ``MOTION``)."""
    s = sub.add_parser(name, help=help, usage=f"mocapviewer {name} {usage}", description=f"{help}. {MOTION_ARG}.")
    s.add_argument("motion", nargs="+", metavar="FILE", help="the motion's file(s): ASF AMC, AMC, or BVH")
    return s


def build_parser(cmd: str | None = None) -> argparse.ArgumentParser:
    """The subcommands' parser (``cmd``: the one to parse, whose options may need more)."""
    p = _Parser(prog="mocapviewer", description="View, analyse and edit ASF/AMC motion capture.")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    s = _motion_parser(sub, "info", "MOTION [--json] [--fps F]", "summary of a motion")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.add_argument("--fps", type=_number, default=None, help=FPS_HELP)
    s.set_defaults(fn=cmd_info)
    s = _motion_parser(sub, "positions", "MOTION --frame N [--metres] [--json] [--fps F]",
                       "joint positions of one frame (ASF bones at their end points, BVH joints at their own)")
    s.add_argument("--frame", type=_whole, required=True, help="the frame, 0-based")
    s.add_argument("--metres", action="store_true", help="in metres (default: the file's units)")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.add_argument("--fps", type=_number, default=None, help=FPS_HELP)
    s.set_defaults(fn=cmd_positions)
    s = sub.add_parser("convert", help="write AMC or BVH", usage="mocapviewer convert MOTION OUT.amc|OUT.bvh "
                       "[--overwrite] [--fps F]", description=f"Write a motion as AMC (OUT.asf beside it where "
                       f"needed) or BVH. {MOTION_ARG}.")
    s.add_argument("files", nargs="+", metavar="FILE", help="the motion's file(s), then OUT.amc or OUT.bvh")
    s.add_argument("--overwrite", action="store_true",
                   help="replace OUT where it exists (and OUT.asf), even a source, read-only or another skeleton")
    s.add_argument("--fps", type=_number, default=None, help=FPS_HELP)
    s.set_defaults(fn=cmd_convert)
    s = _motion_parser(sub, "footplants", "MOTION [--method threshold|knee|auto] [--json] [--fps F] [--height M ...]",
                       "heel and toe plant intervals, gait events, contact points (docs/footplants.md)")
    s.add_argument("--method", default="auto", choices=("threshold", "knee", "auto"),
                   help="threshold: heights and speeds; knee: the knee curves too; auto (default): threshold")
    s.add_argument("--json", action="store_true", help="print JSON (events, contact, disagreements)")
    s.add_argument("--fps", type=_number, default=None, help=FPS_HELP)
    if cmd == "footplants":  # (the detector's own names and words: numpy is imported for it anyway)
        from .analysis.footplants import DEFAULT_PARAMS, TUNABLE_HELP
        for k, what in TUNABLE_HELP.items():
            s.add_argument(f"--{k.replace('_', '-')}", dest=k, type=_number, default=None,
                           help=f"{what} (default {getattr(DEFAULT_PARAMS, k):g})")
    s.set_defaults(fn=cmd_footplants)
    s = _motion_parser(sub, "period", "MOTION [--joint J --dof D] [--method fft|autocorr] [--json] [--fps F]",
                       "period of a cyclic motion")
    s.add_argument("--joint", help="one joint's curve, with --dof (default: every DOF's, pooled)")
    s.add_argument("--dof", help="its DOF (rx, ry, rz, tx, ...)")
    s.add_argument("--method", choices=("fft", "autocorr"), help="default: autocorr")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.add_argument("--fps", type=_number, default=None, help=FPS_HELP)
    s.set_defaults(fn=cmd_period)
    s = sub.add_parser("run", help="run a console script headless")
    s.add_argument("script", help="the script, or - for standard input")
    s.add_argument("--json", action="store_true", help="one JSON answer per command")
    s.add_argument("--keep-going", action="store_true", help="run the lines after a failed one too (exit 2 at the end)")
    s.set_defaults(fn=cmd_run)
    s = sub.add_parser("send", help="send a command to a running viewer")
    s.add_argument("command", nargs="+")
    s.set_defaults(fn=cmd_send)
    s = sub.add_parser("render", help="render frames offscreen (EGL, no window)")
    s.add_argument("files", nargs="+")
    s.add_argument("--frame", type=_whole, default=None); s.add_argument("--frames", default=None)
    s.add_argument("--out", required=True); s.add_argument("--size", default="1280x720")
    s.add_argument("--camera", default="follow", choices=("front", "side", "top", "follow"))
    s.add_argument("--fps", type=_number, default=None)
    s.set_defaults(fn=cmd_render)
    s = sub.add_parser("batch", help="analyse every ASF/AMC pair under a folder")
    s.add_argument("dir"); s.add_argument("--task", required=True,
                                          choices=("footplants", "period", "info", "graph-distances"))
    s.add_argument("--out", required=True); s.add_argument("--scheduler", default=None)
    s.add_argument("--workers", type=_whole, default=None)
    s.add_argument("--threshold", type=_number, default=None, help="graph-distances: transition threshold (m)")
    s.set_defaults(fn=cmd_batch)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] in SUBCOMMANDS:
            a = build_parser(argv[0]).parse_args(argv)
            rc = a.fn(a)
            sys.stdout.flush()  # here, where a reader gone away is caught (not at the exit)
            return rc
        if argv and argv[0] in ("-h", "--help", "help"):
            print(__doc__)
            return 0
        if argv and argv[0] in ("-V", "--version"):
            from importlib.metadata import PackageNotFoundError, version
            try:
                print(f"mocapviewer {version('mocapviewer')}")
            except PackageNotFoundError:
                print("mocapviewer (not installed)")
            return 0
        if argv:
            _not_a_subcommand(argv[0])
        from .io.loader import start_commands
        # the bundled samples spread side by side (07_01 and 07_02 start on one spot)
        commands = start_commands(argv) if argv else [["load", a, m] for a, m in default_pairs()] + [["arrange"]]
        from .app import run_app
        return run_app(commands) or 0
    except ParseError as exc:
        return _fail(str(exc))
    except CliError as exc:
        return _fail(str(exc))
    except BrokenPipeError:  # the reader went away (`| head`): as the standard tools, quietly
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # (no second error at exit)
        except OSError:
            pass
        return 0
    except (OSError, ValueError, OverwriteError) as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # a bug: still one line, never a traceback
        return _fail(f"internal error: {type(exc).__name__}: {exc}")


if __name__ == "__main__":
    sys.exit(main())
