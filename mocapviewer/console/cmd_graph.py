"""Motion-graph console commands (Kovar et al. 2002; see mocapviewer/analysis/graph.py).

``build_graph MOTION... [THRESHOLD]`` builds the graph over the current (edited) versions of
the motions, with the stance test when their foot plants are known (detected on the fly when
detection has not run), and keeps it in ``store.globals["graph"]`` (undoable; the graph is
immutable and replaced, never mutated).  THRESHOLD is the largest RMS point distance of a
transition, in metres (default 0.06).

``graph_walk SECONDS [as NAME] [seed N]`` adds a random walk on the graph to the store;
``graph_follow_path MOTION_WITH_PATH [as NAME]`` adds a walk whose root follows the ground
path of MOTION_WITH_PATH (its current root trajectory: an edited path counts);
``print_graph`` prints the nodes and edges.  Synthesized motions carry their foot plants
over from the sources and get the footskate clean-up when it is available and the
``auto_footskate`` setting is on.
"""
from __future__ import annotations

from ..analysis import graph as mg
from ..editing import synthesis as syn
from .registry import CommandError, Reply, command, to_float, to_int


def _graph(ctx) -> mg.MotionGraph:
    g = ctx.store.globals.get("graph")
    if g is None:
        raise CommandError("no motion graph yet (run build_graph MOTION... first)")
    return g


def _plants_of(entry):
    try:
        from ..analysis.footplants import ensure_footplants
        fp = ensure_footplants(entry)
    except Exception:  # noqa: BLE001 - no plants: the stance test is just skipped
        fp = entry.effective_footplants() if (entry.footplants or entry.footplant_overrides) else None
    if fp and any(fp.get(p) for p in mg.FOOT_PARTS):
        return {p: fp.get(p, []) for p in mg.FOOT_PARTS}
    return None


def _name_args(args, what):
    """Split a trailing ``as NAME`` and ``seed N`` off the arguments."""
    name, seed = None, None
    args = list(args)
    changed = True
    while changed:
        changed = False
        if len(args) >= 2 and args[-2] == "as":
            name, args = args[-1], args[:-2]
            changed = True
        if len(args) >= 2 and args[-2] == "seed":
            seed, args = to_int(args[-1], "the seed"), args[:-2]
            changed = True
    if not args:
        raise CommandError(f"expected {what}")
    return args, name, seed


@command("build_graph", "build_graph MOTION... [THRESHOLD]",
         "Build a motion graph (Kovar 2002) over motions; THRESHOLD: max RMS point distance in metres.",
         "build_graph 07_01.amc 07_02.amc 0.06", mutates=True, complete=("motion",))
def cmd_build_graph(ctx, args):
    if not args:
        raise CommandError("expected MOTION... [THRESHOLD]")
    threshold = mg.DEFAULT_THRESHOLD
    names = list(args)
    if names[-1] not in ctx.store.motions:
        try:
            threshold = to_float(names[-1], "the threshold")
        except CommandError:
            ctx.entry(names[-1])  # the unknown-motion message
        names = names[:-1]
        if threshold <= 0:
            raise CommandError(f"the threshold must be positive, found {threshold:g}")
    if not names:
        raise CommandError("expected at least one motion")
    if len(set(names)) != len(names):
        raise CommandError("a motion is listed twice")
    entries = [ctx.entry(n) for n in names]
    plants = [_plants_of(e) for e in entries]
    try:
        g = mg.build_graph([e.motion for e in entries], names=names, threshold=threshold,
                           footplants=plants if any(p is not None for p in plants) else None)
    except mg.GraphError as exc:
        raise CommandError(str(exc)) from None
    ctx.store.globals["graph"] = g
    ctx.store.globals["graph_source_asf"] = entries[0].asf_path
    ctx.store.notify("graph", None)
    s = g.summary()
    text = (f"motion graph over {len(names)} motions ({s['frames']} frames): {s['transitions']} transitions "
            f"({s['transitions_between_motions']} between motions) of {s['candidates']} candidates below "
            f"{threshold:g} m, {s['nodes']} nodes; the largest strongly connected component holds "
            f"{s['component_frames']} frames" + ("; stance-matched" if s["stance_matched"] else "")
            + f" ({s['seconds']:.2f} s)")
    if s["transitions"] == 0:
        text += "\nwarning: no transitions: raise the threshold or add motions"
    return Reply(s, text)


def _add_result(ctx, g, rendered: "syn.Rendered", name: str, extra: dict):
    motion = rendered.motion
    msg = ""
    applied = False
    if ctx.store.settings.get("auto_footskate", True):
        motion, applied, msg = syn.cleanup_footskate(motion, rendered.footplants)
    entry = ctx.store.add_motion(motion, name, asf_path=ctx.store.globals.get("graph_source_asf"))
    if rendered.footplants is not None:
        fp = {p: rendered.footplants[p] for p in mg.FOOT_PARTS}
        fp["method"] = "graph"
        fp["frames"] = motion.n_frames
        entry.footplants = fp
    used = [int(t) for t in rendered.transitions]
    entry.state["graph"] = {
        "transitions": used, "blend_starts": [int(s) for s in rendered.blend_starts],
        "sources": sorted({g.names[int(m)] for m in set(rendered.source[:, 0].tolist())}),
        "footskate": msg, **extra,
    }
    ctx.store.selected = entry.name
    cross = sum(1 for t in used if g.src_motion[t] != g.dst_motion[t])
    data = {"name": entry.name, "frames": motion.n_frames, "seconds": motion.duration, "transitions": len(used),
            "transitions_between_motions": cross, "sources": entry.state["graph"]["sources"],
            "footskate_cleanup": applied, "footskate": msg, **extra}
    return entry, data, cross


@command("graph_walk", "graph_walk SECONDS [as NAME] [seed N]",
         "Synthesize a random walk on the motion graph (a new motion).", "graph_walk 30 as walk30", mutates=True)
def cmd_graph_walk(ctx, args):
    args, name, seed = _name_args(args, "SECONDS [as NAME]")
    if len(args) != 1:
        raise CommandError("expected SECONDS [as NAME]")
    secs = to_float(args[0], "seconds")
    if secs <= 0:
        raise CommandError(f"the duration must be positive, found {args[0]}")
    g = _graph(ctx)
    if seed is None:
        seed = int(ctx.store.globals.get("graph_walks", 0))
    ctx.store.globals["graph_walks"] = int(ctx.store.globals.get("graph_walks", 0)) + 1
    try:
        walk = syn.random_walk(g, secs, seed=seed)
        r = syn.render_walk(g, walk, name=name or "graph_walk", frames=int(round(secs * g.fps)))
    except mg.GraphError as exc:
        raise CommandError(str(exc)) from None
    entry, data, cross = _add_result(ctx, g, r, name or "graph_walk", {"seed": seed})
    text = (f"added {entry.name}: {data['frames']} frames ({data['seconds']:.2f} s), {data['transitions']} "
            f"transitions ({cross} between motions) over {len(data['sources'])} source motions"
            + (f"; {data['footskate']}" if data["footskate"] else ""))
    return Reply(data, text)


@command("graph_follow_path", "graph_follow_path MOTION_WITH_PATH [as NAME]",
         "Synthesize a walk on the motion graph whose root follows a motion's ground path.",
         "graph_follow_path 07_01.amc as along", mutates=True, complete=("motion",))
def cmd_graph_follow(ctx, args):
    args, name, _ = _name_args(args, "MOTION_WITH_PATH [as NAME]")
    if len(args) != 1:
        raise CommandError("expected MOTION_WITH_PATH [as NAME]")
    e = ctx.entry(args[0])
    g = _graph(ctx)
    path = e.motion.global_positions(metres=True)[:, 0][:, [0, 2]]
    try:
        walk, W0, _ = syn.follow_path(g, path)
        r = syn.render_walk(g, walk, name=name or "graph_path", start_transform=W0)
    except mg.GraphError as exc:
        raise CommandError(str(exc)) from None
    err = syn.path_error(r.motion, path)
    entry, data, cross = _add_result(ctx, g, r, name or "graph_path",
                                     {"path_of": e.name, "path_error_mean_m": err["mean"],
                                      "path_error_max_m": err["max"], "path_covered": err["covered"]})
    text = (f"added {entry.name}: {data['frames']} frames ({data['seconds']:.2f} s), {data['transitions']} "
            f"transitions ({cross} between motions); distance to the path of {e.name}: mean "
            f"{err['mean']:.3f} m, max {err['max']:.3f} m, {100 * err['covered']:.0f}% of it covered"
            + (f"; {data['footskate']}" if data["footskate"] else ""))
    return Reply(data, text)


@command("print_graph", "print_graph [all]", "Print the motion graph's nodes and edges (all: every edge).",
         "print_graph")
def cmd_print_graph(ctx, args):
    if args not in ([], ["all"]):
        raise CommandError("expected no argument or 'all'")
    g = _graph(ctx)
    s = g.summary()
    nodes = g.nodes()
    edges = g.edges()
    data = dict(s)
    data["node_list"] = [[g.names[m], f] for m, f in nodes]
    data["edge_list"] = edges
    lines = [f"motion graph: {len(s['motions'])} motions, {s['frames']} frames, window {s['window']} frames, "
             f"threshold {s['threshold']:g} m",
             f"  {s['transitions']} transitions ({s['transitions_between_motions']} between motions), "
             f"{s['nodes']} nodes, component {s['component_frames']} frames"]
    for m in s["motions"]:
        lines.append(f"  {m['name']}: {m['frames']} frames, {m['in_component']} in the component")
    show = edges if args == ["all"] else edges[:20]
    lines.append("edges (from motion:frame -> to motion:frame, distance m):")
    for ed in show:
        lines.append(f"  {ed['from'][0]}:{ed['from'][1]} -> {ed['to'][0]}:{ed['to'][1]}  {ed['distance']:.4f}")
    if len(show) < len(edges):
        lines.append(f"  ... {len(edges) - len(show)} more (print_graph all)")
    return Reply(data, "\n".join(lines))
