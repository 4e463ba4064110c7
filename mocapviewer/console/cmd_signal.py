"""Signal-processing console commands: FFT filters and gains, multiresolution band gains,
band energies, reset, joint-limit clamping, and the period of a cyclic motion.

All signal edits of a motion live in ONE layer of its edit stack (``SignalParams``): a
command sets the values of that layer (a slider's value, not a product: ``fft_gain M S 1``
undoes a gain), adding the layer on top of the stack the first time.  The layer reads the
motion below it, so an edit of another layer below re-evaluates it and never bakes it in;
``reset_signal`` takes values out of the layer, and the layer goes when nothing is left.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..analysis.period import estimate_period
from ..analysis.spectrum import fft_edit, linear_trend, rotation_mask, unwrap_degrees
from ..editing import signal as sig
from ..io.errors import quote
from ..store import SignalParams
from ..store import evaluate as ev
from ..store.edits import MAX_GAIN
from .registry import CommandError, Reply, command, failed, to_float, to_ratio


def _need(args, n, usage):
    if len(args) != n:
        raise CommandError(f"expected {usage}")


def signal_layer(store, name):
    """(index, SignalParams) of a motion's signal layer; (None, empty params) without one."""
    i, e = store.layer(name, "signal")
    if e is None:
        return None, SignalParams(clamp=bool(store.settings.get("clamp_limits", True)))
    return i, e.params


def signal_input(entry):
    """The motion the signal layer reads: the one below it (or the current one, where a new
    layer would go)."""
    i = entry.layer_index("signal")
    return entry.motion if i is None else ev.input_of(entry, i)


def scope_channels(entry, scope: str) -> list[int]:
    try:
        return sig.parse_scope(entry.source.skeleton, scope)
    except sig.ScopeError as exc:
        raise CommandError(str(exc)) from None


def labels(entry, cols) -> list[str]:
    return [sig.channel_label(entry.source.skeleton, c) for c in cols]


def set_signal(ctx, entry, params: SignalParams) -> dict:
    """Give the motion's signal layer these values (dropping the layer when they are empty);
    returns where clamping happened."""
    store = ctx.store
    i, _ = store.layer(entry.name, "signal")
    if params.empty:
        if i is not None:
            store.remove_layer(entry.name, i)
        return {}
    e = store.set_layer(entry.name, "signal", params)
    step = ev.evaluate(e).steps[e.layer_index("signal")]
    if step.error:
        raise failed(f"{e.name}: {step.error}")
    return dict(step.info.get("clamped", {}))


def _summary(entry, cols, clamped, extra=None, done: str | None = None) -> Reply:
    names = labels(entry, cols)
    data = {"motion": entry.name, "channels": names, "clamped": dict(clamped)}
    if extra:
        data.update(extra)
    n = sum(len(v) for v in clamped.values())
    text = f"{entry.name}: {done} on {len(names)} channel(s)" if done else \
        f"{entry.name}: {len(names)} channel(s) edited"
    if clamped:
        text += f"; clamped to joint limits in {n} interval(s) on {', '.join(sorted(clamped))}"
    return Reply(data, text)


MAX_BAND_TOKEN = 64


def parse_bands(tok: str, nb: int) -> list[int]:
    """``6``, ``6-8``, ``6,7,8`` or ``all`` -> band indices (0..nb-1), checked before any
    range is built."""
    t = tok.strip().lower()
    if t == "all":
        return list(range(nb))
    if len(t) > MAX_BAND_TOKEN:
        raise CommandError(f"expected a band number, a range like 6-8 or 'all', found {quote(tok)}")
    out = []
    for part in t.split(","):
        a, dash, b = part.partition("-")
        if not (a.isascii() and a.isdigit() and (not dash or (b.isascii() and b.isdigit()))):
            raise CommandError(f"expected a band number, a range like 6-8 or 'all', found {quote(tok)}")
        lo, hi = int(a), int(b) if dash else int(a)
        for k in (lo, hi):
            if not 0 <= k < nb:
                raise CommandError(f"band {k} is outside 0..{nb - 1} (this motion has {nb} bands; "
                                   f"band {nb - 1} is the low-pass G{nb - 1})")
        out += list(range(lo, hi + 1))
    if not out:
        raise CommandError(f"no band in {quote(tok)}")
    return sorted(set(out))


def _gain(tok: str) -> float:
    g = to_float(tok, "the gain")
    if abs(g) > MAX_GAIN:
        raise CommandError(f"gain {g:g} is outside [-{MAX_GAIN:g}, {MAX_GAIN:g}]")
    return g


@command("fft_filter", "fft_filter MOTION SCOPE RATIO",
         "Drop FFT components below RATIO x the fundamental's magnitude (0 removes the filter). "
         "SCOPE: JOINT.DOF, JOINT, a body part or ALL.",
         "fft_filter 07_01.amc ALL 0.1", mutates=True, complete=("motion", "scope"))
def cmd_fft_filter(ctx, args):
    _need(args, 3, "MOTION SCOPE RATIO")
    e = ctx.entry(args[0])
    cols = scope_channels(e, args[1])
    ratio = to_ratio(args[2])
    _, p = signal_layer(ctx.store, e.name)
    clamped = set_signal(ctx, e, p.with_fft(labels(e, cols), ratio=ratio))
    return _summary(e, cols, clamped, {"ratio": ratio})


@command("fft_gain", "fft_gain MOTION SCOPE GAIN",
         "Multiply a scope's FFT components (all but the mean and drift) by GAIN (1 = none).",
         "fft_gain 07_01.amc lfemur.rx 1.25", mutates=True, complete=("motion", "scope"))
def cmd_fft_gain(ctx, args):
    _need(args, 3, "MOTION SCOPE GAIN")
    e = ctx.entry(args[0])
    cols = scope_channels(e, args[1])
    gain = _gain(args[2])
    _, p = signal_layer(ctx.store, e.name)
    clamped = set_signal(ctx, e, p.with_fft(labels(e, cols), gain=gain))
    return _summary(e, cols, clamped, {"gain": gain})


@command("band_gain", "band_gain MOTION SCOPE BAND GAIN",
         "Set the gain of multiresolution band(s) BAND (a number, a range 6-8, a list 6,7,8 or all; "
         "band 0 is the finest, the last is the low-pass, which holds the mean pose: its gain scales that too).",
         "band_gain 07_01.amc lowerback.ry 6-8 7.58", mutates=True, complete=("motion", "scope"))
def cmd_band_gain(ctx, args):
    _need(args, 4, "MOTION SCOPE BAND GAIN")
    e = ctx.entry(args[0])
    cols = scope_channels(e, args[1])
    nb = sig.n_bands(signal_input(e).n_frames)
    ks = parse_bands(args[2], nb)
    gain = _gain(args[3])
    _, p = signal_layer(ctx.store, e.name)
    clamped = set_signal(ctx, e, p.with_bands(labels(e, cols), ks, gain, nb))
    # every band back to 1 ("reset bands" in the Signal panel): said so; one band of several is an edit
    done = "band gains set back to 1" if gain == 1.0 and sorted(ks) == list(range(nb)) else None
    return _summary(e, cols, clamped, {"bands": ks, "gain": gain}, done)


def band_rows(entry, label: str, c: int) -> tuple[list[dict], object]:
    """The band energies of one channel of the signal layer's input (after its FFT edit,
    which the band stage sees), with the gains in effect."""
    base = signal_input(entry)
    _, p = signal_layer_of(entry)
    ratio, gain = p.fft_of(label)
    if ratio or gain != 1.0:
        x = unwrap_degrees(base.channels[:, [c]], rotation_mask(base.skeleton)[[c]])
        z = fft_edit(x, ratio=ratio, gain=gain)
        tr = linear_trend(z)
        b = sig.bands(z - (tr - tr.mean(0)))[:, :, 0]
    else:
        b = sig.channel_bands(base, c)
    en = sig.band_energies(b)
    nb = len(en)
    gains = p.gains_of(label, nb)
    total = float(en.sum()) or 1.0
    rows = []
    for k in range(nb):
        kind = "L" if k < nb - 1 else "G"
        rows.append({"band": k, "kind": f"{kind}{k}", "energy": float(en[k]), "rms": float(np.sqrt(en[k])),
                     "share": float(en[k] / total), "gain": float(gains[k]),
                     # a band-pass L_k holds roughly periods of 2^(k+1)..2^(k+3) frames
                     "periods_frames": [2 ** (k + 1), 2 ** (k + 3)] if k < nb - 1 else [2 ** (k + 1), None]})
    return rows, base


def signal_layer_of(entry):
    i = entry.layer_index("signal")
    return (None, SignalParams()) if i is None else (i, entry.edits[i].params)


@command("bands", "bands MOTION JOINT DOF",
         "Print the multiresolution band energies (mean square) of one DOF, with their gains.",
         "bands 07_01.amc lowerback ry", complete=("motion", "joint", "dof"))
def cmd_bands(ctx, args):
    _need(args, 3, "MOTION JOINT DOF")
    e = ctx.entry(args[0])
    c = scope_channels(e, f"{args[1]}.{args[2]}")[0]
    label = sig.channel_label(e.source.skeleton, c)
    rows, base = band_rows(e, label, c)
    lines = [f"{e.name} {label}: {len(rows)} bands ({base.n_frames} frames)",
             "band  kind  energy      rms       share   gain"]
    for r in rows:
        lines.append(f"{r['band']:4d}  {r['kind']:4s}  {r['energy']:10.4g}  {r['rms']:8.4g}  {r['share']:6.1%}  {r['gain']:g}")
    return Reply({"motion": e.name, "channel": label, "bands": rows}, "\n".join(lines))


@command("reset_signal", "reset_signal MOTION [SCOPE]",
         "Remove the signal edits of a scope (all without one: the signal layer goes).",
         "reset_signal 07_01.amc", mutates=True, complete=("motion", "scope"))
def cmd_reset_signal(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [SCOPE]")
    e = ctx.entry(args[0])
    cols = list(range(e.source.skeleton.n_channels)) if len(args) == 1 else scope_channels(e, args[1])
    _, p = signal_layer(ctx.store, e.name)
    scope = labels(e, cols)
    reset = [k for k in scope if k in p.channels]
    set_signal(ctx, e, p.without(scope))
    data = {"motion": e.name, "channels": reset, "reset": True}
    return Reply(data, f"{e.name}: signal edits removed from {len(reset)} channel(s)"
                       + (f": {', '.join(reset)}" if 0 < len(reset) <= 6 else ""))


@command("clamp_limits", "clamp_limits [on|off]",
         "Show or set whether signal edits are clamped to the ASF joint limits (every motion's signal "
         "layer, and new ones).", "clamp_limits off", mutates=lambda args: len(args) >= 1)
def cmd_clamp_limits(ctx, args):
    if len(args) > 1:
        raise CommandError("expected [on|off]")
    if args:
        v = args[0].lower()
        if v not in ("on", "off", "true", "false", "1", "0"):
            raise CommandError(f"expected on or off, found {quote(args[0])}")
        on = v in ("on", "true", "1")
        ctx.store.set_setting("clamp_limits", on)
        for e in list(ctx.store.motions.values()):
            i, layer = ctx.store.layer(e.name, "signal")
            if layer is not None and layer.params.clamp != on:
                edits = list(e.edits)
                edits[i] = replace(layer, params=replace(layer.params, clamp=on))
                ctx.store.replace(e.name, edits=tuple(edits))
    on = bool(ctx.store.settings.get("clamp_limits", True))
    return Reply({"clamp_limits": on}, f"clamp_limits {'on' if on else 'off'}")


def layer_words(i: int, n: int) -> str:
    """Where a signal layer sits, numbered from 0 as the Edits list and its commands number them."""
    return f"signal layer #{i} in the edit stack ({n} layer{'s' if n != 1 else ''})"


@command("signal_info", "signal_info MOTION", "Show a motion's signal edits and where clamping happened.",
         "signal_info 07_01.amc", complete=("motion",))
def cmd_signal_info(ctx, args):
    _need(args, 1, "MOTION")
    e = ctx.entry(args[0])
    i, p = signal_layer_of(e)
    step = ev.evaluate(e).steps[i] if i is not None else None
    clamped = dict(step.info.get("clamped", {})) if step is not None else {}
    fft = {k: {"ratio": r, "gain": g} for k, r, g in p.fft}
    bands = {k: list(g) for k, g in p.bands}
    data = {"motion": e.name, "layer": i, "enabled": bool(step and step.active),
            "bands_count": sig.n_bands(signal_input(e).n_frames), "fft": fft, "bands": bands,
            "clamped": clamped, "clamp": p.clamp, "clamp_limits": bool(ctx.store.settings.get("clamp_limits", True))}
    where = "no signal layer" if i is None else layer_words(i, len(e.edits)) + (
        "" if step.active else " (switched off)")
    lines = [f"{e.name}: {len(fft)} FFT-edited, {len(bands)} band-edited channel(s) ({where})"]
    for k, q in sorted(fft.items()):
        lines.append(f"  fft  {k}: ratio {q['ratio'] or 0:g}, gain {q['gain']:g}")
    for k, g in sorted(bands.items()):
        lines.append(f"  band {k}: " + " ".join(f"{v:g}" for v in g))
    for k, ivs in sorted(clamped.items()):
        lines.append(f"  clamped {k}: " + ", ".join(f"{a}..{b}" for a, b in ivs))
    return Reply(data, "\n".join(lines))


def _fmt(p):
    return "no period" if p is None else f"{p:.1f}"


@command("period", "period MOTION [JOINT DOF] [fft|autocorr]",
         "Estimate the period of a cyclic motion (frames and seconds) with the per-DOF table.",
         "period 07_01.amc", complete=("motion", "joint", "dof"))
def cmd_period(ctx, args):
    if not 1 <= len(args) <= 4:
        raise CommandError("expected MOTION [JOINT DOF] [METHOD]")
    e = ctx.entry(args[0])
    rest = list(args[1:])
    method = "autocorr"
    if rest and rest[-1].lower() in ("fft", "autocorr") and len(rest) in (1, 3):
        method = rest.pop().lower()
    if len(rest) not in (0, 2):
        raise CommandError(f"expected JOINT DOF and/or a method (fft or autocorr), found {quote(' '.join(args[1:]))}")
    joint = dof = None
    if rest:
        joint, dof = rest
        scope_channels(e, f"{joint}.{dof}")
    r = estimate_period(e.motion, joint, dof, method)
    head = ("no period found" if r["period_frames"] is None else
            f"period {r['period_frames']:.1f} frames ({r['period_seconds']:.3f} s)")
    w = max([10] + [len(row["joint"]) for row in r["per_dof"]])  # the longest joint name sets the column
    lines = [f"{e.name}: {head}"
             + f", method {method}, confidence {r['confidence']:.2f}",
             f"{'joint':{w}s}  dof  fund.(cycles)  fft period  autocorr period"]
    for row in r["per_dof"]:
        cyc = row.get("fundamental_cycles")
        lines.append(f"{row['joint']:{w}s}  {row['dof']:3s}  {'-' if cyc is None else f'{cyc:.2f}':>13s}  "
                     f"{_fmt(row['fft_period']):>10s}  {_fmt(row['autocorr_period']):>15s}")
    return Reply(r, "\n".join(lines))
