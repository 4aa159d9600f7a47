"""Issue 10's "done when": the wayside example (two foot strain bridges, two accelerometers, an
axle counter), on the default profile, gives a record with noise at the specified density,
clipping where the range is exceeded, no ground truth, and a truth file beside it; the record
splits into every axle (every axle of a 6-coach train at 30-160 km/h: test_axle_windows.py)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy import signal as ss

from railvib.cli import main
from railvib.io import read_dataset
from railvib.io.record import read_record, read_truth
from railvib.scenario.passage import load_scenario, scenario_record
from railvib.sensors import axle_windows, measure
from railvib.sensors.models import noise_psd

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "wayside_sensors.toml"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    d = tmp_path_factory.mktemp("site")
    with pytest.raises(SystemExit) as e:
        main(
            [
                "run",
                str(EXAMPLE),
                "-o",
                str(d / "p.nc"),
                "--record",
                str(d / "rec.nc"),
                "--truth",
                str(d / "truth.nc"),
                "-q",
            ]
        )
    assert e.value.code in (0, None)
    return d, load_scenario(EXAMPLE), read_dataset(d / "p.nc"), read_record(d / "rec.nc")


def test_record_layout_and_no_ground_truth(site):
    d, _, _, rec = site
    assert list(rec["channel"].values) == ["SG1", "SG2", "A1", "A2"]
    assert list(rec["channel_quantity"].values) == ["rail_foot_bending_strain"] * 2 + ["rail_acceleration"] * 2
    assert rec.attrs["sample_rate"] == 5000.0 and rec["axle_counter_time"].attrs["position"] == 18.0
    raw = (d / "rec.nc").read_bytes()
    for word in (b"fresh_flat", b"manchester", b"contact_force", b"impact", b"speed_kmh", b"80 km/h"):
        assert word not in raw, word
    truth = read_truth(d / "truth.nc")
    assert truth["wheel_flat_length"].sel(wheel=5) == pytest.approx(0.05)
    assert int(truth["wheel_flat_count"].sum()) == 1 and "impact_time" in truth


def test_noise_at_the_specified_density_within_5_percent(site):
    _, sc, passage, rec = site
    # the record minus the same chain without noise is the noise alone
    sensors = [c.build(n) for c, n in zip(sc.sensors, sc.sensor_names())]
    quiet = measure(
        passage,
        [dataclasses.replace(s, noise_density=0.0) if hasattr(s, "noise_density") else s for s in sensors],
        sc.acquisition.build(),
    )
    fs = rec.attrs["sample_rate"]
    for name, s in zip(sc.sensor_names(), sensors):
        if name in ("SG1", "AC"):  # SG1 clips: its difference holds the clipping too
            continue
        noise = rec["signal"].sel(channel=name).values - quiet["signal"].sel(channel=name).values
        f, p = ss.welch(noise, fs, nperseg=2048)
        band = (f >= 20.0) & (f <= 1000.0)  # below the 2 kHz anti-alias corner
        measured = np.sqrt(p[band].mean())
        expected = np.sqrt(noise_psd(f[band], s.noise_density, s.flicker_corner).mean())
        assert measured == pytest.approx(expected, rel=0.05), name


def test_clipping_where_the_range_is_exceeded(site):
    _, sc, passage, rec = site
    sg1 = rec["signal"].sel(channel="SG1").values
    ideal = passage["rail_foot_bending_strain"].sel(sensor="SG1").values
    assert ideal.max() > 1.2e-4  # the wheels strain the foot beyond SG1's +-100 microstrain
    assert sg1.max() == pytest.approx(1e-4, rel=1e-9)
    assert float(rec["channel_clipped_fraction"].sel(channel="SG1")) > 0.005
    sg2 = rec["signal"].sel(channel="SG2").values
    assert float(rec["channel_clipped_fraction"].sel(channel="SG2")) == 0.0
    ideal2 = passage["rail_foot_bending_strain"].sel(sensor="SG2").values
    assert sg2.max() == pytest.approx(ideal2.max(), rel=0.05)  # unclipped: the strain, filtered and noisy


def test_seeded_and_byte_identical(site, tmp_path):
    _, sc, passage, rec = site
    from railvib.io.record import write_record

    again = scenario_record(sc, passage)
    write_record(again, tmp_path / "a.nc")
    write_record(scenario_record(sc, passage), tmp_path / "b.nc")
    assert (tmp_path / "a.nc").read_bytes() == (tmp_path / "b.nc").read_bytes()
    np.testing.assert_array_equal(again["signal"].values, rec["signal"].values)


def test_every_axle_of_the_record(site):
    # on the default profile (causal damping), with the axle counter and without it (from the
    # two foot strain bridges 2 m apart; SG1 clips at its peaks, which are then flat-topped)
    _, _, passage, rec = site
    spacing = np.diff(passage["axle_offset"].values)
    for r, method in ((rec, "axle_counter"), (rec.drop_vars("axle_counter_time"), "peaks")):
        w = axle_windows(r)
        assert w.method == method and w.n_axles == passage.sizes["wheel"] == 8
        np.testing.assert_allclose(w.axle_speed, 80 / 3.6, rtol=0.02)
        np.testing.assert_allclose(w.axle_spacing, spacing, atol=0.1)
