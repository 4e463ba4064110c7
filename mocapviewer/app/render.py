"""Offscreen rendering through EGL (no window, no X server): ``mocapviewer render``.

The same ``SceneRenderer`` as the GUI draws into a framebuffer of a standalone EGL context.

    mocapviewer render ASF AMC [ASF AMC ...] --frame N --out shot.png [--size 1280x720]
                       [--camera front|side|top|follow]
    mocapviewer render ASF AMC --frames A:B --out clip.mp4 [--fps R]   (or clip_%04d.png / a folder)

Frames are the first motion's (0-based, inclusive); every motion samples the same clock.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .scene import ArrayCache, Camera, SceneRenderer, characters_from_store, scene_bounds


class RenderError(Exception):
    pass


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise RenderError(f"--size expects WIDTHxHEIGHT (e.g. 1280x720), found {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise RenderError(f"--size {text} is outside 16..8192 pixels")
    return w, h


def parse_frames(text: str, n_frames: int) -> tuple[int, int]:
    try:
        a, b = (t.strip() for t in text.split(":"))
        if not all(t == "" or (t.isascii() and t.isdigit()) for t in (a, b)):
            raise ValueError  # int() would take 1_0 and other scripts' digits
        a = int(a) if a else 0
        b = int(b) if b else n_frames - 1
    except ValueError:
        raise RenderError(f"--frames expects A:B (0-based, inclusive), found {text!r}") from None
    if not (0 <= a <= b < n_frames):
        raise RenderError(f"--frames {text} is outside the motion (frames 0..{n_frames - 1}) or reversed")
    return a, b


def standalone_context():
    import moderngl
    try:
        return moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as exc:
        raise RenderError(f"cannot create an EGL OpenGL context ({exc}); install libegl1 and libgl1-mesa-dri") \
            from None


class OffscreenRenderer:
    """An EGL context, a framebuffer of a given size and the scene renderer."""

    def __init__(self, size=(1280, 720), ctx=None, samples: int = 0):
        self._own_ctx = ctx is None
        self.ctx = ctx or standalone_context()
        self.size = (int(size[0]), int(size[1]))
        self.scene = SceneRenderer(self.ctx)
        self.samples = samples
        w, h = self.size
        self.fbo = self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer((w, h), 4)],
                                        depth_attachment=self.ctx.depth_renderbuffer((w, h)))
        self.msaa = None
        if samples:
            self.msaa = self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer((w, h), 4, samples=samples)],
                                             depth_attachment=self.ctx.depth_renderbuffer((w, h), samples=samples))

    def render(self, camera, chars, overlays=()) -> np.ndarray:
        """(h, w, 3) uint8 image, top row first."""
        target = self.msaa or self.fbo
        target.use()
        self.scene.render(camera, self.size, chars, overlays)
        if self.msaa:
            self.ctx.copy_framebuffer(self.fbo, self.msaa)
        w, h = self.size
        data = self.fbo.read(components=3, alignment=1)
        _ = self.ctx.error  # clear a pending GL_INVALID_OPERATION some drivers leave after a read
        return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1].copy()

    def release(self) -> None:
        """Free the framebuffers, and the EGL context when it is ours (a context left current
        on the thread would stop a later GLX window context from becoming current)."""
        for obj in (self.fbo, self.msaa):
            if obj is not None:
                obj.release()
        self.fbo = self.msaa = None
        if self._own_ctx and self.ctx is not None:
            self.ctx.release()
            self.ctx = None


def setup_camera(camera: Camera, mode: str, chars, aspect: float, whole_clip: bool = False) -> None:
    """Place the camera for a view mode: front/side/top frame the characters; follow frames the first one."""
    if mode == "follow":
        camera.set_view("front")
        camera.yaw, camera.pitch = 25.0, 12.0
        if chars:
            c = chars[0]
            p = c.arrays.at(c.frame)[2] + c.offset  # (that frame's joints alone: not the clip's arrays)
            lo, hi = p.min(0), p.max(0)
            lo[1] = 0.0
            camera.frame_box(lo, hi, aspect)
            camera.distance = max(camera.distance, 3.2)
        return
    camera.set_view(mode)
    lo, hi = scene_bounds(chars, whole_clip=whole_clip)
    camera.frame_box(lo, hi, aspect)


def save_png(path, img: np.ndarray) -> None:
    """An image as PNG, atomically (io.atomic: a failure names the file, nothing half written)."""
    import io

    from PIL import Image

    from ..io.atomic import atomic_write_bytes
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    atomic_write_bytes(path, buf.getvalue())


class VideoWriter:
    """mp4 through imageio-ffmpeg, or a PNG sequence (path with %d, or a folder, or .png)."""

    def __init__(self, path: str, size, fps: float):
        self.path = str(path)
        self.size = size
        self.fps = fps
        self.count = 0
        self._gen = None
        low = self.path.lower()
        if low.endswith((".mp4", ".mkv", ".mov", ".avi")):
            try:
                import imageio_ffmpeg
            except ImportError:
                raise RenderError("video export needs imageio-ffmpeg (pip install imageio-ffmpeg)") from None
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
            w, h = size
            self._gen = imageio_ffmpeg.write_frames(self.path, (w, h), fps=fps, codec="libx264",
                                                    pix_fmt_out="yuv420p", macro_block_size=2,
                                                    output_params=["-crf", "20"])
            self._gen.send(None)
            self.pattern = None
        else:
            if "%" in self.path:
                self.pattern = self.path
            elif low.endswith(".png"):
                self.pattern = self.path[:-4] + "_%05d.png"
            else:
                self.pattern = os.path.join(self.path, "frame_%05d.png")
            Path(self.pattern % 0).parent.mkdir(parents=True, exist_ok=True)

    def write(self, img: np.ndarray) -> None:
        if self._gen is not None:
            self._gen.send(np.ascontiguousarray(img))
        else:
            save_png(self.pattern % self.count, img)
        self.count += 1

    def close(self) -> None:
        if self._gen is not None:
            self._gen.close()
            self._gen = None


def clip_times(a: int, b: int, motion_fps: float, out_fps: float | None) -> np.ndarray:
    """Clock times (s) of the frames of [a, b] at the output rate (the motion's rate by default)."""
    if not out_fps or abs(out_fps - motion_fps) < 1e-9:
        return np.arange(a, b + 1) / motion_fps
    t0, t1 = a / motion_fps, b / motion_fps
    n = int(np.floor((t1 - t0) * out_fps + 1e-9)) + 1
    return t0 + np.arange(n) / out_fps


def build_store(items):
    """A store with the given (asf, amc) pairs, or console commands (``["load", FILE.bvh]``,
    ``["open_project", PATH]``), loaded; a failure raises RenderError naming it."""
    from ..console import CommandError, Context, execute_argv  # (registers the commands)
    from ..store import MotionStore
    store = MotionStore()
    ctx = Context(store)
    for item in items:
        argv = list(item) if isinstance(item, list) else ["load", str(item[0]), str(item[1])]
        try:
            execute_argv(ctx, argv)
        except CommandError as exc:
            raise RenderError(str(exc).split("\n")[0]) from None
    store.transport["loop"] = False  # over a clip a shorter motion holds its last frame (the viewer loops)
    return store


def render_store_frame(off: OffscreenRenderer, store, cache, time: float, camera_mode: str = "follow",
                       whole_clip=False) -> np.ndarray:
    chars = characters_from_store(store, cache, time, highlight_selected=False)
    cam = Camera()
    setup_camera(cam, camera_mode, chars, off.size[0] / off.size[1], whole_clip=whole_clip)
    return off.render(cam, chars)


def render_cli(args) -> int:
    """``mocapviewer render``; bad arguments raise RenderError, or PairError (a ValueError)."""
    from ..io.loader import start_commands
    pairs = start_commands(list(args.files))
    if not pairs:
        raise RenderError("expected ASF AMC pairs, BVH files or a project")
    size = parse_size(getattr(args, "size", "1280x720") or "1280x720")
    mode = getattr(args, "camera", "follow") or "follow"
    if mode not in ("front", "side", "top", "follow"):
        raise RenderError(f"--camera expects front, side, top or follow, found {mode!r}")
    frames, frame = getattr(args, "frames", None), getattr(args, "frame", None)
    if frames is not None and frame is not None:
        raise RenderError("give --frame N or --frames A:B, not both")
    fps_arg = getattr(args, "fps", None)
    if fps_arg is not None and not fps_arg > 0:
        raise RenderError(f"--fps must be positive, found {fps_arg:g}")
    store = build_store(pairs)
    if frames is None:
        return _render_still(store, 0 if frame is None else frame, str(args.out), size, mode)
    return _render_clip(store, frames, str(args.out), size, mode, fps_arg)


def _timeline(store):
    """The first motion and the number of timeline frames at its rate (the longest motion;
    a shorter motion holds its last frame, as in the viewer)."""
    first = next(iter(store.motions.values())).motion
    return first, int(round(store.duration() * first.fps)) + 1


def _render_still(store, frame: int, out: str, size, mode: str) -> int:
    first, n_timeline = _timeline(store)
    if not 0 <= frame < n_timeline:
        raise RenderError(f"--frame {frame} is outside the motions (frames 0..{n_timeline - 1} "
                          f"at {first.name}'s {first.fps:g} fps)")
    if not out.lower().endswith(".png"):
        raise RenderError(f"--out for one frame must end in .png, found {out!r}")
    img = render_store_frame(OffscreenRenderer(size), store, ArrayCache(), frame / first.fps, mode)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    save_png(out, img)
    print(f"wrote {out} ({size[0]}x{size[1]}, frame {frame})")
    return 0


def _render_clip(store, frames: str, out: str, size, mode: str, fps_arg) -> int:
    first, n_timeline = _timeline(store)
    a, b = parse_frames(frames, n_timeline)
    fps = fps_arg or first.fps
    times = clip_times(a, b, first.fps, fps)
    off, cache, cam = OffscreenRenderer(size), ArrayCache(), Camera()
    if mode != "follow":  # the fixed views frame the whole clip so the camera does not jump
        chars_all = characters_from_store(store, cache, 0.0, highlight_selected=False)
        setup_camera(cam, mode, chars_all, size[0] / size[1], whole_clip=True)
    writer = VideoWriter(out, size, fps)
    try:
        for t in times:
            chars = characters_from_store(store, cache, float(t), highlight_selected=False)
            if mode == "follow":
                setup_camera(cam, "follow", chars, size[0] / size[1])
            writer.write(off.render(cam, chars))
    finally:
        writer.close()
    where = writer.pattern if getattr(writer, "pattern", None) else out
    print(f"wrote {where} ({writer.count} frames, {size[0]}x{size[1]} at {fps:g} fps)")
    return 0
