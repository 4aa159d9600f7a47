"""
A train passage built in Python (no scenario file)
==================================================

Two coaches, a flat, three sensors.

    python examples/passage_from_python.py [--quick] [--output-dir DIR]

Writes passage.nc and passage.png. ``--quick`` runs one coach at a 2 kHz record.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import railvib
from railvib.io import write_dataset
from railvib.irregularity import FreshFlat
from railvib.passage import SamplingOptions, Train, simulate_passage
from railvib.plotting.passage import plot_passage
from railvib.vehicle import manchester_benchmark

p = argparse.ArgumentParser()
p.add_argument("--quick", action="store_true")
p.add_argument("--output-dir", type=Path, default=Path("."))
args = p.parse_args()

coach = manchester_benchmark()  # Iwnicki (1998) benchmark vehicle, per rail
n_coaches = 1 if args.quick else 2
# NOTE: Train takes 0-BASED wheel indices, while `axle` in a TOML scenario and the `wheel`
# coordinate of the result are 1-BASED: {1: ...} here is axle 2 (= `axle = 2` in a scenario,
# `ds.sel(wheel=2)` in the result). A 50 mm fresh flat, its centre 0.5 m of arc from the mark.
train = Train((coach,) * n_coaches, {1: (FreshFlat(0.05, position=0.5),)})
track = railvib.get_track_preset("mpe2017")

ds = simulate_passage(
    track,
    train,
    speed=80 / 3.6,
    sensors=[0.0, 2.5, 5.0],
    sampling=SamplingOptions(output_step=5e-4 if args.quick else 2e-4),
)
print(f"{ds.sizes['wheel']} wheels, lead-in {ds.attrs['lead_in']:.1f} m, record {float(ds.time[-1]):.2f} s")
print("impact times of the flat near each sensor [s]:", ds["impact_time_at_sensor"].values[0].round(4))
print(
    f"peak contact force {float(ds.contact_force.max()) / 1e3:.0f} kN (static {float(ds.static_load[0]) / 1e3:.1f} kN)"
)

args.output_dir.mkdir(parents=True, exist_ok=True)
write_dataset(ds, args.output_dir / "passage.nc")
axes = plot_passage(ds)
axes.flat[0].get_figure().savefig(args.output_dir / "passage.png", dpi=90)
plt.close("all")
print("wrote", args.output_dir / "passage.nc", "and", args.output_dir / "passage.png")
