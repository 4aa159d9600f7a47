"""Benchmark: an 8-coach train passing 3 sensors at 100 km/h, 10 kHz record.

8 Manchester-benchmark coaches = 32 axles. railvib models one rail (per-rail convention), so the
passage has 32 wheels on the modelled rail; the other rail's 32 wheels are an independent
passage of the same size (no coupling between the rails in the paper's model), so "64 wheels"
costs twice the per-rail figures below (measured too: `both rails`).

Cases, all measured in this run:
  A. 4 wheels with flats, the other 28 smooth on a smooth rail (skipped: static load, exact);
  B. every wheel integrated (rail roughness: no wheel can be skipped), threads (default);
  C. as B, serial interaction loop — the baseline for the thread-pool speed-up;
  D. as A without the smooth-wheel skip (all 32 integrated, threads);
  E. as B on a process pool (fork) instead of threads.
Interaction and response times are reported separately; each case is run --repeat times (3)
and the fastest run is reported, as the 2 cores are shared.

Also measured: F. the random rail roughness of case B (chirp-z transform, as
RailRoughness.random does it) against the direct sum of its cosines (the former method, the
baseline); G. write_dataset of case A's result, zlib-compressed (default) against uncompressed;
and the peak resident memory of the whole run.

The interaction track is the default profile's (the continuous track's rational fit to 5 kHz,
envelope geometry); ``--profile paper`` runs the paper's 2-DOF track (radial geometry) instead.

Run:  python benchmarks/passage.py [--quick] [--profile paper]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

PROFILE = "default"


def build(n_coaches: int, rough: bool):
    import railvib
    from railvib.irregularity import FreshFlat
    from railvib.passage import Train
    from railvib.vehicle import manchester_benchmark

    coach = manchester_benchmark()
    flats = {
        1: (FreshFlat(0.05, 0.3),),
        9: (FreshFlat(0.03, 1.0),),
        18: (FreshFlat(0.04, 2.0),),
        4 * n_coaches - 3: (FreshFlat(0.06, 0.1),),
    }
    flats = {k: v for k, v in flats.items() if k < 4 * n_coaches}
    train = Train((coach,) * n_coaches, flats)
    track = railvib.get_track_preset("mpe2017")
    return track, train


def best_of(repeat, *args, **kwargs):
    """Run ``repeat`` times; keep the run with the smallest wall time (the machine is shared)."""
    best = None
    for _ in range(repeat):
        ds, wall = run(*args, **kwargs)
        if best is None or wall < best[1]:
            best = (ds, wall)
    return best


def run(track, train, roughness_levels, *, parallel, skip, output_step, sensors, speed):
    from railvib.interaction.simulate import interaction_track
    from railvib.irregularity import RailRoughness
    from railvib.passage import (
        ExecutionOptions,
        ModelOptions,
        SamplingOptions,
        plan_passage,
        simulate_passage,
    )

    t2, prof = interaction_track(track, PROFILE)
    rough = None
    if roughness_levels is not None:
        plan = plan_passage(
            track,
            train,
            speed,
            sensors,
            track2dof=t2,
            sampling=SamplingOptions(output_step=output_step),
            integrate_all=True,
        )
        start = plan.start_position - train.wheelbase - 1.0
        length = speed * plan.duration + train.wheelbase + 2.0
        rough = RailRoughness.random(start, length, [0.05, 0.08, 0.125, 0.2, 0.315, 0.5], roughness_levels, seed=1)
    t = time.perf_counter()
    ds = simulate_passage(
        track,
        train,
        speed,
        sensors,
        rail_roughness=rough,
        model=ModelOptions(track2dof=t2, profile=prof),
        sampling=SamplingOptions(output_step=output_step),
        execution=ExecutionOptions(parallel=parallel, skip_smooth=skip),
    )
    wall = time.perf_counter() - t
    return ds, wall


def report(label, ds, wall):
    a = ds.attrs
    print(
        f"{label:<44s} wall {wall:6.2f} s | interaction {a['interaction_seconds']:6.2f} s "
        f"({int(ds['integrated'].sum()):2d} wheels integrated, per-wheel times sum {a['interaction_wheel_seconds_sum']:6.2f} s) | "
        f"response {a['response_seconds']:6.2f} s | {ds.sizes['time']} samples"
    )


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="2 coaches instead of 8 (smoke test)")
    p.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest is reported (default 3)")
    p.add_argument(
        "--profile",
        choices=("default", "paper"),
        default="default",
        help="model profile of the interaction (default: the continuous track)",
    )
    args = p.parse_args(argv)
    global PROFILE
    PROFILE = args.profile
    n = 2 if args.quick else 8
    speed, sensors, dt = 100 / 3.6, np.array([0.0, 2.5, 5.0]), 1e-4
    track, train = build(n, rough=False)
    print(
        f"railvib passage benchmark: {n} coaches, {train.n_wheels} wheels on the modelled rail, "
        f"3 sensors, 100 km/h, {1 / dt:.0f} Hz record, {os.cpu_count()} cores"
    )
    # warm-up (not timed): numba compile or cache load of both code paths (with and without
    # rail roughness) and the response kernel at this sample rate
    levels = [-6.0, -4.0, -2.0, 0.0, 2.0, 2.0]
    wtrack, wtrain = build(1, rough=False)
    for lv in (None, levels):
        run(wtrack, wtrain, lv, parallel="serial", skip=True, output_step=dt, sensors=sensors, speed=speed)
    ds_a, w_a = best_of(
        args.repeat, track, train, None, parallel="threads", skip=True, output_step=dt, sensors=sensors, speed=speed
    )
    report("A  4 flats, smooth wheels skipped", ds_a, w_a)
    ds_d, w_d = best_of(
        args.repeat, track, train, None, parallel="threads", skip=False, output_step=dt, sensors=sensors, speed=speed
    )
    report("D  4 flats, all wheels integrated (threads)", ds_d, w_d)
    ds_b, w_b = best_of(
        args.repeat, track, train, levels, parallel="threads", skip=True, output_step=dt, sensors=sensors, speed=speed
    )
    report("B  rough rail, all integrated (threads)", ds_b, w_b)
    ds_c, w_c = best_of(
        args.repeat, track, train, levels, parallel="serial", skip=True, output_step=dt, sensors=sensors, speed=speed
    )
    report("C  rough rail, all integrated (serial)", ds_c, w_c)
    ds_e, w_e = best_of(
        args.repeat, track, train, levels, parallel="processes", skip=True, output_step=dt, sensors=sensors, speed=speed
    )
    report("E  rough rail, all integrated (processes)", ds_e, w_e)
    rough_vs_direct(track, train, levels, speed=speed, sensors=sensors, output_step=dt)
    compression(ds_a)
    same = np.array_equal(ds_b["contact_force"].values, ds_c["contact_force"].values)
    print(
        f"threads vs serial interaction: {ds_c.attrs['interaction_seconds'] / ds_b.attrs['interaction_seconds']:.2f}x "
        f"faster (identical forces: {same})"
    )
    print(
        f"processes vs serial interaction: {ds_c.attrs['interaction_seconds'] / ds_e.attrs['interaction_seconds']:.2f}x "
        f"(identical forces: {np.array_equal(ds_e['contact_force'].values, ds_c['contact_force'].values)})"
    )
    print(
        f"smooth-wheel skip vs integrating all: {w_d / w_a:.2f}x faster wall "
        f"(max force difference {np.abs(ds_a['contact_force'].values - ds_d['contact_force'].values).max():.2e} N)"
    )
    print(
        f"both rails (64 wheels; the rails are uncoupled, so two independent per-rail passages), estimated as "
        f"2 x per-rail wall: case A {2 * w_a:.2f} s, case B {2 * w_b:.2f} s"
    )
    wide_band(track, train, speed=speed, sensors=sensors, repeat=args.repeat)
    import resource

    print(f"peak resident memory of this run: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    return 0


def wide_band(track, train, *, speed, sensors, repeat, fs=25_600.0, band=5_000.0):
    """H. Case A with a 5 kHz band at 25.6 kHz: causal (viscous) track, linear-phase band limit.

    The kernel is built first (timed, peak traced memory), then the passage is run ``repeat``
    times with it in the process cache (the budget: <= 5 s once the kernel exists).
    """
    import tempfile
    import tracemalloc

    from railvib.response import track_kernel

    os.environ["RAILVIB_CACHE_DIR"] = tempfile.mkdtemp(prefix="railvib-bench-")  # an empty disk cache
    track_kernel.cache_clear()
    tracemalloc.start()
    t0, c0 = time.perf_counter(), time.process_time()
    k = track_kernel(track, fs, "viscous", max_frequency=band, band_limit="linear_phase")  # built and stored
    build, cpu = time.perf_counter() - t0, time.process_time() - c0
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    track_kernel.cache_clear()
    t0 = time.perf_counter()
    track_kernel(track, fs, "viscous", max_frequency=band, band_limit="linear_phase")  # what the next process does
    load = time.perf_counter() - t0
    print(
        f"H  kernel 5 kHz band at {fs / 1e3:g} kHz (viscous, linear phase): build {build:.2f} s wall, {cpu:.2f} s CPU, "
        f"peak traced memory {peak / 1e6:.0f} MB, rank {k.rank}, extent +-{k.x_extent:.1f} m, window {k.n_causal / fs * 1e3:.0f} ms; "
        f"read from the disk cache by a new process: {load:.3f} s"
    )
    from railvib.passage import ModelOptions, ResponseOptions, SamplingOptions, simulate_passage
    from railvib.track import TwoDofTrack

    best = None
    for _ in range(repeat):
        t = time.perf_counter()
        ds = simulate_passage(
            track,
            train,
            speed,
            sensors,
            model=ModelOptions(track2dof=TwoDofTrack.fit(track, 10.0, 500.0), damping="viscous"),
            response=ResponseOptions(band_limit="linear_phase", max_frequency=band),
            sampling=SamplingOptions(output_step=1.0 / fs),
        )
        wall = time.perf_counter() - t
        if best is None or wall < best[1]:
            best = (ds, wall)
    report("H  4 flats, 5 kHz band, 25.6 kHz record", *best)


def rough_vs_direct(track, train, levels, *, speed, sensors, output_step):
    """F. The case-B rail roughness: chirp-z transform vs the direct sum of cosines (baseline)."""
    import math

    from railvib.irregularity import RailRoughness, one_third_octave_harmonics
    from railvib.passage import SamplingOptions, plan_passage

    lam = [0.05, 0.08, 0.125, 0.2, 0.315, 0.5]
    plan = plan_passage(
        track, train, speed, sensors, sampling=SamplingOptions(output_step=output_step), integrate_all=True
    )
    start = plan.start_position - train.wheelbase - 1.0
    length = speed * plan.duration + train.wheelbase + 2.0
    t = time.perf_counter()
    rough = RailRoughness.random(start, length, lam, levels, seed=1)
    fast = time.perf_counter() - t
    n, a, p = one_third_octave_harmonics(np.array(lam), levels, length, 1)
    x = rough.spacing * np.arange(rough.heights.size)
    k = 2.0 * math.pi * n / length
    t = time.perf_counter()
    direct = np.concatenate([np.cos(np.outer(x[i : i + 2048], k) + p) @ a for i in range(0, x.size, 2048)])
    slow = time.perf_counter() - t
    err = np.abs(direct - rough.heights).max() / np.abs(direct).max()
    print(
        f"F  rail roughness {length:.0f} m, {x.size} points, {n.size} harmonics: chirp-z {fast:.3f} s, "
        f"direct sum {slow:.2f} s -> {slow / fast:.0f}x faster (max difference {err:.1e} of the peak)"
    )


def compression(ds):
    """G. write_dataset compressed (zlib 4 + shuffle, default) vs uncompressed, same values."""
    import tempfile
    from pathlib import Path

    from railvib.io import read_dataset, write_dataset

    with tempfile.TemporaryDirectory() as tmp:
        out = {}
        for level in (0, 4):
            path = Path(tmp) / f"c{level}.nc"
            t = time.perf_counter()
            write_dataset(ds, path, complevel=level)
            out[level] = (time.perf_counter() - t, path.stat().st_size)
        same = np.array_equal(
            read_dataset(Path(tmp) / "c0.nc")["contact_force"].values,
            read_dataset(Path(tmp) / "c4.nc")["contact_force"].values,
        )
    (t0, s0), (t4, s4) = out[0], out[4]
    print(
        f"G  case A result file: uncompressed {s0 / 1e6:.1f} MB in {t0:.2f} s, zlib 4 + shuffle "
        f"{s4 / 1e6:.1f} MB in {t4:.2f} s -> {s0 / s4:.1f}x smaller (identical values: {same})"
    )


if __name__ == "__main__":
    sys.exit(main())
