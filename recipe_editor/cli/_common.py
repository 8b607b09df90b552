"""Shared command-line plumbing: problem reporting, terminal-safe text, a progress bar."""

from __future__ import annotations

import re
import sys
from collections.abc import Iterable, Iterator, Sequence
from typing import Generic, TextIO, TypeVar

from recipe_editor.io.errors import Problem

T = TypeVar("T")

#: Characters a file's names may hold that would act on a terminal instead of showing:
#: C0 and C1 controls (ESC starts an escape sequence, BEL rings, CR rewrites the line),
#: DEL, line and paragraph separators, the bidirectional controls (U+202E reverses what
#: follows), the byte-order mark, and lone surrogates (which no terminal encoding holds).
_UNSAFE = re.compile("[\x00-\x1f\x7f-\x9f\u061c\u200e\u200f\u2028-\u202e\u2066-\u2069"
                     "\ufeff\ud800-\udfff]")


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code <= 0xFF else f"\\u{code:04x}"


def terminal_safe(text: str) -> str:
    """``text`` with every character that could act on a terminal written as an escape
    (``\\x1b``, ``\\u202e``), so a name read from a file shows instead of acting."""
    return _UNSAFE.sub(_escape, text)


def fail_with_problems(problems: Sequence[Problem]) -> int:
    """Print each problem on its own stderr line (terminal-safe); return exit status 1."""
    for p in problems:
        print(terminal_safe(str(p).replace("\n", " ")), file=sys.stderr)
    return 1


def usage_error(command: str, message: str) -> int:
    """Print ``recipe-editor COMMAND: error: MESSAGE`` on stderr; return exit status 2."""
    print(terminal_safe(f"recipe-editor {command}: error: {message}".replace("\n", " ")),
          file=sys.stderr)
    return 2


def split_names(text: str) -> list[str]:
    """``"a.rz, b.rz"`` -> ``["a.rz", "b.rz"]`` (empty items dropped)."""
    return [s.strip() for s in text.split(",") if s.strip()]


class Progress(Generic[T]):
    """Iterate over items with a progress bar on stderr, only when stderr is a terminal.

    Text written with :meth:`write` while the bar shows replaces the bar's line (the bar is
    drawn again below it), so a table never starts after the bar on one line.
    """

    WIDTH = 30

    def __init__(self, items: Sequence[T] | Iterable[T], label: str,
                 stream: TextIO | None = None) -> None:
        self.items = list(items)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.show = self.stream.isatty() and len(self.items) > 1
        self._drawn = ""
        self._done = 0

    def __iter__(self) -> Iterator[T]:
        for i, item in enumerate(self.items):
            self._done = i
            self._draw()
            yield item
        if self.show:
            self._done = len(self.items)
            self._draw()
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = ""

    def _bar(self) -> str:
        total = len(self.items)
        filled = int(self.WIDTH * self._done / total)
        dots = "." * (self.WIDTH - filled)
        return f"{self.label} [{'#' * filled}{dots}] {self._done}/{total}"

    def _draw(self) -> None:
        if not self.show:
            return
        bar = self._bar()
        # Spaces rub out a longer bar drawn before (no terminal escape sequences needed).
        self.stream.write("\r" + bar + " " * max(0, len(self._drawn) - len(bar)))
        self.stream.flush()
        self._drawn = bar

    def clear(self) -> None:
        """Rub the bar out, leaving the cursor at the start of its (now empty) line."""
        if self.show and self._drawn:
            self.stream.write("\r" + " " * len(self._drawn) + "\r")
            self._drawn = ""

    def write(self, text: str) -> None:
        """Write ``text`` (terminal-safe, newlines kept) where the bar was; redraw the bar."""
        self.clear()
        self.stream.write("\n".join(terminal_safe(line) for line in text.split("\n")))
        self.stream.flush()
        self._draw()


def progress(items: Sequence[T] | Iterable[T], label: str) -> Iterator[T]:
    """Yield ``items``, drawing a progress bar on stderr only when it is a terminal."""
    yield from Progress(items, label)
