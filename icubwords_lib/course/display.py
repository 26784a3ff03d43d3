"""What every chapter of the course shares: the figure backend, text tables and exercise verdicts.

Exercise checks (``check_*`` in the chapter modules) never raise: they print
``right: ...`` or ``not yet: ...`` with a hint (:func:`verdict`) and return True or
False, so a notebook with a blank answer still runs from top to bottom.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Callable, Sequence

import matplotlib

if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
    matplotlib.use("Agg")
import ipywidgets as widgets  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from IPython import display as ipython_display  # noqa: E402

from ..tables import text_table  # noqa: E402

__all__ = [
    "FRAME_SIZE",
    "call_safely",
    "describe_difference",
    "PictureFallback",
    "PicturedInteractive",
    "PicturedVBox",
    "figure_png",
    "check_cases",
    "claim",
    "matches",
    "plt",
    "show_and_close",
    "text_table",
    "verdict",
]

#: Picture size (width, height) in pixels of the viewer frames the notebooks record.
FRAME_SIZE: tuple[int, int] = (240, 180)


def verdict(ok: bool, right: str, hint: str) -> bool:
    """Print ``right: ...`` if ``ok``, else ``not yet: ...`` with the hint; return ``ok``."""
    print(("right: " + right) if ok else ("not yet: " + hint))
    return ok


def claim(text: str, holds: bool) -> str:
    """One line of a robustness check: ``yes`` or ``no``, then the statement ``text``.

    The notebooks print such lines under results that vary from machine to machine (chaotic
    training): the statements are chosen so that they hold on every machine, and nbval compares them.
    """
    return f"{'yes' if holds else 'no':<4}{text}"


def call_safely(fn: Callable, *args: object) -> tuple[bool, object]:
    """Call a student's function; (True, value) or (False, error message). Never raises."""
    try:
        return True, fn(*args)
    except Exception as exc:  # a student's function may fail in any way: report, never raise
        return False, f"your function raised {type(exc).__name__}: {exc}"


def matches(got: object, want: object, atol: float = 1e-9) -> bool:
    """True when a student's result ``got`` equals ``want`` (arrays, or tuples of arrays) within
    ``atol``, with the same shapes; never raises."""
    if isinstance(want, tuple):
        if not isinstance(got, tuple | list) or len(got) != len(want):
            return False
        return all(matches(g, w, atol) for g, w in zip(got, want, strict=True))
    try:
        g, w = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    except (TypeError, ValueError):
        return False
    return g.shape == w.shape and bool(np.allclose(g, w, rtol=0.0, atol=atol))


def check_cases(
    fn: object,
    cases: Sequence[tuple],
    want: Callable[..., object] | Sequence[object],
    *,
    blank: str,
    recipe: str,
    right: str,
    atol: float = 1e-9,
) -> bool:
    """The verdict on a student's function: ``fn(*case)`` must equal ``want(*case)`` (or ``want[i]``
    when ``want`` is a sequence of expected results) within ``atol`` for every case.

    Prints ``not yet: {blank}`` when ``fn`` is not a function, ``not yet: {which case failed and
    how}. {recipe}`` when a case fails (or raises), else ``right: {right}``; returns True or False
    and never raises.
    """
    if not callable(fn):
        return verdict(False, "", blank)
    for i, case in enumerate(cases):
        ok, got = call_safely(fn, *case)
        if not ok:
            return verdict(False, "", f"{got}. {recipe}")
        expected = want(*case) if callable(want) else want[i]
        if not matches(got, expected, atol):
            problem = f"case {i + 1} of {len(cases)}: {describe_difference(got, expected)}"
            return verdict(False, "", f"{problem}. {recipe}")
    return verdict(True, right, "")


def describe_difference(got: object, want: object) -> str:
    """How a student's result differs from the expected one, in a few words (never raises)."""
    if isinstance(want, tuple):
        if not isinstance(got, tuple | list) or len(got) != len(want):
            return f"expected a tuple of {len(want)} results, got {type(got).__name__}"
        k = next(i for i, (g, w) in enumerate(zip(got, want, strict=True)) if not matches(g, w))
        return f"result {k + 1} of the {len(want)}: {describe_difference(got[k], want[k])}"
    try:
        g, w = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    except (TypeError, ValueError):
        return f"it returned {type(got).__name__}, not numbers"
    if g.shape != w.shape:
        return f"the result has shape {g.shape}, expected {w.shape}"
    return f"the result is off by up to {float(np.max(np.abs(g - w))):.3g}"


def figure_png(fig: plt.Figure) -> bytes:
    """The figure as PNG bytes (as the notebook's inline backend draws it), then closed."""
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format="png", bbox_inches="tight")
    finally:
        plt.close(fig)
    return buffer.getvalue()


class PictureFallback:
    """Mixin for an ipywidgets widget whose display also carries a PNG of its default view.

    A front end that can draw the widget (a live JupyterLab) shows the widget; one that cannot (a
    static copy on GitHub, or JupyterLab opening a committed notebook before its cells are run)
    shows the picture instead of the text ``VBox(children=(...``. Set ``fallback_png``.
    """

    fallback_png: bytes = b""

    def _repr_mimebundle_(self, **kwargs: object) -> dict | None:
        bundle = super()._repr_mimebundle_(**kwargs)  # type: ignore[misc]
        if bundle is not None and self.fallback_png:
            bundle = {**bundle, "image/png": base64.b64encode(self.fallback_png).decode("ascii")}
        return bundle


class PicturedVBox(PictureFallback, widgets.VBox):
    """A VBox whose display carries a PNG of its default view (:class:`PictureFallback`)."""


class PicturedInteractive(PictureFallback, widgets.interactive):
    """An ``ipywidgets.interactive`` whose display carries a PNG of its default view."""


def show_and_close(fig: plt.Figure) -> None:
    """Display a figure once in the notebook (or a widget's output) and close it.

    Closed even if displaying fails: a figure left open in pyplot would be shown again, outside a
    widget, by the inline backend's flush (which ``ipywidgets.interactive`` runs before every
    update) or at the end of the next cell.
    """
    try:
        ipython_display.display(fig)
    finally:
        plt.close(fig)
