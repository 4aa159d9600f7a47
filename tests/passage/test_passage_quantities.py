"""Foot bending strain, web shear strain and sleeper signals of a passage (the kernels of
railvib.track.quantities) against the static closed forms superposed over the wheels."""

import numpy as np
import pytest

from railvib.passage import ModelOptions, SamplingOptions, Train, simulate_passage
from railvib.passage.simulate import WEB_BRIDGE_SPACING
from railvib.track import get_track_preset
from railvib.track.quantities import get_rail_section, transfer_grid
from railvib.vehicle import get_vehicle_preset

TRACK = get_track_preset("mpe2017")


@pytest.fixture(scope="module")
def slow_coach():
    # 10 km/h on the causal (viscous) track: quasi-static, the bowl is the static one
    p = simulate_passage(
        TRACK,
        Train((get_vehicle_preset("manchester"),)),
        10 / 3.6,
        [10.0],
        quantities=("displacement", "foot_bending_strain", "web_shear_strain", "sleeper_acceleration"),
        model=ModelOptions(damping="viscous"),
        sampling=SamplingOptions(output_step=5e-4),
    )
    xi = 10.0 - p["contact_position"].values  # sensor minus wheel (wheel, time)
    return p, xi


def _static(quantity, xi, p):
    g = transfer_grid(TRACK, quantity, np.array([0.0]), xi.ravel(), "viscous", zero_frequency="exact")[:, 0].real
    return (g.reshape(xi.shape) * p["static_load"].values[:, None]).sum(axis=0)


def test_foot_strain_is_the_static_bending_strain(slow_coach):
    p, xi = slow_coach
    eps = p["rail_foot_bending_strain"].sel(sensor="S1").values
    ref = _static("rail_foot_bending_strain", xi, p)
    assert eps.max() == pytest.approx(ref.max(), rel=0.01)
    # the causal band limit (corner 2 x 50 Hz) delays by ~4 ms = 1 cm of travel: 5 % of the peak
    assert np.abs(eps - ref).max() < 0.05 * ref.max()


def test_web_shear_strain_away_from_the_jumps(slow_coach):
    p, xi = slow_coach
    g = p["rail_web_shear_strain"].sel(sensor="S1").values
    s = WEB_BRIDGE_SPACING
    M = lambda d: _static("rail_bending_moment", d, p)  # noqa: E731
    ref = (M(xi + s / 2) - M(xi - s / 2)) / s * get_rail_section().shear_strain_per_force
    far = np.min(np.abs(xi), axis=0) > 0.3  # the jump under a wheel is smeared by the band limit
    assert np.abs(g - ref)[far].max() < 0.05 * np.abs(ref).max()
    # under a wheel the shear strain swings by the wheel load's worth: Q / (I t G) x F
    swing = get_rail_section().shear_strain_per_force * p["static_load"].values[0]
    assert np.ptp(g) == pytest.approx(swing, rel=0.15)


def test_sleeper_follows_the_rail_through_the_pad():
    # the sleeper under the sensor moves as w_s = k_p* / (k_p* + k_b* − m_s ω²) w at every
    # frequency, whatever the loads: the ratio of the two signals' spectra is that transfer
    p = simulate_passage(
        TRACK,
        Train((get_vehicle_preset("manchester"),)),
        100 / 3.6,
        [10.0],
        quantities=("acceleration", "sleeper_acceleration"),
        model=ModelOptions(damping="hysteretic"),
        sampling=SamplingOptions(output_step=5e-4),
    )
    a = p["rail_acceleration"].values[0]
    s = p["sleeper_acceleration"].values[0]
    f = np.fft.rfftfreq(a.size, 5e-4)
    A, S = np.fft.rfft(a), np.fft.rfft(s)
    band = (f > 5.0) & (f < 300.0) & (np.abs(A) > 0.05 * np.abs(A).max())
    om2 = (2 * np.pi * f[band]) ** 2
    kp = TRACK.pad_stiffness * (1 + 1j * TRACK.pad_loss_factor)
    kb = TRACK.ballast_stiffness * (1 + 1j * TRACK.ballast_loss_factor)
    H = kp / (kp + kb - TRACK.sleeper_mass * om2)
    assert band.sum() > 20
    np.testing.assert_allclose(S[band] / A[band], H, rtol=0.02)
