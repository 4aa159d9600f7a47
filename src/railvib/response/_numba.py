"""Hot loops of the moving-load convolution (numba, compiled on first use and cached).

Spatial interpolation everywhere is 4-point Lagrange (cubic) on the kernel's uniform x-grid;
points whose stencil leaves the grid (|x| beyond the kernel's extent plus its zero halo) get
zero weight.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "lagrange4_weights",
    "project_segment",
    "rank_products",
    "path_steps",
    "delay_spectrum",
    "direct_sum",
]


def lagrange4_weights(x, x0, dx, n_grid):
    """Stencil indices ``(len(x), 4)`` and cubic Lagrange weights for values ``x`` [m].

    Parameters
    ----------
    x : numpy.ndarray
        Positions [m].
    x0, dx : float
        First grid point and spacing [m].
    n_grid : int
        Number of grid points.
    """
    u = (np.asarray(x, dtype=float) - x0) / dx
    fl = np.floor(u)
    p = u - fl
    i = fl.astype(np.int64) - 1
    inside = (i >= 0) & (i + 3 < n_grid)
    i = np.where(inside, i, 0)
    w = np.stack(
        [
            -p * (p - 1.0) * (p - 2.0) / 6.0,
            (p + 1.0) * (p - 1.0) * (p - 2.0) / 2.0,
            -(p + 1.0) * p * (p - 2.0) / 2.0,
            (p + 1.0) * p * (p - 1.0) / 6.0,
        ],
        axis=-1,
    )
    w = np.where(inside[:, None], w, 0.0)
    return i[:, None] + np.arange(4)[None, :], w


@njit(cache=True, nogil=True, inline="always")
def _cubic_weights(u, force):
    """Four-point Lagrange interpolation at grid coordinate ``u``: first node and weights × force.

    The nodes are ``i … i + 3`` with ``i = floor(u) − 1``; the caller checks they lie on the grid.
    """
    fl = np.floor(u)
    i = int(fl) - 1
    p = u - fl
    w0 = -p * (p - 1.0) * (p - 2.0) / 6.0 * force
    w1 = (p + 1.0) * (p - 1.0) * (p - 2.0) / 2.0 * force
    w2 = -(p + 1.0) * p * (p - 2.0) / 2.0 * force
    w3 = (p + 1.0) * p * (p - 1.0) / 6.0 * force
    return i, w0, w1, w2, w3


@njit(cache=True, nogil=True)
def project_segment(sensor_x, sensor_w, load_x, load_f, x0, dx, spatial, start, buf, out):
    """``out[r, i] = Σ_k w_k Σ_j F_j[start + i] a_r(x_k − x_j[start + i])`` for one time segment.

    Samples outside ``0 … n_time − 1`` are zero. The sums run in float64 over a few hundred
    samples at a time (``buf``, laid out sample-major so the rank loop is contiguous) and are
    written rank-major (``out``), the layout whose FFTs along time are contiguous.

    Parameters
    ----------
    sensor_x, sensor_w : 1-D arrays (K,)
        Positions [m] and weights of the points that make one sensor (one point of weight 1
        for a plain sensor; two for a difference).
    load_x, load_f : 2-D arrays (n_loads, n_time)
        Load positions [m] and forces [N].
    x0, dx : float
        Kernel grid origin and step [m].
    spatial : 2-D array (n_grid, R)
        Spatial factors.
    start : int
        Time index of the segment's first sample (may be negative).
    buf : 2-D float64 array (n_chunk, R)
        Scratch.
    out : 2-D array (R, n_segment), float64 or float32
        Overwritten.

    Returns
    -------
    int
        Number of (load, sample) pairs that contributed (0: the segment is empty).
    """
    n_grid, rank = spatial.shape
    n_loads, n_time = load_x.shape
    n_chunk = buf.shape[0]
    n_seg = out.shape[1]
    count = 0
    for c0 in range(0, n_seg, n_chunk):
        c1 = min(n_seg, c0 + n_chunk)
        buf[:] = 0.0
        lo = max(start + c0, 0)
        hi = min(start + c1, n_time)
        for j in range(n_loads):
            for m in range(lo, hi):
                for k in range(sensor_x.size):
                    force = load_f[j, m] * sensor_w[k]
                    if force == 0.0:
                        continue
                    i, w0, w1, w2, w3 = _cubic_weights((sensor_x[k] - load_x[j, m] - x0) / dx, force)
                    if i < 0 or i + 3 >= n_grid:
                        continue
                    count += 1
                    row = m - start - c0
                    for r in range(rank):
                        buf[row, r] += (
                            w0 * spatial[i, r]
                            + w1 * spatial[i + 1, r]
                            + w2 * spatial[i + 2, r]
                            + w3 * spatial[i + 3, r]
                        )
        for r in range(rank):
            for k in range(c1 - c0):
                out[r, c0 + k] = buf[k, r]
    return count


@njit(cache=True, nogil=True)
def rank_products(g_spec, k_spec, r0, out):
    """``out[q, f] += Σ_i g_spec[i, f] k_spec[q, r0 + i, f]``: part of the rank sum of one
    segment's spectra (ranks ``r0 … r0 + len(g_spec) − 1``).

    Parameters
    ----------
    g_spec : 2-D complex array (n_ranks, n_freq)
        Spectra of the segment's products, one row per rank of the block.
    k_spec : 3-D complex array (n_quantities, R, n_freq)
        Spectra of each quantity's temporal factors.
    r0 : int
        Rank of the block's first row.
    out : 2-D complex array (n_quantities, n_freq)
        Accumulated into.
    """
    n_q = k_spec.shape[0]
    n_r, n_f = g_spec.shape
    for i in range(n_r):
        for q in range(n_q):
            for f in range(n_f):
                out[q, f] += g_spec[i, f] * k_spec[q, r0 + i, f]


@njit(cache=True, nogil=True)
def path_steps(load_x, step):
    """Largest ``|Δx|`` per sample of the load paths [m], and the largest departure [m] from one
    constant step ``step`` (the first load's mean step) — one pass, no temporaries.

    Parameters
    ----------
    load_x : 2-D array (n_loads, n_time)
        Load positions [m].
    step : float
        Step per sample [m] to compare with.

    Returns
    -------
    (float, float)
        The largest step [m] and the largest departure [m].
    """
    n_loads, n_time = load_x.shape
    largest = 0.0
    departure = 0.0
    for j in range(n_loads):
        x_first = load_x[j, 0]
        for m in range(n_time - 1):
            d = abs(load_x[j, m + 1] - load_x[j, m])
            if d > largest:
                largest = d
            e = abs(load_x[j, m + 1] - (x_first + step * (m + 1)))
            if e > departure:
                departure = e
    return largest, departure


@njit(cache=True, nogil=True)
def delay_spectrum(amplitude, delay_cycles, out):
    """``out[k] = Σ_n a_n e^{−2πi k c_n}``: the spectrum of impulses ``a_n`` at delays
    ``t_n = c_n P`` on a period P, on the bins ``k = 0 … len(out) − 1`` (a phasor recurrence
    per impulse, restarted every 1024 bins to keep the rounding at that of a direct ``exp``).

    Parameters
    ----------
    amplitude : 1-D array
        Impulse amplitudes.
    delay_cycles : 1-D array
        Delays over the period, ``t_n / P`` [-].
    out : 1-D complex array
        Overwritten.
    """
    out[:] = 0.0
    n_bins = out.size
    for n in range(amplitude.size):
        a = amplitude[n]
        if a == 0.0:
            continue
        c = delay_cycles[n]
        step = np.exp(-2j * np.pi * c)
        for k0 in range(0, n_bins, 1024):
            z = a * np.exp(-2j * np.pi * ((k0 * c) % 1.0))
            for k in range(k0, min(n_bins, k0 + 1024)):
                out[k] += z
                z *= step


@njit(cache=True, nogil=True)
def direct_sum(sensor_x, load_x, load_f, x0, dx, table, n_neg, tail, tail_kernel, out):
    """Direct summation ``out[s, n] += Σ_j Σ_m F_j[m] h(x_s − x_j[m], n − m)`` (no dt factor).

    Parameters
    ----------
    sensor_x : 1-D array
        Sensor positions [m].
    load_x, load_f : 2-D arrays (n_loads, n_time)
        Load positions [m] and forces [N].
    x0, dx : float
        Kernel grid origin and step [m].
    table : 2-D array (n_grid, n_lags)
        Windowed kernel, lag index ``l`` meaning ``n − m = l − n_neg``.
    n_neg : int
        Number of negative lags in ``table``.
    tail : 1-D array (n_grid,) or size 0
        Spatial factor of the analytic tail.
    tail_kernel : 1-D array (2 n_time − 1,)
        Temporal factor of the tail at lags ``−(n_time−1) … n_time−1``.
    out : 2-D array (n_sensors, n_time), accumulated into.
    """
    n_grid, n_lags = table.shape
    has_tail = tail.size > 0
    n_loads, n_time = load_x.shape
    for s in range(sensor_x.size):
        for j in range(n_loads):
            for m in range(n_time):
                force = load_f[j, m]
                if force == 0.0:
                    continue
                i, w0, w1, w2, w3 = _cubic_weights((sensor_x[s] - load_x[j, m] - x0) / dx, force)
                if i < 0 or i + 3 >= n_grid:
                    continue
                for lag in range(n_lags):
                    n = m - n_neg + lag
                    if n < 0 or n >= n_time:
                        continue
                    out[s, n] += (
                        w0 * table[i, lag] + w1 * table[i + 1, lag] + w2 * table[i + 2, lag] + w3 * table[i + 3, lag]
                    )
                if has_tail:
                    a = w0 * tail[i] + w1 * tail[i + 1] + w2 * tail[i + 2] + w3 * tail[i + 3]
                    if a != 0.0:
                        base = n_time - 1 - m
                        for n in range(n_time):
                            out[s, n] += a * tail_kernel[base + n]
