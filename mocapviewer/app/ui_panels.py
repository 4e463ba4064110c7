"""The viewer's own panels: Motions, Transport, Console (dockable), menus, status bar, the load
error popup and the video export window.  Each is a short function that reads the store and
emits commands through ``app.run``."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from imgui_bundle import hello_imgui, imgui

from ..io.errors import display
from ..store.recipes import stale_reasons
from . import plugins
from .render import VideoWriter, clip_times
from .ui_console import CONSOLE_PAD, CONSOLE_SPACING, draw_console
from .ui_files import draw_open_window, open_recent, recent_labels


# ------------------------------------------------------------------ docking layout
LAYOUT_VERSION = 4  # bump when the default layout changes: a layout saved from an older one gives way
MOTIONS, FEATURES, TIMELINE, BOTTOM = "MotionsSpace", "FeatureSpace", "TimelineSpace", "BottomSpace"
CONSOLE_SIDE = "ConsoleSideSpace"  # the console under the column's feature tabs (the default)
CONSOLE_BELOW = "ConsoleBelowSpace"  # or under the scene, left of the curve windows
CONSOLE_LINES = 12  # the console's default height, in lines
TRANSPORT_PAD = 4.0  # the transport strip's vertical padding
_LEGACY_SPACES = {"LeftSpace": FEATURES, "PlantsSpace": FEATURES}


def panel_space(dock: str | None) -> str:
    """The dock space of a feature panel: the column's tabs unless it asks for Motions' or the
    bottom dock."""
    return dock if dock in (MOTIONS, BOTTOM) else _LEGACY_SPACES.get(dock, FEATURES)


def layout_splits(width: float, height: float, console_below: bool = False) -> list:
    """The default layout of a window of width x height pixels: a column on the left (Motions,
    the feature panels as tabs, the console of CONSOLE_LINES lines), the scene in the central
    node, the transport strip under it and the curve windows in a bottom dock that shows once one
    opens (so the scene has ~70 % of the window). ``console_below``: the console in that bottom
    dock instead, left of the curve windows (as wide as the scene while none is open; View >
    Console under the scene)."""
    line, frame_pad, pad, spacing = 15.0, 3.0, 8.0, 4.0  # before ImGui starts: its defaults here
    if imgui.get_current_context() is not None:
        st = imgui.get_style()
        line, frame_pad, pad, spacing = imgui.get_font_size() or line, st.frame_padding.y, st.window_padding.y, \
            st.item_spacing.y
    frame = line + 2 * frame_pad
    dock_h = max(200.0, height - 2 * frame - 12)  # under the menu bar, above the status bar
    side = min(max(0.235 * width, 320.0), 480.0)
    console = CONSOLE_LINES * (line + CONSOLE_SPACING) + 2 * frame + 2 * pad + 2 * CONSOLE_PAD + 2 * spacing + 4
    console = min(console, 0.45 * dock_h)
    bottom = console if console_below else max(console, 0.34 * dock_h)
    transport = frame + 2 * TRANSPORT_PAD + 2
    D = hello_imgui.DockingSplit
    splits = [D("MainDockSpace", MOTIONS, imgui.Dir.left, side / max(width, 1.0))]
    if console_below:
        splits.append(D(MOTIONS, FEATURES, imgui.Dir.down, 0.58))
    else:  # Motions takes 52 % of what the console leaves up to 20 lines, and half of it in a taller
        # window (at 1920x1080 seven motions show, the feature tabs keep more than their panels fill)
        rest = dock_h - console
        feats = rest - max(min(0.52 * rest, 20 * line), 0.5 * rest)
        splits += [D(MOTIONS, FEATURES, imgui.Dir.down, (feats + console) / dock_h),
                   D(FEATURES, CONSOLE_SIDE, imgui.Dir.down, console / (feats + console))]
    splits.append(D("MainDockSpace", BOTTOM, imgui.Dir.down, bottom / dock_h))
    if console_below:
        splits.append(D(BOTTOM, CONSOLE_BELOW, imgui.Dir.left, 0.42))
    return splits + [D("MainDockSpace", TIMELINE, imgui.Dir.down, transport / (dock_h - bottom),
                       imgui.DockNodeFlags_.auto_hide_tab_bar)]


def apply_layout(app, dp, width: float, height: float) -> None:
    """The default layout's splits for a window of width x height, and the console's place in
    it (the column or under the scene, ``app.console_below()``), on docking params ``dp``."""
    below = app.console_below()
    dp.docking_splits = layout_splits(width, height, below)
    for w in dp.dockable_windows:
        if w.label == "Console":
            w.dock_space_name = CONSOLE_BELOW if below else CONSOLE_SIDE


def setup_docking(app, rp) -> None:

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
    for title, space, fn in (("Motions", MOTIONS, draw_motions), ("Transport", TIMELINE, draw_transport),
                             ("Console", CONSOLE_SIDE, draw_console)):
        w = hello_imgui.DockableWindow()
        w.label = title
        w.dock_space_name = space
        w.gui_function = safe(fn, title)
        w.remember_is_visible = True
        if title == "Transport":  # a thin strip: its own Begin, with a smaller padding
            w.call_begin_end = False
            w.gui_function = safe(lambda a, w=w: _transport_window(a, w), title)
        wins.append(w)
    rp.docking_params.dockable_windows = wins
    apply_layout(app, rp.docking_params, *rp.app_window_params.window_geometry.size)


TAB_MIN_SHRINK = 44.0  # px: a dock's tabs shrink this far before its tab bar scrolls (ImGui: 80)


def adjust_theme() -> None:
    """Windows, popups and menus fully opaque (the theme's are see-through: a docked or
    floating panel showed what lay under it); a dock's tabs shrink further before its tab bar
    scrolls (the left column's six feature panels at 1600x900 hid two of them off its edge)."""
    st = imgui.get_style()
    st.tab_min_width_shrink = TAB_MIN_SHRINK
    for col in (imgui.Col_.window_bg, imgui.Col_.popup_bg, imgui.Col_.menu_bar_bg, imgui.Col_.title_bg,
                imgui.Col_.title_bg_active, imgui.Col_.title_bg_collapsed):
        c = st.color_(col)
        st.set_color_(col, imgui.ImVec4(c.x, c.y, c.z, 1.0))
    # a selected row (the Motions list) in the accent colour, the one under the mouse a faint
    # grey: the selection must read as the stronger
    a, g = st.color_(imgui.Col_.tab_selected), st.color_(imgui.Col_.header_active)  # (the accent, a grey)
    st.set_color_(imgui.Col_.header, imgui.ImVec4(a.x, a.y, a.z, 0.9))
    st.set_color_(imgui.Col_.header_hovered, imgui.ImVec4(g.x, g.y, g.z, 0.35))


# ------------------------------------------------------------------ Motions
EDITED, STALE = imgui.ImVec4(1.0, 0.82, 0.3, 1.0), imgui.ImVec4(1.0, 0.5, 0.25, 1.0)


def stale_inputs(store, entry) -> list[str]:
    """Why a derived motion (blend, transition, graph walk) no longer matches what it was made
    from (empty: up to date, or loaded from a file)."""
    return stale_reasons(store, entry.recipe)


def motion_tooltip(store, e) -> str:
    m = e.motion
    lines = [e.name, f"{m.n_frames} frames, {m.duration:.2f} s at {m.fps:g} fps, {m.skeleton.n_joints - 1} bones"]
    lines += [f"{k}: {p}" for k, p in (("ASF", e.asf_path), ("AMC", e.amc_path), ("BVH", e.bvh_path)) if p]
    if e.recipe is not None:
        lines.append(f"made by {e.recipe.kind} (see the Edits panel)")
    lines.append(f"edited: {len(e.edits)} layer(s)" if e.edited else ("as made" if e.recipe else "as loaded"))
    stale = stale_inputs(store, e)
    if stale:
        lines.append(f"stale: {'; '.join(stale)} (rebuild it in the Edits panel)")
    return display("\n".join(lines))


def _tooltip(store, e) -> None:
    if imgui.is_item_hovered(imgui.HoveredFlags_.for_tooltip):
        imgui.set_tooltip(motion_tooltip(store, e))


def draw_motions(app) -> None:
    store = app.store
    app.shown["motions"], app.shown["motion_rows"] = {}, {}
    if imgui.button("Open..."):
        app.open_dialog()
    imgui.same_line()
    if imgui.button("DOF curves"):
        app.new_curve_window()
    if not store.motions:
        imgui.text_wrapped("no motion is loaded (File > Open, drop files, or type load ASF AMC)")
        return
    row = imgui.get_frame_height() + 2 * imgui.get_style().cell_padding.y
    details = app.panel_state.get("_motions_details_h")  # the details' height as last drawn
    if details is None:
        details = 3 * imgui.get_text_line_height_with_spacing() + 3 * imgui.get_frame_height_with_spacing() + 12
    avail = imgui.get_content_region_avail().y
    kept = store.doc.unopened  # a project's motions that could not open: listed, greyed
    height = min((len(store.motions) + len(kept) + 1) * row + 6, max(3 * row, avail - details))
    flags = (imgui.TableFlags_.row_bg | imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.resizable
             | imgui.TableFlags_.scroll_y | imgui.TableFlags_.sizing_fixed_fit)
    if imgui.begin_table("motions_table", 6, flags, imgui.ImVec2(0, height)):
        imgui.table_setup_scroll_freeze(0, 1)
        imgui.table_setup_column("##mark", imgui.TableColumnFlags_.no_resize)
        imgui.table_setup_column("name", imgui.TableColumnFlags_.width_stretch)
        n_max = max((e.motion.n_frames for e in store.motions.values()), default=1)
        imgui.table_setup_column("frame", imgui.TableColumnFlags_.width_fixed,  # (wide enough for any frame)
                                 imgui.calc_text_size(f"{n_max}/{n_max}").x)
        for c in ("colour", "show", "##close"):
            imgui.table_setup_column(c)
        imgui.table_headers_row()
        for k, x in enumerate(store.listing()):  # a project's record that could not open in its place
            imgui.push_id(x.name if hasattr(x, "motion") else f"unopened {k}")
            _motion_row(app, x.name, x) if hasattr(x, "motion") else _unopened_row(app, x)
            imgui.pop_id()
        imgui.end_table()
    e = app.selected_entry()
    if e is not None:
        y0 = imgui.get_cursor_pos_y()
        _selected_details(app, e)
        app.panel_state["_motions_details_h"] = imgui.get_cursor_pos_y() - y0 + imgui.get_style().item_spacing.y


def _motion_row(app, name: str, e) -> None:
    store = app.store
    imgui.table_next_row()
    imgui.table_next_column()
    stale = stale_inputs(store, e)
    if e.edited or stale:
        imgui.text_colored(STALE if stale else EDITED, "*!" if stale else "*")
        _tooltip(store, e)
    imgui.table_next_column()
    x0, cell_w = imgui.get_cursor_screen_pos().x, imgui.get_content_region_avail().x
    if imgui.selectable(f"{name}###sel", name == store.selected)[0] and name != store.selected:
        app.run(["select", name])
    if name == store.selected and app.panel_state.get("_motions_scrolled_to") != name:
        # a motion selected elsewhere (loaded, picked in the scene) comes into view; one in view
        # stays where it is (a click in the list scrolled it under the mouse: a double-click
        # then picked another row)
        if not imgui.is_item_visible():
            imgui.set_scroll_here_y()
        app.panel_state["_motions_scrolled_to"] = name
    app.shown["motion_rows"][name] = imgui.is_item_visible()  # (tests)
    _tooltip(store, e)
    app.shown.setdefault("motions", {})[name] = {
        "mark": ("*!" if stale else "*") if (e.edited or stale) else "", "name_width": imgui.calc_text_size(name).x,
        "cell": (x0, x0 + cell_w), "y": (imgui.get_item_rect_min().y + imgui.get_item_rect_max().y) / 2}
    if imgui.is_item_hovered() and imgui.is_mouse_double_clicked(0):
        app.frame_selected()
    imgui.table_next_column()
    imgui.text(f"{app.frame_of(name)}/{e.motion.n_frames - 1}")  # the frame it shows now, of its last
    imgui.table_next_column()
    col = list(e.display.get("color", (1, 1, 1)))
    changed, newc = imgui.color_edit3("##color", col, imgui.ColorEditFlags_.no_inputs)
    if changed:
        app.panel_state.setdefault("_color_edit", {})[name] = list(newc)
    if imgui.is_item_deactivated_after_edit() or (changed and not imgui.is_item_active()):
        c = app.panel_state.get("_color_edit", {}).pop(name, list(newc))
        app.run(["color", name, f"{c[0]:.3f}", f"{c[1]:.3f}", f"{c[2]:.3f}"])
    imgui.table_next_column()
    ch, v = imgui.checkbox("##vis", bool(e.display.get("visible", True)))
    if ch:
        app.run(["show", name, "on" if v else "off"])
    imgui.table_next_column()
    if imgui.small_button("x"):
        app.run(["close", name])


def _unopened_row(app, u) -> None:
    """A project's motion that could not open (its source missing): its name greyed, why in
    its tooltip; kept for the project's next save until closed."""
    imgui.table_next_row()
    imgui.table_next_column()
    imgui.text_colored(STALE, "!")
    imgui.table_next_column()
    imgui.text_disabled(display(f"{u.name or '(unnamed)'}  (not open)"))
    imgui.set_item_tooltip(display(f"{u.reason}\nKept as it was: saving the project writes it back. Open its file "
                                   "from where it is now (File > Open) and it opens with its edits; Reopen, once it "
                                   "is back; close it (x) to drop it."))
    imgui.table_next_column()
    if u.name and imgui.small_button("reopen"):
        app.run(["reopen", u.name])
    for _ in range(3):  # colour, show: none; then its close button
        imgui.table_next_column()
    if u.name and imgui.small_button("x"):
        app.run(["close", u.name])


def _selected_details(app, e) -> None:
    imgui.separator()
    imgui.text_wrapped(e.name)
    m = e.motion
    info = f"{m.n_frames} frames at {m.fps:g} fps, {m.skeleton.n_joints - 1} bones"
    plugins.same_line_if_fits(imgui.calc_text_size(info).x)
    imgui.text_disabled(info)
    off = e.display.get("offset", [0, 0, 0])
    edit = app.panel_state.setdefault("_offset_edit", {})
    cur = edit.get(e.name, [float(off[0]), float(off[2])])
    imgui.set_next_item_width(-imgui.calc_text_size("offset x z").x - 12)
    changed, val = imgui.drag_float2("offset x z", cur, 0.01, -100, 100, "%.2f m")
    if changed:
        edit[e.name] = list(val)
    if imgui.is_item_deactivated_after_edit():
        v = edit.pop(e.name, list(val))
        app.run(["offset", e.name, f"{v[0]:.3f}", f"{v[1]:.3f}"])
    elif not imgui.is_item_active():
        edit.pop(e.name, None)
    ch, on = imgui.checkbox("root path", bool(e.display.get("show_path", False)))
    if ch:
        app.run(["display_root_path", e.name])
    plugins.same_line_if_fits(button="Frame it (F)")
    if imgui.button("Frame it (F)"):
        app.frame_selected()
    plugins.same_line_if_fits(button="Curves of this motion")
    if imgui.button("Curves of this motion"):  # a window pinned to it (the first follows the selection)
        app.new_curve_window(e.name)
    n = len(e.edits)
    stale = stale_inputs(app.store, e)
    label = (f"{n} edit layer{'s' if n != 1 else ''}" if n else "no edit layers") + ("; stale" if stale else "")
    imgui.text_disabled(label)
    imgui.same_line()
    if imgui.small_button("Edits..."):
        app.set_panel_open("Edits", True)


# ------------------------------------------------------------------ Transport
def _transport_window(app, w) -> None:
    imgui.push_style_var(imgui.StyleVar_.window_padding, imgui.ImVec2(imgui.get_style().window_padding.x,
                                                                      TRANSPORT_PAD))
    flags = imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse
    expanded, w.is_visible = imgui.begin("Transport", w.is_visible, flags)
    imgui.pop_style_var()
    if expanded:
        draw_transport(app)
    imgui.end()


def clock_text(app) -> str:
    """The one clock, as the Transport and the status bar both say it: the time, and the frame
    the selected motion shows then (with loop on a motion wraps at its own end)."""
    t = app.store.transport["time"]
    e = app.selected_entry()
    if e is None:
        return f"t={t:.3f} s"
    f = app.store.frame_of(e.name)
    return f"t={t:.3f} s   {e.name}: frame {f}/{e.motion.n_frames - 1}"


def draw_transport(app) -> None:
    """One row: start, step, play/pause, step, end, the clock slider over the timeline (the
    visible motions, saying the clock's text), loop and speed."""
    store = app.store
    tr = store.transport
    for label, fn, tip in (("|<", app.go_start, "to the first frame (Home)"),
                           ("<", lambda: app.step(-1), "one frame back (Left)")):
        if imgui.button(label):
            fn()
        imgui.set_item_tooltip(tip)
        imgui.same_line()
    if imgui.button("Pause" if tr["playing"] else "Play"):
        app.run(["pause" if tr["playing"] else "play"], echo=False)
    imgui.set_item_tooltip("play / pause (Space)")
    for label, fn, tip in ((">", lambda: app.step(1), "one frame on (Right)"),
                           (">|", app.go_end, "to the selected motion's last frame (End)")):
        imgui.same_line()
        if imgui.button(label):
            fn()
        imgui.set_item_tooltip(tip)
    imgui.same_line()
    _frame_field(app)
    sp = imgui.get_style().item_spacing.x
    rest = imgui.calc_text_size("loop").x + imgui.get_frame_height() + 90 + imgui.calc_text_size("speed").x + 4 * sp
    imgui.set_next_item_width(max(80.0, imgui.get_content_region_avail().x - rest))
    dur = store.duration()
    text = clock_text(app)
    fmt = text.replace("%", "%%").replace(f"t={tr['time']:.3f} s", "t=%.3f s", 1)
    app.shown["transport_clock"] = fmt.replace("t=%.3f s", f"t={min(tr['time'], dur):.3f} s", 1).replace("%%", "%")
    ch, t = imgui.slider_float("##clock", float(min(tr["time"], dur)), 0.0, max(dur, 1e-6), fmt)
    if ch:
        tr["time"] = float(min(max(t, 0.0), dur))
        store.notify("time", store.selected)
    imgui.same_line()
    ch, loop = imgui.checkbox("loop", bool(tr["loop"]))
    if ch:
        app.run(["loop", "on" if loop else "off"], echo=False)
    imgui.same_line()
    imgui.set_next_item_width(90)
    ch, speed = imgui.slider_float("speed", float(tr["speed"]), 0.1, 4.0, "%.2fx", imgui.SliderFlags_.logarithmic)
    if ch:
        tr["speed"] = float(min(4.0, max(0.1, speed)))


def _frame_field(app) -> None:
    """The selected motion's frame, typed: Enter goes there (``frame N``, kept within the
    motion); the field follows the clock while it is not being typed in."""
    e = app.selected_entry()
    if e is None:
        return
    last = e.motion.n_frames - 1
    imgui.set_next_item_width(imgui.calc_text_size(f"{last}").x + 2 * imgui.get_style().frame_padding.x + 8)
    # Enter lets go of the field: the keys go back to the scene (Space pauses)
    go, f = imgui.input_int("##frame", app.store.frame_of(e.name), 0, 0, imgui.InputTextFlags_.enter_returns_true)
    if go:
        app.run(["frame", str(min(max(int(f), 0), last)), e.name], echo=False)
    imgui.set_item_tooltip(f"{e.name}'s frame (0..{last}): type one, then Enter")
    imgui.same_line()


# ------------------------------------------------------------------ menus and status
def show_menus(app) -> None:
    """The main menu bar."""
    _file_menu(app)
    _edit_menu(app)
    _feature_menus(app)
    _view_menu(app)
    _help_menu(app)


def _file_menu(app) -> None:
    """File: open, save (project, motion), Recent, screenshot, video, quit."""
    if imgui.begin_menu("File"):
        if imgui.menu_item("Open...", "Ctrl+O", False)[0]:
            app.open_dialog()
        if imgui.menu_item("Save project", "Ctrl+S", False, bool(app.store.motions))[0]:
            app.project_ui.save()
        if imgui.menu_item("Save project as...", "Ctrl+Shift+S", False, bool(app.store.motions))[0]:
            app.project_ui.open_save_as()
        if imgui.menu_item("Save motion as...", "", False, app.selected_entry() is not None)[0]:
            app.project_ui.open_save_motion()
        if imgui.begin_menu("Recent", bool(app.recent)):
            for k, (entry, label) in enumerate(zip(app.recent, recent_labels(app.recent))):
                if imgui.menu_item(display(label) + f"##recent{k}", "", False)[0]:
                    open_recent(app, entry)
                imgui.set_item_tooltip(display("\n".join(entry)))
            imgui.end_menu()
        imgui.separator()
        if imgui.menu_item("Screenshot (PNG)", "", False)[0]:
            app.screenshot()
        if imgui.menu_item("Export video...", "", False)[0]:
            app.set_panel_open("_export", True)
        imgui.separator()
        if imgui.menu_item("Quit", "", False)[0] and app.project_ui.request_exit():
            hello_imgui.get_runner_params().app_shall_exit = True
        imgui.end_menu()


def _edit_menu(app) -> None:
    """Edit: undo and redo, each naming its step."""
    if imgui.begin_menu("Edit"):
        # the step each takes back or again, by its command ("###": the item's id stays "Undo")
        if imgui.menu_item(_step_item("Undo", app.store.undo_label()) + "###Undo", "Ctrl+Z", False,
                           app.store.can_undo())[0]:
            app.run("undo")
        if imgui.menu_item(_step_item("Redo", app.store.redo_label()) + "###Redo", "Ctrl+Shift+Z", False,
                           app.store.can_redo())[0]:
            app.run("redo")
        imgui.end_menu()


def _feature_menus(app) -> None:
    """The feature panels' menus (each panel under its ``menu``) and the plugins' menu items."""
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


def _view_menu(app) -> None:
    """View: windows, views, framing, display toggles, settings, layout."""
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
        if imgui.menu_item("Arrange characters", "", False, len(app.store.motions) > 1)[0]:
            app.arrange()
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
        if imgui.menu_item("Scene only", "Ctrl+Space", app.scene_only is not None)[0]:
            app.toggle_scene_only()
        if imgui.menu_item("Console under the scene", "", app.console_below())[0]:
            app.set_console_below(not app.console_below())
        if imgui.menu_item("Reset layout", "", False)[0]:
            app.reset_layout()
        if imgui.menu_item("New DOF curve window", "", False)[0]:
            app.new_curve_window()
        if plugins.PANELS and imgui.begin_menu("Panels"):
            for title in plugins.PANELS:
                ch, on = imgui.menu_item(title, "", app.panel_open(title))
                if ch:
                    app.set_panel_open(title, on)
            imgui.end_menu()
        imgui.end_menu()


def _help_menu(app) -> None:
    """Help: the keys and gestures window, the console's help."""
    if imgui.begin_menu("Help"):
        if imgui.menu_item("Keyboard and mouse", "", app.panel_open("_keys"))[0]:
            app.set_panel_open("_keys", not app.panel_open("_keys"))
        if imgui.menu_item("Console commands (help)", "", False)[0]:
            app.run("help")
            app.focus_console()
        imgui.end_menu()

# The viewer's keys and mouse gestures, as the Help window lists them (viewer.App._keyboard
# and _mouse act on them; the keys do nothing while a text field has the keyboard).
SHORTCUTS = (
    ("Keyboard", (("Space", "play / pause"), ("Left, Right", "one frame back, on"),
                  ("Home, End", "the first, the last frame (of the selected motion)"),
                  ("F, A", "frame the selected character, all of them"), ("1, 3, 7", "front, side, top view"),
                  ("Ctrl+Z, Ctrl+Shift+Z", "undo, redo"), ("Ctrl+O", "open files"),
                  ("Ctrl+S, Ctrl+Shift+S", "save the project, save it as"), ("Enter", "to the console"),
                  ("Tab, Up/Down (in the console)", "complete a command or name; the commands typed before"),
                  ("Ctrl+Space", "the scene only (hide the panels)"), ("Escape", "close a dialog or an open menu"))),
    ("Mouse, in the scene", (("left drag", "orbit"), ("right or middle drag, Shift+left drag", "pan"),
                             ("wheel", "zoom"), ("double-click a character", "select it"),
                             ("Ctrl+left drag on a character", "move it on the ground (undoable)"))),
    ("Mouse, in a DOF curve window", (("click or drag", "scrub"), ("middle drag", "pan"), ("wheel", "zoom"),
                                      ("right drag", "zoom to a box"), ("double-click", "fit the curves"))),
    ("Mouse, on a root path shown (Path editing)", (("drag a handle", "move the control point (its motion is selected)"),
                                                    ("Shift+click the path", "add a control point there"),
                                                    ("Alt+click a handle", "remove the control point"))),
    ("Mouse, on the Foot plants lanes", (("drag an edge", "move it"), ("double-click", "add a plant"),
                                         ("right-click a plant", "delete it"), ("wheel", "zoom"))),
)


def draw_keys_window(app) -> None:
    """Help > Keyboard and mouse: every shortcut in one table per place."""
    imgui.set_next_window_size(imgui.ImVec2(620, 0), imgui.Cond_.appearing)
    opened, keep = imgui.begin("Keyboard and mouse", True, imgui.WindowFlags_.always_auto_resize)
    if opened:
        for where, rows in SHORTCUTS:
            imgui.separator_text(where)
            if imgui.begin_table(f"##keys {where}", 2, imgui.TableFlags_.row_bg):
                for keys, what in rows:
                    imgui.table_next_row()
                    imgui.table_next_column()
                    imgui.text(keys)
                    imgui.table_next_column()
                    imgui.text_disabled(what)
                imgui.end_table()
        if imgui.is_window_focused() and imgui.is_key_pressed(imgui.Key.escape, False):
            keep = False
    imgui.end()
    if not keep:
        app.set_panel_open("_keys", False)


def _step_item(verb: str, label: str | None, width: int = 48) -> str:
    """ "Undo band_gain 07_01.amc SPINE 2 2", files by their names ("load 07.asf 07_01.amc"),
    shortened to ``width`` characters."""
    if not label:
        return verb
    from ..console.registry import split_line
    try:
        words = split_line(label)
    except Exception:  # (a label that does not split as a command line: as it is)
        words = [label]
    label = display(" ".join(Path(w).name if os.sep in w else w for w in words))
    return f"{verb} {label if len(label) <= width else label[:width - 3] + '...'}"


def show_status(app) -> None:
    io = imgui.get_io()
    app.shown["status_clock"] = clock_text(app)
    imgui.text(f"{io.framerate:5.1f} fps  {1000.0 / max(io.framerate, 1e-3):5.1f} ms/frame  "
               f"scene CPU {app.cpu_ms:4.2f} ms   |   {app.shown['status_clock']}"
               f"{'  playing' if app.store.transport['playing'] else ''}")


# ------------------------------------------------------------------ popups and export
def draw_popups(app) -> None:
    if app._popup_pending:
        imgui.open_popup("Load error")
        app._popup_pending = False
    imgui.set_next_window_size(imgui.ImVec2(520, 0), imgui.Cond_.appearing)
    opened, _ = imgui.begin_popup_modal("Load error", None, imgui.WindowFlags_.always_auto_resize)
    if opened:
        heading, note = app.load_words
        imgui.text_colored(imgui.ImVec4(1, .45, .4, 1), heading)
        imgui.push_text_wrap_pos(500)
        imgui.text_unformatted(error_text(app.load_error))
        imgui.text_disabled(note)
        imgui.pop_text_wrap_pos()
        # Escape or Enter close it too (not the Enter that ran the load, in the frame it opens)
        keys = not imgui.is_window_appearing() and (imgui.is_key_pressed(imgui.Key.escape, False)
                                                     or imgui.is_key_pressed(imgui.Key.enter, False))
        if imgui.button("OK", imgui.ImVec2(120, 0)) or keys:
            app.load_error = None
            imgui.close_current_popup()
        imgui.end_popup()
    if app.panel_open("_export"):
        draw_export_window(app)
    if app.panel_open("_open"):
        draw_open_window(app)
    if app.panel_open("_keys"):
        draw_keys_window(app)


def error_text(error: str | None) -> str:
    """A load error as the popup says it: an error that still carries the command's usage
    shows its first line only (a file error is about the file, not the command)."""
    lines = (error or "").splitlines()
    return lines[0] if any(ln.startswith("usage:") for ln in lines[1:]) else "\n".join(lines)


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
        # the root paths shown; not the live frame's aids (selection ring, plant rings, handles),
        # which would stand still while the characters move on
        self.overlays = app.collect_overlays(aids=False)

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
                app.renderer.render(cam, self.size, chars, self.overlays)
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
    imgui.set_next_window_size(imgui.ImVec2(560, 0), imgui.Cond_.first_use_ever)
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
            imgui.text(f"motion: {display(e.name)} (frames 0-{n - 1}; the others play along)")
            _, st["path"] = imgui.input_text("file", st["path"])
            imgui.same_line()
            imgui.text_disabled("(?)")
            if imgui.is_item_hovered():
                imgui.set_tooltip(".mp4 (also .mkv, .mov, .avi), or .png for a sequence name_00000.png, ...")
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
