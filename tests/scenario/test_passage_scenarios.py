"""Scenario files of train passages: schema, cross-checks, round trips through TOML and NetCDF."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from railvib._validation import RailvibInputError
from railvib.scenario.passage import (
    PassageScenario,
    demo_scenario,
    load_scenario,
    parse_scenario,
    run_scenario,
    scenario_from_toml,
    scenario_to_toml,
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

SMALL = (Path(__file__).parents[1] / "data" / "small_scenario.toml").read_text(encoding="utf-8")


def test_demo_scenario_round_trips_through_its_toml_text():
    sc = demo_scenario()
    text = scenario_to_toml(sc)
    assert scenario_from_toml(text) == sc
    assert PassageScenario.model_validate(tomllib.loads(text)) == sc


def test_scenario_edge_units_become_si():
    sc = parse_scenario(tomllib.loads(SMALL))
    assert sc.speed.build() == pytest.approx(100.0 / 3.6)
    _, train = sc.check()
    (flat,) = train.wheels()[1].irregularities
    assert flat.length == pytest.approx(0.040) and flat.position == pytest.approx(0.3)
    prof = parse_scenario({**tomllib.loads(SMALL), "speed": {"time": [0.0, 1.0], "speed_kmh": [36.0, 72.0]}})
    t, v = prof.speed.build()
    np.testing.assert_allclose(v, [10.0, 20.0])


def test_scenario_round_trips_through_the_netcdf_attrs(tmp_path):
    from railvib.io import read_dataset, write_dataset

    sc = parse_scenario(tomllib.loads(SMALL))
    ds = run_scenario(sc)
    path = write_dataset(ds, tmp_path / "out.nc")
    back = read_dataset(path)
    assert scenario_from_toml(back.attrs["scenario_toml"]) == sc
    assert back.attrs["railvib_version"]
    for name in back.data_vars:
        if back[name].dtype.kind in "fiu":
            assert "units" in back[name].attrs, name
        assert "long_name" in back[name].attrs, name
    np.testing.assert_array_equal(back["contact_force"].values, ds["contact_force"].values)
    assert set(back["sensor"].values) == {"S1", "S2"}
    assert "rail_velocity" not in back


def test_every_example_scenario_is_valid():
    files = sorted(EXAMPLES.glob("*.toml"))
    assert len(files) >= 3
    for f in files:
        load_scenario(f)


def test_demo_example_file_is_the_built_in_demo():
    assert load_scenario(EXAMPLES / "demo_train.toml") == demo_scenario()


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda d: d["sensors"].update(positons=d["sensors"].pop("positions")), "sensors.positons"),
        (lambda d: d["train"]["vehicles"][0].update(body_mass=-1.0), "train.vehicles.0.body_mass"),
        (lambda d: d["wheels"][0].update(axle=5), "wheels.0.axle"),
        (lambda d: d["sensors"].update(positions=[5.0, 150.0]), "sensors.positions.1"),
        (lambda d: d["train"].update(vehicles=[]), "train.vehicles"),
        (lambda d: d["speed"].update(speed_kmh=0.0), "speed.speed_kmh"),
        (lambda d: d["wheels"][0]["irregularities"][0].update(length_mm=1000.0), "wheels.0.irregularities.0.length_mm"),
        (lambda d: d.update(rail_roughness={"kind": "random", "levels_db": [1.0]}), "rail_roughness"),
        (lambda d: d.update(model={"rail": "bernoulli"}), "model.rail"),
    ],
    ids=[
        "typo",
        "negative-mass",
        "missing-axle",
        "sensor-outside",
        "empty-train",
        "zero-speed",
        "flat-too-long",
        "roughness-incomplete",
        "unknown-rail",
    ],
)
def test_bad_scenarios_fail_naming_the_field(change, field):
    data = tomllib.loads(SMALL)
    change(data)
    with pytest.raises((ValidationError, RailvibInputError)) as info:
        parse_scenario(data)
    from railvib.cli._errors import user_error_message

    message = user_error_message(info.value)
    assert message is not None and "\n" not in message
    assert message.startswith(field), message


def test_rail_roughness_profile_is_smooth_outside_and_faded_in():
    from railvib.scenario.passage import RailRoughnessConfig

    cfg = RailRoughnessConfig(
        kind="profile", x=[0.0, 1.0, 2.0, 3.0, 4.0], heights_mm=[0.01] * 5, taper=1.0, spacing=0.01
    )
    r = cfg.build(-5.0, 10.0)
    assert r.start <= -5.0 and r.end >= 10.0
    x = np.array([-4.0, 0.0, 2.0, 4.0, 8.0])
    np.testing.assert_allclose(r.height(x), [0.0, 0.0, 1e-5, 0.0, 0.0], atol=1e-12)
    assert 0.0 < r.height(0.5) < 1e-5


def test_the_toml_examples_in_docs_scenario_md_are_valid():
    import re

    text = (Path(__file__).resolve().parents[2] / "docs" / "scenario.md").read_text()
    blocks = re.findall(r"```toml\n(.*?)```", text, re.S)
    full = [b for b in blocks if "[[train.vehicles]]" in b and "[sensors]" in b]
    assert len(full) >= 2
    for b in full:
        parse_scenario(tomllib.loads(b))


def test_a_run_plans_its_record_once_and_records_that_plan(monkeypatch):
    # the record plan (start position, record length) is made when the scenario is prepared
    # (what `railvib validate` checks) and the run takes it: no second computation that could
    # disagree with the checked one
    import railvib.passage.simulate as simulate_module
    import railvib.scenario.build as build_module

    calls = []
    real = simulate_module.plan_passage

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(build_module, "plan_passage", counting)
    monkeypatch.setattr(simulate_module, "plan_passage", counting)
    sc = parse_scenario(tomllib.loads(SMALL))
    prepared = sc.prepare()
    assert len(calls) == 1
    ds = run_scenario(sc, prepared=prepared)
    assert len(calls) == 1
    plan = prepared.plan
    assert ds.attrs["start_position"] == plan.start_position and ds.attrs["lead_in"] == plan.lead_in
    assert float(ds["time"][-1]) == pytest.approx(plan.duration, rel=1e-12)


@pytest.mark.parametrize("rail, expected", [(None, "euler"), ("timoshenko", "timoshenko"), ("euler", "euler")])
def test_model_rail_key_chooses_the_kernels_rail(rail, expected):
    # "auto" (the default profile's rule): the Euler rail below the track's Timoshenko frequency
    # (1.63 kHz on mpe2017; this record's band is 500 Hz); the key overrides the rule
    data = tomllib.loads(SMALL)
    if rail is not None:
        data["model"] = {"rail": rail}
    sc = parse_scenario(data)
    assert sc.model.rail == (rail or "auto")
    ds = run_scenario(sc)
    assert ds.attrs["kernel_rail"] == expected
    assert ds.attrs["rail"] == (rail or "auto")
