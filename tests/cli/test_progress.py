"""The progress bar on a real terminal (a pty): drawn while shots are worked through, rubbed
out before each extraction table, so every table line starts on a line of its own."""

from __future__ import annotations

import os
import pty
import select
import shutil
import subprocess
import sys
from pathlib import Path

from recipe_editor.cli._common import Progress

ROOT = Path(__file__).resolve().parents[2]
FOX = ROOT / "example_shots" / "fox_tail_eating.json"


def screen(raw: str) -> list[str]:
    """What a terminal shows for ``raw``: ``\\r`` returns to the line's start and later
    characters overwrite earlier ones (trailing blanks dropped)."""
    lines: list[str] = []
    for text in raw.replace("\r\n", "\n").split("\n"):
        row: list[str] = []
        col = 0
        for ch in text:
            if ch == "\r":
                col = 0
                continue
            if col < len(row):
                row[col] = ch
            else:
                row.append(ch)
            col += 1
        lines.append("".join(row).rstrip())
    return lines


def run_on_a_terminal(argv: list[str], cwd: Path) -> tuple[int, str]:
    """``recipe-editor ARGV`` with its stderr on a pty: exit status and what it wrote there."""
    main_fd, tty_fd = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from recipe_editor.cli import "
                             "main; sys.exit(main(sys.argv[1:]))", *argv],
                            cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=tty_fd)
    os.close(tty_fd)
    chunks: list[bytes] = []
    while True:
        ready, _, _ = select.select([main_fd], [], [], 120)
        if not ready:
            proc.kill()
            raise AssertionError("no output for 120 s")
        try:
            data = os.read(main_fd, 65536)
        except OSError:  # EIO: the process closed its end of the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(main_fd)
    return proc.wait(timeout=60), b"".join(chunks).decode("utf-8")


def test_batch_extract_clears_the_bar_before_each_table(tmp_path: Path) -> None:
    for name in ("a.json", "b.json", "c.json"):
        shutil.copyfile(FOX, tmp_path / name)
    status, raw = run_on_a_terminal(["extract", "a.json", "b.json", "c.json", "--source",
                                     "Tail2.rz", "--targets", "Tail3.rz,Tail4.rz", "-o", "out/"],
                                    tmp_path)
    assert status == 0, raw
    assert "extract [" in raw  # a terminal gets the bar
    shown = screen(raw)
    headers = [i for i, line in enumerate(shown) if line.endswith("Tail2.rz -> 2 target(s)")]
    assert len(headers) == 3, shown
    for i in headers:
        assert shown[i].startswith(("a.json", "b.json", "c.json")), shown[i]
        assert shown[i + 1].startswith("  target "), shown[i + 1]
    assert not any("extract [" in line and "target" in line for line in shown), shown
    assert shown[-2] == f"extract [{'#' * Progress.WIDTH}] 3/3", shown


def test_off_a_terminal_there_is_no_bar(tmp_path: Path) -> None:
    for name in ("a.json", "b.json"):
        shutil.copyfile(FOX, tmp_path / name)
    proc = subprocess.run([sys.executable, "-c", "import sys; from recipe_editor.cli import "
                           "main; sys.exit(main(sys.argv[1:]))", "extract", "a.json", "b.json",
                           "--source", "Tail2.rz", "--targets", "Tail3.rz", "-o", "out/"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "extract [" not in proc.stderr and "\r" not in proc.stderr


def test_screen_sees_what_a_terminal_sees() -> None:
    assert screen("abc [###] 1/2\rx\n") == ["xbc [###] 1/2", ""]
    assert screen("bar 1/2\r       \rtable\n") == ["table", ""]
