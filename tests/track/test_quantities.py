"""Closed-form rail and sleeper quantities (railvib.track.quantities) against independent results."""

import numpy as np
import pytest
from scipy import integrate

from railvib.track import get_track_preset
from railvib.track.quantities import get_rail_section, transfer_grid

TRACK = get_track_preset("mpe2017")


def _winkler_beta():
    k = TRACK.pad_stiffness * TRACK.ballast_stiffness / (TRACK.pad_stiffness + TRACK.ballast_stiffness)
    return (k / (4 * TRACK.bending_stiffness)) ** 0.25, k


@pytest.mark.parametrize("damping", ["hysteretic", "viscous"])
def test_static_bending_moment_and_shear_are_hetenyis(damping):
    # at omega = 0 the pad and ballast act in series: a Winkler beam, beta^4 = k / (4 EI)
    beta, k = _winkler_beta()
    x = np.linspace(-6.0, 6.0, 241)
    x = x[x != 0]
    f0 = np.array([0.0])
    M = transfer_grid(TRACK, "rail_bending_moment", f0, x, damping, zero_frequency="exact")[:, 0]
    V = transfer_grid(TRACK, "rail_shear_force", f0, x, damping, zero_frequency="exact")[:, 0]
    w = transfer_grid(TRACK, "rail_displacement", f0, x, damping, zero_frequency="exact")[:, 0]
    bx = beta * np.abs(x)
    np.testing.assert_allclose(M.real, np.exp(-bx) * (np.cos(bx) - np.sin(bx)) / (4 * beta), atol=1e-12)
    np.testing.assert_allclose(V.real, -np.sign(x) * np.exp(-bx) * np.cos(bx) / 2, atol=1e-12)
    np.testing.assert_allclose(
        w.real, -beta / (2 * k) * np.exp(-bx) * (np.cos(bx) + np.sin(bx)), rtol=1e-10, atol=1e-20
    )
    eps = transfer_grid(TRACK, "rail_foot_bending_strain", f0, x, damping, zero_frequency="exact")[:, 0]
    np.testing.assert_allclose(eps, M * get_rail_section().foot_distance / TRACK.bending_stiffness, rtol=1e-12)


@pytest.mark.parametrize("f", [30.0, 300.0, 900.0])
def test_moment_and_shear_are_the_derivatives_of_the_displacement(f):
    # central finite differences of the closed-form displacement: M = EI w'', V = dM/dx
    x = np.array([0.37, 1.1, 2.6])
    h = 1e-3
    w = lambda xx: transfer_grid(TRACK, "rail_displacement", np.array([f]), xx)[:, 0]  # noqa: E731
    M = transfer_grid(TRACK, "rail_bending_moment", np.array([f]), x)[:, 0]
    V = transfer_grid(TRACK, "rail_shear_force", np.array([f]), x)[:, 0]
    d2 = (w(x + h) - 2 * w(x) + w(x - h)) / h**2
    np.testing.assert_allclose(M, TRACK.bending_stiffness * d2, rtol=2e-5)
    Mx = lambda xx: transfer_grid(TRACK, "rail_bending_moment", np.array([f]), xx)[:, 0]  # noqa: E731
    np.testing.assert_allclose(V, (Mx(x + h) - Mx(x - h)) / (2 * h), rtol=2e-5)


def test_shear_jumps_by_the_force_and_moment_is_smooth_at_the_load():
    f = np.array([0.0, 120.0, 700.0])
    V = transfer_grid(TRACK, "rail_shear_force", f, np.array([-1e-9, 1e-9]))
    np.testing.assert_allclose(V[0] - V[1], 1.0, rtol=1e-6)
    M = transfer_grid(TRACK, "rail_bending_moment", f, np.array([-1e-6, 0.0, 1e-6]))
    np.testing.assert_allclose(M[0], M[2], rtol=1e-12)


def test_bending_moment_against_the_wavenumber_integral():
    # an independent solution of the same beam equation: M(x) = (1/2pi) ∫ EI k² e^{ikx} / D(k) dk,
    # D = EI k⁴ − m ω² + K (upward w = −F / D for a downward force)
    f, x = 200.0, 0.8
    om = 2 * np.pi * f
    kp = TRACK.pad_stiffness * (1 + 1j * TRACK.pad_loss_factor)
    kb = TRACK.ballast_stiffness * (1 + 1j * TRACK.ballast_loss_factor)
    K = kp * (kb - TRACK.sleeper_mass * om**2) / (kp + kb - TRACK.sleeper_mass * om**2)
    ei = TRACK.bending_stiffness

    def integrand(k, part):
        val = ei * k**2 * np.cos(k * x) / (ei * k**4 - TRACK.rail_mass * om**2 + K)
        return val.real if part == 0 else val.imag

    re = integrate.quad(integrand, 0, 200, args=(0,), limit=400)[0] / np.pi
    im = integrate.quad(integrand, 0, 200, args=(1,), limit=400)[0] / np.pi
    M = transfer_grid(TRACK, "rail_bending_moment", np.array([f]), np.array([x]))[0, 0]
    assert M == pytest.approx(re + 1j * im, rel=1e-4)


def test_reciprocity_force_and_moment():
    # Maxwell–Betti: the displacement at 0 from a unit couple at d equals the rotation at d
    # from a unit force at 0. The couple's displacement comes from the wavenumber integral of
    # the beam loaded by q = −C δ'(x − d) (its work is C w'(d)),
    # w(0) = −(C/π) ∫₀^∞ k sin(kd) / D(k) dk; the rotation from the closed form, d/dx of w.
    f, d = 150.0, 1.3
    om = 2 * np.pi * f
    kp = TRACK.pad_stiffness * (1 + 1j * TRACK.pad_loss_factor)
    kb = TRACK.ballast_stiffness * (1 + 1j * TRACK.ballast_loss_factor)
    K = kp * (kb - TRACK.sleeper_mass * om**2) / (kp + kb - TRACK.sleeper_mass * om**2)
    D = lambda k: TRACK.bending_stiffness * k**4 - TRACK.rail_mass * om**2 + K  # noqa: E731
    k = np.linspace(0.0, 400.0, 800_001)  # the integrand falls as 1/k³: the tail beyond is < 1e-9
    couple = -integrate.simpson(k * np.sin(k * d) / D(k), x=k) / np.pi
    h = 1e-4
    # upward unit force: w = −(transfer of a downward force)
    w = lambda xx: -transfer_grid(TRACK, "rail_displacement", np.array([f]), np.array([xx]))[0, 0]  # noqa: E731
    rotation = (w(d + h) - w(d - h)) / (2 * h)
    assert rotation == pytest.approx(couple, rel=1e-6)


def test_sleeper_moves_with_the_rail_through_the_pad():
    f = np.array([0.0, 50.0, 400.0])
    x = np.array([0.0, 1.0])
    ws = transfer_grid(TRACK, "sleeper_displacement", f, x, zero_frequency="exact")
    w = transfer_grid(TRACK, "rail_displacement", f, x, zero_frequency="exact")
    # static: the pad and ballast in series share the deflection k_b : k_p
    kp, kb = TRACK.pad_stiffness, TRACK.ballast_stiffness
    np.testing.assert_allclose(ws[:, 0], w[:, 0] * kp / (kp + kb), rtol=1e-12)
    # dynamic: the pad force drives the sleeper mass on the ballast
    om = 2 * np.pi * f[1:]
    kpc = kp * (1 + 1j * TRACK.pad_loss_factor)
    kbc = kb * (1 + 1j * TRACK.ballast_loss_factor)
    np.testing.assert_allclose(kpc * (w[:, 1:] - ws[:, 1:]), (kbc - TRACK.sleeper_mass * om**2) * ws[:, 1:], rtol=1e-10)
    acc = transfer_grid(TRACK, "sleeper_acceleration", f, x, zero_frequency="exact")
    np.testing.assert_allclose(acc, -((2 * np.pi * f) ** 2) * ws, rtol=1e-12)


def test_web_shear_strain_of_60E1():
    s = get_rail_section("60E1")
    # EN 13674-1 60E1: W_foot = I / c_f = 375.5 cm3
    assert s.second_moment / s.foot_distance == pytest.approx(375.5e-6, rel=1e-6)
    g = transfer_grid(TRACK, "rail_web_shear_strain", np.array([0.0]), np.array([0.3]), zero_frequency="exact")
    V = transfer_grid(TRACK, "rail_shear_force", np.array([0.0]), np.array([0.3]), zero_frequency="exact")
    assert g[0, 0] == pytest.approx(V[0, 0] * s.first_moment / (s.second_moment * s.web_thickness * s.shear_modulus))
    # order of magnitude: 50 kN of shear gives a few hundred microstrain in a 16.5 mm web
    assert 2e-4 < 5e4 * s.shear_strain_per_force < 4e-4


def _timoshenko_fields_by_quadrature(track, f, x):
    """Upward w, sagging M and shear V of a Timoshenko rail under a unit downward force, from the
    Fourier-transformed beam equations solved as a 2 x 2 system per wavenumber (an independent
    solution: no wavenumbers, no residues), M = EI ψ', V = −κGA (w' − ψ)."""
    om2 = (2 * np.pi * f) ** 2
    kp = track.pad_stiffness * (1 + 1j * track.pad_loss_factor)
    kb = track.ballast_stiffness * (1 + 1j * track.ballast_loss_factor)
    K = kp * (kb - track.sleeper_mass * om2) / (kp + kb - track.sleeper_mass * om2)
    ei, s, mr, ri = track.bending_stiffness, track.shear_stiffness, track.rail_mass, track.rotary_inertia

    def fields(k):
        a = np.array([[s * k**2 + K - mr * om2, 1j * k * s], [-1j * k * s, ei * k**2 + s - ri * om2]])
        w, psi = np.linalg.solve(a, np.array([-1.0, 0.0]))
        return w, ei * 1j * k * psi, -s * (1j * k * w - psi)

    # values are ~1e-10: absolute tolerances off; the lightly damped propagating wave makes a
    # sharp peak near k = Re k_p: break points around it
    kw = track.wavenumbers(f, "hysteretic")
    kr, ki = np.abs(kw.real).max(), kw.imag[np.argmax(np.abs(kw.real))]
    points = [p for p in (kr + m * ki for m in (-20, -5, -1, 0, 1, 5, 20)) if 0.0 < p < 1000.0]
    trig = {"cos": np.cos, "sin": np.sin}

    def integral(which, weight):
        parts = []
        for part in (np.real, np.imag):
            near = integrate.quad(
                lambda k: part(fields(k)[which]) * trig[weight](k * x),
                0.0,
                1000.0,
                points=points,
                limit=2000,
                epsabs=0.0,
                epsrel=1e-10,
            )[0]
            far = integrate.quad(
                lambda k: part(fields(k)[which]),
                1000.0,
                np.inf,
                weight=weight,
                wvar=x,
                limlst=500,
                maxp1=500,
                epsabs=1e-16,
            )[0]
            parts.append((near + far) / np.pi)
        return parts[0] + 1j * parts[1]

    # w and M are even in k (cosine transforms), V is odd (i × the sine transform)
    return integral(0, "cos"), integral(1, "cos"), 1j * integral(2, "sin")


@pytest.mark.parametrize("f", [150.0, 1500.0, 4000.0])
def test_timoshenko_displacement_moment_and_shear_against_the_beam_equations(f):
    track = TRACK.with_rail("timoshenko")
    x = 0.9
    w_ref, m_ref, v_ref = _timoshenko_fields_by_quadrature(track, f, x)
    got = {
        q: transfer_grid(track, q, np.array([f]), np.array([x]), "hysteretic")[0, 0]
        for q in ("rail_displacement", "rail_bending_moment", "rail_shear_force")
    }
    assert got["rail_displacement"] == pytest.approx(w_ref, rel=1e-5)
    assert got["rail_bending_moment"] == pytest.approx(m_ref, rel=1e-5)
    assert got["rail_shear_force"] == pytest.approx(v_ref, rel=1e-5)
    # and the Timoshenko moment is not the Euler one there (the test can tell them apart)
    if f > 1000.0:
        m_euler = transfer_grid(TRACK, "rail_bending_moment", np.array([f]), np.array([x]), "hysteretic")[0, 0]
        assert abs(m_euler - m_ref) > 0.05 * abs(m_ref)


def test_timoshenko_shear_jumps_by_the_force():
    track = TRACK.with_rail("timoshenko")
    V = transfer_grid(track, "rail_shear_force", np.array([0.0, 300.0, 3000.0]), np.array([-1e-9, 1e-9]))
    np.testing.assert_allclose(V[0] - V[1], 1.0, rtol=1e-6)
