"""Motion-graph console commands (Kovar et al. 2002; see mocapviewer/analysis/graph.py).

``build_graph MOTION... [THRESHOLD]`` builds the graph over the current (edited) versions of
the motions, with the stance test when their foot plants are known (detected on the fly when
detection has not run), and keeps it in the document (``store.graph``, with the recipe it was
built from; undoable).  THRESHOLD is the largest RMS point distance of a
transition, in metres (default 0.06).

``graph_walk SECONDS [as NAME] [seed N]`` adds a random walk on the graph to the store;
``graph_follow_path MOTION_WITH_PATH [as NAME]`` adds a walk whose root follows the ground
path of MOTION_WITH_PATH (its current root trajectory: an edited path counts);
``print_graph`` prints the nodes and edges.  Synthesized motions are derived (their recipe: the
graph's inputs, threshold, seconds and seed, or the path's motion), inherit their foot plants
from the sources and get a footskate clean-up layer when the ``auto_footskate`` setting is on.
"""
from __future__ import annotations

from ..analysis import graph as mg
from ..io.errors import quote
from ..io.limits import MAX_METRES, MAX_SECONDS
from ..store import Recipe
from ..store import recipes as rc
from .cmd_blend import add_derived, cleanup_note
from .cmd_core import split_as
from .registry import CommandError, Reply, command, failed, to_float, to_int


def _graph(ctx):
    g = ctx.store.graph
    if g is None:
        raise CommandError("no motion graph yet (run build_graph MOTION... first)")
    return g


def _name_args(ctx, args, what):
    """Split a trailing ``as NAME`` and ``seed N`` off the arguments (in either order)."""
    name, seed = None, None
    args = list(args)
    changed = True
    while changed:
        changed = False
        if len(args) >= 2 and args[-2] == "as":
            args, name = split_as(args, ctx)
            changed = True
        if len(args) >= 2 and args[-2] == "seed":
            seed, args = to_int(args[-1], "the seed"), args[:-2]
            if not 0 <= seed < 2 ** 32:
                raise CommandError(f"the seed must lie in 0..{2 ** 32 - 1}, found {seed}")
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
        if not 0 < threshold <= MAX_METRES:
            raise CommandError(f"the threshold must be positive and at most {MAX_METRES:g} metres, found {threshold:g}")
    if not names:
        raise CommandError("expected at least one motion")
    if len(set(names)) != len(names):
        raise CommandError("a motion is listed twice")
    for n in names:
        ctx.entry(n)
    try:
        rec = rc.graph_record(ctx.store, names, threshold)
    except mg.GraphError as exc:
        raise failed(str(exc)) from None
    ctx.store.set_graph(rec)
    s = rec.graph.summary()
    text = (f"motion graph over {len(names)} motions ({s['frames']} frames): {s['transitions']} transitions "
            f"({s['transitions_between_motions']} between motions) of {s['candidates']} candidates below "
            f"{threshold:g} m, {s['nodes']} nodes; the largest strongly connected component holds "
            f"{s['component_frames']} frames" + ("; stance-matched" if s["stance_matched"] else "")
            + f" ({s['seconds']:.2f} s)")
    if s["transitions"] == 0:
        text += "\nwarning: no transitions: raise the threshold or add motions"
    return Reply(s, text)


def _add_walk(ctx, kind: str, inputs: tuple, params: tuple, name: str):
    g = _graph(ctx)
    new_name = ctx.store.unique_name(name)
    recipe = Recipe(kind, tuple(inputs), tuple(params) + (("name", new_name),))
    cleanup = bool(ctx.store.settings.get("auto_footskate", True))
    entry, built = add_derived(ctx, recipe, new_name, cleanup=cleanup, asf=g.source_asf,
                               place=kind != "graph_follow")  # (a walk along a path stays on it)
    msg = cleanup_note(entry)
    data = {"name": entry.name, "frames": entry.motion.n_frames, "seconds": entry.motion.duration,
            "transitions": len(built.info["transitions"]), **{k: v for k, v in built.info.items()
                                                               if k not in ("transitions", "blend_starts")},
            "footskate_cleanup": msg == "footskate clean-up applied", "footskate": msg}
    return entry, data


@command("graph_walk", "graph_walk SECONDS [as NAME] [seed N]",
         "Synthesize a random walk on the motion graph (a new motion).", "graph_walk 30 as walk30", mutates=True)
def cmd_graph_walk(ctx, args):
    args, name, seed = _name_args(ctx, args, "SECONDS [as NAME]")
    if len(args) != 1:
        raise CommandError("expected SECONDS [as NAME]")
    secs = to_float(args[0], "seconds")
    if not 0 < secs <= MAX_SECONDS:
        raise CommandError(f"the duration must lie in (0, {MAX_SECONDS:g}] seconds, found {quote(args[0])}")
    g = _graph(ctx)
    count = ctx.store.count_graph_walk()
    seed = count if seed is None else seed
    params = (("threshold", g.recipe.param("threshold")), ("seconds", secs), ("seed", seed))
    entry, data = _add_walk(ctx, "graph_walk", g.recipe.inputs, params, name or "graph_walk")
    text = (f"added {entry.name}: {data['frames']} frames ({data['seconds']:.2f} s), {data['transitions']} "
            f"transitions ({data['transitions_between_motions']} between motions) over {len(data['sources'])} "
            f"source motions" + (f"; {data['footskate']}" if data["footskate"] else ""))
    return Reply(data, text)


@command("graph_follow_path", "graph_follow_path MOTION_WITH_PATH [as NAME]",
         "Synthesize a walk on the motion graph whose root follows a motion's ground path.",
         "graph_follow_path 07_01.amc as along", mutates=True, complete=("motion",))
def cmd_graph_follow(ctx, args):
    args, name, _ = _name_args(ctx, args, "MOTION_WITH_PATH [as NAME]")
    if len(args) != 1:
        raise CommandError("expected MOTION_WITH_PATH [as NAME]")
    e = ctx.entry(args[0])
    g = _graph(ctx)
    params = (("threshold", g.recipe.param("threshold")),)
    entry, data = _add_walk(ctx, "graph_follow", g.recipe.inputs + (("motion", e.name),), params,
                            name or "graph_path")
    text = (f"added {entry.name}: {data['frames']} frames ({data['seconds']:.2f} s), {data['transitions']} "
            f"transitions ({data['transitions_between_motions']} between motions); distance to the path of "
            f"{e.name}: mean {data['path_error_mean_m']:.3f} m, max {data['path_error_max_m']:.3f} m, "
            f"{100 * data['path_covered']:.0f}% of it covered"
            + (f"; {data['footskate']}" if data["footskate"] else ""))
    return Reply(data, text)


@command("print_graph", "print_graph [all]", "Print the motion graph's nodes and edges (all: every edge).",
         "print_graph")
def cmd_print_graph(ctx, args):
    if args not in ([], ["all"]):
        raise CommandError("expected no argument or 'all'")
    g = _graph(ctx).graph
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
