"""The built-in Open window, used when the system has no file dialog program: a browser of
folders and ASF/AMC/BVH files and projects.  Click a folder to enter it, click files to pick
them (an AMC is shown with the ASF it will load with: a picked ASF of its subject, else
SUBJECT.asf beside it), "Load" (or a double-click on an AMC, a BVH or a project) opens them.  The path box takes a folder to go to,
or file paths to load as typed."""
from __future__ import annotations

import os
import shlex
from pathlib import Path

from imgui_bundle import imgui

from ..io.errors import display
from ..io.loader import MOTION_SUFFIXES, pick_asf, subject_asf

MISSING = imgui.ImVec4(1.0, 0.5, 0.4, 1.0)


def listing(folder: Path) -> tuple[list[Path], list[Path]]:
    """(sub-folders, ASF/AMC/BVH and project files) of a folder, sorted by name; hidden entries
    left out."""
    try:
        items = sorted(folder.iterdir(), key=lambda p: p.name.lower())
    except OSError:
        return [], []
    items = [p for p in items if not p.name.startswith(".")]
    return ([p for p in items if p.is_dir()],
            [p for p in items if p.is_file() and p.suffix.lower() in MOTION_SUFFIXES])


def loads_for(picked: list[Path]) -> list[tuple[Path, Path | None]]:
    """(AMC, the ASF it loads with or None) for every picked AMC: a picked ASF named after its
    subject (or the only picked ASF), else the subject's ASF beside it."""
    asfs = [p for p in picked if p.suffix.lower() == ".asf"]
    amcs = [p.name for p in picked if p.suffix.lower() == ".amc"]
    out = []
    for amc in (p for p in picked if p.suffix.lower() == ".amc"):
        asf = pick_asf(amc, asfs, amcs)
        if asf is None:
            found = subject_asf(str(amc))
            asf = Path(found) if found else None
        out.append((amc, asf))
    return out


def _state(app) -> dict:
    here = str(Path.cwd())
    return app.panel_state.setdefault("_open_params", {"dir": here, "picked": [], "files": here})


def _go(st: dict, folder: Path) -> None:
    st["dir"], st["picked"], st["files"] = str(folder), [], str(folder)


def _path_box(app, st: dict) -> None:
    """The path box: a folder goes there, anything else is loaded as typed."""
    imgui.set_next_item_width(-1)
    # a click in the box selects its text, so what is typed replaces the folder shown
    flags = imgui.InputTextFlags_.enter_returns_true | imgui.InputTextFlags_.auto_select_all
    entered, st["files"] = imgui.input_text("##open_paths", st["files"], flags)
    if not entered:
        return
    text = os.path.expanduser(st["files"].strip())
    here = Path(st["dir"])
    if text and (here / text).is_dir():  # a folder (a name in the one shown, or a whole path)
        st["files"] = st["dir"]
        _go(st, (here / text).resolve())
        return
    try:  # names relative to the folder shown
        typed = [os.path.expanduser(p) for p in shlex.split(text)]
    except ValueError as exc:
        app.log(f"open: {exc}", error=True)
        return
    paths = [str(here / p) for p in typed]
    missing = [(t, p) for t, p in zip(typed, paths) if not os.path.exists(p)]
    if missing:  # said, and the box keeps the text to mend
        t, p = missing[0]
        app.log(f"open: no such {'folder' if t.endswith(os.sep) else 'file or folder'}: {display(p)}", error=True)
        return
    st["files"] = st["dir"]
    if paths:
        app.open_files(paths)
        app.set_panel_open("_open", False)


def _browser(app, st: dict) -> None:
    folder = Path(st["dir"])
    dirs, files = listing(folder)
    imgui.begin_child("##browser", imgui.ImVec2(0, 260), imgui.ChildFlags_.borders)
    if folder.parent != folder and imgui.selectable("../", False)[0]:
        _go(st, folder.parent)
    for d in dirs:
        if imgui.selectable(f"{d.name}/", False)[0]:
            _go(st, d)
    picked = set(st["picked"])
    for f in files:
        on = str(f) in picked
        if imgui.selectable(f"{f.name}##file", on, imgui.SelectableFlags_.allow_double_click)[0]:
            if imgui.is_mouse_double_clicked(0) and f.suffix.lower() in (".amc", ".bvh", ".mvproj"):
                st["picked"] = [str(f)]
                _load(app, st)
                break
            st["picked"] = [p for p in st["picked"] if p != str(f)] if on else st["picked"] + [str(f)]
    if not dirs and not files:
        imgui.text_disabled("no folders, ASF, AMC, BVH or project files here")
    imgui.end_child()


def recent_label(entry: list) -> str:
    """A File > Recent line: "07_01.amc  (07.asf)", "02_01.bvh", "walk.mvproj  (project)"."""
    p = Path(entry[-1])
    if len(entry) == 2:
        return f"{p.name}  ({Path(entry[0]).name})"
    return f"{p.name}  (project)" if p.suffix.lower() == ".mvproj" else p.name


def recent_labels(entries: list) -> list[str]:
    """``recent_label`` of each, the folder added where two would read the same."""
    labels = [recent_label(e) for e in entries]
    return [f"{lab}  in {Path(e[-1]).parent.name or Path(e[-1]).parent}" if labels.count(lab) > 1 else lab
            for lab, e in zip(labels, entries)]


def open_recent(app, entry: list) -> None:
    """Load a recent pair or BVH, or open a recent project (asking first if there are unsaved changes)."""
    if len(entry) == 1 and entry[0].lower().endswith(".mvproj"):
        app.project_ui.open(entry[0])
    else:
        app.run(["load", *entry])


def _load(app, st: dict) -> None:
    for amc, asf in loads_for([Path(p) for p in st["picked"]]):
        if asf is not None:
            app.run(["load", str(asf), str(amc)])
    for p in st["picked"]:
        kind = Path(p).suffix.lower()
        if kind == ".bvh":
            app.run(["load", p])
        elif kind == ".mvproj":
            app.project_ui.open(p)  # (asks first when there are unsaved changes)
    st["picked"] = []
    app.set_panel_open("_open", False)


def _picked_summary(app, st: dict) -> None:
    pairs = loads_for([Path(p) for p in st["picked"]])
    others = [Path(p) for p in st["picked"] if Path(p).suffix.lower() in (".bvh", ".mvproj")]
    if not pairs and not others:
        imgui.text_disabled("pick AMC files (and their ASF, unless it lies beside them), BVH files or a project")
    for p in others:
        imgui.text(f"{p.name}  ({'BVH' if p.suffix.lower() == '.bvh' else 'project'})")
    for amc, asf in pairs:
        if asf is None:
            imgui.text_colored(MISSING, f"{amc.name}: no ASF found (pick one)")
        else:
            imgui.text(f"{amc.name}  with  {asf.name}")
    if imgui.button("Load") and (any(asf for _, asf in pairs) or others):
        _load(app, st)
    imgui.same_line()
    if imgui.button("Cancel"):
        st["picked"] = []
        app.set_panel_open("_open", False)


def draw_open_window(app) -> None:
    st = _state(app)
    imgui.set_next_window_size(imgui.ImVec2(560, 0), imgui.Cond_.first_use_ever)
    imgui.set_next_window_pos(imgui.get_main_viewport().get_center(), imgui.Cond_.appearing, imgui.ImVec2(0.5, 0.5))
    expanded, keep = imgui.begin("Open files", True)
    if not keep:
        app.set_panel_open("_open", False)
    if expanded:
        _path_box(app, st)
        _browser(app, st)
        _picked_summary(app, st)
        if app.recent:
            imgui.separator()
            imgui.text_disabled("recent")
            for k, entry in enumerate(app.recent[:8]):
                if imgui.selectable(display(f"{recent_label(entry)}   ({entry[-1]})") + f"##recent{k}", False)[0]:
                    app.set_panel_open("_open", False)
                    open_recent(app, entry)
    imgui.end()
