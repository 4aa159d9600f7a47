"""The 5 kHz band: a rail's acceleration under an impact, against the closed-form receptance.

An impact-like force (a 40 µs Gaussian pulse: its spectrum is 0.64 of its DC value at 5 kHz)
presses the rail at a fixed point of the default track (mpe2017; default profile: causal
damping, and a Timoshenko rail, since 5 kHz is above the track's Timoshenko frequency). The
acceleration ``a(t)`` at a sensor 0.3 m away, from the kernel and the moving-load convolution at
an acquisition rate, must have the spectrum of the independent frequency-domain solution,
``A(f) = ω² α(0.3 m, f) F(f) e^{−iωτ}`` (upward positive: u = −α F; τ the linear-phase band
limit's delay), up to 5 kHz, and nothing before the impact.
"""

import numpy as np
import pytest

from railvib.response import rail_response
from railvib.track import DEFAULT_TRACK_PRESET, get_track_preset

BAND = 5000.0
SENSOR = 0.3  # [m] from the load
SIGMA = 40e-6  # [s] width of the impact pulse
T_IMPACT = 0.05  # [s]


def _impact_response(fs):
    track = get_track_preset(DEFAULT_TRACK_PRESET)
    n = int(round(0.5 * fs))  # long enough for the Timoshenko kernel (0…82 ms) to decay
    t = np.arange(n) / fs
    force = 1e5 * np.exp(-0.5 * ((t - T_IMPACT) / SIGMA) ** 2)
    ds = rail_response(
        track,
        t,
        force,
        np.zeros_like(t),
        [SENSOR],
        quantities=("acceleration",),
        max_frequency=BAND,
        band_limit="linear_phase",
        extrapolate="zero",
    )
    return track, t, force, ds


@pytest.mark.parametrize(
    "fs", [25_600.0, pytest.param(20_000.0, marks=pytest.mark.slow), pytest.param(51_200.0, marks=pytest.mark.slow)]
)
def test_impact_acceleration_spectrum_is_the_receptances_to_5_khz(fs):
    track, t, force, ds = _impact_response(fs)
    assert ds.attrs["kernel_rail"] == "timoshenko"  # the default profile's rail above its frequency
    assert track.timoshenko_frequency() < BAND
    a = ds["rail_acceleration"].values[0]
    tau = ds.attrs["kernel_group_delay"]
    f = np.fft.rfftfreq(t.size, 1.0 / fs)
    band = (f >= 20.0) & (f <= BAND)
    timo = track.with_rail("timoshenko")
    omega = 2 * np.pi * f[band]
    expected = omega**2 * timo.receptance(f[band], SENSOR, "causal") * np.exp(-1j * omega * tau)
    got = np.fft.rfft(a)[band] / np.fft.rfft(force)[band]
    rel = np.abs(got - expected) / np.abs(expected)
    # within 1 % (0.09 dB, 0.6°) at every frequency from 20 Hz to 5 kHz
    assert rel.max() < 1e-2, (f[band][np.argmax(rel)], rel.max())
    # the Euler rail would be off by dB there: the test tells the rail models apart
    euler = omega**2 * track.receptance(f[band], SENSOR, "causal") * np.exp(-1j * omega * tau)
    assert np.abs(got[-1] - euler[-1]) > 0.3 * np.abs(euler[-1])
    # nothing before the impact: the pulse starts (1e-6 of its peak) 5.3 sigma before its centre
    before = t < T_IMPACT - 5.3 * SIGMA
    assert np.abs(a[before]).max() < 1e-4 * np.abs(a).max()
