"""When the compiled kernels (numba) are used, and what they share: the decorators and the
split of a job over the cores.

The kernels (``core/_fk_jit.py``: FK; ``io/_amc_jit.py``: the AMC parser) are optional and
loaded only when they pay off.  Loading costs far more than a file's work: importing numba,
then its first dispatch in a process (LLVM and numba's runtime), then a few milliseconds per
cached kernel; the numpy paths cost only some microseconds more per frame.
``use_kernels(kind, frames)`` adds the frames to the work this process has asked of that
kind and says yes once the time the kernel would have saved on it pays for what is still
to load (rent until renting has cost the price, then buy: never more than twice the best
choice in hindsight).  A one-off command on a file of a few thousand frames stays on numpy;
a batch worker or the viewer switches after some files or edits (the viewer loads the
kernels in the background: ``io.loader.warm_in_background``).  ``MOCAPVIEWER_JIT=1``
always uses them, ``=0`` never.  A kernel that fails to load is not tried again in the process (the numpy
paths give the same results; the tests check both).

The numba cache goes where numba puts it: beside the sources, or in the user's cache folder
(``$XDG_CACHE_HOME/numba``) when the install location is read-only.  The first compilation
(a few seconds) prints one line; ``tools/setup.sh`` compiles at install time
(``io.loader.warm_up``).
"""
from __future__ import annotations

import functools
import importlib.util
import itertools
import os
import sys
import threading

# Costs measured with benchmarks/bench_kernels.py on the 2-core development machine (seconds;
# per frame for the savings); only their ratios matter for the choice.
IMPORT_S = 0.3          # import numba
FIRST_DISPATCH_S = 0.7  # numba's first call of any cached kernel in a process
LOAD_S = 0.01           # each further cached kernel
SAVED_PER_FRAME_S = {"fk": 1.1e-5, "amc": 3.2e-5,  # 135_06, both cores: a fresh process pays at ~95k / ~32k frames
                     "bvh": 5.0e-5}  # the AMC kernel's saving per number times a CMU-BVH frame's 96 numbers
MIN_SPLIT = 400  # frames per piece of a job split over the cores

_loaded: set[str] = set()   # kernels that ran in this process
_broken: set[str] = set()   # kernels that failed to load: not tried again
_work: dict[str, int] = {}  # frames asked of each kernel kind so far
_have: list[bool] = []
_state = {"dispatched": False, "announced": False}  # any numba kernel ran; the compile line was printed


def have_numba() -> bool:
    """numba is installed (without importing it)."""
    if not _have:
        _have.append(importlib.util.find_spec("numba") is not None)
    return _have[0]


def cost_to_load(kind: str) -> float:
    """Seconds still to pay before the ``kind`` kernel runs in this process."""
    if kind in _loaded:
        return 0.0
    first = not (_loaded or _state["dispatched"])
    return (0.0 if "numba" in sys.modules else IMPORT_S) + (FIRST_DISPATCH_S if first else 0.0) + LOAD_S


def use_kernels(kind: str, frames: int) -> bool:
    """Whether the ``kind`` kernel ("fk", "amc") should run for a job of ``frames`` frames."""
    force = os.environ.get("MOCAPVIEWER_JIT", "")
    if force == "0" or kind in _broken or not have_numba():
        return False
    if force == "1" or kind in _loaded:
        return True
    _work[kind] = _work.get(kind, 0) + int(frames)
    return _work[kind] * SAVED_PER_FRAME_S[kind] >= cost_to_load(kind)


def frames_to_pay(kind: str) -> int:
    """Frames of work after which a fresh process switches to the ``kind`` kernel."""
    return int((IMPORT_S + FIRST_DISPATCH_S + LOAD_S) / SAVED_PER_FRAME_S[kind]) + 1


def loaded(kind: str) -> None:
    _loaded.add(kind)
    _state["dispatched"] = True


def broken(kind: str) -> None:
    _broken.add(kind)


def njit(fn):
    """numba's njit with the kernels' options: cached, and releasing the GIL (threads)."""
    import numba
    return numba.njit(cache=True, nogil=True)(fn)


def lazy_njit(namespace: dict, **options):
    """A decorator like ``njit`` that imports numba and compiles only at the first call of any
    function it decorated in ``namespace`` (a module's globals): they are all swapped for
    numba's dispatchers then, since compiled code calls its helpers by their global names.
    Importing the module stays cheap; code that bound a name early calls through a wrapper.
    ``deco.with_options(inline="always")`` decorates a helper with more numba options, in the
    same group (a helper must be a dispatcher before its callers compile)."""
    pending: list = []

    def compile_all():
        import numba
        made = []
        for fn, more in pending:
            namespace[fn.__name__] = numba.njit(cache=True, nogil=True, **{**options, **more})(fn)
            if more.get("inline") != "always":  # (compiled into their callers: no cache of their own)
                made.append(namespace[fn.__name__])
        pending.clear()
        announce_compile(*made)

    def register(fn, more):
        pending.append((fn, more))

        @functools.wraps(fn)
        def first_call(*args, **kwargs):
            if pending:
                compile_all()
            out = namespace[fn.__name__](*args, **kwargs)
            _state["dispatched"] = True
            return out
        return first_call

    def deco(fn):
        return register(fn, {})

    deco.with_options = lambda **more: (lambda fn: register(fn, more))
    return deco


def announce_compile(*dispatchers) -> None:
    """One line on stderr when kernels are not in numba's cache yet (they compile now): none of
    ``dispatchers`` is (a group's kernel that no run has called yet has no cache of its own,
    and would make the line come back at every run)."""
    if not dispatchers:
        return
    try:
        cached = any(os.path.exists(d._cache._cache_file._index_path) for d in dispatchers)
    except Exception:  # noqa: BLE001 - another numba: say nothing rather than guess
        return
    if not cached and not _state["announced"]:
        _state["announced"] = True
        sys.stderr.write("mocapviewer: compiling the fast kernels once (a few seconds; later runs reuse them)\n")
        sys.stderr.flush()


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def split(n: int) -> list[tuple[int, int]]:
    """[start, end) pieces of 0..n for ``run_split``: four per core, each at least MIN_SPLIT
    long (one piece when n is short or there is one core)."""
    k = max(1, min(4 * cores() if cores() > 1 else 1, n // MIN_SPLIT))
    edges = [n * i // k for i in range(k + 1)]
    return list(zip(edges[:-1], edges[1:]))


def run_split(fn, pieces) -> list:
    """``fn(a, b)`` for every piece, on this thread and one more thread per other core (the
    kernels release the GIL).  The threads take the next piece when they finish one, so a
    core busy with other work just takes fewer pieces.  Returns the results in order and
    re-raises the first error."""
    out: list = [None] * len(pieces)
    errors: list = []
    counter = itertools.count()

    def work():
        try:
            for i in iter(counter.__next__, None):
                if i >= len(pieces) or errors:
                    return
                out[i] = fn(*pieces[i])
        except BaseException as exc:  # noqa: BLE001 - re-raised below, in the caller's thread
            errors.append(exc)

    threads = [threading.Thread(target=work, daemon=True) for _ in range(min(cores(), len(pieces)) - 1)]
    for t in threads:
        t.start()
    work()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return out
