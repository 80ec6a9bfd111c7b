"""Shared machinery of the ``bikemodel`` and ``modalid`` commands.

Each sub-command lives in its own module that defines ``register(subparsers)``;
``register`` adds an :mod:`argparse` parser and sets ``func(args) -> int`` on it
with :meth:`argparse.ArgumentParser.set_defaults`. Only the module of the sub-command
being run is imported, and a command module imports the library inside ``func``, so
that ``--help`` and argument errors answer at once. Errors a user can fix
(:class:`bikemodel.core.errors.Fork2bikeError` and its subclasses, which include every
``bikemodel`` and ``modalid`` error) become one line on standard error and exit status 2, with no
traceback; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from .errors import Fork2bikeError

#: Exit status after standard output was closed by its reader (128 + SIGPIPE, as a shell).
EXIT_BROKEN_PIPE = 141


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, ``prog: error: message``.

    argparse prints the whole usage block before the message; a script or a log wants
    the one line, and ``--help`` still shows the usage.
    """

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

__all__ = ["build_parser", "main", "run"]


class _VersionAction(argparse.Action):
    """``--version``: reads the installed version only when asked (it costs an import)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the version and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from .version import __version__

        print(f"{parser.prog} {__version__}")
        parser.exit()


def build_parser(
    prog: str, description: str, commands: Mapping[str, tuple[str, str]],
    argv: Sequence[str] | None = None,
) -> argparse.ArgumentParser:
    """An argument parser of a command whose sub-commands are ``commands``.

    ``commands`` maps each sub-command's name to ``(module, one-line help)``; a module
    defines ``register(subparsers)``. Only the module of the sub-command named in
    ``argv`` is imported and registered (it may register more than one sub-command);
    the others get a placeholder parser with their help line. So ``--help``, a missing
    or unknown sub-command and a misspelt option cost no import of the library.
    """
    parser = OneLineParser(prog=prog, description=description)
    parser.add_argument("--version", action=_VersionAction)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    chosen = _chosen(commands, sys.argv[1:] if argv is None else argv)
    registered: set[str] = set()
    if chosen is not None:
        importlib.import_module(commands[chosen][0]).register(sub)
        registered = set(sub.choices)
    for name, (_, help_line) in commands.items():
        if name not in registered:
            sub.add_parser(name, help=help_line, add_help=False)
    return parser


def _chosen(commands: Mapping[str, tuple[str, str]], argv: Sequence[str]) -> str | None:
    """The sub-command ``argv`` names: its first argument that is not an option."""
    for arg in argv:
        if arg == "--":
            return None
        if not arg.startswith("-"):
            return arg if arg in commands else None
    return None


def files_backend() -> None:
    """Choose matplotlib's Agg backend, for a command that draws only into files.

    For command entry points only (a library function must not switch a notebook's
    backend). When matplotlib is not loaded yet, it is not imported now (0.2 s, which a
    command whose figures are drawn by a warm figure process never needs): ``MPLBACKEND``
    is set for this process and its children instead, which matplotlib reads when it is
    first imported.
    """
    if "matplotlib" in sys.modules:
        import matplotlib

        matplotlib.use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"


def main(
    argv: Sequence[str] | None, *, prog: str, description: str,
    commands: Mapping[str, tuple[str, str]],
) -> int:
    """Build the parser of a command and run it on ``argv``; return the exit status.

    With ``argv`` None (a console script, ``python -m``), the heap is frozen out of the
    cyclic collector before returning: the process is about to exit, and the
    interpreter's final collections over the numpy, pandas and matplotlib objects of a
    run cost ~0.1 s of nothing.
    """
    status = run(build_parser(prog, description, commands, argv), argv)
    if argv is None:
        import gc

        gc.freeze()
    return status


def run(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """Parse ``argv`` with ``parser`` and run the chosen sub-command; return the exit status."""
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    if getattr(args, "func", None) is None:
        choices = ", ".join(_commands(parser))
        print(f"{parser.prog}: error: a command is required ({choices}; see "
              f"{parser.prog} --help)", file=sys.stderr)
        return 2
    # the file plumbing (and numpy with it) only once a command runs: --help and usage
    # errors exit in parse_args above without paying for it
    from .fileio import command_io

    try:
        with command_io():
            _remember_inputs(args)
            return int(args.func(args) or 0)
    except Fork2bikeError as exc:
        print(f"{parser.prog}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of standard output went away (``... | head``): stop quietly, and keep
        # the interpreter's final flush from complaining on standard error.
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_BROKEN_PIPE
    except MemoryError:
        print(f"{parser.prog}: error: not enough memory for this input", file=sys.stderr)
        return 2
    except OSError as exc:
        # The file system refused (disk full, permission, a path that vanished): not a
        # bug of the toolkit, and the one line names the file.
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{parser.prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{parser.prog}: interrupted", file=sys.stderr)
        return 130


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def _commands(parser: argparse.ArgumentParser) -> list[str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices)
    return []


def _remember_inputs(args: argparse.Namespace) -> None:
    """Register the files named on the command line as inputs, before any is written.

    Options whose value is an output (``out``, ``plot``, ``csv``...) are skipped; an
    existing file under an input option is an input even if the command never opens it
    (``--compliance-file`` next to ``--compliance``).
    """
    from .fileio import _INPUTS

    inputs = _INPUTS.get()
    if inputs is None:
        return
    for key, value in vars(args).items():
        if key in OUTPUT_OPTIONS or not isinstance(value, (str, os.PathLike)):
            continue
        try:
            p = Path(value)
            st = p.stat()
        except (OSError, ValueError):
            continue
        if p.is_file():
            inputs.add((st.st_dev, st.st_ino))
        elif p.is_dir():
            for child in p.iterdir():
                try:
                    cst = child.stat()
                except OSError:
                    continue
                if child.is_file():
                    inputs.add((cst.st_dev, cst.st_ino))


#: Argument names (argparse ``dest``) that name outputs, never inputs.
OUTPUT_OPTIONS = frozenset({"out", "plot", "modes_plot", "csv", "func", "command"})
