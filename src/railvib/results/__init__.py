"""Results: the schema of every variable railvib produces, the Dataset builders, what files keep.

* :mod:`railvib.results.schema`: one table of every variable (name, units, long name, dims per
  kind of result);
* :mod:`railvib.results.build`: the builders of contact-run, rail-response, passage, record and
  receptance Datasets, and :func:`schema_problems`;
* :mod:`railvib.results.attrs`: the run-dependent (volatile) attributes that no file keeps.
"""

from railvib.results.attrs import is_volatile_attr, persistent_attrs
from railvib.results.build import (
    build_dataset,
    contact_dataset,
    contacts_dataset,
    passage_dataset,
    receptance_dataset,
    record_dataset,
    response_dataset,
    schema_problems,
    windows_dataset,
)
from railvib.results.schema import (
    KINDS,
    MEASURED_QUANTITIES,
    UNITS_PER_CHANNEL,
    VARIABLES,
    MeasuredQuantity,
    Variable,
    dims_of,
    variable_attrs,
)

__all__ = [
    "VARIABLES",
    "KINDS",
    "UNITS_PER_CHANNEL",
    "MEASURED_QUANTITIES",
    "MeasuredQuantity",
    "Variable",
    "dims_of",
    "variable_attrs",
    "build_dataset",
    "contact_dataset",
    "contacts_dataset",
    "response_dataset",
    "passage_dataset",
    "record_dataset",
    "windows_dataset",
    "receptance_dataset",
    "schema_problems",
    "is_volatile_attr",
    "persistent_attrs",
]
