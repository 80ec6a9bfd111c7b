"""Lumped stiffness of the fork, the wheel and the front assembly (paper sections 2.5-2.7).

From the modes and static tests of a fork and a front wheel to the three numbers of the
compliant bicycle model (``k_beta``, ``c_beta``, ``h_W``):

* fork: the four-bar of :mod:`modalid.fourbar` becomes an equivalent bar of inertia
  ``I*`` (eq. 1) with a spring ``k_beta_f = 2 k_theta`` (eq. 2), identified either from
  the fork's lateral-mode frequency (eq. 3) or from its static lateral stiffness
  (eqs. 4-5);
* wheel: the rim is a rigid ring on massless spokes, ``k_beta_w`` from the diametric
  mode and the diametric inertia ``I_xx`` (eqs. 6-7), which a trifilar pendulum measures,
  or from a static test (eq. 8);
* front assembly: the equivalent one-degree-of-freedom joint at ``h_W`` above the hub with
  stiffness ``k_beta`` (eqs. 14-15) and damping ``c_beta`` (eq. 32, or a measured damping
  ratio).

Static tests are load-displacement tables fitted by least squares
(:func:`fit_static_test`, :func:`read_static_test`).

All quantities are SI: m, kg, s, N, rad; frequencies in Hz.

References
----------
M. Doria, M. Favaron, L. Taraborrelli, S. Roa, "Parametric analysis of the stability of a
bicycle taking into account geometrical, mass and compliance properties", sections 2.5-2.7
and equation 32.
J. L. du Bois, N. A. J. Lieven, S. Adhikari (2009), "Error analysis in trifilar inertia
measurements", Experimental Mechanics 49:533-540, doi:10.1007/s11340-008-9142-4.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from bikemodel.core.config import checked_float
from bikemodel.core.fileio import read_csv_rows
from bikemodel.core.units import LENGTH_UNITS, LOAD_UNITS, STANDARD_GRAVITY
from bikemodel.errors import ParameterError
from bikemodel.parameters import Compliance, damping_from_stiffness

from .errors import DataError

__all__ = [
    "FrontAssembly",
    "StaticFit",
    "StaticTest",
    "TrifilarResult",
    "damping_from_ratio",
    "damping_from_stiffness",
    "deformation_axis_inertia",
    "equivalent_inertia",
    "fit_static_test",
    "fork_stiffness_from_blade_springs",
    "fork_stiffness_from_static",
    "frequency_from_stiffness",
    "front_assembly",
    "read_static_test",
    "stiffness_from_frequency",
    "trifilar_inertia",
    "trifilar_object_inertia",
    "wheel_stiffness_from_static",
]


def _number(name: str, value: object, *, positive: bool = True, allow_zero: bool = False
            ) -> float:
    """``value`` as a finite float, checked positive (or non-negative); else ParameterError
    (:func:`bikemodel.core.config.checked_float`)."""
    return checked_float(value, f"{name}:", ParameterError, positive=positive,
                         allow_zero=allow_zero)


# ---------------------------------------------------------------------------------------
# Fork: equivalent bar (section 2.5)
# ---------------------------------------------------------------------------------------
def equivalent_inertia(*, I1: float, I2: float, I_G4: float, m4: float, tau21: float,
                       tau41: float, tau_y41: float) -> float:
    """Moment of inertia ``I*`` of the fork's equivalent bar [kg m^2] (eq. 1).

    Parameters
    ----------
    I1, I2 : float
        Moments of inertia of blades 1 and 2 about their lumped joints ``O1``, ``O2``
        [kg m^2].
    I_G4 : float
        Moment of inertia of the axle about its centre of mass [kg m^2].
    m4 : float
        Mass of the axle [kg] (the wheel is not included).
    tau21, tau41 : float
        Velocity ratios ``dtheta2/dtheta1`` and ``dtheta4/dtheta1`` [-] (any sign).
    tau_y41 : float
        Velocity ratio ``dy4/dtheta1`` [m/rad].

    Returns
    -------
    float
        ``I* = I1 + I2 tau21^2 + I_G4 tau41^2 + m4 tau_y41^2``.

    Examples
    --------
    With the paper's inputs and its rounded ratios (0.99, 0.19, 0.28):

    >>> I = equivalent_inertia(I1=0.0079, I2=0.0079, I_G4=0.00016, m4=0.079,
    ...                        tau21=0.99, tau41=0.19, tau_y41=0.28)
    >>> print(f"{I:.5f}")
    0.02184
    """
    I1 = _number("I1", I1, allow_zero=True)
    I2 = _number("I2", I2, allow_zero=True)
    I_G4 = _number("I_G4", I_G4, allow_zero=True)
    m4 = _number("m4", m4, allow_zero=True)
    tau21 = _number("tau21", tau21, positive=False)
    tau41 = _number("tau41", tau41, positive=False)
    tau_y41 = _number("tau_y41", tau_y41, positive=False)
    value = I1 + I2 * tau21**2 + I_G4 * tau41**2 + m4 * tau_y41**2  # eq. (1)
    if value <= 0:
        raise ParameterError("I1, I2, I_G4, m4: the equivalent inertia I* is zero")
    return value


def fork_stiffness_from_blade_springs(k_theta: float, *, tau21: float = 1.0) -> float:
    """Equivalent fork stiffness from the blade springs [N m/rad] (eq. 2).

    ``k_beta_f = k_theta + k_theta tau21^2``, which is ``2 k_theta`` for ``tau21 = 1``
    (the paper's case: the blades turn together and their springs act in parallel).

    Parameters
    ----------
    k_theta : float
        Stiffness of each blade's lumped spring [N m/rad].
    tau21 : float
        Velocity ratio ``dtheta2/dtheta1`` [-].
    """
    k_theta = _number("k_theta", k_theta)
    tau21 = _number("tau21", tau21, positive=False)
    return k_theta * (1.0 + tau21**2)  # eq. (2)


def stiffness_from_frequency(frequency_hz: float, inertia: float) -> float:
    """Rotational stiffness of a one-degree-of-freedom oscillator [N m/rad] (eqs. 3, 7).

    ``k = (2 pi f)^2 I``: the fork's ``k_beta_f`` from its lateral mode and ``I*``
    (eq. 3), or the wheel's ``k_beta_w`` from its diametric mode and ``I_xx`` (eq. 7).

    Parameters
    ----------
    frequency_hz : float
        Undamped natural frequency of the mode [Hz].
    inertia : float
        Moment of inertia of the oscillator about its axis [kg m^2].

    Examples
    --------
    The paper's wheel (section 2.6, eq. 7):

    >>> round(stiffness_from_frequency(27.75, 0.095))
    2888
    """
    f = _number("frequency_hz", frequency_hz)
    inertia = _number("inertia", inertia)
    return (2.0 * math.pi * f) ** 2 * inertia


def frequency_from_stiffness(k: float, inertia: float) -> float:
    """Natural frequency ``f = sqrt(k / I) / (2 pi)`` [Hz] (eqs. 3 and 6)."""
    k = _number("k", k)
    inertia = _number("inertia", inertia)
    return math.sqrt(k / inertia) / (2.0 * math.pi)


def fork_stiffness_from_static(k_y: float, tau_y41: float) -> float:
    """Fork stiffness from its static lateral stiffness at the axle [N m/rad] (eqs. 4-5).

    ``k_beta_f = k_y tau_y41^2``.

    Parameters
    ----------
    k_y : float
        Lateral stiffness measured at the axle [N/m], positive.
    tau_y41 : float
        Velocity ratio ``dy4/dtheta1`` [m/rad].

    Examples
    --------
    >>> round(fork_stiffness_from_static(55590.0, 0.2797))
    4349
    """
    k_y = _number("k_y", k_y)
    tau_y41 = _number("tau_y41", tau_y41, positive=False)
    if tau_y41 == 0:
        raise ParameterError("tau_y41: must not be zero")
    return k_y * tau_y41**2  # eq. (5)


# ---------------------------------------------------------------------------------------
# Wheel (section 2.6)
# ---------------------------------------------------------------------------------------
def wheel_stiffness_from_static(k_y: float, r_F: float) -> float:
    """Wheel stiffness about its diameter from a static rim test [N m/rad] (eq. 8).

    ``k_beta_w = k_y r_F^2``, ``k_y`` being the stiffness perpendicular to the wheel plane
    of a rim point at radius ``r_F``.

    Examples
    --------
    >>> round(wheel_stiffness_from_static(24000.0, 0.35))
    2940
    """
    k_y = _number("k_y", k_y)
    r_F = _number("r_F", r_F)
    return k_y * r_F**2  # eq. (8)


def trifilar_inertia(period: float, *, mass: float, radius: float, wire_length: float,
                     g: float = STANDARD_GRAVITY) -> float:
    """Moment of inertia of what a trifilar pendulum carries [kg m^2].

    ``I = m g R^2 T^2 / (4 pi^2 l)`` for three equal vertical wires of length ``l``
    attached at radius ``R`` from the vertical axis through the centre of mass, small
    torsional oscillations of period ``T`` and negligible wire mass (du Bois et al. 2009).

    Parameters
    ----------
    period : float
        Period of the torsional oscillation [s].
    mass : float
        Total suspended mass (platform plus object) [kg].
    radius : float
        Radius of the circle on which the wires are attached [m].
    wire_length : float
        Length of the wires [m].
    g : float
        Acceleration of gravity [m/s^2].

    Notes
    -----
    Turning the platform by ``phi`` lifts it by ``l - sqrt(l^2 - 4 R^2 sin^2(phi/2))``,
    about ``R^2 phi^2 / (2 l)``: a torsional spring ``m g R^2 / l`` for inertia ``I``, so
    ``T = 2 pi sqrt(I l / (m g R^2))``.
    """
    T = _number("period", period)
    m = _number("mass", mass)
    R = _number("radius", radius)
    length = _number("wire_length", wire_length)
    g = _number("g", g)
    return m * g * R**2 * T**2 / (4.0 * math.pi**2 * length)


@dataclass(frozen=True)
class TrifilarResult:
    """Trifilar-pendulum measurement of an object's moment of inertia.

    Attributes
    ----------
    inertia : float
        Moment of inertia of the object about the pendulum's axis [kg m^2]
        (for a wheel laid with a diameter on the axis: ``I_xx``).
    inertia_total : float
        Of platform and object together [kg m^2].
    inertia_platform : float
        Of the empty platform [kg m^2].
    """

    inertia: float
    inertia_total: float
    inertia_platform: float


def trifilar_object_inertia(*, period_loaded: float, period_empty: float, platform_mass: float,
                            object_mass: float, radius: float, wire_length: float,
                            g: float = STANDARD_GRAVITY) -> TrifilarResult:
    """Moment of inertia of an object from loaded and empty trifilar-pendulum periods.

    ``I = g R^2 / (4 pi^2 l) [(m_p + m_o) T_loaded^2 - m_p T_empty^2]``: the inertia of
    platform plus object (:func:`trifilar_inertia`) minus that of the empty platform.

    Parameters
    ----------
    period_loaded, period_empty : float
        Periods with and without the object [s].
    platform_mass, object_mass : float
        [kg].
    radius, wire_length, g : float
        See :func:`trifilar_inertia`.

    Raises
    ------
    ParameterError
        A non-positive input, or a loaded inertia not larger than the empty platform's.
    """
    m_p = _number("platform_mass", platform_mass)
    m_o = _number("object_mass", object_mass)
    total = trifilar_inertia(period_loaded, mass=m_p + m_o, radius=radius,
                             wire_length=wire_length, g=g)
    platform = trifilar_inertia(period_empty, mass=m_p, radius=radius,
                                wire_length=wire_length, g=g)
    if total <= platform:
        raise ParameterError(
            f"period_loaded: the loaded pendulum's inertia ({total:.6g} kg m^2) is not larger "
            f"than the empty platform's ({platform:.6g} kg m^2); check the periods and masses")
    return TrifilarResult(inertia=total - platform, inertia_total=total,
                          inertia_platform=platform)


# ---------------------------------------------------------------------------------------
# Front assembly (section 2.7) and damping
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FrontAssembly:
    """Equivalent one-degree-of-freedom front assembly (section 2.7, Figure 9).

    Attributes
    ----------
    h_W : float
        Distance of the equivalent joint above the wheel centre [m] (eq. 14).
    k_beta : float
        Stiffness of the equivalent joint [N m/rad] (eq. 15).
    k_beta_w, k_beta_f : float
        Wheel and fork stiffnesses it was built from [N m/rad].
    L : float
        Blade span [m]; the lever of the fork is ``(2/3) L``.
    r_F : float
        Front wheel radius [m].
    """

    h_W: float
    k_beta: float
    k_beta_w: float
    k_beta_f: float
    L: float
    r_F: float

    def compliance(self, c_beta: float | None = None) -> Compliance:
        """The record the bicycle model consumes; ``c_beta`` defaults to eq. 32."""
        if c_beta is None:
            c_beta = damping_from_stiffness(self.k_beta)
        return Compliance(k_beta=self.k_beta, c_beta=c_beta, h_W=self.h_W)


def front_assembly(*, k_beta_w: float, k_beta_f: float, L: float, r_F: float) -> FrontAssembly:
    """Equivalent joint of the fork-and-wheel assembly (eqs. 14-15).

    The joint is placed and sized so that a lateral force at the contact point produces
    the same wheel rotation and the same lateral displacement as the two-degree-of-freedom
    model (fork four-bar plus spokes).

    Parameters
    ----------
    k_beta_w : float
        Wheel stiffness about its diameter [N m/rad] (eq. 7 or 8).
    k_beta_f : float
        Fork stiffness of the equivalent bar [N m/rad] (eq. 3 or 5).
    L : float
        Blade span [m]; the blade below its lumped joint is ``(2/3) L`` long.
    r_F : float
        Front wheel radius [m].

    Returns
    -------
    FrontAssembly

    Notes
    -----
    ``h_W = (k_beta_w / k_beta_f) ((2/3) L)^2 / r_F`` (eq. 14) and
    ``k_beta = k_beta_w + (k_beta_w^2 / k_beta_f) ((2/3) L)^2 / r_F^2`` (eq. 15), i.e.
    ``k_beta = k_beta_w (r_F + h_W) / r_F`` (eq. 10).

    Examples
    --------
    The paper's front assembly (section 2.7):

    >>> fa = front_assembly(k_beta_w=2888.0, k_beta_f=4725.0, L=0.42, r_F=0.35)
    >>> print(f"{fa.h_W:.3f} {fa.k_beta:.0f}")
    0.137 4018
    """
    k_w = _number("k_beta_w", k_beta_w)
    k_f = _number("k_beta_f", k_beta_f)
    L = _number("L", L)
    r_F = _number("r_F", r_F)
    lever = 2.0 * L / 3.0
    h_W = (k_w / k_f) * lever**2 / r_F  # eq. (14)
    k_beta = k_w + k_w**2 / k_f * lever**2 / r_F**2  # eq. (15)
    return FrontAssembly(h_W=h_W, k_beta=k_beta, k_beta_w=k_w, k_beta_f=k_f, L=L, r_F=r_F)


def deformation_axis_inertia(I_xx: float, m_F: float, h_W: float) -> float:
    """Moment of inertia of the front wheel about the equivalent joint [kg m^2].

    ``I_beta = I_xx + m_F h_W^2`` (parallel-axis theorem): the wheel, clamped to the bar
    tip at ``h_W`` below the joint, turns about the joint axis, parallel to a diameter.
    """
    I_xx = _number("I_xx", I_xx)
    m_F = _number("m_F", m_F)
    h_W = _number("h_W", h_W, allow_zero=True)
    return I_xx + m_F * h_W**2


def damping_from_ratio(damping_ratio: float, *, k_beta: float, inertia: float) -> float:
    """Viscous damping of the equivalent joint from a modal damping ratio [N m s/rad].

    ``c_beta = 2 zeta sqrt(k_beta I_beta)``, the critical damping ``2 sqrt(k I)`` of the
    one-degree-of-freedom joint scaled by the measured ratio ``zeta``. The paper instead
    uses eq. 32 (:func:`damping_from_stiffness`), which keeps the ratio of Limebeer (2006).

    Parameters
    ----------
    damping_ratio : float
        Viscous damping ratio ``zeta`` [-] (e.g. 0.00552 for 0.552 %), non-negative.
    k_beta : float
        Joint stiffness [N m/rad].
    inertia : float
        Inertia ``I_beta`` turning about the joint [kg m^2], e.g.
        :func:`deformation_axis_inertia`.
    """
    zeta = _number("damping_ratio", damping_ratio, allow_zero=True)
    if zeta >= 1.0:
        raise ParameterError(f"damping_ratio: {zeta!r} is not a fraction below 1 "
                             "(give 0.0131 for 1.31 %)")
    k = _number("k_beta", k_beta)
    inertia = _number("inertia", inertia)
    return 2.0 * zeta * math.sqrt(k * inertia)


# ---------------------------------------------------------------------------------------
# Static tests: least-squares lines through load-displacement data
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StaticFit:
    """Straight line through a static load-displacement test.

    The line is reported as ``load = stiffness * displacement + intercept`` whichever
    variable was regressed on the other.

    Attributes
    ----------
    stiffness : float
        Slope [N/m] (the linear stiffness ``k_y`` of eqs. 5 and 8).
    stiffness_stderr : float
        Its standard error [N/m] (``nan`` with fewer than three points).
    intercept : float
        Load at zero displacement [N].
    r_squared : float
        Coefficient of determination [-].
    n_points : int
        Number of load-displacement pairs.
    regression : {"displacement_on_load", "load_on_displacement"}
        Which variable carried the errors.
    residuals : ndarray, shape (n_points,)
        Residuals of the regressed variable [m or N], in the input order.
    studentized_residuals : ndarray, shape (n_points,)
        Externally studentised residuals [-] (``nan`` where undefined).
    outliers : tuple of int
        Indices (input order) whose studentised residual exceeds the threshold.
    monotonic : bool
        Whether the mean displacement at each distinct load never reverses as the load
        increases (in the direction of the fitted slope).
    warnings : tuple of str
        Everything suspicious, in words (outliers, reversals, negative slope, too few
        points); empty for a clean test.
    source : str
        Where the data came from.
    """

    stiffness: float
    stiffness_stderr: float
    intercept: float
    r_squared: float
    n_points: int
    regression: str
    residuals: np.ndarray
    studentized_residuals: np.ndarray
    outliers: tuple[int, ...]
    monotonic: bool
    warnings: tuple[str, ...]
    source: str


_REGRESSIONS = ("displacement_on_load", "load_on_displacement")


def fit_static_test(
    load: Sequence[float] | np.ndarray,
    displacement: Sequence[float] | np.ndarray,
    *,
    regression: Literal["displacement_on_load", "load_on_displacement"] = "displacement_on_load",
    outlier_threshold: float = 3.0,
    source: str = "static test",
    row_labels: Sequence[str] | None = None,
) -> StaticFit:
    """Fit a straight line through a static test by ordinary least squares.

    Parameters
    ----------
    load : array_like, shape (n,)
        Applied loads [N].
    displacement : array_like, shape (n,)
        Measured displacements [m].
    regression : {"displacement_on_load", "load_on_displacement"}
        The dependent variable, the one that carries the measurement error. In the
        paper's tests known weights were applied and a dial gauge was read, so the
        default regresses displacement on load (``x = F / k + x0``) and reports
        ``k = 1 / slope`` with the first-order standard error ``se(slope) / slope^2``.
    outlier_threshold : float
        Points whose externally studentised residual exceeds this in absolute value are
        flagged (3.0: a two-sided probability of about 2 % per point for ten normal
        points). Flagged points are *kept* in the fit; the warning says so.
    source : str
        Name used in messages (file name).
    row_labels : sequence of str, optional
        How to name each point in warnings (e.g. ``"line 7"``); default ``"point i"``.

    Returns
    -------
    StaticFit

    Raises
    ------
    DataError
        Arrays of different lengths, fewer than two points, non-finite values, all loads
        (or all displacements) equal.
    ParameterError
        Unknown ``regression`` or a non-positive ``outlier_threshold``.

    Notes
    -----
    With ``n`` points, residuals ``e``, ``s^2 = sum e^2 / (n - 2)`` and leverages
    ``h_i = 1/n + (u_i - mean u)^2 / S_uu`` (``u`` the regressor), the externally
    studentised residual is ``e_i / (s_(i) sqrt(1 - h_i))`` with
    ``s_(i)^2 = (sum e^2 - e_i^2 / (1 - h_i)) / (n - 3)``; it needs ``n >= 4``.
    """
    if regression not in _REGRESSIONS:
        raise ParameterError(f"regression: must be one of {', '.join(_REGRESSIONS)}, "
                             f"not {regression!r}")
    threshold = _number("outlier_threshold", outlier_threshold)
    F = np.asarray(load, dtype=float).ravel()
    x = np.asarray(displacement, dtype=float).ravel()
    n = F.size
    if x.size != n:
        raise DataError(f"{source}: {n} loads but {x.size} displacements")
    labels = list(row_labels) if row_labels is not None else [f"point {i}" for i in range(n)]
    if len(labels) != n:
        raise ParameterError(f"row_labels: {len(labels)} labels for {n} points")
    for name, arr in (("load", F), ("displacement", x)):
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise DataError(f"{source}: {name} is not finite at {labels[bad[0]]}")
    if n < 2:
        raise DataError(f"{source}: a static test needs at least 2 points, got {n}")
    if np.ptp(F) == 0:
        raise DataError(f"{source}: every load is the same ({F[0]} N); no slope can be fitted")
    if np.ptp(x) == 0:
        raise DataError(f"{source}: every displacement is the same ({x[0]} m); "
                        "no slope can be fitted")

    u, v = (F, x) if regression == "displacement_on_load" else (x, F)
    u_mean, v_mean = u.mean(), v.mean()
    S_uu = float(np.sum((u - u_mean) ** 2))
    S_vv = float(np.sum((v - v_mean) ** 2))
    slope = float(np.sum((u - u_mean) * (v - v_mean)) / S_uu)
    offset = v_mean - slope * u_mean
    residuals = v - (slope * u + offset)
    ssr = float(np.sum(residuals**2))
    r_squared = 1.0 - ssr / S_vv
    warn: list[str] = []
    if n >= 3:
        s2 = ssr / (n - 2)
        slope_se = math.sqrt(s2 / S_uu)
    else:
        slope_se = math.nan
        warn.append(f"{source}: only 2 points; no standard error or outlier check")

    if slope == 0:
        raise DataError(f"{source}: the fitted slope is zero; load and displacement are "
                        "uncorrelated")
    if regression == "displacement_on_load":
        stiffness = 1.0 / slope
        stiffness_se = slope_se / slope**2
        intercept = -offset / slope
    else:
        stiffness, stiffness_se, intercept = slope, slope_se, offset
    if stiffness <= 0:
        warn.append(f"{source}: the fitted stiffness is negative ({stiffness:.6g} N/m); "
                    "check the sign convention of load or displacement")

    student = np.full(n, math.nan)
    outliers: tuple[int, ...] = ()
    if n >= 4:
        lev = 1.0 / n + (u - u_mean) ** 2 / S_uu
        ok = lev < 1.0 - 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            s_del2 = (ssr - residuals**2 / np.where(ok, 1.0 - lev, np.nan)) / (n - 3)
            s_del2 = np.maximum(s_del2, 0.0)
            student = residuals / np.sqrt(s_del2 * (1.0 - lev))
        # A perfect fit of the other points gives 0/0 for an exact point and e/0 for an
        # off-line one: the first is no outlier, the second is.
        student = np.where(ok & (residuals == 0), 0.0, student)
        outliers = tuple(int(i) for i in np.flatnonzero(np.abs(student) > threshold))
        for i in outliers:
            warn.append(f"{source}: {labels[i]} (load {F[i]:.6g} N, displacement "
                        f"{x[i]:.6g} m) is an outlier: studentised residual "
                        f"{student[i]:.3g}; it is kept in the fit")
    elif n == 3:
        warn.append(f"{source}: only 3 points; no outlier check")

    # Monotonicity on the mean displacement at each distinct load, so that repeated
    # loads (loading and unloading runs) are compared load level by load level.
    levels, inverse = np.unique(F, return_inverse=True)
    mean_x = np.bincount(inverse, weights=x) / np.bincount(inverse)
    steps = np.diff(mean_x) * math.copysign(1.0, stiffness)
    reversals = np.flatnonzero(steps < 0)
    monotonic = reversals.size == 0
    if not monotonic:
        where = ", ".join(f"load {levels[j + 1]:.6g} N" for j in reversals[:5])
        more = "" if reversals.size <= 5 else f" and {reversals.size - 5} more"
        warn.append(f"{source}: displacement is not monotonic in load (it reverses at "
                    f"{where}{more})")
    return StaticFit(stiffness=stiffness, stiffness_stderr=stiffness_se, intercept=intercept,
                     r_squared=r_squared, n_points=n, regression=regression,
                     residuals=residuals, studentized_residuals=student, outliers=outliers,
                     monotonic=monotonic, warnings=tuple(warn), source=source)


@dataclass(frozen=True)
class StaticTest:
    """A static load-displacement test read from a CSV file, in SI units.

    Attributes
    ----------
    load : ndarray, shape (n,)
        [N].
    displacement : ndarray, shape (n,)
        [m].
    lines : tuple of int
        Line number in the file of each point (for messages).
    source : str
        The file.
    """

    load: np.ndarray
    displacement: np.ndarray
    lines: tuple[int, ...]
    source: str

    def fit(self, **options) -> StaticFit:
        """:func:`fit_static_test` of this test, naming points by their file lines."""
        return fit_static_test(self.load, self.displacement, source=self.source,
                               row_labels=[f"line {n}" for n in self.lines], **options)


_HEADER = re.compile(r"^\s*(load|displacement)\s*\[\s*([^\]]+?)\s*\]\s*$", re.IGNORECASE)


def read_static_test(path: str | os.PathLike) -> StaticTest:
    """Read a static test: a CSV with columns ``load [unit]`` and ``displacement [unit]``.

    Lines starting with ``#`` are comments; the first other line is the header; other
    columns are ignored. Load units: ``N``, ``kN``, ``kgf``, ``lbf``; displacement units:
    ``m``, ``mm``, ``um`` (or ``µm``), ``in``. Values are converted to N and m.

    Raises
    ------
    DataError
        Missing file, missing or duplicated column, unknown unit, a row with a missing or
        non-numeric value; the message names the file, the line and the column.
    """
    p = Path(path)
    rows = read_csv_rows(p, what="static-test file", error=DataError)
    if not rows:
        raise DataError(f"{p}: empty static-test file (expected columns "
                        "'load [N]' and 'displacement [mm]')")
    header_line, header = rows[0]
    columns: dict[str, tuple[int, float, str]] = {}
    for j, name in enumerate(header):
        m = _HEADER.match(name)
        if not m:
            continue
        quantity, unit = m.group(1).lower(), m.group(2)
        table = LOAD_UNITS if quantity == "load" else LENGTH_UNITS
        if unit not in table:
            raise DataError(f"{p}, line {header_line}, column {name.strip()!r}: unknown unit "
                            f"{unit!r} (allowed: {', '.join(table)})")
        if quantity in columns:
            raise DataError(f"{p}, line {header_line}: more than one {quantity} column")
        columns[quantity] = (j, table[unit], name.strip())
    for quantity, example in (("load", "load [N]"), ("displacement", "displacement [mm]")):
        if quantity not in columns:
            raise DataError(f"{p}, line {header_line}: no {quantity} column (expected a "
                            f"header such as {example!r}, units in brackets)")
    values = {"load": [], "displacement": []}
    lines = []
    for line, row in rows[1:]:
        for quantity, (j, scale, name) in columns.items():
            cell = row[j].strip() if j < len(row) else ""
            if cell == "":
                raise DataError(f"{p}, line {line}, column {name!r}: missing value")
            try:
                value = float(cell)
            except ValueError:
                raise DataError(f"{p}, line {line}, column {name!r}: {cell!r} is not a "
                                "number") from None
            if not math.isfinite(value):
                raise DataError(f"{p}, line {line}, column {name!r}: {cell!r} is not finite")
            values[quantity].append(value * scale)
        lines.append(line)
    if len(lines) < 2:
        raise DataError(f"{p}: a static test needs at least 2 data rows, got {len(lines)}")
    return StaticTest(load=np.array(values["load"]), displacement=np.array(values["displacement"]),
                      lines=tuple(lines), source=str(p))
