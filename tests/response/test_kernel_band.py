"""The 5 kHz band: the linear-phase anti-alias band limit (amplitude and phase as stated),
exact causality, the kernel against a direct inverse transform of the receptance, and a
zero-loss track refused in bounded memory instead of an unbounded build."""

from __future__ import annotations

import dataclasses
import tracemalloc

import numpy as np
import pytest

from railvib import RailvibInputError
from railvib.response import receptance_grid, track_kernel
from railvib.track import get_track_preset

FS = 20_000.0  # [Hz] the lowest acquisition rate the band must hold at
F_BAND = 5_000.0  # [Hz]
TOL = 1e-4


@pytest.fixture(scope="module")
def track():
    return get_track_preset("mpe2017")


@pytest.fixture(scope="module")
def wide(track):
    return track_kernel(track, FS, "viscous", max_frequency=F_BAND, band_limit="linear_phase", tolerance=TOL)


def test_linear_phase_band_is_flat_with_a_pure_delay(wide):
    # Stated: |W| = 1 up to max_frequency, phase -2π f τ (a pure delay τ, a whole number of
    # samples), nothing above 1.15 max_frequency (below the Timoshenko rail's second branch).
    f = np.linspace(0.0, F_BAND, 2001)
    w = wide.band_window(f)
    np.testing.assert_allclose(np.abs(w), 1.0, rtol=0, atol=1e-15)
    tau = wide.group_delay
    assert tau > 0 and abs(tau * FS - round(tau * FS)) < 1e-9
    np.testing.assert_allclose(np.unwrap(np.angle(w)), -2 * np.pi * f * tau, rtol=0, atol=1e-9)
    assert np.all(wide.band_window(np.linspace(1.15 * F_BAND, FS / 2, 50)) == 0)
    assert wide.stop_frequency == pytest.approx(1.15 * F_BAND)
    # the delay is that of the filter, not the track (as a converter's fixed group delay)
    other = track_kernel(
        get_track_preset("thompson2009"), FS, "viscous", max_frequency=F_BAND, band_limit="linear_phase"
    )
    assert other.group_delay == tau
    assert wide.describe()["kernel_group_delay"] == tau


def test_wide_kernel_is_causal_to_its_tolerance(wide):
    x = np.array([0.0, 0.5, 3.0, 12.0])
    for q in ("displacement", "velocity", "acceleration"):
        h = wide.evaluate(x, q)
        assert np.all(h[:, wide.lags < 0] == 0.0)  # exactly zero before the impulse
        # what had to be set to zero (the smooth window's tails beyond the delay) is within the tolerance
        assert wide.removed_acausal_fraction[q] <= TOL
        assert wide.approximation_error[q] <= TOL


def _direct_inverse(track, x, t, window, f_stop, order, df=0.25):
    """h(x, t) = 2 Re ∫_0^f_stop α(x, f) W(f) (2πif)^order e^{2πift} df, trapezoid rule on its own grid."""
    f = np.arange(0.0, f_stop + df / 2, df)
    alpha = receptance_grid(track, f, x, "viscous") * window(f)[None, :] * (2j * np.pi * f)[None, :] ** order
    wts = np.full(f.size, df)
    wts[[0, -1]] *= 0.5
    phase = np.exp(2j * np.pi * np.outer(f, t))
    return 2.0 * ((alpha * wts[None, :]) @ phase).real


def test_wide_kernel_equals_direct_inverse_transform(track, wide):
    # An independent evaluation of the same integral: a direct quadrature at 0.25 Hz spacing
    # (not the kernel's DFT grid, no FFT, no SVD, no windows) at a few distances and lags.
    x = np.array([0.0, 0.37, 3.1])
    pick = np.flatnonzero(wide.lags >= 0)[::7][:300]
    t = wide.lags[pick]
    for order, q in enumerate(("displacement", "velocity", "acceleration")):
        ref = _direct_inverse(track, x, t, wide.band_window, wide.stop_frequency, order)
        got = wide.evaluate(x, q)[:, pick]
        scale = np.abs(wide.evaluate([0.0], q)).max()
        assert np.abs(got - ref).max() <= 10 * TOL * scale, q


def test_wide_band_reaches_5khz_where_the_500hz_band_does_not(track, wide):
    # The point acceleration kernel's spectrum: the 5 kHz kernel holds the receptance to 5 kHz
    # (within its tolerance, after removing the stated delay); the default 500 Hz band holds nothing there.
    h = wide.evaluate([0.0], "acceleration")[0]
    n = 1 << 16
    spec = np.fft.rfft(np.roll(np.pad(h, (0, n - h.size)), -wide.n_acausal)) / FS
    f = np.fft.rfftfreq(n, 1 / FS)
    band = (f > 100) & (f <= F_BAND)
    expect = -((2 * np.pi * f[band]) ** 2) * receptance_grid(track, f[band], [0.0], "viscous")[0]
    got = spec[band] * np.exp(2j * np.pi * f[band] * wide.group_delay)
    assert np.abs(got - expect).max() <= 1e-2 * np.abs(expect).max()
    narrow = track_kernel(track, FS, "viscous")  # default band: Butterworth, corner 1 kHz
    assert abs(narrow.band_window(np.array([5000.0]))[0]) < 2e-3


def test_linear_phase_needs_a_causal_damping_model(track):
    with pytest.raises(RailvibInputError, match="band_limit = 'linear_phase'"):
        track_kernel(track, FS, "hysteretic", max_frequency=F_BAND, band_limit="linear_phase")


@pytest.mark.parametrize("damping", ["hysteretic", "viscous"])
def test_zero_loss_track_is_refused_in_bounded_memory(track, damping):
    # A track without ballast loss rings on at its lower resonance: the kernel has no finite
    # length. The build stops at its longest DFT period with one line naming the loss factor,
    # instead of growing without bound (issue 14: > 10 GB).
    lossless = dataclasses.replace(track, ballast_loss_factor=0.0)
    tracemalloc.start()
    try:
        with pytest.raises(RailvibInputError) as info:
            track_kernel(lossless, 2000.0, damping, cache=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = str(info.value)
    assert message.startswith("track.ballast_loss_factor = 0.0: must be") and "\n" not in message
    assert peak < 600e6
