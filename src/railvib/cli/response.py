"""``railvib response``: paper Figure 3 — rail deflection at a fixed point as a wheel passes.

Runs the Figure 2 scenarios (a wheel at 65 km/h without and with a wheel flat) with
:func:`railvib.interaction.simulate_contact` on the fitted 2-DOF track, then convolves each
contact force with the continuous track's impulse response at a fixed sensor
(:func:`railvib.response.rail_response`), and plots/saves. No physics here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from railvib.cli._errors import interruptible
from railvib.cli.app import app

__all__ = ["response"]

#: Defaults of the Figure-3 reproduction.
DEFAULT_SPEED_KMH = 65.0
DEFAULT_FLAT_LENGTH_MM = 50.0
DEFAULT_DURATION = 1.0  # [s]
DEFAULT_SENSOR = 0.0  # [m]
DEFAULT_SAMPLE_RATE = 10_000.0  # [Hz] of the rail response
_FORCE_OVERSAMPLING = 5  # contact force sampled at this multiple of the response rate


@app.command("response")
@interruptible
def response(
    speed_kmh: float = typer.Option(DEFAULT_SPEED_KMH, "--speed-kmh", help="Train speed [km/h]."),
    flat_length_mm: float = typer.Option(
        DEFAULT_FLAT_LENGTH_MM, "--flat-length-mm", help="Fresh flat chord length [mm]."
    ),
    flat_position: float | None = typer.Option(
        None,
        "--flat-position",
        help="Arc length of the flat centre from the mark [m] (default: the flat hits the rail at the sensor).",
    ),
    duration: float = typer.Option(
        DEFAULT_DURATION, "--duration", help="Simulated time [s]; the wheel passes the sensor half-way."
    ),
    sensor: float = typer.Option(DEFAULT_SENSOR, "--sensor", help="Sensor position along the track [m]."),
    damping: str = typer.Option(
        "causal",
        "--damping",
        help="Track damping of the kernel: causal (default; Biot) | hysteretic (the paper's) | viscous.",
    ),
    sample_rate: float = typer.Option(
        DEFAULT_SAMPLE_RATE, "--sample-rate", help="Sample rate of the rail response [Hz]."
    ),
    geometry: str = typer.Option("radial", "--geometry", help="Contact geometry: radial (paper eq. 2) | envelope."),
    preset: str | None = typer.Option(
        None, "--preset", help="Track preset (see railvib receptance --list-presets).  [default: mpe2017]"
    ),
    vehicle_preset: str = typer.Option("manchester", "--vehicle", help="Vehicle preset."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Write Figure 3 to this .png, .pdf or .svg file.  [default: no figure]"
    ),
    out: Path | None = typer.Option(
        None,
        "--out",
        help="Write both rail responses and the steady moving-load deflection to this NetCDF (.nc) file.  [default: no file]",
    ),
) -> None:
    """Figure 3: rail deflection at a fixed point as the wheel passes, without and with a flat."""
    from railvib._validation import check_choice, check_finite, check_positive

    speed_kmh = check_positive("--speed-kmh", speed_kmh, "km/h")
    flat_length = check_positive("--flat-length-mm", flat_length_mm, "mm") * 1e-3
    duration = check_positive("--duration", duration, "s")
    sensor = check_finite("--sensor", sensor, "m")
    fs = check_positive("--sample-rate", sample_rate, "Hz")
    geometry = check_choice("--geometry", geometry, ("radial", "envelope"))
    from railvib.track.damping import DAMPING_MODELS

    check_choice("--damping", damping, DAMPING_MODELS)
    from railvib.io import check_output_path

    # Check the outputs before the (tens of seconds of) work, so a bad path costs nothing.
    if plot is not None:
        check_output_path(plot, "--plot", (".png", ".pdf", ".svg"))
    if out is not None:
        check_output_path(out, "--out", (".nc",))

    import numpy as np

    from railvib.interaction import simulate_contact
    from railvib.irregularity import FreshFlat
    from railvib.response import rail_response, steady_moving_load, track_kernel
    from railvib.track import DEFAULT_TRACK_PRESET, TwoDofTrack, get_track_preset
    from railvib.vehicle import get_vehicle_preset

    continuous = get_track_preset(preset if preset is not None else DEFAULT_TRACK_PRESET)
    wheel = get_vehicle_preset(vehicle_preset).wheel()
    v = speed_kmh / 3.6
    start = sensor - 0.5 * v * duration  # the wheel passes the sensor half-way through the run
    if flat_position is None:
        # Put the flat's impact on the sensor: the contact reaches the sensor at arc length v T/2.
        flat_position = float(np.mod(sensor - start, wheel.circumference))
    flat = FreshFlat(length=flat_length, position=flat_position)
    from railvib.cli._status import stage

    with stage("fitting the 2-DOF track and simulating the contact force"):
        track2dof = TwoDofTrack.fit(continuous, 10.0, 500.0)
        step = 1.0 / (_FORCE_OVERSAMPLING * fs)
        kwargs: dict[str, Any] = dict(start_position=start, output_step=step)
        ds_round = simulate_contact(track2dof, wheel, v, duration, None, geometry, **kwargs)
        ds_flat = simulate_contact(track2dof, wheel, v, duration, flat, geometry, **kwargs)

    # the comparison curve: the paper's hysteretic kernel beside any other, the causal one beside it
    other_damping = "causal" if damping == "hysteretic" else "hysteretic"
    with stage(f"building the track impulse responses ({damping} and {other_damping} kernels)"):
        kernel = track_kernel(continuous, fs, damping)
        other = track_kernel(continuous, fs, other_damping)

    def respond(ds, k):
        return rail_response(
            continuous,
            ds["time"].values,
            ds["contact_force"].values,
            ds["contact_position"].values,
            [sensor],
            kernel=k,
            sample_rate=fs,
        )

    with stage("convolving the moving contact forces at the sensor"):
        r_round, r_flat = respond(ds_round, kernel), respond(ds_flat, kernel)
        c_round, c_flat = respond(ds_round, other), respond(ds_flat, other)
    t = r_round["time"].values
    x_load = start + v * t
    # the steady bowl of the model the kernel convolves with: a causal band limit's lag included
    window = kernel.band_window if kernel.band_limit == "causal" else None
    steady = steady_moving_load(continuous, v, wheel.static_load, sensor - x_load, kernel.damping, band_window=window)

    u0 = r_round.rail_displacement.isel(sensor=0).values
    u1 = r_flat.rail_displacement.isel(sensor=0).values
    typer.echo(
        f"railvib response: {speed_kmh:g} km/h, wheel P = {wheel.static_load / 1e3:.2f} kN, sensor at x = {sensor:g} m, "
        f"{kernel.damping} kernel (rank {kernel.rank}, {kernel.max_frequency:g} Hz band, {1e3 * kernel.x_extent:.0f} mm x {1e3 * (kernel.n_acausal + kernel.n_causal) / fs:.0f} ms)"
    )
    typer.echo(
        f"  round wheel: min deflection {1e3 * u0.min():.4f} mm (steady moving load {1e3 * steady.min():.4f} mm; "
        f"{other.damping} kernel {1e3 * c_round.rail_displacement.min().item():.4f} mm)"
    )
    typer.echo(
        f"  flat {1e3 * flat_length:g} mm: deflection {1e3 * u1.min():.4f} .. {1e3 * u1.max():.4f} mm, "
        f"peak contact force {ds_flat.attrs['peak_contact_force'] / 1e3:.1f} kN, lost contact {ds_flat.attrs['lost_contact']}"
    )
    if out is not None:
        from railvib.cli._results import stack_cases
        from railvib.io import write_dataset

        both = stack_cases(r_round, r_flat)
        both["steady_displacement"] = (
            ("time",),
            steady,
            {"units": "m", "long_name": "steady moving-load deflection at the sensor (upward positive)"},
        )
        both.attrs = {
            "description": "railvib response (paper Figure 3): rail response at a fixed point, without irregularity and with a flat",
            "railvib_version": r_flat.attrs["railvib_version"],
            "speed": v,
            "static_load": wheel.static_load,
            "flat_length": flat_length,
            "flat_position": flat_position,
            **kernel.describe(),
        }
        write_dataset(both, out)
        typer.echo(f"  wrote {out}")
    if plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from railvib.io import save_figure
        from railvib.plotting.response import plot_figure3

        axes = plot_figure3(
            r_round, r_flat, steady=steady, compare=(c_round, c_flat), labels=(kernel.damping, other.damping)
        )
        fig = axes[0].figure
        fig.suptitle(
            f"Rail deflection at a fixed point, {speed_kmh:g} km/h (railvib, paper Figure 3)\npaper profile: 2-DOF track fitted 10–500 Hz, {geometry} contact",
            fontsize=11,
        )
        fig.tight_layout()
        save_figure(fig, plot, dpi=130)
        plt.close(fig)
        typer.echo(f"  wrote {plot}")
