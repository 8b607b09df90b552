"""Comparing regenerated data with the committed copy, across machines.

Least squares, FFTs and BLAS reductions are not bit-identical across CPUs and library
builds: the same fit gives ``-0.013726119413485048`` on one machine and
``-0.01372611941348493`` on another.  A file regenerated here is therefore compared with the
committed one number by number, within ``REL`` relative (plus ``ABS`` for values that are
zero up to rounding); strings, keys, booleans and the structure must match exactly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

#: Relative tolerance: about 4,500 ulps, far below anything an animator or a test could see,
#: far above the last-bit differences between CPUs.
REL = 1e-12
#: Absolute tolerance for values that are zero up to rounding (degrees, frames).
ABS = 1e-12


def json_differences(a: Any, b: Any, *, rel: float = REL, abs_tol: float = ABS,
                     path: str = "$") -> list[str]:
    """Every place where two JSON values differ beyond the tolerance, as ``path: a != b``."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        return [] if a == b and type(a) is type(b) else [f"{path}: {a!r} != {b!r}"]
    if isinstance(a, int | float) and isinstance(b, int | float):
        if math.isclose(a, b, rel_tol=rel, abs_tol=abs_tol):
            return []
        return [f"{path}: {a!r} != {b!r}"]
    if isinstance(a, dict) and isinstance(b, dict):
        if list(a) != list(b):
            return [f"{path}: keys {list(a)} != {list(b)}"]
        return [d for k in a for d in json_differences(a[k], b[k], rel=rel, abs_tol=abs_tol,
                                                       path=f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True))
                for d in json_differences(x, y, rel=rel, abs_tol=abs_tol, path=f"{path}[{i}]")]
    return [] if a == b and type(a) is type(b) else [f"{path}: {a!r} != {b!r}"]


def assert_json_close(a: Any, b: Any, what: str = "", *, rel: float = REL) -> None:
    """Fail, naming the first differences, unless ``a`` and ``b`` agree within ``rel``."""
    diffs = json_differences(a, b, rel=rel)
    assert not diffs, f"{what}: " + "; ".join(diffs[:5])


def assert_json_files_close(got: Path, committed: Path, *, rel: float = REL) -> None:
    """Two JSON files hold the same document within ``rel`` (text layout not compared)."""
    assert_json_close(json.loads(got.read_text(encoding="utf-8")),
                      json.loads(committed.read_text(encoding="utf-8")),
                      f"{committed} differs from the regenerated {got.name}", rel=rel)
