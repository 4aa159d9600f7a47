"""Per-axle windows (railvib.sensors.windows): every axle of a 6-coach train, 30-160 km/h."""

import numpy as np
import pytest

from railvib import RailvibInputError
from railvib.irregularity import FreshFlat
from railvib.passage import ModelOptions, SamplingOptions, Train, simulate_passage
from railvib.sensors import AxleCounter, Sensor, axle_windows, measure
from railvib.track import get_track_preset
from railvib.vehicle import get_vehicle_preset

SPEEDS = {
    "30 km/h": 30 / 3.6,
    "160 km/h": 160 / 3.6,
    "80 -> 120 km/h": (np.array([0.0, 8.0]), np.array([80.0, 120.0]) / 3.6),  # 1.4 m/s2
}


@pytest.fixture(scope="module", params=list(SPEEDS))
def passage(request):
    coach = get_vehicle_preset("manchester")
    # a 60 mm flat on axle 6, whose impacts reach the sensors: they must not count as axles
    train = Train((coach,) * 6, {5: (FreshFlat(0.06, position=0.3),)})
    # the damping these windows were tuned on (the paper's); on the causal default the peak
    # finder merges a bogie's two axles at this 1 kHz record (left to the sensors work)
    return simulate_passage(
        get_track_preset("mpe2017"),
        train,
        SPEEDS[request.param],
        [10.0, 12.0, 14.0],
        quantities=("displacement", "acceleration"),
        model=ModelOptions(damping="hysteretic"),
        sampling=SamplingOptions(output_step=1e-3),
    )


def _truth(p, sensor):
    return p["sensor_passage_time"].sel(sensor=sensor).values


def test_every_axle_from_the_quasi_static_peaks(passage):
    rec = measure(
        passage,
        [
            Sensor("D1", "displacement", 10.0),
            Sensor("D2", "displacement", 14.0),
            Sensor("A1", "accelerometer", 12.0, range=5e3),
        ],
    )
    w = axle_windows(rec)
    assert w.method == "peaks" and w.n_axles == passage.sizes["wheel"] == 24
    v = passage["speed"].values
    speed_at = np.interp(_truth(passage, "S2"), passage["time"].values, v)
    # with damping the bowl's extremum trails the load (by 0.1-0.25 m on this track, more at
    # speed): passing times within 0.3 m of travel; the lag is the same at every channel, so
    # the speed and the spacing are not biased by it
    np.testing.assert_allclose(w.passage_time[:, 2], _truth(passage, "S2"), atol=0.3 / v.min())
    np.testing.assert_allclose(w.axle_speed, speed_at, rtol=0.02)
    # spacing: the neighbouring axle of a bogie pulls each peak by a few cm, and the impacts of
    # the flat shift its axle's peaks by up to ~0.1 m
    np.testing.assert_allclose(w.axle_spacing, np.diff(passage["axle_offset"].values), atol=0.15)


def test_every_axle_from_the_axle_counter(passage):
    rec = measure(
        passage,
        [
            Sensor("D1", "displacement", 10.0),
            Sensor("A1", "accelerometer", 12.0, range=5e3),
            AxleCounter("AC", 14.0, jitter=1e-4),
        ],
    )
    w = axle_windows(rec)
    assert w.method == "axle_counter" and w.n_axles == 24
    np.testing.assert_allclose(w.axle_time, _truth(passage, "S3"), atol=5e-4)
    # the speed from the counter and one channel's peaks carries the bowl's lag: 0.3 m of travel
    np.testing.assert_allclose(w.passage_time[:, 1], _truth(passage, "S2"), atol=0.3 / passage["speed"].values.min())
    # windows tile each channel: each axle's window holds its own passage and no other
    for c in range(len(w.channels)):
        assert np.all(w.window_start[:, c] < w.passage_time[:, c]) and np.all(
            w.passage_time[:, c] < w.window_stop[:, c]
        )
        np.testing.assert_array_equal(w.window_stop[:-1, c], w.window_start[1:, c])
    seg = w.window(rec, 3, "D1")
    assert seg["time"].min() >= w.window_start[2, 0] and seg.size > 0


def test_one_position_is_not_enough_for_the_speed(passage):
    rec = measure(passage, [Sensor("D1", "displacement", 10.0)])
    with pytest.raises(RailvibInputError, match="two positions"):
        axle_windows(rec)
