"""Argument types of the command line: numbers that must be finite and in
range, counts, and output directories, checked by ``argparse`` itself, so a
bad value is a usage error (exit status 2, with the option's name) before any
work starts."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from typing import Callable


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def number_in(low: float = -math.inf, high: float = math.inf,
              low_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite float in [low, high] (``(low, high]`` with ``low_open``)."""
    left = "(" if low_open or low == -math.inf else "["
    right = ")" if high == math.inf else "]"
    interval = f"{left}{low:g}, {high:g}{right}"

    def parse(text: str) -> float:
        value = _number(text)
        above = value > low if low_open else value >= low
        if not (above and value <= high):
            raise argparse.ArgumentTypeError(f"must be a finite number in {interval}, "
                                             f"got {text!r}")
        return value

    parse.__name__ = f"number in {interval}"
    return parse


#: A finite number in (0, inf): time steps, durations.
positive_number = number_in(0.0, low_open=True)


def count(low: int = 1) -> Callable[[str], int]:
    """An argparse type: a whole number >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {low}, got {text!r}")
        return value

    parse.__name__ = f"whole number >= {low}"
    return parse


def directory_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` cannot take output files (``None`` if it can): the
    directory is created if needed and a scratch file is written and removed
    in it, the only test that also holds for the superuser and for special
    file systems."""
    path = os.path.abspath(path)
    if os.path.exists(path) and not os.path.isdir(path):
        return f"{path} is a file, not a directory"
    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as error:
        return f"directory {path} is not writable ({error.strerror})"
    return None


def output_directory(text: str) -> str:
    """An argparse type: a directory for output files, created if needed and
    checked by writing a scratch file in it (see :func:`directory_problem`)."""
    problem = directory_problem(text)
    if problem is not None:
        raise argparse.ArgumentTypeError(problem)
    return text


def assignment(text: str) -> tuple:
    """An argparse type: ``NAME=VALUE`` with a finite number or true/false as value."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    lowered = value.strip().lower()
    if lowered in ("true", "false"):
        return name.strip(), lowered == "true"
    return name.strip(), _number(value)
