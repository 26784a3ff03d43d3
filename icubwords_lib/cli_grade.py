"""Command ``grade``: run a student's course notebook and print which exercise checks pass."""

from __future__ import annotations

import argparse
import json

from .cli_args import path_text, positive_float
from .fileio import read_notebook, save_notebook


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
    report = grade_notebook(args.notebook, timeout=args.timeout)
    print(json.dumps(report.to_json(), indent=1) if args.json else report.text())
    return 0 if report.all_right else 1


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``grade`` command."""
    g = sub.add_parser("grade", help="grade a student's course notebook", description=cmd_grade.__doc__)
    g.add_argument("notebook", type=path_text, help="the notebook (.ipynb) to grade")
    g.add_argument(
        "--timeout", type=positive_float, default=600.0, help="seconds allowed per cell (default 600)"
    )
    g.add_argument("--json", action="store_true", help="print the grades as JSON")
    g.add_argument(
        "--write-solved", type=path_text, default=None, metavar="OUT", help="write an answer key to OUT"
    )
    g.set_defaults(func=cmd_grade)
