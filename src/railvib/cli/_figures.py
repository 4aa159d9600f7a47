"""Writing a paper figure's data and drawing (``railvib receptance``, ``contact``, ``response``)."""

from __future__ import annotations

from pathlib import Path

import typer


def save_paper_figure(result, path: Path, dpi: int) -> None:
    """Draw an experiment's result (:func:`railvib.plotting.paper.plot_paper_figure`) to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from railvib.io import save_figure
    from railvib.plotting.paper import plot_paper_figure

    fig = plot_paper_figure(result)[0].figure
    try:
        save_figure(fig, path, dpi=dpi)
    finally:
        plt.close(fig)


def write_paper_outputs(result, out: Path | None, plot: Path | None, dpi: int = 130) -> None:
    """The result's Dataset to ``out`` (NetCDF) and its figure to ``plot``, each if given."""
    if out is not None:
        from railvib.io import write_dataset

        write_dataset(result.to_dataset(), out)
        typer.echo(f"  wrote {out}")
    if plot is not None:
        save_paper_figure(result, plot, dpi)
        typer.echo(f"  wrote {plot}")
