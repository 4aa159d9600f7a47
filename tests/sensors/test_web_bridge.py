"""The web shear bridge's gauge-pair spacing: a sensor parameter, simulated by the passage.

A ±45° web bridge of two gauge pairs ``s`` apart measures the mean shear between them,
``Q/(I t_w G) (M(x + s/2) − M(x − s/2)) / s``; at walking pace the causal track's moment is
Hetényi's static one, ``M = P e^{−βξ}(cos βξ − sin βξ)/(4β)`` for each wheel load P
(superposed over the wheels), with ``β⁴ = k/(4 EI)`` and k the pad and ballast in series.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from railvib import RailvibInputError
from railvib.passage import SamplingOptions, Train, simulate_passage
from railvib.scenario.passage import parse_scenario
from railvib.sensors import Sensor, measure
from railvib.track import get_track_preset
from railvib.track.quantities import get_rail_section
from railvib.vehicle import get_vehicle_preset

SPACINGS = [0.05, 0.6]


@pytest.fixture(scope="module")
def slow_passage():
    track = get_track_preset("mpe2017")
    p = simulate_passage(
        track,
        Train((get_vehicle_preset("manchester"),)),
        10 / 3.6,
        [10.0, 20.0],
        quantities=("web_shear_strain",),
        sampling=SamplingOptions(output_step=1e-3),
        web_bridge_spacing=SPACINGS,
    )
    return track, p


def _hetenyi_bridge(track, p, x, s):
    k = track.pad_stiffness * track.ballast_stiffness / (track.pad_stiffness + track.ballast_stiffness)
    beta = (k / (4 * track.bending_stiffness)) ** 0.25

    def moment(xi):  # per unit load, sagging positive
        a = beta * np.abs(xi)
        return np.exp(-a) * (np.cos(a) - np.sin(a)) / (4 * beta)

    f, xw = p["contact_force"].values, p["contact_position"].values
    m = np.sum(f * (moment(x + s / 2 - xw) - moment(x - s / 2 - xw)), axis=0)
    return get_rail_section().shear_strain_per_force * m / s


def test_a_wide_bridge_reads_hetenyis_mean_shear(slow_passage):
    track, p = slow_passage
    np.testing.assert_array_equal(p["web_bridge_spacing"].values, SPACINGS)
    wide = p["rail_web_shear_strain"].values[1]
    static = _hetenyi_bridge(track, p, 20.0, 0.6)
    # peaks within 1 % (measured 0.1 %); the whole trace within 8 % of its peak (the causal
    # bowl trails the load by a few cm even at 10 km/h)
    assert wide.max() == pytest.approx(static.max(), rel=0.01)
    assert wide.min() == pytest.approx(static.min(), rel=0.01)
    assert np.max(np.abs(wide - static)) < 0.08 * np.max(np.abs(static))
    # the mean over a longer bridge of a shear that peaks under the wheel is smaller
    narrow = p["rail_web_shear_strain"].values[0]
    assert narrow.max() > 1.3 * wide.max()


def test_the_sensor_carries_the_spacing_the_passage_simulated(slow_passage):
    _, p = slow_passage
    rec = measure(p, [Sensor("W1", "strain_bridge", 20.0, "rail_web_shear_strain", bridge_spacing=0.6)])
    assert float(rec["channel_bridge_spacing"].sel(channel="W1")) == 0.6
    with pytest.raises(RailvibInputError, match="W1.bridge_spacing"):
        measure(p, [Sensor("W1", "strain_bridge", 20.0, "rail_web_shear_strain")])  # default 0.05 m
    with pytest.raises(RailvibInputError, match="bridge_spacing"):
        Sensor("SG", "strain_bridge", 20.0, bridge_spacing=0.1)  # a foot bending bridge has none


def test_bridge_spacing_is_a_scenario_key():
    small = (Path(__file__).parents[1] / "data" / "small_scenario.toml").read_text(encoding="utf-8")
    d = tomllib.loads(small)
    d["sensors"] = [
        {
            "kind": "strain_bridge",
            "name": "W1",
            "position": 5.0,
            "quantity": "rail_web_shear_strain",
            "bridge_spacing": 0.2,
        },
        {"kind": "accelerometer", "name": "A1", "position": 6.0},
    ]
    sc = parse_scenario(d)
    assert sc.web_bridge_spacings() == [0.2, 0.05]
    assert sc.sensors[0].build("W1").bridge_spacing == 0.2
    d["sensors"][1] = {"kind": "strain_bridge", "position": 6.0, "bridge_spacing": 0.2}
    with pytest.raises(Exception, match="bridge_spacing is a key of kind = 'strain_bridge' with quantity"):
        parse_scenario(d)
