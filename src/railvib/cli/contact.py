"""``railvib contact``: paper Figure 2 — contact force without irregularity and with a wheel flat.

Parses arguments (or a TOML file), builds the track, the vehicle and the flat, calls
:func:`railvib.experiments.figure2` (the paper profile: 2-DOF track fitted 10–500 Hz) and
plots/saves. No physics here.
Precedence: built-in defaults < ``--config`` file < explicit command-line options.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Literal, TypeAlias

import typer

from railvib.cli._errors import interruptible
from railvib.cli.app import app
from railvib.experiments import paper
from railvib.scenario._schema import ScenarioModel, bounded

__all__ = ["ContactConfig", "contact"]

#: Defaults of the Figure-2 reproduction (railvib.experiments.paper).
DEFAULT_SPEED_KMH = paper.SPEED_KMH
DEFAULT_FLAT_LENGTH_MM = 1e3 * paper.FLAT_LENGTH
DEFAULT_FLAT_POSITION = paper.FLAT_POSITION
DEFAULT_DURATION = paper.FIGURE2_DURATION
#: The track of ``railvib contact`` (the library's default preset), named in --help.
_DEFAULT_TRACK = "mpe2017"


if TYPE_CHECKING:  # the checked ranges below are floats to a type checker
    _Speed: TypeAlias = float
    _Duration: TypeAlias = float
    _TimeStep: TypeAlias = float
    _OutputStep: TypeAlias = float
else:
    _Speed = bounded(0.1, 1000.0, "km/h")
    _Duration = bounded(0.001, 100.0, "s")
    _TimeStep = bounded(1e-08, 0.01, "s")
    _OutputStep = bounded(1e-06, 0.01, "s")


class ContactConfig(ScenarioModel):
    """TOML file of ``railvib contact --config``; every key optional.

    ::

        speed_kmh = 65.0
        duration = 0.5            # [s]
        geometry = "radial"       # or "envelope"
        time_step = 2e-5          # [s], optional
        output_step = 1e-4        # [s], optional
        [track]                   # railvib.scenario.track.TrackConfig
        preset = "mpe2017"
        [vehicle]                 # railvib.scenario.vehicle.VehicleConfig
        preset = "manchester"
        [irregularity]            # railvib.scenario.irregularity.IrregularityConfig
        kind = "fresh_flat"
        length_mm = 50.0
        position = 0.5
    """

    speed_kmh: _Speed | None = None
    duration: _Duration | None = None
    geometry: Literal["radial", "envelope"] | None = None
    time_step: _TimeStep | None = None
    output_step: _OutputStep | None = None
    track: dict | None = None
    vehicle: dict | None = None
    irregularity: dict | None = None


def _load_config(path: Path) -> ContactConfig:
    from railvib.scenario.track import read_toml

    return ContactConfig.model_validate(read_toml(path, "--config"))


def _option_error(exc, option_of: dict, where: str):
    """Re-raise a model RailvibInputError naming the command-line option (or config key) and mm."""
    from railvib._validation import RailvibInputError
    from railvib.scenario.errors import mm_text, scaled

    last = exc.field.split(".")[-1]
    if last not in option_of:
        return exc
    name, factor = option_of[last]
    allowed = mm_text(exc.allowed) if factor == 1e3 else exc.allowed
    return RailvibInputError(name if where == "option" else f"irregularity.{name}", scaled(exc.value, factor), allowed)


_FLAT_OPTIONS = {
    "length": ("--flat-length-mm", 1e3),
    "depth": ("--flat-depth-mm", 1e3),
    "position": ("--flat-position", 1.0),
}
_FLAT_OPTION_KEYS = {"length_mm": "--flat-length-mm", "depth_mm": "--flat-depth-mm", "position": "--flat-position"}


def _table(model, data: dict, table: str, options: dict | None = None):
    """``model.model_validate(data)``; an error names ``table.key`` (or the option that set it)."""
    from pydantic import ValidationError

    from railvib.cli._errors import CliError, validation_message

    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise CliError(validation_message(exc, (table,), options)) from None


_FLAT_KEYS = {"length": ("length_mm", 1e3), "depth": ("depth_mm", 1e3), "position": ("position", 1.0)}


@app.command("contact")
@interruptible
def contact(
    speed_kmh: float | None = typer.Option(
        None, "--speed-kmh", help=f"Train speed [km/h].  [default: {DEFAULT_SPEED_KMH:g}]"
    ),
    flat_length_mm: float | None = typer.Option(
        None, "--flat-length-mm", help=f"Flat length [mm].  [default: {DEFAULT_FLAT_LENGTH_MM:g}]"
    ),
    flat_kind: str | None = typer.Option(None, "--flat-kind", help="fresh or rounded.  [default: fresh]"),
    flat_depth_mm: float | None = typer.Option(
        None, "--flat-depth-mm", help="Depth of a rounded flat [mm].  [default: L²/(16R), R the wheel radius]"
    ),
    flat_position: float | None = typer.Option(
        None,
        "--flat-position",
        help=f"Arc length of the flat's centre from the mark [m].  [default: {DEFAULT_FLAT_POSITION:g}]",
    ),
    geometry: str | None = typer.Option(
        None, "--geometry", help="Contact geometry: radial (paper eq. 2) or envelope.  [default: radial]"
    ),
    duration: float | None = typer.Option(
        None, "--duration", help=f"Simulated time [s].  [default: {DEFAULT_DURATION:g}]"
    ),
    preset: str | None = typer.Option(
        None,
        "--preset",
        help=f"Track preset, fitted to a 2-DOF track over 10-500 Hz (see 'railvib receptance --list-presets').  [default: {_DEFAULT_TRACK}]",
    ),
    vehicle_preset: str | None = typer.Option(None, "--vehicle", help="Vehicle preset.  [default: manchester]"),
    time_step: float | None = typer.Option(
        None,
        "--time-step",
        help="RK4 integration step [s].  [default: 0.1/(highest natural frequency of wheel, contact and track) and at most 1/20 of the flat's passage time]",
    ),
    output_step: float | None = typer.Option(
        None, "--output-step", help="Sampling interval of the output [s].  [default: every integration step]"
    ),
    config: Path | None = typer.Option(
        None,
        "--config",
        help="TOML file with these settings (keys speed_kmh, duration, geometry, time_step, output_step and tables [track], [vehicle], [irregularity] as in a scenario file); options given on the command line win.",
    ),
    plot: Path | None = typer.Option(
        None, "--plot", help="Write Figure 2 to this .png, .pdf or .svg file.  [default: no figure]"
    ),
    out: Path | None = typer.Option(
        None, "--out", help="Write both runs to this NetCDF (.nc) file.  [default: no file]"
    ),
) -> None:
    """Figure 2: contact force history without irregularity and with a wheel flat."""
    import math

    from railvib._validation import RailvibInputError, check_choice, check_positive
    from railvib.io import check_output_path

    for option, value, unit in (
        ("--speed-kmh", speed_kmh, "km/h"),
        ("--flat-length-mm", flat_length_mm, "mm"),
        ("--flat-depth-mm", flat_depth_mm, "mm"),
        ("--duration", duration, "s"),
        ("--time-step", time_step, "s"),
        ("--output-step", output_step, "s"),
    ):
        if value is not None:
            check_positive(option, value, unit)
    if flat_position is not None and not math.isfinite(flat_position):
        raise RailvibInputError("--flat-position", flat_position, "a finite number [m]")
    if plot is not None:
        check_output_path(plot, "--plot", (".png", ".pdf", ".svg"))
    if out is not None:
        check_output_path(out, "--out", (".nc",))

    cfg = _load_config(config) if config is not None else ContactConfig()
    speed = speed_kmh if speed_kmh is not None else (cfg.speed_kmh or DEFAULT_SPEED_KMH)
    dur = duration if duration is not None else (cfg.duration or DEFAULT_DURATION)
    geo = check_choice(
        "--geometry", geometry if geometry is not None else (cfg.geometry or "radial"), ("radial", "envelope")
    )
    h = time_step if time_step is not None else cfg.time_step
    dt_out = output_step if output_step is not None else cfg.output_step

    from railvib.scenario.irregularity import IrregularityConfig
    from railvib.scenario.track import TrackConfig
    from railvib.scenario.vehicle import VehicleConfig

    track_cfg = dict(cfg.track or {})
    if preset is not None:
        track_cfg = {"preset": preset}
    if not track_cfg:
        from railvib.track import DEFAULT_TRACK_PRESET

        track_cfg = {"preset": DEFAULT_TRACK_PRESET}
    veh_cfg = dict(cfg.vehicle or {"preset": "manchester"})
    if vehicle_preset is not None:
        veh_cfg["preset"] = vehicle_preset
    irr_cfg = dict(
        cfg.irregularity
        or {"kind": "fresh_flat", "length_mm": DEFAULT_FLAT_LENGTH_MM, "position": DEFAULT_FLAT_POSITION}
    )
    flat_options = (
        flat_kind is not None or flat_length_mm is not None or flat_depth_mm is not None or flat_position is not None
    )
    if flat_kind is not None:
        kind = {"fresh": "fresh_flat", "rounded": "rounded_flat"}.get(flat_kind)
        if kind is None:
            raise RailvibInputError("--flat-kind", flat_kind, "fresh or rounded")
        irr_cfg["kind"] = kind
        irr_cfg.setdefault("length_mm", DEFAULT_FLAT_LENGTH_MM)
    if flat_length_mm is not None:
        irr_cfg["length_mm"] = flat_length_mm
    if flat_depth_mm is not None:
        irr_cfg["depth_mm"] = flat_depth_mm
    if flat_position is not None:
        irr_cfg["position"] = flat_position
    vehicle = _table(VehicleConfig, veh_cfg, "vehicle").build()
    continuous = _table(TrackConfig, track_cfg, "track").build()
    irr_model = _table(IrregularityConfig, irr_cfg, "irregularity", _FLAT_OPTION_KEYS if flat_options else None)
    try:
        irregularity = irr_model.build(config.parent if config else None)
        if irregularity is not None:
            irregularity.validate(vehicle.wheel().radius)
    except RailvibInputError as exc:
        if flat_options:
            raise _option_error(exc, _FLAT_OPTIONS, "option") from None
        raise _option_error(exc, _FLAT_KEYS, "config") from None

    from railvib.experiments import figure2

    result = figure2(
        continuous, vehicle, irregularity, speed_kmh=speed, duration=dur, geometry=geo, time_step=h, output_step=dt_out
    )
    ds_round, ds_flat = result.no_irregularity, result.flat
    wheel = vehicle.wheel()
    v = speed / 3.6
    irr_meta = ds_flat.attrs["irregularity"] or {}
    typer.echo(
        f"railvib contact: {speed:g} km/h, wheel P = {wheel.static_load / 1e3:.2f} kN, m_w = {wheel.mass:g} kg, "
        f"R = {wheel.radius:g} m, K_H = {wheel.hertz_constant:.3e} N/m^1.5, {geo} geometry, RK4 h = {ds_flat.attrs['time_step']:.3g} s"
    )
    typer.echo(
        f"  no irregularity: force {ds_round.contact_force.min().item() / 1e3:.4f} .. {ds_round.contact_force.max().item() / 1e3:.4f} kN"
    )
    typer.echo(
        f"  {irr_meta.get('kind', 'irregularity')} (L = {1e3 * (irr_meta.get('length') or 0):g} mm, d = {1e3 * (irr_meta.get('depth') or 0):.3f} mm): "
        f"peak {ds_flat.attrs['peak_contact_force'] / 1e3:.1f} kN, lost contact {ds_flat.attrs['lost_contact']} "
        f"({ds_flat.attrs['loss_of_contact_duration'] * 1e3:.2f} ms in {ds_flat.attrs['loss_of_contact_events']} events), "
        f"period 2πR/v = {wheel.circumference / v * 1e3:.1f} ms"
    )
    from railvib.cli._figures import write_paper_outputs

    write_paper_outputs(result, out, plot)
