"""Memory-lean passage assembly: the per-wheel results own their (time,) arrays instead of
viewing simulate_contact's whole output block, the assembled forces are those of the
interaction runs, and a random rail roughness's generation time is reported."""

from __future__ import annotations

import numpy as np
import pytest

import railvib
from railvib.interaction import simulate_contact
from railvib.irregularity import FreshFlat, RailRoughness
from railvib.passage import ModelOptions, SamplingOptions, Train, simulate_passage
from railvib.passage.interactions import WheelJob, _run_wheel
from railvib.passage.train import SingleAxle
from railvib.vehicle import manchester_benchmark

TRACK = railvib.get_track_preset("mpe2017")
DT = 5e-4


@pytest.fixture(scope="module")
def track2dof():
    return railvib.TwoDofTrack.fit(TRACK, 10.0, 500.0)


def test_run_wheel_returns_owned_arrays_equal_to_simulate_contact(track2dof):
    wheel = manchester_benchmark().wheel()
    flat = FreshFlat(0.04, 0.3)
    job = WheelJob(track2dof, wheel, 20.0, 0.3, flat, "radial", None, None, -3.0, DT, True)
    r = _run_wheel(job)
    ref = simulate_contact(track2dof, wheel, 20.0, 0.3, flat, "radial", start_position=-3.0, output_step=DT)
    for key in ("time", "contact_force", "contact_position"):
        assert r[key].base is None and r[key].flags.c_contiguous  # no view of a larger block
        np.testing.assert_array_equal(r[key], ref[key].values)
    assert r["peak_contact_force"] == ref.attrs["peak_contact_force"]


def test_passage_forces_are_the_wheels_runs_and_roughness_time_is_reported(track2dof):
    wheel = manchester_benchmark().wheel()
    train = Train((SingleAxle(wheel, 2.0),) * 2, {1: (FreshFlat(0.03, 0.4),)})
    rough = RailRoughness.random(-12.0, 30.0, [0.05, 0.1, 0.2], [0.0, 2.0, 4.0], seed=1)
    ds = simulate_passage(
        TRACK,
        train,
        20.0,
        [0.0],
        rail_roughness=rough,
        quantities=("displacement",),
        model=ModelOptions(track2dof=track2dof),
        sampling=SamplingOptions(output_step=DT, lead_in=3.0, lead_out=3.0),
    )
    assert ds.attrs["rail_roughness_seconds"] == rough.build_seconds >= 0.0
    assert int(ds["integrated"].sum()) == 2
    dur = float(ds["time"][-1])
    for j in range(2):
        x0 = float(ds["initial_position"][j])
        irr = train.wheels()[j].irregularities
        ref = simulate_contact(
            track2dof,
            wheel,
            20.0,
            dur,
            irr[0] if irr else None,
            "radial",
            rail_roughness=rough,
            start_position=x0,
            output_step=DT,
        )
        np.testing.assert_array_equal(ds["contact_force"].values[j], ref["contact_force"].values)
        np.testing.assert_array_equal(ds["contact_position"].values[j], ref["contact_position"].values)
