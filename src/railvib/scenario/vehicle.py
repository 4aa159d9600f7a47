"""The ``[vehicle]`` table (or ``[[train.vehicles]]`` entries): a preset with optional overrides.

::

    [vehicle]
    preset = "manchester"        # see railvib.vehicle.vehicle_presets()
    body_mass = 32000.0          # optional overrides, SI: [kg], [m], [N/m], [N s/m], [Pa]
    wheel_radius = 0.46

Without ``preset`` every geometric and mass key must be given. Unknown keys are rejected.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import model_validator

from railvib.scenario._schema import Range, ScenarioModel

__all__ = ["VehicleConfig"]

_MASS = Annotated[float, Range(1.0, 2e5, "kg")]
_SPACING = Annotated[float, Range(0.1, 100.0, "m")]

_REQUIRED = (
    "body_mass",
    "bogie_mass",
    "wheelset_mass",
    "bogie_centre_spacing",
    "axle_spacing",
    "length",
    "wheel_radius",
    "primary_stiffness",
    "primary_damping",
)


class VehicleConfig(ScenarioModel):
    """A :class:`railvib.vehicle.Vehicle` from a preset name and/or explicit SI values.

    Every number has the range that makes sense for a rail vehicle (a 1e308 m coach is a
    typing error, not a train); the message of a value outside it gives the range.
    """

    preset: str | None = None
    body_mass: _MASS | None = None
    bogie_mass: _MASS | None = None
    wheelset_mass: _MASS | None = None
    bogie_centre_spacing: _SPACING | None = None
    axle_spacing: Annotated[float, Range(0.1, 20.0, "m")] | None = None
    length: Annotated[float, Range(1.0, 100.0, "m")] | None = None
    wheel_radius: Annotated[float, Range(0.05, 2.0, "m")] | None = None
    primary_stiffness: Annotated[float, Range(1000.0, 10000000000.0, "N/m")] | None = None
    primary_damping: Annotated[float, Range(0.0, 100000000.0, "N s/m")] | None = None
    rail_crown_radius: Annotated[float, Range(0.01, 100.0, "m")] | None = None
    youngs_modulus: Annotated[float, Range(1000000000.0, 1000000000000.0, "Pa")] | None = None
    poisson_ratio: Annotated[float, Range(0.0, 0.5, "-", hi_open=True)] | None = None
    hertz_constant: Annotated[float, Range(100000000.0, 10000000000000.0, "N/m^1.5")] | None = None
    name: str | None = None

    @model_validator(mode="after")
    def _complete(self) -> VehicleConfig:
        if self.preset is None:
            missing = [k for k in _REQUIRED if getattr(self, k) is None]
            if missing:
                raise ValueError(f"without a preset, {', '.join(missing)} must be given")
        else:
            from railvib.vehicle import vehicle_presets

            if self.preset not in vehicle_presets():
                raise ValueError(f"unknown vehicle preset {self.preset!r}; known: {', '.join(vehicle_presets())}")
        return self

    def build(self):
        """The :class:`railvib.vehicle.Vehicle` (raises RailvibInputError on inconsistent values)."""
        from dataclasses import replace

        from railvib.vehicle import Vehicle, get_vehicle_preset

        values = {k: v for k, v in self.model_dump(exclude={"preset"}).items() if v is not None}
        if self.preset is not None:
            return replace(get_vehicle_preset(self.preset), **values)
        return Vehicle(**values)
