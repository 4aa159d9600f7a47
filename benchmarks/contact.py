"""Benchmark: railvib.simulate_contact against scipy's solve_ivp and a plain numba RK4 loop.

The same equations (Manchester wheel, 2-DOF track, Hertz contact, 50 mm rounded flat, radial
geometry, 65 km/h). Run: ``python benchmarks/contact.py``. Prints steps per second and ratios.

1. solve_ivp at equal accuracy of the peak force: a reference peak from railvib at 1/16 of its
   default step; railvib's default-step error sets the target; for each solve_ivp method the
   loosest rtol that meets it is timed (what a user would write: a Python right-hand side).
   Radau is not timed: on a 30 ms run it needed rtol 1e-8 and 24x DOP853's time.
   railvib's adaptive integrator (``integrator="adaptive"``) is timed the same way: the loosest
   rtol of a 1e-6, 5e-7, 2e-7, 1e-7, ... ladder that meets the target.
2. Minimal fixed-step numba RK4 loops of the same equations (written here, with the analytic
   flat): a textbook one over 6-vectors and one with scalars only; same step and run length,
   against railvib's loop alone and its whole call (table, loop, Dataset).
3. The continuous track against the paper's 2-DOF side by side (``--continuous`` runs only
   this): a 50 mm fresh flat, envelope geometry, 65 km/h, 1 s on the mpe2017 track; the 2-DOF
   fitted 10–500 Hz (classical RK4) and the rational fit to 5 kHz (integrating-factor RK4), each
   at its default step: CPU time per simulated second (thread CPU time, best of 5: the machine
   is shared), steps, ns/step, and their ratio (target ≤ 3).

The solve_ivp right-hand side is the system's own (``WheelTrackSystem.rhs_function``).
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from numba import njit
from scipy.integrate import solve_ivp

from railvib.interaction import simulate_contact
from railvib.interaction.simulate import _prepare, _run_kernel, _run_linear, _system
from railvib.irregularity import FreshFlat, RoundedFlat
from railvib.track import TwoDofTrack, get_track_preset
from railvib.track.rational import RationalTrack
from railvib.vehicle import manchester_benchmark

TRACK = TwoDofTrack(150.0, 300e6, 50e3, 300.0, 60e6, 150e3)
WHEEL = manchester_benchmark().wheel()
V = 65 / 3.6
FLAT = RoundedFlat(0.05, position=0.1)


def best_of(fn, n=5, clock=time.perf_counter):
    best = math.inf
    for _ in range(n):
        t = clock()
        out = fn()
        best = min(best, clock() - t)
    return best, out


def best_cpu(fn, n=5):
    """Best of n in this thread's CPU time: on a shared machine a run that outlasts the
    scheduler's time slice is stretched in wall time by the other processes, a short one is not."""
    return best_of(fn, n, time.thread_time)


@njit(cache=True)
def _plain_eps(t, v, pos, length, depth, circ):
    s = (v * t - pos + 0.5 * circ) % circ - 0.5 * circ
    if abs(s) <= 0.5 * length:
        return 0.5 * depth * (1.0 + math.cos(2.0 * math.pi * s / length))
    return 0.0


@njit(cache=True)
def _plain_rhs(y, e, p):
    mw, kw, cw, mr, kr, cr, ms, ks, cs, kh, d0, P = p
    d = d0 + y[2] - y[0] - e
    F = kh * d * math.sqrt(d) if d > 0.0 else 0.0
    df = F - P
    pad = kr * (y[2] - y[4]) + cr * (y[3] - y[5])
    out = np.empty(6)
    out[0] = y[1]
    out[1] = (df - kw * y[0] - cw * y[1]) / mw
    out[2] = y[3]
    out[3] = (-df - pad) / mr
    out[4] = y[5]
    out[5] = (pad - ks * y[4] - cs * y[5]) / ms
    return out, F


@njit(cache=True)
def plain_rk4(p, n, h, v, pos, length, depth, radius):
    """Textbook RK4 over a 6-vector, analytic haversine flat; returns the largest step-end force."""
    circ = 2.0 * math.pi * radius
    y = np.zeros(6)
    peak = 0.0
    for i in range(n):
        t = i * h
        e0 = _plain_eps(t, v, pos, length, depth, circ)
        e1 = _plain_eps(t + 0.5 * h, v, pos, length, depth, circ)
        e2 = _plain_eps(t + h, v, pos, length, depth, circ)
        k1, F = _plain_rhs(y, e0, p)
        k2, _ = _plain_rhs(y + 0.5 * h * k1, e1, p)
        k3, _ = _plain_rhs(y + 0.5 * h * k2, e1, p)
        k4, _ = _plain_rhs(y + h * k3, e2, p)
        y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if F > peak:
            peak = F
    return peak


@njit(cache=True)
def _acc(xw, yw, xr, yr, xs, ys, e, p):
    mw, kw, cw, mr, kr, cr, ms, ks, cs, kh, d0, P = p
    d = d0 + xr - xw - e
    F = kh * d * math.sqrt(d) if d > 0.0 else 0.0
    df = F - P
    pad = kr * (xr - xs) + cr * (yr - ys)
    return (df - kw * xw - cw * yw) / mw, (-df - pad) / mr, (pad - ks * xs - cs * ys) / ms, F


@njit(cache=True)
def plain_rk4_scalar(p, n, h, v, pos, length, depth, radius):
    """The same RK4 written with scalars only (no temporary arrays)."""
    circ = 2.0 * math.pi * radius
    uw = vw = ur = vr = us = vs = 0.0
    peak = 0.0
    hh = 0.5 * h
    e0 = _plain_eps(0.0, v, pos, length, depth, circ)
    for i in range(n):
        t = i * h
        e1 = _plain_eps(t + hh, v, pos, length, depth, circ)
        e2 = _plain_eps(t + h, v, pos, length, depth, circ)
        a1w, a1r, a1s, F = _acc(uw, vw, ur, vr, us, vs, e0, p)
        v2w, v2r, v2s = vw + hh * a1w, vr + hh * a1r, vs + hh * a1s
        a2w, a2r, a2s, _ = _acc(uw + hh * vw, v2w, ur + hh * vr, v2r, us + hh * vs, v2s, e1, p)
        v3w, v3r, v3s = vw + hh * a2w, vr + hh * a2r, vs + hh * a2s
        a3w, a3r, a3s, _ = _acc(uw + hh * v2w, v3w, ur + hh * v2r, v3r, us + hh * v2s, v3s, e1, p)
        v4w, v4r, v4s = vw + h * a3w, vr + h * a3r, vs + h * a3s
        a4w, a4r, a4s, _ = _acc(uw + h * v3w, v4w, ur + h * v3r, v4r, us + h * v3s, v4s, e2, p)
        uw += h / 6.0 * (vw + 2.0 * v2w + 2.0 * v3w + v4w)
        ur += h / 6.0 * (vr + 2.0 * v2r + 2.0 * v3r + v4r)
        us += h / 6.0 * (vs + 2.0 * v2s + 2.0 * v3s + v4s)
        vw += h / 6.0 * (a1w + 2.0 * a2w + 2.0 * a3w + a4w)
        vr += h / 6.0 * (a1r + 2.0 * a2r + 2.0 * a3r + a4r)
        vs += h / 6.0 * (a1s + 2.0 * a2s + 2.0 * a3s + a4s)
        e0 = e2
        if F > peak:
            peak = F
    return peak


def rhs_factory():
    w = WHEEL
    system = _system(TRACK, WHEEL)
    f = system.rhs_function()
    d0 = system.static_compression

    def rhs(tt, y):
        return f(y, FLAT.deviation(V * tt, w.radius))

    def peak_of(sol, T):
        tt = np.linspace(0, T, 200001)
        y = sol.sol(tt)
        d = d0 + y[2] - y[0] - FLAT.deviation(V * tt, w.radius)
        return (w.hertz_constant * np.maximum(d, 0) ** 1.5).max()

    return rhs, peak_of


def continuous_vs_2dof() -> None:
    """Section 3: the same flat on the continuous track's rational model and on the 2-DOF."""
    track = get_track_preset("mpe2017")
    flat = FreshFlat(0.05, position=0.5)
    T = 1.0
    t_fit = time.perf_counter()
    rational = RationalTrack.fit(track, receptance=None)
    t_fit = time.perf_counter() - t_fit
    twodof = TwoDofTrack.fit(track, 10.0, 500.0)
    rows = []
    for name, model in (("2-DOF (paper, RK4)", twodof), ("continuous (rational, Lawson RK4)", rational)):
        simulate_contact(model, WHEEL, V, 0.001, flat, "envelope")  # compile / load cache
        t_call, ds = best_cpu(lambda: simulate_contact(model, WHEEL, V, T, flat, "envelope"))
        geometry, profile, x0, table, h, n_out, n_sub = _prepare(
            model, WHEEL, V, T, flat, "envelope", None, None, 0.0, None
        )
        if isinstance(model, TwoDofTrack):
            par = _system(model, WHEEL).twodof_record()
            t_loop, _ = best_cpu(lambda: _run_kernel(par, np.zeros(6), table, profile, x0, None, h, n_out, n_sub))
        else:
            system = _system(model, WHEEL)
            t_loop, _ = best_cpu(lambda: _run_linear(system, table, profile, x0, None, h, n_out, n_sub))
        n = (n_out - 1) * n_sub
        rows.append((name, h, n, t_loop, t_call, ds.attrs["peak_contact_force"], ds.attrs["loss_of_contact_duration"]))
        print(
            f"{name:36s}: h = {h * 1e6:.1f} us, {n} steps, loop {t_loop * 1e3:.2f} ms ({t_loop / n * 1e9:.1f} ns/step), "
            f"call {t_call * 1e3:.2f} ms per simulated second; peak {ds.attrs['peak_contact_force'] / 1e3:.1f} kN, "
            f"loss of contact {ds.attrs['loss_of_contact_duration'] * 1e3:.2f} ms"
        )
    print(
        f"rational fit of the track: {t_fit * 1e3:.0f} ms once per track (cached), {rational.n_states} states; "
        f"{rational.fit_report}"
    )
    (_, _, _, l2, c2, _, _), (_, _, _, lc, cc, _, _) = rows
    print(
        f"==> continuous / 2-DOF cost per simulated second: loop {lc / l2:.2f}x, whole call {cc / c2:.2f}x (target <= 3)"
    )


def main() -> None:
    T = 1.0  # six wheel revolutions, six flat impacts
    simulate_contact(TRACK, WHEEL, V, 0.001, FLAT)  # compile / load cache
    ds = simulate_contact(TRACK, WHEEL, V, T, FLAT)
    h = ds.attrs["time_step"]
    ref = simulate_contact(TRACK, WHEEL, V, T, FLAT, time_step=h / 16).attrs["peak_contact_force"]
    err_rv = abs(ds.attrs["peak_contact_force"] - ref) / ref
    target = max(err_rv, 1e-6)
    t_rv, _ = best_of(lambda: simulate_contact(TRACK, WHEEL, V, T, FLAT))
    n_rv = round(T / h)
    print(
        f"railvib RK4: h = {h:.3g} s, {n_rv} steps in {t_rv * 1e3:.2f} ms "
        f"({n_rv / t_rv:.3g} steps/s), peak error {err_rv:.2e} (ref: railvib at h/16)"
    )

    rhs, peak_of = rhs_factory()
    best = None
    # Radau (implicit) needs ~10x DOP853's time here (measured on a 30 ms run); left out to keep
    # the benchmark under a minute.
    for method in ("RK45", "DOP853", "LSODA"):
        for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
            t0 = time.perf_counter()
            sol = solve_ivp(rhs, (0, T), np.zeros(6), method=method, rtol=rtol, atol=rtol * 1e-5, dense_output=True)
            dt = time.perf_counter() - t0
            err = abs(peak_of(sol, T) - ref) / ref
            if err <= target:
                print(
                    f"solve_ivp {method:6s}: rtol {rtol:.0e}, {sol.t.size} steps, {sol.nfev} rhs calls, "
                    f"{dt * 1e3:.1f} ms ({sol.t.size / dt:.3g} steps/s), peak error {err:.2e}"
                )
                if best is None or dt < best[1]:
                    best = (method, dt, rtol)
                break
            if dt > 60:
                break
        else:
            print(f"solve_ivp {method:6s}: did not reach peak error {target:.1e} with rtol >= 1e-10")
    t_rv2, _ = best_of(lambda: simulate_contact(TRACK, WHEEL, V, T, FLAT, output_step=1e-4))
    prep1 = _prepare(TRACK, WHEEL, V, T, FLAT, "radial", None, None, 0.0, None)
    _, prof1, x01, tab1, h1, no1, ns1 = prep1
    par1 = _system(TRACK, WHEEL).twodof_record()
    t_loop1, _ = best_of(lambda: _run_kernel(par1, np.zeros(6), tab1, prof1, x01, None, h1, no1, ns1))
    print(f"railvib with output_step 1e-4: {t_rv2 * 1e3:.2f} ms; its loop alone {t_loop1 * 1e3:.2f} ms")
    if best:
        print(
            f"==> loop alone {best[1] / t_loop1:.0f}x, call with output_step 1e-4 {best[1] / t_rv2:.0f}x faster than {best[0]}"
        )
        print(
            f"==> railvib is {best[1] / t_rv:.0f}x faster than the best solve_ivp ({best[0]}, rtol {best[2]:.0e}) "
            f"at equal peak-force accuracy (whole call, {T * 1e3:g} ms run)"
        )

    # railvib's adaptive Dormand-Prince 5(4): the loosest rtol that meets the same target
    simulate_contact(TRACK, WHEEL, V, 0.001, FLAT, integrator="adaptive")  # compile / load cache
    for rtol in (1e-6, 5e-7, 2e-7, 1e-7, 5e-8, 2e-8, 1e-8, 5e-9, 2e-9, 1e-9):
        da = simulate_contact(TRACK, WHEEL, V, T, FLAT, integrator="adaptive", rtol=rtol)
        err_ad = abs(da.attrs["peak_contact_force"] - ref) / ref
        if err_ad <= target:
            break
    t_ad, _ = best_of(lambda: simulate_contact(TRACK, WHEEL, V, T, FLAT, integrator="adaptive", rtol=rtol))
    t_ad2, _ = best_of(
        lambda: simulate_contact(TRACK, WHEEL, V, T, FLAT, integrator="adaptive", rtol=rtol, output_step=1e-4)
    )
    print(
        f"railvib adaptive (DOPRI5): rtol {rtol:.0e}, {da.attrs['n_steps']} steps + {da.attrs['n_rejected']} "
        f"rejected in {t_ad * 1e3:.2f} ms (same {da.sizes['time']}-sample grid as RK4; "
        f"{t_ad2 * 1e3:.2f} ms with output_step 1e-4), peak error {err_ad:.2e}"
    )
    if best:
        print(
            f"==> railvib adaptive is {best[1] / t_ad:.0f}x faster than {best[0]} at equal peak-force accuracy "
            f"(whole call; {best[1] / t_ad2:.0f}x with output_step 1e-4); "
            f"{t_rv / t_ad:.2f}x railvib RK4's call ({t_rv2 / t_ad2:.2f}x with output_step 1e-4)"
        )

    # plain compiled loop at the same step over a long run
    T2 = 5.0
    prep = _prepare(TRACK, WHEEL, V, T2, FLAT, "radial", h, None, 0.0, 1e-3)
    _, profile, x0, table, h2, n_out, n_sub = prep
    params = _system(TRACK, WHEEL).twodof_record()
    n = (n_out - 1) * n_sub
    # the plain loops' own parameter vector: m_w, k_w, c_w, m_r, k_r, c_r, m_s, k_s, c_s, K_H, δ0, P
    w, tr = WHEEL, TRACK
    p = np.array(
        [w.mass, w.suspension_stiffness, w.suspension_damping, tr.rail_mass, tr.pad_stiffness, tr.pad_damping]
        + [tr.sleeper_mass, tr.ballast_stiffness, tr.ballast_damping]
        + [params.hertz_constant, params.static_compression, params.static_force]
    )
    depth = FLAT.depth_for(WHEEL.radius)
    plain_rk4(p, 10, h2, V, 0.1, 0.05, depth, WHEEL.radius)
    plain_rk4_scalar(p, 10, h2, V, 0.1, 0.05, depth, WHEEL.radius)
    t_arr, peak_arr = best_of(lambda: plain_rk4(p, n, h2, V, 0.1, 0.05, depth, WHEEL.radius))
    t_plain, peak_plain = best_of(lambda: plain_rk4_scalar(p, n, h2, V, 0.1, 0.05, depth, WHEEL.radius))
    assert abs(peak_plain / peak_arr - 1) < 1e-12
    print(f"plain numba RK4, 6-vector temporaries: {t_arr / n * 1e9:.1f} ns/step")
    t_loop, _ = best_of(lambda: _run_kernel(params, np.zeros(6), table, profile, x0, None, h2, n_out, n_sub))
    t_call, _ = best_of(lambda: simulate_contact(TRACK, WHEEL, V, T2, FLAT, time_step=h2, output_step=1e-3))
    print(f"plain numba RK4, scalars: {n} steps in {t_plain * 1e3:.1f} ms = {t_plain / n * 1e9:.1f} ns/step")
    print(
        f"railvib loop   : {n} steps in {t_loop * 1e3:.1f} ms = {t_loop / n * 1e9:.1f} ns/step "
        f"(ratio to plain {t_loop / t_plain:.2f})"
    )
    print(
        f"railvib call   : {t_call * 1e3:.1f} ms = {t_call / n * 1e9:.1f} ns/step incl. table and Dataset "
        f"(ratio to plain {t_call / t_plain:.2f})"
    )


if __name__ == "__main__":
    if "--continuous" not in sys.argv:
        main()
    continuous_vs_2dof()
