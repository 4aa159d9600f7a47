"""Benchmark: detecting the flats of an 8-coach passage (32 axles) from its record.

The record: 8 Manchester coaches at 100 km/h over mpe2017 with rail roughness, two flats,
the benchmark layout of railvib.detection.benchmark (six accelerometers, two displacement
transducers, an axle counter), 5 kHz, written through the record chain of ``railvib run --record``. Timed, once the sizing table exists (it is built and
cached before the timing):

  A. detect(record) — axles, speed, features, explaining away, decision and sizing;
  B. the baseline: reading nothing, one zero-phase band-pass + Hilbert envelope of the impact
     channels (the least any impact detector does), to show what the rest costs.

Each is run --repeat times (5) and the fastest is reported; peak resident memory of the run.

Run:  python benchmarks/detection.py
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()

    import railvib
    from railvib.detection import detect, impact_envelope
    from railvib.detection.benchmark import BenchmarkConfig, make_cases, simulate_case

    case = make_cases(BenchmarkConfig("calibration", 1, 7))[0]
    case = {**case, "n_coaches": 8, "speed": 100 / 3.6, "flat_axle": 13, "flat_length": 0.04, "flat_kind": "fresh_flat"}
    t0 = time.perf_counter()
    rec, truth = simulate_case(case)
    t_sim = time.perf_counter() - t0
    print(
        f"record: {rec.sizes['channel']} channels x {rec.sizes['time']} samples "
        f"({rec.sizes['time'] / rec.attrs['sample_rate']:.1f} s), simulated in {t_sim:.1f} s"
    )
    track = railvib.get_track_preset("mpe2017")
    detect(rec, track=track)  # builds / loads the sizing table
    ta, tb = [], []
    acc = np.asarray(rec.channel_quantity.values) == "rail_acceleration"
    sig = rec.signal.values[acc]
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r = detect(rec, track=track)
        ta.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        impact_envelope(sig, float(rec.attrs["sample_rate"]))
        tb.append(time.perf_counter() - t0)
    print(
        f"flat axles found {r.flat_axles()} (true {truth['flat_axles']}), "
        f"lengths {[round(float(r.flat_length[a - 1]) * 1e3, 1) for a in r.flat_axles()]} mm "
        f"(true {[round(x * 1e3, 1) for x in truth['flat_length']]})"
    )
    print(
        f"A. detect: {min(ta) * 1e3:.0f} ms   B. envelope baseline: {min(tb) * 1e3:.0f} ms   "
        f"ratio A/B = {min(ta) / min(tb):.1f}"
    )
    print(
        f"peak resident memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB; "
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    )


if __name__ == "__main__":
    main()
