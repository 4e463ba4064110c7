"""Project files as commands: ``save_project`` writes the whole document (store/project.py),
``open_project`` replaces the document with a saved one."""
from __future__ import annotations

from ..io.atomic import OverwriteError
from ..io.errors import quote
from ..store import project as pj
from ..store import recipes as rc
from .cmd_core import path_arg, reopen_kept, source_args, store_sources
from .registry import CommandError, Reply, command, failed


def _project_path(ctx, tok: str) -> str:
    path = path_arg(ctx, tok)
    if not path.lower().endswith(pj.SUFFIX):
        raise CommandError(f"expected a path ending in {pj.SUFFIX}, found {quote(tok)}")
    return path


@command("save_project", "save_project [PATH.mvproj]",
         "Save the whole document (motions with their edit layers, foot plants, averaged and derived motions, "
         "display, view) as a project file, atomically; without PATH, to the project's own file.",
         "save_project walks.mvproj", complete=("file",))
def cmd_save_project(ctx, args):
    if len(args) > 1:
        raise CommandError("expected [PATH.mvproj]")
    if args:
        path = _project_path(ctx, args[0])
    elif ctx.store.project_path:
        path = ctx.store.project_path
    else:
        raise CommandError("this document has no project file yet: give PATH.mvproj")
    changed = []
    try:
        pj.save_project(ctx.store, path, protect=store_sources(ctx), changed=changed)
    except (OverwriteError, OSError, pj.ProjectError) as exc:
        raise failed(str(exc)) from None
    ctx.store.mark_saved(path)
    n = len(ctx.store.motions)
    kept = ctx.store.doc.unopened
    text = f"saved the project ({n} motion(s)) to {path}"
    if kept:
        text += (f"\nkept {len(kept)} motion(s) that could not open, as they were: "
                 + ", ".join(u.name or "(unnamed)" for u in kept) + " (reopen NAME [FILES] when found)")
    warnings = [f"{f} is missing since it was read: the project records it as it was read (put it back, or "
                f"reopen its motions from where it is now)" if why == "missing" else
                f"{f} has changed on disk since it was read: the project records it as it was read, and opening "
                f"the project will say it differs (its motions' edits would apply to the file as it is now)"
                for f, why in dict.fromkeys(changed)]
    text += "".join(f"\nwarning: {w}" for w in warnings)
    return Reply({"path": path, "motions": n, "kept": [u.name for u in kept], "warnings": warnings}, text)


def open_into(store, path: str) -> pj.Opened:
    """Replace the store's document with the project at ``path`` (its graph rebuilt); a project
    of which nothing could open is a ProjectError and the document stays as it was."""
    opened = pj.open_project(store, path)
    if opened.errors and not opened.doc.motions and not opened.doc.averaged:
        more = len(opened.errors) - 1
        raise pj.ProjectError(f"{opened.errors[0]}; nothing could be opened"
                              + (f" ({more} more problem(s))" if more else ""))
    store.reset(opened.doc, path)
    store.view.clear()
    store.view.update({k: v for k, v in opened.view.items() if k != "transport"})
    tr = opened.view.get("transport") if isinstance(opened.view.get("transport"), dict) else {}
    for k in ("time", "speed"):
        if isinstance(tr.get(k), (int, float)) and not isinstance(tr.get(k), bool):
            store.transport[k] = float(tr[k])
    if isinstance(tr.get("loop"), bool):
        store.transport["loop"] = tr["loop"]
    store.transport["playing"] = False
    _rebuild_graph(store, path, opened)
    store.notify("opened", path)
    return opened


def _rebuild_graph(store, path: str, opened: pj.Opened) -> None:
    rec = opened.graph
    if rec is None:
        return
    try:
        names = [n for kind, n in rec.inputs if kind == "motion"]
        record = rc.graph_record(store, names, rec.param("threshold"))
    except Exception as exc:  # noqa: BLE001 - the rest of the project is open; say why the graph is not
        opened.warnings.append(f"{path}: the motion graph was not rebuilt ({str(exc).splitlines()[0]})")
        return
    store.set_graph(record)
    store.mark_saved()


@command("open_project", "open_project PATH.mvproj [discard]",
         "Open a project file in place of the current document ('discard' drops unsaved changes); a missing "
         "source is named and the rest opens.", "open_project walks.mvproj", complete=("file",))
def cmd_open_project(ctx, args):
    if len(args) not in (1, 2) or (len(args) == 2 and args[1] != "discard"):
        raise CommandError("expected PATH.mvproj [discard]")
    path = _project_path(ctx, args[0])
    if ctx.store.has_unsaved_work() and len(args) == 1:
        raise failed("the document has unsaved changes: save_project first, or open_project PATH discard")
    try:
        opened = open_into(ctx.store, path)
    except pj.ProjectError as exc:
        raise failed(str(exc)) from None
    lines = [f"opened {path}: {len(ctx.store.motions)} motion(s), {len(ctx.store.averaged)} averaged"]
    lines += [f"warning: {w}" for w in opened.errors + opened.warnings]  # the rest opened: not a failure
    return Reply({"path": path, "motions": list(ctx.store.motions), "errors": opened.errors,
                  "warnings": opened.warnings}, "\n".join(lines))


@command("reopen", "reopen NAME [ASF AMC | AMC | FILE.bvh [anyway]]",
         "Open again a project's motion that could not open (list shows it, 'not open'): from its own files once "
         "they are back, or from the files given (the same take found elsewhere: the same content as saved, "
         "unless 'anyway'), with its edit layers, foot plants and display as saved. Loading the same file under "
         "that motion's name does the same.",
         "reopen 07_01.amc /data/moved/07.asf /data/moved/07_01.amc", mutates=True, complete=("motion", "file", "file"))
def cmd_reopen(ctx, args):
    if not args:
        raise CommandError("expected NAME [ASF AMC | AMC | FILE.bvh]")
    u = ctx.store.unopened_named(args[0])
    if u is None:
        kept = ", ".join(x.name for x in ctx.store.doc.unopened if x.name) or "none"
        raise CommandError(f"{quote(args[0])} is no motion of the project that could not open (those: {kept})")
    rest = args[1:]
    anyway = bool(rest) and rest[-1] == "anyway"
    rest = rest[:-1] if anyway else rest
    try:
        return reopen_kept(ctx, u, source_args(ctx, rest) if rest else None, anyway)
    except pj.NotTheSavedFile as exc:
        raise failed(str(exc)) from None
