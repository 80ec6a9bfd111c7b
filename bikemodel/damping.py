"""The damping study of Doria et al., section 5.3 (Figure 22): wobble onset against c_beta.

With front-assembly compliance the bicycle gains a wobble mode (about 11-12 Hz on
the benchmark). Its damping comes almost entirely from ``c_beta``: lower the
damping and the wobble pair crosses into the right half-plane at some speed, the
*wobble onset speed*. This module sweeps ``c_beta`` (and, optionally, ``k_beta``)
at a fixed compliance-axis height ``h_W`` and root-finds, for each value, every
speed where the wobble pair changes stability.

Definitions
-----------
wobble speeds
    Every speed in ``[v_min, v_max]`` where ``Re(lambda_wobble)`` changes sign,
    root-found to 1e-12 m/s by :func:`bikemodel.stability.analyse_designs`
    (bracketed on a grid of step ``dv``, then refined).
wobble onset
    The lowest speed at which the wobble pair goes from stable to unstable
    (``v_min`` itself when it is unstable already there); ``nan`` when it stays
    stable over the whole range.
critical damping ``c_beta*(v)``
    The damping at which the onset equals a given speed ``v``: below it the wobble
    is unstable at ``v``. :func:`critical_damping` root-finds it with
    :func:`scipy.optimize.brentq`.

The paper's statements (benchmark bicycle, ``k_beta = 4018`` N m/rad,
``h_W = 0.137`` m): with ``c_beta`` halved to 14.2 N m s/rad the wobble becomes
unstable at about 7.5 m/s, while the self-stability range moves only from 1.756
to 1.755 m/s; with ``c_beta`` divided by ten (2.83 N m s/rad) it is unstable from
about 1.3 m/s.

The modes are named by :func:`bikemodel.modes.classify_modes` (wobble: the pair
with the largest imaginary part), which assumes an underdamped wobble: at a very
large ``c_beta`` (hundreds of N m s/rad on the benchmark) the wobble roots become
real and the classification, and with it this study, no longer applies.

References
----------
Doria A., Favaron V., Taraborrelli L., Roa S., "Parametric analysis of the
stability of a bicycle taking into account geometrical, mass and compliance
properties", section 5.3 and Figure 22.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .compliant import model_matrices
from .core.units import BENCHMARK_GRAVITY
from .eigen import state_matrices
from .errors import ParameterError
from .modes import WOBBLE_COLUMN, classify_modes
from .parameters import BicycleParameters, Compliance
from .stability import analyse_designs

__all__ = [
    "DampingStudy",
    "critical_damping",
    "damping_study",
    "wobble_onset",
]


@dataclass(frozen=True)
class DampingStudy:
    """Wobble onset and critical speeds over a grid of ``k_beta`` x ``c_beta``.

    Arrays indexed ``[i, j]`` belong to ``k_beta[i]`` and ``c_beta[j]``.

    Attributes
    ----------
    k_beta : ndarray, shape (n_k,)
        Stiffnesses [N m/rad].
    c_beta : ndarray, shape (n_c,)
        Dampings [N m s/rad], in the order given.
    h_W : float
        Compliance-axis height [m], the same for every case.
    wobble_onset : ndarray, shape (n_k, n_c)
        Lowest speed [m/s] where the wobble becomes unstable; ``nan`` if it stays
        stable up to ``v_max``.
    wobble_speeds : tuple of tuple of tuple of float
        ``wobble_speeds[i][j]``: every speed [m/s] where the wobble changes
        stability, ascending (onsets and recoveries alternate).
    weave_speed, capsize_speed, stable_range : ndarray, shape (n_k, n_c)
        ``v_w``, ``v_c`` and ``v_c - v_w`` [m/s] (``nan`` where missing).
    wobble_unstable_in_range : ndarray of bool, shape (n_k, n_c)
        The wobble is unstable somewhere between ``v_w`` and ``v_c``, so the
        bicycle is not self-stable there whatever the range says.
    speeds : ndarray, shape (n_speeds,)
        Speeds [m/s] of ``wobble_eigenvalue``.
    wobble_eigenvalue : ndarray of complex, shape (n_k, n_c, n_speeds)
        The wobble root with positive imaginary part [1/s] at each speed, for the
        figure (its frequency is ``imag / 2 pi`` Hz).
    v_min, v_max, g : float
        Speed range studied [m/s] and gravity [m/s^2].
    """

    k_beta: np.ndarray
    c_beta: np.ndarray
    h_W: float
    wobble_onset: np.ndarray
    wobble_speeds: tuple[tuple[tuple[float, ...], ...], ...]
    weave_speed: np.ndarray
    capsize_speed: np.ndarray
    stable_range: np.ndarray
    wobble_unstable_in_range: np.ndarray
    speeds: np.ndarray
    wobble_eigenvalue: np.ndarray
    v_min: float
    v_max: float
    g: float

    def rows(self) -> list[dict[str, object]]:
        """One plain ``dict`` per case, ``k_beta`` outer and ``c_beta`` inner, for tables.

        Keys: ``k_beta``, ``c_beta``, ``h_W``, ``wobble_onset``, ``wobble_speeds``
        (list), ``weave_speed``, ``capsize_speed``, ``stable_range``,
        ``wobble_unstable_in_range``.
        """
        out = []
        for i, k in enumerate(self.k_beta):
            for j, c in enumerate(self.c_beta):
                out.append({
                    "k_beta": float(k), "c_beta": float(c), "h_W": self.h_W,
                    "wobble_onset": float(self.wobble_onset[i, j]),
                    "wobble_speeds": list(self.wobble_speeds[i][j]),
                    "weave_speed": float(self.weave_speed[i, j]),
                    "capsize_speed": float(self.capsize_speed[i, j]),
                    "stable_range": float(self.stable_range[i, j]),
                    "wobble_unstable_in_range": bool(self.wobble_unstable_in_range[i, j]),
                })
        return out


def _values(name: str, values: Sequence[float] | np.ndarray, *, zero_ok: bool) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(f"{name}: give a non-empty list of values")
    bad = ~np.isfinite(arr) | ((arr < 0) if zero_ok else (arr <= 0))
    if bad.any():
        need = "non-negative" if zero_ok else "positive"
        raise ParameterError(f"{name}: every value must be finite and {need}, "
                             f"not {arr[bad][0]!r}")
    return arr


def _onsets(crossings: tuple[float, ...], unstable_at_start: bool, v_min: float) -> float:
    """The first stable -> unstable change among alternating sign changes."""
    if unstable_at_start:
        # a crossing exactly at v_min (a grid zero) is the onset itself
        return v_min
    return crossings[0] if crossings else math.nan


def _wobble_roots(params: BicycleParameters, comps: Sequence[Compliance], speeds: np.ndarray,
                  g: float) -> np.ndarray:
    """The +Im wobble root at each speed for each compliance, shape (n_comps, n_speeds)."""
    from .whipple import ModelMatrices

    mats = ModelMatrices.stack([model_matrices(params, c) for c in comps])
    lam = classify_modes(np.linalg.eigvals(state_matrices(mats, speeds, g=g)), compliant=True)
    return lam[..., WOBBLE_COLUMN]


def damping_study(
    params: BicycleParameters,
    compliance: Compliance,
    c_beta: Sequence[float] | np.ndarray,
    *,
    k_beta: Sequence[float] | np.ndarray | None = None,
    v_min: float = 0.0,
    v_max: float = 15.0,
    dv: float = 0.02,
    n_speeds: int = 301,
    g: float = BENCHMARK_GRAVITY,
) -> DampingStudy:
    """Wobble onset and critical speeds for each ``c_beta`` (and ``k_beta``).

    Parameters
    ----------
    params : BicycleParameters
        The bicycle.
    compliance : Compliance
        The base compliance; its ``h_W`` is kept, its ``k_beta`` is used unless
        ``k_beta`` is given, its ``c_beta`` is replaced by each value of ``c_beta``.
    c_beta : sequence of float
        Dampings [N m s/rad], non-negative, in the order wanted.
    k_beta : sequence of float, optional
        Stiffnesses [N m/rad], positive; default ``(compliance.k_beta,)``. The study
        is the full product ``k_beta x c_beta``.
    v_min, v_max : float, optional
        Speed range [m/s] (default 0 to 15).
    dv : float, optional
        Bracketing grid step [m/s]; the speeds are root-found to 1e-12 m/s
        whatever it is, ``dv`` only bounds how close two crossings may lie.
    n_speeds : int, optional
        Speeds of the stored wobble eigenvalue curves (for the figure).
    g : float, optional
        Gravitational acceleration [m/s^2].

    Returns
    -------
    DampingStudy

    Raises
    ------
    ParameterError
        A value is negative (``c_beta``), not positive (``k_beta``) or not finite.

    Notes
    -----
    All ``n_k x n_c`` bicycles go to :func:`~bikemodel.stability.analyse_designs`
    in one batched call; the onset is the first sign change of
    ``Re(lambda_wobble)`` from negative to positive, or ``v_min`` when the wobble is
    unstable there already.

    Examples
    --------
    >>> s = damping_study(BicycleParameters.benchmark(), Compliance.assembly(), [14.2, 2.83])
    >>> [round(float(x), 1) for x in s.wobble_onset[0]]   # paper, section 5.3
    [7.5, 1.3]
    """
    if not isinstance(compliance, Compliance):
        raise ParameterError("the damping study needs a compliance (k_beta, c_beta, h_W)")
    cs = _values("c_beta", c_beta, zero_ok=True)
    ks = _values("k_beta", [compliance.k_beta] if k_beta is None else k_beta, zero_ok=False)
    if not isinstance(n_speeds, int) or n_speeds < 2:
        raise ParameterError(f"n_speeds must be an integer >= 2, not {n_speeds!r}")
    comps = [dataclasses.replace(compliance, k_beta=float(k), c_beta=float(c))
             for k in ks for c in cs]
    try:
        results = analyse_designs([params] * len(comps), comps, v_min=v_min, v_max=v_max,
                                  dv=dv, g=g)
    except ValueError as exc:  # the speed range
        raise ParameterError(str(exc)) from None
    speeds = np.linspace(v_min, v_max, n_speeds)
    wob = _wobble_roots(params, comps, speeds, g)
    shape = (ks.size, cs.size)
    onset = np.array([_onsets(r.wobble_speeds, bool(w[0].real > 0), v_min)
                      for r, w in zip(results, wob, strict=True)]).reshape(shape)

    def grid(attr: str) -> np.ndarray:
        return np.array([getattr(r, attr) for r in results]).reshape(shape)

    speeds_per = tuple(
        tuple(results[i * cs.size + j].wobble_speeds for j in range(cs.size))
        for i in range(ks.size)
    )
    return DampingStudy(
        k_beta=ks, c_beta=cs, h_W=compliance.h_W, wobble_onset=onset,
        wobble_speeds=speeds_per, weave_speed=grid("weave_speed"),
        capsize_speed=grid("capsize_speed"), stable_range=grid("stable_range"),
        wobble_unstable_in_range=grid("wobble_unstable_in_range").astype(bool),
        speeds=speeds, wobble_eigenvalue=wob.reshape(*shape, n_speeds),
        v_min=float(v_min), v_max=float(v_max), g=float(g),
    )


def wobble_onset(
    params: BicycleParameters,
    compliance: Compliance,
    *,
    v_min: float = 0.0,
    v_max: float = 15.0,
    dv: float = 0.02,
    g: float = BENCHMARK_GRAVITY,
) -> float:
    """Lowest speed [m/s] at which the wobble becomes unstable; ``nan`` if never in range.

    Examples
    --------
    >>> round(wobble_onset(BicycleParameters.benchmark(), Compliance(4018.0, 2.83, 0.137)), 4)
    1.2901
    """
    s = damping_study(params, compliance, [compliance.c_beta], v_min=v_min, v_max=v_max,
                      dv=dv, n_speeds=2, g=g)
    return float(s.wobble_onset[0, 0])


def critical_damping(
    params: BicycleParameters,
    compliance: Compliance,
    speed: float,
    *,
    c_max: float = 1000.0,
    xtol: float = 1e-9,
    g: float = BENCHMARK_GRAVITY,
) -> float:
    """The damping ``c_beta*`` [N m s/rad] at which the wobble onset equals ``speed``.

    Below ``c_beta*`` the wobble is unstable at ``speed``; at or above it, stable
    up to ``speed``. ``compliance`` supplies ``k_beta`` and ``h_W`` (its
    ``c_beta`` is ignored). Root-found by :func:`scipy.optimize.brentq` on
    ``onset(c) - speed`` to ``xtol`` in ``c_beta``; the onset grows with the
    damping (about 0.45 m/s per N m s/rad at low damping on the benchmark).

    Parameters
    ----------
    speed : float
        Speed [m/s], positive (the capsize speed asks: which damping keeps the
        wobble stable over the whole self-stable range?).
    c_max : float, optional
        Largest damping searched [N m s/rad].

    Raises
    ------
    ParameterError
        ``speed`` is not positive, or the wobble is unstable at ``speed`` even with
        ``c_max``.

    Examples
    --------
    >>> c = critical_damping(BicycleParameters.benchmark(), Compliance.assembly(), 7.5)
    >>> round(c, 2)
    14.15
    """
    if not (math.isfinite(speed) and speed > 0):
        raise ParameterError(f"speed must be a positive number, not {speed!r}")
    v_top = 1.5 * speed + 1.0

    def gap(c: float) -> float:
        s = damping_study(params, compliance, [c], v_max=v_top, dv=0.05, n_speeds=2, g=g)
        onset = s.wobble_onset[0, 0]
        return (v_top if math.isnan(onset) else onset) - speed

    from scipy.optimize import brentq  # lazy: 0.6 s to import, and the figures need none

    hi = max(compliance.c_beta, 1.0)
    while gap(hi) <= 0:
        hi *= 2.0
        if hi > c_max:
            raise ParameterError(f"the wobble is unstable at {speed:g} m/s even with "
                                 f"c_beta = {c_max:g} N m s/rad")
    # Not c = 0 itself: undamped, the wobble's real part at v_min is zero to rounding and
    # its sign (hence "unstable from the start") is noise. The onset grows from 0 with c.
    lo = 1e-3 * hi
    for _ in range(20):
        if gap(lo) < 0:
            return float(brentq(gap, lo, hi, xtol=xtol))
        lo *= 0.1
    return 0.0   # stable at `speed` with (next to) no damping
