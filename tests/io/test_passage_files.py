"""Passage results to NetCDF and MAT: atomic, units kept, zero flats allowed."""

from __future__ import annotations

import numpy as np
import pytest

import railvib
from railvib.io import read_dataset, write_dataset
from railvib.io.mat import matlab_name, write_mat
from railvib.passage import SamplingOptions, Train, simulate_passage
from railvib.passage.train import SingleAxle
from railvib.vehicle import manchester_benchmark


@pytest.fixture(scope="module")
def smooth_passage():
    wheel = manchester_benchmark().wheel()
    train = Train((SingleAxle(wheel, 2.0), SingleAxle(wheel, 2.0)))
    return simulate_passage(
        railvib.get_track_preset("mpe2017"),
        train,
        20.0,
        [0.0, 1.0],
        sampling=SamplingOptions(output_step=5e-4, lead_in=4.0, lead_out=4.0),
    )


def test_netcdf_round_trip_without_flats(smooth_passage, tmp_path):
    ds = smooth_passage
    assert ds.sizes["flat"] == 0
    back = read_dataset(write_dataset(ds, tmp_path / "p.nc"))
    np.testing.assert_array_equal(back["rail_displacement"].values, ds["rail_displacement"].values)
    assert back["time"].dtype.kind == "f" and back["time"].attrs["units"] == "s"
    assert back.attrs["track"] == ds.attrs["track"]


def test_mat_file_holds_variables_dims_and_units(smooth_passage, tmp_path):
    from scipy.io import loadmat

    path = write_mat(smooth_passage, tmp_path / "p.mat")
    m = loadmat(path)
    np.testing.assert_array_equal(m["contact_force"], smooth_passage["contact_force"].values)
    assert str(m["contact_force_dims"][0]) == "wheel time"
    assert str(m["rail_displacement_units"][0]) == "m"
    assert [p.name for p in tmp_path.iterdir()] == ["p.mat"]


def test_mat_write_failure_leaves_nothing(smooth_passage, tmp_path, monkeypatch):
    import scipy.io

    def half_written(fh, *args, **kwargs):
        fh.write(b"MATLAB 5.0 partial")
        raise OSError("disk full")

    monkeypatch.setattr(scipy.io, "savemat", half_written)
    with pytest.raises(OSError):
        write_mat(smooth_passage, tmp_path / "x.mat")
    assert list(tmp_path.iterdir()) == []


def test_matlab_names():
    assert matlab_name("rail_displacement") == "rail_displacement"
    assert matlab_name("1st-var") == "v_1st_var"
    assert len(matlab_name("x" * 80)) == 63
