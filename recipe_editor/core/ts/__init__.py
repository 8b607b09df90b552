"""OpenUSD Ts splines (Bezier curve type, double values) and their exact evaluation.

The names below are the package's surface; everything outside ``core/ts`` imports them
from here.  Inside, modules import one way (import-linter checks it):

- ``knots``: ``Knot``, ``KnotColumns``, ``Interp``, ``ExtrapMode``, ``Extrapolation``;
- ``layout``: the tables a spline becomes, their codes, and Ts's constants and limits;
- ``exact``: evaluation from those tables, as ``pxr.Ts`` computes it;
- ``kernel``: the compiled loop of the fast path (numba, loaded on first use);
- ``fastpath``: piecewise-polynomial tables fitted to the exact evaluator, read by the kernel;
- ``spline``: ``Spline`` (which keeps its tables) and the evaluation functions;
- ``tangents``: ``auto_tangents``, Ts's auto-ease for a new knot.

See docs/splines.md.
"""

from recipe_editor.core.ts.fastpath import PackCache
from recipe_editor.core.ts.knots import (
    INTERP_CODES,
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    KnotColumns,
)
from recipe_editor.core.ts.spline import (
    FAST_MIN_SAMPLES,
    Spline,
    build_fast_tables,
    evaluate,
    evaluate_derivative,
    evaluate_many,
    evaluate_many_derivative,
    fast_evaluate,
    fast_evaluate_many,
)
from recipe_editor.core.ts.tangents import auto_tangents

__all__ = [
    "FAST_MIN_SAMPLES",
    "INTERP_CODES",
    "ExtrapMode",
    "Extrapolation",
    "Interp",
    "Knot",
    "KnotColumns",
    "PackCache",
    "Spline",
    "auto_tangents",
    "build_fast_tables",
    "evaluate",
    "evaluate_derivative",
    "evaluate_many",
    "evaluate_many_derivative",
    "fast_evaluate",
    "fast_evaluate_many",
]
