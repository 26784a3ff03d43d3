"""One switch of the figure backend (:mod:`icubwords_lib.reports.figure_backend`), used by every module
that draws."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

LIBRARY = Path(__file__).resolve().parents[1] / "icubwords_lib"
#: The modules that import pyplot when they are imported.
DRAWING = [
    "reports.plots_world",
    "reports.plots_sweep",
    "reports.plots_training",
    "reports.plots_network",
    "course.display",
]


def backend_after_import(module: str, backend: str) -> str:
    """The backend matplotlib uses after ``icubwords_lib.<module>`` is imported with MPLBACKEND=backend."""
    code = f"import icubwords_lib.{module}, matplotlib; print(matplotlib.get_backend().lower())"
    env = {**os.environ, "MPLBACKEND": backend, "PYTHONPATH": str(LIBRARY.parent)}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return done.stdout.strip()


@pytest.mark.parametrize("module", DRAWING)
def test_a_drawing_module_draws_to_files_without_a_display(module):
    assert backend_after_import(module, "svg") == "agg"


def test_a_notebook_keeps_its_inline_backend():
    pytest.importorskip("matplotlib_inline")
    inline = "module://matplotlib_inline.backend_inline"
    assert backend_after_import("reports.plots_world", inline) == inline


def test_the_backend_is_chosen_in_one_place():
    sites = [
        p.relative_to(LIBRARY).as_posix()
        for p in LIBRARY.rglob("*.py")
        if "matplotlib.use(" in p.read_text() or "get_backend()" in p.read_text()
    ]
    assert sites == ["reports/figure_backend.py"]
    for module in DRAWING:
        text = (LIBRARY / (module.replace(".", "/") + ".py")).read_text()
        assert text.index("use_file_backend()") < text.index("import matplotlib.pyplot")
