"""Shared command-line plumbing: problem reporting and a terminal-only progress bar."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator, Sequence
from typing import TypeVar

from recipe_editor.io.errors import Problem

T = TypeVar("T")


def fail_with_problems(problems: Sequence[Problem]) -> int:
    """Print each problem on its own stderr line; return exit status 1."""
    for p in problems:
        print(str(p).replace("\n", " "), file=sys.stderr)
    return 1


def split_names(text: str) -> list[str]:
    """``"a.rz, b.rz"`` -> ``["a.rz", "b.rz"]`` (empty items dropped)."""
    return [s.strip() for s in text.split(",") if s.strip()]


def progress(items: Sequence[T] | Iterable[T], label: str, total: int | None = None) -> Iterator[T]:
    """Yield ``items``, drawing a progress bar on stderr only when it is a terminal."""
    items = list(items)
    total = len(items) if total is None else total
    show = sys.stderr.isatty() and total > 1
    width = 30
    for i, item in enumerate(items):
        if show:
            done = int(width * i / total)
            sys.stderr.write(f"\r{label} [{'#' * done}{'.' * (width - done)}] {i}/{total}")
            sys.stderr.flush()
        yield item
    if show:
        sys.stderr.write(f"\r{label} [{'#' * width}] {total}/{total}\n")
        sys.stderr.flush()
