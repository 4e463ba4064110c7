"""Project files (``.mvproj``): the whole document, so closing the viewer loses nothing.

A project is one JSON document with a schema version.  It holds the sources (paths relative
to the project file, with their size and sha256), every motion's edit stack, foot-plant
method and the user's intervals, stance frames and display state, the averaged motions (their
text form and recipe), derived motions' recipes with their source channels stored in the
file (so a project opens even when a recipe can no longer run), the motion graph's recipe,
the selection, the settings and the view (camera, clock) the GUI hands over.

Opening rebuilds the same records, so every current motion comes back exactly (the stacks are
evaluated again on the same sources).  A missing source is an error naming it and the rest of
the project still opens; a source whose sha256 changed opens with a warning; a newer schema,
a damaged or hand-edited file give one-line errors.  Writes are atomic.
"""
from __future__ import annotations

import base64
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..core.motion import Motion
from ..io.loader import load as load_motion
from ..editing import averaging as avgm
from ..io.asf import read_asf
from ..io.atomic import atomic_write_text, sha256_of
from ..io.errors import ParseError
from ..io.limits import MAX_FRAMES
from ..analysis.footplants import FOOT_PARTS, METHODS as FP_METHODS, thresholds_of
from ..core.bodyparts import PLANT_PARTS
from . import edits as ed
from .entry import (Display, Document, FootplantNotes, MotionEntry, Recipe, SourceFiles, Unopened, file_digest,
                    freeze_plants, in_place)
from .recipes import stale_reasons, tokens

FORMAT = "mocapviewer-project"
SCHEMA = 2  # the newest this version reads; 2: a motion's detection thresholds (written as 1 when none is set,
# so a version that reads only 1 still opens it, and refuses one it would read with other plants)
SUFFIX = ".mvproj"
STALE = "stale when saved"  # the token of an input that had changed when the project was saved
MAX_PROJECT_BYTES = 512 << 20


class ProjectError(ValueError):
    """A project file that cannot be read at all (the message names the file)."""


class NotTheSavedFile(ProjectError):
    """Files given for a kept motion that are not the ones saved with it (another kind, or
    other content)."""


@dataclass
class Opened:
    doc: Document
    view: dict
    errors: list = field(default_factory=list)  # motions that could not open (the rest did)
    warnings: list = field(default_factory=list)
    graph: Recipe | None = None  # the motion graph's recipe (built again by the caller)


# ------------------------------------------------------------------ writing
def _file_ref(path: str | None, folder: str, files: SourceFiles | None = None, changed: list | None = None) -> dict | None:
    """A source file's reference: its path relative to ``folder``, and its size and sha256
    as it was read (``files``' record of it; as it is now where none was recorded).  A file that
    is not what was read any more is named in ``changed``: the project describes the motion
    as it was read, and opening it will say the file differs ((path, "changed" or "missing"))."""
    if not path:
        return None
    ref = {"path": os.path.relpath(path, folder)}
    try:
        now = (os.path.getsize(path), sha256_of(path))
    except OSError:
        now = None  # gone since it was loaded: the reference still names it
    read = files.digest(path) if files is not None else None
    if read is not None:
        ref.update(size=read[0], sha256=read[1])
        if now != read and changed is not None:
            changed.append((path, "missing" if now is None else "changed"))
    elif now is not None:
        ref.update(size=now[0], sha256=now[1])
    return ref


def _plain(v):
    """JSON-ready values; a non-finite number is an error, never written."""
    if isinstance(v, dict) or isinstance(v, MappingProxyType):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(float(v)):
            raise ProjectError(f"a value is not a finite number ({v!r}): nothing was written")
        return float(v)
    return v


def _recipe_json(store, r: Recipe | None):
    if r is None:
        return None
    stale = [k for k, (ref, tok) in enumerate(zip(r.inputs, r.tokens))
             if stale_reasons(store, Recipe(r.kind, (ref,), r.params, (tok,)))]
    return {"kind": r.kind, "inputs": [list(x) for x in r.inputs], "params": [list(p) for p in r.params],
            "stale": bool(stale), "stale_inputs": stale}


def _channels_json(m: Motion) -> dict:
    a = np.ascontiguousarray(m.channels, dtype="<f8")
    raw = a.tobytes()
    return {"dtype": "<f8", "shape": list(a.shape), "sha256": hashlib.sha256(raw).hexdigest(),
            "data": base64.b64encode(raw).decode("ascii")}


def _motion_json(store, e: MotionEntry, folder: str, changed: list | None = None) -> dict:
    if e.recipe is None and e.files.bvh:
        src = {"kind": "bvh", "bvh": _file_ref(e.files.bvh, folder, e.files, changed)}
    elif e.recipe is None:
        src = {"kind": "file", "asf": _file_ref(e.files.asf, folder, e.files, changed),
               "amc": _file_ref(e.files.amc, folder, e.files, changed)}
    else:
        src = {"kind": "derived", "recipe": _recipe_json(store, e.recipe), **_skeleton_json(e, folder, changed),
               "fps": e.source.fps, "channels": _channels_json(e.source)}
    src["metres_per_unit"] = e.source.skeleton.metres_per_unit
    n = e.plants
    return {"name": e.name, "source": src, "edits": [ed.to_json(x) for x in e.edits],
            "footplants": {"method": n.method, "overrides": n.overrides_dict(),
                           "inherited": None if n.inherited is None else dict(n.inherited),
                           "inherited_from": n.inherited_from, **({"thresholds": dict(n.params)} if n.params else {})},
            "stances": {"left": list(e.stances[0]), "right": list(e.stances[1])},
            "display": {"visible": e.display.visible, "color": list(e.display.color),
                        "offset": list(e.display.offset), "show_path": e.display.show_path},
            "info": _plain(e.info or {})}


def _skeleton_json(e: MotionEntry, folder: str, changed: list | None = None) -> dict:
    """Where a derived motion's skeleton is read from: its target's ASF, or the BVH file a
    BVH-born skeleton was parsed from (derived motions record no BVH file of their own)."""
    if e.files.asf:
        return {"asf": _file_ref(e.files.asf, folder, e.files, changed)}
    from ..io.bvh import bvh_layout
    sk = e.source.skeleton
    bvh = e.files.bvh or (os.path.abspath(sk.source) if sk.source and bvh_layout(sk) is not None else None)
    return {"bvh": _file_ref(bvh, folder, e.files, changed)}


def to_json(store, path: str, changed: list | None = None) -> dict:
    """The project file's JSON for the store's document saved at ``path``; the source files
    that are not what their motions were read from any more go into ``changed``."""
    folder = os.path.dirname(os.path.abspath(path))
    doc = store.doc
    averaged = [{"id": a.id, "name": a.name, "source": a.source, "recipe": _recipe_json(store, a.recipe),
                 "data": a.data.with_name(a.name).to_text()} for a in doc.averaged.values()]
    graph = None if doc.graph is None else {"recipe": _recipe_json(store, doc.graph.recipe)}
    schema = 2 if any(e.plants.params for e in doc.motions.values()) else 1
    out = _plain({"format": FORMAT, "schema": schema,
                  "motions": [_motion_json(store, e, folder, changed) for e in doc.motions.values()],
                  "averaged": averaged, "next_averaged_id": doc.next_averaged_id, "graph": graph,
                  "selected": doc.selected, "settings": dict(doc.settings), "color_counter": doc.color_counter,
                  "graph_walks": doc.graph_walks,
                  "view": {**store.view, "transport": {k: store.transport[k] for k in ("time", "speed", "loop")}}})
    # the records that could not open in their places, as they were read (not through _plain:
    # written back, not re-checked)
    out["motions"] = [_rebased(json.loads(x.record), x.folder, folder) if isinstance(x, Unopened) else x
                      for x in in_place(out["motions"], doc.unopened)]
    for k, x, _ in sorted(doc.unopened_averaged):  # (in their places, as the motions')
        out["averaged"].insert(min(k, len(out["averaged"])), json.loads(x))
    return out


MAX_DEPTH = 64  # JSON nesting a project's values may have (deeper: not this program's, left out)


def kept_text(v) -> str:
    """The JSON text a record that cannot open is kept as: its non-finite numbers (JSON has
    none; Python's reader takes NaN and Infinity) as strings, so the next save can write it
    and it stays a record that cannot open; ValueError when nested deeper than MAX_DEPTH."""
    def fin(x, depth):
        if depth > MAX_DEPTH:
            raise ValueError(f"nested deeper than {MAX_DEPTH}")
        if isinstance(x, float) and not math.isfinite(x):
            return repr(x)
        if isinstance(x, dict):
            return {k: fin(y, depth + 1) for k, y in x.items()}
        if isinstance(x, list):
            return [fin(y, depth + 1) for y in x]
        return x
    return json.dumps(fin(v, 0), allow_nan=False)


def _rebased(record, old: str, new: str):
    """A kept record with its sources' paths, read against ``old``, written relative to
    ``new`` (a project saved to another folder); a damaged record is written back as it was."""
    src = record.get("source") if isinstance(record, dict) else None
    if not isinstance(src, dict):
        return record
    src = dict(src)
    for key in ("asf", "amc", "bvh"):
        ref = src.get(key)
        if isinstance(ref, dict) and isinstance(ref.get("path"), str):
            src[key] = {**ref, "path": os.path.relpath(os.path.join(old, ref["path"]), new)}
    return {**record, "source": src}


def reopen(store, u: Unopened, files: dict | None = None, anyway: bool = False) -> tuple[MotionEntry, list]:
    """(the entry, warnings) of a kept record opened again: from its own files (they are back)
    or from ``files`` ({"asf", "amc"} or {"bvh"}, absolute: the same take found elsewhere),
    with its edits, plants and display as saved; ProjectError when it still cannot open,
    NotTheSavedFile when ``files`` are of another kind or, unless ``anyway``, other content
    than the files saved with it (their sha256)."""
    md = json.loads(u.record)
    where = u.name or "the motion"
    if files:
        src = md.get("source") if isinstance(md, dict) else None
        if not isinstance(src, dict) or src.get("kind") not in ("file", "bvh"):
            raise ProjectError(f"{where}: only a motion read from files can be opened from others")
        kind = "bvh" if "bvh" in files else "file"
        if kind != src["kind"]:
            was = "a BVH file" if src["kind"] == "bvh" else "an ASF and an AMC"
            raise NotTheSavedFile(f"{where} was read from {was}: give the same kind")
        for key, path in files.items():
            want = src.get(key, {}).get("sha256") if isinstance(src.get(key), dict) else None
            if not anyway and isinstance(want, str) and sha256_of(path) != want:
                raise NotTheSavedFile(f"{path} is not the {key.upper()} saved with {where} (its content differs): "
                                      f"'reopen {where} FILES anyway' takes it in its place")
        refs = {k: {**(src.get(k) if isinstance(src.get(k), dict) else {}), "path": v} for k, v in files.items()}
        md = {**md, "source": {"kind": kind, **refs, "metres_per_unit": src.get("metres_per_unit")}}
        if md["source"]["metres_per_unit"] is None:
            del md["source"]["metres_per_unit"]
    e, warns, _ = _motion(md, u.folder, where, store.new_token())
    return e, warns


def save_project(store, path: str, *, protect=(), changed: list | None = None) -> str:
    """Write the document to ``path`` atomically (never over a source file); ``changed``: as
    ``to_json``."""
    text = json.dumps(to_json(store, path, changed), indent=1, allow_nan=False)
    atomic_write_text(path, text + "\n", protect=protect)
    return path


# ------------------------------------------------------------------ reading
def read_project(path: str) -> dict:
    """The project's JSON, checked to be a project of a schema this version reads."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ProjectError(f"{path}: cannot open ({exc.strerror or exc})") from None
    if not os.path.isfile(path):
        raise ProjectError(f"{path}: not a regular file")
    if st.st_size > MAX_PROJECT_BYTES:
        raise ProjectError(f"{path}: {st.st_size} bytes is larger than a project can be ({MAX_PROJECT_BYTES} bytes)")
    try:
        with open(path, encoding="utf-8") as fh:
            d = json.load(fh)
    except UnicodeDecodeError:
        raise ProjectError(f"{path}: not a text file (expected a mocapviewer project, JSON)") from None
    except json.JSONDecodeError as exc:
        raise ProjectError(f"{path}:{exc.lineno}: not valid JSON ({exc.msg})") from None
    except RecursionError:
        raise ProjectError(f"{path}: not a mocapviewer project (its JSON is nested too deeply to read)") from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ProjectError(f"{path}: not a mocapviewer project (expected \"format\": \"{FORMAT}\")")
    schema = d.get("schema")
    if not isinstance(schema, int) or isinstance(schema, bool):
        raise ProjectError(f"{path}: expected a whole-number \"schema\", found {schema!r}")
    if schema < 1:
        raise ProjectError(f"{path}: expected a \"schema\" of 1 or more, found {schema}")
    if schema > SCHEMA:
        raise ProjectError(f"{path}: written by a newer mocapviewer (schema {schema}; this one reads up to {SCHEMA})")
    return d


def _where(path, k, name=None) -> str:
    return f"{path}: motion {k}" + (f" ({name})" if name else "")


def _source_path(ref, folder: str, what: str, where: str) -> tuple[str, str | None, tuple | None]:
    """(absolute path, warning or None, its digest as read now: ``entry.file_digest``) of a file
    reference; ProjectError when it is missing."""
    if not isinstance(ref, dict) or not isinstance(ref.get("path"), str):
        raise ProjectError(f"{where}: expected a {what} file reference {{\"path\": ...}}")
    p = os.path.normpath(os.path.join(folder, ref["path"]))
    if not os.path.isfile(p):
        how = ("is missing" if not os.path.lexists(p) else "is a folder" if os.path.isdir(p) else
               "is a broken link or a loop of links" if os.path.islink(p) and not os.path.exists(p) else
               "is not a regular file")
        raise ProjectError(f"{where}: its {what} {p} {how}")
    warn = None
    want = ref.get("sha256")
    d = file_digest(p)  # (hashed once: the check here and the record of the motion opened)
    if isinstance(want, str) and (d is None or d[2] != want):
        warn = (f"{where}: its {what} {p} has changed since the motion was read from it (sha256 differs): "
                f"its edits apply to the file as it is now")
    return p, warn, d


def _recipe(d, where: str) -> Recipe | None:
    if d is None:
        return None
    try:
        inputs = tuple((str(a), int(b) if a == "averaged" else str(b)) for a, b in d["inputs"])
        params = tuple((str(k), v) for k, v in d["params"])
        # the inputs that had changed when it was saved (an older file says only whether any had)
        marks = d.get("stale_inputs")
        if isinstance(marks, list) and all(_whole(k, 0, len(inputs) - 1) for k in marks):
            stale = frozenset(marks)
        else:
            stale = frozenset(range(len(inputs))) if d.get("stale") else frozenset()
        return Recipe(str(d["kind"]), inputs, params), stale
    except (KeyError, TypeError, ValueError):
        raise ProjectError(f"{where}: expected a recipe {{\"kind\", \"inputs\", \"params\"}}") from None


def _channels(d, where: str) -> np.ndarray:
    try:
        raw = base64.b64decode(d["data"], validate=True)
        shape = tuple(int(x) for x in d["shape"])
        if d.get("dtype") != "<f8" or len(shape) != 2 or shape[0] * shape[1] * 8 != len(raw):
            raise ValueError
        if "sha256" in d and hashlib.sha256(raw).hexdigest() != d["sha256"]:
            raise ProjectError(f"{where}: its stored channels are damaged (sha256 differs)")
        a = np.frombuffer(raw, dtype="<f8").reshape(shape).astype(np.float64)
    except ProjectError:
        raise
    except (KeyError, TypeError, ValueError):
        raise ProjectError(f"{where}: expected stored channels {{\"dtype\": \"<f8\", \"shape\", \"data\"}}") from None
    if not np.all(np.isfinite(a)):
        raise ProjectError(f"{where}: its stored channels hold non-finite numbers")
    return a


def _whole(v, lo: int = 0, hi: int = MAX_FRAMES) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi


def _intervals(v) -> bool:
    return isinstance(v, list) and all(isinstance(x, list) and len(x) == 2 and _whole(x[0]) and _whole(x[1], x[0])
                                       for x in v)


def _part_intervals(v, parts=FOOT_PARTS) -> bool:
    """{part: [[s, e], ...]} with known foot parts and frame numbers s <= e."""
    return isinstance(v, dict) and all(p in parts and _intervals(x) for p, x in v.items())


def _thresholds(d, where: str) -> tuple:
    """The detection thresholds a project's motion was detected with ((name, value), ...)."""
    if not isinstance(d, dict) or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in d.values()):
        raise ProjectError(f"{where}: expected foot plants' thresholds {{name: number}}")
    try:
        return thresholds_of(d.items())
    except ValueError as exc:  # (FootplantError is one)
        raise ProjectError(f"{where}: foot plants' thresholds: {exc}") from None


def _plants(d, where: str, n_frames: int) -> FootplantNotes:
    ov, inh = d.get("overrides") or {}, d.get("inherited")
    methods = FP_METHODS + ("inherited",)
    for key, v in (("overrides", ov), ("inherited", inh or {})):
        bad = [p for p in v if p not in PLANT_PARTS] if isinstance(v, dict) else []
        if bad:
            raise ProjectError(f"{where}: foot plants' {key}: unknown part {bad[0]!r} "
                               f"(expected one of {', '.join(PLANT_PARTS)})")
    if not (d.get("method", "auto") in methods and _part_intervals(ov, PLANT_PARTS)
            and (inh is None or _part_intervals(inh, PLANT_PARTS))
            and isinstance(d.get("inherited_from", ""), str)):
        raise ProjectError(f"{where}: expected foot plants {{\"method\": one of {', '.join(methods)}, "
                           f"\"overrides\": {{part: [[s, e], ...]}}}}")
    for key, v in (("overrides", ov), ("inherited", inh or {})):
        for p, ivs in v.items():
            _check_lane(sorted(ivs), f"{where}: foot plants' {key} {p}", n_frames)
    notes = FootplantNotes(method=d.get("method", "auto"), inherited=None if inh is None else freeze_plants(inh),
                           inherited_from=d.get("inherited_from", ""), params=_thresholds(d.get("thresholds", {}), where))
    for p, v in ov.items():
        notes = notes.with_override(p, v)
    return notes


def _check_lane(ivs, what: str, n_frames: int) -> None:
    """A lane's intervals lie inside the motion's frames and do not overlap."""
    for s, e in ivs:
        if e >= n_frames:
            raise ProjectError(f"{what}: interval {s} {e} runs past the motion's last frame ({n_frames - 1})")
    for (s0, e0), (s1, e1) in zip(ivs, ivs[1:]):
        if s1 <= e0:
            raise ProjectError(f"{what}: intervals {s0} {e0} and {s1} {e1} overlap")


def _display(d, where: str) -> Display:
    try:
        color = tuple(float(c) for c in d["color"])
        offset = tuple(float(c) for c in d["offset"])
        if len(color) != 3 or len(offset) != 3 or not all(map(math.isfinite, color + offset)):
            raise ValueError
        if not isinstance(d["visible"], bool) or not isinstance(d["show_path"], bool):
            raise TypeError
        return Display(visible=d["visible"], color=color, offset=offset, show_path=d["show_path"])
    except (KeyError, TypeError, ValueError):
        raise ProjectError(f"{where}: expected a display {{\"visible\", \"color\", \"offset\", \"show_path\"}}") from None


def _motion(d: dict, folder: str, where: str, token: int):
    """(MotionEntry, warnings, the indices of its recipe's inputs stale when saved) of one motion's JSON."""
    if not isinstance(d, dict) or not isinstance(d.get("name"), str) or not d["name"] \
            or not isinstance(d.get("source"), dict):
        raise ProjectError(f"{where}: expected {{\"name\", \"source\", \"edits\", ...}}")
    src, warns = d["source"], []
    kind = src.get("kind")
    if kind == "file":
        asf, w1, d1 = _source_path(src.get("asf"), folder, "ASF", where)
        amc, w2, d2 = _source_path(src.get("amc"), folder, "AMC", where)
        warns += [w for w in (w1, w2) if w]
        motion = _read(lambda: load_motion(asf, amc), where)
        files, recipe, stale = SourceFiles(asf=asf, amc=amc, digests=_digests(d1, d2)), None, frozenset()
    elif kind == "bvh":
        from ..io.bvh import load_bvh
        bvh, w1, d1 = _source_path(src.get("bvh"), folder, "BVH", where)
        warns += [w for w in (w1,) if w]
        motion = _read(lambda: load_bvh(bvh), where)
        files, recipe, stale = SourceFiles(bvh=bvh, digests=_digests(d1)), None, frozenset()
    elif kind == "derived":
        recipe, stale = _recipe(_field(src, "recipe", dict, where), where)
        skel, files, w1 = _skeleton_of(src, folder, where)
        warns += [w for w in (w1,) if w]
        fps = src.get("fps", 120.0)
        problem = ed.fps_expected(fps)
        if problem:
            raise ProjectError(f"{where}: expected {problem}")
        chans = _channels(src.get("channels"), where)
        motion = _read(lambda: Motion(skel, chans, fps=float(fps), name=d["name"]), where)
    else:
        raise ProjectError(f"{where}: expected a source of kind \"file\", \"bvh\" or \"derived\", found {kind!r}")
    motion = _with_units(motion, src.get("metres_per_unit"), where)
    edits = _edits(d.get("edits"), motion, where)
    entry = MotionEntry(name=d["name"], source=motion, edits=edits, files=files,
                        display=_display(_field(d, "display", dict, where), where),
                        plants=_plants(_field(d, "footplants", dict, where), where, motion.n_frames),
                        stances=_stances(_field(d, "stances", dict, where), where),
                        recipe=recipe, info=MappingProxyType(_field(d, "info", dict, where)), token=token)
    _check_stack(entry, where)
    n = entry.motion.n_frames  # (stances are frames of the current motion: a re-timing layer lengthens it)
    if any(f > n - 1 for side in entry.stances for f in side):
        raise ProjectError(f"{where}: expected stance frames within 0..{n - 1}")
    return entry, warns, stale


def _field(d: dict, key: str, kind: type, where: str):
    """``d[key]`` when it is of ``kind`` (missing or null: an empty one)."""
    v = d.get(key)
    if v is None:
        return kind()
    if not isinstance(v, kind):
        raise ProjectError(f"{where}: expected \"{key}\": {'{...}' if kind is dict else '[...]'}, found {_short(v)}")
    return v


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def _stances(st: dict, where: str) -> tuple:
    """The strike frames given, increasing (as left_stances takes them; within the current
    motion: checked by ``_motion`` once its stack is evaluated)."""
    left, right = st.get("left", []), st.get("right", [])
    if not all(isinstance(x, list) and all(map(_whole, x)) and x == sorted(set(x)) for x in (left, right)):
        raise ProjectError(f"{where}: expected stances {{\"left\": [frame, ...], \"right\": [frame, ...]}}, "
                           "increasing frames")
    return tuple(left), tuple(right)


def _edits(v, motion: Motion, where: str) -> tuple:
    """The edit records, each checked alone (edits.from_json) and against the motion's channels."""
    from ..editing.signal import channel_label
    labels = {channel_label(motion.skeleton, c) for c in range(len(motion.skeleton.channel_names))}
    out = []
    for i, x in enumerate(_field({"edits": v}, "edits", list, where)):
        try:
            e = ed.from_json(x, f"{where}, edit {i}")
        except ed.EditError as exc:
            raise ProjectError(str(exc)) from None
        if e.kind == "signal":
            unknown = sorted(e.params.channels - labels)
            if unknown:
                raise ProjectError(f"{where}, edit {i}: expected channels of the motion, found {_short(unknown[0])}")
        out.append(e)
    return tuple(out)


def _check_stack(entry: MotionEntry, where: str) -> None:
    """Evaluate the stack once: a signal layer's band gains must fit its input (one gain per
    band, as the commands write them) and no layer may fail other than as a layer error."""
    from ..editing.signal import n_bands
    from .evaluate import evaluate, input_of
    try:
        if not np.all(np.isfinite(evaluate(entry).motion.channels)):
            raise ProjectError(f"{where}: its edit layers give non-finite numbers")
        for i, e in enumerate(entry.edits):
            if e.kind != "signal" or not e.enabled:
                continue
            nb = n_bands(input_of(entry, i).n_frames)
            bad = next(((k, g) for k, g in e.params.bands if len(g) not in _band_counts(entry, i, nb)), None)
            if bad is not None:
                raise ProjectError(f"{where}, edit {i}: expected {nb} band gains for {bad[0]} (one per band of "
                                   f"its input), found {len(bad[1])}")
    except ProjectError:
        raise
    except Exception as exc:  # noqa: BLE001 - a motion that cannot be evaluated is not opened
        why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ProjectError(f"{where}: its edit layers cannot be evaluated ({why})") from None


def _read(make, where: str):
    try:
        return make()
    except ProjectError:
        raise
    except (ParseError, ValueError) as exc:
        raise ProjectError(f"{where}: {str(exc).splitlines()[0]}") from None


def _skeleton_of(src: dict, folder: str, where: str):
    """(skeleton, SourceFiles, warning) of a derived motion: its target's ASF or BVH file."""
    if src.get("asf") is not None:
        asf, w, d = _source_path(src.get("asf"), folder, "ASF", where)
        return _read(lambda: read_asf(asf)[0], where), SourceFiles(asf=asf, digests=_digests(d)), w
    from ..io.bvh import load_bvh
    bvh, w, d = _source_path(src.get("bvh"), folder, "BVH", where)
    return _read(lambda: load_bvh(bvh).skeleton, where), SourceFiles(bvh=bvh, digests=_digests(d)), w


def _digests(*ds) -> tuple:
    return tuple(d for d in ds if d is not None)


def _with_units(motion, mpu, where: str):
    """The motion in the unit the project says (``set_units``), when that is not the file's."""
    if mpu is None or mpu == motion.skeleton.metres_per_unit:
        return motion
    from ..core.units import MPU_RANGE, set_units
    if not (ed.is_number(mpu) and MPU_RANGE[0] <= mpu <= MPU_RANGE[1]):
        raise ProjectError(f"{where}: expected \"metres_per_unit\": a number in [{MPU_RANGE[0]:g}, "
                           f"{MPU_RANGE[1]:g}], found {_short(mpu)}")
    return _read(lambda: set_units(motion, float(mpu)), where)


def _band_counts(entry: MotionEntry, i: int, nb: int) -> set:
    """Band counts a saved layer's gains may have: its input's, or the source's at its own
    and at the stack's frame rate (a gain set before the frame rate or the path changed)."""
    from ..editing.signal import n_bands
    from .evaluate import source_at_fps
    return {nb, n_bands(entry.source.n_frames), n_bands(source_at_fps(entry).n_frames)}


def _averaged(d: dict, where: str):
    try:
        data = avgm.AveragedMotion.from_text(d["data"], origin=where)
        recipe, stale = _recipe(d.get("recipe"), where) if d.get("recipe") else (None, frozenset())
        if not (_whole(d["id"], 1, 1 << 53) and isinstance(d["name"], str) and isinstance(d.get("source", ""), str)):
            raise ValueError
        return d["id"], d["name"], d.get("source", ""), data, recipe, stale
    except avgm.AveragingError as exc:
        raise ProjectError(str(exc)) from None
    except (KeyError, TypeError, ValueError):
        raise ProjectError(f"{where}: expected {{\"id\", \"name\", \"data\"}}") from None


def open_project(store, path: str) -> Opened:
    """Read a project into a new Document for ``store`` (not yet installed: the caller resets
    the store with it).  Motions, averaged motions and values that cannot open are listed in
    ``errors`` (one line each); the rest opens."""
    d = read_project(path)
    errors, warnings = [], []
    kept = []
    motions, stale_motions = _open_motions(store, d, path, errors, warnings, kept)
    kept_avg = []
    averaged, stale_avg = _open_averaged(store, d, path, errors, kept_avg)
    doc = Document(motions=MappingProxyType(motions), averaged=MappingProxyType(averaged), unopened=tuple(kept),
                   unopened_averaged=tuple(kept_avg), **_doc_fields(d, path, motions, averaged, errors, kept_avg))
    doc = _with_tokens(store, doc, stale_motions, stale_avg)
    view = _view(d, path, errors)
    graph = _top(d, "graph", dict, None, path, errors)
    if graph is not None:
        try:
            graph = _recipe(_field(graph, "recipe", dict, f"{path}: the motion graph"), f"{path}: the motion graph")[0]
        except ProjectError as exc:
            errors.append(str(exc))
            graph = None
    return Opened(doc, view, errors, warnings, graph)


def _view(d: dict, path: str, errors: list) -> dict:
    """The project's view (camera, workspace, transport: the GUI reads each with care): left
    out where it holds what no save could write again (a non-finite number, nesting deeper than
    MAX_DEPTH), which would make every later save fail."""
    view = _top(d, "view", dict, {}, path, errors)
    try:
        kept_text(view)
        json.dumps(view, allow_nan=False)
    except (TypeError, ValueError, RecursionError):
        errors.append(f"{path}: expected \"view\": finite numbers, nested at most {MAX_DEPTH} deep (left out)")
        return {}
    return view


def _top(d: dict, key: str, kind: type, default, path: str, errors: list):
    """A top-level value as ``_field`` reads it, but missing or null gives ``default`` and the
    wrong type is an error listed in ``errors`` (the rest of the project still opens)."""
    if d.get(key) is None:
        return default
    try:
        return _field(d, key, kind, path)
    except ProjectError as exc:
        errors.append(f"{exc} (left out)")
        return default


def _open_motions(store, d: dict, path: str, errors: list, warnings: list, kept: list):
    """The motions that open, by name; each record that cannot open is listed in ``errors``
    and kept (``Unopened``) so that saving the project again writes it back."""
    folder = os.path.dirname(os.path.abspath(path))
    motions, stale_motions = {}, {}
    for k, md in enumerate(_top(d, "motions", list, [], path, errors)):
        name = md.get("name") if isinstance(md, dict) and isinstance(md.get("name"), str) else None
        where = _where(path, k, name)
        try:
            e, w, stale = _motion(md, folder, where, store.new_token())
        except ProjectError as exc:
            errors.append(str(exc))
            why = str(exc).removeprefix(where).lstrip(":, ")  # (said of the motion, not of this project file)
            _keep(kept, name, md, why, folder, k, errors, where)
            continue
        if e.name in motions:  # (kept under a name of its own, so that close can drop it)
            errors.append(f"{where}: a second motion named {e.name!r} (left out, kept for the next save)")
            _keep(kept, f"{e.name} (record {k})", md, f"a second motion named {e.name!r}", folder, k, errors, where)
            continue
        motions[e.name] = e
        warnings += w
        if stale:
            stale_motions[e.name] = stale
    return motions, stale_motions


def _kept_or_said(v, where: str, errors: list) -> str | None:
    """``kept_text`` of a record that cannot open, or None with the reason in ``errors``."""
    try:
        return kept_text(v)
    except (TypeError, ValueError, RecursionError) as exc:
        errors.append(f"{where}: not kept either ({exc}): the next save leaves it out")
        return None


def _keep(kept: list, name, md, why: str, folder: str, k: int, errors: list, where: str) -> None:
    """A motion record that cannot open, kept (``Unopened``) for the next save."""
    text = _kept_or_said(md, where, errors)
    if text is not None:
        kept.append(Unopened(name, text, why, folder, k))


def _open_averaged(store, d: dict, path: str, errors: list, kept: list):
    """The averaged motions that open, by id; the JSON text of each that cannot open goes
    into ``kept`` (saved back as it was read)."""
    from .entry import AveragedEntry
    averaged, stale_avg = {}, {}

    def keep(ad, where, why):
        text = _kept_or_said(ad, where, errors)
        if text is not None:
            kept.append((k, text, why))
    for k, ad in enumerate(_top(d, "averaged", list, [], path, errors)):
        where = f"{path}: averaged motion {k}"
        try:
            aid, name, source, data, recipe, stale = _averaged(ad, where)
        except ProjectError as exc:
            errors.append(f"{exc} (kept for the next save)")
            keep(ad, where, str(exc).removeprefix(where).lstrip(":, "))
            continue
        if aid in averaged:
            errors.append(f"{where}: a second averaged motion numbered {aid} (left out, kept for the next save)")
            keep(ad, where, f"a second averaged motion numbered {aid}")
            continue
        averaged[aid] = AveragedEntry(aid, name, data.with_name(name), source, recipe, store.new_token())
        if stale:
            stale_avg[aid] = stale
    return averaged, stale_avg


def _doc_fields(d: dict, path: str, motions: dict, averaged: dict, errors: list, kept_avg=()) -> dict:
    """The document's own values (a malformed one is an error and its default is used)."""
    def whole(key, default):
        v = d.get(key, default)
        if _whole(v, 0, 1 << 53):
            return v
        errors.append(f"{path}: expected \"{key}\": a whole number >= 0, found {_short(v)} (left out)")
        return default
    settings = _top(d, "settings", dict, {}, path, errors)
    if not all(isinstance(v, bool) for v in settings.values()):
        errors.append(f"{path}: expected \"settings\": {{name: true or false, ...}} (left out)")
        settings = {}
    selected = d.get("selected")
    held = [x.get("id") if isinstance(x, dict) else None for x in (json.loads(t) for _, t, _ in kept_avg)]
    held = [i + 1 for i in held if _whole(i, 0, 1 << 53)]  # (ids the kept ones hold: no new one takes them)
    return {"next_averaged_id": max([whole("next_averaged_id", 1)] + [a + 1 for a in averaged] + held),
            "selected": selected if isinstance(selected, str) and selected in motions else next(iter(motions), None),
            "settings": MappingProxyType({"clamp_limits": True, "auto_footskate": True, **settings}),
            "color_counter": whole("color_counter", len(motions)), "graph_walks": whole("graph_walks", 0)}


def _with_tokens(store, doc: Document, stale_motions: dict, stale_avg: dict) -> Document:
    """Derived records read their inputs as they are now (up to date), except the inputs that
    had changed when they were saved ({name or id: input indices}: those stay stale)."""
    from dataclasses import replace

    class _View:  # what ``recipes.tokens`` reads: the opened document's records
        motions, averaged = doc.motions, doc.averaged

    def fix(rec, stale):
        if rec is None:
            return None
        toks = tokens(_View, rec.inputs)
        return Recipe(rec.kind, rec.inputs, rec.params, tuple(STALE if k in stale else t for k, t in enumerate(toks)))

    motions = {n: replace(e, recipe=fix(e.recipe, stale_motions.get(n, ()))) for n, e in doc.motions.items()}
    averaged = {i: replace(a, recipe=fix(a.recipe, stale_avg.get(i, ()))) for i, a in doc.averaged.items()}
    return replace(doc, motions=MappingProxyType(motions), averaged=MappingProxyType(averaged))
