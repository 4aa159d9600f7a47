"""Every variable of every result railvib produces is in the result schema, with its units and
long name: contact runs, rail responses, passages and their truth, records (simulated and
imported), sweep stores and receptance tables."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from railvib.results import KINDS, UNITS_PER_CHANNEL, VARIABLES, build_dataset, schema_problems

DATA = Path(__file__).resolve().parents[1] / "data"

# UDUNITS products of SI symbols with integer powers ("m s-2", "m N-1", "1")
_UNIT = re.compile(r"^(1|([a-zA-Z]+(-?\d+)?)( [a-zA-Z]+(-?\d+)?)*)$")


def _follows(ds, kind):
    problems = schema_problems(ds, kind)
    assert not problems, "\n".join(problems)


# --------------------------------------------------------------------------- the table itself
def test_every_schema_variable_has_udunits_units_a_long_name_and_a_kind():
    for name, var in VARIABLES.items():
        assert var.name == name
        assert var.long_name and var.long_name.strip() == var.long_name
        if name in UNITS_PER_CHANNEL:
            assert var.units is None and "channel" in var.long_name
        else:
            assert var.units is not None and _UNIT.match(var.units), (name, var.units)
        assert var.dims and set(var.dims) <= set(KINDS), name


def test_one_long_name_per_quantity():
    names = [v.long_name for v in VARIABLES.values()]
    assert len(set(names)) == len(names)


def test_a_builder_refuses_a_name_outside_the_schema():
    with pytest.raises(KeyError, match="not in the result schema"):
        build_dataset("passage", {"displacement": np.zeros((1, 3))}, {})
    with pytest.raises(KeyError, match="not a variable of a record"):
        build_dataset("record", {"contact_force": np.zeros((1, 3))}, {})


def test_the_check_reports_a_wrong_unit_and_a_missing_long_name():
    ds = build_dataset("contact", {"contact_force": np.zeros(3)}, {"time": np.arange(3.0)})
    ds["contact_force"].attrs["units"] = "kN"
    del ds["time"].attrs["long_name"]
    problems = schema_problems(ds, "contact")
    assert any("contact_force: units 'kN'" in p for p in problems)
    assert any(p.startswith("time: long_name") for p in problems)


# --------------------------------------------------------------------------- produced results
@pytest.fixture(scope="module")
def track():
    from railvib.track import get_track_preset

    return get_track_preset("mpe2017")


def test_contact_runs(track):
    from railvib.interaction import simulate_contact, simulate_contacts
    from railvib.irregularity import FreshFlat, RailRoughness
    from railvib.track import TwoDofTrack
    from railvib.vehicle import get_vehicle_preset

    wheel = get_vehicle_preset("manchester").wheel()
    two_dof = TwoDofTrack.fit(track)
    flat = FreshFlat(0.03, 0.2)
    x = np.arange(0.0, 5.0, 0.01)
    rough = RailRoughness.from_samples(x, 1e-6 * np.sin(2 * np.pi * x / 0.3))
    _follows(simulate_contact(two_dof, wheel, 20.0, 0.05, flat, rail_roughness=rough), "contact")
    _follows(simulate_contact(two_dof, wheel, 20.0, 0.05, flat, integrator="adaptive", rtol=1e-6), "contact")
    _follows(simulate_contacts(two_dof, wheel, 20.0, 0.05, [None, flat], start_positions=[0.0, 3.0]), "contacts")


def test_continuous_track_contact_run(track):
    from railvib.interaction import simulate_contact
    from railvib.irregularity import FreshFlat
    from railvib.vehicle import get_vehicle_preset

    wheel = get_vehicle_preset("manchester").wheel()
    _follows(simulate_contact(track, wheel, 20.0, 0.02, FreshFlat(0.03, 0.2)), "contact")


def test_rail_response(track):
    from railvib.response import rail_response

    t = np.arange(400) / 2000.0
    ds = rail_response(track, t, np.full(t.size, 8e4), -2.0 + 20.0 * t, [0.0, 1.0])
    assert set(ds.data_vars) == {"rail_displacement", "rail_velocity", "rail_acceleration"}
    _follows(ds, "response")


@pytest.fixture(scope="module")
def passage(track):
    from railvib.irregularity import FreshFlat
    from railvib.passage import QUANTITIES, SamplingOptions, Train, simulate_passage
    from railvib.vehicle import get_vehicle_preset

    train = Train((get_vehicle_preset("manchester"),), {2: (FreshFlat(0.04, 0.3),)})
    return simulate_passage(
        track, train, 80 / 3.6, [5.0, 6.0], quantities=QUANTITIES, sampling=SamplingOptions(output_step=5e-4)
    )


def test_passage_and_its_truth(passage):
    from railvib.passage.truth import passage_truth

    assert {"rail_displacement", "rail_web_shear_strain", "sleeper_acceleration", "impact_time"} <= set(passage)
    assert (passage["web_bridge_spacing"].values > 0).all()
    _follows(passage, "passage")
    _follows(passage_truth(passage), "passage")


def test_simulated_record(passage):
    from railvib.sensors import Acquisition, AxleCounter, Sensor, measure

    sensors = [
        Sensor("A1", "accelerometer", 5.0),
        Sensor("SG1", "strain_bridge", 6.0),
        Sensor("D1", "displacement", 5.0),
        AxleCounter("AC", 4.0),
    ]
    rec = measure(passage, sensors, Acquisition(sample_rate=1000.0))
    assert "axle_counter_time" in rec
    _follows(rec, "record")


def test_per_axle_windows(passage):
    from railvib.sensors import Acquisition, AxleCounter, Sensor, axle_windows, measure

    sensors = [Sensor("SG1", "strain_bridge", 5.0), Sensor("SG2", "strain_bridge", 6.0), AxleCounter("AC", 4.0)]
    rec = measure(passage, sensors, Acquisition(sample_rate=1000.0))
    ds = axle_windows(rec).to_dataset()
    assert ds.sizes["axle"] == 4  # the coach's four axles
    _follows(ds, "windows")


def test_synthetic_detection_record(passage):
    from railvib.detection.synthetic import passage_record

    rec, _ = passage_record(passage, counter_position=4.0)
    assert "axle_counter_time" in rec
    _follows(rec, "record")


def test_imported_record(tmp_path):
    from railvib.io.importer import import_record

    t = np.arange(200) / 1000.0
    data = tmp_path / "m.csv"
    data.write_text("t,a\n" + "\n".join(f"{float(x)!r},{float(np.sin(40 * x))!r}" for x in t) + "\n")
    desc = {
        "time_column": "t",
        "source": "test",
        "channels": [{"name": "A", "column": "a", "position": 1.0, "quantity": "rail_acceleration", "units": "m/s2"}],
        "axle_counter": {"position": 0.0, "times": [0.01]},
    }
    import tomli_w

    path = tmp_path / "desc.toml"
    path.write_text(tomli_w.dumps(desc))
    _follows(import_record(data, path), "record")


def test_sweep_store(tmp_path):
    import dataclasses

    import xarray as xr

    from railvib.datasets import load_sweep, run_sweep

    full = load_sweep(DATA / "tiny_sweep.toml")
    sweep = dataclasses.replace(full, cases=full.cases[:1])  # one case is enough for the layout
    path = tmp_path / "s.zarr"
    run_sweep(sweep, path, workers=0)
    _follows(xr.open_zarr(path, consolidated=False), "sweep")


def test_receptance_table(tmp_path):
    from railvib.cli import main
    from railvib.io import read_dataset

    out = tmp_path / "r.nc"
    with pytest.raises(SystemExit) as info:
        main(["receptance", "--no-plot", "--out", str(out)])
    assert info.value.code in (0, None)
    _follows(read_dataset(out), "receptance")
