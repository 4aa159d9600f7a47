"""One wheel, one flat: impacts repeat every wheel revolution, so they can be explained away.

A flat wheel strikes the rail every ``T = 2πR/v``; the rail carries each impact metres along
(the track's propagating waves decay slowly above its cut-on frequency), so a channel under
another axle can hear it. Such an event, at a time ``t_b + kT`` of a wheel ``b`` that struck
harder, belongs to ``b``, not to the axle that happened to be near the channel.
"""

from __future__ import annotations

import numpy as np

__all__ = ["revolution_period", "explain_away", "distant_events", "LOCAL_CONTRAST", "FAR_DISTANCE"]

#: Channels at least this far [m] from the one that saw an event best judge whether it is local.
FAR_DISTANCE = 1.2
#: Smallest ratio of the event's envelope at its channel to the weakest far channel's for a local
#: impact [-]. An impact's near field (the evanescent wave of the beam on elastic foundation,
#: Hetényi) decays within a metre, so a local impact is several times stronger at its channel
#: than 1.2 m away; a wave from a wheel striking 10–20 m away arrives as a propagating wave
#: that decays by a few dB over the whole array (measured 1.25–1.5 over 3 m on the default
#: profile's tracks, against 2.9 for a local impact midway between channels).
LOCAL_CONTRAST = 2.0

#: Range of wheel rolling radii [m] searched for the revolution period (wheels 760–1040 mm).
RADIUS_RANGE = (0.38, 0.52)


def revolution_period(envelope_max, sample_rate, t_impact, speed, radius_range=RADIUS_RANGE):
    """The wheel's revolution period [s] from the impacts before/after its strongest one.

    Searches the largest envelope in ``t_impact ± [2πR_min/v, 2πR_max/v]``.

    Parameters
    ----------
    envelope_max : numpy.ndarray
        Largest normalised impact envelope over the channels, per sample.
    sample_rate : float
        [Hz].
    t_impact : float
        Time of the wheel's strongest impact [s].
    speed : float
        The wheel's speed [m/s].
    radius_range : (float, float)
        Rolling radii searched [m].

    Returns
    -------
    float
        ``T`` [s] (``2π·0.46/v`` when neither neighbour impact is in the record).

    References
    ----------
    .. [1] R. B. Randall and J. Antoni, "Rolling element bearing diagnostics — a tutorial",
       *Mech. Syst. Signal Process.* 25 (2011) 485–520 (repetitive impacts at a rotation period).
    """
    lo, hi = (2 * np.pi * r / speed for r in radius_range)
    best, period = -np.inf, 2 * np.pi * 0.46 / speed
    n = envelope_max.size
    for sign in (-1.0, 1.0):
        i0 = int((t_impact + sign * (lo if sign > 0 else hi)) * sample_rate)
        i1 = int((t_impact + sign * (hi if sign > 0 else lo)) * sample_rate) + 1
        i0, i1 = max(i0, 0), min(i1, n)
        if i1 - i0 < 3:
            continue
        k = i0 + int(np.argmax(envelope_max[i0:i1]))
        if envelope_max[k] > best:
            best, period = envelope_max[k], abs(k / sample_rate - t_impact)
    return float(period)


#: Only wheels that struck at least this peak-to-median ratio explain others' events: a level no
#: healthy wheel reaches, so the scores do not depend on the decision threshold.
STRONG_RATIO = 3.0


def explain_away(ratio, peak_time, periods, strong=STRONG_RATIO, tolerance=0.002, strength=1.5, revolutions=8):
    """Which (axle, channel) events are another, stronger wheel's impacts.

    Parameters
    ----------
    ratio : numpy.ndarray
        ``(axle, channel)`` peak-to-median ratios.
    peak_time : numpy.ndarray
        ``(axle, channel)`` times of the peaks [s].
    periods : numpy.ndarray
        Revolution period of each axle [s].
    strong : float
        Only axles scoring above it explain others.
    tolerance : float
        Timing tolerance [s], plus 0.5 ms per revolution.
    strength : float
        The explaining wheel must have struck this many times harder.
    revolutions : int
        Up to this many revolutions before or after.

    Returns
    -------
    numpy.ndarray
        ``(axle, channel)`` bool, True where the event is explained by another axle.
    """
    n_a = ratio.shape[0]
    best = np.nanmax(np.where(np.isfinite(ratio), ratio, -np.inf), axis=1)
    c_best = np.argmax(np.where(np.isfinite(ratio), ratio, -np.inf), axis=1)
    t_best = peak_time[np.arange(n_a), c_best]
    out = np.zeros(ratio.shape, dtype=bool)
    for b in np.argsort(-best):
        if not np.isfinite(best[b]) or best[b] < strong:
            continue
        for a in range(n_a):
            if a == b:
                continue
            with np.errstate(invalid="ignore"):
                weaker = ratio[a] * strength < best[b]
            k = np.round((peak_time[a] - t_best[b]) / periods[b])
            dt = np.abs(peak_time[a] - t_best[b] - k * periods[b])
            hit = weaker & np.isfinite(dt) & (dt <= tolerance + 5e-4 * np.abs(k)) & (np.abs(k) <= revolutions)
            out[a] |= hit
    return out


def distant_events(normed, positions, sample_rate, peak_time, channel, halfwidth=0.005):
    """Which (axle) events came from afar: their channel saw them less than
    :data:`LOCAL_CONTRAST` times the weakest channel :data:`FAR_DISTANCE` or more away.

    Parameters
    ----------
    normed : numpy.ndarray
        ``(channel, time)`` impact envelopes, each normalised by its median [-].
    positions : numpy.ndarray
        Channel positions [m].
    sample_rate : float
        [Hz].
    peak_time : numpy.ndarray
        Event time per axle [s] (NaN: none).
    channel : numpy.ndarray
        Index of the channel that saw each event.
    halfwidth : float
        Half-width [s] of the window in which each channel's envelope maximum is taken.

    Returns
    -------
    numpy.ndarray
        bool per axle; False where no channel is far enough to tell.
    """
    positions = np.asarray(positions, dtype=float)
    n_c, n_t = normed.shape
    h = int(round(halfwidth * sample_rate))
    out = np.zeros(len(peak_time), dtype=bool)
    for j, (t, c) in enumerate(zip(peak_time, channel)):
        far = np.abs(positions - positions[c]) >= FAR_DISTANCE
        if not np.isfinite(t) or not far.any():
            continue
        i = int(round(t * sample_rate))
        seg = normed[:, max(0, i - h) : min(n_t, i + h + 1)].max(axis=1)
        out[j] = seg[c] < LOCAL_CONTRAST * seg[far].min()
    return out
