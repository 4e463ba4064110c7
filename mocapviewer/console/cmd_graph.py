"""Motion-graph console commands (issue: motion graphs). Owned by that feature."""
from __future__ import annotations

from .registry import CommandError, NotAvailable, command, to_float


@command("build_graph", "build_graph MOTION... [THRESHOLD]", "Build a motion graph over motions.",
         "build_graph 07_01.amc 07_02.amc", mutates=True, complete=("motion",))
def cmd_build_graph(ctx, args):
    if not args:
        raise CommandError("expected MOTION... [THRESHOLD]")
    for a in args:
        if a not in ctx.store.motions:
            try:
                to_float(a, "the threshold")
            except CommandError:
                ctx.entry(a)
    raise NotAvailable("motion graphs")


@command("graph_walk", "graph_walk SECONDS [as NAME]", "Synthesize a random walk on the motion graph.",
         "graph_walk 30", mutates=True)
def cmd_graph_walk(ctx, args):
    if not args:
        raise CommandError("expected SECONDS [as NAME]")
    to_float(args[0], "seconds")
    raise NotAvailable("motion graphs")


@command("graph_follow_path", "graph_follow_path MOTION_WITH_PATH [as NAME]", "Synthesize a walk along a path.",
         "graph_follow_path 07_01.amc", mutates=True, complete=("motion",))
def cmd_graph_follow(ctx, args):
    if not args:
        raise CommandError("expected MOTION_WITH_PATH [as NAME]")
    ctx.entry(args[0])
    raise NotAvailable("motion graphs")


@command("print_graph", "print_graph", "Print the motion graph's nodes and edges.", "print_graph")
def cmd_print_graph(ctx, args):
    raise NotAvailable("motion graphs")
