"""Signal-processing console commands: FFT filters and gains, multiresolution band gains,
band energies, reset, joint-limit clamping, and the period of a cyclic motion.

Every edit only changes the motion's signal state ``entry.state["signal"]`` (see
``mocapviewer.editing.signal``) and re-derives ``entry.motion`` from the signal *base* and
that state, inside the command's undo transaction; so edits compose (an FFT filter and band
gains on the same DOF), ``reset_signal`` restores exactly, and undo/redo is the store's.
The base is ``entry.original``, or, when another feature had already edited the motion
(a path edit) before the first signal edit, that edited motion (kept in the state as
``"base"``; Motions are immutable and shared by undo snapshots), so signal edits apply on top
of it and a full reset returns to it.  When another feature replaces the motion *after*
signal edits, the state is stale (its recorded output is no longer the entry's motion): the
next signal edit starts a new state whose base is that motion, which already contains the
earlier signal edits, so nothing another feature did is lost (``current_state``).
Gains and ratios are *set* (a slider's value), not multiplied: ``fft_gain M S 1`` undoes a
gain.  The state dict is replaced, never mutated, so undo snapshots stay independent.
"""
from __future__ import annotations

import copy

import numpy as np

from ..analysis.period import estimate_period
from ..editing import signal as sig
from .registry import CommandError, Reply, command, to_float, to_ratio

SIGNAL = "signal"


def _need(args, n, usage):
    if len(args) != n:
        raise CommandError(f"expected {usage}")


def get_state(entry) -> dict:
    """A copy of the entry's signal state (edit it, then ``derive``); a new state records the
    motion it starts from as its base when that is not the original."""
    st = current_state(entry)
    if st:
        base = st.get("base")
        st = copy.deepcopy({k: v for k, v in st.items() if k not in ("base", "output")})
        st["base"] = base
    else:
        was_baked = baked(entry)
        st = sig.empty_state()
        st["base"] = None if entry.motion is entry.original else entry.motion
        if was_baked:
            st["baked"] = True
    for k in ("fft", "bands", "clamped"):
        st.setdefault(k, {})
    return st


def current_state(entry):
    """The entry's signal state, or None when there is none or it is stale: when another
    feature (path editing, clean-up, ...) replaced the motion after the last signal edit, that
    motion, which already contains the earlier signal edits, becomes the base of the next
    ones, so no edit of another feature is ever lost."""
    st = entry.state.get(SIGNAL)
    if st and st.get("output") is not None and st["output"] is not entry.motion:
        return None
    return st


def baked(entry) -> bool:
    """True when the motion holds signal edits that no longer show in the state: another
    feature edited after them, so they are part of the base now (undo still removes them)."""
    st = entry.state.get(SIGNAL)
    return bool(st and (st.get("fft") or st.get("bands")) and current_state(entry) is None) or \
        bool((current_state(entry) or {}).get("baked"))


def base_of(entry):
    """The motion signal edits of this entry apply to (see the module doc)."""
    st = current_state(entry)
    if st:
        return st.get("base") or entry.original
    return entry.motion


def scope_channels(entry, scope: str) -> list[int]:
    try:
        return sig.parse_scope(base_of(entry).skeleton, scope)
    except sig.ScopeError as exc:
        raise CommandError(str(exc)) from None


def derive(store, entry, state: dict) -> dict:
    """Store ``state`` on the entry and replace its motion by original + state."""
    clamp = bool(store.settings.get("clamp_limits", True))
    base = state.get("base") or entry.original
    if base.fps != entry.original.fps:  # set_fps ran since the base was recorded
        base = base.with_fps(entry.original.fps)
        state = dict(state, base=base)
    try:
        motion, clamped = sig.apply_signal(base, state, clamp=clamp)
    except ValueError as exc:
        raise CommandError(str(exc)) from None
    state = dict(state)
    state["clamped"] = clamped
    # drop identity entries so the state stays small and "reset" is visible
    state["fft"] = {k: v for k, v in state["fft"].items() if not sig.is_identity_fft(v)}
    state["bands"] = {k: list(map(float, v)) for k, v in state["bands"].items() if any(g != 1.0 for g in v)}
    state["output"] = motion
    if state["fft"] or state["bands"] or state.get("baked"):
        entry.state[SIGNAL] = state
    else:
        entry.state.pop(SIGNAL, None)
    store.set_motion(entry.name, motion)
    store.notify(SIGNAL, entry.name)
    return clamped


def _labels(entry, cols):
    sk = base_of(entry).skeleton
    return [sig.channel_label(sk, c) for c in cols]


def _summary(entry, cols, clamped, extra=None) -> Reply:
    labels = _labels(entry, cols)
    data = {"motion": entry.name, "channels": labels,
            "clamped": {k: v for k, v in clamped.items()}}
    if extra:
        data.update(extra)
    n = sum(len(v) for v in clamped.values())
    text = f"{entry.name}: {len(labels)} channel(s) edited"
    if clamped:
        text += f"; clamped to joint limits in {n} interval(s) on {', '.join(sorted(clamped))}"
    return Reply(data, text)


def parse_bands(tok: str, nb: int) -> list[int]:
    """``6``, ``6-8``, ``6,7,8`` or ``all`` -> band indices (0..nb-1)."""
    t = tok.strip().lower()
    if t == "all":
        return list(range(nb))
    out = []
    for part in t.split(","):
        try:
            if "-" in part[1:]:
                a, b = part.split("-", 1) if not part.startswith("-") else (part, part)
                ks = list(range(int(a), int(b) + 1))
            else:
                ks = [int(part)]
        except ValueError:
            raise CommandError(f"expected a band number, a range like 6-8 or 'all', found {tok!r}") from None
        for k in ks:
            if not 0 <= k < nb:
                raise CommandError(f"band {k} is outside 0..{nb - 1} (this motion has {nb} bands; "
                                   f"band {nb - 1} is the low-pass G{nb - 1})")
        out += ks
    if not out:
        raise CommandError(f"no band in {tok!r}")
    return sorted(set(out))


@command("fft_filter", "fft_filter MOTION SCOPE RATIO",
         "Drop FFT components below RATIO x the fundamental's magnitude (0 removes the filter). "
         "SCOPE: JOINT.DOF, JOINT, a body part or ALL.",
         "fft_filter 07_01.amc ALL 0.1", mutates=True, complete=("motion", "scope"))
def cmd_fft_filter(ctx, args):
    _need(args, 3, "MOTION SCOPE RATIO")
    e = ctx.entry(args[0])
    cols = scope_channels(e, args[1])
    ratio = to_ratio(args[2])
    st = get_state(e)
    for k in _labels(e, cols):
        p = dict(st["fft"].get(k, {"ratio": None, "gain": 1.0}))
        p["ratio"] = ratio or None
        st["fft"][k] = p
    return _summary(e, cols, derive(ctx.store, e, st), {"ratio": ratio})


@command("fft_gain", "fft_gain MOTION SCOPE GAIN",
         "Multiply a scope's FFT components (all but the mean and drift) by GAIN (1 = none).",
         "fft_gain 07_01.amc lfemur.rx 1.25", mutates=True, complete=("motion", "scope"))
def cmd_fft_gain(ctx, args):
    _need(args, 3, "MOTION SCOPE GAIN")
    e = ctx.entry(args[0])
    cols = scope_channels(e, args[1])
    gain = to_float(args[2], "the gain")
    if abs(gain) > 100:
        raise CommandError(f"gain {gain:g} is outside [-100, 100]")
    st = get_state(e)
    for k in _labels(e, cols):
        p = dict(st["fft"].get(k, {"ratio": None, "gain": 1.0}))
        p["gain"] = gain
        st["fft"][k] = p
    return _summary(e, cols, derive(ctx.store, e, st), {"gain": gain})


@command("band_gain", "band_gain MOTION SCOPE BAND GAIN",
         "Set the gain of multiresolution band(s) BAND (a number, a range 6-8, a list 6,7,8 or all; "
         "band 0 is the finest, the last is the low-pass).",
         "band_gain 07_01.amc lowerback.ry 6-8 7.58", mutates=True, complete=("motion", "scope"))
def cmd_band_gain(ctx, args):
    _need(args, 4, "MOTION SCOPE BAND GAIN")
    e = ctx.entry(args[0])
    cols = scope_channels(e, args[1])
    nb = sig.n_bands(base_of(e).n_frames)
    ks = parse_bands(args[2], nb)
    gain = to_float(args[3], "the gain")
    if abs(gain) > 100:
        raise CommandError(f"gain {gain:g} is outside [-100, 100]")
    st = get_state(e)
    for k in _labels(e, cols):
        g = list(st["bands"].get(k, [1.0] * nb))
        for b in ks:
            g[b] = gain
        st["bands"][k] = g
    return _summary(e, cols, derive(ctx.store, e, st), {"bands": ks, "gain": gain})


@command("bands", "bands MOTION JOINT DOF",
         "Print the multiresolution band energies (mean square) of one DOF, with their gains.",
         "bands 07_01.amc lowerback ry", complete=("motion", "joint", "dof"))
def cmd_bands(ctx, args):
    _need(args, 3, "MOTION JOINT DOF")
    e = ctx.entry(args[0])
    c = scope_channels(e, f"{args[1]}.{args[2]}")[0]
    base = base_of(e)
    label = sig.channel_label(base.skeleton, c)
    b = sig.original_bands(base)[:, :, c]
    st = get_state(e)
    fp = st["fft"].get(label)
    if fp and not sig.is_identity_fft(fp):  # the band stage sees the FFT-edited curve
        from ..analysis.spectrum import fft_edit, linear_trend, rotation_mask, unwrap_degrees
        x = unwrap_degrees(base.channels[:, [c]], rotation_mask(base.skeleton)[[c]])
        z = fft_edit(x, ratio=fp.get("ratio"), gain=fp.get("gain", 1.0))
        tr = linear_trend(z)
        b = sig.bands(z - (tr - tr.mean(0)))[:, :, 0]
    en = sig.band_energies(b)
    nb = len(en)
    gains = st["bands"].get(label, [1.0] * nb)
    total = float(en.sum()) or 1.0
    rows = []
    for k in range(nb):
        kind = "L" if k < nb - 1 else "G"
        rows.append({"band": k, "kind": f"{kind}{k}", "energy": float(en[k]), "rms": float(np.sqrt(en[k])),
                     "share": float(en[k] / total), "gain": float(gains[k]),
                     # a band-pass L_k holds roughly periods of 2^(k+1)..2^(k+3) frames
                     "periods_frames": [2 ** (k + 1), 2 ** (k + 3)] if k < nb - 1 else [2 ** (k + 1), None]})
    lines = [f"{e.name} {label}: {nb} bands ({base.n_frames} frames)",
             "band  kind  energy      rms       share   gain"]
    for r in rows:
        lines.append(f"{r['band']:4d}  {r['kind']:4s}  {r['energy']:10.4g}  {r['rms']:8.4g}  {r['share']:6.1%}  {r['gain']:g}")
    return Reply({"motion": e.name, "channel": label, "bands": rows}, "\n".join(lines))


@command("reset_signal", "reset_signal MOTION [SCOPE]", "Remove the signal edits of a scope (all without one).",
         "reset_signal 07_01.amc", mutates=True, complete=("motion", "scope"))
def cmd_reset_signal(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [SCOPE]")
    e = ctx.entry(args[0])
    st = get_state(e)
    if len(args) == 1:
        cols = list(range(base_of(e).skeleton.n_channels))
    else:
        cols = scope_channels(e, args[1])
    for k in _labels(e, cols):
        st["fft"].pop(k, None)
        st["bands"].pop(k, None)
    return _summary(e, cols, derive(ctx.store, e, st), {"reset": True})


def _clamp_mutates(args):
    return len(args) >= 1


@command("clamp_limits", "clamp_limits [on|off]",
         "Show or set whether signal edits are clamped to the ASF joint limits (re-derives edited motions).",
         "clamp_limits off", mutates=_clamp_mutates)
def cmd_clamp_limits(ctx, args):
    if len(args) > 1:
        raise CommandError("expected [on|off]")
    if args:
        v = args[0].lower()
        if v not in ("on", "off", "true", "false", "1", "0"):
            raise CommandError(f"expected on or off, found {args[0]!r}")
        ctx.store.settings["clamp_limits"] = v in ("on", "true", "1")
        for e in list(ctx.store.motions.values()):
            if current_state(e):
                derive(ctx.store, e, get_state(e))
    on = bool(ctx.store.settings.get("clamp_limits", True))
    return Reply({"clamp_limits": on}, f"clamp_limits {'on' if on else 'off'}")


@command("signal_info", "signal_info MOTION", "Show a motion's signal edits and where clamping happened.",
         "signal_info 07_01.amc", complete=("motion",))
def cmd_signal_info(ctx, args):
    _need(args, 1, "MOTION")
    e = ctx.entry(args[0])
    st = get_state(e)
    data = {"motion": e.name, "bands_count": sig.n_bands(base_of(e).n_frames), "fft": st["fft"],
            "base": "original" if st.get("base") is None else "the motion as edited before the first signal edit",
            "bands": st["bands"], "clamped": st["clamped"], "earlier_edits_in_base": baked(e),
            "clamp_limits": bool(ctx.store.settings.get("clamp_limits", True))}
    lines = [f"{e.name}: {len(st['fft'])} FFT-edited, {len(st['bands'])} band-edited channel(s)"]
    if baked(e):
        lines.append("  earlier signal edits are part of the base (another feature edited after them; "
                     "undo removes them, reset_signal does not)")
    for k, p in sorted(st["fft"].items()):
        lines.append(f"  fft  {k}: ratio {p.get('ratio') or 0:g}, gain {p.get('gain', 1.0):g}")
    for k, g in sorted(st["bands"].items()):
        lines.append(f"  band {k}: " + " ".join(f"{v:g}" for v in g))
    for k, ivs in sorted(st["clamped"].items()):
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
        raise CommandError(f"expected JOINT DOF and/or a method (fft or autocorr), found {' '.join(args[1:])!r}")
    joint = dof = None
    if rest:
        joint, dof = rest
        scope_channels(e, f"{joint}.{dof}")
    r = estimate_period(e.motion, joint, dof, method)
    head = ("no period found" if r["period_frames"] is None else
            f"period {r['period_frames']:.1f} frames ({r['period_seconds']:.3f} s)")
    lines = [f"{e.name}: {head}"
             + f", method {method}, confidence {r['confidence']:.2f}",
             "joint       dof  fund.(cycles)  fft period  autocorr period"]
    for row in r["per_dof"]:
        cyc = row.get("fundamental_cycles")
        lines.append(f"{row['joint']:10s}  {row['dof']:3s}  {'-' if cyc is None else f'{cyc:.2f}':>13s}  "
                     f"{_fmt(row['fft_period']):>10s}  {_fmt(row['autocorr_period']):>15s}")
    return Reply(r, "\n".join(lines))
