"""The one exception a loader lets escape, carrying every problem found."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Problem:
    """One problem: the file, a JSON path inside it (``$.ingredients[0].name``, or ``""``),
    and a sentence for the animator."""

    file: str
    path: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}: {self.path}" if self.path else self.file
        return f"{where}: {self.message}"


class LoadError(Exception):
    """A file could not be loaded; ``problems`` lists every reason, one line each."""

    def __init__(self, problems: list[Problem] | Problem) -> None:
        if isinstance(problems, Problem):
            problems = [problems]
        self.problems: list[Problem] = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    def summary(self, limit: int = 5) -> str:
        """The first ``limit`` problems on one line, without the file name."""
        lines = [f"{p.path}: {p.message}" if p.path else p.message
                 for p in self.problems[:limit]]
        more = len(self.problems) - limit
        return "; ".join(lines) + (f" (and {more} more)" if more > 0 else "")
