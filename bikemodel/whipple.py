"""The linearised Whipple-Carvallo bicycle of Meijaard et al. (2007).

Equations of motion for the lean angle phi and steer angle delta, ``q = (phi, delta)``::

    M q'' + v C1 q' + (g K0 + v^2 K2) q = 0                     (Meijaard 2007, eq. A1)

with the coefficient matrices built from the 25 benchmark parameters through the
derived quantities of the benchmark's appendix A.

References
----------
Meijaard, J. P., Papadopoulos, J. M., Ruina, A. and Schwab, A. L. (2007).
Proc. R. Soc. A 463, 1955-1982, appendix A. doi:10.1098/rspa.2007.1857
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .parameters import BicycleParameters

__all__ = ["DerivedQuantities", "ModelMatrices", "derived_quantities", "whipple_matrices"]


def sincos(angle: float | np.ndarray) -> tuple[float | np.ndarray, float | np.ndarray]:
    """``(sin, cos)`` of a scalar (Python floats: fast scalar arithmetic after) or an array."""
    if isinstance(angle, (int, float)):
        return math.sin(angle), math.cos(angle)
    return np.sin(angle), np.cos(angle)


@dataclass(frozen=True)
class DerivedQuantities:
    """Intermediate quantities of Meijaard et al. (2007), appendix A (eqs. A1-A20).

    Attributes
    ----------
    mT, xT, zT : float
        Total mass [kg] and its mass-centre coordinates [m] (eqs. A1-A3).
    ITxx, ITxz, ITzz : float
        Total inertia about the rear contact point [kg m^2] (eqs. A4-A6).
    mA, xA, zA : float
        Front-assembly (front frame + front wheel) mass and mass centre (eqs. A8-A10).
    IAxx, IAxz, IAzz : float
        Front-assembly inertia about its own mass centre [kg m^2] (eqs. A11-A13).
    uA : float
        Perpendicular distance of the front-assembly mass centre from the steer axis
        [m] (eq. A14).
    IAll, IAlx, IAlz : float
        Front-assembly inertia about the steer axis, and products with the x and z
        axes through the rear contact point: I_A(lambda lambda), I_A(lambda x),
        I_A(lambda z) [kg m^2] (eqs. A15-A17).
    mu : float
        Ratio of trail to wheelbase times cos(lambda) [-] (eq. A18).
    SR, SF, ST : float
        Gyrostatic coefficients I_Ryy/r_R, I_Fyy/r_F and their sum [kg m] (eq. A19).
    SA : float
        Static moment term m_A u_A + mu m_T x_T [kg m] (eq. A20).
    """

    mT: float
    xT: float
    zT: float
    ITxx: float
    ITxz: float
    ITzz: float
    mA: float
    xA: float
    zA: float
    IAxx: float
    IAxz: float
    IAzz: float
    uA: float
    IAll: float
    IAlx: float
    IAlz: float
    mu: float
    SR: float
    SF: float
    ST: float
    SA: float


def derived_quantities(p: BicycleParameters) -> DerivedQuantities:
    """Compute the appendix-A quantities of Meijaard et al. (2007) for ``p``.

    The wheels are rotationally symmetric, so ``I_Rzz = I_Rxx`` and ``I_Fzz = I_Fxx``.
    ``p`` may also be a :class:`bikemodel.design.ParameterColumns` (one array per
    parameter): every quantity is then an array over the designs.
    """
    sl, cl = sincos(p.lam)
    mT = p.mR + p.mB + p.mH + p.mF  # A1
    xT = (p.xB * p.mB + p.xH * p.mH + p.w * p.mF) / mT  # A2
    zT = (-p.rR * p.mR + p.zB * p.mB + p.zH * p.mH - p.rF * p.mF) / mT  # A3
    ITxx = (
        p.IRxx + p.IBxx + p.IHxx + p.IFxx
        + p.mR * p.rR**2 + p.mB * p.zB**2 + p.mH * p.zH**2 + p.mF * p.rF**2
    )  # A4
    ITxz = p.IBxz + p.IHxz - p.mB * p.xB * p.zB - p.mH * p.xH * p.zH + p.mF * p.w * p.rF  # A5
    ITzz = (
        p.IRxx + p.IBzz + p.IHzz + p.IFxx + p.mB * p.xB**2 + p.mH * p.xH**2 + p.mF * p.w**2
    )  # A6, with I_Rzz = I_Rxx and I_Fzz = I_Fxx (A7)
    mA = p.mH + p.mF  # A8
    xA = (p.xH * p.mH + p.w * p.mF) / mA  # A9
    zA = (p.zH * p.mH - p.rF * p.mF) / mA  # A10
    IAxx = p.IHxx + p.IFxx + p.mH * (p.zH - zA) ** 2 + p.mF * (p.rF + zA) ** 2  # A11
    IAxz = p.IHxz - p.mH * (p.xH - xA) * (p.zH - zA) + p.mF * (p.w - xA) * (p.rF + zA)  # A12
    IAzz = p.IHzz + p.IFxx + p.mH * (p.xH - xA) ** 2 + p.mF * (p.w - xA) ** 2  # A13
    uA = (xA - p.w - p.c) * cl - zA * sl  # A14
    IAll = mA * uA**2 + IAxx * sl**2 + 2.0 * IAxz * sl * cl + IAzz * cl**2  # A15
    IAlx = -mA * uA * zA + IAxx * sl + IAxz * cl  # A16
    IAlz = mA * uA * xA + IAxz * sl + IAzz * cl  # A17
    mu = p.c / p.w * cl  # A18
    SR = p.IRyy / p.rR  # A19
    SF = p.IFyy / p.rF
    ST = SR + SF
    SA = mA * uA + mu * mT * xT  # A20
    return DerivedQuantities(
        mT, xT, zT, ITxx, ITxz, ITzz, mA, xA, zA, IAxx, IAxz, IAzz, uA,
        IAll, IAlx, IAlz, mu, SR, SF, ST, SA,
    )


@dataclass(frozen=True)
class ModelMatrices:
    """Coefficient matrices of ``M q'' + (v C1 + C) q' + (g K0 + v^2 K2 + K) q = 0``.

    For the rigid bicycle ``q = (phi, delta)`` and the matrices are 2x2 with
    ``C = K = 0``; for the compliant bicycle ``q = (phi, delta, beta)`` and they are
    3x3 (Doria et al., eq. A1). A leading axis may stack several designs:
    every field then has shape ``(n_designs, n, n)``. The arrays are read-only views
    (float64); the arrays passed in are not changed.

    Attributes
    ----------
    M : ndarray
        Mass matrix [kg m^2].
    C1 : ndarray
        Speed-proportional damping-like matrix [kg m].
    K0 : ndarray
        Gravity stiffness matrix, multiplied by g [kg m].
    K2 : ndarray
        Speed-squared stiffness matrix [kg].
    C : ndarray
        Structural damping matrix [N m s/rad] (eq. A27).
    K : ndarray
        Structural stiffness matrix [N m/rad] (eq. A28).
    """

    M: np.ndarray
    C1: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    C: np.ndarray
    K: np.ndarray

    def __post_init__(self) -> None:
        # Read-only views, as the other records' arrays: a caller cannot change a model
        # in place, and the caller's own arrays are left writable.
        for name in ("M", "C1", "K0", "K2", "C", "K"):
            view = np.asarray(getattr(self, name), dtype=float).view()
            view.setflags(write=False)
            object.__setattr__(self, name, view)

    @property
    def n_dof(self) -> int:
        """Number of coordinates (2 rigid, 3 compliant)."""
        return self.M.shape[-1]

    @classmethod
    def stack(cls, items: list[ModelMatrices]) -> ModelMatrices:
        """Stack designs with the same number of coordinates along a new leading axis."""
        if not items:
            raise ValueError("cannot stack an empty list of model matrices")
        sizes = {m.n_dof for m in items}
        if len(sizes) != 1:
            raise ValueError(f"cannot stack models with different sizes {sorted(sizes)}")
        return cls(*(np.stack([getattr(m, f) for m in items]) for f in
                     ("M", "C1", "K0", "K2", "C", "K")))


def whipple_matrices(p: BicycleParameters) -> ModelMatrices:
    """The 2x2 benchmark matrices M, C1, K0, K2 of Meijaard et al. (2007), eqs. A21-A27.

    Parameters
    ----------
    p : BicycleParameters or ParameterColumns
        The bicycle, or many designs as :class:`bikemodel.design.ParameterColumns`.

    Returns
    -------
    ModelMatrices
        ``M``, ``C1``, ``K0``, ``K2`` as in the benchmark; ``C`` and ``K`` zero.
        Shape ``(2, 2)``, or ``(n_designs, 2, 2)`` for columns.

    Examples
    --------
    >>> m = whipple_matrices(BicycleParameters.benchmark())
    >>> round(float(m.M[0, 0]), 5)
    80.81722
    """
    d = derived_quantities(p)
    sl, cl = sincos(p.lam)
    M = matrix([
        [d.ITxx, d.IAlx + d.mu * d.ITxz],
        [d.IAlx + d.mu * d.ITxz, d.IAll + 2.0 * d.mu * d.IAlz + d.mu**2 * d.ITzz],
    ])  # A21-A22
    K0 = matrix([
        [d.mT * d.zT, -d.SA],
        [-d.SA, -d.SA * sl],
    ])  # A23-A24
    K2 = matrix([
        [0.0, (d.ST - d.mT * d.zT) / p.w * cl],
        [0.0, (d.SA + d.SF * sl) / p.w * cl],
    ])  # A25-A26
    C1 = matrix([
        [0.0, d.mu * d.ST + d.SF * cl + d.ITxz / p.w * cl - d.mu * d.mT * d.zT],
        [-(d.mu * d.ST + d.SF * cl), d.IAlz / p.w * cl + d.mu * (d.SA + d.ITzz / p.w * cl)],
    ])  # A27
    zero = np.zeros(M.shape)
    return ModelMatrices(M=M, C1=C1, K0=K0, K2=K2, C=zero, K=zero.copy())


def matrix(rows: list[list[object]]) -> np.ndarray:
    """A square matrix from rows of scalars or equal-shape arrays: (k, k) or (n, k, k)."""
    try:
        out = np.array(rows, dtype=float)  # all scalars: the common case, fast
    except ValueError:  # scalars mixed with arrays
        out = None
    if out is not None and out.ndim == 2:
        return out
    k = len(rows)
    entries = np.broadcast_arrays(*(np.asarray(x, dtype=float) for r in rows for x in r))
    return np.stack(entries, axis=-1).reshape(entries[0].shape + (k, k))
