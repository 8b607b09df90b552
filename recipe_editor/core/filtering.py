"""Zero-phase FFT low-pass and high-pass filters for avar samples.

The response is real and even in frequency (Butterworth magnitude, no phase), so a
filtered feature never moves in time::

    lowpass   |H(f)| = 1 / sqrt(1 + (f / fc) ** (2 * order))
    highpass  |H(f)| = 1 / sqrt(1 + (fc / f) ** (2 * order))      (H(0) = 0)

with ``fc = 1 / cutoff_period``.

A periodic signal (one cycle, without the repeated end sample) is filtered as it is.

A non-periodic signal needs its ends handled, or the FFT's implied wrap-around joins
the last sample to the first.  Three steps:

1. The straight line through the first and last samples is removed (it is the slowest
   motion there is: a low-pass keeps it, a high-pass drops it).
2. The rest is continued past each end by linear prediction (an autoregressive model
   fitted by Burg's method, which is always stable, on about one sample per frame) for
   ``PREDICT_PERIODS`` cutoff periods, so a swim stroke that is cut off by the shot's
   end carries on as a stroke instead of being bent toward a mirror image.
3. The padded signal, minus the line through *its* ends, followed by its odd reflection,
   is one period of a signal continuous in value and slope, which is filtered; the
   original span is cropped back out.
"""

from __future__ import annotations

from operator import mul
from typing import Literal

import numpy as np
from scipy import fft as sfft

#: Default filter order: the cut falls by about 24 dB per octave past the cutoff.
DEFAULT_ORDER = 4.0
#: How far (in cutoff periods) a non-periodic signal is continued past each end.
PREDICT_PERIODS = 2.0
#: Order of the linear-prediction model that continues it.
PREDICT_ORDER = 8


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
) -> np.ndarray:
    """``values`` (uniform samples ``dt`` frames apart) filtered with zero phase.

    ``cutoff_period`` is in frames.  With ``periodic`` the samples are one cycle of a periodic
    signal (the first sample is not repeated at the end); otherwise the ends are handled as
    the module docstring says, so no wrap-around artefact shows at either end.
    """
    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise ValueError("fft_filter filters one signal (a 1-D array)")
    if not dt > 0:
        raise ValueError(f"dt must be > 0 (got {dt!r})")
    if not (np.isfinite(cutoff_period) and cutoff_period > 0):
        raise ValueError(f"cutoff_period must be a finite number > 0 (got {cutoff_period!r})")
    n = x.size
    if n == 0:
        return x.copy()
    if periodic:
        return _apply(x, kind, cutoff_period, order, dt)
    if n == 1:
        return x.copy() if kind == "lowpass" else np.zeros(1)
    line = x[0] + (x[-1] - x[0]) * np.arange(n) / (n - 1)
    rest = x - line
    pad = _fast_pad(n, int(min(np.ceil(PREDICT_PERIODS * cutoff_period / dt), 4 * n)))
    step = max(1, round(1.0 / dt))
    after = _predict(rest, pad, step)
    before = _predict(rest[::-1], pad, step)[::-1]
    padded = np.concatenate([before, rest, after])
    out = _filter_ends_safe(padded, kind, cutoff_period, order, dt)[before.size:before.size + n]
    return out + line if kind == "lowpass" else out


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


def _burg(x: np.ndarray, order: int) -> np.ndarray:
    """AR coefficients ``a`` (``a[0] == 1``) of ``x`` by Burg's method; all roots stable."""
    f = x.copy()
    b = x.copy()
    a = np.array([1.0])
    for _ in range(order):
        ef, eb = f[1:], b[:-1]
        denom = float(np.dot(ef, ef) + np.dot(eb, eb))
        if denom <= 0.0:
            break
        k = -2.0 * float(np.dot(ef, eb)) / denom
        f, b = ef + k * eb, eb + k * ef
        a = np.concatenate([a, [0.0]])
        a = a + k * a[::-1]
    return a


def _predict(x: np.ndarray, count: int, step: int) -> np.ndarray:
    """``count`` samples continuing ``x`` past its end by linear prediction.

    The model is fitted on every ``step``-th sample (about one per frame, so its memory spans
    frames rather than sub-frames) and its prediction is interpolated back to full rate.
    """
    if count <= 0:
        return np.zeros(0)
    coarse = x[::-1][::step][::-1]  # every step-th sample, ending at the last one
    order = min(PREDICT_ORDER, coarse.size // 3)
    if order < 1 or not np.any(coarse):
        return np.zeros(count)
    a = _burg(coarse, order)
    p = a.size - 1
    if p < 1:
        return np.zeros(count)
    n_coarse = count // step + 2
    # The recursion is a few hundred steps of an 8-term sum: plain floats beat numpy here,
    # and it spares importing scipy.signal (most of a second) for one call.
    coeffs = (-a[1:]).tolist()
    history = coarse[-p:][::-1].tolist()  # newest first
    predicted = []
    for _ in range(n_coarse):
        # sum(map(mul, ...)) adds the same products in the same order as a generator would,
        # at half the cost.
        value = sum(map(mul, coeffs, history))
        predicted.append(value)
        history.insert(0, value)
        history.pop()
    ahead = np.array(predicted)
    # A stable model's prediction stays bounded; the clip guards a nearly unstable one.
    span = float(np.ptp(x)) or 1.0
    ahead = np.clip(ahead, float(x.min()) - span, float(x.max()) + span)
    known_t = np.arange(n_coarse + 1) * step
    known_v = np.concatenate([[x[-1]], ahead])
    return np.interp(np.arange(1, count + 1), known_t, known_v)


def _apply(x: np.ndarray, kind: Literal["highpass", "lowpass"], cutoff_period: float,
           order: float | None, dt: float) -> np.ndarray:
    """Filter one period ``x`` of a periodic signal."""
    spectrum = sfft.rfft(x)
    spectrum *= response(sfft.rfftfreq(x.size, d=dt), kind, cutoff_period, order)
    return sfft.irfft(spectrum, n=x.size)
