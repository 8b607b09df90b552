"""A museum of named canonical splines, shared by every test (after Ts's tsTest museum).

``MUSEUM`` maps a name to a ``Spline``; ``museum(name)`` returns one.  Each
exhibit isolates one behaviour of Ts evaluation so a failing test names the
case it broke.  Times are frames, values are degrees.
"""

from __future__ import annotations

from recipe_editor.core.ts import ExtrapMode, Extrapolation, Interp, Knot, Spline, auto_tangents

__all__ = ["MUSEUM", "museum"]

C, L, H = Interp.CURVE, Interp.LINEAR, Interp.HELD


def _k(
    time: float,
    value: float,
    interp: Interp = C,
    pre: tuple[float, float] = (0.0, 0.0),
    post: tuple[float, float] = (0.0, 0.0),
    pre_value: float | None = None,
) -> Knot:
    """A knot with (width, slope) tangents."""
    return Knot(
        time=time,
        value=value,
        pre_value=pre_value,
        next_interp=interp,
        pre_tan_width=pre[0],
        pre_tan_slope=pre[1],
        post_tan_width=post[0],
        post_tan_slope=post[1],
    )


def _ex(mode: ExtrapMode, slope: float = 0.0) -> Extrapolation:
    return Extrapolation(mode, slope)


def _s_curve(pre: Extrapolation | None = None, post: Extrapolation | None = None) -> Spline:
    knots = (
        _k(0.0, 0.0, C, post=(4.0, 0.0)),
        _k(12.0, 10.0, C, pre=(4.0, 0.0), post=(2.0, 0.0)),
    )
    return Spline(knots, pre or Extrapolation(), post or Extrapolation())


def _swing(pre: ExtrapMode, post: ExtrapMode) -> Spline:
    """A fish root swing with a rise, so repeat, reset and oscillate all differ."""
    knots = (
        _k(0.0, -10.0, C, pre=(2.0, 1.0), post=(2.0, 1.5)),
        _k(6.0, 20.0, C, pre=(2.0, 0.0), post=(2.0, 0.0)),
        _k(12.0, 5.0, C, pre=(2.0, -1.0), post=(3.0, 0.5)),
        _k(18.0, 8.0, C, pre=(2.0, 0.8), post=(2.0, 0.8)),
    )
    return Spline(knots, _ex(pre), _ex(post))


def _auto_eased(times: list[float], values: list[float], pre: Extrapolation,
                post: Extrapolation) -> Spline:
    knots = [_k(t, v, C) for t, v in zip(times, values, strict=True)]
    knots = [auto_tangents(knots, i) for i in range(len(knots))]
    return Spline(tuple(knots), pre, post)


# Quaternius "Ultimate Animated Animal Pack", fox left ear (Ear2.L.rx), Gallop,
# 30 fps, CC0 1.0 -- from tests/data/real-chains/qfox_earL_Gallop.csv.
_FOX_EAR_GALLOP = [
    -0.0, -0.8945, -3.4160, -6.6547, -9.1746, -10.0681, -9.4472, -7.6385, -5.0355,
    -2.4317, -0.6215, 0.0, -0.0, -0.0, -0.0, 0.0, 0.0,
]

_REPEAT, _RESET, _OSC = ExtrapMode.LOOP_REPEAT, ExtrapMode.LOOP_RESET, ExtrapMode.LOOP_OSCILLATE

MUSEUM: dict[str, Spline] = {
    "empty": Spline(),
    "single_knot": Spline((_k(5.0, 3.0, C, pre=(1.0, 2.0), post=(1.0, 2.0)),)),
    "single_knot_sloped": Spline(
        (_k(5.0, 3.0),), _ex(ExtrapMode.SLOPED, -0.5), _ex(ExtrapMode.SLOPED, 2.0)
    ),
    "single_knot_linear_loop": Spline(
        (_k(5.0, 3.0, C, pre=(1.0, 2.0), post=(1.0, 2.0)),),
        _ex(ExtrapMode.LINEAR), _ex(_REPEAT),
    ),
    "flat": Spline((_k(0.0, 7.0, C, post=(3.0, 0.0)), _k(9.0, 7.0, C, pre=(3.0, 0.0)))),
    "s_curve": _s_curve(),
    "s_curve_thirds": Spline(
        (_k(0.0, 0.0, C, post=(4.0, 0.0)), _k(12.0, 10.0, C, pre=(4.0, 0.0)))
    ),
    "zero_width_tangents": Spline((_k(0.0, 0.0, C), _k(10.0, 5.0, C))),
    "asymmetric_tangents": Spline(
        (_k(0.0, 0.0, C, post=(8.0, 2.0)), _k(10.0, 5.0, C, pre=(1.0, -3.0)))
    ),
    "linear_ramp": Spline((_k(0.0, 0.0, L), _k(10.0, 20.0, L), _k(15.0, 5.0, L))),
    "held_steps": Spline((_k(0.0, 1.0, H), _k(4.0, 3.0, H), _k(8.0, -2.0, H))),
    "mixed_interps": Spline(
        (
            _k(0.0, 0.0, L),
            _k(4.0, 4.0, H, pre=(1.0, 1.0), post=(1.0, 1.0)),
            _k(8.0, 2.0, C, post=(1.5, -1.0)),
            _k(12.0, 6.0, L, pre=(1.5, 2.0)),
            _k(16.0, 0.0, C),
        ),
        _ex(ExtrapMode.LINEAR), _ex(ExtrapMode.LINEAR),
    ),
    "dual_valued_jump": Spline(
        (
            _k(0.0, 0.0, C, post=(2.0, 1.0)),
            _k(6.0, 10.0, C, pre=(2.0, 0.0), post=(2.0, 0.0), pre_value=3.0),
            _k(12.0, 0.0, C, pre=(2.0, -1.0)),
        )
    ),
    "dual_valued_after_held": Spline(
        (_k(0.0, 1.0, H), _k(5.0, 4.0, L, pre_value=9.0), _k(10.0, 0.0, L))
    ),
    "dual_valued_ends_linear": Spline(
        (_k(0.0, 2.0, L, pre_value=-4.0), _k(10.0, 6.0, L, pre_value=1.0)),
        _ex(ExtrapMode.LINEAR), _ex(ExtrapMode.LINEAR),
    ),
    "regressive_wide": Spline(
        (_k(0.0, 0.0, C, post=(12.0, 0.5)), _k(10.0, 10.0, C, pre=(12.0, 0.5)))
    ),
    "regressive_one_side": Spline(
        (_k(0.0, 0.0, C, post=(16.0, 0.5)), _k(10.0, 10.0, C, pre=(0.0, 0.0)))
    ),
    "regressive_lopsided": Spline(
        (_k(0.0, 0.0, C, post=(14.0, 2.0)), _k(10.0, 3.0, C, pre=(3.0, -1.0)))
    ),
    "contained_but_long": Spline(
        (_k(0.0, 0.0, C, post=(10.0, 1.0)), _k(10.0, 10.0, C, pre=(10.0, 1.0)))
    ),
    "extrap_held": _s_curve(_ex(ExtrapMode.HELD), _ex(ExtrapMode.HELD)),
    "extrap_linear_curve": Spline(
        (_k(0.0, 0.0, C, pre=(2.0, -3.0), post=(2.0, 1.0)),
         _k(10.0, 5.0, C, pre=(2.0, 2.0), post=(2.0, 7.0))),
        _ex(ExtrapMode.LINEAR), _ex(ExtrapMode.LINEAR),
    ),
    "extrap_linear_linear_segment": Spline(
        (_k(0.0, 0.0, L), _k(10.0, 5.0, L, pre_value=4.0), _k(12.0, 5.0, L)),
        _ex(ExtrapMode.LINEAR), _ex(ExtrapMode.LINEAR),
    ),
    "extrap_linear_held_segment": Spline(
        (_k(0.0, 0.0, H), _k(10.0, 5.0, H)), _ex(ExtrapMode.LINEAR), _ex(ExtrapMode.LINEAR)
    ),
    "extrap_sloped": _s_curve(_ex(ExtrapMode.SLOPED, -1.5), _ex(ExtrapMode.SLOPED, 0.25)),
    "loop_repeat": _swing(_REPEAT, _REPEAT),
    "loop_reset": _swing(_RESET, _RESET),
    "loop_oscillate": _swing(_OSC, _OSC),
    "loop_mixed": _swing(_OSC, _REPEAT),
    "loop_repeat_dual_ends": Spline(
        (_k(0.0, 1.0, L, pre_value=5.0), _k(4.0, 2.0, C, post=(1.0, 0.0)),
         _k(10.0, 3.0, L, pre=(1.0, 0.0), pre_value=7.0)),
        _ex(_REPEAT), _ex(_REPEAT),
    ),
    "loop_oscillate_held": Spline(
        (_k(0.0, 0.0, H), _k(3.0, 4.0, L), _k(7.0, 1.0, H), _k(9.0, 2.0, H)),
        _ex(_OSC), _ex(_OSC),
    ),
    # Found by the Ts oracle: a width of 7e-48 makes the segment start vertical, and both
    # Ts and we give an infinite derivative there.
    "tiny_tangent_width": Spline(
        (_k(0.0, 0.0, H), _k(0.8999999999999999, 0.0, C, post=(7.024070732549754e-48, 1.0)),
         _k(3.494814815719073, 0.0, H)),
    ),
    "fox_ear_gallop": _auto_eased(
        [float(i) for i in range(len(_FOX_EAR_GALLOP))], _FOX_EAR_GALLOP,
        _ex(_REPEAT), _ex(_REPEAT),
    ),
}


def museum(name: str) -> Spline:
    """The museum exhibit called ``name``."""
    return MUSEUM[name]
