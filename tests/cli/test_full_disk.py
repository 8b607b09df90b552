"""Writing to a full disk: one line naming the file and the cause, exit 1, the old file kept,
no temporary file left, and none of the thousands of errors OpenUSD posts on the way.

A real full disk is a 16 KB tmpfs (mounting one needs root, which CI runs as); a file-size
limit (``RLIMIT_FSIZE``) gives the same failure anywhere, as ``File too large``.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RECIPE = ROOT / "resources" / "recipes" / "tentacle_wave.json"
SHOT = ROOT / "example_shots" / "tentacle_wave.json"
SUFFIXES = [".usda", ".usdc", ".json"]


def _cli(argv: list[str], **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", "import sys; from recipe_editor.cli import "
                           "main; sys.exit(main(sys.argv[1:]))", *argv],
                          capture_output=True, text=True, timeout=300, check=False,
                          **kw)  # type: ignore[call-overload]


@pytest.fixture
def full_disk(tmp_path: Path) -> Iterator[Path]:
    """A folder on a 16 KB tmpfs (skipped where tmpfs cannot be mounted)."""
    if not sys.platform.startswith("linux") or os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root on Linux")
    folder = tmp_path / f"tiny-{uuid.uuid4().hex[:8]}"
    folder.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(folder)],
                             capture_output=True, text=True, check=False)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=False)


def check_refused(proc: subprocess.CompletedProcess[str], out: Path, cause: str) -> None:
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, lines[:5]
    assert lines[0].startswith(f"{out}: cannot write: {cause}"), lines[0]
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_a_full_disk_is_one_line_and_keeps_the_old_file(full_disk: Path, suffix: str) -> None:
    out = full_disk / f"applied{suffix}"
    out.write_text("the old file\n")
    proc = _cli(["apply", str(RECIPE), str(SHOT), "-o", str(out)])
    check_refused(proc, out, "No space left on device")
    assert out.read_text() == "the old file\n"
    assert sorted(p.name for p in full_disk.iterdir()) == [out.name]  # no temporary file


def _limit_file_size() -> None:
    # Without ignoring SIGXFSZ the kernel kills the writer; ignored, write() fails with EFBIG.
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (8192, 8192))


@pytest.mark.parametrize("suffix", SUFFIXES)
def test_a_file_size_limit_is_one_line(tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"applied{suffix}"
    proc = _cli(["apply", str(RECIPE), str(SHOT), "-o", str(out)], preexec_fn=_limit_file_size)
    check_refused(proc, out, "File too large")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
