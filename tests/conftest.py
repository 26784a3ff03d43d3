"""Shared fixtures: one recording of each preset object, computed once per test session."""

from __future__ import annotations

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

from icubwords_lib.objects import OBJECT_NAMES  # noqa: E402
from icubwords_lib.recording import run_trial  # noqa: E402


@pytest.fixture(scope="session")
def trials():
    """A scripted 30-cycle trial of every preset object (sphere ... fixed-box), by name."""
    return {name: run_trial(name) for name in OBJECT_NAMES}
