"""Real records in: a CSV or MAT file of measured channels plus a small description (TOML or
JSON) becomes a record in the contract's layout (docs/records.md).

The description::

    sample_rate = 10000.0            # [Hz]; or time_column = "t" (uniform samples)
    source = "site A, 2024-03-01"    # optional, stored in the record
    [[channels]]
    name = "SG1"                     # channel name in the record
    column = "sg_left"               # CSV header / MAT variable (default: name)
    position = 20.0                  # [m] along the rail, train towards +x
    quantity = "rail_foot_bending_strain"
    units = "microstrain"            # converted to the quantity's SI unit
    scale = 1.0                      # optional calibration factor
    [axle_counter]                   # optional
    position = 15.0                  # [m]
    times = [0.512, 0.601]           # [s] from the first sample; or column = "<MAT variable>"

Everything is checked before anything is written; an error is one line naming the key of the
description (``channels.1.column = 'x'``) or the data file, the value and what is allowed.
"""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator
from pydantic_core import PydanticCustomError

from railvib._validation import RailvibInputError
from railvib.results import MeasuredQuantity
from railvib.sensors.record import RECORD_QUANTITIES, make_record

__all__ = ["import_record", "read_description", "UNIT_FACTORS", "RecordDescription"]

_STRICT = ConfigDict(extra="forbid", frozen=True, strict=True)
_Finite = dict(allow_inf_nan=False)

#: Units accepted per SI unit of a quantity, and their factor to it.
UNIT_FACTORS = {
    "m": {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "micrometre": 1e-6},
    "m s-1": {"m s-1": 1.0, "m/s": 1.0, "mm s-1": 1e-3, "mm/s": 1e-3},
    "m s-2": {"m s-2": 1.0, "m/s2": 1.0, "m/s^2": 1.0, "mm s-2": 1e-3, "mm/s2": 1e-3, "g": 9.80665},
    "1": {"1": 1.0, "m/m": 1.0, "microstrain": 1e-6, "ue": 1e-6, "µε": 1e-6, "um/m": 1e-6, "µm/m": 1e-6},
}


class ChannelDescription(BaseModel):
    """``[[channels]]``: one measured channel."""

    model_config = _STRICT

    name: str = Field(min_length=1)
    column: str | None = None
    position: Annotated[float, Field(**_Finite)]
    quantity: MeasuredQuantity
    units: str
    scale: Annotated[float, Field(**_Finite)] = 1.0

    @model_validator(mode="after")
    def _units(self) -> ChannelDescription:
        si = RECORD_QUANTITIES[self.quantity]
        if self.units not in UNIT_FACTORS[si]:
            raise PydanticCustomError(
                "units",
                "units = '{u}' cannot measure {q}: must be one of {allowed}",
                {"u": self.units, "q": self.quantity, "allowed": ", ".join(UNIT_FACTORS[si])},
            )
        return self


class AxleCounterDescription(BaseModel):
    """``[axle_counter]``: its position and the axle passing times (inline, or a MAT variable)."""

    model_config = _STRICT

    position: Annotated[float, Field(**_Finite)]
    times: list[Annotated[float, Field(**_Finite)]] | None = None
    column: str | None = None

    @model_validator(mode="after")
    def _one(self) -> AxleCounterDescription:
        if (self.times is None) == (self.column is None):
            raise PydanticCustomError("axle_counter", "give times (a list [s]) or column (a MAT variable), one of them")
        return self


class RecordDescription(BaseModel):
    """The description of a measured record (module docstring)."""

    model_config = _STRICT

    sample_rate: Annotated[float, Field(gt=0, **_Finite)] | None = None
    time_column: str | None = None
    source: str = "imported"
    channels: list[ChannelDescription] = Field(min_length=1)
    axle_counter: AxleCounterDescription | None = None

    @model_validator(mode="after")
    def _rate(self) -> RecordDescription:
        if self.sample_rate is None and self.time_column is None:
            raise PydanticCustomError(
                "sample_rate", "give sample_rate [Hz] or time_column (the data's time column [s])"
            )
        return self

    @field_validator("channels")
    @classmethod
    def _distinct(cls, channels):
        names = [c.name for c in channels]
        if len(set(names)) != len(names):
            raise PydanticCustomError("channels", "channel names must be distinct (got {n})", {"n": ", ".join(names)})
        return channels


def read_description(path: str | os.PathLike) -> RecordDescription:
    """Read and validate a description file (``.toml`` or ``.json``)."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise RailvibInputError(
                str(path), "invalid JSON", f"a JSON object ({exc.msg} at line {exc.lineno})"
            ) from None
    elif path.suffix.lower() == ".toml":
        data = tomllib.loads(text)
    else:
        raise RailvibInputError("description", str(path), "a .toml or .json file")
    if not isinstance(data, dict):
        raise RailvibInputError(str(path), type(data).__name__, "a table / JSON object of keys")
    return RecordDescription.model_validate(data)


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    """Columns of a CSV file with one header row (``#`` lines are comments), by header name."""
    lines = [
        (k, ln)
        for k, ln in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise RailvibInputError(str(path), "empty", "a CSV file with a header row and data rows")
    header = [h.strip() for h in lines[0][1].split(",")]
    if len(set(header)) != len(header):
        raise RailvibInputError(f"{path}: header", header, "distinct column names")
    rows = []
    for k, ln in lines[1:]:
        cells = ln.split(",")
        if len(cells) != len(header):
            raise RailvibInputError(
                f"{path}: line {k}", ln[:60], f"{len(header)} comma-separated values like the header"
            )
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise RailvibInputError(f"{path}: line {k}", ln[:60], "numbers only") from None
    if not rows:
        raise RailvibInputError(str(path), "no data rows", "a CSV file with a header row and data rows")
    data = np.array(rows, dtype=float)
    return {h: data[:, i] for i, h in enumerate(header)}


def _read_mat(path: Path) -> dict[str, np.ndarray]:
    from scipy.io import loadmat

    try:
        m = loadmat(path, squeeze_me=True)
    except Exception as exc:  # whatever scipy trips over, it is not a MAT file
        raise RailvibInputError(
            str(path), "unreadable", f"a MATLAB .mat file ({str(exc).splitlines()[0][:100]})"
        ) from None
    out = {}
    for k, v in m.items():
        if k.startswith("__"):
            continue
        a = np.asarray(v)
        if a.dtype.kind in "iuf" and a.ndim <= 1:
            out[k] = a.astype(float).reshape(-1)
    return out


def _column(data: dict, name: str, field: str, path: Path) -> np.ndarray:
    if name not in data:
        raise RailvibInputError(field, name, f"a column of {path.name} (it has {', '.join(list(data)[:12]) or 'none'})")
    return data[name]


def import_record(data_path: str | os.PathLike, description):
    """A record Dataset from measured data and its description.

    Parameters
    ----------
    data_path : str or path-like
        ``.csv`` (header row, one column per channel) or ``.mat`` (one vector per channel).
    description : RecordDescription or str or path-like
        The description, or its file (``.toml`` / ``.json``).

    Returns
    -------
    xarray.Dataset
        In the record layout; channels converted to SI, times from the first sample.

    Raises
    ------
    RailvibInputError
        One line: a missing column, channels of different lengths, a non-uniform time column,
        a sample rate that disagrees with it, non-finite values, axle times outside the record.
    """
    desc = description if isinstance(description, RecordDescription) else read_description(description)
    path = Path(data_path)
    if not path.exists():
        raise FileNotFoundError(2, "No such file", str(path))
    suffix = path.suffix.lower()
    if suffix == ".csv":
        data = _read_csv(path)
    elif suffix == ".mat":
        data = _read_mat(path)
    else:
        raise RailvibInputError("data", str(path), "a .csv or .mat file")
    rows: list[np.ndarray] = []
    n = 0
    for i, c in enumerate(desc.channels):
        col = c.column or c.name
        x = _column(data, col, f"channels.{i}.column", path)
        if i == 0:
            n = x.size
        elif x.size != n:
            raise RailvibInputError(f"channels.{i}.column", col, f"{n} samples like channels.0 (it has {x.size})")
        if not np.all(np.isfinite(x)):
            k = int(np.nonzero(~np.isfinite(x))[0][0])
            raise RailvibInputError(f"channels.{i}.column", col, f"finite values (sample {k} is {x[k]})")
        rows.append(x * (UNIT_FACTORS[RECORD_QUANTITIES[c.quantity]][c.units] * c.scale))
    if n < 2:
        raise RailvibInputError(
            "channels.0.column", desc.channels[0].column or desc.channels[0].name, "at least 2 samples"
        )
    fs = desc.sample_rate
    t0 = 0.0
    if desc.time_column is not None:
        t = _column(data, desc.time_column, "time_column", path)
        if t.size != n:
            raise RailvibInputError("time_column", desc.time_column, f"{n} samples like the channels (it has {t.size})")
        dt = np.diff(t)
        step = float(np.median(dt)) if dt.size else 0.0
        if step <= 0 or np.max(np.abs(dt - step)) > 1e-3 * step:
            raise RailvibInputError("time_column", desc.time_column, "uniform, increasing sample times [s]")
        fs_t = 1.0 / step
        if fs is not None and abs(fs_t - fs) > 1e-3 * fs:
            raise RailvibInputError("sample_rate", fs, f"the rate of time_column {desc.time_column!r}, {fs_t:.6g} Hz")
        fs = fs if fs is not None else float(f"{fs_t:.9g}")
        t0 = float(t[0])
    if fs is None:  # pragma: no cover - the description requires sample_rate or time_column
        raise RailvibInputError("sample_rate", None, "given, or a time_column")
    ac_time = ac_pos = None
    if desc.axle_counter is not None:
        a = desc.axle_counter
        ac_pos = a.position
        times = (
            np.asarray(a.times, dtype=float)
            if a.times is not None
            else _column(data, str(a.column), "axle_counter.column", path)
        )
        ac_time = np.sort(times - t0) if a.column is not None and desc.time_column is not None else np.sort(times)
        duration = (n - 1) / fs
        if ac_time.size and (ac_time[0] < 0 or ac_time[-1] > duration):
            raise RailvibInputError(
                "axle_counter.times", ac_time.tolist(), f"inside the record, 0 to {duration:g} s from the first sample"
            )
    return make_record(
        np.vstack(rows),
        fs,
        [c.name for c in desc.channels],
        [c.position for c in desc.channels],
        [c.quantity for c in desc.channels],
        axle_counter_time=ac_time,
        axle_counter_position=ac_pos,
        channel_attrs={
            "channel_source_units": (
                [c.units for c in desc.channels],
                {"long_name": "units of the channel in the imported file"},
            ),
            "channel_source_column": (
                [c.column or c.name for c in desc.channels],
                {"long_name": "column of the imported file"},
            ),
        },
        attrs={"source": desc.source, "imported_from": path.name, "start_time_in_file": t0},
    )
