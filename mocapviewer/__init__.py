"""mocapviewer: view, analyse and edit Acclaim ASF/AMC motion capture.

The names below load on first use (PEP 562), so ``import mocapviewer`` and the command
line's dispatch import nothing heavy; ``mocapviewer.load`` imports the readers and numpy.
"""
__all__ = ["load", "Motion", "Skeleton", "Joint", "ParseError", "ParseWarning", "DEFAULT_FPS"]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name == "load":
        from .io.loader import load as value
    elif name in ("Motion", "DEFAULT_FPS"):
        from .core import motion
        value = getattr(motion, name)
    elif name in ("Skeleton", "Joint"):
        from .core import skeleton
        value = getattr(skeleton, name)
    elif name in ("ParseError", "ParseWarning"):
        from .io import errors
        value = getattr(errors, name)
    else:
        raise AttributeError(f"module 'mocapviewer' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + __all__)
