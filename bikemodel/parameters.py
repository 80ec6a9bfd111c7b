"""Parameter records: the 25 benchmark parameters and the front-assembly compliance.

Both are frozen dataclasses whose field names are the symbols of Meijaard et al.
(2007, table 1) and of Doria et al. (compliance: ``k_beta``, ``c_beta``, ``h_W``).
Studies build variants with :func:`dataclasses.replace`, so a misspelt name raises
instead of being silently ignored, and every record is validated on construction.

Files are JSON objects with exactly these keys (SI units, angles in radians), the
same names that BicycleParameters uses for its ``Meijaard2007`` parameter set::

    {"w": 1.02, "c": 0.08, "lam": 0.3141592653589793, "rR": 0.3, "mR": 2.0,
     "IRxx": 0.0603, "IRyy": 0.12, "xB": 0.3, "zB": -0.9, "mB": 85.0, ...}

    {"k_beta": 4018.0, "c_beta": 28.3, "h_W": 0.137}

References
----------
Meijaard, J. P., Papadopoulos, J. M., Ruina, A. and Schwab, A. L. (2007).
Linearized dynamics equations for the balance and steer of a bicycle: a benchmark
and review. Proc. R. Soc. A 463, 1955-1982. doi:10.1098/rspa.2007.1857
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from .core.config import finite_float
from .core.fileio import read_mapping, write_json
from .errors import ParameterError

__all__ = [
    "DATASETS",
    "BicycleParameters",
    "Compliance",
    "damping_from_stiffness",
    "load_compliance",
    "load_parameters",
    "save_compliance",
    "save_parameters",
]

#: The repository's ``datasets`` folder (a checkout or an editable install only; what an
#: installed package needs is shipped in :mod:`bikemodel.data`).
DATASETS = Path(__file__).resolve().parent.parent / "datasets"

def _check_finite(owner: str, name: str, value: Any) -> float:
    return finite_float(value, f"{owner} parameter {name!r}", ParameterError)


#: Magnitudes a bicycle parameter may have [SI]: wide enough for toy models and cargo
#: bikes, narrow enough that the model's matrices cannot overflow (a 1e300 kg rider
#: passes a sign check but turns every eigenvalue into nan).
_BOUNDS = {"length": (1e-3, 100.0), "mass": (0.0, 1e5), "inertia": (0.0, 1e6)}
_LENGTHS = ("w", "c", "rR", "rF", "xB", "zB", "xH", "zH")
_MASSES = ("mR", "mF", "mB", "mH")


def _bound_kind(name: str) -> str | None:
    """``"length"``, ``"mass"`` or ``"inertia"``: which of :data:`_BOUNDS` applies (None: lam)."""
    return ("length" if name in _LENGTHS else "mass" if name in _MASSES
            else None if name == "lam" else "inertia")


#: Parameters with a lower bound too (the model divides by them).
_BOUNDED_BELOW = ("w", "rR", "rF")

#: Largest compliance parameters [SI] (Compliance, and the vectorised study columns).
_COMPLIANCE_MAX = (("k_beta", 1e12), ("c_beta", 1e9), ("h_W", 10.0))


def _check_bounds(p: Any) -> None:
    for f in fields(p):
        name, v = f.name, getattr(p, f.name)
        kind = _bound_kind(name)
        if kind is None:
            continue
        lo, hi = _BOUNDS[kind]
        if abs(v) > hi:
            raise ParameterError(f"bicycle parameter {name!r} = {v!r} is beyond any bicycle "
                                 f"(a {kind} of at most {hi:g} SI units)")
        # lower bounds only where the model divides (wheelbase, wheel radii): a tiny
        # product of inertia or a light frame is odd but computable
        if name in _BOUNDED_BELOW and abs(v) < lo:
            raise ParameterError(f"bicycle parameter {name!r} = {v!r} is below any "
                                 f"bicycle (a {kind} of at least {lo:g} SI units)")


@dataclass(frozen=True)
class BicycleParameters:
    """The 25 parameters of the Whipple-Carvallo benchmark bicycle [SI units].

    Frames and symbols follow Meijaard et al. (2007), table 1: x forward, z down,
    origin at the rear contact point; ``B`` is the rear frame with the rider, ``H``
    the front frame (handlebar and fork), ``R`` and ``F`` the rear and front wheels.

    Parameters
    ----------
    w : float
        Wheelbase [m].
    c : float
        Trail [m].
    lam : float
        Steer axis tilt from the vertical (pi/2 minus the head angle) [rad].
    rR, rF : float
        Rear and front wheel radius [m].
    mR, mF : float
        Rear and front wheel mass [kg].
    IRxx, IRyy, IFxx, IFyy : float
        Wheel moments of inertia about a diameter and about the axle [kg m^2].
    xB, zB, xH, zH : float
        Mass-centre coordinates of the rear and front frames [m].
    mB, mH : float
        Rear-frame (with rider) and front-frame mass [kg].
    IBxx, IByy, IBzz, IBxz, IHxx, IHyy, IHzz, IHxz : float
        Frame inertia tensors about their mass centres, in the global frame [kg m^2].

    Raises
    ------
    ParameterError
        A value is not a finite number, a mass, radius, wheelbase or principal
        inertia is not positive, an inertia tensor is not positive definite or
        breaks the triangle inequality, a wheel's diametral inertia exceeds its
        axial one by more than the triangle inequality allows, or ``|lam| >= pi/2``.

    Notes
    -----
    A wheel with ``Ixx = Izz`` (rotational symmetry) and axial ``Iyy`` is
    physically possible only if ``Iyy <= 2 Ixx`` (triangle inequality); a thin
    disc has ``Iyy = 2 Ixx``.
    """

    w: float
    c: float
    lam: float
    rR: float
    mR: float
    IRxx: float
    IRyy: float
    xB: float
    zB: float
    mB: float
    IBxx: float
    IByy: float
    IBzz: float
    IBxz: float
    xH: float
    zH: float
    mH: float
    IHxx: float
    IHyy: float
    IHzz: float
    IHxz: float
    rF: float
    mF: float
    IFxx: float
    IFyy: float

    def __post_init__(self) -> None:
        owner = "bicycle"
        for f in fields(self):
            object.__setattr__(self, f.name, _check_finite(owner, f.name, getattr(self, f.name)))
        for name in ("w", "rR", "rF", "mR", "mF", "mB", "mH"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(
                    f"bicycle parameter {name!r} must be positive, not {getattr(self, name)!r}"
                )
        if not abs(self.lam) < math.pi / 2:
            raise ParameterError(
                f"bicycle parameter 'lam' (steer axis tilt) must lie strictly between "
                f"-pi/2 and pi/2 rad, not {self.lam!r}"
            )
        for wheel in ("R", "F"):
            ixx, iyy = getattr(self, f"I{wheel}xx"), getattr(self, f"I{wheel}yy")
            for name, value in ((f"I{wheel}xx", ixx), (f"I{wheel}yy", iyy)):
                if value <= 0.0:
                    raise ParameterError(
                        f"bicycle parameter {name!r} must be positive, not {value!r}"
                    )
            if iyy > 2.0 * ixx * (1.0 + 1e-12):
                raise ParameterError(
                    f"bicycle parameters 'I{wheel}yy' = {iyy!r} and 'I{wheel}xx' = {ixx!r} "
                    f"break the triangle inequality of a symmetric wheel (I{wheel}yy <= "
                    f"2 I{wheel}xx)"
                )
        for frame in ("B", "H"):
            _check_frame_inertia(self, frame)
        _check_bounds(self)

    # -- construction and files -------------------------------------------------------

    @classmethod
    def benchmark(cls) -> BicycleParameters:
        """The benchmark bicycle of Meijaard et al. (2007), table 1."""
        from .data import BENCHMARK

        return load_parameters(BENCHMARK)

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str = "") -> BicycleParameters:
        """Build from a mapping with exactly the 25 keys; ``source`` prefixes messages."""
        return cls(**_exact_keys(cls, data, source))

    def to_dict(self) -> dict[str, float]:
        """The parameters as a new plain ``dict`` (insertion order as in table 1)."""
        return dataclasses.asdict(self)

    def replace(self, **changes: float) -> BicycleParameters:
        """A copy with ``changes`` applied and validated (a misspelt name raises)."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ParameterError(f"unknown bicycle parameter(s): {', '.join(unknown)}")
        return dataclasses.replace(self, **changes)


def _check_frame_inertia(p: BicycleParameters, frame: str) -> None:
    """Positive definiteness and triangle inequality of a frame's inertia tensor."""
    ixx, iyy, izz, ixz = (getattr(p, f"I{frame}{ax}") for ax in ("xx", "yy", "zz", "xz"))
    names = f"'I{frame}xx', 'I{frame}yy', 'I{frame}zz', 'I{frame}xz'"
    # The tensor is block diagonal (y is a principal axis by lateral symmetry):
    # eigenvalues are iyy and those of [[ixx, ixz], [ixz, izz]].
    mean, half_diff = 0.5 * (ixx + izz), math.hypot(0.5 * (ixx - izz), ixz)
    principal = sorted((iyy, mean - half_diff, mean + half_diff))
    if principal[0] <= 0.0:
        raise ParameterError(
            f"bicycle parameters {names} give an inertia tensor that is not positive "
            f"definite (principal moments {principal[0]:.6g}, {principal[1]:.6g}, "
            f"{principal[2]:.6g} kg m^2)"
        )
    a, b, cc = principal
    if cc > (a + b) * (1.0 + 1e-12):
        raise ParameterError(
            f"bicycle parameters {names} break the triangle inequality: the largest "
            f"principal moment {cc:.6g} exceeds the sum of the other two {a + b:.6g} kg m^2"
        )


def _exact_keys(cls: type, data: dict[str, Any], source: str) -> dict[str, Any]:
    where = f"{source}: " if source else ""
    if not isinstance(data, dict):
        raise ParameterError(f"{where}expected a mapping of parameters, not {type(data).__name__}")
    names = [f.name for f in fields(cls)]
    unknown = sorted(set(data) - set(names))
    missing = [n for n in names if n not in data]
    if unknown:
        raise ParameterError(f"{where}unknown parameter(s): {', '.join(unknown)}")
    if missing:
        raise ParameterError(f"{where}missing parameter(s): {', '.join(missing)}")
    return {n: data[n] for n in names}


def _load(cls: type, path: str | os.PathLike) -> Any:
    """Read a record of type ``cls`` from a file; every message starts with the file name."""
    source = str(path)
    try:
        return cls.from_dict(read_mapping(path), source=source)
    except ParameterError as exc:
        msg = str(exc)
        raise ParameterError(msg if msg.startswith(source) else f"{source}: {msg}") from None


def load_parameters(path: str | os.PathLike) -> BicycleParameters:
    """Read a bicycle parameter file: a flat JSON object of the 25 benchmark keys.

    A file whose name ends in ``.toml`` is read as TOML with the same keys
    (``w = 1.02`` one per line).

    Raises
    ------
    InputFileError
        The file is missing, unreadable or not a JSON object.
    ParameterError
        A key is unknown or missing, or a value is impossible; the message starts
        with the file name.
    """
    return _load(BicycleParameters, path)


def save_parameters(params: BicycleParameters, path: str | os.PathLike) -> None:
    """Write ``params`` as a JSON parameter file, atomically."""
    write_json(path, params.to_dict())


def damping_from_stiffness(k_beta: float) -> float:
    """Damping that keeps the damping ratio of Limebeer (2006) as stiffness changes.

    ``c_beta = 20 sqrt(k_beta / 2000)`` [N m s/rad] (eq. 32 of Doria et al.): 20
    N m s/rad at 2000 N m/rad, scaled with the square root of the stiffness.

    Parameters
    ----------
    k_beta : float
        Stiffness about the compliance axis [N m/rad], positive.

    Examples
    --------
    >>> round(damping_from_stiffness(4018.0), 1)
    28.3
    """
    k = _check_finite("compliance", "k_beta", k_beta)
    if k <= 0.0:
        raise ParameterError(f"compliance parameter 'k_beta' must be positive, not {k!r}")
    return 20.0 * math.sqrt(k / 2000.0)


@dataclass(frozen=True)
class Compliance:
    """Lumped lateral compliance of the front assembly (Doria et al., section 3).

    A revolute joint perpendicular to the steer axis, at distance ``h_W`` above the
    front wheel centre, lets the wheel rotate by ``beta`` against a spring and a damper.

    Parameters
    ----------
    k_beta : float
        Rotational stiffness about the compliance axis [N m/rad], positive.
    c_beta : float
        Rotational damping about the compliance axis [N m s/rad], non-negative.
    h_W : float
        Distance from the front wheel centre to the compliance axis [m],
        non-negative; 0 for a compliant wheel (axis through the hub).
    """

    k_beta: float
    c_beta: float
    h_W: float

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(
                self, f.name, _check_finite("compliance", f.name, getattr(self, f.name))
            )
        if self.k_beta <= 0.0:
            raise ParameterError(
                f"compliance parameter 'k_beta' must be positive, not {self.k_beta!r}"
            )
        # beyond these the 3-DOF model's eigenvalues lose every digit (stiffness 1e300
        # gave a weave speed of 0.027 m/s); 1e12 N m/rad is already rigid to 1e-9
        for name, hi in _COMPLIANCE_MAX:
            if getattr(self, name) > hi:
                raise ParameterError(f"compliance parameter {name!r} = "
                                     f"{getattr(self, name)!r} is beyond any bicycle "
                                     f"(at most {hi:g} SI units)")
        if self.c_beta < 0.0:
            raise ParameterError(
                f"compliance parameter 'c_beta' must not be negative, not {self.c_beta!r}"
            )
        if self.h_W < 0.0:
            raise ParameterError(
                f"compliance parameter 'h_W' must not be negative, not {self.h_W!r}"
            )

    @classmethod
    def wheel(cls) -> Compliance:
        """The paper's compliant wheel: k = 2888 N m/rad, c = 24 N m s/rad, h_W = 0 (Fig. 14)."""
        from .data import COMPLIANCE_WHEEL

        return load_compliance(COMPLIANCE_WHEEL)

    @classmethod
    def assembly(cls) -> Compliance:
        """The paper's compliant front assembly: 4018 N m/rad, 28.3 N m s/rad, 0.137 m (Fig. 16)."""
        from .data import COMPLIANCE_ASSEMBLY

        return load_compliance(COMPLIANCE_ASSEMBLY)

    @classmethod
    def from_stiffness(cls, k_beta: float, h_W: float) -> Compliance:
        """A compliance whose damping follows eq. 32 (:func:`damping_from_stiffness`)."""
        return cls(k_beta=k_beta, c_beta=damping_from_stiffness(k_beta), h_W=h_W)

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str = "") -> Compliance:
        """Build from a mapping with exactly the keys ``k_beta``, ``c_beta``, ``h_W``."""
        return cls(**_exact_keys(cls, data, source))

    def to_dict(self) -> dict[str, float]:
        """The compliance as a new plain ``dict``."""
        return dataclasses.asdict(self)


def load_compliance(path: str | os.PathLike) -> Compliance:
    """Read a compliance file: a JSON object (or ``.toml``) with keys ``k_beta``, ``c_beta``, ``h_W``.

    Raises
    ------
    InputFileError, ParameterError
        As :func:`load_parameters`.
    """
    return _load(Compliance, path)


def save_compliance(compliance: Compliance, path: str | os.PathLike) -> None:
    """Write ``compliance`` as a JSON compliance file, atomically."""
    write_json(path, compliance.to_dict())

