"""Batch processing: pairing, per-file errors that never abort, the results table, the
all-pairs graph distances as blocked tasks, and a local multi-process Dask cluster."""
from __future__ import annotations

import csv
import importlib.util
import shutil

import numpy as np
import pytest

from mocapviewer import batch
from mocapviewer.analysis import graph as mg
from mocapviewer.io.loader import load

from conftest import ASSETS, DATA

HAVE_DASK = importlib.util.find_spec("distributed") is not None


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    root = tmp_path_factory.mktemp("db")
    (root / "07").mkdir()
    (root / "35").mkdir()
    (root / "hdm").mkdir()
    (root / "lonely").mkdir()
    (root / "two").mkdir()
    for f in ("07.asf", "07_01.amc", "07_02.amc"):
        shutil.copy(ASSETS / f, root / "07" / f)
    for f in ("35.asf", "35_01.amc"):
        shutil.copy(DATA / f, root / "35" / f)
    shutil.copy(DATA / "HDM_mm.asf", root / "hdm" / "HDM_mm.asf")
    shutil.copy(DATA / "HDM_mm_sneak2StepsLStart_011_120.amc", root / "hdm" / "HDM_mm_sneak2StepsLStart_011_120.amc")
    text = (ASSETS / "07_01.amc").read_text()
    (root / "07" / "07_99.amc").write_text(text[: len(text) // 3] + "\nlfemur abc def\n")  # broken
    (root / "lonely" / "x_01.amc").write_text(text[:2000])  # no ASF
    shutil.copy(ASSETS / "07.asf", root / "two" / "a.asf")
    shutil.copy(ASSETS / "09.asf", root / "two" / "b.asf")
    shutil.copy(ASSETS / "09_01.amc", root / "two" / "c_01.amc")  # two ASFs, none named c.asf
    return root


def test_find_pairs(db):
    pairs, errors = batch.find_pairs(db)
    got = {p[1].split("/")[-1]: p[0].split("/")[-1] for p in pairs}
    assert got == {"07_01.amc": "07.asf", "07_02.amc": "07.asf", "07_99.amc": "07.asf", "35_01.amc": "35.asf",
                   "HDM_mm_sneak2StepsLStart_011_120.amc": "HDM_mm.asf"}
    why = {e["file"].split("/")[-1]: e["error"] for e in errors}
    assert why["x_01.amc"] == "no ASF beside it"
    assert "2 ASFs" in why["c_01.amc"]
    with pytest.raises(batch.BatchError):
        batch.find_pairs(db / "nope")


def test_info_collects_errors_and_never_aborts(db):
    res = batch.run_batch(db, "info", scheduler="sync", progress=False)
    rows = {r["file"]: r for r in res["rows"]}
    assert len(rows) == 7
    m = load(db / "07" / "07.asf", db / "07" / "07_02.amc")
    assert rows["07/07_02.amc"]["ok"] and rows["07/07_02.amc"]["frames"] == m.n_frames
    assert rows["35/35_01.amc"]["ok"] and rows["hdm/HDM_mm_sneak2StepsLStart_011_120.amc"]["ok"]
    bad = rows["07/07_99.amc"]
    assert not bad["ok"] and bad["error"]
    assert "07_99.amc" in bad["error"] or "line" in bad["error"].lower()
    assert not rows["lonely/x_01.amc"]["ok"]
    assert len(res["errors"]) == 3


def test_cli_writes_the_table_and_a_progress_bar(db, tmp_path, capsys):
    from mocapviewer.cli import main
    out = tmp_path / "info.csv"
    rc = main(["batch", str(db), "--task", "info", "--out", str(out), "--scheduler", "sync"])
    assert rc == 1  # some files failed, the table is still complete
    err = capsys.readouterr().err
    # the progress counts the 5 files read; the summary says the other 2 (no ASF beside them) were not
    assert "[" in err and "5/5" in err and "7 files (2 not read: see below), 3 failed" in err
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 7
    assert {r["ok"] for r in rows} == {"True", "False"}
    assert main(["batch", str(db / "nope"), "--task", "info", "--out", str(out), "--scheduler", "sync"]) == 2


def test_parquet_needs_pyarrow(db, tmp_path):
    if importlib.util.find_spec("pyarrow") is not None:
        res = batch.run_batch(db / "35", "info", str(tmp_path / "t.parquet"), scheduler="sync", progress=False)
        assert (tmp_path / "t.parquet").exists() and res["rows"]
    else:
        with pytest.raises(batch.BatchError, match="pyarrow"):
            batch.run_batch(db / "35", "info", str(tmp_path / "t.parquet"), scheduler="sync", progress=False)


def test_footplants_and_period_tasks_use_the_console(db):
    res = batch.run_batch(db / "07", "footplants", scheduler="sync", progress=False)
    rows = {r["file"]: r for r in res["rows"]}
    ok = rows["07_01.amc"]
    assert ok["ok"], ok
    assert ok["left_heel"] >= 1 and ok["right_heel"] >= 1 and '"left_heel"' in ok["result"]
    assert not rows["07_99.amc"]["ok"]
    res = batch.run_batch(db / "07", "period", scheduler="sync", progress=False)
    rows = {r["file"]: r for r in res["rows"]}
    assert rows["07_01.amc"]["ok"], rows["07_01.amc"]
    assert not rows["07_99.amc"]["ok"]


def _direct_min(db, a, b, window=40):
    ma, mb = load(db / "07" / "07.asf", db / "07" / a), load(db / "07" / "07.asf", db / "07" / b)
    names = ma.skeleton.joint_names
    keep = [i for i, n in enumerate(names) if n not in mg.LOW_WEIGHT]
    fa = mg.cloud_features(ma.global_positions(metres=True)[:, keep], window, 10, np.ones(len(keep)))
    fb = mg.cloud_features(mb.global_positions(metres=True)[:, keep], window, 10, np.ones(len(keep)))
    D = mg.block_distance(fa, slice(None), fb, slice(None))
    return float(D.min())


def test_graph_distances_blocks_match_a_direct_computation(db):
    res = batch.run_batch(db / "07", "graph-distances", scheduler="sync", progress=False, block=150)
    pairs = {(r["file_a"], r["file_b"]): r for r in res["rows"] if "file_a" in r}
    assert set(pairs) == {("07_01.amc", "07_01.amc"), ("07_01.amc", "07_02.amc"), ("07_02.amc", "07_02.amc")}
    r = pairs[("07_01.amc", "07_02.amc")]
    assert r["min_distance_m"] == pytest.approx(_direct_min(db, "07_01.amc", "07_02.amc"), abs=1e-5)
    assert r["candidates"] > 0
    assert res["stats"]["blocks"] == 15  # 731 frames in blocks of 150 -> 5 x 6 / 2
    assert any(e["file"].endswith("07_99.amc") for e in res["errors"])
    # the same with one block
    one = batch.run_batch(db / "07", "graph-distances", scheduler="sync", progress=False, block=100000)
    p1 = {(r["file_a"], r["file_b"]): r for r in one["rows"] if "file_a" in r}
    for k, v in pairs.items():
        assert p1[k]["min_distance_m"] == pytest.approx(v["min_distance_m"], abs=1e-6)
        assert p1[k]["candidates"] == v["candidates"]


@pytest.mark.skipif(not HAVE_DASK, reason="dask.distributed is not installed")
def test_local_multiprocess_dask_cluster(db, tmp_path):
    out = tmp_path / "g.csv"
    res = batch.run_batch(db / "07", "graph-distances", str(out), scheduler=None, workers=2, progress=False,
                          block=200)
    assert res["stats"]["engine"] == "dask-local" and res["stats"]["workers"] == 2
    ref = batch.run_batch(db / "07", "graph-distances", scheduler="sync", progress=False, block=200)
    key = lambda rows: sorted((r.get("file_a", r.get("file")), r.get("file_b", ""), r.get("min_distance_m"),
                               r.get("candidates")) for r in rows)
    assert key(res["rows"]) == key(ref["rows"])
    assert len(list(csv.DictReader(out.open()))) == len(res["rows"])


def test_progress_is_a_bar_on_a_terminal_and_a_line_every_few_seconds_elsewhere():
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    log = io.StringIO()
    bar = batch.Progress(50, "info", stream=log, every=3600.0)
    for k in range(50):
        bar.step(k != 7, f"f{k}.amc")
    bar.close()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 2  # the start and the end, nothing per file
    assert lines[-1].startswith("info [") and "50/50, 1 failed" in lines[-1]
    log = io.StringIO()
    bar = batch.Progress(3, "info", stream=log, every=0.0)
    for _ in range(3):
        bar.step()
    bar.close()
    assert len(log.getvalue().splitlines()) == 5  # every step once the interval has passed, and the end
    tty = Tty()
    bar = batch.Progress(3, "info", stream=tty)
    for _ in range(3):
        bar.step()
    bar.close()
    assert tty.getvalue().count("\r") == 4 and tty.getvalue().endswith("\n")


def _start(argv, cwd, env):
    import subprocess
    return subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


@pytest.mark.skipif(not HAVE_DASK or not shutil.which("dask"), reason="dask.distributed is not installed")
def test_a_real_scheduler_and_worker_started_elsewhere(db, tmp_path, monkeypatch):
    """``--scheduler tcp://...`` with a ``dask scheduler`` and a ``dask worker`` process started
    in another working directory (127.0.0.1 only): the client gives the folder relative to its
    own working directory, and every file still opens on the worker."""
    import json
    import os
    import subprocess
    import time
    from pathlib import Path

    from distributed import Client

    from mocapviewer.cli import main
    env = {**os.environ, "PYTHONPATH": str(Path(batch.__file__).resolve().parent.parent)}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    sched_file = tmp_path / "scheduler.json"
    procs = [_start(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(sched_file)], elsewhere, env)]
    try:
        t0 = time.monotonic()
        address = None
        while address is None and time.monotonic() - t0 < 60:  # the file appears before it is written
            assert procs[0].poll() is None, procs[0].stderr.read().decode()[-500:]
            try:
                address = json.loads(sched_file.read_text())["address"]
            except (FileNotFoundError, ValueError, KeyError):
                time.sleep(0.1)
        assert address, "the dask scheduler wrote no address in 60 s"
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(_start(["dask", "worker", "--scheduler-file", str(sched_file), "--host", "127.0.0.1",
                             "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--death-timeout", "60"],
                            elsewhere, env))
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(1, timeout=90)
        monkeypatch.chdir(db.parent)
        out = tmp_path / "info.csv"
        rc = main(["batch", db.name + "/07", "--task", "info", "--out", str(out), "--scheduler", address])
        assert rc == 1  # 07_99.amc is broken on purpose; the others open on the worker
        rows = {r["file"]: r for r in csv.DictReader(out.open())}
        assert rows["07_01.amc"]["ok"] == "True" and rows["07_02.amc"]["ok"] == "True", rows
        assert "cannot open" not in rows["07_99.amc"]["error"]
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_results_are_checked_before_any_work(db, tmp_path, monkeypatch):
    """A RESULTS the batch cannot write is said before the first file is read (the whole run
    was done and then lost: no pyarrow, a folder, an unknown suffix; a missing folder was made)."""
    monkeypatch.setattr(batch, "find_pairs", lambda root: pytest.fail("the batch ran"))
    (tmp_path / "d.csv").mkdir()
    for out, why in ((tmp_path / "r.xlsx", "must end in .csv or .parquet"), (tmp_path / "nope" / "r.csv", "does not exist"),
                     (tmp_path / "d.csv", "is a folder")):
        with pytest.raises(batch.BatchError, match=why):
            batch.run_batch(db, "info", out=str(out), scheduler="sync", progress=False)
    assert not (tmp_path / "nope").exists()


def test_a_task_writes_the_same_columns_when_every_file_fails(tmp_path):
    (tmp_path / "07.asf").write_text((ASSETS / "07.asf").read_text())
    (tmp_path / "07_51.amc").write_text((ASSETS / "07_01.amc").read_text().replace("lfemur", "lfemur nan", 1))
    for task in ("info", "footplants", "period"):
        out = tmp_path / f"{task}.csv"
        res = batch.run_batch(tmp_path, task, out=str(out), scheduler="sync", progress=False)
        assert len(res["errors"]) == 1
        with open(out, newline="") as fh:
            assert next(csv.reader(fh)) == batch.COLUMNS[task]


def test_hdm05_takes_find_their_asf_among_others(tmp_path):
    """HDM05 names its takes after the subject HDM_mm (HDM_mm_sneak..._011_120.amc): beside
    another ASF the take once found none (only NAME.asf and the part before the first
    underscore, HDM.asf, were tried)."""
    for f in ("HDM_mm.asf", "HDM_mm_sneak2StepsLStart_011_120.amc"):
        shutil.copy(DATA / f, tmp_path / f)
    shutil.copy(ASSETS / "07.asf", tmp_path / "07.asf")
    pairs, errors = batch.find_pairs(tmp_path)
    assert not errors and [p[0].split("/")[-1] for p in pairs] == ["HDM_mm.asf"]


def test_a_take_does_not_take_another_amc_s_own_asf(tmp_path):
    """07_01_edited.amc beside 07.asf, 07_01.asf and 07_01.amc: its ASF is the subject's, not
    07_01.asf, which is 07_01.amc's own (what ``save 07_01.amc`` writes beside it after
    set_units); the longest part of a name before an underscore skips such an ASF."""
    from mocapviewer.io.loader import asf_beside
    for f in ("07.asf", "07_01.amc"):
        shutil.copy(ASSETS / f, tmp_path / f)
    shutil.copy(ASSETS / "07.asf", tmp_path / "07_01.asf")
    shutil.copy(ASSETS / "07_01.amc", tmp_path / "07_01_edited.amc")
    assert asf_beside(str(tmp_path / "07_01_edited.amc"))[0] == str(tmp_path / "07.asf")
    assert asf_beside(str(tmp_path / "07_01.amc"))[0] == str(tmp_path / "07_01.asf")  # (its own)
