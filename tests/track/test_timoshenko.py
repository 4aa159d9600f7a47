"""The Timoshenko rail of ContinuousTrack (shear deformation and rotary inertia).

Checked against: the Euler–Bernoulli rail in the limit κGA → ∞, ρI → 0 and at low frequency;
its own dispersion relation (the determinant of the coupled deflection–rotation equations);
the fourth-order ODE the cross receptance obeys away from the load (finite differences); and an
independent numerical quadrature of the wavenumber integral.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.integrate import quad

from railvib import RailvibInputError
from railvib.track import ContinuousTrack, get_track_preset, track_presets

PRESETS = list(track_presets())


def timoshenko(name):
    return get_track_preset(name).with_rail("timoshenko")


def _coefficients(track, f, damping="hysteretic"):
    w2 = (2 * np.pi * f) ** 2
    q = track.rail_mass * w2 - track.foundation_stiffness(f, damping)  # m ω² − K
    return track.bending_stiffness, track.shear_stiffness, track.rotary_inertia * w2, q


@pytest.mark.parametrize("name", PRESETS)
def test_tends_to_euler_for_rigid_shear_and_no_rotary_inertia(name):
    euler = get_track_preset(name)
    stiff = dataclasses.replace(
        euler,
        rail="timoshenko",
        shear_stiffness=euler.shear_stiffness * 1e7,
        rotary_inertia=euler.rotary_inertia * 1e-7,
    )
    f = np.array([0.0, 30.0, 200.0, 800.0, 3000.0])[None, :]
    x = np.array([0.0, 0.4, 2.0])[:, None]
    np.testing.assert_allclose(
        stiff.receptance(f, x), euler.receptance(f, x), rtol=1e-5, atol=1e-6 * abs(euler.receptance(0.0))
    )


@pytest.mark.parametrize("name", PRESETS)
def test_low_frequency_agrees_with_euler(name):
    # Shear and rotary inertia matter in proportion to (k r_g)² and EI k²/κGA: small at low f.
    f = np.geomspace(20.0, 150.0, 100)
    db = 20 * np.log10(np.abs(timoshenko(name).receptance(f)) / np.abs(get_track_preset(name).receptance(f)))
    assert np.abs(db).max() < 0.7
    # the rail sinks a little more under a static load: shear deflection adds 3–7 %
    ratio = timoshenko(name).receptance(0.0).real * get_track_preset(name).static_stiffness
    assert 1.0 < ratio < 1.1


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("damping", ["hysteretic", "causal"])
@pytest.mark.parametrize("f", [0.0, 40.0, 300.0, 1500.0, 6000.0])
def test_wavenumbers_satisfy_the_dispersion_relation(name, damping, f):
    """det [[κGA k² − (m ω² − K), iκGA k], [−iκGA k, EI k² + κGA − ρIω²]] = 0, Im k ≥ 0."""
    track = timoshenko(name)
    ei, s, ri, q = _coefficients(track, f, damping)
    k = track.wavenumbers(f, damping)
    det = (s * k**2 - q) * (ei * k**2 + s - ri) - s**2 * k**2
    scale = np.abs(s * k**2 * ei * k**2) + np.abs(q * s)
    assert np.all(np.abs(det) <= 1e-9 * scale)
    assert np.all(k.imag >= 0.0)
    assert abs(k[0] ** 2 - k[1] ** 2) > 0  # two distinct waves


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("f", [30.0, 300.0, 1200.0, 4000.0])
def test_cross_receptance_satisfies_the_fourth_order_equation(name, f):
    """Away from the load, κGA EI w'''' + (κGA ρIω² + (m ω² − K) EI) w'' − (m ω² − K)(κGA − ρIω²) w = 0
    (the coupled equations with the rotation eliminated), by 5-point central differences;
    halving the step divides the residual by ≈ 4."""
    track = timoshenko(name)
    ei, s, ri, q = _coefficients(track, f)
    x = np.array([0.5, 1.1, 2.0])

    def residual(h):
        xs = x[:, None] + h * np.arange(-2, 3)[None, :]
        w = track.receptance(f, xs)
        d4 = (w[:, 0] - 4 * w[:, 1] + 6 * w[:, 2] - 4 * w[:, 3] + w[:, 4]) / h**4
        d2 = (-w[:, 0] + 16 * w[:, 1] - 30 * w[:, 2] + 16 * w[:, 3] - w[:, 4]) / (12 * h**2)
        terms = [s * ei * d4, (s * ri + q * ei) * d2, -q * (s - ri) * w[:, 2]]
        return np.abs(sum(terms)) / sum(np.abs(t) for t in terms)

    r1, r2 = residual(0.01), residual(0.005)
    assert np.all(r2 < 1e-3)
    np.testing.assert_allclose(r1 / r2, 4.0, rtol=0.1)


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("f, x", [(0.0, 0.0), (60.0, 0.5), (450.0, 0.0), (2000.0, 0.3), (5000.0, 0.0)])
def test_closed_form_equals_numerical_wavenumber_integral(name, f, x):
    """α(x) = (1/π) ∫₀^∞ cos(kx) (EI k² + κGA − ρIω²) / det(k) dk, integrated numerically."""
    track = timoshenko(name)
    ei, s, ri, q = _coefficients(track, f)

    def g(k):
        return (ei * k**2 + s - ri) / ((s * k**2 - q) * (ei * k**2 + s - ri) - s**2 * k**2)

    kpeak = float(np.max(np.abs(track.wavenumbers(f))))
    split = 6.0 * kpeak + 5.0
    closed = track.receptance(f, x)
    tol = 1e-10 * abs(closed)

    def part(fun):
        near, _ = quad(
            lambda k: fun(g(k)) * np.cos(k * x), 0.0, split, points=[kpeak], limit=400, epsabs=0.0, epsrel=1e-11
        )
        if x == 0.0:
            tail, _ = quad(lambda k: fun(g(k)), split, np.inf, limit=400, epsabs=tol)
        else:
            c, _ = quad(lambda u: fun(g(u + split)), 0.0, np.inf, weight="cos", wvar=x, limlst=100, epsabs=tol)
            sn, _ = quad(lambda u: fun(g(u + split)), 0.0, np.inf, weight="sin", wvar=x, limlst=100, epsabs=tol)
            tail = c * np.cos(split * x) - sn * np.sin(split * x)
        return (near + tail) / np.pi

    numeric = part(np.real) + 1j * part(np.imag)
    assert abs(closed - numeric) <= 1e-6 * abs(closed)


def test_bad_rail_and_missing_section():
    kw = get_track_preset("mpe2017").as_dict()
    with pytest.raises(RailvibInputError, match="track.rail"):
        ContinuousTrack(**{**kw, "rail": "bernoulli"})
    with pytest.raises(RailvibInputError, match="track.shear_stiffness"):
        ContinuousTrack(**{**kw, "rail": "timoshenko", "shear_stiffness": 0.0})


@pytest.mark.parametrize("name", ["mpe2017", "thompson2009"])
def test_timoshenko_frequency_is_where_the_receptances_part_by_1_db(name):
    track = get_track_preset(name)
    f_t = track.timoshenko_frequency()
    assert 1000.0 < f_t < 2000.0  # the kHz range where shear and rotary inertia start to count

    def difference(f):
        f = np.atleast_1d(f)
        a_e = np.abs(track.receptance(f, 0.0, "causal"))
        a_t = np.abs(track.with_rail("timoshenko").receptance(f, 0.0, "causal"))
        return np.abs(20 * np.log10(a_t / a_e))

    assert difference(f_t)[0] == pytest.approx(1.0, abs=2e-3)
    assert np.all(difference(np.geomspace(1.01 * f_t, 20_000.0, 500)) > 1.0)
    # between the rail-on-pads resonance and f_T the Euler rail is within the margin
    assert np.all(difference(np.geomspace(1.3 * track.cut_on_frequencies()[1], 0.99 * f_t, 200)) <= 1.0)


def test_the_band_decides_the_rail_of_the_default_profile_not_of_the_paper():
    from railvib.profiles import get_profile

    track = get_track_preset("mpe2017")
    f_t = track.timoshenko_frequency()
    default, paper = get_profile("default"), get_profile("paper")
    assert track.rail_for_band(default.rail, 0.9 * f_t).rail == "euler"
    assert track.rail_for_band(default.rail, 5000.0).rail == "timoshenko"
    assert track.rail_for_band(paper.rail, 5000.0).rail == "euler"
    # a track without the section constants cannot be a Timoshenko rail: it stays as it is
    bare = dataclasses.replace(track, shear_stiffness=0.0, rotary_inertia=0.0)
    assert bare.timoshenko_frequency() == np.inf
    assert bare.rail_for_band("auto", 5000.0).rail == "euler"
