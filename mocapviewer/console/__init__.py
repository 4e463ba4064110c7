"""The command console: the registry and every command module (importing this registers them)."""
from . import cmd_arrange, cmd_blend, cmd_core, cmd_edits, cmd_footplants, cmd_graph, cmd_path, cmd_project, cmd_signal  # noqa: F401,E501
from .registry import COMMANDS, CommandError, Context, Reply, execute, execute_argv, run_argv, run_line  # noqa: F401
from .runner import run_script  # noqa: F401
