"""The viewer's per-user files, all in the user's config folder ($XDG_CONFIG_HOME/mocapviewer,
default ~/.config/mocapviewer), never in the working directory: settings.json (MSAA, remote
control, window size...), recent.json (recent ASF/AMC pairs, BVH files and projects), history.txt (console history)
and the ImGui layout (mocapviewer.ini)."""
from __future__ import annotations

import json
import os
from pathlib import Path

DEFAULTS = {
    "msaa": 0,            # samples; 0 under llvmpipe (software GL) is much faster
    "remote": True,       # listen for `mocapviewer send` on 127.0.0.1
    "window_size": None,  # None: maximized on the monitor's work area; else the size it closed at
    "window_maximized": False,
    "layout": 0,          # version of the default docking layout the saved one was made from
    "console_below": False,  # the console under the scene (wide) instead of in the column
    "show_joint_names": False,
    "show_shadows": True,
    "follow": False,
}

HISTORY_MAX = 500
RECENT_MAX = 12


def config_dir() -> Path:
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    d = Path(base) / "mocapviewer"
    d.mkdir(parents=True, exist_ok=True)
    return d


def _read_json(path: Path, default):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return default


def _write_json(path: Path, data) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=1), encoding="utf-8")
    os.replace(tmp, path)


def load_settings() -> dict:
    s = dict(DEFAULTS)
    got = _read_json(config_dir() / "settings.json", {})
    if isinstance(got, dict):
        s.update({k: v for k, v in got.items() if k in DEFAULTS})
    return s


def save_settings(settings: dict) -> None:
    try:
        _write_json(config_dir() / "settings.json", settings)
    except OSError:
        pass


def load_recent() -> list[list[str]]:
    """Recent files, newest first: [ASF, AMC] pairs, and [FILE] for a BVH or a project."""
    got = _read_json(config_dir() / "recent.json", [])
    return [list(p) for p in got if isinstance(p, (list, tuple)) and len(p) in (1, 2)
            and all(isinstance(x, str) for x in p)][:RECENT_MAX] if isinstance(got, list) else []


def add_recent(*paths: str) -> list[list[str]]:
    """Put an ASF and AMC pair, a BVH or a project first in the recent files."""
    pair = [os.path.abspath(p) for p in paths]
    rec = [p for p in load_recent() if p != pair]
    rec.insert(0, pair)
    rec = rec[:RECENT_MAX]
    try:
        _write_json(config_dir() / "recent.json", rec)
    except OSError:
        pass
    return rec


def load_history() -> list[str]:
    try:
        lines = (config_dir() / "history.txt").read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return []
    return [ln for ln in lines if ln.strip()][-HISTORY_MAX:]


def append_history(line: str) -> None:
    try:
        with open(config_dir() / "history.txt", "a", encoding="utf-8") as fh:
            fh.write(line.replace("\n", " ") + "\n")
    except OSError:
        pass


def ini_path() -> Path:
    return config_dir() / "mocapviewer.ini"
