"""Zero-phase FFT filters: response, zero phase, edge handling, periodic signals."""

from __future__ import annotations

import numpy as np
import pytest

from recipe_editor.core.filtering import DEFAULT_ORDER, fft_filter, response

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
