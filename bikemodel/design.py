"""Building a design's bicycle from factor levels: wheel scaling and front-frame placement.

Doria et al. (section 4) vary eight design parameters one factor at a time inside a
factorial plan, and two rules keep a change from dragging other properties along
unphysically:

* **Wheels follow their radius.** "The mass and inertia properties of a wheel are
  functions of wheel radius"; the paper fits curves to measured wheels but does not
  print them. :class:`PowerLawWheelScaling` is the documented replacement: mass
  proportional to ``r**a`` and both moments of inertia proportional to ``r**b``,
  anchored at the base bicycle's wheels. The default ``a = 1, b = 3`` is a wheel
  whose mass sits in the rim and tyre (mass proportional to the circumference at a
  fixed section, inertia ``m r^2``). Any callable with the :class:`WheelScaling`
  signature can replace it.
* **The front frame keeps its place relative to the steer axis** (Figure 12). When
  the wheelbase ``w``, the trail ``c`` or the steer-axis tilt ``lam`` change, the
  handlebar-and-fork mass centre is moved so that its perpendicular distance from
  the steer axis, ``u_H``, and its position along the axis, ``s_H``, stay as in the
  base bicycle (:func:`steer_axis_coordinates`).

Front-frame inertia when ``lam`` changes
----------------------------------------
With the default ``rotate_front_inertia=True`` the front frame's inertia tensor is
turned with the steer axis (rotation about the lateral ``y`` axis by the change in
``lam``): the handlebar and fork are the same rigid part, tilted, so the whole front
frame moves rigidly with its axis and its moment of inertia about the steer axis,
``I_Hλλ = IHxx sin^2 lam + 2 IHxz sin lam cos lam + IHzz cos^2 lam``, does not change.
This keeps a change of ``lam`` from also changing the front frame's steer inertia,
in the spirit of the paper's correction that keeps ``u_H`` fixed. With ``False``
the global-frame tensor of the base bicycle is kept as it is (a part whose inertia
happens to be the same in the road frame), which changes ``I_Hλλ`` slightly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, make_dataclass
from typing import Protocol

import numpy as np

from .errors import ParameterError
from .parameters import (
    _BOUNDED_BELOW,
    _BOUNDS,
    _COMPLIANCE_MAX,
    BicycleParameters,
    _bound_kind,
)
from .whipple import sincos

__all__ = [
    "DesignRules",
    "ParameterColumns",
    "PowerLawWheelScaling",
    "WheelProperties",
    "WheelScaling",
    "build_parameter_columns",
    "build_parameters",
    "check_compliance_columns",
    "front_frame_placement",
    "rotate_inertia_xz",
    "steer_axis_coordinates",
]

_FIELDS = frozenset(f.name for f in fields(BicycleParameters))


@dataclass(frozen=True)
class WheelProperties:
    """Radius [m], mass [kg] and moments of inertia about a diameter (``Ixx``) and the axle
    (``Iyy``) [kg m^2] of one wheel."""

    radius: float
    mass: float
    Ixx: float
    Iyy: float


class WheelScaling(Protocol):
    """Mass properties of a wheel of ``radius`` given an anchor wheel.

    Implementations must return ``anchor`` itself (to round-off) when
    ``radius == anchor.radius``.
    """

    def __call__(self, radius: float, anchor: WheelProperties) -> WheelProperties: ...


@dataclass(frozen=True)
class PowerLawWheelScaling:
    """Wheel mass ``∝ r**mass_exponent`` and inertias ``∝ r**inertia_exponent``.

    Parameters
    ----------
    mass_exponent : float
        Exponent ``a`` of ``m = m0 (r / r0)**a``. Default 1: the mass of a spoked
        wheel is mostly rim and tyre, whose length grows with the radius.
    inertia_exponent : float
        Exponent ``b`` of ``I = I0 (r / r0)**b`` for both ``Ixx`` and ``Iyy``.
        Default 3 (``I ∝ m r^2`` with ``m ∝ r``). Scaling both inertias alike keeps
        the ratio ``Iyy / Ixx`` of the anchor wheel, so a physically possible wheel
        stays possible.

    Examples
    --------
    >>> law = PowerLawWheelScaling()
    >>> w = law(0.6, WheelProperties(radius=0.3, mass=2.0, Ixx=0.0603, Iyy=0.12))
    >>> round(w.mass, 12), round(w.Iyy, 12)
    (4.0, 0.96)
    """

    mass_exponent: float = 1.0
    inertia_exponent: float = 3.0

    def __post_init__(self) -> None:
        for name in ("mass_exponent", "inertia_exponent"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"wheel scaling {name!r} must be a finite number, not {v!r}")
            object.__setattr__(self, name, float(v))

    def __call__(self, radius: float, anchor: WheelProperties) -> WheelProperties:
        if not (isinstance(radius, (int, float)) and math.isfinite(radius) and radius > 0):
            raise ParameterError(f"wheel radius must be a positive number, not {radius!r}")
        ratio = float(radius) / anchor.radius
        fi = ratio**self.inertia_exponent
        return WheelProperties(
            radius=float(radius),
            mass=anchor.mass * ratio**self.mass_exponent,
            Ixx=anchor.Ixx * fi,
            Iyy=anchor.Iyy * fi,
        )


@dataclass(frozen=True)
class DesignRules:
    """How a factor change propagates to the other parameters.

    Parameters
    ----------
    wheel_scaling : WheelScaling or None
        Applied to a wheel whose radius is changed (``rR``/``rF``) unless its mass
        or inertia is also set explicitly; ``None`` keeps the base wheel's mass
        properties.
    correct_front_frame : bool
        Move the front-frame mass centre with the steer axis when ``w``, ``c`` or
        ``lam`` change (:func:`front_frame_placement`), unless ``xH``/``zH`` are
        set explicitly.
    rotate_front_inertia : bool
        Turn the front frame's inertia tensor with the steer axis when ``lam``
        changes (see the module notes); only with ``correct_front_frame``.
    """

    wheel_scaling: WheelScaling | None = field(default_factory=PowerLawWheelScaling)
    correct_front_frame: bool = True
    rotate_front_inertia: bool = True

    def __post_init__(self) -> None:
        for name in ("correct_front_frame", "rotate_front_inertia"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"design rule {name!r} must be True or False")
        if self.wheel_scaling is not None and not callable(self.wheel_scaling):
            raise ParameterError("design rule 'wheel_scaling' must be callable or None")


def steer_axis_coordinates(
    w: float, c: float, lam: float, x: float, z: float
) -> tuple[float, float]:
    """Coordinates of a point ``(x, z)`` relative to the steer axis.

    The steer axis meets the ground at ``x = w + c`` (the front contact point lies
    the trail ``c`` behind it) and is tilted back by ``lam`` from the vertical; its
    upward unit vector is ``s = (-sin lam, -cos lam)`` in ``(x, z)`` (z down) and its
    forward normal ``n = (cos lam, -sin lam)``.

    Parameters
    ----------
    w, c, lam : float
        Wheelbase [m], trail [m], steer-axis tilt [rad].
    x, z : float
        Point in the benchmark's global frame (origin at the rear contact) [m].

    Returns
    -------
    u : float
        Perpendicular distance from the axis, positive ahead of it [m]; for the
        front-assembly mass centre this is ``u_A`` of Meijaard et al. (2007, eq. A14):
        ``u = (x - w - c) cos lam - z sin lam``.
    s : float
        Position along the axis, upward from its ground point [m]:
        ``s = -(x - w - c) sin lam - z cos lam``.
    Scalars or arrays (any broadcastable shapes) alike.
    """
    dx = x - w - c
    sl, cl = sincos(lam)
    return dx * cl - z * sl, -dx * sl - z * cl


def rotate_inertia_xz(ixx: float, izz: float, ixz: float, angle: float) -> tuple[float, float, float]:
    """Turn an inertia tensor of the x-z plane by ``angle`` about the y axis.

    The rotation is the one that turns the steer axis of tilt ``lam`` into the axis
    of tilt ``lam + angle`` (``x' = x cos a + z sin a``, ``z' = -x sin a + z cos a``),
    and the tensor transforms as ``I' = R I R^T``; ``Iyy`` is unchanged.

    Returns
    -------
    (Ixx', Izz', Ixz') : tuple of float [kg m^2]
    """
    sa, ca = sincos(angle)
    ixx_n = ixx * ca * ca + 2.0 * ixz * ca * sa + izz * sa * sa
    izz_n = ixx * sa * sa - 2.0 * ixz * ca * sa + izz * ca * ca
    ixz_n = (izz - ixx) * ca * sa + ixz * (ca * ca - sa * sa)
    return ixx_n, izz_n, ixz_n


def front_frame_placement(
    base: BicycleParameters,
    *,
    w: float,
    c: float,
    lam: float,
    rotate_inertia: bool = True,
) -> dict[str, float]:
    """Front-frame mass centre (and inertia) that keep its place relative to the steer axis.

    Parameters
    ----------
    base : BicycleParameters
        Bicycle whose ``u_H`` and ``s_H`` (:func:`steer_axis_coordinates` of
        ``xH, zH``) are kept.
    w, c, lam : float, keyword-only
        New wheelbase [m], trail [m] and steer-axis tilt [rad].
    rotate_inertia : bool, keyword-only
        Also turn ``IHxx, IHzz, IHxz`` by ``lam - base.lam`` (module notes).

    Returns
    -------
    dict
        ``xH``, ``zH`` [m] and, with ``rotate_inertia``, ``IHxx``, ``IHzz``,
        ``IHxz`` [kg m^2]: ``x_H = w + c + u_H cos lam - s_H sin lam`` and
        ``z_H = -u_H sin lam - s_H cos lam``.
    """
    u, s = steer_axis_coordinates(base.w, base.c, base.lam, base.xH, base.zH)
    sl, cl = sincos(lam)
    out = {"xH": w + c + u * cl - s * sl, "zH": -u * sl - s * cl}
    if rotate_inertia:
        ixx, izz, ixz = rotate_inertia_xz(base.IHxx, base.IHzz, base.IHxz, lam - base.lam)
        out.update(IHxx=ixx, IHzz=izz, IHxz=ixz)
    return out


def build_parameters(
    base: BicycleParameters,
    changes: Mapping[str, float],
    *,
    rules: DesignRules | None = None,
) -> BicycleParameters:
    """The bicycle of one design run: ``base`` with ``changes`` and the design rules applied.

    Parameters
    ----------
    base : BicycleParameters
        The reference bicycle (the benchmark in the paper's campaigns); wheel
        scaling is anchored at its wheels and the front frame keeps its place
        relative to its steer axis.
    changes : mapping of str to float
        New values of some of the 25 benchmark parameters (the factor levels of the
        run). A parameter set explicitly here always wins over a rule: giving
        ``mF`` with ``rF`` switches off the wheel scaling of ``mF``, giving ``xH``
        switches off the front-frame correction of ``xH``.
    rules : DesignRules, keyword-only
        Default :class:`DesignRules()` (power-law wheels ``m ∝ r``, ``I ∝ r^3``,
        front frame corrected, its inertia turned with the axis).

    Returns
    -------
    BicycleParameters

    Raises
    ------
    ParameterError
        An unknown parameter name, or a resulting bicycle that is not physical.
    """
    rules = DesignRules() if rules is None else rules
    unknown = sorted(set(changes) - _FIELDS)
    if unknown:
        raise ParameterError(f"unknown bicycle parameter(s) in design: {', '.join(unknown)}")
    new: dict[str, float] = {}
    if rules.wheel_scaling is not None:
        for tag in ("R", "F"):
            rname = f"r{tag}"
            if rname in changes:
                anchor = WheelProperties(
                    radius=getattr(base, rname),
                    mass=getattr(base, f"m{tag}"),
                    Ixx=getattr(base, f"I{tag}xx"),
                    Iyy=getattr(base, f"I{tag}yy"),
                )
                wheel = rules.wheel_scaling(float(changes[rname]), anchor)
                new[f"m{tag}"] = wheel.mass
                new[f"I{tag}xx"] = wheel.Ixx
                new[f"I{tag}yy"] = wheel.Iyy
    if rules.correct_front_frame and any(k in changes for k in ("w", "c", "lam")):
        new.update(
            front_frame_placement(
                base,
                w=float(changes.get("w", base.w)),
                c=float(changes.get("c", base.c)),
                lam=float(changes.get("lam", base.lam)),
                rotate_inertia=rules.rotate_front_inertia,
            )
        )
    new.update({k: float(v) for k, v in changes.items()})
    return base.replace(**new)


#: The 25 benchmark parameters of many designs, one float array per field (shape
#: ``(n_designs,)``), with the field names of :class:`BicycleParameters`. The model
#: builders (:func:`bikemodel.whipple.whipple_matrices`,
#: :func:`bikemodel.compliant.compliant_matrices`) accept it in place of one bicycle and
#: return stacked matrices. Built by :func:`build_parameter_columns`.
ParameterColumns = make_dataclass(
    "ParameterColumns", [(f.name, np.ndarray) for f in fields(BicycleParameters)], frozen=True,
    namespace={"__doc__": "The 25 benchmark parameters of many designs, one array each.",
               "__len__": lambda self: int(np.shape(self.w)[0])},
)
ParameterColumns.__module__ = __name__


def build_parameter_columns(
    base: BicycleParameters,
    changes: Mapping[str, np.ndarray],
    *,
    rules: DesignRules | None = None,
    first_index: int = 0,
    item: str = "design",
) -> ParameterColumns:
    """Many design runs at once: :func:`build_parameters` vectorised over designs.

    Parameters
    ----------
    base : BicycleParameters
        The reference bicycle.
    changes : mapping of str to array_like, shape (n_designs,)
        New values of some of the 25 parameters, one array per parameter.
    rules : DesignRules, keyword-only
        As in :func:`build_parameters`. A :class:`PowerLawWheelScaling` is applied to
        whole arrays; another wheel-scaling callable is called design by design.
    first_index, item : keyword-only
        Index of the first design and the word for one in error messages (a study
        names its runs, ``item="run"``, as in its own list).

    Returns
    -------
    ParameterColumns
        Equal, design by design, to ``build_parameters(base, {k: v[i]}, rules=rules)``.

    Raises
    ------
    ParameterError
        Unknown names, arrays of different lengths, or a design that is not physical
        (the checks of :class:`BicycleParameters` on masses, radii, wheelbase, steer
        axis tilt, wheel and frame inertias, and its bounds on the magnitude of every
        length, mass and inertia, for every design at once). The message is the
        record's, followed by the first such design and how many more there are.
    """
    rules = DesignRules() if rules is None else rules
    unknown = sorted(set(changes) - _FIELDS)
    if unknown:
        raise ParameterError(f"unknown bicycle parameter(s) in design: {', '.join(unknown)}")
    ch = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in changes.items()}
    sizes = {v.shape for v in ch.values()}
    if len(sizes) > 1 or any(len(s) != 1 for s in sizes):
        raise ParameterError(f"design columns must be 1-D and of one length, got {sorted(sizes)}")
    n = next(iter(sizes))[0] if sizes else 1
    new: dict[str, np.ndarray] = {}
    law = rules.wheel_scaling
    if law is not None:
        for tag in ("R", "F"):
            rname = f"r{tag}"
            if rname not in ch:
                continue
            anchor = WheelProperties(radius=getattr(base, rname), mass=getattr(base, f"m{tag}"),
                                     Ixx=getattr(base, f"I{tag}xx"), Iyy=getattr(base, f"I{tag}yy"))
            r = ch[rname]
            if isinstance(law, PowerLawWheelScaling):
                if not np.all(np.isfinite(r) & (r > 0)):
                    raise ParameterError(f"wheel radius {rname!r} must be positive and finite")
                ratio = r / anchor.radius
                fi = ratio**law.inertia_exponent
                wheels = (anchor.mass * ratio**law.mass_exponent, anchor.Ixx * fi, anchor.Iyy * fi)
            else:
                props = [law(float(x), anchor) for x in r]
                wheels = tuple(np.array([getattr(wp, a) for wp in props])
                               for a in ("mass", "Ixx", "Iyy"))
            new[f"m{tag}"], new[f"I{tag}xx"], new[f"I{tag}yy"] = wheels
    if rules.correct_front_frame and any(k in ch for k in ("w", "c", "lam")):
        new.update(front_frame_placement(
            base, w=ch.get("w", base.w), c=ch.get("c", base.c), lam=ch.get("lam", base.lam),
            rotate_inertia=rules.rotate_front_inertia,
        ))
    new.update(ch)
    cols = {f: np.broadcast_to(np.asarray(new.get(f, getattr(base, f)), dtype=float), (n,))
            for f in (fl.name for fl in fields(BicycleParameters))}
    _check_columns(cols, first_index, item)
    return ParameterColumns(**cols)


def _fail(mask: np.ndarray, what: str, first_index: int, value: np.ndarray | None = None,
          item: str = "design") -> None:
    """ParameterError: ``what`` (``{value}``: the first flagged value), its first design.

    Worded as the record's own message, then ``in design 12 (and 3 more)``.
    """
    if np.any(mask):
        flagged = np.flatnonzero(mask)
        i = int(flagged[0])
        text = what.format(value=float(value[i])) if value is not None else what
        more = f" (and {flagged.size - 1} more)" if flagged.size > 1 else ""
        raise ParameterError(f"{text} in {item} {first_index + i}{more}")


def _check_columns(cols: Mapping[str, np.ndarray], first_index: int = 0,
                   item: str = "design") -> None:
    """The physical checks of :class:`BicycleParameters`, for all designs at once."""
    def fail(mask: np.ndarray, what: str, value: np.ndarray | None = None) -> None:
        _fail(mask, what, first_index, value, item)
    for name, v in cols.items():
        fail(~np.isfinite(v), f"bicycle parameter {name!r} must be finite, not {{value!r}}", v)
    for name in ("w", "rR", "rF", "mR", "mF", "mB", "mH", "IRxx", "IRyy", "IFxx", "IFyy"):
        fail(cols[name] <= 0, f"bicycle parameter {name!r} must be positive, not {{value!r}}",
             cols[name])
    fail(~(np.abs(cols["lam"]) < np.pi / 2), "bicycle parameter 'lam' (steer axis tilt) must "
         "lie strictly between -pi/2 and pi/2 rad, not {value!r}", cols["lam"])
    for tag in ("R", "F"):
        fail(cols[f"I{tag}yy"] > 2.0 * cols[f"I{tag}xx"] * (1.0 + 1e-12),
             f"bicycle parameters 'I{tag}yy' and 'I{tag}xx' break the triangle inequality "
             f"of a symmetric wheel (I{tag}yy <= 2 I{tag}xx)")
    for frame in ("B", "H"):
        ixx, iyy, izz, ixz = (cols[f"I{frame}{a}"] for a in ("xx", "yy", "zz", "xz"))
        names = f"'I{frame}xx', 'I{frame}yy', 'I{frame}zz', 'I{frame}xz'"
        mean, half = 0.5 * (ixx + izz), np.hypot(0.5 * (ixx - izz), ixz)
        lo, hi = mean - half, mean + half
        fail((lo <= 0) | (iyy <= 0), f"bicycle parameters {names} give an inertia tensor "
             "that is not positive definite")
        p = np.stack([iyy, lo, hi], -1)
        p.sort(-1)
        fail(p[..., 0] + p[..., 1] < p[..., 2] * (1 - 1e-12),
             f"bicycle parameters {names} break the triangle inequality")
    # the record's bounds on magnitudes (BicycleParameters: a 1e300 kg rider passes
    # the sign checks but overflows the model's matrices)
    for name, v in cols.items():
        kind = _bound_kind(name)
        if kind is None:
            continue
        lo, hi = _BOUNDS[kind]
        fail(np.abs(v) > hi, f"bicycle parameter {name!r} = {{value!r}} is beyond any bicycle "
             f"(a {kind} of at most {hi:g} SI units)", v)
        if name in _BOUNDED_BELOW:
            fail(np.abs(v) < lo, f"bicycle parameter {name!r} = {{value!r}} is below any "
                 f"bicycle (a {kind} of at least {lo:g} SI units)", v)


def check_compliance_columns(k_beta: np.ndarray, c_beta: np.ndarray, h_W: np.ndarray, *,
                             first_index: int = 0, item: str = "design") -> None:
    """The checks of :class:`~bikemodel.parameters.Compliance` on columns, all at once.

    Finite, ``k_beta > 0``, ``c_beta >= 0``, ``h_W >= 0`` and the record's upper
    bounds (``k_beta <= 1e12``, ``c_beta <= 1e9``, ``h_W <= 10``), for the
    vectorised studies that build one compliance per run as arrays.

    Raises
    ------
    ParameterError
        Worded as the record's message, naming the parameter, the first such
        design (its index plus ``first_index``) and how many more there are.
    """
    cols = {"k_beta": k_beta, "c_beta": c_beta, "h_W": h_W}
    cols = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in cols.items()}

    def fail(mask: np.ndarray, what: str, name: str) -> None:
        _fail(mask, what, first_index, np.broadcast_to(cols[name], mask.shape), item)
    for name, v in cols.items():
        fail(~np.isfinite(v), f"compliance parameter {name!r} must be finite, not {{value!r}}",
             name)
    fail(cols["k_beta"] <= 0, "compliance parameter 'k_beta' must be positive, not {value!r}",
         "k_beta")
    for name in ("c_beta", "h_W"):
        fail(cols[name] < 0, f"compliance parameter {name!r} must not be negative, not "
             f"{{value!r}}", name)
    for name, hi in _COMPLIANCE_MAX:
        fail(cols[name] > hi, f"compliance parameter {name!r} = {{value!r}} is beyond any "
             f"bicycle (at most {hi:g} SI units)", name)
