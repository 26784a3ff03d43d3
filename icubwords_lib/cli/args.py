"""Argument types shared by the commands: each rejects bad text with one line naming it."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from icubwords_lib.base.errors import InputError


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; give a positive integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not allowed; give a positive integer")
    return value


def nonneg_int(text: str) -> int:
    """An integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; give an integer >= 0") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} is not allowed; give an integer >= 0")
    return value


def finite_float(text: str) -> float:
    """A finite number."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text} is not allowed; give a positive number")
    return value


def checked_int(check: Callable[[int], int]) -> Callable[[str], int]:
    """An argparse type: an integer that the library's ``check`` accepts (its bounds, its message)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        try:
            return check(value)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = "integer"  # argparse names the type in its own messages
    return parse


def checked_float(check: Callable[[float], float]) -> Callable[[str], float]:
    """An argparse type: a number that the library's ``check`` accepts (its bounds, its message)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        try:
            return check(value)
        except InputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = "number"
    return parse


def path_text(text: str) -> Path:
    """A file or folder name: any text but the empty one (``Path("")`` would mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not a file or folder name; give a path (. for here)")
    return Path(text)
