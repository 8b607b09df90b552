"""Hostile inputs for the command line: each a command, the exit status it must give and
the message its stderr must hold (``docs/robustness.md``).

:func:`prepare` makes every file the cases name in one folder (FIFOs, sparse 60 MB
layers, symlinks: nothing git could hold); ``tests/cli/test_hostile_cli.py`` runs each
case as a real process, and ``benchmarks/bench_hostile.py`` prints each case's exit
status, message and peak memory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

ROOT = Path(__file__).resolve().parents[2]
BAD = ROOT / "tests" / "data" / "bad"
CRASHER = BAD / "crashers" / "usdc_one_byte_changed.usdc"
RECIPE = ROOT / "resources" / "recipes" / "fish_swim.json"
SHOT = ROOT / "example_shots" / "fish_swim_turns.json"
#: Characters that act on a terminal: escape (a colour change), bell, right-to-left override.
HOSTILE_NAME = "ro\x1b[31mot\x07\u202e.rz"

USDA_HEAD = """#usda 1.0
(
    defaultPrim = "fish"
    endTimeCode = 48
    startTimeCode = 1
    timeCodesPerSecond = 24
{extra})
"""
USDA_BODY = """
def "fish"{arcs}
{{
    def "root"
    {{
        custom double rz
        double rz.spline = {{
            bezier,
            1: 0; post curve (2, 1.5),
            13: 12; post linear,
            25: -3; post held,
        }}
    }}
}}
"""


@dataclass(frozen=True)
class Case:
    """``recipe-editor ARGV`` run in the prepared folder must exit ``status`` with
    ``message`` in its stderr (one line per problem, never a traceback)."""

    name: str
    argv: tuple[str, ...]
    status: int
    message: str
    #: Files that must not exist afterwards (nothing written on failure).
    not_written: tuple[str, ...] = ()
    #: Text stdout must hold exactly ("" for nothing at all), or None for anything.
    stdout: str | None = ""


def _usda(path: Path, *, sublayers: tuple[str, ...] = (), arcs: str = "",
          body: bool = True) -> None:
    extra = ("    subLayers = [" + ", ".join(f"@{s}@" for s in sublayers) + "]\n"
             if sublayers else "")
    text = USDA_HEAD.format(extra=extra) + (USDA_BODY.format(arcs=arcs) if body else "")
    path.write_text(text, encoding="utf-8")


def prepare(folder: Path) -> Path:
    """Make every file the cases use in ``folder``; returns it."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(RECIPE, folder / "r.json")
    shutil.copyfile(SHOT, folder / "s.json")
    shutil.copyfile(SHOT, folder / "s2.json")
    (folder / "rlink.json").symlink_to("r.json")
    (folder / "slink.json").symlink_to("s.json")
    (folder / "adir").mkdir()
    shutil.copyfile(CRASHER, folder / "damaged.usdc")
    _usda(folder / "sublayers_crasher.usda", sublayers=("./damaged.usdc",), body=False)
    _usda(folder / "references_crasher.usda", arcs=" (references = @./damaged.usdc@)")
    _usda(folder / "payload_crasher.usda", arcs=" (payload = @./damaged.usdc@)")
    os.mkfifo(folder / "fifo.json")
    os.mkfifo(folder / "fifo.usda")
    _usda(folder / "sublayers_fifo.usda", sublayers=("./fifo.usda",))
    _usda(folder / "references_fifo.usda", arcs=" (references = @./fifo.usda@)")
    big = []
    for i in range(6):
        with (folder / f"big{i}.usda").open("wb") as fh:
            fh.truncate(60 * 1024 * 1024)
        big.append(f"./big{i}.usda")
    _usda(folder / "six_big_sublayers.usda", sublayers=tuple(big))
    _usda(folder / "sublayers_missing.usda", sublayers=("./gone.usda",), body=False)
    _usda(folder / "sublayers_url.usda", sublayers=("http://example.com/anim.usda",),
          body=False)
    _usda(folder / "sublayers_passwd.usda", sublayers=("/etc/passwd",), body=False)
    _usda(folder / "sublayers_itself.usda", sublayers=("./sublayers_itself.usda",))
    _usda(folder / "base.usda")
    _usda(folder / "layered.usda", sublayers=("./base.usda",), body=False)

    shot = json.loads(SHOT.read_text("utf-8"))
    surrogate = json.dumps({**shot, "name": "@S"}).replace('"@S"', '"fish\\ud800"')
    (folder / "surrogate_name.json").write_text(surrogate, encoding="utf-8")
    hostile = json.loads(SHOT.read_text("utf-8"))
    copy = json.loads(json.dumps(hostile["avars"][0]))
    copy["name"] = HOSTILE_NAME
    hostile["avars"].append(copy)
    plain = json.loads(json.dumps(hostile))
    plain["avars"][1]["name"] = "root_copy.rz"
    (folder / "copy.json").write_text(json.dumps(plain), encoding="utf-8")
    (folder / "hostile_names.json").write_text(json.dumps(hostile, ensure_ascii=False),
                                               encoding="utf-8")
    huge = json.loads(SHOT.read_text("utf-8"))
    root = next(a for a in huge["avars"] if a["name"] == "root.rz")
    for knot in root["spline"]["knots"]:
        knot["value"] = 1e12 if knot["value"] >= 0 else -1e12
    (folder / "values_at_the_limit.json").write_text(json.dumps(huge), encoding="utf-8")
    return folder


CASES: tuple[Case, ...] = (
    # ---- §1 crashes and hangs
    Case("validate a .usda sublayering a crashing .usdc", ("validate", "sublayers_crasher.usda"),
         1, "subLayer @./damaged.usdc@: damaged OpenUSD data: OpenUSD crashed reading this layer"),
    Case("apply to a .usda referencing a crashing .usdc",
         ("apply", "r.json", "references_crasher.usda", "-o", "out.json"),
         1, "reference @./damaged.usdc@: damaged OpenUSD data: OpenUSD crashed",
         not_written=("out.json",)),
    Case("sample a .usda whose payload is a crashing .usdc",
         ("sample", "payload_crasher.usda", "--avars", "root.rz", "--frames", "1:2"),
         1, "payload @./damaged.usdc@: damaged OpenUSD data: OpenUSD crashed"),
    Case("a FIFO as the shot", ("apply", "r.json", "fifo.json", "-o", "out.json"),
         1, "fifo.json: is a FIFO (named pipe), not a regular file", not_written=("out.json",)),
    Case("a FIFO as the recipe", ("apply", "fifo.json", "s.json", "-o", "out.json"),
         1, "fifo.json: is a FIFO (named pipe), not a regular file", not_written=("out.json",)),
    Case("a FIFO as a .usda shot", ("validate", "fifo.usda"), 1, "fifo.usda: is a FIFO"),
    Case("a FIFO as a subLayer", ("validate", "sublayers_fifo.usda"),
         1, "subLayer @./fifo.usda@: is a FIFO (named pipe), not a regular file"),
    Case("a FIFO as a reference", ("convert", "references_fifo.usda", "out.json"),
         1, "reference @./fifo.usda@: is a FIFO", not_written=("out.json",)),
    Case("six 60 MB subLayers", ("validate", "six_big_sublayers.usda"),
         1, "subLayer @./big0.usda@: is 60 MB: the shot and its layers would come to"),
    # ---- §2 silent wrong answers
    Case("a missing subLayer", ("apply", "r.json", "sublayers_missing.usda", "-o", "out.json"),
         1, "subLayer @./gone.usda@: no such file", not_written=("out.json",)),
    Case("an http:// subLayer", ("validate", "sublayers_url.usda"),
         1, "subLayer @http://example.com/anim.usda@: is not a local file"),
    Case("/etc/passwd as a subLayer", ("validate", "sublayers_passwd.usda"),
         1, "subLayer @/etc/passwd@: not a readable OpenUSD layer"),
    Case("a layer that sublayers itself", ("validate", "sublayers_itself.usda"),
         1, "makes a cycle of layers: sublayers_itself.usda -> sublayers_itself.usda"),
    Case("validate lists every layer a stage read", ("validate", "layered.usda"), 0, "",
         stdout=None),
    Case("-o is the recipe", ("apply", "r.json", "s.json", "-o", "r.json"),
         2, "-o 'r.json' is the recipe (r.json); refusing to overwrite an input"),
    Case("-o is the recipe through a symlink", ("apply", "r.json", "s.json", "-o", "rlink.json"),
         2, "-o 'rlink.json' is the recipe (r.json)"),
    Case("-o is the input shot", ("apply", "r.json", "s.json", "-o", "slink.json"),
         2, "would replace the input shot s.json; pass --force to overwrite it"),
    Case("-o is an existing folder", ("apply", "r.json", "s.json", "-o", "adir"),
         2, "-o 'adir' is a folder; name a file, or write adir/"),
    Case("extract -o is the input shot",
         ("extract", "s.json", "--source", "root.rz", "--targets", "tail.rz", "-o", "s.json"),
         2, "-o 's.json' is an input shot (s.json)"),
    Case("convert onto itself", ("convert", "s.json", "slink.json"), 2, "is IN itself"),
    Case("extract --highpass 1e300 prints nothing that would not load",
         ("extract", "copy.json", "--source", "root.rz", "--targets", "root_copy.rz",
          "--highpass", "1e300"),
         1, "copy.json: not written, the recipe could not be opened again: "
         "$.ingredients[0].filter.cutoff_period: 1e+300 is out of range"),
    # ---- §3 one line where a traceback was
    Case("a result outside the format's ranges",
         ("apply", "r.json", "values_at_the_limit.json", "-o", "out.usda"),
         1, "out.usda: not saved, the shot could not be opened again", not_written=("out.usda",)),
    Case("a lone surrogate in a shot name", ("apply", "r.json", "surrogate_name.json", "-o",
                                             "out.json"),
         1, "surrogate_name.json: $.name: holds a lone surrogate \\ud800",
         not_written=("out.json",)),
    Case("extract --highpass 2e6 -o",
         ("extract", "copy.json", "--source", "root.rz", "--targets", "root_copy.rz",
          "--highpass", "2e6", "-o", "x.json"),
         1, "2000000.0 is out of range: must be in (0, 1000000]", not_written=("x.json",)),
    Case("--frames=-1e308:1e308:1e300",
         ("sample", "s.json", "--avars", "root.rz", "--frames=-1e308:1e308:1e300"),
         2, "2e+08 frames is over the limit of 2,000,000 values"),
    Case("--min-shift above --max-shift",
         ("extract", "s.json", "--source", "root.rz", "--targets", "tail.rz", "--min-shift", "5",
          "--max-shift", "2"), 2, "--min-shift 5 is above --max-shift 2"),
    Case("--max-shift nan",
         ("extract", "s.json", "--source", "root.rz", "--targets", "tail.rz", "--max-shift",
          "nan"), 2, "argument --max-shift: 'nan' is not a finite number"),
    Case("gui --frame nan", ("gui", "s.json", "--frame", "nan"),
         2, "argument --frame: 'nan' is not a finite number"),
    # ---- §4 the terminal
    Case("control and bidi characters in an 'it has:' list",
         ("sample", "hostile_names.json", "--avars", "nope.rz", "--frames", "1:2"),
         1, "(it has: root.rz, ro\\x1b[31mot\\x07\\u202e.rz)"),
    Case("control and bidi characters in the extract table",
         ("extract", "hostile_names.json", "--source", "root.rz", "--targets", HOSTILE_NAME,
          "-o", "hostile_recipe.json"), 0, "  ro\\x1b[31mot\\x07\\u202e.rz "),
    # ---- the batch form
    Case("a file name as -o with several shots",
         ("apply", "r.json", "s.json", "s2.json", "-o", "out.usda"),
         2, "-o 'out.usda' names a file, but 2 shots make 2 files: give a folder, such as out/"),
    Case("several shots into a folder as .usdc",
         ("apply", "r.json", "s.json", "s2.json", "-o", "batch/", "--format", "usdc"), 0, ""),
)


@dataclass(frozen=True)
class Result:
    """What one case did: exit status, stdout, stderr, peak memory (MB), seconds."""

    status: int
    stdout: str
    stderr: str
    peak_mb: float
    seconds: float


def run_case(case: Case, folder: Path, env: dict[str, str] | None = None,
             timeout: float = 300.0) -> Result:
    """Run ``case`` as a real process in ``folder`` (killed after ``timeout`` seconds)."""
    cmd = [sys.executable, "-c", "import sys; from recipe_editor.cli import main; "
           "sys.exit(main(sys.argv[1:]))", *case.argv]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=env)
    chunks: dict[str, bytes] = {}

    def drain(name: str, stream: IO[bytes]) -> None:
        chunks[name] = stream.read()

    readers = [threading.Thread(target=drain, args=(n, s)) for n, s in
               (("out", proc.stdout), ("err", proc.stderr))]
    for r in readers:
        r.start()
    # wait4, not wait: its resource usage is this command's own, the guard process it may
    # start included, so the peak memory is per case.
    deadline = time.monotonic() + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() > deadline:
            proc.kill()
            os.wait4(proc.pid, 0)
            proc.returncode = -9
            for r in readers:
                r.join()
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()
            raise AssertionError(f"{case.name}: still running after {timeout} s")
        time.sleep(0.01)
    seconds = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    for r in readers:
        r.join()
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()
    return Result(proc.returncode, chunks["out"].decode("utf-8", "replace"),
                  chunks["err"].decode("utf-8", "replace"), usage.ru_maxrss / 1024, seconds)
