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
from .amc import read_amc, stated_fps, write_amc
from .asf import holds_skeleton, read_asf, write_asf
from .atomic import OverwriteError, check_writable, put_back, resolved
from .errors import ParseWarning


class PairError(ValueError):
    """File names on a command line that do not make ASF/AMC pairs (one line, no traceback)."""


def load(asf_path, amc_path, *, fps: float | None = None, name: str | None = None) -> Motion:
    """Read an ASF skeleton and an AMC motion, at ``fps`` (None: the rate the AMC states in a
    comment, as mocapviewer writes one, else 120).  Raises ParseError on bad input."""
    skel, w1 = read_asf(asf_path)
    channels, w2 = read_amc(amc_path, skel)
    if fps is None:
        fps = stated_fps(amc_path) or DEFAULT_FPS
    note = foreign_asf_note(asf_path, amc_path)
    return Motion(skel, channels, fps=fps, name=name or Path(amc_path).name, source=str(amc_path),
                  warnings=w1 + w2 + ([note] if note else []))


def describe(m: Motion) -> tuple[dict, str]:
    """A motion's summary (``Motion.summary``, its unit said as guessed for a BVH) and its text:
    the console's ``info`` and the command line's."""
    from ..core.units import unit_name
    from .bvh import bvh_layout
    s = m.summary()
    guessed = bvh_layout(m.skeleton) is not None  # a BVH states no unit: core.units guessed it
    s["units"]["guessed"] = guessed
    u = s["units"]
    if guessed:
        unit = (f"{unit_name(m.skeleton)} ({u['metres_per_unit']:.6g} m per unit), guessed "
                f"(a BVH states none; set_units changes it)")
    else:
        unit = f"length {u['length']:g} ({u['metres_per_unit']:.6g} m per unit), mass {u['mass']:g}"
    lines = [f"{s['name']}: {s['frames']} frames at {s['fps']:g} fps ({s['duration']:.3f} s)",
             f"  {s['bones']} bones, {s['channels']} channels; units: {unit}, angle {u['angle']}"]
    return s, "\n".join(lines + [f"  warning: {w}" for w in s["warnings"]])


def asf_names(stem: str) -> list[str]:
    """The names an AMC's ASF may have, in order: its own, then the parts before each
    underscore, longest first."""
    parts = stem.split("_")
    return [stem] + ["_".join(parts[:k]) for k in range(len(parts) - 1, 0, -1)]


def pick_asf(amc: Path, asfs, amcs=()) -> Path | None:
    """The ASF an AMC goes with among ``asfs``: the one of its own name (``save`` and ``convert``
    write OUT.asf beside OUT.amc), else its subject's, the longest part of its name before an
    underscore that names one (07_01.amc -> 07.asf, HDM05's HDM_mm_sneak_011_120.amc ->
    HDM_mm.asf) -- the exact name first, then in another case -- else the only one that is not
    another AMC's own (named as one of ``amcs``: an ASF saved beside an AMC is that AMC's, and
    leaves the folder's other AMCs with the ASF they had)."""
    asfs = list(asfs)
    owned = {Path(m).stem.lower() for m in amcs if Path(m).name != amc.name}
    for k, want in enumerate(asf_names(amc.stem)):
        if k and want.lower() in owned:  # (07_01_edited.amc: not 07_01.asf, which is 07_01.amc's own)
            continue
        exact = [a for a in asfs if a.name == want + ".asf"]
        named = exact or [a for a in asfs if a.name.lower() == want.lower() + ".asf"]
        if named:
            return named[0]
    free = [a for a in asfs if a.stem.lower() not in owned]
    return free[0] if len(free) == 1 else None


def _folder(amc_p: Path) -> tuple[list, list]:
    """(the ASF files, the AMC names) in an AMC's folder."""
    try:
        entries = sorted(amc_p.parent.iterdir())
    except OSError:
        return [], []
    return ([p for p in entries if p.suffix.lower() == ".asf" and p.is_file()],
            [p.name for p in entries if p.suffix.lower() == ".amc"])


MISSING, FOLDER, LINK = "no such file", "is a folder, not an AMC file", "a broken link or a loop of links"


def hint_of(why: str) -> str:
    """What to add to ``asf_beside``'s reason: how to name the ASF, where that is the answer."""
    return "" if why in (MISSING, FOLDER, LINK) else " (give ASF AMC)"


def asf_beside(amc: str, folders: dict | None = None) -> tuple[str | None, str]:
    """(the ASF in an AMC's folder that it goes with (``pick_asf``), or None; why none).
    ``folders``: a dict kept by a caller that asks for many AMCs (batch), each folder listed once."""
    amc_p = Path(amc)
    if folders is None:
        asfs, amcs = _folder(amc_p)
    else:
        if amc_p.parent not in folders:
            folders[amc_p.parent] = _folder(amc_p)
        asfs, amcs = folders[amc_p.parent]
    found = pick_asf(amc_p, asfs, amcs)
    if found is not None:
        return str(found), ""  # (an AMC not written yet finds the ASF it will go with)
    if not amc_p.exists() or amc_p.is_dir():
        if amc_p.is_symlink() and not amc_p.exists():
            return None, LINK
        return None, FOLDER if amc_p.is_dir() else MISSING
    names = [n + ".asf" for n in asf_names(amc_p.stem)]
    return None, ("no ASF beside it" if not asfs else
                  f"{len(asfs)} ASFs beside it and none named {', '.join(names[:-1])}{' or ' if len(names) > 1 else ''}{names[-1]}")


def _shape(name: str) -> str:
    return "".join("9" if c.isdigit() else "a" if c.isalpha() else c for c in name.lower())


def foreign_asf_note(asf: str, amc: str) -> ParseWarning | None:
    """A warning when an AMC is read on the one ASF in its folder (``asf_beside``'s last rule)
    whose name is another subject's in the form of its own (02_01.amc on 12.asf, HDM05's
    HDM_mm_... on HDM_bk.asf): another subject's skeleton moves the joints by centimetres."""
    a, m = Path(asf), Path(amc)
    names = asf_names(m.stem)[1:]
    if a.stem.lower() in {n.lower() for n in names} or _shape(a.stem) not in {_shape(n) for n in names}:
        return None
    try:
        if Path(asf_beside(amc)[0] or "").resolve() != a.resolve():
            return None
    except OSError:
        return None
    own = next(n for n in names if _shape(n) == _shape(a.stem))
    return ParseWarning(str(amc), None, f"read on {a.name}, the only ASF beside it: another subject's by its "
                                        f"name (its own would be {own}.asf); check that it is its skeleton")


def subject_asf(amc: str) -> str | None:
    """The ASF beside an AMC given alone (``asf_beside``), if there is one."""
    return asf_beside(amc)[0]


def write_asf_amc(skel, channels, path, *, protect: tuple = (), overwrite: bool = False,
                  fps: float | None = None) -> tuple[str, bool]:
    """Write an AMC and, unless the ASF an AMC alone finds there (``asf_beside``) holds ``skel``
    already, ``skel`` as PATH.asf beside it: ``load PATH.amc`` then reads it on the skeleton it
    was written from (units set by hand, another subject's skeleton).  A PATH.asf that holds
    another skeleton (which other AMCs beside it may use) is not replaced unless ``overwrite``.
    Both files are checked before either is written (``check_writable``), the ASF written first
    and taken away again, or put back as it was, if the AMC then fails.  Beside a symbolic link, the folder is the one
    it points into (where the AMC's text goes).  Returns (that ASF, whether it was written)."""
    base = Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)
    found = subject_asf(str(base))
    if found and holds_skeleton(found, skel):
        write_amc(skel, channels, path, protect=protect, overwrite_source=overwrite, fps=fps)
        return found, False
    asf_out = str(base.with_suffix(".asf"))
    check_writable(path, protect=protect, overwrite_source=overwrite)
    check_writable(asf_out, protect=protect + ((skel.source,) if skel.source else ()), overwrite_source=overwrite)
    if not overwrite and Path(asf_out).exists() and not holds_skeleton(asf_out, skel):
        raise OverwriteError(f"{asf_out}: exists and holds another skeleton, which the AMCs beside it may "
                             "use: not replaced (give the AMC another name, or ask to overwrite)")
    target = resolved(asf_out)  # (a link's file: written through it)
    new = not target.exists()
    old = None if new else target.read_bytes()  # (an ASF is small: kept to be put back)
    write_asf(skel, asf_out, protect=protect, overwrite_source=overwrite)
    try:
        write_amc(skel, channels, path, protect=protect, overwrite_source=overwrite, fps=fps)
    except BaseException:
        # no new skeleton left beside an AMC that is not new (it would load on it silently)
        try:
            os.unlink(target) if new else put_back(asf_out, old)
        except OSError:
            pass
        raise
    return asf_out, True


def write_motion_amc(motion: Motion, path, *, protect: tuple = (), overwrite: bool = False) -> tuple[str, bool]:
    """``write_asf_amc`` of a motion: a BVH-born one as the ASF its skeleton can state
    (``io.bvh.skeleton_for_asf``: the root named ``root``); ValueError when it cannot be one."""
    sk = motion.skeleton
    if getattr(sk, "bvh_layout", None) is not None:
        from .bvh import skeleton_for_asf
        sk = skeleton_for_asf(sk)
    return write_asf_amc(sk, motion.channels, path, protect=protect, overwrite=overwrite, fps=motion.fps)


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
            asf, why = asf_beside(f)
            if not asf:
                raise PairError(f"{f}: {why}{hint_of(why)}")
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
