r"""Post-processing of transient histories: safe radii, envelopes, waterfalls, peaks.

* ``safe_norm``: ``|x|`` over the last axis with a zero gradient at zero (the orbit radius of a
  probe at rest, where ``sqrt`` has an infinite derivative).
* ``envelope``: the largest value in each of ``n_bins`` equal time windows against the mean
  speed of the window: the run-up Bode plot of a probe (independent of the direction of the
  speed change, so a coast-down works the same way).
* ``waterfall``: the spectrum against speed: FFTs of consecutive windows of ``window``
  samples, half overlapping, with the periodic Hann window (the DFT-even form, whose bins are
  orthogonal); each spectrum is labelled with the window's mean speed. Amplitudes are scaled so
  that a sinusoid of amplitude A on a bin gives a peak of A exactly (the window's coherent gain
  1/2 divided out; single-sided; between bins the peak reads up to 1.42 dB low).
* ``smooth_peak``: ``(mean x^p)^(1/p)`` of non-negative samples, a smooth lower bound of the
  maximum (``>= max n^(-1/p)``) for optimisation.
"""

from __future__ import annotations

import types
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np


def array_module(*xs: Any) -> types.ModuleType:
    """numpy for host (numpy) arrays, so that a concrete result is post-processed without
    compiling small XLA programs; ``jax.numpy`` for JAX arrays and tracers (differentiable)."""
    return np if all(isinstance(x, np.ndarray | float | int) for x in xs) else jnp


def safe_norm(x: jax.Array) -> jax.Array:
    """``sqrt(sum x^2)`` over the last axis, with gradient 0 (not NaN) where it is 0."""
    xp = array_module(x)
    sq = xp.sum(x * x, axis=-1)
    pos = sq > 0
    return xp.where(pos, xp.sqrt(xp.where(pos, sq, 1.0)), 0.0)


def smooth_peak(x: jax.Array, p: float = 16.0) -> jax.Array:
    """``(mean x^p)^(1/p)`` of ``x >= 0`` (scaled by its maximum for range safety)."""
    top = jax.lax.stop_gradient(jnp.max(x))
    top = jnp.where(top > 0, top, 1.0)
    return top * jnp.mean((x / top) ** p) ** (1.0 / p)


def envelope(speeds: np.ndarray, values: np.ndarray, n_bins: int) -> tuple[np.ndarray, np.ndarray]:
    """``(mean speed, max value)`` of ``n_bins`` consecutive windows of equal sample count."""
    n = len(values)
    n_bins = int(max(1, min(n_bins, n)))
    edges = np.linspace(0, n, n_bins + 1).astype(int)
    s = np.array([speeds[a:b].mean() for a, b in zip(edges[:-1], edges[1:], strict=True)])
    v = np.array([values[a:b].max() for a, b in zip(edges[:-1], edges[1:], strict=True)])
    return s, v


def waterfall(
    times: np.ndarray, speeds: np.ndarray, x: np.ndarray, window: int = 256
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(speeds (n_w,), frequencies (n_f,) Hz, amplitudes (n_w, n_f))`` of the samples ``x``
    at uniform ``times`` (module docstring)."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    window = int(min(window, n))
    if window < 8:
        raise ValueError(f"waterfall: need at least 8 samples per window, got {window}.")
    dt = float(times[1] - times[0])
    hop = max(1, window // 2)
    starts = np.arange(0, n - window + 1, hop)
    hann = np.hanning(window + 1)[:-1]  # periodic Hann: the DFT bins are exactly orthogonal
    gain = hann.sum() / 2.0  # single-sided amplitude of a sinusoid
    spec = (
        np.stack(
            [
                np.abs(np.fft.rfft(hann * (x[a : a + window] - x[a : a + window].mean())))
                for a in starts
            ]
        )
        / gain
    )
    freqs = np.fft.rfftfreq(window, dt)
    mean_speed = np.array([speeds[a : a + window].mean() for a in starts])
    return mean_speed, freqs, spec
