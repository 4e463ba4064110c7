"""Image tests: real motions rendered offscreen (EGL, no X server) compared with reference PNGs.

On a mismatch the rendered image is kept beside the reference as ``NAME.actual.png``.
Regenerate the references (and LOOK at them) with ``MOCAPVIEWER_UPDATE_REFERENCES=1``.
"""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from conftest import ASSETS, ROOT

REF = ROOT / "tests" / "reference"
SIZE = (320, 180)
UPDATE = os.environ.get("MOCAPVIEWER_UPDATE_REFERENCES") == "1"

CASES = {
    # name: (pairs, frame, camera)
    "walk_07_01_f60_follow": ([("07.asf", "07_01.amc")], 60, "follow"),
    "two_walks_f100_side": ([("07.asf", "07_01.amc"), ("07.asf", "07_02.amc")], 100, "side"),
    "run_09_01_f30_front": ([("09.asf", "09_01.amc")], 30, "front"),
    "jump_137_16_f200_top": ([("137.asf", "137_16.amc")], 200, "top"),
}


class GLThread:
    """The EGL context lives in its own thread: once a thread has used EGL, glvnd refuses to
    make a GLX context current on it (X error BadAccess), which would kill the GUI tests that
    run later in the same process."""

    def __init__(self):
        from concurrent.futures import ThreadPoolExecutor
        from mocapviewer.app.render import OffscreenRenderer
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="egl")
        self.off = self.pool.submit(OffscreenRenderer, SIZE).result()

    def call(self, fn, *args):
        return self.pool.submit(fn, self.off, *args).result()

    def close(self):
        self.pool.submit(self.off.release).result()
        self.pool.shutdown()


@pytest.fixture(scope="module")
def offscreen():
    gl = GLThread()
    yield gl
    gl.close()


def _render(off, pairs, frame, camera):
    from mocapviewer.app.render import build_store, render_store_frame
    from mocapviewer.app.scene import ArrayCache
    store = build_store([(ASSETS / a, ASSETS / m) for a, m in pairs])
    first = next(iter(store.motions.values())).motion
    return render_store_frame(off, store, ArrayCache(), frame / first.fps, camera)


def render_case(gl, pairs, frame, camera):
    return gl.call(_render, pairs, frame, camera)


def compare(img: np.ndarray, name: str, mean_tol=1.0, frac_tol=0.004):
    ref_path = REF / f"{name}.png"
    actual = REF / f"{name}.actual.png"
    if UPDATE or not ref_path.exists():
        if not UPDATE:
            Image.fromarray(img).save(actual)
            pytest.fail(f"no reference {ref_path.name}; the rendering is in {actual.name} (set "
                        "MOCAPVIEWER_UPDATE_REFERENCES=1 to accept it after looking at it)")
        REF.mkdir(parents=True, exist_ok=True)
        Image.fromarray(img).save(ref_path, optimize=True)
        return
    ref = np.asarray(Image.open(ref_path).convert("RGB"))
    ok = ref.shape == img.shape
    if ok:
        diff = np.abs(ref.astype(np.int16) - img.astype(np.int16)).max(axis=2)
        mean = float(diff.mean())
        frac = float((diff > 24).mean())
        ok = mean <= mean_tol and frac <= frac_tol
    if not ok:
        Image.fromarray(img).save(actual)
        pytest.fail(f"{name}: rendering differs from the reference (kept in {actual})"
                    + (f": mean diff {mean:.2f}, {100 * frac:.2f}% pixels off" if ref.shape == img.shape else
                       f": shape {img.shape} vs {ref.shape}"))
    if actual.exists():
        actual.unlink()


def character_pixels(img, color):
    """How many pixels are close to a character colour (lit: anywhere between 0.5x and 1.4x)."""
    c = np.asarray(color) * 255
    f = img.astype(np.float64)
    ratio = f / np.maximum(c, 1)
    hue_ok = np.abs(ratio - ratio.mean(axis=2, keepdims=True)).max(axis=2) < 0.12
    return int((hue_ok & (ratio.mean(axis=2) > 0.45)).sum())


@pytest.mark.parametrize("name", sorted(CASES))
def test_render_matches_reference(offscreen, name):
    pairs, frame, camera = CASES[name]
    img = render_case(offscreen, pairs, frame, camera)
    assert img.shape == (SIZE[1], SIZE[0], 3)
    from mocapviewer.store import PALETTE
    assert character_pixels(img, PALETTE[0]) > 150  # the character is on screen, not only the grid
    compare(img, name)


def test_render_is_deterministic_and_frame_dependent(offscreen):
    pairs = [("07.asf", "07_01.amc")]
    a = render_case(offscreen, pairs, 60, "front")
    b = render_case(offscreen, pairs, 60, "front")
    c = render_case(offscreen, pairs, 200, "front")
    assert np.array_equal(a, b)
    d = np.abs(a.astype(int) - c.astype(int)).max(axis=2)
    assert (d > 24).mean() > 0.005  # another pose is another picture: the comparison can fail


def test_two_characters_have_their_colours(offscreen):
    from mocapviewer.store import PALETTE
    img = render_case(offscreen, [("07.asf", "07_01.amc"), ("07.asf", "07_02.amc")], 100, "side")
    assert character_pixels(img, PALETTE[0]) > 100
    assert character_pixels(img, PALETTE[1]) > 100


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "mocapviewer.cli", *args], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "DISPLAY": ""})


def test_render_cli_png_without_display(tmp_path):
    out = tmp_path / "shot.png"
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--frame", "60", "--out", str(out),
                "--size", "320x180", "--camera", "follow")
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (180, 320, 3)
    # the CLI and the library render the same picture
    ref = np.asarray(Image.open(REF / "walk_07_01_f60_follow.png").convert("RGB"))
    assert np.abs(img.astype(int) - ref.astype(int)).mean() < 1.0


def test_render_cli_writes_its_png_as_every_save(tmp_path):
    """Atomically, a read-only file kept, a failure said as the other saves say it."""
    ro = tmp_path / "ro.png"
    ro.write_bytes(b"kept")
    ro.chmod(0o444)
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--frame", "3", "--out", str(ro),
                "--size", "64x64")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "read-only" in r.stderr and ro.read_bytes() == b"kept"
    (tmp_path / "dir.png").mkdir()
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--frame", "3", "--out",
                str(tmp_path / "dir.png"), "--size", "64x64")
    assert r.returncode == 2 and f"{tmp_path / 'dir.png'}: cannot write: it is a directory" in r.stderr, r.stderr
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_render_cli_clip_mp4_and_png_sequence(tmp_path):
    mp4 = tmp_path / "clip.mp4"
    r = run_cli("render", str(ASSETS / "07_01.amc"), "--frames", "0:23", "--out", str(mp4), "--size", "160x90",
                "--fps", "30", "--camera", "side")
    assert r.returncode == 0, r.stderr
    assert mp4.stat().st_size > 1000
    import imageio_ffmpeg
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    n = sum(1 for _ in reader)
    assert meta["size"] == (160, 90)
    assert n == 6  # frames 0..23 at 120 fps = 0.19 s -> 6 frames at 30 fps
    seq = tmp_path / "seq" / "f_%03d.png"
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--frames", "10:14", "--out", str(seq),
                "--size", "160x90")
    assert r.returncode == 0, r.stderr
    files = sorted((tmp_path / "seq").glob("f_*.png"))
    assert len(files) == 5


@pytest.mark.parametrize("args,msg", [
    (["--frame", "5000"], "outside"),
    (["--frame", "1", "--size", "12x"], "WIDTHxHEIGHT"),
    (["--frames", "30:10"], "reversed"),
    (["--frame", "1", "--frames", "1:2"], "not both"),
])
def test_render_cli_errors(tmp_path, args, msg):
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--out", str(tmp_path / "x.png"), *args)
    assert r.returncode != 0
    assert msg in r.stderr
    assert "Traceback" not in r.stderr


def test_clip_times():
    from mocapviewer.app.render import clip_times
    t = clip_times(0, 119, 120.0, None)
    assert len(t) == 120 and t[-1] == pytest.approx(119 / 120)
    t = clip_times(0, 120, 120.0, 30.0)
    assert len(t) == 31 and t[1] == pytest.approx(1 / 30)


def test_render_cli_frame_past_the_shorter_motion(tmp_path):
    """With several motions the timeline is the longest one; the shorter holds its last frame."""
    out = tmp_path / "late.png"
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), str(ASSETS / "07.asf"),
                str(ASSETS / "07_02.amc"), "--frame", "350", "--out", str(out), "--size", "160x90")
    assert r.returncode == 0, r.stderr
    assert out.exists()
    r = run_cli("render", str(ASSETS / "07.asf"), str(ASSETS / "07_01.amc"), "--frame", "1", "--fps", "0",
                "--out", str(out))
    assert r.returncode == 2 and "--fps: a frame rate must lie in 1..10000 fps" in r.stderr  # as info's --fps
