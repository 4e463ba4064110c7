"""Interactive editing with 20 motions loaded: a band-slider tick, a path-handle drag step and
the memory of 1,000 undo steps, beside the code of an earlier commit on the same machine.

    python benchmarks/bench_edit_stack.py [--vs REF] [--repeat N]

The document: 20 copies of 07_01, each with a path edit (one control point moved, clean-up on)
and a band gain on lowerback.ry.  Figures (medians of N runs, ms):

* slider tick: what one tick of the Signal panel's band slider costs the user on 07_01: the
  command, the stack's re-evaluation, FK of the new motion and the instance arrays the scene
  uploads for the frame shown (``app.scene.gather_instances``).  The edit stack runs
  ``band_gain`` with the drag's merge key; the reference (REF, default: the commit before the
  edit stack) does what its panel did: ``undo`` of the drag's previous step, then
  ``band_gain``, each one a snapshot of the whole document.
* path drag step: one step of dragging a handle: the edit stack runs ``move_control_point``
  (merge key) and evaluates; the reference computes its panel's preview (``edited_motion``:
  path edit + clean-up, not committed).  Both include FK and the scene arrays.
* undo memory: bytes the undo history holds after 1,000 slider ticks that are each an undo
  step (tracemalloc, evaluation caches dropped first).

Targets (issue #15): tick <= 5 ms, drag step <= 16 ms, 1,000 undo steps < 50 MB.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BASELINE_REF = "63b958a"  # the last commit before the edit stack (rebase machinery, snapshot undo)

SCENARIO = r'''
import gc, json, statistics, sys, time, tracemalloc
from pathlib import Path
import numpy as np
from mocapviewer.console import registry
from mocapviewer.console import Context, run_line
from mocapviewer.store import MotionStore
from mocapviewer.app.scene import ArrayCache, CharacterDraw, gather_instances
ASSETS = Path(sys.argv[1])
REPEAT = int(sys.argv[2])
NEW = "merge" in registry.execute_argv.__code__.co_varnames if hasattr(registry, "execute_argv") else False

def ok(ctx, line):
    r = run_line(ctx, line)
    assert r["ok"], r
    return r["result"]

try:  # the viewer loads the compiled kernels in the background once it is up: so does this
    from mocapviewer.io.loader import warm_up
    warm_up()
except ImportError:  # the reference tree loads them at import
    pass
ctx = Context(MotionStore())
names = []
for k in range(20):
    n = f"m{k}"
    ok(ctx, f"load {ASSETS / '07.asf'} {ASSETS / '07_01.amc'} as {n}")
    cps = ok(ctx, f"root_path {n}")["control_points"]
    ok(ctx, f"move_control_point {n} 2 {cps[2][0] + 0.3} {cps[2][1]}")
    ok(ctx, f"band_gain {n} lowerback.ry 6 2")
    names.append(n)
cache = ArrayCache()

def scene(name):
    e = ctx.store.get(name)
    m = e.motion
    m.fk()
    gather_instances([CharacterDraw(cache.get(m), 100, np.zeros(3), (1, 1, 1))])

def median(fn):
    fn(); fn()
    ts = []
    for _ in range(REPEAT):
        t0 = time.perf_counter(); fn(); ts.append(time.perf_counter() - t0)
    return statistics.median(ts) * 1000

state = {"k": 0, "prev": None}

def tick():
    state["k"] += 1
    g = 2.0 + 0.001 * state["k"]
    if NEW:
        r = registry.run_argv(ctx, ["band_gain", "m0", "lowerback.ry", "6", f"{g:.4f}"], merge="bench-drag")
    else:  # the old panel: undo the drag's previous step, then the command
        hist = ctx.store.history()
        if state["prev"] and hist and hist[-1] == state["prev"]:
            run_line(ctx, "undo")
        line = f"band_gain m0 lowerback.ry 6 {g:.4f}"
        r = run_line(ctx, line)
        state["prev"] = line
    assert r["ok"], r
    scene("m0")

cps0 = ok(ctx, "path_control_points m1")

def drag():
    state["k"] += 1
    x, z = cps0[2][0] + 0.2 + 0.002 * state["k"], cps0[2][1]
    if NEW:
        r = registry.run_argv(ctx, ["move_control_point", "m1", "2", f"{x:.4f}", f"{z:.4f}"], merge="bench-path")
        assert r["ok"], r
        scene("m1")
    else:  # the old panel's preview of a drag step (path edit + clean-up, not committed)
        from mocapviewer.console import cmd_path
        e = ctx.store.get("m1")
        st = cmd_path.current_state(e)
        curve = st["curve"].moved(2, np.array([x, z]) / e.motion.skeleton.metres_per_unit)
        m, *_ = cmd_path.edited_motion(st, curve, True, st.get("base_fixed"))
        m.fk()
        gather_instances([CharacterDraw(cache.get(m), 100, np.zeros(3), (1, 1, 1))])

out = {"tick_ms": median(tick), "drag_ms": median(drag)}
# undo memory: 1,000 ticks, each its own undo step
gc.collect()
tracemalloc.start()
base = tracemalloc.get_traced_memory()[0]
for k in range(1000):
    r = run_line(ctx, f"band_gain m0 lowerback.ry 6 {1 + k / 1000:.4f}")
    assert r["ok"], r
if NEW:
    from mocapviewer.store import evaluate as ev
    for c in (ev.STEPS, ev.REPAIRED, ev.EVALUATIONS, ev.PLANTS):
        c.clear()
cache.clear()
gc.collect()
out["undo_mb"] = (tracemalloc.get_traced_memory()[0] - base) / 2**20
out["undo_steps"] = len(ctx.store.history())
print(json.dumps(out))
'''


def run_tree(tree: Path, repeat: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    r = subprocess.run([sys.executable, "-c", SCENARIO, str(ROOT / "assets"), str(repeat)], cwd=tree, env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"the scenario failed in {tree}:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def export_ref(ref: str, where: str) -> Path:
    """The tree of commit ``ref`` (git archive), for the side-by-side reference."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "mocapviewer"], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", where], input=archive.stdout, check=True)
    return Path(where)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vs", default=BASELINE_REF, help="git ref of the reference code (default: %(default)s)")
    ap.add_argument("--repeat", type=int, default=30)
    a = ap.parse_args()
    now = run_tree(ROOT, a.repeat)
    with tempfile.TemporaryDirectory() as tmp:
        ref = run_tree(export_ref(a.vs, tmp), a.repeat)
    rows = [("band-slider tick (ms)", "tick_ms", 5.0), ("path-handle drag step (ms)", "drag_ms", 16.0),
            ("1,000 undo steps (MiB)", "undo_mb", 50.0)]
    print(f"20 motions (07_01 x 20, each a path edit and a band gain), medians of {a.repeat}; reference: {a.vs}")
    print(f"{'figure':30s} {'edit stack':>11s} {'reference':>11s} {'ratio':>7s} {'target':>8s}  met")
    for label, key, target in rows:
        x, y = now[key], ref[key]
        print(f"{label:30s} {x:11.2f} {y:11.2f} {y / x if x else float('inf'):6.1f}x {target:8.1f}  "
              f"{'yes' if x <= target else 'NO'}")
    print(f"undo steps kept: {now['undo_steps']} (reference {ref['undo_steps']})")


if __name__ == "__main__":
    main()
