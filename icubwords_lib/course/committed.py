"""How a course notebook is committed, and the tool that puts a freshly executed notebook in that form.

A widget cell (one that calls ``course.make_explorer``, ``make_open_loop_widget``,
``make_map_widget`` or ``make_cue_conflict_widget``) is tagged :data:`WIDGET_TAG` and keeps one
output: the picture of the widget's default view (:class:`~.display.PictureFallback`), without the
live widget's view. The notebook keeps no saved widget state and no execution timestamps.
JupyterLab then shows the picture until the cell runs (instead of the text ``VBox(children=(...``),
a static copy shows it too, and the grader knows which cells not to run. After re-executing a
notebook (with ``MPLBACKEND`` unset, so that its figures are drawn inline), run::

    python -m icubwords_lib.course.committed notebooks/NN_name.ipynb [...]
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Sequence

import nbformat

from icubwords_lib.base.errors import InputError
from icubwords_lib.base.fileio import read_notebook, save_notebook

#: The cell tag of a widget cell.
WIDGET_TAG = "widget"
#: The calls that make a cell a widget cell.
WIDGET_MAKERS: tuple[str, ...] = (
    "make_explorer(",
    "make_open_loop_widget(",
    "make_map_widget(",
    "make_cue_conflict_widget(",
)
#: The MIME type of a live widget's view, dropped from committed outputs (it needs a running kernel).
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def is_widget_cell(cell: nbformat.NotebookNode) -> bool:
    """True for a code cell that makes one of the course's widgets."""
    return cell.cell_type == "code" and any(m in cell.source for m in WIDGET_MAKERS)


def committed_form(nb: nbformat.NotebookNode, name: str = "the notebook") -> nbformat.NotebookNode:
    """A copy of an executed notebook in its committed form (see the module docstring).

    Raises InputError naming the cell when a widget cell has no picture output (not executed).
    """
    committed = copy.deepcopy(nb)
    committed.metadata.pop("widgets", None)
    for i, cell in enumerate(committed.cells):
        cell.metadata.pop("execution", None)
        if not is_widget_cell(cell):
            continue
        cell.metadata["tags"] = [WIDGET_TAG]
        pictures = [o for o in cell.outputs if "image/png" in o.get("data", {})]
        if len(pictures) != 1:
            raise InputError(
                f"widget cell {i} of {name} has {len(pictures)} pictures among its outputs; execute the "
                "notebook first (one picture of the widget's default view is allowed)"
            )
        pictures[0]["data"].pop(WIDGET_VIEW, None)
        cell.outputs = pictures
    return committed


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite each notebook named in ``argv`` in its committed form (atomically); exit status."""
    paths = list(sys.argv[1:] if argv is None else argv)
    if not paths:
        print("usage: python -m icubwords_lib.course.committed NOTEBOOK.ipynb [...]", file=sys.stderr)
        return 2
    try:
        for path in paths:
            save_notebook(path, committed_form(read_notebook(path), path))
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
