"""The strains take the rail section the track names (``ContinuousTrack.rail_section``).

``ε_foot = c_f M / EI`` and ``γ = V Q / (I t_w G)``: at the same moment and shear force, a
section with twice the foot distance has twice the foot strain, and three times the first
moment three times the web shear strain.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from railvib.scenario.passage import parse_scenario
from railvib.track import get_track_preset, track_presets
from railvib.track import quantities as tq


def test_presets_name_their_rail():
    for name in track_presets():
        assert get_track_preset(name).rail_section == "60E1"


def test_strains_scale_with_the_tracks_section(monkeypatch):
    base = tq.get_rail_section("60E1")
    other = dataclasses.replace(
        base, name="TEST", foot_distance=2 * base.foot_distance, first_moment=3 * base.first_moment
    )
    monkeypatch.setitem(tq.RAIL_SECTIONS, "TEST", lambda: other)
    track = get_track_preset("mpe2017")
    mine = dataclasses.replace(track, rail_section="TEST")
    f, x = np.array([5.0, 80.0, 400.0]), np.array([0.0, 0.4, 1.3])
    for quantity, ratio in (("rail_foot_bending_strain", 2.0), ("rail_web_shear_strain", 3.0)):
        a = tq.transfer_grid(track, quantity, f, x, "causal")
        b = tq.transfer_grid(mine, quantity, f, x, "causal")
        np.testing.assert_allclose(b, ratio * a, rtol=1e-12)
    # the moment itself does not depend on the section
    np.testing.assert_allclose(
        tq.transfer_grid(mine, "rail_bending_moment", f, x, "causal"),
        tq.transfer_grid(track, "rail_bending_moment", f, x, "causal"),
        rtol=1e-12,
    )


def test_rail_section_is_a_track_key():
    small = {
        "track": {
            "bending_stiffness": 6.4e6,
            "rail_mass": 60.0,
            "pad_stiffness": 5e8,
            "pad_loss_factor": 0.25,
            "sleeper_mass": 270.0,
            "ballast_stiffness": 8e7,
            "ballast_loss_factor": 1.0,
            "rail_section": "60E1",
        }
    }
    import tomllib
    from pathlib import Path

    d = tomllib.loads((Path(__file__).parents[1] / "data" / "small_scenario.toml").read_text(encoding="utf-8"))
    d.update(small)
    assert parse_scenario(d).track.build().rail_section == "60E1"
    d["track"]["rail_section"] = "UIC99"
    with pytest.raises(Exception, match="rail_section"):
        parse_scenario(d)
