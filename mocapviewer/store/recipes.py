"""Derived motions: blends, transitions, motion-graph walks and averaged motions keep the
recipe that made them (the command, its inputs and parameters), so they can be made again.

Each input is recorded with its version (``token_of``): a derived motion or averaged motion
whose input has changed since (an edit, other foot plants or stances, the input closed) is
*stale* (``stale_reasons``) and ``rebuild`` makes its source again from the recipe; its own
edit stack stays on top.  A recipe's builder returns the new source and what it inherited.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from ..analysis import footplants as fpm
from ..analysis import graph as mg
from ..editing import averaging as avgm
from ..editing import blend as blendm
from ..editing import synthesis as syn
from .entry import FootplantNotes, GraphRecord, MotionEntry, Recipe, freeze_plants, thaw_plants
from .evaluate import final_plants


class RecipeError(ValueError):
    pass


@dataclass(frozen=True)
class Built:
    motion: object
    plants: FootplantNotes
    info: dict


# ------------------------------------------------------------------ versions of inputs
def token_of(store, ref: tuple):
    """The version of an input (``("motion", name)`` or ``("averaged", id)``); None if gone."""
    kind, key = ref
    if kind == "motion":
        e = store.motions.get(key)
        return None if e is None else (e.stack_key(), e.plants, e.stances)
    a = store.averaged.get(key)
    return None if a is None else a.token


def tokens(store, inputs) -> tuple:
    return tuple(token_of(store, ref) for ref in inputs)


def stale_reasons(store, recipe: Recipe | None, _seen: frozenset = frozenset()) -> list[str]:
    """Why a derived motion no longer matches its inputs (empty: up to date), through the
    averaged motions it was made from: a change in their own sources counts too."""
    if recipe is None or recipe.kind == "file":
        return []
    out = []
    for ref, tok in zip(recipe.inputs, recipe.tokens):
        now = token_of(store, ref)
        what = ref[1] if ref[0] == "motion" else f"averaged motion {ref[1]}"
        if now is None:
            out.append(f"{what} is gone")
        elif now != tok:
            out.append(f"{what} has changed")
        elif ref[0] == "averaged" and ref not in _seen:
            below = stale_reasons(store, store.averaged[ref[1]].recipe, _seen | {ref})
            out += [f"{what}: {r}" for r in below]
    return out


def with_tokens(store, recipe: Recipe) -> Recipe:
    return Recipe(recipe.kind, recipe.inputs, recipe.params, tokens(store, recipe.inputs))


def _motion(store, ref) -> MotionEntry:
    if ref[0] != "motion" or ref[1] not in store.motions:
        raise RecipeError(f"motion {ref[1]!r} is not loaded")
    return store.motions[ref[1]]


def _averaged(store, ref):
    if ref[0] != "averaged" or ref[1] not in store.averaged:
        raise RecipeError(f"averaged motion {ref[1]} is gone")
    return store.averaged[ref[1]]


KIND_WORDS = {"blend": "blend", "transition": "transition", "graph_walk": "motion-graph walk",
              "graph_follow": "motion-graph path walk", "average": "average", "blend_averaged": "blend of averaged"}


def recipe_text(store, recipe) -> str:
    """How a derived motion was made, in words: its kind, its inputs by name and its parameters
    ("blend of 07_01.amc, drunk (averaged 1): part UPPER, ratio 0.6"); one home for the console's
    ``edits`` and the Edits panel."""
    names = [input_label(store, r) for r in recipe.inputs]
    if recipe.kind == "graph_follow" and names:  # the graph's motions, then the motion whose path it walks
        names[-1] = f"along the path of {names[-1]}"
    made = ", ".join(names)
    params = ", ".join(f"{k.replace('_', ' ')} {v:g}" if isinstance(v, float) else f"{k.replace('_', ' ')} {v}"
                       for k, v in recipe.params if k != "name")
    return f"{KIND_WORDS.get(recipe.kind, recipe.kind)} of {made}" + (f": {params}" if params else "")


def input_label(store, ref) -> str:
    """An input of a recipe as a person names it: a motion's name, an averaged motion's name
    and id ("drunk (averaged 1)"; its id alone once it is gone)."""
    if ref[0] == "averaged":
        a = store.averaged.get(ref[1])
        return f"{a.name} (averaged {ref[1]})" if a is not None else f"averaged motion {ref[1]} (gone)"
    return str(ref[1])


# ------------------------------------------------------------------ strikes (stances)
def strikes_of(entry: MotionEntry) -> tuple[dict, dict]:
    """({"left": [...], "right": [...]}, {"left": how, "right": how}): the given stance
    frames of each foot, else the strikes of its foot plants (heel and toe intervals merged;
    an interval starting at frame 0 is no strike), else, when only one foot is known, the
    midpoints between its strikes."""
    given = dict(zip(avgm.SIDES, entry.stances))
    out, how = {}, {}
    for side in avgm.SIDES:
        if given.get(side):
            out[side], how[side] = [int(f) for f in given[side]], "given"
    if len(out) < 2:
        fp = avgm.strikes_from_stances(fpm.stances(entry.effective_footplants()))
        for side in avgm.SIDES:
            if side not in out and fp.get(side):
                out[side], how[side] = fp[side], "foot plants"
    if len(out) == 1:
        side = next(iter(out))
        if len(out[side]) >= 2:
            other = "right" if side == "left" else "left"
            out[other], how[other] = avgm.complete_strikes(out)[other], "estimated (midpoints)"
    for side in avgm.SIDES:
        out.setdefault(side, [])
        how.setdefault(side, "unknown")
    return out, how


# ------------------------------------------------------------------ builders
def build(store, recipe: Recipe) -> Built:
    fn = BUILDERS.get(recipe.kind)
    if fn is None:
        raise RecipeError(f"a {recipe.kind!r} motion cannot be made again (it has no recipe)")
    try:
        return fn(store, recipe)
    except (blendm.BlendError, avgm.AveragingError, mg.GraphError) as exc:
        raise RecipeError(str(exc)) from None


def _blend(store, r: Recipe) -> Built:
    e = _motion(store, r.inputs[0])
    a = _averaged(store, r.inputs[1])
    strikes, how = strikes_of(e)
    if not strikes["left"] and not strikes["right"]:
        raise RecipeError(f"no stances known for {e.name}: give left_stances/right_stances or detect_footplants")
    res = blendm.blend(e.motion, a.data, r.param("part"), r.param("ratio"), strikes, cleanup=False,
                       name=r.param("name"))
    plants = FootplantNotes(method="inherited", inherited=final_plants(e), inherited_from=e.name)
    return Built(res.motion, plants, {"strikes": how, "messages": list(res.messages), "part": r.param("part"),
                                      "ratio": r.param("ratio")})


def _transition(store, r: Recipe) -> Built:
    ea, eb = _motion(store, r.inputs[0]), _motion(store, r.inputs[1])
    sa, _ = strikes_of(ea)
    sb, _ = strikes_of(eb)
    for e, s in ((ea, sa), (eb, sb)):
        if not s["left"] and not s["right"]:
            raise RecipeError(f"no stances known for {e.name}: give left_stances/right_stances or detect_footplants")
    length = int(r.param("length"))
    m, info = blendm.transition(ea.motion, eb.motion, int(r.param("frame_a")), length, sa, sb,
                                name=r.param("name"))
    rate = ea.motion.fps / eb.motion.fps  # (frames of B at the result's rate, A's)
    left_b = (eb.motion.n_frames - 1 - float(info["frame_b"])) * rate
    if left_b < length:
        raise RecipeError(f"{eb.name} has only {left_b:.0f} frames after the step it is aligned at "
                          f"(frame {info['frame_b']:.0f}); LENGTH {length} is longer")
    return Built(m, FootplantNotes(), dict(info))


def graph_plants(entry: MotionEntry):
    """The foot plants the graph's stance test reads (None: unknown)."""
    fp = entry.effective_footplants()
    return fp if any(fp.get(p) for p in mg.FOOT_PARTS) else None


def build_graph(store, recipe: Recipe):
    entries = [_motion(store, ref) for ref in recipe.inputs]
    plants = [graph_plants(e) for e in entries]
    return mg.build_graph([e.motion for e in entries], names=[e.name for e in entries],
                          threshold=recipe.param("threshold"),
                          footplants=plants if any(p is not None for p in plants) else None)


def _graph_for(store, inputs, threshold) -> mg.MotionGraph:
    """The store's graph when it was built from these inputs as they are now, else a new one."""
    g = store.graph
    rec = Recipe("graph", tuple(inputs), (("threshold", threshold),))
    if g is not None and g.recipe.inputs == rec.inputs and g.recipe.params == rec.params and \
            not stale_reasons(store, g.recipe):
        return g.graph
    return build_graph(store, rec)


def _rendered(r: Recipe, g, rendered, extra: dict) -> Built:
    fp = rendered.footplants
    plants = FootplantNotes(method="inherited", inherited=freeze_plants(fp) if fp is not None else None,
                            inherited_from="the motion graph")
    used = [int(t) for t in rendered.transitions]
    cross = sum(1 for t in used if g.src_motion[t] != g.dst_motion[t])
    info = {"transitions": used, "blend_starts": [int(s) for s in rendered.blend_starts],
            "sources": sorted({g.names[int(m)] for m in set(rendered.source[:, 0].tolist())}),
            "transitions_between_motions": cross, **extra}
    return Built(rendered.motion, plants, info)


def _graph_walk(store, r: Recipe) -> Built:
    g = _graph_for(store, r.inputs, r.param("threshold"))
    secs, seed = r.param("seconds"), r.param("seed")
    walk = syn.random_walk(g, secs, seed=seed)
    rend = syn.render_walk(g, walk, name=r.param("name"), frames=int(round(secs * g.fps)))
    return _rendered(r, g, rend, {"seed": seed})


def _graph_follow(store, r: Recipe) -> Built:
    *inputs, path_ref = r.inputs
    g = _graph_for(store, inputs, r.param("threshold"))
    e = _motion(store, path_ref)
    path = e.motion.global_positions(metres=True)[:, 0][:, [0, 2]]
    walk, W0, _ = syn.follow_path(g, path)
    rend = syn.render_walk(g, walk, name=r.param("name"), start_transform=W0)
    err = syn.path_error(rend.motion, path)
    return _rendered(r, g, rend, {"path_of": e.name, "path_error_mean_m": err["mean"],
                                  "path_error_max_m": err["max"], "path_covered": err["covered"]})


BUILDERS = {"blend": _blend, "transition": _transition, "graph_walk": _graph_walk, "graph_follow": _graph_follow}


# ------------------------------------------------------------------ averaged motions
def build_averaged(store, recipe: Recipe):
    """(AveragedMotion, how the strikes were found) for an ``average`` or ``blend_averaged``."""
    try:
        if recipe.kind == "average":
            e = _motion(store, recipe.inputs[0])
            strikes, how = strikes_of(e)
            try:
                return avgm.average_motion(e.motion, strikes, source=e.name), how
            except avgm.AveragingError as exc:
                raise RecipeError(f"{exc} (strikes: left {how['left']}, right {how['right']})") from None
        if recipe.kind == "blend_averaged":
            a, b = _averaged(store, recipe.inputs[0]), _averaged(store, recipe.inputs[1])
            name = recipe.param("name")
            return avgm.blend_averaged(a.data.with_name(a.name), b.data.with_name(b.name),
                                       recipe.param("ratio"), name), {}
    except avgm.AveragingError as exc:
        raise RecipeError(str(exc)) from None
    raise RecipeError(f"an averaged motion from {recipe.kind!r} cannot be made again")


def rebuild_stale_inputs(store, recipe: Recipe, _seen: frozenset = frozenset()) -> list[str]:
    """Rebuild, deepest first, the inputs of a recipe that are stale themselves (a derived
    motion or averaged motion whose own inputs changed): rebuilding what is made from them
    alone would leave it stale through them.  One that cannot be rebuilt (its own input
    closed) is used as it is.  Returns what was done, in words."""
    done = []
    for ref in recipe.inputs:
        if ref in _seen:
            continue
        if ref[0] == "averaged" and ref[1] in store.averaged:
            inner = store.averaged[ref[1]].recipe
        elif ref[0] == "motion" and ref[1] in store.motions:
            inner = store.motions[ref[1]].recipe
        else:
            continue
        if inner is None or inner.kind == "file" or not stale_reasons(store, inner):
            continue
        done += rebuild_stale_inputs(store, inner, _seen | {ref})
        what = f"averaged motion {ref[1]}" if ref[0] == "averaged" else ref[1]
        try:
            (_rebuild_averaged if ref[0] == "averaged" else _rebuild_motion)(store, ref[1])
        except RecipeError as exc:
            done.append(f"{what} used as it is ({exc})")
        else:
            done.append(what)
    return done


def rebuild_motion(store, name: str) -> tuple[MotionEntry, list[str]]:
    """Make a derived motion's source again from its recipe and the inputs as they are now,
    its stale inputs rebuilt first; (the entry, what else was rebuilt)."""
    e = store.get(name)
    if e.recipe is None or e.recipe.kind == "file":
        raise RecipeError(f"{name} was loaded from a file: there is nothing to rebuild")
    first = rebuild_stale_inputs(store, e.recipe, frozenset({("motion", name)}))
    return _rebuild_motion(store, name), first


def _rebuild_motion(store, name: str) -> MotionEntry:
    e = store.get(name)
    built = build(store, e.recipe)
    src = built.motion.with_channels(built.motion.channels, name=name)
    notes = FootplantNotes(method=e.plants.method if built.plants.method != "inherited" else "inherited",
                           overrides=e.plants.overrides, inherited=built.plants.inherited,
                           inherited_from=built.plants.inherited_from)
    return store.replace(name, source=src, plants=notes, recipe=with_tokens(store, e.recipe),
                         info=MappingProxyType(built.info))


def rebuild_averaged(store, aid: int) -> tuple:
    """``rebuild_motion`` for an averaged motion: (it, what else was rebuilt first)."""
    a = store.averaged[aid]
    if a.recipe is None:
        raise RecipeError(f"averaged motion {a.id} ({a.name}) was loaded from a file: nothing to rebuild")
    first = rebuild_stale_inputs(store, a.recipe, frozenset({("averaged", aid)}))
    return _rebuild_averaged(store, aid), first


def _rebuild_averaged(store, aid: int):
    a = store.averaged[aid]
    data, _ = build_averaged(store, a.recipe)
    return store.replace_averaged(aid, data=data.with_name(a.name), recipe=with_tokens(store, a.recipe))


def graph_record(store, names, threshold) -> GraphRecord:
    rec = with_tokens(store, Recipe("graph", tuple(("motion", n) for n in names), (("threshold", threshold),)))
    g = build_graph(store, rec)
    return GraphRecord(g, rec, store.motions[names[0]].asf_path)


__all__ = ["RecipeError", "Built", "build", "rebuild_motion", "rebuild_averaged", "rebuild_stale_inputs", "stale_reasons", "strikes_of",
           "tokens", "with_tokens", "graph_record", "build_averaged", "thaw_plants"]
