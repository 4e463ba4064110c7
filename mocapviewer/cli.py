"""The ``mocapviewer`` command line.

    mocapviewer [ASF AMC [ASF AMC ...]]         open the viewer (bundled samples without arguments)
    mocapviewer info ASF AMC [--json]
    mocapviewer positions ASF AMC --frame N [--metres] --json
    mocapviewer convert ASF AMC OUT.(amc|bvh)
    mocapviewer footplants ASF AMC [--method threshold|knee|auto] [--json]
    mocapviewer period ASF AMC [--joint J --dof D] [--method fft|autocorr] [--json]
    mocapviewer run SCRIPT|- [--json] [--keep-going]
    mocapviewer send "COMMAND ..."
    mocapviewer render ASF AMC [ASF AMC ...] --frame N --out shot.png [--size WxH] [--camera C]
    mocapviewer batch DIR --task footplants|period|info|graph-distances --out RESULTS.csv [--scheduler ADDR|sync]

Errors print one line ``error: FILE:LINE: message`` on stderr and exit with status 2.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .io.atomic import OverwriteError
from .io.errors import ParseError

ASSETS = Path(__file__).resolve().parent.parent / "assets"
SUBCOMMANDS = ("info", "positions", "convert", "footplants", "period", "run", "send", "render", "batch")


class CliError(Exception):
    pass


def _fail(msg: str) -> int:
    sys.stderr.write(f"error: {msg}\n")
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


def _load(asf, amc, fps=None):
    from .io.loader import load
    m = load(asf, amc)
    if fps is None:
        return m
    if not fps > 0:
        raise CliError(f"--fps must be positive, found {fps:g}")
    return m.with_fps(fps)


def cmd_info(a) -> int:
    m = _load(a.asf, a.amc, a.fps)
    s = m.summary()
    if a.json:
        print(json.dumps(s))
    else:
        u = s["units"]
        print(f"{s['name']}: {s['frames']} frames at {s['fps']:g} fps ({s['duration']:.3f} s)")
        print(f"  {s['bones']} bones, {s['channels']} channels; units: length {u['length']:g} "
              f"({u['metres_per_unit']:.6g} m per unit), mass {u['mass']:g}, angle {u['angle']}")
        for w in s["warnings"]:
            print(f"  warning: {w}")
    return 0


def cmd_positions(a) -> int:
    m = _load(a.asf, a.amc)
    if not 0 <= a.frame < m.n_frames:
        raise CliError(f"{a.amc}: frame {a.frame} is outside the motion (0..{m.n_frames - 1})")
    p = m.global_positions(metres=a.metres)[a.frame]
    out = {"frame": a.frame, "joints": {n: [float(v) for v in p[i]] for i, n in enumerate(m.joint_names)}}
    if a.json:
        print(json.dumps(out))
    else:
        for n, v in out["joints"].items():
            print(f"{n:12s} {v[0]: .6f} {v[1]: .6f} {v[2]: .6f}")
    return 0


def cmd_convert(a) -> int:
    from .io.amc import write_amc
    from .io.bvh import write_bvh
    m = _load(a.asf, a.amc)
    out = a.out.lower()
    protect = (a.asf, a.amc)
    if out.endswith(".amc"):
        write_amc(m.skeleton, m.channels, a.out, protect=protect)
    elif out.endswith(".bvh"):
        write_bvh(m, a.out, protect=protect)
    else:
        raise CliError(f"{a.out}: expected an output ending in .amc or .bvh")
    print(f"wrote {a.out}")
    return 0


def _one_command(asf, amc, commands: list[list[str]]):
    """Load a motion into a fresh store and run console commands on it (argument lists; the
    motion's name is put where ``NAME`` stands); return the last result."""
    from .console import Context, execute_argv
    from .console.registry import CommandError
    from .store import MotionStore, SourceFiles
    ctx = Context(MotionStore())
    m = _load(asf, amc)
    name = ctx.store.add_motion(m, Path(amc).name, files=SourceFiles(asf=str(asf), amc=str(amc))).name
    result = None
    for argv in commands:
        try:
            result = execute_argv(ctx, [name if a is NAME else a for a in argv])
        except CommandError as exc:
            raise CliError(str(exc).split("\n")[0]) from None
    return result


NAME = object()  # stands for the loaded motion's name in _one_command's argument lists


def cmd_footplants(a) -> int:
    from .console.registry import as_text, jsonable
    r = _one_command(a.asf, a.amc, [["detect_footplants", NAME, a.method], ["print_footplants", NAME]])
    print(json.dumps(jsonable(r)) if a.json else as_text(r))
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
    r = _one_command(a.asf, a.amc, [argv])
    print(json.dumps(jsonable(r)) if a.json else as_text(r))
    return 0


def cmd_run(a) -> int:
    from .console import run_script
    if a.script == "-":
        lines = sys.stdin.read().removeprefix("\ufeff").splitlines()
        src, cwd = "<stdin>", None
    else:
        try:
            lines = Path(a.script).read_text(encoding="utf-8-sig", errors="replace").splitlines()
        except OSError as exc:
            raise CliError(f"{a.script}: cannot read script: {exc.strerror}") from None
        src, cwd = a.script, None
    return run_script(lines, json_out=a.json, keep_going=a.keep_going, source=src, cwd=cwd)


def _send_line(words: list[str]) -> str:
    """The command line to send: one argument is the whole line, several are its words
    (quoted again); relative paths that exist here are made absolute, since the viewer runs in
    another folder."""
    import os
    import shlex
    from .io.cmdline import LineError, split_words
    if len(words) == 1:
        try:
            words = split_words(words[0])
        except LineError as exc:
            raise CliError(str(exc)) from None
    words = [os.path.abspath(w) if not os.path.isabs(w) and os.path.exists(w) and w not in (".", "..") else w
             for w in words]
    return shlex.join(words)


def cmd_send(a) -> int:
    from . import remote
    try:
        res = remote.send(_send_line(a.command))
    except remote.RemoteError as exc:
        raise CliError(str(exc)) from None
    if res.get("ok"):
        print(res.get("text", json.dumps(res.get("result"))))
        return 0
    sys.stderr.write(f"error: {res.get('error', 'failed')}\n")
    return 2


def cmd_render(a) -> int:
    from .app.render import RenderError, render_cli
    try:
        return render_cli(a)
    except RenderError as exc:
        raise CliError(str(exc)) from None


def cmd_batch(a) -> int:
    from .batch import batch_cli
    return batch_cli(a)


class _Parser(argparse.ArgumentParser):
    """argparse with errors as one ``error: ...`` line and status 2 (no usage block)."""

    def error(self, message):
        raise CliError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="mocapviewer", description="View, analyse and edit ASF/AMC motion capture.")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)
    s = sub.add_parser("info", help="summary of a motion")
    s.add_argument("asf"); s.add_argument("amc"); s.add_argument("--json", action="store_true")
    s.add_argument("--fps", type=float, default=None)
    s.set_defaults(fn=cmd_info)
    s = sub.add_parser("positions", help="joint positions of one frame")
    s.add_argument("asf"); s.add_argument("amc"); s.add_argument("--frame", type=int, required=True)
    s.add_argument("--metres", action="store_true"); s.add_argument("--json", action="store_true")
    s.set_defaults(fn=cmd_positions)
    s = sub.add_parser("convert", help="write AMC or BVH")
    s.add_argument("asf"); s.add_argument("amc"); s.add_argument("out")
    s.set_defaults(fn=cmd_convert)
    s = sub.add_parser("footplants", help="heel and toe plant intervals")
    s.add_argument("asf"); s.add_argument("amc")
    s.add_argument("--method", default="auto", choices=("threshold", "knee", "auto"))
    s.add_argument("--json", action="store_true")
    s.set_defaults(fn=cmd_footplants)
    s = sub.add_parser("period", help="period of a cyclic motion")
    s.add_argument("asf"); s.add_argument("amc"); s.add_argument("--joint"); s.add_argument("--dof")
    s.add_argument("--method", choices=("fft", "autocorr")); s.add_argument("--json", action="store_true")
    s.set_defaults(fn=cmd_period)
    s = sub.add_parser("run", help="run a console script headless")
    s.add_argument("script"); s.add_argument("--json", action="store_true")
    s.add_argument("--keep-going", action="store_true")
    s.set_defaults(fn=cmd_run)
    s = sub.add_parser("send", help="send a command to a running viewer")
    s.add_argument("command", nargs="+")
    s.set_defaults(fn=cmd_send)
    s = sub.add_parser("render", help="render frames offscreen (EGL, no window)")
    s.add_argument("files", nargs="+")
    s.add_argument("--frame", type=int, default=None); s.add_argument("--frames", default=None)
    s.add_argument("--out", required=True); s.add_argument("--size", default="1280x720")
    s.add_argument("--camera", default="follow", choices=("front", "side", "top", "follow"))
    s.add_argument("--fps", type=float, default=None)
    s.set_defaults(fn=cmd_render)
    s = sub.add_parser("batch", help="analyse every ASF/AMC pair under a folder")
    s.add_argument("dir"); s.add_argument("--task", required=True,
                                          choices=("footplants", "period", "info", "graph-distances"))
    s.add_argument("--out", required=True); s.add_argument("--scheduler", default=None)
    s.add_argument("--workers", type=int, default=None)
    s.add_argument("--threshold", type=float, default=None, help="graph-distances: transition threshold (m)")
    s.set_defaults(fn=cmd_batch)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] in SUBCOMMANDS:
            a = build_parser().parse_args(argv)
            return a.fn(a)
        if argv and argv[0] in ("-h", "--help"):
            print(__doc__)
            return 0
        from .io.loader import pairs_from_args
        pairs = pairs_from_args(argv) if argv else default_pairs()
        from .app import run_app
        return run_app(pairs) or 0
    except ParseError as exc:
        return _fail(str(exc))
    except CliError as exc:
        return _fail(str(exc))
    except (OSError, ValueError, OverwriteError) as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # a bug: still one line, never a traceback
        return _fail(f"internal error: {type(exc).__name__}: {exc}")


if __name__ == "__main__":
    sys.exit(main())
