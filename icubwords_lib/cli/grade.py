"""Commands ``grade`` (run a student's course notebook and print which exercise checks pass) and
``grade-all`` (grade a folder of submissions into one CSV of points per exercise)."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from icubwords_lib.base.checks import DEFAULT_TIMEOUT, MAX_TIMEOUT, check_timeout
from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_notebook, save_notebook
from icubwords_lib.cli.args import checked_int, path_text


def cmd_grade(args: argparse.Namespace) -> int:
    """Run a copy of a course notebook in a fresh kernel (the file is not changed), then apply every
    exercise check of its chapter to the notebook's own variables and print the grades. Exit status
    0 when every exercise is right, 1 when some are not, 2 for a file that is not a course notebook.
    With --write-solved OUT, write instead a copy whose blank answers use the worked solutions (an
    answer key) and grade nothing."""
    from icubwords_lib.course.grading import grade_notebook, notebook_chapter, solved_notebook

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


def cmd_grade_all(args: argparse.Namespace) -> int:
    """Grade every course notebook in SUBMISSIONS/STUDENT/... (one folder per student), each as
    ``grade`` does, and write one CSV to --out: a row per student, the points of each exercise (the
    rubric's, docs/teaching.md), the total, and notes on what is not right. A line per notebook is
    printed as it is graded. Exit status 0 when the CSV is written, 2 with one line otherwise (then
    nothing is written)."""
    from icubwords_lib.course.grading_batch import grade_folder, write_grades

    timeout = DEFAULT_TIMEOUT if args.timeout is None else args.timeout
    grades = grade_folder(args.submissions, timeout=timeout, progress=lambda line: print(line, flush=True))
    write_grades(args.out, grades)
    hidden = "with the teacher's hidden cases" if grades.hidden_cases else "public checks only"
    print(f"grades of {len(grades.students)} students written to {args.out} ({hidden})")
    return 0


def check_grade_all(args: argparse.Namespace) -> None:
    """Refuse a CSV name that is not a .csv file (the arguments swapped, or a folder)."""
    if args.out.suffix.lower() != ".csv":
        raise InputError(f"--out {str(args.out)!r} is not a .csv file name; give e.g. grades.csv")
    if args.out.is_dir():
        raise InputError(f"--out {str(args.out)!r} is a folder; give a .csv file name")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``grade`` and ``grade-all`` commands."""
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

    a = sub.add_parser(
        "grade-all", help="grade a folder of submissions into one CSV", description=cmd_grade_all.__doc__
    )
    a.add_argument("submissions", type=path_text, help="the folder: SUBMISSIONS/STUDENT/NOTEBOOK.ipynb")
    a.add_argument("--out", required=True, type=path_text, help="the CSV file to write (e.g. grades.csv)")
    a.add_argument(
        "--timeout",
        type=checked_int(check_timeout),
        default=None,
        metavar="S",
        help=f"whole seconds allowed per cell (default {DEFAULT_TIMEOUT}, at most {MAX_TIMEOUT:,})",
    )
    a.set_defaults(func=cmd_grade_all, check=check_grade_all, writes=lambda args: [args.out.parent])
