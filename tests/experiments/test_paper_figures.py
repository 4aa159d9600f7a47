"""The paper's figure set-ups (railvib.experiments): the models they use and say they use, and
what their results hold."""

from __future__ import annotations

import numpy as np
import pytest

from railvib.experiments import figure1, figure2, figure3
from railvib.results import schema_problems


@pytest.fixture(scope="module")
def fig3():
    return figure3(duration=0.4, sample_rate=2000.0)


def test_figure1_fits_the_paper_band_and_says_paper_profile():
    r = figure1()
    assert r.frequency[0] == 10.0 and r.frequency[-1] == 500.0
    # the 2-DOF fit over its band: within the few dB the paper's Figure 1 shows
    assert r.twodof.fit_report.worst_amplitude_error_db < 3.0
    assert "paper profile" in r.title and "Figure 1" in r.title
    assert not schema_problems(r.to_dataset(), "receptance")


def test_figure2_runs_the_paper_profile():
    r = figure2(duration=0.1)
    for ds in (r.no_irregularity, r.flat):
        assert ds.attrs["track_model"] == "2dof" and ds.attrs["contact_geometry"] == "radial"
        assert ds.attrs["profile"] == "paper"
    # the round wheel stays at its static load; the flat strikes harder (paper Figure 2)
    p = r.no_irregularity.attrs["static_load"]
    assert np.abs(r.no_irregularity.contact_force.values - p).max() < 1e-6 * p
    assert r.flat.attrs["peak_contact_force"] > 1.5 * p
    assert "paper profile" in r.title and "radial" in r.title
    assert not schema_problems(r.to_dataset(), "figure2")


def test_figure3_shows_the_default_causal_model_with_the_paper_model_overlaid(fig3):
    assert fig3.kernel.damping == "causal" and fig3.overlay_kernel.damping == "hysteretic"
    assert "default model (causal damping)" in fig3.title
    assert "paper's model (hysteretic damping) overlaid" in fig3.title
    assert "paper profile" in fig3.title  # the contact forces
    # the round wheel under the default model is its steady moving-load bowl (the run starts in
    # equilibrium at a constant force): an independent check through the 2-DOF contact run
    u = fig3.responses[0].rail_displacement.values[0]
    assert np.abs(u - fig3.steady).max() <= 2e-3 * np.abs(fig3.steady).max()
    assert not schema_problems(fig3.to_dataset(), "figure3")


def test_plot_paper_figure_titles_the_model(fig3):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from railvib.plotting.paper import plot_paper_figure

    axes = plot_paper_figure(fig3)
    fig = axes[0].figure
    try:
        assert fig.get_suptitle() == fig3.title
        labels = [t.get_text() for t in axes[1].get_legend().get_texts()]
        assert any("default model (causal damping)" in t for t in labels)
        assert any("paper's model (hysteretic damping)" in t for t in labels)
    finally:
        plt.close(fig)
