"""The command line: ``python -m icubwords_lib <command> [options]``.

Each command lives in its own ``cli_*`` module, which exposes
``register(subparsers)``; that function adds one or more sub-parsers and sets
``func`` to a callable taking the parsed namespace and returning an exit status.
Bad input (an :class:`~icubwords_lib.errors.InputError`, or an argparse error)
prints one line on stderr and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from typing import NoReturn

from .errors import InputError

#: Modules that register commands, in the order they appear in ``--help``.
COMMAND_MODULES: tuple[str, ...] = (
    "icubwords_lib.cli_world",
    "icubwords_lib.cli_train",
    "icubwords_lib.cli_experiments",
    "icubwords_lib.cli_reproduce",
    "icubwords_lib.cli_sweep",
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
    from . import __version__

    parser.add_argument("--version", action="version", version=f"icubwords_lib {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>", parser_class=OneLineParser)
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"{PROG} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"{PROG} {args.command}: interrupted; finished files are kept, nothing half-written",
            file=sys.stderr,
        )
        return 130
