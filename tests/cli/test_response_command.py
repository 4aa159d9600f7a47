"""``railvib response`` (paper Figure 3): runs, writes files, rejects bad input with exit 2."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("railvib.interaction")

from railvib.cli import main  # noqa: E402


def _run(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_response_command_writes_figure_and_dataset(tmp_path, capsys):
    from railvib.io import read_dataset

    png, nc = tmp_path / "fig3.png", tmp_path / "fig3.nc"
    code, out, err = _run(
        ["response", "--duration", "0.6", "--sample-rate", "2000", "--plot", str(png), "--out", str(nc)], capsys
    )
    assert code in (0, None), err
    assert png.stat().st_size > 10_000 and "railvib response" in out
    ds = read_dataset(nc)
    u = ds["rail_displacement"].isel(sensor=0)
    steady = ds["steady_displacement"].values
    round_wheel = u.sel(case="no_irregularity").values
    flat = u.sel(case="flat").values
    # The round wheel is the steady moving-load bowl (the run starts in equilibrium, constant
    # force): an independent check through the 2-DOF contact simulation.
    assert np.abs(round_wheel - steady).max() <= 2e-3 * np.abs(steady).max()
    assert round_wheel.min() < 0  # the passing wheel deflects the rail downward
    # The flat adds dynamic pulses on top of the bowl.
    assert np.abs(flat - round_wheel).max() > 0.05 * np.abs(steady).max()
    assert ds.attrs["railvib_version"]


@pytest.mark.parametrize(
    "argv",
    [
        ["response", "--speed-kmh", "-5"],
        ["response", "--duration", "0"],
        ["response", "--damping", "coulomb"],
        ["response", "--sensor", "nan"],
        ["response", "--plot", "figure.txt"],
        ["response", "--out", "result.csv"],
    ],
)
def test_response_command_bad_input_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = _run(argv, capsys)
    assert code == 2
    assert err.count("\n") == 1 and "railvib: error:" in err
    assert list(tmp_path.iterdir()) == []
