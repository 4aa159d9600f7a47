"""contact_forces (a passage's per-wheel run) is simulate_contact's run without its Dataset: the
same force and contact position bit for bit on every loop (continuous track whose loop then
writes no state outputs, 2-DOF RK4, adaptive DOPRI5), with rail roughness and a speed ramp."""

import numpy as np
import pytest

from railvib.interaction import simulate_contact
from railvib.interaction.simulate import contact_forces
from railvib.irregularity import FreshFlat, RailRoughness
from railvib.track import TwoDofTrack, get_track_preset
from railvib.vehicle import manchester_benchmark

WHEEL = manchester_benchmark().wheel()
TRACK = get_track_preset("mpe2017")
RAMP = (np.array([0.0, 0.05, 0.12]), np.array([18.0, 27.0, 24.0]))  # speed [m/s] at times [s]
ROUGH = RailRoughness.random(-0.5, 5.0, [0.05, 0.1, 0.2], [0.0, 2.0, 4.0], seed=3)


@pytest.mark.parametrize(
    ("track", "kw"),
    [
        (TRACK, {"output_step": 5e-5}),  # the continuous track's rational fit, envelope geometry
        (TRACK, {"output_step": 1e-4, "contact_filter": False, "contact_geometry": "radial"}),
        (TwoDofTrack.fit(TRACK), {"output_step": 1e-4}),
        (TwoDofTrack.fit(TRACK), {"integrator": "adaptive"}),
    ],
    ids=["continuous", "continuous-radial-unfiltered", "2dof-rk4", "2dof-adaptive"],
)
def test_force_and_position_are_those_of_simulate_contact_bit_for_bit(track, kw):
    kw = dict(kw)
    geometry = kw.pop("contact_geometry", None)
    args = (track, WHEEL, RAMP, 0.12, FreshFlat(0.04, 0.2), geometry)
    kw.update(rail_roughness=ROUGH, start_position=0.1)
    run = contact_forces(*args, **kw)
    ref = simulate_contact(*args, **kw)
    for name in ("time", "contact_force", "contact_position"):
        value = getattr(run, name)
        assert value.base is None and value.flags.c_contiguous  # owned, not a view of the loop's block
        assert np.array_equal(value, ref[name].values), name
    for name in ("time_step", "lost_contact", "loss_of_contact_duration", "peak_contact_force"):
        assert getattr(run, name) == ref.attrs[name], name
    # the physics the comparison stands on: the flat unloads and then strikes the rail
    assert run.contact_force.min() < 0.9 * WHEEL.static_load < 1.1 * WHEEL.static_load < run.peak_contact_force


def test_bad_inputs_are_rejected_as_by_simulate_contact():
    from railvib._validation import RailvibInputError

    with pytest.raises(RailvibInputError, match="rtol"):
        contact_forces(TRACK, WHEEL, 20.0, 0.05, rtol=1e-6)
