"""What every chapter of the course shares: the figure backend, text tables and exercise verdicts.

Exercise checks (``check_*`` in the chapter modules) never raise: they print
``right: ...`` or ``not yet: ...`` with a hint (:func:`verdict`) and return True or
False, so a notebook with a blank answer still runs from top to bottom.
"""

from __future__ import annotations

from collections.abc import Callable

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from IPython import display as ipython_display  # noqa: E402

from ..tables import text_table  # noqa: E402

__all__ = ["FRAME_SIZE", "call_safely", "plt", "show_and_close", "text_table", "verdict"]

#: Picture size (width, height) in pixels of the viewer frames the notebooks record.
FRAME_SIZE: tuple[int, int] = (240, 180)


def verdict(ok: bool, right: str, hint: str) -> bool:
    """Print ``right: ...`` if ``ok``, else ``not yet: ...`` with the hint; return ``ok``."""
    print(("right: " + right) if ok else ("not yet: " + hint))
    return ok


def call_safely(fn: Callable, *args: object) -> tuple[bool, object]:
    """Call a student's function; (True, value) or (False, error message). Never raises."""
    try:
        return True, fn(*args)
    except Exception as exc:  # a student's function may fail in any way: report, never raise
        return False, f"your function raised {type(exc).__name__}: {exc}"


def show_and_close(fig: plt.Figure) -> None:
    """Display a figure in the notebook (or a widget's output) and close it."""
    ipython_display.display(fig)
    plt.close(fig)
