"""ASF + AMC files to a ``Motion``: ``load``, and which ASF goes with an AMC.

The readers (``asf``, ``amc``) build core's model; this module puts the two together, so core
never reads files itself.
"""
from __future__ import annotations

import os
import threading
import time
from pathlib import Path

from ..core.motion import DEFAULT_FPS, Motion
from .amc import read_amc
from .asf import read_asf


class PairError(ValueError):
    """File names on a command line that do not make ASF/AMC pairs (one line, no traceback)."""


def load(asf_path, amc_path, *, fps: float = DEFAULT_FPS, name: str | None = None) -> Motion:
    """Read an ASF skeleton and an AMC motion.  Raises ParseError on bad input."""
    skel, w1 = read_asf(asf_path)
    channels, w2 = read_amc(amc_path, skel)
    return Motion(skel, channels, fps=fps, name=name or Path(amc_path).name, source=str(amc_path),
                  warnings=w1 + w2)


def subject_asf(amc: str) -> str | None:
    """The ASF beside an AMC named after its subject (07_01.amc -> 07.asf), if it exists."""
    amc_p = Path(amc)
    subject = amc_p.stem.split("_")[0]
    for cand in (amc_p.with_name(subject + ".asf"), amc_p.with_name(subject + ".ASF")):
        if cand.exists():
            return str(cand)
    asfs = sorted(amc_p.parent.glob("*.asf"))
    return str(asfs[0]) if len(asfs) == 1 else None


def pairs_from_args(files: list[str]) -> list[tuple[str, str]]:
    """``ASF AMC`` pairs, or an AMC alone with its subject's ASF beside it, in the given order."""
    pairs, i = [], 0
    while i < len(files):
        f = files[i]
        if f.lower().endswith(".asf"):
            if i + 1 >= len(files) or not files[i + 1].lower().endswith(".amc"):
                raise PairError(f"{f}: expected an AMC after the ASF")
            pairs.append((f, files[i + 1]))
            i += 2
        elif f.lower().endswith(".amc"):
            asf = subject_asf(f)
            if not asf:
                raise PairError(f"{f}: no ASF beside it (give ASF AMC)")
            pairs.append((asf, f))
            i += 1
        else:
            raise PairError(f"{f}: expected .asf or .amc files")
    return pairs


MOTION_SUFFIXES = (".asf", ".amc", ".bvh", ".mvproj")


def load_file(asf, path, **kw) -> Motion:
    """A motion from a BVH file (``asf`` unused) or from an ASF and its AMC."""
    if str(path).lower().endswith(".bvh"):
        from .bvh import load_bvh
        return load_bvh(path, **kw)
    return load(asf, path, **kw)


def start_commands(files: list[str]) -> list[list[str]]:
    """Console commands that open files given on the command line (or dropped, or picked), in
    order: ``ASF AMC`` pairs and lone AMCs (their subject's ASF beside them) as ``load``, a
    BVH as ``load FILE``, a project as ``open_project``."""
    out, motion = [], []

    def flush():
        if motion:
            out.extend(["load", asf, amc] for asf, amc in pairs_from_args(motion))
            motion.clear()
    for f in files:
        kind = os.path.splitext(f)[1].lower()
        if kind in (".asf", ".amc"):
            motion.append(f)
            continue
        flush()
        if kind == ".bvh":
            out.append(["load", f])
        elif kind == ".mvproj":
            out.append(["open_project", f])
        else:
            raise PairError(f"{f}: expected .asf, .amc, .bvh or .mvproj files")
    flush()
    return out


def warm_up() -> None:
    """Compile (or load from numba's cache) the AMC and FK kernels now, e.g. at install time
    (``tools/setup.sh``), so no later run pays for it."""
    from ..core import _fk_jit
    from . import _amc_jit
    _fk_jit.ensure_loaded()
    _amc_jit.ensure_loaded()


def warm_in_background(delay: float = 3.0, also=()) -> threading.Thread | None:
    """Load the kernels in a daemon thread after ``delay`` seconds: for a long session (the
    viewer), whose start is not slowed and whose later edits of long motions get the kernels.
    ``also``: more warm-ups to run there after these (the layers above pass theirs: the
    footskate clean-up's kernels)."""
    import os
    from ..core import _jit
    if os.environ.get("MOCAPVIEWER_JIT") == "0" or not _jit.have_numba():
        return None

    def run():
        time.sleep(delay)
        try:
            warm_up()
        except Exception:  # noqa: BLE001 - no kernels: the numpy paths serve
            _jit.broken("fk")
            _jit.broken("amc")
        for fn in also:
            try:
                fn()
            except Exception:  # noqa: BLE001 - a warm-up only saves time later: its failure changes nothing
                pass

    t = threading.Thread(target=run, name="mocapviewer-warm-up", daemon=True)
    t.start()
    return t
