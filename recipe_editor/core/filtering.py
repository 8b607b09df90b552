"""Zero-phase FFT low-pass and high-pass filters for avar samples.

The response is real and even in frequency (Butterworth magnitude, no phase), so a
filtered feature never moves in time::

    lowpass   |H(f)| = 1 / sqrt(1 + (f / fc) ** (2 * order))
    highpass  |H(f)| = 1 / sqrt(1 + (fc / f) ** (2 * order))      (H(0) = 0)

with ``fc = 1 / cutoff_period``.

A periodic signal (one cycle, without the repeated end sample) is filtered as it is.

A non-periodic signal needs its ends handled, or the FFT's implied wrap-around joins
the last sample to the first, and a filter needs samples past each end to filter the
ends themselves.  The signal is continued past each end by a model of the motion that
is there, then filtered:

1. The *stroke*: the dominant period shorter than the cutoff (the peak of the
   Hann-windowed spectrum, interpolated between bins), on about one sample per frame.
2. At each end, the last ``FIT_STROKES`` strokes are fitted by least squares with a
   parabola (the slow trend: a turn bends) plus ``STROKE_HARMONICS`` harmonics of that
   period, and the signal is continued by the harmonics on the trend's tangent for
   ``PREDICT_PERIODS`` cutoff periods (and as far again as the caller reads past the end,
   ``reach``); the fit's miss at the last sample fades out over a quarter stroke, so the
   continuation starts on the signal.  A swim stroke cut off mid-swing by the end of the
   shot carries on as a stroke, so the high-passed tail keeps swimming right up to the
   last frame, and past it.  Where nothing oscillates (or the harmonics explain less than
   half of what the trend leaves) the signal goes on with the slope the caller gives
   (``slopes``: 0 for a curve held past its knots), else its tangent at the end.
3. The padded signal, minus the line through *its* ends, followed by its odd reflection,
   is one period of a signal continuous in value and slope, which is filtered; the
   original span (and ``reach``) is cropped back out.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Literal

import numpy as np
from scipy import fft as sfft

#: Default filter order: the cut falls by about 24 dB per octave past the cutoff.
DEFAULT_ORDER = 4.0
#: How far (in cutoff periods) a non-periodic signal is continued past each end.
PREDICT_PERIODS = 2.0
#: The continuation's model: this many harmonics of the stroke, plus a line, fitted over the
#: last ``FIT_STROKES`` strokes at each end.
STROKE_HARMONICS = 3
FIT_STROKES = 2.0


def response(freqs: np.ndarray, kind: Literal["highpass", "lowpass"], cutoff_period: float,
             order: float | None = None) -> np.ndarray:
    """The filter's (real, zero-phase) gain at ``freqs`` in cycles per frame."""
    if not cutoff_period > 0:
        raise ValueError(f"cutoff_period must be > 0 (got {cutoff_period!r})")
    n = DEFAULT_ORDER if order is None else float(order)
    if not n > 0:
        raise ValueError(f"filter order must be > 0 (got {order!r})")
    ratio = np.abs(np.asarray(freqs, dtype=float)) * float(cutoff_period)  # f / fc
    with np.errstate(divide="ignore", over="ignore"):
        if kind == "lowpass":
            return 1.0 / np.sqrt(1.0 + ratio ** (2.0 * n))
        if kind == "highpass":
            gain = 1.0 / np.sqrt(1.0 + (1.0 / ratio) ** (2.0 * n))
            return np.where(ratio > 0, gain, 0.0)
    raise ValueError(f"unknown filter type {kind!r} (expected 'highpass' or 'lowpass')")


def fft_filter(
    values: np.ndarray,
    kind: Literal["highpass", "lowpass"],
    cutoff_period: float,
    *,
    order: float | None = None,
    periodic: bool = False,
    dt: float = 1.0,
    reach: tuple[int, int] = (0, 0),
    slopes: tuple[float | None, float | None] = (None, None),
) -> np.ndarray:
    """``values`` (uniform samples ``dt`` frames apart) filtered with zero phase.

    ``cutoff_period`` is in frames.  With ``periodic`` the samples are one cycle of a periodic
    signal (the first sample is not repeated at the end); otherwise the ends are handled as
    the module docstring says, so no wrap-around artefact shows at either end, and
    ``reach = (before, after)`` also returns that many samples of the filtered continuation
    before the first sample and after the last (the result then has ``before + n + after``
    samples).  ``slopes`` are what the signal goes on with (per frame) before its start and
    after its end where no stroke carries on (``None``: its own tangent there), e.g. 0 for a
    curve that is held past its knots.
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise ValueError("fft_filter filters one signal (a 1-D array)")
    if not dt > 0:
        raise ValueError(f"dt must be > 0 (got {dt!r})")
    if not (np.isfinite(cutoff_period) and cutoff_period > 0):
        raise ValueError(f"cutoff_period must be a finite number > 0 (got {cutoff_period!r})")
    before, after = (int(r) for r in reach)
    if before < 0 or after < 0 or (periodic and (before or after)):
        raise ValueError(f"reach must be two counts >= 0, and (0, 0) when periodic (got {reach!r})")
    n = x.size
    if n == 0:
        return x.copy()
    if periodic:
        return _apply(x, kind, cutoff_period, order, dt)
    if n == 1:
        out = np.full(before + 1 + after, x[0])
        return out if kind == "lowpass" else np.zeros_like(out)
    pad = _fast_pad(n + before + after,
                    int(min(np.ceil(PREDICT_PERIODS * cutoff_period / dt), 4 * n)))
    period = stroke_period(x, cutoff_period, dt)
    first, last = slopes
    ahead = continuation(x, pad + after, period, dt, slope=last)
    behind = continuation(x[::-1], pad + before, period, dt,
                          slope=None if first is None else -first)[::-1]
    padded = np.concatenate([behind, x, ahead])
    return _filter_ends_safe(padded, kind, cutoff_period, order, dt)[pad:pad + before + n + after]


def _fast_pad(n: int, pad: int) -> int:
    """The smallest padding ``>= pad`` that makes the FFT of ``_filter_ends_safe`` (a cycle of
    ``2 * (n + 2 * pad) - 2`` samples) a fast length: a large prime factor there costs
    five times as much, on every edit of a filtered source."""
    base = 2 * n - 2
    length = base + 4 * pad
    while True:
        length = sfft.next_fast_len(length, real=True)
        if (length - base) % 4 == 0:
            return (length - base) // 4
        length += 1


def _filter_ends_safe(x: np.ndarray, kind: Literal["highpass", "lowpass"], cutoff_period: float,
                      order: float | None, dt: float) -> np.ndarray:
    """Filter ``x`` as line + (rest and its odd reflection): no jump where the FFT wraps."""
    n = x.size
    if n == 1:
        return x.copy() if kind == "lowpass" else np.zeros(1)
    line = x[0] + (x[-1] - x[0]) * np.arange(n) / (n - 1)
    rest = x - line
    cycle = np.concatenate([rest, -rest[-2:0:-1]])
    out = _apply(cycle, kind, cutoff_period, order, dt)[:n]
    return out + line if kind == "lowpass" else out


def stroke_period(values: np.ndarray, cutoff_period: float, dt: float = 1.0) -> float | None:
    """The dominant period (frames) of ``values`` shorter than ``cutoff_period``, at least
    two frames and at most two thirds of the span; ``None`` when nothing oscillates."""
    x = np.asarray(values, dtype=float)
    # About one sample per frame: the stroke is frames long, and the spectrum costs less.
    step = max(1, round(1.0 / dt))
    coarse = x[::-1][::step][::-1]
    h = dt * step
    m = coarse.size
    if m < 8:
        return None
    u, window, size, freqs = _spectrum_grid(m, h)
    line = coarse.mean() + u * (float(u @ coarse) / float(u @ u))
    rest = (coarse - line) * window
    if not np.any(np.abs(rest) > 1e-12 * max(float(np.abs(coarse).max()), 1.0)):
        return None
    power = np.abs(sfft.rfft(rest, size)) ** 2
    band = np.flatnonzero((freqs > 1.0 / cutoff_period) & (freqs > 1.5 / (m * h))
                          & (freqs <= min(0.5, 0.5 / h)))
    if band.size == 0:
        return None
    i = int(band[np.argmax(power[band])])
    if not (0 < i < power.size - 1 and power[i] >= power[i - 1] and power[i] >= power[i + 1]):
        # The band's largest power at its edge: the slope of slower motion, not a stroke.
        return None
    # The peak between bins: a parabola through the log powers of the three bins.
    a, b, c = np.log(power[i - 1:i + 2] + power[i] * 1e-12)
    curve = a - 2.0 * b + c
    shift = min(max(0.5 * (a - c) / curve, -0.5), 0.5) if curve < 0 else 0.0
    f = freqs[i] + shift * (freqs[1] - freqs[0])
    return 1.0 / f if f > 0 else None


@lru_cache(maxsize=32)
def _spectrum_grid(m: int, h: float) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """For ``m`` samples ``h`` frames apart: centred sample numbers, the Hann window, the
    zero-padded FFT length and its frequencies (the same on every drag step)."""
    u = np.arange(m, dtype=float) - 0.5 * (m - 1)
    size = sfft.next_fast_len(4 * m, real=True)
    out = (u, np.hanning(m), size, sfft.rfftfreq(size, d=h))
    for a in (out[0], out[1], out[3]):
        a.setflags(write=False)
    return out


def continuation(values: np.ndarray, count: int, period: float | None,
                 dt: float = 1.0, *, slope: float | None = None) -> np.ndarray:
    """``count`` samples continuing ``values`` past its end.

    With a stroke (``period``): harmonics of it on a slow trend, fitted over the last
    ``FIT_STROKES`` strokes, when they account for most of the motion there.  Otherwise a line
    from the last sample with ``slope`` (per frame), or when that is ``None`` the tangent at
    the end (a line through the last frame).
    """
    x = np.asarray(values, dtype=float)
    if count <= 0:
        return np.zeros(0)
    ahead = dt * np.arange(0, count + 1)
    out = None
    if period is not None and period <= x.size * dt:
        out = _stroke_continuation(x, ahead, period, dt)
    if out is not None:
        return out
    if slope is None:
        m = max(min(x.size, round(1.0 / dt) + 1), 2)
        tau = dt * np.arange(1 - m, 1)
        tau -= tau.mean()
        slope = float(tau @ x[-m:]) / float(tau @ tau)
    return x[-1] + slope * ahead[1:]


def _stroke_continuation(x: np.ndarray, ahead: np.ndarray, period: float,
                         dt: float) -> np.ndarray | None:
    """The stroke model's continuation at times ``ahead`` past the end of ``x`` (``ahead[0]``
    is 0, the last sample, and is dropped); ``None`` when the stroke explains less than half
    of the motion beside the trend."""
    n = x.size
    harmonics = max(1, min(STROKE_HARMONICS, int(period / 3.0)))
    m = max(min(n, round(FIT_STROKES * period / dt) + 1), 2)
    # Fitted on about one sample per frame, ending at the last sample: enough rows for a few
    # unknowns, at a fraction of the cost.
    step = max(1, min(round(1.0 / dt), m // (4 * (3 + 2 * harmonics))))
    tail = x[n - m:][::-1][::step][::-1]
    if tail.size < 2 * (3 + 2 * harmonics):
        return None
    tau = dt * step * (np.arange(tail.size) - (tail.size - 1))
    # The trend is fitted as a parabola (a turn bends over a few strokes; a line would leave
    # the bend to the harmonics) and continued as its tangent at the end.
    design = _design(tau, period, harmonics, bend=True)
    gram = design.T @ design
    # A whisper of ridge on the harmonics keeps the normal equations solvable (the trend is
    # fitted exactly).
    ridge = 1e-12 * max(float(np.trace(gram)), 1.0)
    gram[np.arange(3, gram.shape[0]), np.arange(3, gram.shape[0])] += ridge
    rhs = design.T @ tail
    coef = np.linalg.solve(gram, rhs)
    trend = np.linalg.solve(gram[:3, :3], rhs[:3])
    miss = tail - design @ coef
    rest = tail - design[:, :3] @ trend
    if float(miss @ miss) > 0.5 * float(rest @ rest):
        return None
    coef = coef[_NO_BEND[:coef.size - 1]]
    out = _design(ahead, period, harmonics) @ coef
    # Start on the last sample: the fit's miss there fades out over a quarter stroke.
    out = out[1:] + (x[-1] - out[0]) * np.exp(ahead[1:] * (-4.0 / period))
    # The model is bounded (a line and sinusoids), but a poorly determined fit could swing
    # wide: never further from the line than the signal's range.
    room = 2.0 * (float(x.max() - x.min()) or max(abs(float(x[-1])), 1.0))
    line = coef[0] + coef[1] * ahead[1:]
    return np.minimum(np.maximum(out, line - room), line + room)


#: The coefficients of the continuation: all but the bend (index 2), which is not continued.
_NO_BEND = np.array([0, 1, *range(3, 3 + 2 * STROKE_HARMONICS)])


def _design(tau: np.ndarray, period: float, harmonics: int, *, bend: bool = False) -> np.ndarray:
    """Columns 1, tau (and tau ** 2 with ``bend``), then cos and sin of each harmonic of
    ``period`` at ``tau``."""
    first = 3 if bend else 2
    out = np.empty((tau.size, first + 2 * harmonics))
    out[:, 0] = 1.0
    out[:, 1] = tau
    if bend:
        out[:, 2] = tau * tau
    if harmonics:
        angle = np.outer(tau, (2.0 * np.pi / period) * np.arange(1, harmonics + 1))
        out[:, first::2] = np.cos(angle)
        out[:, first + 1::2] = np.sin(angle)
    return out


def _apply(x: np.ndarray, kind: Literal["highpass", "lowpass"], cutoff_period: float,
           order: float | None, dt: float) -> np.ndarray:
    """Filter one period ``x`` of a periodic signal."""
    spectrum = sfft.rfft(x)
    spectrum *= _gains(x.size, dt, kind, float(cutoff_period), order)
    return sfft.irfft(spectrum, n=x.size)


@lru_cache(maxsize=32)
def _gains(n: int, dt: float, kind: Literal["highpass", "lowpass"], cutoff_period: float,
           order: float | None) -> np.ndarray:
    """The response at the frequencies of an ``n``-sample FFT: the same on every drag step of
    a filtered source, so computed once."""
    gains = response(sfft.rfftfreq(n, d=dt), kind, cutoff_period, order)
    gains.setflags(write=False)
    return gains
