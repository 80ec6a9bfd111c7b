"""Levenberg-Marquardt least squares for batches of small problems (numpy only).

The circle fit (:mod:`modalid.circlefit`) solves two tiny nonlinear least-squares
problems per mode (3 parameters, 5-40 points), and the bootstrap
(:mod:`modalid.bootstrap`) solves the same two for hundreds of resampled FRFs at once.
Both use :func:`levenberg_marquardt`, which iterates every problem of a batch together
with numpy's stacked linear algebra. A general-purpose optimiser would cost more to
import (about 1.5 s for :mod:`lmfit`, 0.6 s for :mod:`scipy.optimize` on the project's
2-core machine) than the whole fit takes; the tests check the minima found here against
:func:`lmfit.minimize` and :func:`scipy.optimize.least_squares` on the same data.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["levenberg_marquardt"]

ResidualJacobian = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def levenberg_marquardt(resid_jac: ResidualJacobian, p0: np.ndarray, *,
                        iterations: int = 100, tol: float = 1e-12,
                        lower: np.ndarray | None = None, upper: np.ndarray | None = None
                        ) -> np.ndarray:
    """Minimise ``sum_i r_i(p)^2`` for each problem of a batch.

    Parameters
    ----------
    resid_jac : callable
        ``resid_jac(p)`` with ``p`` of shape ``(B, q)`` returns the residuals ``(B, n)``
        and their Jacobian ``d r / d p`` of shape ``(B, n, q)``.
    p0 : ndarray, shape (B, q)
        Starting parameters, one row per problem.
    iterations : int
        Most iterations (each one trial step of every unfinished problem).
    tol : float
        A problem stops when an accepted step changes no parameter by more than
        ``tol * (|p| + tol)``.
    lower, upper : ndarray, shape (q,), optional
        Bounds; a trial step is projected onto them.

    Returns
    -------
    ndarray, shape (B, q)
        The parameters at the minimum (or where a problem could improve no further).

    Notes
    -----
    Marquardt's scaling: the step solves ``(J^T J + mu diag(J^T J)) dp = -J^T r`` with
    ``mu`` divided by 10 after a step that lowers the cost and multiplied by 10 after
    one that does not; a problem whose ``mu`` exceeds 1e10 has converged as far as its
    arithmetic allows (Nocedal & Wright 2006, section 10.3).
    """
    p = np.array(p0, dtype=float, ndmin=2)
    mu = np.full(p.shape[0], 1e-3)
    r, J = resid_jac(p)
    cost = np.sum(r**2, axis=1)
    done = np.zeros(p.shape[0], dtype=bool)
    eye = np.eye(p.shape[1])
    for _ in range(iterations):
        Jt = np.swapaxes(J, 1, 2)
        JtJ = Jt @ J
        g = (Jt @ r[..., None])[..., 0]
        diag = np.diagonal(JtJ, axis1=1, axis2=2)
        A = JtJ + (mu[:, None] * np.maximum(diag, 1e-300))[:, :, None] * eye
        try:
            step = -np.linalg.solve(A, g[..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
        trial = p + np.where(done[:, None], 0.0, step)
        if lower is not None:
            trial = np.maximum(trial, lower)
        if upper is not None:
            trial = np.minimum(trial, upper)
        r_t, J_t = resid_jac(trial)
        cost_t = np.sum(r_t**2, axis=1)
        better = ~done & np.isfinite(cost_t) & (cost_t <= cost)
        small = np.all(np.abs(trial - p) <= tol * (np.abs(p) + tol), axis=1)
        p = np.where(better[:, None], trial, p)
        r = np.where(better[:, None], r_t, r)
        J = np.where(better[:, None, None], J_t, J)
        cost = np.where(better, cost_t, cost)
        mu = np.where(better, mu * 0.1, mu * 10.0)
        done |= (better & small) | (mu > 1e10)
        if done.all():
            break
    return p
