"""The command line: ``python -m icubwords_lib <command> [options]``.

Each command lives in its own ``cli_*`` module, which exposes
``register(subparsers)``; that function adds one or more sub-parsers and sets
``func`` to a callable taking the parsed namespace and returning an exit status,
optionally ``check`` (refuses contradictory or empty choices before anything is
written) and ``writes`` (the output folders of the command: each is locked with
:func:`~icubwords_lib.base.fileio.writing_into` while the command runs, so that a
second command writing the same folder refuses with one line).
Bad input (an :class:`~icubwords_lib.base.errors.InputError`, or an argparse error)
prints one line on stderr and exits with status 2, without a traceback; so does a
file that cannot be written or read (a full disk, a read-only folder) and running
out of memory. Ctrl-C (SIGINT) and SIGTERM print one line and exit with 130 and
143: files already written are kept, a file being written is removed, and worker
processes end with their parent.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from typing import NoReturn

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import writing_into

#: Modules that register commands, in the order they appear in ``--help``.
COMMAND_MODULES: tuple[str, ...] = (
    "icubwords_lib.cli.world",
    "icubwords_lib.cli.train",
    "icubwords_lib.cli.experiments",
    "icubwords_lib.cli.reproduce",
    "icubwords_lib.cli.sweep",
    "icubwords_lib.cli.grade",
    "icubwords_lib.cli.release",
)

PROG = "python -m icubwords_lib"


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are a single line and exit status 2."""

    def error(self, message: str) -> NoReturn:  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every command registered."""
    parser = OneLineParser(
        prog=PROG,
        description="Reproduce Marocco et al. (2010): a simulated iCub grounds action words.",
    )
    from icubwords_lib import __version__

    parser.add_argument("--version", action="version", version=f"icubwords_lib {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>", parser_class=OneLineParser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def environment_problem() -> str | None:
    """Why an environment variable the commands read cannot be used (one line), or None.

    ``MPLBACKEND`` must name a matplotlib backend (matplotlib is imported only when it is set;
    an interactive backend without a display falls back to Agg by itself). ``ICUBWORDS_CACHE`` is
    checked where it is used (:func:`icubwords_lib.sim.robot.reduced_urdf`).
    """
    backend = os.environ.get("MPLBACKEND")
    if not backend:
        return None
    reason = None
    try:
        import matplotlib  # it checks MPLBACKEND when first imported

        matplotlib.rcsetup.validate_backend(backend)
    except ValueError:
        reason = "not a matplotlib backend"
    if reason is None and backend.startswith("module://"):
        try:
            found = importlib.util.find_spec(backend.removeprefix("module://")) is not None
        except (ImportError, ValueError):
            found = False
        reason = None if found else "no such module"
    if reason is None:
        return None
    return f"environment variable MPLBACKEND={backend!r} cannot be used ({reason}); unset it, or give Agg"


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM, so that files being written are cleaned up."""


def _on_sigterm(signum: int, frame: object) -> NoReturn:
    raise Terminated


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """Turn SIGTERM into :class:`Terminated` inside the block (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input, 130 Ctrl-C, 143 SIGTERM)."""
    problem = environment_problem()
    if problem is not None:
        print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    try:  # the command modules are imported here (numpy, pybullet): Ctrl-C meanwhile is one line too
        parser = build_parser()
        args = parser.parse_args(argv)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    where = f"{PROG} {args.command}"
    kept = "finished files are kept, nothing half-written"
    try:
        with _sigterm_raises(), contextlib.ExitStack() as folders:
            check = getattr(args, "check", None)
            if check is not None:
                check(args)
            for folder in getattr(args, "writes", lambda a: [])(args):
                folders.enter_context(writing_into(folder))
            return int(args.func(args) or 0)
    except InputError as exc:
        print(f"{where}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of stdout went away (``... | head``): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:  # a read or write outside the checked paths (fileio names the file itself)
        name = f" {str(exc.filename)!r}" if exc.filename else ""
        print(f"{where}: error: cannot use{name}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{where}: error: out of memory; give smaller counts (see --help)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{where}: interrupted; {kept}", file=sys.stderr)
        return 130
    except Terminated:
        print(f"{where}: terminated; {kept}", file=sys.stderr)
        return 143
