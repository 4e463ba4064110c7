"""Viewer speed: CPU time per displayed frame and offscreen fps, for 1, 10 and 20 characters of 07_01.

    python benchmarks/bench_viewer.py [--frames 300] [--size 1280x720] [--app]   (--app: under Xvfb)

Figures:
  prep      CPU time to go from the store to the per-frame instance arrays (pick the frame of
            every character, add offsets and colours): the app's own Python work per frame.
  submit    CPU time of the whole SceneRenderer.render call (prep + uploads + draw calls), i.e.
            what the app spends per frame including moderngl's calls into the driver, without
            waiting for the GPU (llvmpipe renders in its own threads).
  fps       frames per second offscreen at SIZE with a glFinish per frame (EGL, llvmpipe here).
"""
from __future__ import annotations

import argparse
from dataclasses import replace
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--app", action="store_true", help="also measure the real app (needs $DISPLAY, e.g. Xvfb)")
    a = ap.parse_args()
    from mocapviewer.app.render import OffscreenRenderer, parse_size
    from mocapviewer.app.scene import ArrayCache, Camera, characters_from_store, gather_instances, scene_bounds
    from mocapviewer.io.loader import load
    from mocapviewer.store import MotionStore

    size = parse_size(a.size)
    base = load(ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc")
    off = OffscreenRenderer(size)
    print(f"renderer: {off.ctx.info['GL_RENDERER']}, {size[0]}x{size[1]}, {a.frames} frames per figure")
    print(f"{'chars':>5} {'precompute ms':>14} {'prep ms/frame':>14} {'submit ms/frame':>16} {'fps':>7}")
    for n in (1, 10, 20):
        store = MotionStore()
        for k in range(n):
            m = load(ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc")  # n distinct Motion objects
            e = store.add_motion(m, f"07_01_{k}.amc")
            store.replace(e.name, display=replace(e.display, offset=(1.2 * (k % 5), 0.0, -1.5 * (k // 5))))
        cache = ArrayCache()
        t0 = time.perf_counter()
        for e in store.motions.values():
            cache.get(e.motion).bone_mats  # (the whole clip: what precompute names)
        pre = (time.perf_counter() - t0) * 1000 / n
        fps = base.fps
        cam = Camera()
        chars = characters_from_store(store, cache, 0.0)
        cam.frame_box(*scene_bounds(chars, whole_clip=True), size[0] / size[1])
        # prep: store -> instance arrays
        t0 = time.process_time()
        for i in range(a.frames):
            store.transport["time"] = (i % base.n_frames) / fps
            gather_instances(characters_from_store(store, cache))
        prep = (time.process_time() - t0) * 1000 / a.frames
        # submit: the whole render call, CPU only (no wait for the GPU)
        off.fbo.use()
        off.scene.render(cam, size, chars)
        off.ctx.finish()
        cpu = 0.0
        for i in range(a.frames):
            store.transport["time"] = (i % base.n_frames) / fps
            c0 = time.thread_time()
            off.scene.render(cam, size, characters_from_store(store, cache))
            cpu += time.thread_time() - c0
            off.ctx.finish()
        submit = cpu * 1000 / a.frames
        # fps with a finish per frame
        t0 = time.perf_counter()
        for i in range(a.frames):
            store.transport["time"] = (i % base.n_frames) / fps
            off.scene.render(cam, size, characters_from_store(store, cache))
            off.ctx.finish()
        rate = a.frames / (time.perf_counter() - t0)
        print(f"{n:>5} {pre:>14.1f} {prep:>14.3f} {submit:>16.3f} {rate:>7.1f}")
    print("target: the app's own CPU work (prep) < 2 ms per frame for 20 characters; 'submit' adds the\n"
          "driver (llvmpipe shades vertices on the calling thread, so it is GPU work done by the CPU)")
    img = off.render(cam, chars)
    assert img.std() > 1
    off.release()
    if a.app:
        import threading  # the EGL context above lived on this thread: run the app on a fresh one
        th = threading.Thread(target=bench_app, args=(max(60, a.frames // 2),))
        th.start()
        th.join()
    return 0



def bench_app(frames: int = 150) -> None:
    """The real app under $DISPLAY (e.g. Xvfb), playing, for 1, 10, 20 characters."""
    import os
    import tempfile
    os.environ.setdefault("XDG_CONFIG_HOME", tempfile.mkdtemp(prefix="mv_bench_"))
    from imgui_bundle import imgui
    from imgui_bundle.immapp import testing

    from mocapviewer.app.viewer import App
    print(f"\nreal app (1280x800 window, playing, {frames} frames):")
    print(f"{'chars':>5} {'scene prep ms':>14} {'overlays ms':>12} {'scene+driver ms':>16} {'panels ms':>10} "
          f"{'fps':>7}")
    for n in (1, 10, 20):
        pairs = [(ROOT / "assets" / "07.asf", ROOT / "assets" / "07_01.amc")] * n
        app = App(pairs, remote=False, open_panels=False, settings={"window_size": [1280, 800]})
        rec = []

        def test(ctx, app=app, rec=rec, n=n):
            for k, name in enumerate(list(app.store.motions)):
                app.run(f"offset {name} {1.2 * (k % 5)} {-1.5 * (k // 5)}", echo=False)
            app.frame_all()
            app.run("play", echo=False)
            ctx.yield_(10)
            t0 = time.perf_counter()
            for _ in range(frames):
                ctx.yield_()
                rec.append((app.prep_ms, app.overlay_ms, app.cpu_ms, app.cpu_ms_gui))
            rec.append(frames / (time.perf_counter() - t0))
        testing.run(test_function=test, runner_params=app.runner_params(), add_ons_params=app.addons(),
                    run_speed=testing.TestRunSpeed.normal)
        fps = rec.pop()
        arr = np.array(rec)
        med = np.median(arr, axis=0)
        print(f"{n:>5} {med[0]:>14.3f} {med[1]:>12.3f} {med[2]:>16.3f} {med[3]:>10.3f} {fps:>7.1f}")
    print("scene prep: draw list + instance arrays; overlays: root paths and the feature plugins' overlays;\n"
          "scene+driver: the whole 3D draw incl. llvmpipe; panels: the ImGui panels' Python")


if __name__ == "__main__":
    sys.exit(main())
