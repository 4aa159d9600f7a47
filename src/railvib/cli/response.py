"""``railvib response``: paper Figure 3 — rail deflection at a fixed point as a wheel passes.

Parses arguments and calls :func:`railvib.experiments.figure3`: the Figure 2 runs (paper
profile: a wheel at 65 km/h without and with a wheel flat on the fitted 2-DOF track), each
contact force convolved with the continuous track's kernel at a fixed sensor, the default
model's causal damping drawn with the paper's hysteretic model overlaid; plots/saves. No
physics here.
"""

from __future__ import annotations

from pathlib import Path

import typer

from railvib.cli._errors import interruptible
from railvib.cli.app import app
from railvib.experiments import paper

__all__ = ["response"]

#: Defaults of the Figure-3 reproduction (railvib.experiments.paper).
DEFAULT_SPEED_KMH = paper.SPEED_KMH
DEFAULT_FLAT_LENGTH_MM = 1e3 * paper.FLAT_LENGTH
DEFAULT_DURATION = paper.FIGURE3_DURATION  # [s]
DEFAULT_SENSOR = 0.0  # [m]
DEFAULT_SAMPLE_RATE = paper.FIGURE3_SAMPLE_RATE  # [Hz] of the rail response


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

    from railvib.cli._status import stage
    from railvib.experiments import figure3
    from railvib.track import DEFAULT_TRACK_PRESET, get_track_preset
    from railvib.vehicle import get_vehicle_preset

    continuous = get_track_preset(preset if preset is not None else DEFAULT_TRACK_PRESET)
    vehicle = get_vehicle_preset(vehicle_preset)
    other = "causal" if damping == "hysteretic" else "hysteretic"
    with stage(f"paper profile contact forces, {damping} and {other} rail responses at the sensor"):
        result = figure3(
            continuous,
            vehicle,
            speed_kmh=speed_kmh,
            flat_length=flat_length,
            flat_position=flat_position,
            duration=duration,
            sensor=sensor,
            damping=damping,
            sample_rate=fs,
            geometry=geometry,
        )
    kernel, r_round, r_flat = result.kernel, *result.responses
    c_round = result.overlay[0]
    ds_flat = result.contact.flat
    wheel = vehicle.wheel()
    u0 = r_round.rail_displacement.isel(sensor=0).values
    u1 = r_flat.rail_displacement.isel(sensor=0).values
    typer.echo(
        f"railvib response: {speed_kmh:g} km/h, wheel P = {wheel.static_load / 1e3:.2f} kN, sensor at x = {sensor:g} m, "
        f"{kernel.damping} kernel (rank {kernel.rank}, {kernel.max_frequency:g} Hz band, {1e3 * kernel.x_extent:.0f} mm x {1e3 * (kernel.n_acausal + kernel.n_causal) / fs:.0f} ms)"
    )
    typer.echo(
        f"  round wheel: min deflection {1e3 * u0.min():.4f} mm (steady moving load {1e3 * result.steady.min():.4f} mm; "
        f"{result.overlay_kernel.damping} kernel {1e3 * c_round.rail_displacement.min().item():.4f} mm)"
    )
    typer.echo(
        f"  flat {1e3 * flat_length:g} mm: deflection {1e3 * u1.min():.4f} .. {1e3 * u1.max():.4f} mm, "
        f"peak contact force {ds_flat.attrs['peak_contact_force'] / 1e3:.1f} kN, lost contact {ds_flat.attrs['lost_contact']}"
    )
    from railvib.cli._figures import write_paper_outputs

    write_paper_outputs(result, out, plot)
