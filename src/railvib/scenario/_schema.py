"""Building blocks of every scenario table: one base model, one way to give a number its range.

Every table of a scenario file is a :class:`ScenarioModel` (``extra="forbid"``, strict types,
frozen), and every number in it is declared with a :class:`Range`, the range of values that
makes physical sense, with its unit (:func:`bounded` builds the same type in one call)::

    class VehicleConfig(ScenarioModel):
        length: Annotated[float, Range(1.0, 100.0, "m")] | None = None

A value outside it is one line naming the key as written in the file, the value and the range
(``train.vehicles.0.length = 1e+308: must be a number in [1, 100] m``). NaN and ±inf are never
in a range; integers are checked as integers (a seed of 10**30 is refused, not rounded).

As a last guard, :class:`ScenarioModel` checks every value of every field, including keys
declared without :func:`bounded`: no NaN or infinity, no magnitude above :data:`MAX_MAGNITUDE`,
no list longer than :data:`MAX_ITEMS`, no string longer than :data:`MAX_TEXT`. A test walks the
whole schema and requires every numeric key to have a declared range (:func:`numeric_fields`).
"""

from __future__ import annotations

import math
import re
import typing
from dataclasses import dataclass
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ConfigDict, GetCoreSchemaHandler, ValidationInfo, field_validator
from pydantic_core import PydanticCustomError, core_schema

__all__ = [
    "ScenarioModel",
    "Range",
    "bounded",
    "given",
    "numeric_fields",
    "key_path",
    "MAX_MAGNITUDE",
    "MAX_ITEMS",
    "MAX_TEXT",
]

#: Largest magnitude of any number in a scenario, whatever its key (a last guard, not a range).
MAX_MAGNITUDE = 1e15
#: Longest list accepted for any key.
MAX_ITEMS = 100_000
#: Longest string accepted for any key [characters].
MAX_TEXT = 10_000


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def key_path(loc) -> str:
    """A key as written in TOML from an error location: ``train.vehicles.0.length``.

    List indices are kept (``0`` is the first entry); a key that is not a bare TOML key is
    quoted as it must be in the file (``"x.y"``, ``"axle "``).
    """
    parts = []
    for p in loc:
        text = str(p)
        parts.append(text if isinstance(p, int) or _BARE_KEY.fullmatch(text) else '"' + text.replace('"', '\\"') + '"')
    return ".".join(parts)


def _g(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class Range:
    """The values a scenario number may take: ``lo ≤ x ≤ hi`` (``<`` where open) [unit]."""

    lo: float
    hi: float
    unit: str = ""
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def text(self) -> str:
        """``a number in (0, 100] m`` / ``an integer in [0, 4294967295]``."""
        what = "an integer" if self.integer else "a number"
        g = (lambda x: str(int(x))) if self.integer else _g
        span = f"{'(' if self.lo_open else '['}{g(self.lo)}, {g(self.hi)}{')' if self.hi_open else ']'}"
        return f"{what} in {span}" + (f" {self.unit}" if self.unit else "")

    def __post_init__(self) -> None:
        object.__setattr__(self, "lo", float(self.lo))
        object.__setattr__(self, "hi", float(self.hi))

    def __get_pydantic_core_schema__(self, source: Any, handler: GetCoreSchemaHandler) -> core_schema.CoreSchema:
        # pydantic metadata: the value is checked after its type, as an AfterValidator would
        return core_schema.no_info_after_validator_function(self, handler(source))

    def contains(self, x: float) -> bool:
        if isinstance(x, float) and not math.isfinite(x):
            return False
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def __call__(self, value):
        if not self.contains(value):
            raise PydanticCustomError("range", "must be {allowed}", {"allowed": self.text()})
        return value


def bounded(
    lo: float, hi: float, unit: str = "", *, lo_open: bool = False, hi_open: bool = False, integer: bool = False
):
    """A float (or int) type restricted to a physical range, for a scenario field.

    Parameters
    ----------
    lo, hi : float
        Bounds, in the unit of the key (the unit it is written in, e.g. mm for ``*_mm``).
    unit : str
        Unit for the message (``"m"``, ``"kg"``, ``"N/m^2"``, ``"-"``...).
    lo_open, hi_open : bool
        Exclude the bound itself.
    integer : bool
        An integer key (a seed, an axle number).
    """
    rng = Range(lo, hi, unit, lo_open, hi_open, integer)
    return Annotated[int if integer else float, rng]


def _guard(value: Any, depth: int = 0) -> None:
    """Raise for a value no key may hold (non-finite, huge, too long), whatever its type."""
    if isinstance(value, bool) or value is None:
        return
    if isinstance(value, float):
        if not math.isfinite(value):
            raise PydanticCustomError("finite", "must be a finite number (no NaN or inf)")
        if abs(value) > MAX_MAGNITUDE:
            raise PydanticCustomError("magnitude", "must be a number of magnitude <= {m:g}", {"m": MAX_MAGNITUDE})
    elif isinstance(value, int):
        if abs(value) > MAX_MAGNITUDE:
            raise PydanticCustomError("magnitude", "must be an integer of magnitude <= {m:g}", {"m": MAX_MAGNITUDE})
    elif isinstance(value, str):
        if len(value) > MAX_TEXT:
            raise PydanticCustomError("length", "must be a text of at most {n} characters", {"n": MAX_TEXT})
    elif isinstance(value, (list, tuple)):
        if len(value) > MAX_ITEMS:
            raise PydanticCustomError("length", "must be a list of at most {n} items", {"n": MAX_ITEMS})
        if depth < 4:
            for v in value:
                _guard(v, depth + 1)


class ScenarioModel(BaseModel):
    """Base of every scenario table: unknown keys are errors, "120" is not a number, frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)

    @field_validator("*", mode="after")
    @classmethod
    def _no_runaway_value(cls, value, info: ValidationInfo):
        _guard(value)
        return value


_T = TypeVar("_T")


def given(value: _T | None) -> _T:
    """A key the table's own validator has required (of its ``kind``, or filled in from the
    model profile): never None once the table is valid."""
    if value is None:  # pragma: no cover - the validators make this unreachable
        raise AssertionError("a key required by its table's validator is missing")
    return value


def _ranges(annotation) -> list[Range]:
    return [m for m in getattr(annotation, "__metadata__", ()) if isinstance(m, Range)]


def numeric_fields(model: type[BaseModel], prefix: str = "") -> dict[str, list[Range]]:
    """Every numeric key below ``model`` (dotted, ``[]`` for lists) -> the ranges declared on it.

    Used by the tests to require a range on every number of the scenario schema.
    """
    out: dict[str, list[Range]] = {}
    for name, info in model.model_fields.items():
        key = f"{prefix}{name}"
        stack, ranges, numeric, seen_models = [info.annotation], list(_ranges(info.annotation)), False, []
        for m in info.metadata:
            if isinstance(m, Range):
                ranges.append(m)
        while stack:
            a = stack.pop()
            if isinstance(a, type) and issubclass(a, BaseModel):
                seen_models.append(a)
                continue
            ranges.extend(_ranges(a))
            if a in (float, int):
                numeric = True
            stack.extend(x for x in typing.get_args(a) if x is not type(None))
        if numeric:
            out[key] = ranges
        for sub in seen_models:
            out.update(numeric_fields(sub, key + "."))
    return out
