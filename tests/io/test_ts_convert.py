"""Round trips between our splines and ``pxr.Ts.Spline``."""

from __future__ import annotations

import numpy as np
import pytest
from pxr import Ts

from recipe_editor.core.ts import (
    ExtrapMode,
    Extrapolation,
    Interp,
    Knot,
    Spline,
    evaluate,
)
from recipe_editor.io.ts_convert import from_ts, to_ts
from tests.museum import MUSEUM, museum


@pytest.mark.parametrize("name", sorted(MUSEUM))
def test_museum_round_trips_exactly(name: str) -> None:
    spline = MUSEUM[name]
    assert from_ts(to_ts(spline)) == spline


def test_to_ts_writes_every_knot_field() -> None:
    spline = museum("dual_valued_jump")
    ts = to_ts(spline)
    assert ts.GetCurveType() == Ts.CurveTypeBezier
    assert ts.GetValueTypeName() == "double"
    tk = list(ts.GetKnots().values())[1]
    k = spline.knots[1]
    assert tk.GetTime() == k.time and tk.GetValue() == k.value
    assert tk.IsDualValued() and tk.GetPreValue() == k.pre_value
    assert tk.GetNextInterpolation() == Ts.InterpCurve
    assert (tk.GetPreTanWidth(), tk.GetPreTanSlope()) == (k.pre_tan_width, k.pre_tan_slope)
    assert (tk.GetPostTanWidth(), tk.GetPostTanSlope()) == (k.post_tan_width, k.post_tan_slope)


def test_to_ts_keeps_regressive_tangents_as_authored() -> None:
    spline = museum("regressive_wide")
    ts = to_ts(spline)
    widths = [(k.GetPreTanWidth(), k.GetPostTanWidth()) for k in ts.GetKnots().values()]
    assert widths == [(0.0, 12.0), (12.0, 0.0)]
    # Ts's default authoring mode would have shortened them: that is why to_ts opts out.
    default = Ts.Spline()
    for k in ts.GetKnots().values():
        default.SetKnot(k)
    assert next(iter(default.GetKnots().values())).GetPostTanWidth() < 10.0


def test_extrapolation_modes_and_slopes_round_trip() -> None:
    for mode in ExtrapMode:
        spline = Spline(
            (Knot(0.0, 1.0), Knot(4.0, 2.0)), Extrapolation(mode, 0.75), Extrapolation(mode, -2.0)
        )
        ts = to_ts(spline)
        assert ts.GetPreExtrapolation().slope == 0.75
        assert from_ts(ts) == spline


def test_from_ts_reads_a_natively_built_spline() -> None:
    ts = Ts.Spline()
    knot = Ts.Knot()
    knot.SetTime(3.0)
    knot.SetValue(1.5)
    knot.SetNextInterpolation(Ts.InterpLinear)
    knot.SetPostTanWidth(1.0)
    knot.SetPostTanSlope(2.0)
    ts.SetKnot(knot)
    ts.SetPostExtrapolation(Ts.Extrapolation(Ts.ExtrapLoopOscillate))
    spline = from_ts(ts)
    assert spline.knots == (
        Knot(3.0, 1.5, next_interp=Interp.LINEAR, post_tan_width=1.0, post_tan_slope=2.0),
    )
    assert spline.post_extrap.mode == ExtrapMode.LOOP_OSCILLATE


def test_empty_spline_round_trips() -> None:
    assert from_ts(Ts.Spline()) == Spline()
    assert to_ts(Spline()).IsEmpty()


def test_from_ts_refuses_hermite_splines() -> None:
    ts = to_ts(museum("s_curve"))
    ts.SetCurveType(Ts.CurveTypeHermite)
    with pytest.raises(ValueError, match="Bezier"):
        from_ts(ts)


def test_from_ts_refuses_value_blocks() -> None:
    ts = to_ts(museum("linear_ramp"))
    knot = next(iter(ts.GetKnots().values()))
    knot.SetNextInterpolation(Ts.InterpValueBlock)
    ts.SetKnot(knot)
    with pytest.raises(ValueError, match="interpolation"):
        from_ts(ts)
    blocked = to_ts(museum("linear_ramp"))
    blocked.SetPreExtrapolation(Ts.Extrapolation(Ts.ExtrapValueBlock))
    with pytest.raises(ValueError, match="extrapolation"):
        from_ts(blocked)


def test_from_ts_refuses_non_double_splines() -> None:
    ts = Ts.Spline("float")
    knot = Ts.Knot("float")
    knot.SetTime(1.0)
    knot.SetValue(2.0)
    ts.SetKnot(knot)
    with pytest.raises(ValueError, match="double"):
        from_ts(ts)


# ---------------------------------------------------------------- inner loops

# Splines with inner loops, as another program writes them in .usda text: the prototype
# [start, end) repeated numPre times before itself and numPost times after, each copy
# offset in value.
LOOPED = {
    "after_unlooped_knots_linear": """
            pre: linear,
            post: linear,
            loop: (5, 13, 1, 2, 1.5),
            5: 0; pre (1, 0.5); post curve (1, 2),
            8: 4; pre (1, 0); post curve (1.5, -1),
            11: -2 & -1; pre (1, 0); post linear,
            40: 1; pre (3, 0); post curve (3, 0),""",
    "held_with_a_knot_shadowed": """
            loop: (2, 6, 2, 1, -3),
            0: 9; post linear,
            2: 1; post curve (1, 0),
            4: -3; pre (1, 2); post held,""",
    "looping_extrapolation": """
            pre: loop repeat,
            post: loop oscillate,
            loop: (0, 3, 1, 1, 2),
            0: 0; post curve (1, 1),
            1.5: 2; pre (0.5, 0); post curve (0.5, 0),""",
    "sloped": """
            pre: sloped(-0.25),
            post: sloped(2),
            loop: (10, 12.5, 0, 3, 0.75),
            10: 1; post linear,
            11: 3; post curve (0.5, 1),""",
}
# OpenUSD extrapolates after the last knot from the authored knot at the looped interval's
# end, which the loops hide inside it: unlike its own baked knots.
UNLIKE_THEIR_BAKE = """
            post: sloped(0.5),
            loop: (5, 13, 1, 0, 1.5),
            1: 0; post linear,
            5: 5; post linear,
            9: -3; post linear,
            13: 2; post linear,"""


def usda_with_spline(body: str) -> str:
    """A small shot whose ``root.rz`` holds the Bezier spline ``body`` (its knot lines)."""
    return ('#usda 1.0\n(\n    defaultPrim = "fish"\n    endTimeCode = 48\n'
            '    startTimeCode = 1\n    timeCodesPerSecond = 24\n)\n\n'
            'def "fish"\n{\n    def "root"\n    {\n        custom double rz\n'
            '        double rz.spline = {\n            bezier,' + body + "\n        }\n    }\n}\n")


def ts_spline(body: str) -> Ts.Spline:
    from pxr import Sdf, Tf

    layer = Sdf.Layer.CreateAnonymous(".usda")
    # OpenUSD warns that inner loops are deprecated each time they are touched.
    with Tf.DiagnosticTrap() as trap:
        layer.ImportFromString(usda_with_spline(body))
        spline = layer.GetAttributeAtPath("/fish/root.rz").GetSpline()
        trap.ClearWarnings()
    return spline


def _ts_values(ts: Ts.Spline, times: np.ndarray) -> np.ndarray:
    """``ts.Eval`` at ``times``; NaN where the binding raises (a looped time a rounding
    error outside the knots fails a TF_VERIFY in Ts's C++, which goes on with slope 0)."""
    from pxr import Tf

    out = []
    for t in times.tolist():
        try:
            out.append(ts.Eval(t))
        except Tf.ErrorException:
            out.append(np.nan)
    return np.array(out, dtype=float)


def _grid(spline: Spline) -> np.ndarray:
    t = spline.times
    span = t[-1] - t[0]
    return np.concatenate([np.linspace(t[0] - 3 * span, t[-1] + 3 * span, 2401), t])


@pytest.mark.parametrize("name", sorted(LOOPED))
def test_inner_loops_are_read_as_the_curve_openusd_evaluates(name: str) -> None:
    ts = ts_spline(LOOPED[name])
    spline = from_ts(ts)
    assert spline.knot_count > len(ts.GetKnots())
    times = _grid(spline)
    np.testing.assert_allclose(evaluate(spline, times), _ts_values(ts, times),
                               rtol=1e-9, atol=1e-9)


def test_a_read_inner_loop_writes_back_as_its_baked_curve() -> None:
    ts = ts_spline(LOOPED["after_unlooped_knots_linear"])
    back = to_ts(from_ts(ts))
    assert not back.HasInnerLoops()
    times = _grid(from_ts(ts))
    np.testing.assert_allclose(_ts_values(back, times), _ts_values(ts, times),
                               rtol=1e-9, atol=1e-9)


def test_inner_loops_openusd_evaluates_unlike_its_bake_are_refused() -> None:
    with pytest.raises(ValueError, match="inner loops evaluate in OpenUSD unlike the knots"):
        from_ts(ts_spline(UNLIKE_THEIR_BAKE))


def _random_looped(rng: np.random.Generator) -> Ts.Spline:
    """A random spline with inner loops: every interpolation and extrapolation, dual values,
    prototypes starting at a knot and ending anywhere, unlooped knots on either side."""
    n = int(rng.integers(2, 8))
    times = np.round(np.cumsum(rng.uniform(0.5, 5.0, n)), 3)
    lines = []
    for i, t in enumerate(times.tolist()):
        value = round(float(rng.normal(0.0, 10.0)), 3)
        pre = f"{round(float(rng.normal(0.0, 10.0)), 3)} & " if rng.random() < 0.2 else ""
        interp = rng.choice(["curve", "linear", "held"], p=[0.7, 0.2, 0.1])
        tangent = (f" ({rng.uniform(0.1, 2.0):.3f}, {rng.normal():.3f})"
                   if interp == "curve" else "")
        pre_tan = f" pre ({rng.uniform(0.1, 2.0):.3f}, {rng.normal():.3f});" if i else ""
        lines.append(f"\n            {t}: {pre}{value};{pre_tan} post {interp}{tangent},")
    start = float(times[int(rng.integers(0, n - 1))])
    end = start + round(float(rng.uniform(0.5, 8.0)), 3)
    modes = ["held", "linear", "sloped(0.5)", "loop repeat", "loop reset", "loop oscillate"]
    head = (f"\n            pre: {rng.choice(modes)},\n            post: {rng.choice(modes)},"
            f"\n            loop: ({start}, {end}, {int(rng.integers(0, 3))}, "
            f"{int(rng.integers(0, 3))}, {round(float(rng.normal(0.0, 5.0)), 3)}),")
    return ts_spline(head + "".join(lines))


def test_random_inner_loops_are_read_as_openusd_evaluates_them_or_refused() -> None:
    from recipe_editor.io.ts_convert import BAKED_TOLERANCE

    rng = np.random.default_rng(11)
    read = exact = refused = 0
    for _ in range(80):
        ts = _random_looped(rng)
        try:
            spline = from_ts(ts)
        except ValueError as exc:
            assert "inner loops evaluate in OpenUSD unlike" in str(exc)
            refused += 1
            continue
        read += 1
        t = spline.times
        span = t[-1] - t[0]
        grid = np.linspace(t[0] - 4 * span, t[-1] + 4 * span, 1601)
        # Off the knots: exactly at a seam Ts's hop can round onto either side of it.
        grid = grid[np.min(np.abs(grid[:, None] - t[None, :]), axis=1) > 1e-6]
        ref = _ts_values(ts, grid)
        comparable = ~np.isnan(ref)
        err = (np.abs(evaluate(spline, grid) - ref) / np.maximum(1.0, np.abs(ref)))[comparable]
        assert np.count_nonzero(err > BAKED_TOLERANCE) <= 1, (read, float(err.max()))
        exact += bool(err.max() <= 1e-9)
    # Most random loops read exactly; those Ts evaluates unlike its bake are refused.
    assert read >= 60 and exact >= 0.7 * read and refused >= 1, (read, exact, refused)
