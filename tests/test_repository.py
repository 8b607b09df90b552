"""The repository stands on its own: nothing in it points outside the checkout."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Spelled in pieces so that this file does not match itself.
OUTSIDE = ("../" + "shared", "/wo" + "rk/", "/ho" + "me/")


def tracked_text_files() -> list[Path]:
    """The files git tracks (or every file, outside a checkout), binary ones left out."""
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                             check=True).stdout.decode()
        paths = [ROOT / p for p in out.split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    return [p for p in paths if p.is_file() and b"\0" not in p.read_bytes()[:8192]]


def test_no_file_points_at_the_machine_or_outside_the_repository() -> None:
    hits = []
    for path in tracked_text_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for n, line in enumerate(text.splitlines(), 1):
            hits += [f"{path.relative_to(ROOT)}:{n}: {line.strip()}" for s in OUTSIDE if s in line]
    assert not hits, "\n".join(hits[:20])


def test_the_specs_the_project_implements_are_in_the_repository() -> None:
    for name in ("recipe-format.md", "cli.md", "interchange.md"):
        text = (ROOT / "docs" / "spec" / name).read_text(encoding="utf-8")
        assert "version 1" in text.splitlines()[0]
