"""Zero-phase FFT filters: response, zero phase, edge handling, periodic signals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from recipe_editor.core.filtering import (
    DEFAULT_ORDER,
    continuation,
    fft_filter,
    response,
    stroke_period,
)

DT = 0.25
T = np.arange(0.0, 400.0, DT)


def test_response_is_butterworth_shaped() -> None:
    fc = 1 / 48.0
    f = np.array([0.0, fc, 2 * fc, 0.5 * fc])
    low = response(f, "lowpass", 48.0)
    high = response(f, "highpass", 48.0)
    np.testing.assert_allclose(low, 1 / np.sqrt(1 + (f / fc) ** (2 * DEFAULT_ORDER)))
    assert high[0] == 0.0
    np.testing.assert_allclose(high[1:], 1 / np.sqrt(1 + (fc / f[1:]) ** (2 * DEFAULT_ORDER)))
    assert low[1] == pytest.approx(2 ** -0.5) and high[1] == pytest.approx(2 ** -0.5)
    # A higher order cuts sharper: less of 2 fc passes the low-pass.
    assert response(f, "lowpass", 48.0, order=8.0)[2] < low[2]


def test_periodic_signal_gets_exactly_each_harmonic_gain() -> None:
    t = np.arange(0.0, 96.0, DT)
    slow, fast = np.sin(2 * np.pi * t / 96.0), np.cos(2 * np.pi * t / 12.0)
    g_slow, g_fast = response(np.array([1 / 96.0, 1 / 12.0]), "lowpass", 24.0, order=3.0)
    out = fft_filter(slow + fast + 4.0, "lowpass", 24.0, order=3.0, periodic=True, dt=DT)
    np.testing.assert_allclose(out, g_slow * slow + g_fast * fast + 4.0, atol=1e-10)
    h_slow, h_fast = response(np.array([1 / 96.0, 1 / 12.0]), "highpass", 24.0, order=3.0)
    high = fft_filter(slow + fast + 4.0, "highpass", 24.0, order=3.0, periodic=True, dt=DT)
    np.testing.assert_allclose(high, h_slow * slow + h_fast * fast, atol=1e-10)


def test_zero_phase_keeps_a_feature_where_it_is() -> None:
    bump = np.exp(-0.5 * ((T - 170.0) / 6.0) ** 2)
    out = fft_filter(bump, "lowpass", 30.0, dt=DT)
    assert T[np.argmax(out)] == pytest.approx(170.0, abs=DT)
    # Symmetric in, symmetric out about the feature.
    i = int(np.argmax(bump))
    np.testing.assert_allclose(out[i - 200:i], out[i + 200:i:-1], atol=1e-6)


def test_a_line_passes_a_lowpass_and_vanishes_in_a_highpass() -> None:
    line = 3.0 - 0.4 * T
    np.testing.assert_allclose(fft_filter(line, "lowpass", 40.0, dt=DT), line, atol=1e-9)
    np.testing.assert_allclose(fft_filter(line, "highpass", 40.0, dt=DT), 0.0, atol=1e-9)


def test_non_periodic_ends_show_no_wrap_around() -> None:
    # Ends far apart (a turn that does not come back) and strokes cut off mid-swing.
    turn = 80.0 * np.tanh((T - 200.0) / 60.0)
    strokes = 10.0 * np.sin(2 * np.pi * T / 20.0 + 1.1)
    high = fft_filter(turn + strokes, "highpass", 60.0, dt=DT)
    low = fft_filter(turn + strokes, "lowpass", 60.0, dt=DT)
    assert np.max(np.abs(high - strokes)) < 0.1 * 10.0
    assert np.max(np.abs(low - turn)) < 0.1 * 10.0
    # Filtering as if periodic joins end to start: a big artefact at both ends.
    naive = fft_filter(turn + strokes, "highpass", 60.0, periodic=True, dt=DT)
    assert np.max(np.abs(naive[:40] - strokes[:40])) > 5 * np.max(np.abs(high[:40] - strokes[:40]))


def test_lowpass_plus_highpass_is_nearly_the_signal() -> None:
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(size=T.size)) * 0.1
    total = fft_filter(x, "lowpass", 30.0, dt=DT) + fft_filter(x, "highpass", 30.0, dt=DT)
    # |H_low|^2 + |H_high|^2 == 1 for Butterworth, so the sum deviates only near the cutoff.
    assert np.sqrt(np.mean((total - x) ** 2)) < 0.2 * np.std(x)


def test_order_override_changes_the_result() -> None:
    x = np.sin(2 * np.pi * T / 60.0)
    a = fft_filter(x, "lowpass", 40.0, dt=DT)
    b = fft_filter(x, "lowpass", 40.0, order=DEFAULT_ORDER, dt=DT)
    c = fft_filter(x, "lowpass", 40.0, order=1.0, dt=DT)
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-3


def test_short_and_flat_inputs() -> None:
    assert fft_filter(np.array([]), "highpass", 10.0).size == 0
    np.testing.assert_array_equal(fft_filter(np.array([2.0]), "lowpass", 10.0), [2.0])
    np.testing.assert_array_equal(fft_filter(np.array([2.0]), "highpass", 10.0), [0.0])
    np.testing.assert_allclose(fft_filter(np.full(50, 7.0), "lowpass", 10.0), 7.0)
    np.testing.assert_allclose(fft_filter(np.full(50, 7.0), "highpass", 10.0), 0.0, atol=1e-12)


@pytest.mark.parametrize(("kind", "cutoff", "order"), [
    ("bandpass", 10.0, None), ("lowpass", 0.0, None), ("lowpass", -3.0, None),
    ("highpass", 10.0, 0.0),
])
def test_bad_parameters_are_refused(kind: str, cutoff: float, order: float | None) -> None:
    with pytest.raises(ValueError):
        fft_filter(np.ones(10), kind, cutoff, order=order)  # type: ignore[arg-type]


def test_the_stroke_period_is_found_under_a_turn() -> None:
    turn = 80.0 * np.tanh((T - 200.0) / 60.0)
    strokes = 10.0 * np.sin(2 * np.pi * T / 17.0 + 1.1)
    assert stroke_period(turn + strokes, 60.0, DT) == pytest.approx(17.0, rel=0.01)
    assert stroke_period(turn, 60.0, DT) is None or stroke_period(turn, 60.0, DT) < 60.0
    assert stroke_period(3.0 - 0.4 * T, 60.0, DT) is None
    assert stroke_period(np.ones(5), 60.0, DT) is None


def test_a_stroke_on_a_bending_turn_is_continued_as_it_goes_on() -> None:
    """Cut off mid-swing, the stroke carries on past the end, on the turn's tangent."""
    t = np.arange(0.0, 600.0, DT)
    w_turn, w_swim = 2 * np.pi / 500.0, 2 * np.pi / 20.0
    turn = 40.0 * np.sin(w_turn * t)
    strokes = 12.0 * np.sin(w_swim * t + 0.7)
    end = 1636  # frame 409: mid-stroke, mid-bend
    period = stroke_period((turn + strokes)[:end + 1], 60.0, DT)
    got = continuation((turn + strokes)[:end + 1], 80, period, DT)
    tau = t[end + 1:end + 81] - t[end]
    tangent = turn[end] + 40.0 * w_turn * np.cos(w_turn * t[end]) * tau
    np.testing.assert_allclose(got, tangent + strokes[end + 1:end + 81], rtol=0, atol=0.03 * 12)


def test_reach_returns_the_filtered_continuation_past_each_end() -> None:
    strokes = 10.0 * np.sin(2 * np.pi * T / 20.0 + 1.1)
    turn = 0.05 * T
    inner = slice(40, T.size - 24)
    out = fft_filter((turn + strokes)[inner], "highpass", 60.0, dt=DT, reach=(40, 24))
    assert out.size == T.size
    # The samples before and after the data swim on as the strokes do.
    np.testing.assert_allclose(out, strokes, rtol=0, atol=0.03 * 10.0)
    with pytest.raises(ValueError, match="reach"):
        fft_filter(strokes, "highpass", 60.0, dt=DT, reach=(-1, 0))
    with pytest.raises(ValueError, match="reach"):
        fft_filter(strokes, "highpass", 60.0, dt=DT, periodic=True, reach=(1, 0))


@settings(max_examples=60)
@given(st.lists(st.floats(-1e3, 1e3), min_size=2, max_size=300),
       st.floats(0.5, 200.0), st.sampled_from(["highpass", "lowpass"]),
       st.integers(0, 50), st.integers(0, 50))
def test_the_continuation_never_runs_away(values: list[float], cutoff: float, kind: str,
                                          before: int, after: int) -> None:
    """Whatever the samples, the filtered signal stays within a few times their range of them,
    and its continuation past the ends grows at most as a line with the steepest slope they
    have."""
    x = np.array(values)
    out = fft_filter(x, kind, cutoff, dt=DT, reach=(before, after))  # type: ignore[arg-type]
    assert out.shape == (before + x.size + after,) and np.all(np.isfinite(out))
    room = float(np.ptp(x)) + 1.0
    centre = float(np.mean(x)) if kind == "lowpass" else 0.0
    assert np.all(np.abs(out - centre) <= room * (8 + before + after))
