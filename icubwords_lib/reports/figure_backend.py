"""The figure backend of the library: figures are drawn to files (Agg) unless a notebook shows them.

Every module that draws calls :func:`use_file_backend` before it imports ``matplotlib.pyplot``, so
that a command run without a display draws to files, while a notebook keeps its inline backend
(``MPLBACKEND`` is checked by the command line, :func:`icubwords_lib.cli.commands.environment_problem`).
"""

from __future__ import annotations

import matplotlib

#: The backends kept as they are: Agg itself and the inline backend of a Jupyter notebook.
KEPT_BACKENDS: tuple[str, ...] = ("agg", "module://matplotlib_inline.backend_inline")


def use_file_backend() -> str:
    """Switch matplotlib to Agg unless its backend is one of :data:`KEPT_BACKENDS`; return the
    backend in use (lower case)."""
    if matplotlib.get_backend().lower() not in KEPT_BACKENDS:
        matplotlib.use("Agg")
    return matplotlib.get_backend().lower()
