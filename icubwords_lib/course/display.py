"""What every chapter of the course shares: the figure backend, text tables and exercise verdicts.

Exercise checks (``check_*`` in the chapter modules) never raise: they print
``right: ...`` or ``not yet: ...`` with a hint (:func:`verdict`) and return True or
False, so a notebook with a blank answer still runs from top to bottom.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Callable, Sequence

from icubwords_lib.reports.figure_backend import use_file_backend

use_file_backend()  # before pyplot: no display, draw to files (a notebook keeps its inline backend)
import ipywidgets as widgets  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from IPython import display as ipython_display  # noqa: E402

from icubwords_lib.base.tables import text_table  # noqa: E402
from icubwords_lib.course.own_work import refusal  # noqa: E402

__all__ = [
    "FRAME_SIZE",
    "call_safely",
    "first_difference",
    "hint_pointer",
    "not_yet",
    "own_work",
    "short",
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


def hint_pointer(exercise_id: str) -> str:
    """The end of a "not yet" line: where the next hint is, ``for a hint: course.show_hint("2.2")``."""
    return f'for a hint: course.show_hint("{exercise_id}")'


def not_yet(exercise_id: str, problem: str) -> bool:
    """Print ``not yet: {problem}; for a hint: course.show_hint(...)`` and return False.

    The first wrong answer says what differs, never the formula: the formula is a hint the
    student asks for (:func:`icubwords_lib.course.exercises.show_hint`).
    """
    return verdict(False, "", f"{problem}; {hint_pointer(exercise_id)}")


def own_work(fn: object, library: Sequence[object]) -> bool:
    """True when ``fn`` may be checked; else print the one-line refusal (the answer is, or calls, one
    of the ``library`` objects: :func:`~.own_work.refusal`) and return False. Never raises."""
    reason = refusal(fn, library)
    if reason is None:
        return True
    verdict(False, "", reason)
    return False


def check_cases(
    fn: object,
    cases: Sequence[tuple],
    want: Callable[..., object] | Sequence[object],
    *,
    exercise: str,
    blank: str,
    right: str,
    library: Sequence[object] = (),
    case_names: Sequence[str] | None = None,
    where: Callable[[tuple[int, ...]], str] | None = None,
    results: Sequence[str] | None = None,
    atol: float = 1e-9,
) -> bool:
    """The verdict on a student's function: ``fn(*case)`` must equal ``want(*case)`` (or ``want[i]``
    when ``want`` is a sequence of expected results) within ``atol`` for every case.

    Prints ``not yet: {blank}`` when ``fn`` is not a function; the refusal of :func:`own_work`
    when it is (or calls) one of the ``library`` objects; ``not yet: case i of n ({case name}):
    {where it differs, what it got and what was wanted}; for a hint: ...`` when a case fails (or
    raises); else ``right: {right}``. ``where`` names an element of the result from its index,
    ``results`` the parts of a tuple result (e.g. ``("y", "h")``).
    Returns True or False and never raises.
    """
    if not callable(fn):
        return verdict(False, "", blank)
    if not own_work(fn, library):
        return False
    for i, case in enumerate(cases):
        name = f"case {i + 1} of {len(cases)}" + (f" ({case_names[i]})" if case_names else "")
        ok, got = call_safely(fn, *case)
        if not ok:
            return not_yet(exercise, f"{name}: {got}")
        expected = want(*case) if callable(want) else want[i]
        if not matches(got, expected, atol):
            return not_yet(exercise, f"{name}: {first_difference(got, expected, atol, where, results)}")
    return verdict(True, right, "")


def short(value: object) -> str:
    """A result in a few characters: a number to 4 significant digits, an array's first values."""
    if value is None or isinstance(value, bool | str):
        return repr(value)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return f"a {type(value).__name__}"
    if arr.ndim == 0:
        return f"{float(arr):.4g}"
    flat = ", ".join(f"{v:.4g}" for v in arr.ravel()[:4])
    more = ", ..." if arr.size > 4 else ""
    return f"[{flat}{more}]" if arr.ndim == 1 else f"an array of shape {arr.shape} [{flat}{more}]"


def first_difference(
    got: object,
    want: object,
    atol: float = 1e-9,
    where: Callable[[tuple[int, ...]], str] | None = None,
    results: Sequence[str] | None = None,
) -> str:
    """Where a student's result first differs from the expected one, with both values (never raises).

    E.g. ``y, at [3]: got 0.5213, wanted 0.6101 (off by up to 0.09 over all)``; ``results`` names
    the parts of a tuple result (default ``result 1 of the 2``, ...).
    """
    try:
        if isinstance(want, tuple):
            if not isinstance(got, tuple | list) or len(got) != len(want):
                return f"expected a tuple of {len(want)} results, got {short(got)}"
            k = next(i for i, (g, w) in enumerate(zip(got, want, strict=True)) if not matches(g, w, atol))
            part = results[k] if results and k < len(results) else f"result {k + 1} of the {len(want)}"
            inner = first_difference(got[k], want[k], atol, where)
            return f"{part} {inner}" if inner.startswith("at [") else f"{part}: {inner}"
        try:
            g, w = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
        except (TypeError, ValueError):
            return f"it returned {short(got)}, not numbers"
        if g.shape != w.shape:
            return f"it returned shape {g.shape}, wanted shape {w.shape}"
        if g.ndim == 0:
            return f"got {short(g)}, wanted {short(w)}"
        bad = ~np.isclose(g, w, rtol=0.0, atol=atol)
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        place = where(idx) if where else f"at [{', '.join(map(str, idx))}]"
        off = float(np.nanmax(np.abs(g - w))) if np.isfinite(g).all() else float("nan")
        return f"{place}: got {g[idx]:.4g}, wanted {w[idx]:.4g} (off by up to {off:.3g} over all)"
    except Exception:  # a student's result may be anything: describe it plainly, never raise
        return f"it returned {short(got)}"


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
