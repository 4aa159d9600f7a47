"""Train passages: a train of vehicles over fixed track sensors (superposition over wheels).

Per-rail model (docs/architecture.md): one rail is modelled; every axle puts one wheel on it.
:func:`simulate_passage` runs plan -> run interactions -> superpose -> assemble; its choices are
grouped in :class:`ModelOptions`, :class:`ResponseOptions`, :class:`SamplingOptions` and
:class:`ExecutionOptions`. See docs/passage.md.
"""

from railvib.passage.kinematics import SpeedLaw
from railvib.passage.options import ExecutionOptions, ModelOptions, ResponseOptions, SamplingOptions
from railvib.passage.simulate import QUANTITIES, PassagePlan, plan_passage, simulate_passage
from railvib.passage.spectra import band_level_db, third_octave_bands, third_octave_spectrum
from railvib.passage.train import Train, TrainWheel
from railvib.passage.truth import flat_ground_truth, passage_truth

__all__ = [
    "Train",
    "TrainWheel",
    "SpeedLaw",
    "simulate_passage",
    "plan_passage",
    "PassagePlan",
    "ModelOptions",
    "ResponseOptions",
    "SamplingOptions",
    "ExecutionOptions",
    "flat_ground_truth",
    "passage_truth",
    "third_octave_bands",
    "third_octave_spectrum",
    "band_level_db",
    "QUANTITIES",
]
