"""The document: motions with their edit stacks, averaged motions, the motion graph, undo.

``document.py`` the store and its undo; ``entry.py`` the immutable records; ``edits.py``
the edit-stack layers; ``evaluate.py`` folding a stack into the current motion (cached);
``recipes.py`` derived motions and when they are stale; ``project.py`` project files.
"""
from ..core.bodyparts import FOOT_PARTS  # noqa: F401 (re-exported)
from .document import PALETTE, MotionStore, StoreError  # noqa: F401
from .entry import (AveragedEntry, Display, Document, FootplantNotes, GraphRecord, MotionEntry,  # noqa: F401
                    Recipe, SourceFiles, freeze_plants, thaw_plants)
from .edits import Edit, EditError, FootskateParams, FpsParams, PathParams, SignalParams  # noqa: F401
