"""The command console: the registry and every command module (importing this registers them)."""
from . import cmd_blend, cmd_core, cmd_footplants, cmd_graph, cmd_path, cmd_signal  # noqa: F401
from . import cmd_arrange  # noqa: F401
from .registry import COMMANDS, CommandError, Context, Reply, execute, run_line  # noqa: F401
from .runner import run_script  # noqa: F401
