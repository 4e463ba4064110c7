"""mocapviewer: view, analyse and edit Acclaim ASF/AMC motion capture."""
from .core.motion import DEFAULT_FPS, Motion
from .core.skeleton import Joint, Skeleton
from .io.errors import ParseError, ParseWarning
from .io.loader import load

__all__ = ["load", "Motion", "Skeleton", "Joint", "ParseError", "ParseWarning", "DEFAULT_FPS"]
__version__ = "0.1.0"
