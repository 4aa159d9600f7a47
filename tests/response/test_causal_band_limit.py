"""The causal band limit of the causal (default) and viscous track kernels: no response before the force.

A causal model must not respond before its input. The zero-phase band-limit window is a
symmetric smear in time and moves part of a causal kernel before t = 0; the causal
band limit (order-4 Butterworth, Bode/Paley–Wiener: it cannot vanish on a band, and it lags in
phase) keeps the sampled kernel exactly causal. Run at the passage's 10 kHz on the default track.
"""

from __future__ import annotations

import numpy as np
import pytest

from railvib._validation import RailvibInputError
from railvib.response import rail_response, receptance_grid, track_kernel
from railvib.track import DEFAULT_TRACK_PRESET, get_track_preset

FS = 10_000.0  # [Hz] the passage's output rate
P = 1e5  # [N]
QS = ("displacement", "velocity", "acceleration")


@pytest.fixture(scope="module")
def track():
    return get_track_preset(DEFAULT_TRACK_PRESET)


@pytest.fixture(scope="module", params=["causal", "viscous"])
def causal(track, request):
    return track_kernel(track, FS, request.param)  # the default band limit of a causal model


def test_viscous_default_is_causal_and_hysteretic_default_zero_phase(track, causal):
    assert causal.band_limit == "causal"
    assert causal.max_frequency == 500.0 and causal.corner_frequency == 1000.0
    assert track_kernel(track, 2000.0, "hysteretic").band_limit == "zero_phase"


def test_causal_kernel_vanishes_before_the_impulse(track, causal):
    x = np.array([0.0, 0.5, 2.0, 6.0])
    for q in QS:
        h = causal.evaluate(x, q)
        peak = np.abs(h).max()
        # h(x, t) for t < 0: below 1e-12 of the peak (zero by construction, to rounding).
        assert np.abs(h[:, causal.lags < 0]).max() <= 1e-12 * peak
        assert causal.acausal_fraction[q] == 0.0
        # What had to be zeroed (the cut of α W at fs/2) is a small residue: the continuous
        # α W is causal.
        assert causal.removed_acausal_fraction[q] <= 5e-3
    # The zero-phase window, by contrast, moves a large part of the acceleration kernel before
    # t = 0 (the new-user finding on the viscous track: about a third of its absolute sum;
    # 16 % on the causal one, whose loss is lower above its corners).
    zp = track_kernel(track, FS, causal.damping, band_limit="zero_phase")
    assert zp.acausal_fraction["acceleration"] > (0.2 if causal.damping == "viscous" else 0.1)


def test_pulse_under_sensor_no_response_before_it_starts(track, causal):
    # A wheel at 65 km/h with its static load, plus a 1 ms (Hann) impact pulse of 2P starting as
    # it passes the sensor. By linearity, the response to the pulse alone is the difference of
    # the runs with and without it; before the pulse starts it must be zero.
    v = 65 / 3.6
    t = np.arange(int(0.3 * FS)) / FS
    x = -0.15 * v + v * t  # passes x = 0 at t = 0.15 s
    t0, width = 0.15, 1e-3
    u = np.clip((t - t0) / width, 0.0, 1.0)
    pulse = 2 * P * np.sin(np.pi * u) ** 2
    static = np.full(t.size, P)
    results = {}
    for band in ("causal", "zero_phase"):
        kernel = causal if band == "causal" else track_kernel(track, FS, causal.damping, band_limit=band)
        with_pulse = rail_response(track, t, static + pulse, x, [0.0], kernel=kernel)
        without = rail_response(track, t, static, x, [0.0], kernel=kernel)
        before = t < t0
        results[band] = {
            q: float(
                np.abs((with_pulse[f"rail_{q}"] - without[f"rail_{q}"]).values[0, before]).max()
                / np.abs((with_pulse[f"rail_{q}"] - without[f"rail_{q}"]).values).max()
            )
            for q in QS
        }
    for q in QS:
        assert results["causal"][q] <= 1e-6, (q, results["causal"][q])
    # the zero-phase band limit has the acceleration swing before the impact (> 20 % of its peak)
    assert results["zero_phase"]["acceleration"] > 0.2


def test_causal_in_band_response_is_receptance_times_butterworth(track, causal):
    # A stationary harmonic load: u = −Re(α W F0 e^{iωt}), W the order-4 Butterworth of corner
    # 2 × max_frequency (independent implementation: scipy.signal.butter, analog). The magnitude
    # of W is flat (|W| ≥ 0.998 up to 400 Hz); its phase is the price of causality (Bode):
    # −15.0° at 100 Hz, −61.4° at 400 Hz, i.e. a delay of ≈ 0.42 ms.
    from scipy.signal import butter, freqs

    b, a = butter(4, 2 * np.pi * causal.corner_frequency, analog=True)
    t = np.arange(int(1.2 * FS)) / FS
    x = np.array([0.0, 1.5])
    late = (t > 0.5) & (t < 1.0)
    for f0 in (40.0, 120.0, 400.0):
        force = P * np.cos(2 * np.pi * f0 * t)
        ds = rail_response(track, t, force, np.zeros_like(t), x, kernel=causal, extrapolate="zero")
        basis = np.stack([np.cos(2 * np.pi * f0 * t[late]), np.sin(2 * np.pi * f0 * t[late])], axis=1)
        alpha = receptance_grid(track, [f0], x, causal.damping)[:, 0]
        window = freqs(b, a, worN=[2 * np.pi * f0])[1][0]
        assert abs(window) >= 0.998
        w = 2 * np.pi * f0
        for q, factor in zip(QS, (1.0, 1j * w, -(w**2))):
            coef, *_ = np.linalg.lstsq(basis, ds[f"rail_{q}"].values[:, late].T, rcond=None)
            measured = coef[0] - 1j * coef[1]
            expected = -alpha * factor * P * window
            # Acceleration: 1 % (viscous), 1.5 % (causal): the kernel is accurate to 1e-4 of
            # its absolute sum, which its high-frequency part dominates, and the residue zeroed
            # at negative lags (2e-3 viscous, 3e-4 causal) is broadband; against the small
            # acceleration at 40 Hz that is ~1 % (measured 0.87 % viscous, 1.04 % causal; 0.18 %
            # at 400 Hz); 0.2 % for displacement and velocity.
            tol = (1e-2 if causal.damping == "viscous" else 1.5e-2) if q == "acceleration" else 2e-3
            np.testing.assert_allclose(measured, expected, rtol=0, atol=tol * np.abs(expected).max())
            # phase lag relative to the unfiltered receptance: the Butterworth's
            lag = np.degrees(np.angle(measured[0] / (-alpha[0] * factor * P)))
            assert lag == pytest.approx(np.degrees(np.angle(window)), abs=np.degrees(tol))
    assert np.degrees(np.angle(window)) == pytest.approx(-61.4, abs=0.1)  # at 400 Hz (reported)


def test_band_limit_recorded_in_attrs(track, causal):
    t = np.arange(400) / FS
    ds = rail_response(
        track, t, np.full(t.size, P), -2.0 + 20.0 * t, [0.0], damping=causal.damping, quantities="displacement"
    )
    assert ds.attrs["kernel_band_limit"] == "causal" and ds.attrs["band_limit"] == "causal"
    assert ds.attrs["kernel_max_frequency"] == 500.0
    assert ds.attrs["kernel_corner_frequency"] == 1000.0 and ds.attrs["kernel_filter_order"] == 4
    assert ds.attrs["kernel_acausal_fraction"] == 0.0
    assert 0.0 < ds.attrs["kernel_removed_acausal_fraction"] <= 5e-3
    zp = rail_response(
        track,
        t,
        np.full(t.size, P),
        -2.0 + 20.0 * t,
        [0.0],
        damping=causal.damping,
        quantities="displacement",
        band_limit="zero_phase",
    )
    assert zp.attrs["kernel_band_limit"] == "zero_phase"
    assert zp.attrs["kernel_acausal_fraction"] > (0.2 if causal.damping == "viscous" else 0.1)  # 0.33 / 0.16


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(band_limit="sharp"),
        dict(band_limit="causal", max_frequency=600.0),
        dict(band_limit="zero_phase", max_frequency=4000.0),
    ],
)
def test_bad_band_limit_raises_one_line(track, kwargs):
    with pytest.raises(RailvibInputError) as err:
        track_kernel(track, FS, "viscous", **kwargs)
    assert "\n" not in str(err.value)
