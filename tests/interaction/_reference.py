"""Independent reference solutions of the paper's wheel on its 2-DOF track, by scipy.

The cross-checks of ``simulate_contact`` integrate the same equations (paper eqs. 1–2: the wheel
on its primary suspension, Hertz contact, rail and sleeper masses on pad and ballast) with
scipy's DOP853 and the analytic irregularity ε(t), so they share nothing with railvib's loops
but the physics. One definition here, used by every test that needs it.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp


def static_compression(wheel) -> float:
    """δ0 = (P/K_H)^{2/3} [m]."""
    return (wheel.static_load / wheel.hertz_constant) ** (2 / 3)


def twodof_rhs(wheel, track, eps, in_contact: bool = True):
    """``rhs(t, y)`` of eqs. (1)–(2) for y = (u_w, v_w, u_r, v_r, u_s, v_s) [m, m/s], upward
    positive from static equilibrium, with the gap input ``eps(t)`` [m]; ``in_contact=False``
    is the wheel in free flight (no contact force whatever δ)."""
    kh, P = wheel.hertz_constant, wheel.static_load
    d0 = static_compression(wheel)

    def rhs(t, y):
        uw, vw, ur, vr, us, vs = y
        d = d0 + ur - uw - eps(t)
        df = (kh * max(d, 0.0) ** 1.5 if in_contact else 0.0) - P
        pad = track.pad_stiffness * (ur - us) + track.pad_damping * (vr - vs)
        return [
            vw,
            (df - wheel.suspension_stiffness * uw - wheel.suspension_damping * vw) / wheel.mass,
            vr,
            (-df - pad) / track.rail_mass,
            vs,
            (pad - track.ballast_stiffness * us - track.ballast_damping * vs) / track.sleeper_mass,
        ]

    return rhs


def contact_force(wheel, y, eps_values):
    """Hertz force K_H max(δ, 0)^{3/2} [N] of states ``y`` (6, n) with the gap input values [m]."""
    d = static_compression(wheel) + y[2] - y[0] - eps_values
    return wheel.hertz_constant * np.maximum(d, 0.0) ** 1.5


def dop853(rhs, t_span, y0=None, *, rtol=1e-12, atol=1e-16, **kwargs):
    """``solve_ivp(rhs, t_span, y0, method="DOP853", dense_output=True)`` (default y0: rest)."""
    y0 = np.zeros(6) if y0 is None else y0
    return solve_ivp(rhs, t_span, y0, method="DOP853", rtol=rtol, atol=atol, dense_output=True, **kwargs)
