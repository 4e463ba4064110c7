"""The viewer's own panels: Motions, Transport, Console (dockable), menus, status bar, the load
error popup and the video export window.  Each is a short function that reads the store and
emits commands through ``app.run``."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from imgui_bundle import hello_imgui, imgui

from . import plugins
from .render import VideoWriter, clip_times
from .ui_console import draw_console


# ------------------------------------------------------------------ docking layout
def setup_docking(app, rp) -> None:
    D = hello_imgui.DockingSplit
    splits = [D("MainDockSpace", "BottomSpace", imgui.Dir.down, 0.20),
              D("MainDockSpace", "TimelineSpace", imgui.Dir.down, 0.40),
              D("MainDockSpace", "LeftSpace", imgui.Dir.left, 0.22),
              D("TimelineSpace", "PlantsSpace", imgui.Dir.down, 0.64)]
    rp.docking_params.docking_splits = splits

    def safe(fn, title):
        def draw():
            try:
                fn(app)
            except Exception as exc:  # a panel's bug never takes the app down
                imgui.text_colored(imgui.ImVec4(1, .4, .4, 1), f"{title}: {exc}")
                if not getattr(draw, "_logged", False):
                    draw._logged = True
                    app.log(plugins.report_error(title, exc), error=True)
        return draw

    wins = []
    for title, space, fn in (("Motions", "LeftSpace", draw_motions), ("Transport", "TimelineSpace", draw_transport),
                             ("Console", "BottomSpace", draw_console)):
        w = hello_imgui.DockableWindow()
        w.label = title
        w.dock_space_name = space
        w.gui_function = safe(fn, title)
        w.remember_is_visible = True
        wins.append(w)
    rp.docking_params.dockable_windows = wins


# ------------------------------------------------------------------ Motions
def draw_motions(app) -> None:
    store = app.store
    if imgui.button("Open..."):
        app.open_dialog()
    imgui.same_line()
    if imgui.button("DOF curves"):
        app.new_curve_window()
    if not store.motions:
        imgui.text_disabled("no motion is loaded (File > Open, drop files, or type load ASF AMC)")
        return
    flags = imgui.TableFlags_.row_bg | imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.sizing_fixed_fit
    if imgui.begin_table("motions_table", 6, flags):
        imgui.table_setup_column("name", imgui.TableColumnFlags_.width_stretch)
        for c in ("frames", "s", "colour", "show", ""):
            imgui.table_setup_column(c)
        imgui.table_headers_row()
        for name, e in list(store.motions.items()):
            imgui.push_id(name)
            imgui.table_next_row()
            imgui.table_next_column()
            label = name + (" *" if e.edited else "")
            if imgui.selectable(f"{label}###sel", name == store.selected)[0] and name != store.selected:
                app.run(f"select {_q(name)}")
            if imgui.is_item_hovered() and imgui.is_mouse_double_clicked(0):
                app.frame_selected()
            imgui.table_next_column()
            imgui.text(str(e.motion.n_frames))
            imgui.table_next_column()
            imgui.text(f"{e.motion.duration:.2f}")
            imgui.table_next_column()
            col = list(e.display.get("color", (1, 1, 1)))
            changed, newc = imgui.color_edit3("##color", col, imgui.ColorEditFlags_.no_inputs)
            if changed:
                app.panel_state.setdefault("_color_edit", {})[name] = list(newc)
            if imgui.is_item_deactivated_after_edit() or (changed and not imgui.is_item_active()):
                c = app.panel_state.get("_color_edit", {}).pop(name, list(newc))
                app.run(f"color {_q(name)} {c[0]:.3f} {c[1]:.3f} {c[2]:.3f}")
            imgui.table_next_column()
            vis = bool(e.display.get("visible", True))
            ch, v = imgui.checkbox("##vis", vis)
            if ch:
                app.run(f"show {_q(name)} {'on' if v else 'off'}")
            imgui.table_next_column()
            if imgui.small_button("x"):
                app.run(f"close {_q(name)}")
            imgui.pop_id()
        imgui.end_table()
    e = app.selected_entry()
    if e is not None:
        imgui.separator()
        imgui.text(f"{e.name}")
        m = e.motion
        imgui.text_disabled(f"{m.n_frames} frames at {m.fps:g} fps, {m.skeleton.n_joints - 1} bones")
        off = e.display.get("offset", [0, 0, 0])
        edit = app.panel_state.setdefault("_offset_edit", {})
        cur = edit.get(e.name, [float(off[0]), float(off[2])])
        imgui.set_next_item_width(-60)
        changed, val = imgui.drag_float2("offset x z", cur, 0.01, -100, 100, "%.2f m")
        if changed:
            edit[e.name] = list(val)
        if imgui.is_item_deactivated_after_edit():
            v = edit.pop(e.name, list(val))
            app.run(f"offset {_q(e.name)} {v[0]:.3f} {v[1]:.3f}")
        elif not imgui.is_item_active():
            edit.pop(e.name, None)
        ch, on = imgui.checkbox("root path", bool(e.display.get("show_path", False)))
        if ch:
            app.run(f"display_root_path {_q(e.name)}")
        if imgui.button("Frame it (F)"):
            app.frame_selected()
        imgui.same_line()
        if imgui.button("Curves of the selection"):
            app.new_curve_window()


def _q(s: str) -> str:
    import shlex
    return shlex.quote(s)


# ------------------------------------------------------------------ Transport
def draw_transport(app) -> None:
    store = app.store
    tr = store.transport
    e = app.selected_entry()
    if e is not None:
        f = store.frame_of(e.name)
        imgui.set_next_item_width(-imgui.calc_text_size("frame").x - 12)
        ch, nf = imgui.slider_int("frame", f, 0, e.motion.n_frames - 1, f"frame %d / {e.motion.n_frames - 1}")
        if ch:
            app.scrub_to(e.name, int(nf))
    if imgui.button("|<"):
        app.go_start()
    imgui.same_line()
    if imgui.button("<"):
        app.step(-1)
    imgui.same_line()
    if tr["playing"]:
        if imgui.button("Pause"):
            app.run("pause", echo=False)
    else:
        if imgui.button("Play"):
            app.run("play", echo=False)
    imgui.same_line()
    if imgui.button(">"):
        app.step(1)
    imgui.same_line()
    if imgui.button(">|"):
        app.go_end()
    imgui.same_line()
    _, tr["loop"] = imgui.checkbox("loop", bool(tr["loop"]))
    imgui.same_line()
    imgui.set_next_item_width(110)
    ch, sp = imgui.slider_float("speed", float(tr["speed"]), 0.1, 4.0, "%.2fx", imgui.SliderFlags_.logarithmic)
    if ch:
        tr["speed"] = float(min(4.0, max(0.1, sp)))
    imgui.same_line()
    if e is None:
        imgui.text_disabled("no motion")
        return
    f = store.frame_of(e.name)
    imgui.text(f"{e.name}: frame {f} / {e.motion.n_frames - 1}   {tr['time']:.3f} s   ({e.motion.fps:g} fps)")


# ------------------------------------------------------------------ menus and status
def show_menus(app) -> None:
    if imgui.begin_menu("File"):
        if imgui.menu_item("Open...", "Ctrl+O", False)[0]:
            app.open_dialog()
        if imgui.begin_menu("Recent", bool(app.recent)):
            for asf, amc in app.recent:
                if imgui.menu_item(f"{Path(amc).name}  ({Path(asf).name})", "", False)[0]:
                    app.run(f"load {_q(asf)} {_q(amc)}")
            imgui.end_menu()
        imgui.separator()
        if imgui.menu_item("Screenshot (PNG)", "", False)[0]:
            app.screenshot()
        if imgui.menu_item("Export video...", "", False)[0]:
            app.set_panel_open("_export", True)
        imgui.separator()
        if imgui.menu_item("Quit", "", False)[0]:
            hello_imgui.get_runner_params().app_shall_exit = True
        imgui.end_menu()
    if imgui.begin_menu("Edit"):
        if imgui.menu_item("Undo", "Ctrl+Z", False, app.store.can_undo())[0]:
            app.run("undo")
        if imgui.menu_item("Redo", "Ctrl+Shift+Z", False, app.store.can_redo())[0]:
            app.run("redo")
        imgui.end_menu()
    menus = {}
    for spec in plugins.PANELS.values():
        menus.setdefault(spec.menu or "Edit", []).append(spec)
    for menu, label, fn in plugins.MENU_ITEMS:
        menus.setdefault(menu, [])
    for menu, specs in menus.items():
        if imgui.begin_menu(menu):
            for spec in specs:
                ch, on = imgui.menu_item(spec.title, "", app.panel_open(spec.title))
                if ch:
                    app.set_panel_open(spec.title, on)
            for m, label, fn in plugins.MENU_ITEMS:
                if m == menu and imgui.menu_item(label, "", False)[0]:
                    try:
                        fn(app)
                    except Exception as exc:
                        app.log(plugins.report_error(f"menu {label}", exc), error=True)
            imgui.end_menu()
    if imgui.begin_menu("View"):
        try:
            for w in hello_imgui.get_runner_params().docking_params.dockable_windows:
                ch, on = imgui.menu_item(w.label, "", w.is_visible)
                if ch:
                    w.is_visible = on
        except Exception:
            pass
        imgui.separator()
        for label, view, key in (("Front", "front", "1"), ("Side", "side", "3"), ("Top", "top", "7")):
            if imgui.menu_item(f"{label} view", key, False)[0]:
                app.set_view(view)
        if imgui.menu_item("Frame selected", "F", False)[0]:
            app.frame_selected()
        if imgui.menu_item("Frame all", "A", False)[0]:
            app.frame_all()
        ch, app.follow = imgui.menu_item("Follow selected", "", app.follow)
        ch, app.show_joint_names = imgui.menu_item("Joint names", "", app.show_joint_names)
        if app.renderer is not None:
            ch, on = imgui.menu_item("Contact shadows", "", app.renderer.show_shadows)
            if ch:
                app.renderer.show_shadows = on
                app.settings["show_shadows"] = on
        if imgui.begin_menu("Settings"):
            imgui.text_disabled("MSAA samples (next start; 0 is fastest in software GL)")
            for n in (0, 2, 4, 8):
                if imgui.menu_item(f"MSAA {n}", "", int(app.settings.get("msaa", 0)) == n)[0]:
                    app.settings["msaa"] = n
                    app.save_settings()
            ch, on = imgui.menu_item("Remote control (mocapviewer send)", "", app.remote is not None)
            if ch:
                app.set_remote(on)
            imgui.end_menu()
        imgui.separator()
        if imgui.menu_item("New DOF curve window", "", False)[0]:
            app.new_curve_window()
        if plugins.PANELS and imgui.begin_menu("Panels"):
            for title in plugins.PANELS:
                ch, on = imgui.menu_item(title, "", app.panel_open(title))
                if ch:
                    app.set_panel_open(title, on)
            imgui.end_menu()
        imgui.end_menu()


def show_status(app) -> None:
    io = imgui.get_io()
    imgui.text(f"{io.framerate:5.1f} fps  {1000.0 / max(io.framerate, 1e-3):5.1f} ms/frame  "
               f"scene CPU {app.cpu_ms:4.2f} ms")
    e = app.selected_entry()
    if e is not None:
        imgui.same_line()
        f = app.store.frame_of(e.name)
        imgui.text(f"   |   {e.name}: frame {f}/{e.motion.n_frames - 1}  t={f / e.motion.fps:.3f} s"
                   f"{'  playing' if app.store.transport['playing'] else ''}")


# ------------------------------------------------------------------ popups and export
def draw_popups(app) -> None:
    if app._popup_pending:
        imgui.open_popup("Load error")
        app._popup_pending = False
    imgui.set_next_window_size(imgui.ImVec2(520, 0), imgui.Cond_.appearing)
    opened, _ = imgui.begin_popup_modal("Load error", None, imgui.WindowFlags_.always_auto_resize)
    if opened:
        imgui.text_colored(imgui.ImVec4(1, .45, .4, 1), "The file could not be loaded:")
        imgui.push_text_wrap_pos(500)
        imgui.text_unformatted(app.load_error or "")
        imgui.pop_text_wrap_pos()
        imgui.text_disabled("Everything already loaded is unchanged.")
        if imgui.button("OK", imgui.ImVec2(120, 0)):
            app.load_error = None
            imgui.close_current_popup()
        imgui.end_popup()
    if app.panel_open("_export"):
        draw_export_window(app)
    if app.panel_open("_open"):
        draw_open_window(app)


def draw_open_window(app) -> None:
    """Built-in open window (used when the system has no file dialog program)."""
    st = app.panel_state.setdefault("_open_params", {"files": ""})
    imgui.set_next_window_size(imgui.ImVec2(560, 0), imgui.Cond_.first_use_ever)
    expanded, keep = imgui.begin("Open files", True)
    if not keep:
        app.set_panel_open("_open", False)
    if expanded:
        imgui.text_wrapped("ASF and AMC paths separated by spaces (an AMC alone opens with the "
                           "SUBJECT.asf beside it). Files can also be dropped on the window.")
        imgui.set_next_item_width(-80)
        entered, st["files"] = imgui.input_text("##open_paths", st["files"], imgui.InputTextFlags_.enter_returns_true)
        imgui.same_line()
        if imgui.button("Load") or entered:
            import shlex
            try:
                paths = shlex.split(st["files"])
            except ValueError as exc:
                app.log(f"open: {exc}", error=True)
                paths = []
            if paths:
                app.open_files([os.path.expanduser(p) for p in paths])
                st["files"] = ""
                app.set_panel_open("_open", False)
        if app.recent:
            imgui.separator()
            imgui.text_disabled("recent")
            for asf, amc in app.recent[:8]:
                if imgui.selectable(f"{Path(amc).name}   ({amc})", False)[0]:
                    app.run(f"load {_q(asf)} {_q(amc)}")
    imgui.end()


class ExportJob:
    """Renders a frame range offscreen with the app's renderer, a few frames per GUI frame."""

    def __init__(self, app, path: str, a: int, b: int, fps: float | None, size):
        e = app.selected_entry()
        self.name = e.name
        self.times = clip_times(a, b, e.motion.fps, fps)
        self.fps = fps or e.motion.fps
        self.size = (int(size[0]) // 2 * 2, int(size[1]) // 2 * 2)
        self.path = path
        self.i = 0
        self.cancelled = False
        self.error = None
        ctx = app.mgl
        w, h = self.size
        self.fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((w, h), 4)],
                                   depth_attachment=ctx.depth_renderbuffer((w, h)))
        self.writer = VideoWriter(path, self.size, self.fps)

    @property
    def progress(self) -> float:
        return self.i / max(1, len(self.times))

    def step(self, app, per_frame: int = 2) -> None:
        from .scene import characters_from_store
        try:
            for _ in range(per_frame):
                if self.cancelled or self.i >= len(self.times):
                    break
                t = float(self.times[self.i])
                chars = characters_from_store(app.store, app.cache, t, highlight_selected=False)
                cam = app.camera
                if app.follow and self.name in app.store.motions:
                    import copy
                    e = app.store.motions[self.name]
                    p = app.world_position_at(e, app.store.frame_of(self.name, t))[0]
                    cam = copy.copy(app.camera)
                    cam.target = np.array([p[0], cam.target[1], p[2]])
                self.fbo.use()
                app.renderer.render(cam, self.size, chars, app.collect_overlays())
                w, h = self.size
                img = np.frombuffer(self.fbo.read(components=3, alignment=1), np.uint8).reshape(h, w, 3)[::-1]
                _ = app.mgl.error
                self.writer.write(img)
                self.i += 1
            app.mgl.screen.use()
        except Exception as exc:
            self.error = str(exc)
            self.cancelled = True
        if self.cancelled or self.i >= len(self.times):
            self.finish(app)

    def cancel(self) -> None:
        self.cancelled = True
        try:
            self.writer.close()
        except Exception:
            pass

    def finish(self, app) -> None:
        try:
            self.writer.close()
        except Exception as exc:
            self.error = self.error or str(exc)
        self.fbo.release()
        if self.error:
            app.log(f"video export failed: {self.error}", error=True)
        elif self.cancelled:
            app.log(f"video export cancelled after {self.i} frames")
        else:
            app.log(f"exported {self.i} frames to {self.path}")
        app.export = None


def draw_export_window(app) -> None:
    st = app.panel_state.setdefault("_export_params", {"path": os.path.join(os.path.expanduser("~"), "mocap.mp4"),
                                                       "a": 0, "b": -1, "fps": 0.0, "w": 1280, "h": 720})
    imgui.set_next_window_size(imgui.ImVec2(420, 0), imgui.Cond_.first_use_ever)
    expanded, keep = imgui.begin("Export video", True)
    if not keep:
        app.set_panel_open("_export", False)
    if expanded:
        e = app.selected_entry()
        if e is None:
            imgui.text_disabled("select a motion first")
        else:
            n = e.motion.n_frames
            if st["b"] < 0 or st["b"] >= n:
                st["b"] = n - 1
            _, st["path"] = imgui.input_text("file (.mp4, or .png for a sequence)", st["path"])
            _, st["a"] = imgui.slider_int("from frame", int(st["a"]), 0, n - 1)
            _, st["b"] = imgui.slider_int("to frame", int(st["b"]), 0, n - 1)
            _, st["fps"] = imgui.input_float("fps (0: the motion's)", float(st["fps"]))
            _, wh = imgui.input_int2("size", [int(st["w"]), int(st["h"])])
            st["w"], st["h"] = max(16, wh[0]), max(16, wh[1])
            job = app.export
            if job is None:
                if imgui.button("Export"):
                    a, b = sorted((int(st["a"]), int(st["b"])))
                    try:
                        app.export = ExportJob(app, st["path"], a, b, st["fps"] or None, (st["w"], st["h"]))
                    except Exception as exc:
                        app.log(f"video export failed: {exc}", error=True)
            else:
                imgui.progress_bar(job.progress, imgui.ImVec2(-1, 0), f"{job.i}/{len(job.times)}")
                if imgui.button("Cancel"):
                    job.cancel()
    imgui.end()
