"""What every chapter of the course shares: the figure backend, text tables and exercise verdicts.

Exercise checks (``check_*`` in the chapter modules) never raise: they print
``right: ...`` or ``not yet: ...`` with a hint (:func:`verdict`) and return True or
False, so a notebook with a blank answer still runs from top to bottom.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from IPython import display as ipython_display  # noqa: E402

__all__ = ["FRAME_SIZE", "call_safely", "plt", "show_and_close", "text_table", "verdict"]

#: Picture size (width, height) in pixels of the viewer frames the notebooks record.
FRAME_SIZE: tuple[int, int] = (240, 180)


def text_table(columns: Sequence[tuple[str, str]], rows: Iterable[Sequence[object]]) -> str:
    """A plain-text table: one line of headers, then one line per row.

    ``columns``: (header, format) per column, the format as in an f-string, e.g. ``">8d"``
    or ``"<10"``; the header is aligned and padded as the format's alignment and width say.
    A cell that is a string is only aligned and padded (its format's type is dropped).
    """

    def spec(fmt: str) -> str:  # "<10" or ">8.3f" -> the alignment and width only
        head = fmt.rstrip("0123456789.,_bcdeEfFgGnosxX%")
        rest = fmt[len(head) :]
        width = rest.split(".")[0].rstrip("bcdeEfFgGnosxX%")
        return head + width

    lines = ["".join(f"{h:{spec(f)}}" for h, f in columns)]
    for row in rows:
        cells = (
            f"{v:{spec(f)}}" if isinstance(v, str) else f"{v:{f}}"
            for (_, f), v in zip(columns, row, strict=True)
        )
        lines.append("".join(cells))
    return "\n".join(lines)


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
