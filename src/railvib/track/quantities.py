"""Measured quantities of the continuous track in closed form: bending, shear, sleeper.

For a unit downward point force at x = 0 the rail's displacement in the force direction is the
receptance ``α(x, ω) = i / (4 EI λ) Σ_n k_n e^{i k_n |x|}`` (``k_n⁴ = λ = (m_r ω² − K)/EI``,
``Im k_n ≥ 0``; :meth:`railvib.track.ContinuousTrack.receptance`). Differentiating the residue
sum along x gives every other rail quantity in closed form, with upward displacement
``w = −α``:

* bending moment (sagging positive) ``M = EI w'' = i/(4λ) Σ k_n³ e^{i k_n |x|}``;
* bending strain at the rail foot (tension positive) ``ε_foot = c_f w'' = c_f M / EI``, with
  ``c_f`` the foot's distance below the neutral axis;
* shear force ``V = dM/dx = −sgn(x)/4 · Σ e^{i k_n |x|}`` (``k_n⁴ = λ`` cancels), jumping by
  the unit force at the load;
* the shear strain a ±45° bridge on the web measures at the neutral axis,
  ``γ = V Q / (I t_w G)`` (Jourawski's shear stress over the shear modulus);
* the sleeper layer: force balance of the sleeper mass between pad and ballast gives
  ``w_s = k_p* / (k_p* + k_b* − m_s ω²) · w``.

These are the Euler–Bernoulli forms. The quantities are computed from the track's own waves
and residues (:meth:`~railvib.track.ContinuousTrack.wave_residues`) and its section transfers
(:meth:`~railvib.track.ContinuousTrack.section_transfers`), so a Timoshenko rail gets its own
moment ``EI ψ'`` and shear force ``κGA (w' − ψ)`` (ψ the section's rotation), one definition of
each wave formula.

Statically (ω = 0, no damping) these are Hetényi's Winkler-beam results,
``M = e^{−βx}(cos βx − sin βx)/(4β)`` and ``V = ∓ e^{−βx} cos(βx)/2`` with
``β⁴ = K/(4 EI)`` (tests).

References
----------
.. [1] M. Hetényi, *Beams on Elastic Foundation*, University of Michigan Press, 1946, §10
   (point load on an infinite beam: deflection, moment, shear).
.. [2] D. J. Thompson, *Railway Noise and Vibration*, Elsevier, 2009, §3.2 (the residue sum of
   the receptance of a rail on a two-layer support).
.. [3] S. P. Timoshenko and J. M. Gere, *Mechanics of Materials*, Van Nostrand, 1972, §5.6
   (shear stress ``τ = V Q / (I t)`` in the web of a flanged beam).
.. [4] EN 13674-1:2011, Railway applications — Track — Rail — Part 1: Vignole railway rails
   46 kg/m and above (60E1 section properties).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from railvib._validation import RailvibInputError, check_choice, check_positive
from railvib.track.continuous import ContinuousTrack

__all__ = [
    "RailSection",
    "RAIL_SECTIONS",
    "get_rail_section",
    "TRANSFER_QUANTITIES",
    "transfer_grid",
    "ResponseTrack",
    "RESPONSES",
]


@dataclass(frozen=True)
class RailSection:
    """Cross-section data of a rail for strains (per rail, SI).

    Parameters
    ----------
    name : str
    second_moment : float
        Second moment of area about the horizontal neutral axis I [m⁴].
    foot_distance : float
        Distance from the neutral axis down to the bottom of the foot c_f [m].
    web_thickness : float
        Web thickness at the neutral axis t_w [m].
    first_moment : float
        First moment about the neutral axis of the area below it Q [m³].
    shear_modulus : float
        Shear modulus of rail steel G [Pa].
    """

    name: str
    second_moment: float
    foot_distance: float
    web_thickness: float
    first_moment: float
    shear_modulus: float = 80.8e9

    def __post_init__(self):
        for key in ("second_moment", "foot_distance", "web_thickness", "first_moment", "shear_modulus"):
            check_positive(f"rail_section.{key}", getattr(self, key))

    @property
    def shear_strain_per_force(self) -> float:
        """``Q / (I t_w G)`` [1/N]: web shear strain at the neutral axis per unit shear force."""
        return self.first_moment / (self.second_moment * self.web_thickness * self.shear_modulus)


def _uic60() -> RailSection:
    """60E1 (UIC 60) from EN 13674-1: I = 3038.3 cm⁴, W_foot = 375.5 cm³ (so c_f = I / W_foot =
    80.9 mm), web 16.5 mm. Q is not tabulated; 2.63e-4 m³ is the area below the neutral axis of
    the section idealised as a foot of 3270 mm² (centroid 10 mm above the base) and the web
    from 20 mm up, which keeps the tabulated area (76.70 cm²) and c_f. G = E / (2(1 + ν)) with
    E = 210 GPa, ν = 0.3."""
    return RailSection(
        "60E1", 3038.3e-8, 3038.3 / 375.5 * 1e-2, 16.5e-3, 3270e-6 * 70.9e-3 + 16.5e-3 * 60.9e-3**2 / 2, 80.8e9
    )


#: Rail sections by name (a track's ``rail_section`` names one; the presets' rails are 60E1).
RAIL_SECTIONS = {"60E1": _uic60}


def get_rail_section(name: str = "60E1") -> RailSection:
    """The :class:`RailSection` of a named rail profile."""
    check_choice("rail_section", name, RAIL_SECTIONS)
    return RAIL_SECTIONS[name]()


#: Quantity -> (spatial transfer, time-derivative order, SI unit).
TRANSFER_QUANTITIES = {
    "rail_displacement": ("displacement", 0, "m"),
    "rail_velocity": ("displacement", 1, "m s-1"),
    "rail_acceleration": ("displacement", 2, "m s-2"),
    "rail_bending_moment": ("moment", 0, "N m"),
    "rail_foot_bending_strain": ("foot_strain", 0, "1"),
    "rail_shear_force": ("shear", 0, "N"),
    "rail_web_shear_strain": ("shear_strain", 0, "1"),
    "sleeper_displacement": ("sleeper", 0, "m"),
    "sleeper_acceleration": ("sleeper", 2, "m s-2"),
}


def transfer_grid(
    track,
    quantity: str,
    f,
    x,
    damping: str = "hysteretic",
    reference_frequency: float | None = None,
    *,
    section: RailSection | None = None,
    zero_frequency: str = "limit",
) -> np.ndarray:
    """A rail or sleeper quantity per unit downward force, on the grid ``x × f`` (module docstring).

    Parameters
    ----------
    track : railvib.track.ContinuousTrack
        The track (``bending_stiffness`` [N m²], ``rail_mass`` [kg/m], pad, sleeper, ballast).
    quantity : str
        A key of :data:`TRANSFER_QUANTITIES`.
    f : array_like
        Frequencies [Hz], 1-D, ≥ 0.
    x : array_like
        Signed distance of the point from the load [m], 1-D (x > 0: ahead of the load).
    damping : {"causal", "hysteretic", "viscous"}
        Damping model of pad and ballast (:mod:`railvib.track.damping`).
    reference_frequency : float, optional
        Reference frequency [Hz] of the viscous model (default: the track's lower cut-on).
    section : RailSection, optional
        For strains; the section the track names (``track.rail_section``) by default.
    zero_frequency : {"limit", "exact"}
        At f = 0: the one-sided limit (``"limit"``) or the static value (``"exact"``).

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(len(x), len(f))``, in the quantity's unit per newton, upward /
        tension / sagging positive, for a force pressing the rail down.
    """
    kind, order, _unit = TRANSFER_QUANTITIES[check_choice("quantity", quantity, TRANSFER_QUANTITIES)]
    f = np.asarray(f, dtype=float).ravel()
    x = np.asarray(x, dtype=float).ravel()
    if np.any(f < 0) or not np.all(np.isfinite(f)) or not np.all(np.isfinite(x)):
        raise RailvibInputError("f", f, "finite frequencies >= 0 [Hz] (and finite x [m])")
    f_eval = np.where(f == 0.0, 1e-12, f) if zero_frequency == "limit" else f
    # the track's own waves and residues (Euler or Timoshenko rail): α(x) = i Σ c_n e^{i k_n |x|}
    k, c = track.wave_residues(f_eval, damping, reference_frequency)  # (nf, 2)
    wave = c[None, :, :] * np.exp(1j * k[None, :, :] * np.abs(x)[:, None, None])  # (nx, nf, 2)
    if kind in ("displacement", "sleeper"):
        out = -1j * wave.sum(axis=-1)  # w = −α
        if kind == "sleeper":
            kp, kb = track.layer_stiffnesses(f_eval, damping, reference_frequency)  # railvib.track.damping
            lower = kb - track.sleeper_mass * (2.0 * np.pi * f_eval) ** 2
            out = out * (kp / (kp + lower))[None, :]
    else:
        t_moment, t_shear = track.section_transfers(k, f_eval)
        if kind in ("moment", "foot_strain"):
            out = 1j * np.einsum("xfn,fn->xf", wave, t_moment)
            if kind == "foot_strain":
                out = out * ((section or get_rail_section(track.rail_section)).foot_distance / track.bending_stiffness)
        else:  # shear force (odd in x) and the web's shear strain
            out = 1j * np.sign(x)[:, None] * np.einsum("xfn,fn->xf", wave, t_shear)
            if kind == "shear_strain":
                out = out * (section or get_rail_section(track.rail_section)).shear_strain_per_force
    if order:
        out = out * ((2j * np.pi * f)[None, :] ** order)
    return out


#: Kernel responses: the quantity of :func:`transfer_grid` a :class:`ResponseTrack` stands for.
RESPONSES = {"rail_foot_bending_strain": "rail_foot_bending_strain", "sleeper": "sleeper_displacement"}


@dataclass(frozen=True)
class ResponseTrack(ContinuousTrack):
    """A track tagged with the quantity its kernel is to give (``response``, a key of :data:`RESPONSES`).

    The same physics as the :class:`ContinuousTrack` it copies; :mod:`railvib.response` builds
    its kernel from :func:`transfer_grid` of that quantity instead of the receptance, and keys
    its caches on the tag too (it is a field).
    """

    response: str = "rail_foot_bending_strain"

    def __post_init__(self):
        base = {f.name: getattr(self, f.name) for f in dataclasses.fields(ContinuousTrack)}
        ContinuousTrack(**base)  # the track's own checks
        check_choice("response", self.response, RESPONSES)

    @classmethod
    def of(cls, track: ContinuousTrack, response: str) -> ResponseTrack:
        """``track`` tagged with ``response``."""
        return cls(**{f.name: getattr(track, f.name) for f in dataclasses.fields(ContinuousTrack)}, response=response)
