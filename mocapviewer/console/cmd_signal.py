"""Signal-processing console commands (issue: FFT filters, bands, period). Owned by that feature."""
from __future__ import annotations

from .registry import CommandError, NotAvailable, command, to_float, to_int


def _need(args, n, usage):
    if len(args) != n:
        raise CommandError(f"expected {usage}")


@command("fft_filter", "fft_filter MOTION SCOPE RATIO", "Drop FFT components below RATIO x the fundamental's magnitude.",
         "fft_filter 07_01.amc ALL 0.1", mutates=True, complete=("motion", "scope"))
def cmd_fft_filter(ctx, args):
    _need(args, 3, "MOTION SCOPE RATIO")
    ctx.entry(args[0]); to_float(args[2], "the ratio")
    raise NotAvailable("FFT filtering")


@command("fft_gain", "fft_gain MOTION SCOPE GAIN", "Multiply a DOF's FFT components by GAIN.",
         "fft_gain 07_01.amc lfemur.rx 1.25", mutates=True, complete=("motion", "scope"))
def cmd_fft_gain(ctx, args):
    _need(args, 3, "MOTION SCOPE GAIN")
    ctx.entry(args[0]); to_float(args[2], "the gain")
    raise NotAvailable("FFT gains")


@command("band_gain", "band_gain MOTION SCOPE BAND GAIN", "Set the gain of one multi-resolution band.",
         "band_gain 07_01.amc lowerback.ry 6 7.58", mutates=True, complete=("motion", "scope"))
def cmd_band_gain(ctx, args):
    _need(args, 4, "MOTION SCOPE BAND GAIN")
    ctx.entry(args[0]); to_int(args[2], "the band"); to_float(args[3], "the gain")
    raise NotAvailable("multi-resolution bands")


@command("bands", "bands MOTION JOINT DOF", "Print the band energies of one DOF.", "bands 07_01.amc lowerback ry",
         complete=("motion", "joint", "dof"))
def cmd_bands(ctx, args):
    _need(args, 3, "MOTION JOINT DOF")
    ctx.entry(args[0])
    raise NotAvailable("multi-resolution bands")


@command("reset_signal", "reset_signal MOTION [SCOPE]", "Undo all signal edits of a scope.", "reset_signal 07_01.amc",
         mutates=True, complete=("motion", "scope"))
def cmd_reset_signal(ctx, args):
    if len(args) not in (1, 2):
        raise CommandError("expected MOTION [SCOPE]")
    ctx.entry(args[0])
    raise NotAvailable("signal editing")


@command("period", "period MOTION [JOINT DOF] [fft|autocorr]", "Estimate the period of a cyclic motion.",
         "period 07_01.amc", complete=("motion", "joint", "dof"))
def cmd_period(ctx, args):
    if not 1 <= len(args) <= 4:
        raise CommandError("expected MOTION [JOINT DOF] [METHOD]")
    ctx.entry(args[0])
    raise NotAvailable("period detection")
