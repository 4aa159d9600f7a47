"""Labelled records from railvib's own passages, for the detector's tests.

``passage_record`` turns a passage Dataset (:func:`railvib.passage.simulate_passage`) into the
record layout (docs/records.md) with white noise of a given density only — no sensor response,
range or ADC, unlike :func:`railvib.sensors.measure`, which the benchmark and ``railvib run
--record`` use — and an axle counter with timing jitter, and returns the ground truth
separately. The detector never sees anything but the record.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from railvib.results import VARIABLES, record_dataset, variable_attrs

__all__ = ["passage_record", "RECORD_QUANTITY"]

#: The passage's rail signals a record of this module holds (a passage names them as records do).
RECORD_QUANTITY = ("rail_displacement", "rail_velocity", "rail_acceleration")


def passage_record(
    ds, noise_density=None, seed: int = 0, counter_position: float | None = None, counter_jitter: float = 1e-4
):
    """A record (no ground truth) and its truth table from a simulated passage.

    Parameters
    ----------
    ds : xarray.Dataset
        A passage Dataset.
    noise_density : dict, optional
        Quantity -> one-sided white-noise density [units/√Hz]; the noise standard deviation
        is ``density·√(fs/2)``.
    seed : int
        Noise and jitter seed.
    counter_position : float, optional
        Axle counter position [m]; no counter when omitted.
    counter_jitter : float
        Standard deviation of the counter's timing error [s].

    Returns
    -------
    record : xarray.Dataset
    truth : dict
        ``flat_axles`` (1-based), ``flat_length`` [m], ``flat_kind``, ``speed`` [m/s],
        ``static_load`` [N] per axle.
    """
    rng = np.random.default_rng(seed)
    t = ds["time"].values
    fs = float(f"{1.0 / float(t[1] - t[0]):.9g}")  # the nominal rate, not its float round-off
    chans, pos, qty, units, names = [], [], [], [], []
    for q in RECORD_QUANTITY:
        if q not in ds:
            continue
        for s, name in enumerate(ds["sensor"].values):
            x = np.array(ds[q].values[s], dtype=float)
            dens = (noise_density or {}).get(q, 0.0)
            if dens:
                x = x + rng.normal(0.0, dens * np.sqrt(fs / 2.0), x.size)
            chans.append(x)
            pos.append(float(ds["sensor_position"].values[s]))
            qty.append(q)
            units.append(VARIABLES[q].units)
            names.append(f"{name}_{q.split('_')[-1][:4]}")
    rec = record_dataset(
        {
            "signal": np.stack(chans),
            "channel_position": np.array(pos),
            "channel_quantity": np.array(qty, dtype=str),
            "channel_units": np.array(units, dtype=str),
        },
        {"time": t - t[0], "channel": np.array(names, dtype=str)},
        {"sample_rate": fs},
    )
    if counter_position is not None:
        x = ds["contact_position"].values  # (wheel, time)
        times = np.array([np.interp(counter_position, x[j], t) for j in range(x.shape[0])])
        times = times + rng.normal(0.0, counter_jitter, times.size)
        rec["axle_counter_time"] = xr.Variable(
            "axle_event", times, {**variable_attrs("axle_counter_time"), "position": float(counter_position)}
        )
    truth = {
        "flat_axles": [int(w) for w in np.atleast_1d(ds["flat_wheel"].values)] if "flat_wheel" in ds else [],
        "flat_length": [float(v) for v in np.atleast_1d(ds["flat_length"].values)] if "flat_length" in ds else [],
        "flat_kind": [str(v) for v in np.atleast_1d(ds["flat_kind"].values)] if "flat_kind" in ds else [],
        "speed": float(np.mean(ds["speed"].values)),
        "static_load": np.array(ds["static_load"].values, dtype=float),
    }
    return rec, truth
