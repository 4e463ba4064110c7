"""Start-up of whole ``mocapviewer`` processes, in paired runs against ``python -c "import numpy"``.

    python benchmarks/bench_startup.py [--runs 7] [--tree DIR] [--no-viewer] [--only LABEL...]

Every command runs as a fresh process (``subprocess``), the same way the ``mocapviewer``
script starts it (``from mocapviewer.cli import main``), with the source tree DIR (default:
this checkout) first on the path.  Each timed run of a command is paired with a run of
``python -c "import numpy"`` just before or after it (the order alternates), so a machine
shared with other work loads both alike; the table gives medians over ``--runs`` rounds of
the wall time (``time.perf_counter``), the CPU time and the ratio to ``import numpy`` (the
median of the per-pair ratios), and the peak memory (``resource.getrusage`` in a small
wrapper process whose only child is the command).  The first run of each command is
reported apart: it runs with an empty numba cache (``NUMBA_CACHE_DIR``), as the first run
after an install does; one untimed run then fills the normal cache before the timed rounds.

The viewer: from starting ``mocapviewer`` (the bundled samples) under Xvfb to its first
drawn frame, taken as the first answer of ``mocapviewer send`` (the viewer answers from
its frame loop); then ``send "frame 10"`` to that running viewer.  Targets (issue 17) are
printed beside the figures.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "data" / "cmu"
ENTRY = "import sys; from mocapviewer.cli import main; sys.exit(main(sys.argv[1:]))"
PEAK = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
MiB = 1024.0  # ru_maxrss is in KiB on Linux


def commands(tree: Path) -> list[tuple[str, list[str], str]]:
    """(label, mocapviewer arguments, target) of the CLI paths measured."""
    a = tree / "assets"
    out = [("info 07_01", ["info", str(a / "07.asf"), str(a / "07_01.amc"), "--json"], "<= 0.5 s, <= 1.6x"),
           ("positions 07_01", ["positions", str(a / "07.asf"), str(a / "07_01.amc"), "--frame", "100", "--json"],
            "<= 0.6 s"),
           ("footplants 07_01", ["footplants", str(a / "07.asf"), str(a / "07_01.amc"), "--json"], "<= 0.8 s")]
    if (SHARED / "135" / "135_06.amc").exists():
        out.insert(1, ("info 135_06", ["info", str(SHARED / "135" / "135.asf"), str(SHARED / "135" / "135_06.amc"),
                                       "--json"], "<= 0.6 s"))
    return out


class Runner:
    def __init__(self, tree: Path, env: dict | None = None):
        self.tree = tree
        self.env = {**os.environ, "PYTHONPATH": str(tree), **(env or {})}

    def argv(self, args: list[str]) -> list[str]:
        return [sys.executable, "-c", ENTRY, *args]

    def timed(self, argv: list[str], env: dict | None = None) -> tuple[float, float]:
        """(wall, CPU) seconds of one whole process."""
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run(argv, env={**self.env, **(env or {})}, cwd=self.tree, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE)
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if p.returncode != 0:
            raise RuntimeError(f"{' '.join(argv[3:]) or argv}: exit {p.returncode}: {p.stderr.decode()[-300:]}")
        return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)

    def peak_mib(self, argv: list[str]) -> float:
        out = subprocess.run([sys.executable, "-c", PEAK, *argv], env=self.env, cwd=self.tree,
                             capture_output=True, text=True, check=True).stdout
        return int(out.split()[-1]) / MiB


NUMPY = [sys.executable, "-c", "import numpy"]


def paired(run: Runner, argv: list[str], rounds: int) -> dict:
    """Medians of ``rounds`` paired runs (command, import numpy) and the per-pair ratios."""
    walls, cpus, ratios, base = [], [], [], []
    for k in range(rounds):
        if k % 2:
            w, c = run.timed(argv)
            b, _ = run.timed(NUMPY)
        else:
            b, _ = run.timed(NUMPY)
            w, c = run.timed(argv)
        walls.append(w); cpus.append(c); base.append(b); ratios.append(w / b)
    return {"wall": statistics.median(walls), "cpu": statistics.median(cpus), "ratio": statistics.median(ratios),
            "numpy": statistics.median(base), "min": min(walls), "max": max(walls)}


def cli_rows(run: Runner, rounds: int, wanted=lambda label: True) -> list[dict]:
    rows = []
    for label, args, target in commands(run.tree):
        if not wanted(label):
            continue
        argv = run.argv(args)
        with tempfile.TemporaryDirectory() as cold:
            first, _ = run.timed(argv, env={"NUMBA_CACHE_DIR": cold})
        run.timed(argv)  # fills the normal numba cache (untimed)
        r = paired(run, argv, rounds)
        r.update(label=label, target=target, first=first,
                 peak=statistics.median(run.peak_mib(argv) for _ in range(3)))
        rows.append(r)
        print_row(r)
    return rows


# ------------------------------------------------------------------------------------------
# the viewer
# ------------------------------------------------------------------------------------------
def start_xvfb():
    """(process, display) of a private Xvfb, or (None, $DISPLAY) when one is set."""
    if os.environ.get("DISPLAY"):
        return None, os.environ["DISPLAY"]
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        return None, None
    r, w = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(w), "-screen", "0", "1280x800x24", "-nolisten", "tcp",
                             "-noreset"], pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r, "rb") as fh:
        num = fh.readline().decode().strip()
    return proc, f":{num}"


def _send(run: Runner, env: dict, line: str) -> subprocess.CompletedProcess:
    return subprocess.run(run.argv(["send", line]), env=env, cwd=run.tree, capture_output=True, text=True)


def viewer_first_frame(run: Runner, display: str, home: Path, cold: bool = False, timeout: float = 60.0):
    """(seconds to the first answer from the frame loop, process, env) of one viewer start
    (``cold``: with an empty numba cache)."""
    cfg, rt = home / "config", home / "run"
    cfg.mkdir(parents=True, exist_ok=True)
    rt.mkdir(mode=0o700, parents=True, exist_ok=True)
    env = {**run.env, "DISPLAY": display, "XDG_CONFIG_HOME": str(cfg), "XDG_RUNTIME_DIR": str(rt)}
    if cold:
        (home / "numba").mkdir()
        env["NUMBA_CACHE_DIR"] = str(home / "numba")
    endpoint = rt / "mocapviewer" / "remote.json"
    t0 = time.perf_counter()
    proc = subprocess.Popen(run.argv([]), env=env, cwd=run.tree, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while time.perf_counter() - t0 < timeout:
        if proc.poll() is not None:
            raise RuntimeError(f"the viewer exited with status {proc.returncode}")
        if endpoint.exists():
            try:
                info = json.loads(endpoint.read_text())
                import socket
                with socket.create_connection(("127.0.0.1", int(info["port"])), timeout=timeout) as s:
                    s.sendall((json.dumps({"token": info["token"], "line": "list"}) + "\n").encode())
                    if s.makefile().readline():
                        return time.perf_counter() - t0, proc, env
            except (OSError, ValueError, KeyError):
                pass
        time.sleep(0.005)
    proc.terminate()
    raise RuntimeError("the viewer did not answer in time")


def stop(proc):
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def viewer_rows(run: Runner, rounds: int) -> list[dict]:
    xvfb, display = start_xvfb()
    if display is None:
        print("no Xvfb and no $DISPLAY: the viewer is not measured")
        return []
    rows = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            firsts, base, ratios = [], [], []
            for k in range(rounds + 1):
                b, _ = run.timed(NUMPY)
                t, proc, env = viewer_first_frame(run, display, Path(tmp) / f"u{k}", cold=k == 0)
                if k == 0:
                    cold = t
                else:
                    firsts.append(t); base.append(b); ratios.append(t / b)
                if k < rounds:
                    stop(proc)
            rows.append({"label": "viewer: first frame", "wall": statistics.median(firsts), "cpu": float("nan"),
                         "ratio": statistics.median(ratios), "first": cold, "peak": float("nan"),
                         "target": "<= 2.5 s", "min": min(firsts), "max": max(firsts)})
            print_row(rows[-1])
            try:
                sends, ratios = [], []
                for k in range(rounds + 1):
                    b, _ = run.timed(NUMPY)
                    t0 = time.perf_counter()
                    r = _send(run, env, "frame 10")
                    t = time.perf_counter() - t0
                    if r.returncode != 0:
                        raise RuntimeError(f"send failed: {r.stderr.strip()}")
                    if k == 0:
                        cold = t
                    else:
                        sends.append(t); ratios.append(t / b)
                rows.append({"label": 'send "frame 10"', "wall": statistics.median(sends), "cpu": float("nan"),
                             "ratio": statistics.median(ratios), "first": cold, "peak": float("nan"),
                             "target": "<= 0.25 s", "min": min(sends), "max": max(sends)})
                print_row(rows[-1])
            finally:
                stop(proc)
    finally:
        if xvfb is not None:
            stop(xvfb)
    return rows


def print_row(r: dict) -> None:
    peak = "" if r["peak"] != r["peak"] else f"{r['peak']:6.0f} MiB"
    cpu = "" if r["cpu"] != r["cpu"] else f"{r['cpu']:6.2f} s"
    print(f"{r['label']:22s} {r['wall']:6.2f} s {r['ratio']:5.2f}x {cpu:>8s} {peak:>10s} "
          f"{r['first']:7.2f} s  [{r['min']:.2f}-{r['max']:.2f}]  target {r['target']}", flush=True)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=7, help="timed rounds (at least 7)")
    ap.add_argument("--tree", type=Path, default=ROOT, help="the source tree to measure (default: this checkout)")
    ap.add_argument("--no-viewer", action="store_true")
    ap.add_argument("--only", nargs="*", default=None, help="only the commands whose label contains one of these")
    a = ap.parse_args()
    run = Runner(a.tree.resolve())
    rounds = max(7, a.runs)
    base = paired(run, NUMPY, rounds)
    print(f"tree {run.tree}; load average {os.getloadavg()[0]:.2f}; {rounds} paired rounds; "
          f"python -c 'import numpy': {base['wall']:.2f} s wall, {base['cpu']:.2f} s CPU, "
          f"{run.peak_mib(NUMPY):.0f} MiB")
    print(f"{'command':22s} {'wall':>8s} {'/numpy':>6s} {'CPU':>8s} {'peak':>10s} {'first':>9s}  [min-max]")
    wanted = (lambda label: a.only is None or any(w in label for w in a.only))
    cli_rows(run, rounds, wanted)
    if not a.no_viewer and (wanted("viewer") or wanted("send")):
        viewer_rows(run, rounds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
