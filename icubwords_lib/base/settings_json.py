"""Settings dataclasses back from their stored JSON (one reader for every kind of settings)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

S = TypeVar("S")


def settings_from_json(cls: type[S], data: Mapping[str, Any], before: Mapping[str, Any] | None = None) -> S:
    """A settings dataclass from its ``asdict`` JSON: unknown keys dropped, lists back to tuples, and
    a field of ``before`` that is missing (a file written before the field existed) read as the value
    ``before`` gives it (the one every run had then), not as today's default."""
    known = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items() if k in known}
    return cls(**{**(before or {}), **values})
