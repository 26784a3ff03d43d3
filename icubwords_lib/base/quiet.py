"""Silence pybullet's C-level output.

pybullet's C code writes to file descriptors 1 and 2 directly (a build banner,
``b3Warning`` lines, hundreds of "merge X into Y" lines while loading the iCub),
so ``contextlib.redirect_stdout`` cannot catch it. :func:`silenced_fds` points
both descriptors at ``/dev/null`` for the duration of a block, flushing Python's
own streams first so nothing of ours is lost. Every call into pybullet that can
print (import, connect, loadURDF, the first renders) goes through it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator

_lock = threading.RLock()
_depth = 0
_saved: tuple[int, int] | None = None


@contextlib.contextmanager
def silenced_fds() -> Iterator[None]:
    """Redirect OS-level stdout and stderr to /dev/null inside the block (re-entrant)."""
    global _depth, _saved
    with _lock:
        if _depth == 0:
            for stream in (sys.stdout, sys.stderr):
                with contextlib.suppress(Exception):
                    stream.flush()
            try:
                saved = (os.dup(1), os.dup(2))
            except OSError:  # no descriptors 1/2 (rare embedded cases): nothing to silence
                saved = None
            if saved is not None:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, 1)
                os.dup2(devnull, 2)
                os.close(devnull)
            _saved = saved
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0 and _saved is not None:
                os.dup2(_saved[0], 1)
                os.dup2(_saved[1], 2)
                os.close(_saved[0])
                os.close(_saved[1])
                _saved = None


def import_pybullet():  # noqa: ANN201 - returns the pybullet module
    """Import pybullet without its build banner reaching the terminal."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with silenced_fds():
        import pybullet  # inside silenced_fds: its banner goes nowhere

    return pybullet
