"""Files: results in NetCDF (complex values as re/im pairs), CSV and MAT, always written
atomically; readers of measured wheel profiles and rail roughness (CSV)."""

from railvib.io.atomic import atomic_path, check_output_path, save_figure
from railvib.io.irregularity import read_measured_profile, read_rail_roughness
from railvib.io.netcdf import read_dataset, write_dataset

__all__ = [
    "atomic_path",
    "check_output_path",
    "save_figure",
    "write_dataset",
    "read_dataset",
    "read_measured_profile",
    "read_rail_roughness",
]
