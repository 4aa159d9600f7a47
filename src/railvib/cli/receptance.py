"""``railvib receptance``: Figure 1 of the paper — continuous track against its fitted 2-DOF.

Parses arguments, calls :meth:`railvib.track.TwoDofTrack.fit` and
:func:`railvib.plotting.receptance.plot_receptance`, prints the fitted parameters and writes the
figure and, on request, the data (CSV or NetCDF), every file atomically.
"""

from __future__ import annotations

from pathlib import Path

import typer

from railvib.cli._errors import interruptible
from railvib.cli.app import app

_PLOT_FORMATS = ("png", "pdf", "svg")
_OUT_FORMATS = (".csv", ".nc")
_N_OUTPUT = 500
#: The track when neither --preset nor --track is given (railvib.track.DEFAULT_TRACK_PRESET).
_DEFAULT_TRACK = "mpe2017"
#: Column names of the CSV written by --out (one plain header row after the '#' comment lines).
CSV_COLUMNS = ("frequency [Hz]", "continuous_re [m/N]", "continuous_im [m/N]", "twodof_re [m/N]", "twodof_im [m/N]")


@app.command("receptance")
@interruptible
def receptance(
    preset: str | None = typer.Option(
        None, "--preset", help=f"Track preset name (see --list-presets).  [default: {_DEFAULT_TRACK}]"
    ),
    track_file: Path | None = typer.Option(
        None, "--track", help="TOML file with a [track] table (preset, per-length or per-support values)."
    ),
    fmin: float = typer.Option(10.0, "--fmin", help="Lowest frequency of the fit and the plot [Hz]."),
    fmax: float = typer.Option(500.0, "--fmax", help="Highest frequency of the fit and the plot [Hz]."),
    plot: Path = typer.Option(Path("receptance.png"), "--plot", help="Figure file (.png, .pdf or .svg)."),
    no_plot: bool = typer.Option(False, "--no-plot", help="Do not draw the figure."),
    out: Path | None = typer.Option(
        None,
        "--out",
        help="Also write f and both receptances to FILE.csv or FILE.nc. The CSV has '#' "
        "comment lines, then one header row (frequency [Hz], real and imaginary parts [m/N]): "
        "pandas.read_csv(FILE, comment='#') reads it.  [default: no data file]",
    ),
    list_presets: bool = typer.Option(False, "--list-presets", help="List the track presets and exit."),
) -> None:
    """Point receptance of the continuous track and of its fitted 2-DOF track (paper, Figure 1).

    Fits the 2-DOF track (rail mass on pad, sleeper mass on ballast, viscous dampers) to the
    continuous track's point receptance over FMIN..FMAX, prints the six parameters and the fit
    errors, and draws amplitude and phase of both models (default file: receptance.png).
    """
    from railvib._validation import RailvibInputError, check_positive
    from railvib.track.presets import DEFAULT_TRACK_PRESET, get_track_preset, track_presets

    if list_presets:
        for name, line in track_presets().items():
            mark = " (default)" if name == DEFAULT_TRACK_PRESET else ""
            typer.echo(f"{name:<14s} {line}{mark}")
        return

    fmin = check_positive("--fmin", fmin, "Hz")
    fmax = check_positive("--fmax", fmax, "Hz")
    if fmin >= fmax:
        raise RailvibInputError("--fmin", fmin, f"< --fmax = {fmax:g} Hz")
    from railvib.io import check_output_path

    if out is not None:
        check_output_path(out, "--out", _OUT_FORMATS)
    if not no_plot:
        check_output_path(plot, "--plot", tuple("." + p for p in _PLOT_FORMATS))
    if preset is not None and track_file is not None:
        raise RailvibInputError("--track", str(track_file), "not combined with --preset (give one)")

    if track_file is not None:
        from railvib.scenario.track import load_track_file

        config = load_track_file(track_file)
        track = config.build()
        source = f"{track_file}" + (f" (preset {config.preset})" if config.preset else "")
    else:
        name = DEFAULT_TRACK_PRESET if preset is None else preset
        track = get_track_preset(name)
        source = f"preset {name}"

    import numpy as np

    from railvib.track.twodof import TwoDofTrack

    twodof = TwoDofTrack.fit(track, fmin=fmin, fmax=fmax)
    _print_result(source, twodof)

    f = np.linspace(fmin, fmax, _N_OUTPUT)
    if out is not None:
        _write_data(out, f, track, twodof, source)
        typer.echo(f"wrote {out}")
    if not no_plot:
        _write_plot(plot, f, track, twodof, source)
        typer.echo(f"wrote {plot}")


def _print_result(source: str, twodof) -> None:
    from rich.console import Console
    from rich.table import Table

    units = twodof.units()
    table = Table(title=f"2-DOF track fitted to the continuous track ({source})", title_justify="left")
    table.add_column("parameter")
    table.add_column("value", justify="right")
    table.add_column("unit")
    for name, value in twodof.as_dict().items():
        table.add_row(name, f"{value:.5g}", units[name])
    f1, f2 = twodof.natural_frequencies()
    table.add_row("natural frequencies", f"{f1:.1f}, {f2:.1f}", "Hz")
    console = Console(width=100, highlight=False)
    console.print(table)
    console.print(str(twodof.fit_report))


def _dataset(f, track, twodof, source: str):
    import dataclasses

    import railvib
    from railvib.results import receptance_dataset

    report = dataclasses.asdict(twodof.fit_report)
    return receptance_dataset(
        {"continuous_receptance": track.receptance(f), "twodof_receptance": twodof.receptance(f)},
        {"frequency": f},
        attrs={
            "railvib_version": railvib.__version__,
            "track_source": source,
            "track": track.as_dict(),
            "track_units": track.units(),
            "twodof": twodof.as_dict(),
            "twodof_units": twodof.units(),
            "fit_report": report,
            "sign_convention": "receptance: displacement in the force direction per unit force; e^{iwt}",
        },
    )


def _write_data(out: Path, f, track, twodof, source: str) -> None:
    ds = _dataset(f, track, twodof, source)
    if out.suffix.lower() == ".nc":
        from railvib.io import write_dataset

        write_dataset(ds, out)
        return
    import numpy as np

    from railvib.io import atomic_path

    a = ds["continuous_receptance"].values
    b = ds["twodof_receptance"].values
    header = (
        f"# railvib {ds.attrs['railvib_version']} receptance; track: {source}\n"
        "# receptance = displacement in the force direction per unit force, e^{iwt} time dependence\n"
        f"{','.join(CSV_COLUMNS)}\n"
    )
    table = np.column_stack([f, a.real, a.imag, b.real, b.imag])
    with atomic_path(out) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(header)
            np.savetxt(fh, table, delimiter=",", fmt="%.10e")


def _write_plot(path: Path, f, track, twodof, source: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from railvib.io import save_figure
    from railvib.plotting.receptance import plot_receptance

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 6.5), constrained_layout=True)
    try:
        plot_receptance(track, twodof, f=f, ax=axes)
        r = twodof.fit_report
        fig.suptitle(
            f"Rail vertical point receptance — {source} (paper Figure 1, paper profile)\n"
            f"2-DOF fit: amplitude error ≤ {r.worst_amplitude_error_db:.1f} dB, "
            f"phase error ≤ {r.worst_phase_error_deg:.0f}°",
            fontsize="medium",
        )
        save_figure(fig, path, dpi=120)
    finally:
        plt.close(fig)
