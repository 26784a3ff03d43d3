"""A tqdm progress bar on stderr that can be switched off (a no-op object then)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator


class _NoBar:
    def update(self, n: int = 1) -> None:  # noqa: D102
        pass

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:  # noqa: D102
        pass

    def refresh(self) -> None:  # noqa: D102
        pass


@contextlib.contextmanager
def progress_bar(total: int, desc: str, disable: bool = False, unit: str = "trial") -> Iterator:
    """Yield a bar with ``update(n)``; tqdm.auto on stderr, or a silent stand-in when disabled."""
    if disable:
        yield _NoBar()
        return
    from tqdm.auto import tqdm  # only when a bar is shown

    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True, mininterval=0.5)
    try:
        yield bar
    finally:
        bar.close()
