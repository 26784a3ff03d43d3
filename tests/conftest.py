"""Shared fixtures: one recording of each preset object, computed once per test session."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

from icubwords_lib.cli import main  # noqa: E402
from icubwords_lib.objects import OBJECT_NAMES  # noqa: E402
from icubwords_lib.recording import run_trial  # noqa: E402


@pytest.fixture(scope="session")
def trials():
    """A scripted 30-cycle trial of every preset object (sphere ... fixed-box), by name."""
    return {name: run_trial(name) for name in OBJECT_NAMES}


def run_main(capsys, args: list[str]) -> tuple[int, list[str]]:
    """Run the command line in-process: (exit status, the lines it wrote on stderr)."""
    try:
        code = main(args)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    return int(code), capsys.readouterr().err.strip().splitlines()
