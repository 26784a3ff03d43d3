"""Command ``release``: write the student release of the course (:mod:`icubwords_lib.course.release`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from icubwords_lib.cli.args import path_text


def cmd_release(args: argparse.Namespace) -> int:
    """Write the student version of the course into --out: each notebook without the teacher's cells,
    the library (which holds no solution), the committed results and the docs without the teacher's
    guide; never the teacher's folder (worked solutions, hidden cases). Every file is searched for the
    teacher's code first; nothing is written when one holds it. Exit status 0, or 2 with one line."""
    from icubwords_lib.course.release import PROJECT, build_release

    source = PROJECT if args.source is None else args.source
    print(build_release(args.out, source=source, force=args.force).summary())
    return 0


def _release_parent(args: argparse.Namespace) -> list[Path]:
    """The folder the release is written into (locked while it is written)."""
    return [args.out.parent]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``release`` command."""
    r = sub.add_parser(
        "release", help="write the student release of the course", description=cmd_release.__doc__
    )
    r.add_argument("--out", required=True, type=path_text, help="the folder to write the release into")
    r.add_argument(
        "--source",
        type=path_text,
        default=None,
        metavar="DIR",
        help="the teacher's copy of the project (default: the checkout holding this library)",
    )
    r.add_argument("--force", action="store_true", help="replace an earlier student release in --out")
    r.set_defaults(func=cmd_release, writes=_release_parent)
