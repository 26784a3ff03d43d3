"""Command ``grade``: run a student's course notebook and print which exercise checks pass."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from .checks import check_int
from .cli_args import checked_int, path_text
from .errors import InputError
from .fileio import read_notebook, save_notebook

#: Seconds a cell may run by default (ten minutes; :data:`icubwords_lib.grading.DEFAULT_TIMEOUT`).
DEFAULT_TIMEOUT = 600
#: Most seconds a cell may run: one day. The notebook runner counts whole seconds.
MAX_TIMEOUT = 86_400


def check_timeout(seconds: object) -> int:
    """Return ``seconds`` if it is a whole number from 1 to :data:`MAX_TIMEOUT`, else InputError."""
    return check_int(seconds, "timeout", 1, MAX_TIMEOUT, "one day per cell")


def cmd_grade(args: argparse.Namespace) -> int:
    """Run a copy of a course notebook in a fresh kernel (the file is not changed), then apply every
    exercise check of its chapter to the notebook's own variables and print the grades. Exit status
    0 when every exercise is right, 1 when some are not, 2 for a file that is not a course notebook.
    With --write-solved OUT, write instead a copy whose blank answers use the worked solutions (an
    answer key) and grade nothing."""
    from .grading import grade_notebook, notebook_chapter, solved_notebook

    if args.write_solved is not None:
        nb = read_notebook(args.notebook)
        solved = solved_notebook(nb, notebook_chapter(nb, args.notebook))
        save_notebook(args.write_solved, solved)
        print(f"answer key written to {args.write_solved}")
        return 0
    timeout = DEFAULT_TIMEOUT if args.timeout is None else args.timeout
    report = grade_notebook(args.notebook, timeout=timeout)
    print(json.dumps(report.to_json(), indent=1) if args.json else report.text())
    return 0 if report.all_right else 1


def check_choices(args: argparse.Namespace) -> None:
    """Refuse an answer key written onto the notebook itself, and options --write-solved ignores."""
    if args.write_solved is None:
        return
    if _same_file(args.write_solved, args.notebook):
        raise InputError(
            f"--write-solved {str(args.write_solved)!r} is the notebook itself; the answer key would "
            "replace the student's work: give another file"
        )
    given = [name for name, value in (("--json", args.json), ("--timeout", args.timeout)) if value]
    if given:
        raise InputError(f"{given[0]} is for grading, and --write-solved grades nothing; give one of them")


def _same_file(a: Path, b: Path) -> bool:
    """True if ``a`` and ``b`` name the same file (through links too), or would."""
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


def _answer_key_folder(args: argparse.Namespace) -> list[Path]:
    """The folder --write-solved writes into (locked while it writes), if given."""
    return [] if args.write_solved is None else [args.write_solved.parent]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``grade`` command."""
    g = sub.add_parser("grade", help="grade a student's course notebook", description=cmd_grade.__doc__)
    g.add_argument("notebook", type=path_text, help="the notebook (.ipynb) to grade")
    g.add_argument(
        "--timeout",
        type=checked_int(check_timeout),
        default=None,
        metavar="S",
        help=f"whole seconds allowed per cell (default {DEFAULT_TIMEOUT}, at most {MAX_TIMEOUT:,})",
    )
    g.add_argument("--json", action="store_true", help="print the grades as JSON")
    g.add_argument(
        "--write-solved", type=path_text, default=None, metavar="OUT", help="write an answer key to OUT"
    )
    g.set_defaults(func=cmd_grade, check=check_choices, writes=_answer_key_folder)
