"""``python -m mocapviewer``: the same as the ``mocapviewer`` command."""
import sys

from .cli import main

sys.exit(main())
