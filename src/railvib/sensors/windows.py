"""Per-axle windows of a record: which stretch of each channel belongs to which axle.

The axles' passing times and speeds are found by :func:`railvib.sensors.axles.find_axles` (the
method the detector uses too): from the record's axle counter (``axle_counter_time``) when it
has one, and from the quasi-static signal of the channels — the rail bowl's curvature, which
peaks narrowly under each wheel (foot bending strain directly; displacement differentiated twice,
``ü = v² u''``; web shear strain integrated once), smoothed over a fixed length of track so that
the two axles of a bogie stay apart at every speed. The speed of each axle follows from the
delay of its peak between channels at different positions (or between the axle counter and a
channel), ``v = Δx / Δt``; the distance between consecutive axles from their passing times and
speeds, ``d_k = (t_{k+1} − t_k)(v_k + v_{k+1})/2``. Each axle's window at a channel is centred
on its passing time there and ends half way to the neighbouring axles.

References
----------
.. [1] M. Hetényi, *Beams on Elastic Foundation*, University of Michigan Press, 1946 (the
   deflection and bending moment under a point load on a Winkler beam have their extreme under
   the load; the bending moment changes sign at ``x = π/(4β)``, the deflection at ``3π/(4β)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railvib._validation import check_positive

__all__ = ["AxleWindows", "axle_windows"]


@dataclass(frozen=True)
class AxleWindows:
    """Axles found in a record, their speeds and spacings, and one window per (axle, channel).

    Attributes
    ----------
    method : str
        ``"axle_counter"`` or ``"peaks"``.
    reference_position : float
        Position [m] at which ``axle_time`` is given (the axle counter's, or a channel's).
    axle_time : ndarray (axle,)
        Passing time of each axle at ``reference_position`` [s].
    axle_speed : ndarray (axle,)
        Speed of each axle [m/s].
    axle_spacing : ndarray (axle - 1,)
        Distance from each axle to the next one [m].
    passage_time : ndarray (axle, channel)
        Passing time of each axle at each channel's position [s].
    window_start, window_stop : ndarray (axle, channel)
        Window of each axle at each channel [s] (``start <= t < stop``).
    channels : tuple of str
    """

    method: str
    reference_position: float
    axle_time: np.ndarray
    axle_speed: np.ndarray
    axle_spacing: np.ndarray
    passage_time: np.ndarray
    window_start: np.ndarray
    window_stop: np.ndarray
    channels: tuple

    @property
    def n_axles(self) -> int:
        return int(self.axle_time.size)

    def window(self, record, axle: int, channel: str):
        """The record's signal of ``channel`` in the window of ``axle`` (1-based) as a DataArray."""
        c = self.channels.index(channel)
        k = axle - 1
        sig = record["signal"].sel(channel=channel)
        t = record["time"].values
        inside = (t >= self.window_start[k, c]) & (t < self.window_stop[k, c])
        return sig.isel(time=np.nonzero(inside)[0])

    def to_dataset(self):
        """The windows as an xarray Dataset over ``axle`` (1-based) and ``channel`` (schema kind ``"windows"``)."""
        from railvib.results import windows_dataset

        return windows_dataset(
            {
                "axle_time": self.axle_time,
                "axle_speed": self.axle_speed,
                "axle_spacing": np.append(self.axle_spacing, np.nan),
                "passage_time": self.passage_time,
                "window_start": self.window_start,
                "window_stop": self.window_stop,
            },
            {"axle": np.arange(1, self.n_axles + 1), "channel": np.asarray(self.channels, dtype=str)},
            {"method": self.method, "reference_position": self.reference_position},
            extra={"axle_time": {"reference_position": self.reference_position}},
        )


def axle_windows(
    record, *, smoothing: float | None = None, lowpass: float | None = None, prominence: float = 0.3
) -> AxleWindows:
    """Split a record into one window per axle (see the module docstring).

    Parameters
    ----------
    record : xarray.Dataset
        A record (docs/records.md). Needs, for the speed, two positions: quasi-static channels
        (strain, displacement, velocity; accelerations as a last resort) at two positions, or
        the axle counter and one channel.
    smoothing : float, optional
        Standard deviation [m of travel] of the Gaussian smoothing of the quasi-static signal;
        by default the quantity's :data:`railvib.sensors.axles.AXLE_SMOOTHING`.
    lowpass : float, optional
        Half-power corner [Hz] of that smoothing instead (the same at every speed).
    prominence : float
        Smallest peak prominence, relative to the highest peak [-].

    Returns
    -------
    AxleWindows

    Raises
    ------
    RailvibInputError
        When the record lacks what is needed (no second position, no axle seen).
    """
    from railvib.sensors.axles import find_axles
    from railvib.sensors.record import validate_record

    validate_record(record)
    if smoothing is not None:
        check_positive("smoothing", smoothing, "m")
    if lowpass is not None:
        check_positive("lowpass", lowpass, "Hz")
    names = [str(c) for c in record["channel"].values]
    pos = np.asarray(record["channel_position"].values, dtype=float)
    counter_t = counter_x = None
    if "axle_counter_time" in record:
        counter_t = np.asarray(record["axle_counter_time"].values, dtype=float)
        counter_x = float(record["axle_counter_time"].attrs["position"])
    track = find_axles(
        np.asarray(record["signal"].values, dtype=float),
        pos,
        [str(q) for q in record["channel_quantity"].values],
        float(record.attrs["sample_rate"]),
        counter_t,
        counter_x,
        smoothing=smoothing,
        cutoff=lowpass,
        prominence=prominence,
    )
    method = "axle_counter" if counter_t is not None and counter_t.size else "peaks"
    passage = track.time_at(pos)  # (axle, channel)
    n = track.n_axles
    start, stop = np.empty_like(passage), np.empty_like(passage)
    for c in range(passage.shape[1]):
        t = passage[:, c]
        if n == 1:
            start[:, c], stop[:, c] = t - 0.5, t + 0.5  # [s]: one axle, half a second each side
            continue
        mid = 0.5 * (t[1:] + t[:-1])
        start[:, c] = np.concatenate([[t[0] - 0.5 * (t[1] - t[0])], mid])
        stop[:, c] = np.concatenate([mid, [t[-1] + 0.5 * (t[-1] - t[-2])]])
    return AxleWindows(
        method,
        track.reference_position,
        track.times,
        track.speeds,
        track.spacings(),
        passage,
        start,
        stop,
        tuple(names),
    )
