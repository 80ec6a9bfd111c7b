"""The one state-matrix kernel: ``M^-1`` applied to the model's matrices, and ``A(v)``.

The second-order system ``M q'' + (v C1 + C) q' + (g K0 + v^2 K2 + K) q = 0``
(Meijaard et al. 2007, eq. 2; Doria et al., Appendix 1) is, with ``x = (q, q')``,
``x' = A(v) x`` where::

    A(v) = [[ 0,      I    ],        P(v) = M^-1 (g K0 + K) + v^2 M^-1 K2
            [ -P(v), -Q(v) ]]        Q(v) = v M^-1 C1 + M^-1 C

:func:`reduced_matrices` solves with ``M`` once per design; :func:`speed_blocks` gives
``P`` and ``Q`` at every speed; :func:`state_matrix` assembles ``A``. The eigenvalue
sweeps (:mod:`bikemodel.eigen`), the characteristic-polynomial engine
(:mod:`bikemodel.polyeig`) and the root finders (:mod:`bikemodel.stability`) all use
these, so there is one place where ``A(v)`` is defined.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .whipple import ModelMatrices

__all__ = ["ReducedMatrices", "reduced_matrices", "speed_blocks", "state_matrix"]


class ReducedMatrices(NamedTuple):
    """The coefficient matrices premultiplied by ``M^-1``, shape ``(..., n, n)`` each.

    ``PK = M^-1 (g K0 + K)`` [1/s^2], ``P2 = M^-1 K2`` [1/m^2], ``Q1 = M^-1 C1`` [1/m],
    ``QC = M^-1 C`` [1/s].
    """

    PK: np.ndarray
    P2: np.ndarray
    Q1: np.ndarray
    QC: np.ndarray


def reduced_matrices(mats: ModelMatrices, *, g: float) -> ReducedMatrices:
    """``M^-1`` applied once per design (stacked designs: leading axis) to every matrix."""
    # one factorisation of M per design for the five right-hand sides side by side
    # (2.5x faster than broadcasting M over five stacked solves, same values)
    rhs = np.concatenate([mats.K0, mats.K2, mats.K, mats.C1, mats.C], axis=-1)
    s0, s2, sk, q1, qc = np.split(np.linalg.solve(mats.M, rhs), 5, axis=-1)
    return ReducedMatrices(g * s0 + sk, s2, q1, qc)


def speed_blocks(r: ReducedMatrices, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``P(v)`` and ``Q(v)`` at every speed, shape ``(..., n_speeds, n, n)``."""
    vv = np.asarray(speeds, dtype=float)[:, None, None]
    P = r.PK[..., None, :, :] + vv**2 * r.P2[..., None, :, :]
    Q = vv * r.Q1[..., None, :, :] + r.QC[..., None, :, :]
    return P, Q


def state_matrix(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``A = [[0, I], [-P, -Q]]`` for blocks of any leading shape, shape ``(..., 2n, 2n)``."""
    P = np.asarray(P, dtype=float)
    n = P.shape[-1]
    A = np.zeros((*P.shape[:-2], 2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -P
    A[..., n:, n:] = -np.asarray(Q, dtype=float)
    return A
