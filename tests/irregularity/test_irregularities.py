"""Wheel irregularities, envelope geometry and rail roughness against closed forms."""

import math

import numpy as np
import pytest

from railvib._validation import RailvibInputError
from railvib.io.irregularity import read_measured_profile, read_rail_roughness
from railvib.irregularity import (
    FreshFlat,
    Harmonics,
    RailRoughness,
    RandomRoughness,
    RoundedFlat,
    irregularity_table,
)

R = 0.46
C = 2 * math.pi * R


def test_fresh_flat_chord_geometry():
    f = FreshFlat(0.05, position=1.0)
    d = R - math.sqrt(R**2 - 0.05**2 / 4)
    assert f.depth(R) == pytest.approx(d, rel=1e-14)
    assert f.deviation(1.0, R) == pytest.approx(d, rel=1e-12)
    # on the chord the radius is (R - d)/cos(phi): at the edges exactly R
    e = f.half_arc(R)
    assert f.deviation(1.0 + e * (1 - 1e-9), R) == pytest.approx(0.0, abs=1e-10)
    assert f.deviation(1.0 + 0.03, R) == 0.0
    # repeats every revolution
    assert f.deviation(1.0 + 3 * C, R) == pytest.approx(d, rel=1e-9)
    assert f.metadata(R) == {"kind": "fresh_flat", "length": 0.05, "depth": pytest.approx(d), "position": 1.0}


def test_rounded_flat_haversine_and_default_depth():
    f = RoundedFlat(0.06, position=0.2)
    d = 0.06**2 / (16 * R)
    s = 0.2 + np.linspace(-0.03, 0.03, 7)
    expect = 0.5 * d * (1 + np.cos(2 * np.pi * (s - 0.2) / 0.06))
    assert f.deviation(s, R) == pytest.approx(expect, abs=1e-15)
    assert f.metadata(R)["depth"] == pytest.approx(d)


def test_sum_adds():
    a, b = FreshFlat(0.04, 0.5), Harmonics((3,), (1e-5,))
    s = np.linspace(0, C, 101)
    assert (a + b).deviation(s, R) == pytest.approx(a.deviation(s, R) + b.deviation(s, R), abs=1e-16)
    assert [m["kind"] for m in (a + b).metadata(R)["components"]] == ["fresh_flat", "out_of_roundness"]


def test_envelope_of_fresh_flat_closed_form():
    # a rigid wheel pivots on the flat's edges: centre drop R(1 - cos(alpha - |theta|)),
    # alpha = asin(L/2R), ≈ (L/2 - |x|)²/(2R); exact at the table nodes
    L, pos = 0.05, 1.0
    tab = irregularity_table(FreshFlat(L, pos), R, "envelope")
    s = np.arange(tab.values.size) * tab.spacing
    theta = (s - pos) / R
    alpha = math.asin(L / (2 * R))
    exact = np.where(np.abs(theta) < alpha, R * (1 - np.cos(alpha - np.abs(theta))), 0.0)
    assert np.max(np.abs(tab.values - exact)) < 1e-12
    # and the small-angle form of the issue text
    x = s - pos
    approx = np.where(np.abs(x) < L / 2, (L / 2 - np.abs(x)) ** 2 / (2 * R), 0.0)
    assert np.max(np.abs(tab.values - approx)) < 2e-3 * FreshFlat(L).depth(R)


def test_envelope_never_exceeds_radial_and_bridges_concave_flat():
    # max_phi r(phi)cos(phi-theta) >= r(theta): the centre drops at most by the local radius loss
    deep = RoundedFlat(0.05, depth=0.05**2 / (8 * R) * 0.99, position=0.3)  # concave at its centre
    rad = irregularity_table(deep, R, "radial")
    env = irregularity_table(deep, R, "envelope")
    assert np.all(env.values <= rad.values + 1e-15)
    centre = int(round(0.3 / rad.spacing))
    assert env.values[centre] < 0.9 * rad.values[centre]
    # a gentle, convex out-of-roundness is followed up to the second-order tilt of the
    # contact: ε − ε_env ≈ R ε'(s)²/2
    a0, n = 1e-4, 2
    oor = Harmonics((n,), (a0,))
    a, b = irregularity_table(oor, R, "radial"), irregularity_table(oor, R, "envelope")
    s = np.arange(a.values.size) * a.spacing
    slope = -a0 * n / R * np.sin(n * s / R)
    expected = 0.5 * R * slope**2
    assert np.max(np.abs((a.values - b.values) - expected)) < 0.02 * expected.max()


@pytest.mark.parametrize(
    "make",
    [
        lambda: FreshFlat(1.0).deviation(0.0, R),  # chord longer than the diameter
        lambda: RoundedFlat(3.0).deviation(0.0, R),  # longer than the circumference
        lambda: RoundedFlat(0.05, depth=1e-3).deviation(0.0, R),  # deeper than a fresh flat of its length
        lambda: FreshFlat(-0.05),
        lambda: Harmonics((0,), (1e-5,)),
        lambda: irregularity_table(FreshFlat(0.05), R, "curved"),
    ],
)
def test_bad_irregularity_inputs(make):
    with pytest.raises(RailvibInputError) as err:
        make()
    assert "\n" not in str(err.value)


def test_measured_profile_csv(tmp_path):
    ang = np.arange(0, 360, 5.0)
    dev = 1e-5 * np.cos(np.radians(ang) * 3)
    p = tmp_path / "wheel.csv"
    np.savetxt(p, np.c_[ang, dev], delimiter=",", header="angle_deg,deviation_m", comments="")
    m = read_measured_profile(p)
    assert m.deviation(np.radians(ang) * R, R) == pytest.approx(dev, abs=1e-15)
    # periodic: one revolution later the same
    assert m.deviation(np.radians(10.0) * R + C, R) == pytest.approx(dev[2], abs=1e-15)


def test_random_roughness_level_and_seed():
    # one band at 50 mm, 10 dB re 1 µm: rms 3.16 µm over the wheel
    rr = RandomRoughness((0.05,), (10.0,), seed=3)
    s = np.linspace(0, C, 20000, endpoint=False)
    e = rr.deviation(s, R)
    assert np.sqrt(np.mean(e**2)) == pytest.approx(1e-6 * 10**0.5, rel=1e-3)
    assert RandomRoughness((0.05,), (10.0,), seed=3).deviation(s[:50], R) == pytest.approx(e[:50], rel=1e-12, abs=1e-18)
    assert not np.allclose(RandomRoughness((0.05,), (10.0,), seed=4).deviation(s[:50], R), e[:50])


def test_rail_roughness_samples_and_random(tmp_path):
    x = np.linspace(0, 2, 401)
    r = 1e-5 * np.sin(2 * np.pi * x / 0.5)
    p = tmp_path / "rail.csv"
    np.savetxt(p, np.c_[x, r], delimiter=",", header="x_m,height_m", comments="")
    rough = read_rail_roughness(p)
    xi = np.linspace(0.1, 1.9, 37)
    assert rough.height(xi) == pytest.approx(1e-5 * np.sin(2 * np.pi * xi / 0.5), abs=2e-9)
    with pytest.raises(RailvibInputError):
        rough.height(3.0)
    rnd = RailRoughness.random(0.0, 10.0, [0.1], [0.0], seed=1)
    assert np.sqrt(np.mean(rnd.heights**2)) == pytest.approx(1e-6, rel=0.02)
