"""
The paper's Figures 1, 2 and 3
==============================

The figure set-ups of ``railvib.experiments`` (the ones ``railvib receptance``, ``railvib
contact`` and ``railvib response`` run): the continuous track and its 2-DOF fit (Figure 1), the
contact force of a wheel with a flat on the paper profile (Figure 2), and the rail deflection at a
fixed point (Figure 3: the default model's causal damping, the paper's hysteretic model overlaid).

    python examples/paper_figures.py [--quick] [--output-dir DIR]

Writes figure1.png, figure2.png, figure3.png. ``--quick`` runs Figures 2 and 3 for a shorter time
at a 2 kHz response.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from railvib.experiments import figure1, figure2, figure3
from railvib.plotting.paper import plot_paper_figure

p = argparse.ArgumentParser()
p.add_argument("--quick", action="store_true")
p.add_argument("--output-dir", type=Path, default=Path("."))
args = p.parse_args()

results = {
    "figure1": figure1(),
    "figure2": figure2(duration=0.2 if args.quick else 0.5),
    "figure3": figure3(duration=0.4 if args.quick else 1.0, sample_rate=2000.0 if args.quick else 10_000.0),
}
fig2 = results["figure2"]
print(f"Figure 2: peak contact force with the flat {fig2.flat.attrs['peak_contact_force'] / 1e3:.1f} kN")
fig3 = results["figure3"]
print(f"Figure 3: {fig3.labels[0]}, {fig3.labels[1]} overlaid")
for name, result in results.items():
    axes = plot_paper_figure(result)
    axes[0].figure.savefig(args.output_dir / f"{name}.png", dpi=90)
    print(f"wrote {args.output_dir / name}.png")
plt.show()
