"""Batch analysis of a motion database: ``mocapviewer batch DIR --task T --out RESULTS``.

Every ASF/AMC pair under DIR is processed (an AMC is paired with the ASF named after its
subject beside it, ``07_01.amc -> 07.asf``, else with the only ASF in its folder).  Tasks:

``info``            frames, fps, duration, bones, channels, warnings of each file
``footplants``      ``detect_footplants NAME auto`` then ``print_footplants NAME`` (the console
                    commands, on a fresh MotionStore per file): interval counts and the intervals
``period``          ``period NAME``: the period in frames and seconds (and the full answer)
``graph-distances`` the all-pairs Kovar frame distances of the whole database, as blocked tasks
                    on the same engine: per pair of motions the smallest distance (metres), the
                    frames where it is, and the number of transition candidates

The work runs on Dask: a local multi-process cluster by default (``--workers`` processes, one
thread each), or an existing scheduler (``--scheduler tcp://host:8786``).  ``--scheduler sync``
runs everything in this process (debugging).  Without dask installed, a local process pool is
used instead.  Files go to the workers as absolute paths: the workers of a cluster must see
the same file system (the same paths) as the client.  Progress goes to stderr (a bar on a
terminal, a line every few seconds otherwise); a failure in one file is recorded in the results
(``ok`` false, ``error`` the message) and never stops the batch.  Results are CSV, or Parquet
when RESULTS ends in ``.parquet`` (needs pyarrow).  Exit status 0 when every file succeeded,
1 when some failed (the table is still written), 2 on a usage error.
"""
from __future__ import annotations

import csv
import json
import math
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path

from .core.bodyparts import FOOT_PARTS

TASKS = ("footplants", "period", "info", "graph-distances")
_FILE = ["file", "asf", "ok", "error"]
# each task's columns, in order, whatever the rows hold (every file failed: the same header)
COLUMNS = {
    "info": _FILE + ["frames", "fps", "duration", "bones", "channels", "metres_per_unit", "warnings",
                     "warning_text", "seconds"],
    "footplants": _FILE + ["frames", "method"] + [c for p in FOOT_PARTS for c in (p, p + "_frames")] + ["result", "seconds"],
    "period": _FILE + ["frames", "period_frames", "period_seconds", "method", "confidence", "result", "seconds"],
    "graph-distances": ["file_a", "file_b", "frames_a", "frames_b", "min_distance_m", "frame_a", "frame_b",
                        "candidates", "threshold_m", "ok", "error", "file", "asf"],
}
ONE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class BatchError(Exception):
    pass


# ------------------------------------------------------------------------------------------
# finding the files
# ------------------------------------------------------------------------------------------
def find_pairs(root) -> tuple[list[tuple[str, str]], list[dict]]:
    """(pairs, errors): every AMC under ``root`` with its ASF, and every BVH file (with "" for
    its ASF), as absolute paths (workers on a cluster run in other folders); AMCs without an
    ASF are errors."""
    from .io.loader import asf_beside
    root = Path(root).absolute()
    if not root.is_dir():
        raise BatchError(f"{root}: not a folder")
    pairs, errors = [], []
    entries = sorted(p for p in root.rglob("*") if p.suffix.lower() in (".amc", ".bvh"))
    for p in entries:
        if not p.is_file():  # a folder, FIFO, device or broken link named like a motion: a row, never silence
            errors.append({"file": str(p), "asf": "", "ok": False, "error": f"not a regular file ({_kind(p)})"})
    amcs = [p for p in entries if p.is_file() and p.suffix.lower() == ".amc"]
    folders: dict = {}  # each folder listed once (a flat folder of thousands of takes)
    for amc in amcs:
        asf, why = asf_beside(str(amc), folders)
        if asf:
            pairs.append((asf, str(amc)))
        else:
            errors.append({"file": str(amc), "asf": "", "ok": False, "error": why})
    pairs += [("", str(p)) for p in entries if p.is_file() and p.suffix.lower() == ".bvh"]
    return pairs, errors


def _kind(p: Path) -> str:
    import stat
    try:
        mode = p.stat().st_mode
    except OSError:
        return "a broken link" if p.is_symlink() else "cannot be read"
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a file"


def _rel(path: str, root: str) -> str:
    """The path relative to root (the entry itself, not what a link points to)."""
    try:
        p = Path(path)
        return str((p.parent.resolve() / p.name).relative_to(Path(root).resolve()))
    except ValueError:
        return str(path)


# ------------------------------------------------------------------------------------------
# per-file tasks (run on the workers; never raise)
# ------------------------------------------------------------------------------------------
def _console(asf: str, amc: str, commands: list[list[str]]):
    """Load a motion into a fresh store and run commands (argument lists, ``None`` where the
    motion's name goes) on it: (motion, the last result)."""
    from .console import Context, execute_argv
    from .io.loader import load_file
    from .store import MotionStore, SourceFiles
    ctx = Context(MotionStore())
    m = load_file(asf, amc)
    files = SourceFiles(bvh=amc) if amc.lower().endswith(".bvh") else SourceFiles(asf=asf, amc=amc)
    name = ctx.store.add_motion(m, Path(amc).name, files=files).name
    result = None
    for argv in commands:
        result = execute_argv(ctx, [name if a is None else a for a in argv])
    return m, result


def file_task(task: str, asf: str, amc: str) -> dict:
    """One file's row.  Any failure becomes ``{"ok": False, "error": message}``."""
    row = {"file": amc, "asf": asf, "ok": True, "error": ""}
    t0 = time.perf_counter()
    try:
        from .console.registry import CommandError, jsonable
        from .io.limits import finite_json
        try:
            if task == "info":
                from .io.loader import load_file
                m = load_file(asf, amc)
                s = m.summary()
                row.update(frames=s["frames"], fps=s["fps"], duration=round(s["duration"], 6), bones=s["bones"],
                           channels=s["channels"], metres_per_unit=s["units"]["metres_per_unit"],
                           warnings=len(s["warnings"]), warning_text="; ".join(s["warnings"])[:500])
            elif task == "footplants":
                from .core.bodyparts import FOOT_PARTS
                m, r = _console(asf, amc, [["detect_footplants", None, "auto"], ["print_footplants", None]])
                r = jsonable(r)
                row["frames"] = m.n_frames
                if isinstance(r, dict):
                    row["method"] = r.get("method", "")
                    for p in FOOT_PARTS:
                        ivs = r.get(p, []) or []
                        row[p] = len(ivs)
                        row[p + "_frames"] = int(sum(e - s + 1 for s, e in ivs))
                row["result"] = finite_json(r)
            elif task == "period":
                m, r = _console(asf, amc, [["period", None]])
                r = jsonable(r)
                row["frames"] = m.n_frames
                if isinstance(r, dict):
                    for k, v in r.items():
                        if isinstance(v, (int, float, str, bool)) or v is None:
                            row[k] = v
                row["result"] = finite_json(r)
            else:
                raise BatchError(f"unknown task {task!r}")
        except CommandError as exc:
            row.update(ok=False, error=str(exc).split("\n")[0])
    except Exception as exc:  # noqa: BLE001 - every failure is recorded, never raised
        msg = str(exc).split("\n")[0] or type(exc).__name__
        if not isinstance(exc, (OSError, ValueError, BatchError)) and "ParseError" not in type(exc).__name__:
            msg = f"{type(exc).__name__}: {msg}"
        row.update(ok=False, error=msg)
    row["seconds"] = round(time.perf_counter() - t0, 4)
    return row


def features_task(asf: str, amc: str, samples: int | None = None):
    """Load one file and return what the distance blocks need (runs on a worker):
    (joint names, window point-cloud positions (F, J, 3) float32 metres, fps) or an error row."""
    try:
        from .io.loader import load_file
        m = load_file(asf, amc)
        return {"ok": True, "file": amc, "asf": asf, "joints": list(m.skeleton.joint_names), "fps": m.fps,
                "frames": m.n_frames, "positions": m.global_positions(metres=True).astype("float32")}
    except Exception as exc:  # noqa: BLE001
        return {"ok": False, "file": amc, "asf": asf, "error": str(exc).split("\n")[0] or type(exc).__name__}


def summary_task(feat, r0, r1, c0, c1, threshold):
    from .analysis.graph import block_summary
    return block_summary(feat, r0, r1, c0, c1, threshold)


# ------------------------------------------------------------------------------------------
# engines
# ------------------------------------------------------------------------------------------
class Engine:
    """A thin layer over a Dask client (or a process pool when dask is absent, or in-process
    'sync'): submit(fn, *args) -> future; as_completed(futures); scatter(obj)."""

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        self.kind = None
        self.client = self.cluster = self.pool = None
        n = workers or min(4, os.cpu_count() or 1)
        if scheduler == "sync":
            self.kind = "sync"
            return
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            if scheduler:
                raise BatchError("--scheduler needs dask: pip install \"dask[distributed]\"") from None
            from concurrent.futures import ProcessPoolExecutor
            sys.stderr.write("note: dask is not installed; using a local process pool\n")
            self.pool = ProcessPoolExecutor(max_workers=n)
            self.kind = "pool"
            return
        import logging
        if scheduler:
            try:
                self.client = Client(scheduler, timeout="10s")
            except Exception as exc:  # noqa: BLE001
                raise BatchError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
            self.kind = "dask"
        else:
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                        silence_logs=logging.ERROR, env=dict(ONE_THREAD_ENV))
            self.client = Client(self.cluster)
            self.kind = "dask-local"
        self.n_workers = len(self.client.scheduler_info().get("workers", {})) or n

    def scatter(self, obj):
        if self.client is not None:
            return self.client.scatter(obj, broadcast=True)
        return obj

    def submit(self, fn, *args):
        if self.client is not None:
            return self.client.submit(fn, *args, pure=False)
        if self.pool is not None:
            return self.pool.submit(fn, *args)
        return _Done(fn, args)

    def as_completed(self, futures):
        if self.client is not None:
            from dask.distributed import as_completed
            return as_completed(futures)
        if self.pool is not None:
            from concurrent.futures import as_completed
            return as_completed(futures)
        return iter(futures)

    def close(self):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self.pool is not None:
            self.pool.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class _Done:
    def __init__(self, fn, args):
        self._r = fn(*args)

    def result(self):
        return self._r


class Progress:
    """Progress on stderr: a bar redrawn in place on a terminal; elsewhere (a log file, a
    pipe, a cluster job) one line every ``every`` seconds and a last one at the end."""

    def __init__(self, total: int, label: str, stream=None, enabled: bool = True, every: float = 5.0):
        self.total, self.label, self.n, self.failed = max(1, total), label, 0, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.every = every
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._last = -math.inf
        self._draw()

    def step(self, ok: bool = True, what: str = ""):
        self.n += 1
        self.failed += 0 if ok else 1
        self._draw(what)

    def _draw(self, what: str = "", final: bool = False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if not self.tty and not final and now - self._last < self.every:
            return
        self._last = now
        w = 30
        done = int(w * self.n / self.total)
        fail = f", {self.failed} failed" if self.failed else ""
        line = f"{self.label} [{'#' * done}{'.' * (w - done)}] {self.n}/{self.total}{fail} {now - self.t0:5.1f}s"
        self.stream.write(f"\r{line} {what[-40:]:40s}" if self.tty else line + "\n")
        self.stream.flush()

    def close(self):
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
        elif self.enabled:
            self._draw(final=True)


# ------------------------------------------------------------------------------------------
# the batch
# ------------------------------------------------------------------------------------------
def run_files(engine: Engine, task: str, pairs, progress: bool = True) -> list[dict]:
    futs = [engine.submit(file_task, task, asf, amc) for asf, amc in pairs]
    bar = Progress(len(futs), task, enabled=progress)
    rows = []
    for f in engine.as_completed(futs):
        try:
            r = f.result()
        except Exception as exc:  # noqa: BLE001 - a worker died: still a row
            r = {"file": "?", "ok": False, "error": f"worker failure: {exc}"}
        rows.append(r)
        bar.step(r.get("ok", False), Path(r.get("file", "")).name)
    bar.close()
    order = {amc: k for k, (_, amc) in enumerate(pairs)}
    rows.sort(key=lambda r: order.get(r.get("file"), 1 << 30))
    return rows


def graph_distances(engine: Engine, pairs, threshold: float | None = None, block: int = 2048,
                    samples: int | None = None, progress: bool = True) -> tuple[list[dict], list[dict], dict]:
    """All-pairs distances as blocked tasks: (pair rows, file error rows, stats)."""
    import numpy as np
    from .analysis import graph as mg
    threshold = mg.DEFAULT_THRESHOLD if threshold is None else threshold
    samples = samples or mg.DEFAULT_SAMPLES
    t0 = time.perf_counter()
    futs = [engine.submit(features_task, asf, amc) for asf, amc in pairs]
    bar = Progress(len(futs), "load", enabled=progress)
    loaded, errors = {}, []
    for f in engine.as_completed(futs):
        r = f.result()
        bar.step(r["ok"], Path(r["file"]).name)
        if r["ok"]:
            loaded[r["file"]] = r
        else:
            errors.append({"file": r["file"], "asf": r["asf"], "ok": False, "error": r["error"]})
    bar.close()
    # group by the set of weighted joints (clouds must correspond point by point) and fps
    groups: dict = {}
    for _, amc in pairs:
        r = loaded.get(amc)
        if r is None:
            continue
        key = (tuple(n for n in r["joints"] if n not in mg.LOW_WEIGHT), round(r["fps"], 6))
        groups.setdefault(key, []).append(r)
    rows, stats = [], {"frames": 0, "blocks": 0, "groups": len(groups)}
    for (jn, fps), members in groups.items():
        window = mg.window_frames(fps)
        parts, names = [], []
        for k, r in enumerate(members):
            idx = [r["joints"].index(n) for n in jn]
            parts.append(mg.cloud_features(r["positions"][:, idx], window, samples, np.ones(len(idx)), k))
            names.append(r["file"])
        short = [r for r, p in zip(members, parts) if p.n == 0]
        for r in short:
            errors.append({"file": r["file"], "asf": r["asf"], "ok": False,
                           "error": f"shorter than the {window}-frame window"})
        if all(p.n == 0 for p in parts):
            continue
        feat = mg.concat_features(parts)
        stats["frames"] += feat.n
        fut = engine.scatter(feat)
        rngs = mg.block_ranges(feat.n, block)
        jobs = [engine.submit(summary_task, fut, r0, r1, c0, c1, threshold)
                for bi, (r0, r1) in enumerate(rngs) for (c0, c1) in rngs[bi:]]
        stats["blocks"] += len(jobs)
        bar = Progress(len(jobs), "distance blocks", enabled=progress)
        best: dict = {}
        for f in engine.as_completed(jobs):
            for s in f.result():
                a, b, fa, fb = s["a"], s["b"], s["fa"], s["fb"]
                if a > b:
                    a, b, fa, fb = b, a, fb, fa
                cur = best.get((a, b))
                if cur is None:
                    best[(a, b)] = {"min": s["min"], "fa": fa, "fb": fb, "candidates": s["candidates"]}
                else:
                    cur["candidates"] += s["candidates"]
                    if s["min"] < cur["min"]:
                        cur.update(min=s["min"], fa=fa, fb=fb)
            bar.step(True)
        bar.close()
        for (a, b), v in sorted(best.items()):
            ra, rb = members[a], members[b]
            rows.append({"file_a": ra["file"], "file_b": rb["file"], "frames_a": ra["frames"], "frames_b": rb["frames"],
                         "min_distance_m": (round(v["min"], 6) if math.isfinite(v["min"]) else None),
                         "frame_a": v["fa"], "frame_b": v["fb"], "candidates": v["candidates"],
                         "threshold_m": threshold, "ok": True, "error": ""})
    stats["seconds"] = round(time.perf_counter() - t0, 3)
    return rows, errors, stats


def check_output(out: str) -> None:
    """Before any work: RESULTS a .csv or .parquet file (with pyarrow for the latter) that can
    be written in a folder that exists (a batch's results are not lost at its end)."""
    out_p = Path(out)
    kind = out_p.suffix.lower()
    if kind not in (".csv", ".parquet"):
        raise BatchError(f"{out}: RESULTS must end in .csv or .parquet")
    if kind == ".parquet":
        try:
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise BatchError("writing Parquet needs pyarrow (pip install pyarrow), or give a .csv output") from None
    folder = out_p.parent if str(out_p.parent) else Path(".")
    if not folder.is_dir():
        raise BatchError(f"{out}: the folder {folder} does not exist")
    if out_p.is_dir():
        raise BatchError(f"{out}: is a folder, not a file")
    try:  # (a file of our own beside it: nothing of the user's is touched)
        tempfile.NamedTemporaryFile(dir=folder, prefix=f".{out_p.name}.", suffix=".probe").close()
    except OSError as exc:
        raise BatchError(f"{out}: cannot be written ({exc.strerror or exc})") from None


def write_table(rows: list[dict], out: str, task: str | None = None) -> None:
    cols: list[str] = list(COLUMNS.get(task, []))
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    out_p = Path(out)
    if out.lower().endswith(".parquet"):
        import pyarrow as pa
        import pyarrow.parquet as pq
        from .io.errors import display
        table = pa.table({c: [display(v) if isinstance(v, str) else v for v in (_cell(r.get(c)) for r in rows)]
                          for c in cols})
        pq.write_table(table, out)
        return
    tmp = out_p.with_name(out_p.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8", errors="surrogateescape") as fh:  # file names as on disk
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({c: _cell(r.get(c)) for c in cols})
    os.replace(tmp, out_p)


def _cell(v):
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return v


MAX_WORKERS = 256


def _check_numbers(workers, threshold) -> None:
    from .io.limits import MAX_METRES
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise BatchError(f"--workers must lie in 1..{MAX_WORKERS}, found {workers}")
    if threshold is not None and not (math.isfinite(threshold) and 0 < threshold <= MAX_METRES):
        raise BatchError(f"--threshold must lie in (0, {MAX_METRES:g}] metres, found {threshold:g}")


def run_batch(root, task: str, out: str | None = None, scheduler: str | None = None, workers: int | None = None,
              progress: bool = True, threshold: float | None = None, block: int = 2048) -> dict:
    """Run a batch and (when ``out``) write the table; returns {"rows", "errors", "stats"}."""
    if task not in TASKS:
        raise BatchError(f"unknown task {task!r} (expected one of {', '.join(TASKS)})")
    _check_numbers(workers, threshold)
    if out:
        check_output(out)
    pairs, errors = find_pairs(root)
    t0 = time.perf_counter()
    with Engine(scheduler, workers) as eng:
        stats = {"engine": eng.kind, "workers": getattr(eng, "n_workers", 1), "files": len(pairs) + len(errors),
                 "read": len(pairs)}  # (the others could not be paired: the progress counts the read ones)
        if task == "graph-distances":
            rows, errs, st = graph_distances(eng, pairs, threshold, block, progress=progress)
            errors = errors + errs
            stats.update(st)
            table = rows + errors
        else:
            rows = run_files(eng, task, pairs, progress)
            errors = errors + [r for r in rows if not r.get("ok")]
            table = rows + [e for e in errors if e not in rows]
    for r in table:
        for k in ("file", "asf", "file_a", "file_b"):
            if r.get(k):
                r[k] = _rel(r[k], root)
    stats["seconds"] = round(time.perf_counter() - t0, 3)
    if out:
        write_table(table, out, task)
    return {"rows": table, "errors": errors, "stats": stats}


def batch_cli(args) -> int:
    """``mocapviewer batch DIR --task T --out RESULTS [--scheduler ADDR|sync] [--workers N]``."""
    try:
        res = run_batch(args.dir, args.task, args.out, getattr(args, "scheduler", None),
                        getattr(args, "workers", None), threshold=getattr(args, "threshold", None))
    except BatchError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - a bug: one line, never a traceback
        sys.stderr.write(f"error: internal error: {type(exc).__name__}: {exc}\n")
        if os.environ.get("MOCAPVIEWER_DEBUG"):
            traceback.print_exc()
        return 2
    st, errs = res["stats"], res["errors"]
    n = st["files"]
    unpaired = f" ({n - st['read']} not read: see below)" if n > st.get("read", n) else ""
    sys.stderr.write(f"{args.task}: {n} files{unpaired}, {len(errs)} failed, {len(res['rows'])} rows -> {args.out} "
                     f"({st['seconds']:.1f} s on {st['engine']} with {st['workers']} workers)\n")
    for e in errs[:20]:
        sys.stderr.write(f"  {e.get('file')}: {e.get('error')}\n")
    if len(errs) > 20:
        sys.stderr.write(f"  ... {len(errs) - 20} more (see the table)\n")
    return 1 if errs else 0
