"""What notebooks 02 and 05 show does not depend on float rounding.

Another CPU records a training set that differs from the committed one by one ulp
(2.2e-16; ``../shared/GUIDE.md`` section 6), and the training amplifies that into other
weights. Each test runs a committed notebook under nbval, strict as in CI, after one change:
its training set is moved by one ulp (:func:`~icubwords_lib.learning.files.moved_one_ulp`),
so every training the notebook runs is run on the moved set. Every compared output must
equal the committed one; only cells marked ``NBVAL_IGNORE_OUTPUT`` may differ, and the
robust statements printed under them are compared.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pytest

from icubwords_lib.base.errors import InputError
from icubwords_lib.learning.files import moved_one_ulp

ROOT = Path(__file__).resolve().parents[1]
#: The line of the notebooks' first cell that loads the training set.
LOADS_TRAINING_SET = "training_set = course.load_course_training_set(run)"


def test_moved_one_ulp_moves_every_analogue_value_and_nothing_else():
    a = np.array([[[0.0, 0.25, 1.0, 0.5, 0.999]]])
    up, down = moved_one_ulp(a, 1), moved_one_ulp(a, -1)
    assert np.array_equal(up[..., [0, 2]], a[..., [0, 2]]) and np.array_equal(
        down[..., [0, 2]], a[..., [0, 2]]
    )
    inside = a[..., [1, 3, 4]]
    assert np.array_equal(up[..., [1, 3, 4]], np.nextafter(inside, np.inf))
    assert np.array_equal(down[..., [1, 3, 4]], np.nextafter(inside, -np.inf))
    assert np.all(up[..., [1, 3, 4]] > inside) and np.all(down[..., [1, 3, 4]] < inside)
    assert np.array_equal(a, np.array([[[0.0, 0.25, 1.0, 0.5, 0.999]]]))  # the input is not changed
    with pytest.raises(InputError, match="direction 0"):
        moved_one_ulp(a, 0)


def moved_copy(notebook: Path, folder: Path) -> Path:
    """A copy of ``notebook`` whose training set is moved by one ulp right after it is loaded."""
    nb = nbformat.read(notebook, as_version=4)
    cells = [c for c in nb.cells if c.cell_type == "code" and LOADS_TRAINING_SET in c.source]
    assert len(cells) == 1, f"{notebook.name}: expected one cell that loads the training set"
    cells[0].source = cells[0].source.replace(
        LOADS_TRAINING_SET,
        LOADS_TRAINING_SET + "\nfrom icubwords_lib.learning.files import moved_one_ulp\n"
        "training_set = moved_one_ulp(training_set, 1)",
    )
    copy = folder / notebook.name
    nbformat.write(nb, copy)
    return copy


@pytest.mark.parametrize("name", ["02_network_and_bptt.ipynb", "05_open_questions.ipynb"])
def test_notebook_shows_the_same_on_a_training_set_moved_by_one_ulp(name, tmp_path):
    copy = moved_copy(ROOT / "notebooks" / name, tmp_path)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-o",
            "addopts=",
            "--rootdir",
            str(tmp_path),
            "--nbval",
            "--nbval-current-env",
            "--nbval-cell-timeout=600",
            str(copy),
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, (
        f"nbval on {name} with the training set moved by one ulp:\n{proc.stdout[-6000:]}"
    )
