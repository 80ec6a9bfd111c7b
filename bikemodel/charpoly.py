"""Critical speeds without a speed grid: the characteristic polynomial and its boundaries.

The bicycle ``M q'' + (v C1 + C) q' + (g K0 + v^2 K2 + K) q = 0`` (Meijaard et al.
2007, eq. A1; Doria et al., eq. A1) has the characteristic polynomial::

    p(lambda, v) = det(lambda^2 M + lambda (v C1 + C) + g K0 + v^2 K2 + K)
                 = a_0 lambda^N + a_1(v) lambda^(N-1) + ... + a_N(v)          (1)

with ``N = 2 n`` (``n`` = 2 coordinates and ``N = 4`` for the rigid bicycle, ``n`` = 3
and ``N = 6`` with compliance). Every entry of the matrix has degree 2 in
``(lambda, v)`` together, so ``a_k(v)`` is a polynomial in ``v`` of degree at most
``k``; ``a_0 = det M > 0``. :func:`charpoly_coefficients` computes the coefficients of
every ``a_k`` exactly (to rounding), by expanding the 2x2 or 3x3 determinant of
polynomial entries, vectorised over designs.

A root crosses the imaginary axis only where (Routh-Hurwitz)

* ``a_N(v) = 0``: a real root crosses zero (capsize, static divergence).
  ``a_N = det(g K0 + v^2 K2 + K)`` is a polynomial in ``v^2`` of degree ``n``;
* ``Delta_{N-1}(v) = 0``: the ``(N-1)``-th Hurwitz determinant, which vanishes
  exactly when two roots sum to zero (Orlando's formula,
  ``Delta_{N-1} = +-a_0^(N-1) prod_{i<j} (lambda_i + lambda_j)``); a pair ``+-i omega``
  on the imaginary axis is a Hopf crossing (weave, wobble), a pair ``+-mu`` of real
  roots is spurious and is discarded. ``Delta_3 = a_1 a_2 a_3 - a_0 a_3^2 - a_1^2 a_4``
  has degree 6 in ``v`` (rigid); ``Delta_5`` of the sextic (13 terms) degree 15.
  Without structural damping (``C = 0``) ``a_k`` has the parity of ``k`` in ``v``, and
  ``Delta_{N-1}`` carries the factor ``v^2`` of the pendulum's symmetric roots at
  standstill; it is divided out.

:func:`boundary_crossings` finds ALL real zeros of these polynomials in
``[v_min, v_max]`` with a certified isolation (Descartes' rule of signs on Bernstein
coefficients with de Casteljau bisection), refines each to ``xtol`` (1e-12 m/s) with
Newton steps on the interpolant and Illinois iterations on the polynomial evaluated
directly, and labels each crossing by the
root that crosses: its frequency ``omega`` (the common root ``omega^2`` of the even
and odd parts of ``p(i omega)``), its eigenvector, and the direction
``sign(d Re lambda / dv)`` from implicit differentiation,
``d lambda / dv = -(dp/dv) / (dp/dlambda)``.

References
----------
Meijaard, J. P., Papadopoulos, J. M., Ruina, A. and Schwab, A. L. (2007).
Proc. R. Soc. A 463, 1955-1982. doi:10.1098/rspa.2007.1857
Gantmacher, F. R. (1959). The Theory of Matrices, vol. 2, ch. XV (Routh-Hurwitz,
Orlando's formula).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .core.units import BENCHMARK_GRAVITY
from .errors import ParameterError
from .whipple import ModelMatrices

__all__ = [
    "CrossingSet",
    "boundary_crossings",
    "charpoly_coefficients",
    "double_root_candidates",
    "double_root_newton",
    "hurwitz_determinant",
    "hurwitz_expanded",
    "quartic_discriminant",
    "real_roots",
]

#: Mode label codes of :class:`CrossingSet` (``modes[k]`` names code ``k``).
MODES = ("weave", "capsize", "castering", "wobble")
WEAVE, CAPSIZE, CASTERING, WOBBLE = range(4)


# -- the characteristic polynomial ---------------------------------------------------------


def _pmul(a: dict, b: dict) -> dict:
    """Product of bivariate polynomials stored as ``{(i, j): coefficient of lambda^i v^j}``."""
    out: dict = {}
    for (i, j), x in a.items():
        for (k, m), y in b.items():
            key = (i + k, j + m)
            out[key] = out[key] + x * y if key in out else x * y
    return out


def _charpoly_last(mats: ModelMatrices, g: float) -> np.ndarray:
    """:func:`charpoly_coefficients` with the designs on the LAST axis: ``(N+1, N+1, n_d)``."""
    M = np.asarray(mats.M, dtype=float)
    if M.ndim == 2:
        mats = ModelMatrices(*(np.asarray(getattr(mats, f), dtype=float)[None] for f in
                               ("M", "C1", "K0", "K2", "C", "K")))
        M = mats.M
    n = M.shape[-1]
    if n not in (2, 3):
        raise ValueError(f"expected 2x2 or 3x3 model matrices, not {n}x{n}")
    stiff = g * np.asarray(mats.K0, dtype=float) + mats.K

    def entry(r: int, s: int) -> dict:
        terms = {(2, 0): M[:, r, s], (1, 1): mats.C1[:, r, s], (1, 0): mats.C[:, r, s],
                 (0, 2): mats.K2[:, r, s], (0, 0): stiff[:, r, s]}
        return {key: np.asarray(x, dtype=float) for key, x in terms.items() if np.any(x)}

    E = [[entry(r, s) for s in range(n)] for r in range(n)]
    N = 2 * n
    out = np.zeros((N + 1, N + 1, M.shape[0]))
    # overflowing (1e300 kg) or nan matrices give non-finite coefficients, which the
    # root finders refuse by design index (boundary_crossings): no warnings here
    with np.errstate(over="ignore", invalid="ignore"):
        if n == 2:
            terms = [(1.0, _pmul(E[0][0], E[1][1])), (-1.0, _pmul(E[0][1], E[1][0]))]
        else:
            terms = [(sign, _pmul(_pmul(E[0][i], E[1][j]), E[2][k]))
                     for (i, j, k), sign in (((0, 1, 2), 1.0), ((1, 2, 0), 1.0),
                                             ((2, 0, 1), 1.0), ((0, 2, 1), -1.0),
                                             ((2, 1, 0), -1.0), ((1, 0, 2), -1.0))]
        for sign, poly in terms:
            for (i, j), x in poly.items():
                out[N - i, j] += sign * x
    return out


def charpoly_coefficients(mats: ModelMatrices, *, g: float = BENCHMARK_GRAVITY) -> np.ndarray:
    """Coefficients of ``p(lambda, v)`` of eq. (1) as polynomials in the speed.

    Parameters
    ----------
    mats : ModelMatrices
        One design (``(n, n)`` fields) or stacked designs (``(n_designs, n, n)``),
        ``n`` = 2 (rigid) or 3 (compliant).
    g : float, optional
        Gravitational acceleration [m/s^2].

    Returns
    -------
    ndarray, shape (n_designs, N + 1, N + 1) or (N + 1, N + 1) for one design
        ``a[..., k, j]`` is the coefficient of ``lambda^(N-k) v^j``, ``N = 2 n``, so that
        ``a_k(v) = sum_j a[..., k, j] v^j``; ``a[..., k, j] = 0`` for ``j > k``.

    Notes
    -----
    Each entry ``P_rs = M_rs lambda^2 + C1_rs v lambda + C_rs lambda + K2_rs v^2 +
    (g K0 + K)_rs`` is a bivariate polynomial of degree 2; the determinant is
    expanded (two products for n = 2, Sarrus' six for n = 3) with exact products of
    the polynomial entries, so the coefficients carry only the rounding of their own
    arithmetic (~1e-13 relative against ``numpy.poly`` of the state matrix).

    Examples
    --------
    >>> from bikemodel.whipple import whipple_matrices
    >>> from bikemodel.parameters import BicycleParameters
    >>> a = charpoly_coefficients(whipple_matrices(BicycleParameters.benchmark()))
    >>> a.shape, bool(a[0, 0] > 0)
    ((5, 5), True)
    """
    out = np.moveaxis(_charpoly_last(mats, g), -1, 0)
    return out[0] if np.ndim(mats.M) == 2 else out


def _eval(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``a_k(v)`` from design-last coefficients ``A`` (N+1, N+1, ...) at ``v`` (broadcast)."""
    deg = A.shape[1] - 1
    out = A[:, deg] * v
    for j in range(deg - 1, 0, -1):
        out = (out + A[:, j]) * v
    return out + A[:, 0]


def _deriv(A: np.ndarray) -> np.ndarray:
    """Coefficients of ``d a_k / dv``, same layout as ``A``."""
    out = np.zeros_like(A)
    shape = (1, -1) + (1,) * (A.ndim - 2)
    out[:, :-1] = A[:, 1:] * np.arange(1, A.shape[1]).reshape(shape)
    return out


def hurwitz_expanded(a: np.ndarray) -> np.ndarray:
    """``Delta_{N-1}`` by its expansion: 3 terms for N = 4, 13 for N = 6 (reference only).

    ``Delta_3 = a1 a2 a3 - a0 a3^2 - a1^2 a4``; for N = 6 the expansion of the 5x5
    Hurwitz matrix ``H_ij = a_(2j-i)``. It cancels badly for stiff compliance (1e-7
    relative at ``k_beta = 1e5``), so :func:`hurwitz_determinant` uses Routh's array.
    """
    if a.shape[0] == 5:
        a0, a1, a2, a3, a4 = a
        return a3 * (a1 * a2 - a0 * a3) - a1 * a1 * a4
    if a.shape[0] != 7:
        raise ValueError(f"expected 5 or 7 coefficients, got {a.shape[0]}")
    a0, a1, a2, a3, a4, a5, a6 = a
    return (
        a0 * (a5 * (a5 * (2.0 * a1 * a4 + a2 * a3 - a0 * a5) - a3 * a3 * a4)
              + a3 * a6 * (a3 * a3 - 3.0 * a1 * a5))
        + a1 * (a1 * (a6 * (2.0 * a2 * a5 + a3 * a4 - a1 * a6) - a4 * a4 * a5)
                + a2 * (a5 * (a3 * a4 - a2 * a5) - a3 * a3 * a6))
    )


def _hurwitz_matrix(a: np.ndarray) -> np.ndarray:
    N = a.shape[0] - 1
    H = np.zeros((*a.shape[1:], N - 1, N - 1))
    for i in range(N - 1):
        for j in range(N - 1):
            k = 2 * j - i + 1
            if 0 <= k <= N:
                H[..., i, j] = a[k]
    return H


def hurwitz_determinant(a: np.ndarray) -> np.ndarray:
    """The ``(N-1)``-th Hurwitz determinant of ``a_0 x^N + ... + a_N`` (N = 4 or 6).

    Parameters
    ----------
    a : ndarray, shape (N + 1, ...)
        Coefficients, ``a[k]`` of ``x^(N-k)``, any trailing shape.

    Returns
    -------
    ndarray
        ``Delta_{N-1} = det H``, ``H_ij = a_(2j-i)`` (i, j = 1..N-1), a polynomial of
        degree ``N - 1`` in the coefficients (``a1 a2 a3 - a0 a3^2 - a1^2 a4`` for N = 4).

    Notes
    -----
    Evaluated as the product ``c_2 c_3 ... c_N`` of the first column of Routh's array
    (Gaussian elimination of ``H``), since ``Delta_k = c_2 ... c_(k+1)``: accurate to
    ~1e-14 relative where the expansion (:func:`hurwitz_expanded`) loses up to ten
    digits to cancellation. Where a pivot is within 1e-8 of its row's size, the
    point is recomputed by LU factorisation of ``H`` (:func:`numpy.linalg.det`).
    """
    a = np.asarray(a, dtype=float)
    N = a.shape[0] - 1
    if N not in (4, 6):
        raise ValueError(f"expected 5 or 7 coefficients, got {N + 1}")
    shape = a.shape[1:]
    flat = a.reshape(N + 1, -1)
    prod = np.empty(flat.shape[1])
    weak = np.empty(flat.shape[1], dtype=bool)
    routh = _routh4 if N == 4 else _routh6
    # in blocks that stay in the cache: the elimination is a few dozen passes
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for s in range(0, flat.shape[1], _HURWITZ_BLOCK):
            prod[s:s + _HURWITZ_BLOCK], weak[s:s + _HURWITZ_BLOCK] = routh(
                flat[:, s:s + _HURWITZ_BLOCK])
    weak |= ~np.isfinite(prod)
    if np.any(weak):
        with np.errstate(over="ignore", invalid="ignore"):  # overflow stays inf: refused
            prod[weak] = np.linalg.det(_hurwitz_matrix(flat[:, weak]))
    return prod.reshape(shape)


_HURWITZ_BLOCK = 16384


def _small(c: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """A Routh pivot ``c`` small against its neighbours ``x, y, z``: elimination unsafe."""
    return ~(np.abs(c) > 1e-8 * (np.abs(x) + np.abs(y) + np.abs(z)))


def _routh4(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Routh's array of a quartic: ``Delta_3 = a1 b1 c1`` and the weak-pivot flags."""
    a0, a1, a2, a3, a4 = a
    weak = _small(a1, a0, a2, a3)
    b1 = (a1 * a2 - a0 * a3) / a1
    weak |= _small(b1, a1, a3, a4)
    c1 = (b1 * a3 - a1 * a4) / b1
    return a1 * b1 * c1, weak


def _routh6(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Routh's array of a sextic: ``Delta_5 = a1 b1 c1 d1 e1`` and the weak-pivot flags.

    Rows ``[a0 a2 a4 a6] [a1 a3 a5] [b1 b2 a6] [c1 c2] [d1 a6] [e1]``: the
    elimination of :func:`hurwitz_determinant` written out, without its products by
    zero.
    """
    a0, a1, a2, a3, a4, a5, a6 = a
    weak = _small(a1, a0, a2, a5)
    b1 = (a1 * a2 - a0 * a3) / a1
    b2 = (a1 * a4 - a0 * a5) / a1
    weak |= _small(b1, a1, a3, a6)
    c1 = (b1 * a3 - a1 * b2) / b1
    c2 = (b1 * a5 - a1 * a6) / b1
    weak |= _small(c1, b1, b2, c2)
    d1 = (c1 * b2 - b1 * c2) / c1
    weak |= _small(d1, c1, c2, a6)
    e1 = (d1 * c2 - c1 * a6) / d1
    return a1 * b1 * c1 * d1 * e1, weak


def quartic_discriminant(a: np.ndarray) -> np.ndarray:
    """Discriminant of ``a_0 x^4 + a_1 x^3 + a_2 x^2 + a_3 x + a_4`` (``a``: shape (5, ...)).

    Zero exactly where two roots coincide; for the rigid bicycle a polynomial of
    degree 12 in ``v`` (each term has index weight 12). Negative when the quartic has
    one complex pair and two real roots, positive with none or two pairs.
    """
    a0, a1, a2, a3, a4 = a
    return (256 * a0**3 * a4**3 - 192 * a0**2 * a1 * a3 * a4**2 - 128 * a0**2 * a2**2 * a4**2
            + 144 * a0**2 * a2 * a3**2 * a4 - 27 * a0**2 * a3**4
            + 144 * a0 * a1**2 * a2 * a4**2 - 6 * a0 * a1**2 * a3**2 * a4
            - 80 * a0 * a1 * a2**2 * a3 * a4 + 18 * a0 * a1 * a2 * a3**3
            + 16 * a0 * a2**4 * a4 - 4 * a0 * a2**3 * a3**2 - 27 * a1**4 * a4**2
            + 18 * a1**3 * a2 * a3 * a4 - 4 * a1**3 * a3**3 - 4 * a1**2 * a2**3 * a4
            + a1**2 * a2**2 * a3**2)


def double_root_candidates(mats: ModelMatrices, *, v_min: float, v_max: float,
                           g: float = BENCHMARK_GRAVITY,
                           xtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Speeds in ``[v_min, v_max]`` where two roots of the rigid bicycle coincide.

    The zeros of the quartic's discriminant (:func:`quartic_discriminant`, degree 12
    in ``v``), isolated and refined as in :func:`boundary_crossings`. Among them is
    the speed where the two real weave roots merge into the weave pair. The
    discriminant's expansion cancels badly near its zeros, so these are starting
    points (to ~1e-5 m/s) for :func:`double_root_newton`, not final values.

    Returns
    -------
    design, speed : ndarray
        Index of the design and speed [m/s] of each zero.
    """
    A = _charpoly_last(mats, g)
    if A.shape[0] != 5:
        raise ValueError("double_root_candidates takes rigid (2x2) model matrices")
    _refuse_non_finite(~np.isfinite(A).all(axis=(0, 1)), None,
                       "characteristic-polynomial coefficients are not all")
    return _roots_of(A, "disc", 12, float(v_min), float(v_max), xtol)


def double_root_newton(mats: ModelMatrices, lam: np.ndarray, v: np.ndarray, *,
                       g: float = BENCHMARK_GRAVITY, iterations: int = 30) -> tuple[
                           np.ndarray, np.ndarray, np.ndarray]:
    """Newton's method on ``p = dp/dlambda = 0`` for a real double root ``(lambda, v)``.

    Parameters
    ----------
    mats : ModelMatrices
        Stacked designs, one per starting point.
    lam, v : ndarray
        Starting root [1/s] and speed [m/s] per design (e.g. the rigid bicycle's
        double root for a compliant one).

    Returns
    -------
    lam, v : ndarray
        The double root and its speed.
    converged : ndarray of bool
    """
    A = _charpoly_last(mats, g)
    dA = _deriv(A)
    N = A.shape[0] - 1
    lam, v = np.array(lam, dtype=float), np.array(v, dtype=float)
    conv = np.zeros(lam.shape, dtype=bool)
    pw = np.arange(N, -1, -1)[:, None]  # power of lambda of each a_k
    for _ in range(iterations):
        a, da = _eval(A, v), _eval(dA, v)
        L = lam[None, :]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            x0 = L ** np.maximum(pw, 0)
            x1 = pw * L ** np.maximum(pw - 1, 0)
            x2 = pw * (pw - 1) * L ** np.maximum(pw - 2, 0)
            p_l, p_ll = (a * x1).sum(0), (a * x2).sum(0)
            p_v, p_lv = (da * x0).sum(0), (da * x1).sum(0)
            p = (a * x0).sum(0)
            det = p_l * p_lv - p_v * p_ll
            dl = (p * p_lv - p_v * p_l) / det
            dv = (p_l * p_l - p * p_ll) / det
        ok = np.isfinite(dl) & np.isfinite(dv)
        lam = np.where(ok, lam - dl, lam)
        v = np.where(ok, v - dv, v)
        conv = ok & (np.abs(dv) <= 1e-13 * np.maximum(1.0, np.abs(v)))
        if conv.all():
            break
    return lam, v, conv


# -- certified real roots of polynomials on an interval -----------------------------------


def _cheb_nodes(m: int) -> np.ndarray:
    """Chebyshev extreme points on [0, 1], ends included (``m >= 2``).

    With the ends among the nodes the first and last Bernstein coefficients are the
    end values themselves, so the sign of the polynomial at ``v_min`` and ``v_max``
    is never lost to the rounding of the interpolation.
    """
    return 0.5 - 0.5 * np.cos(np.arange(m) * np.pi / (m - 1))


def _split(B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """De Casteljau subdivision at the midpoint: Bernstein coefficients of both halves."""
    deg = B.shape[1] - 1
    left = np.empty_like(B)
    right = np.empty_like(B)
    cur = B
    left[:, 0] = cur[:, 0]
    right[:, deg] = cur[:, deg]
    for r in range(1, deg + 1):
        cur = 0.5 * (cur[:, :-1] + cur[:, 1:])
        left[:, r] = cur[:, 0]
        right[:, deg - r] = cur[:, -1]
    return left, right


def real_roots(
    bern: np.ndarray, *, tol: float = 1e-13, max_levels: int = 60
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Isolate every real root in [0, 1] of polynomials given by Bernstein coefficients.

    Parameters
    ----------
    bern : ndarray, shape (n_polys, deg + 1)
        Bernstein coefficients on [0, 1] of each polynomial.
    tol : float, optional
        Width in ``t`` below which an interval that still holds several sign
        variations is reported as a cluster (a multiple root or roots closer than
        ``tol``).

    Returns
    -------
    owner : ndarray of int
        Polynomial of each isolating interval.

    Raises
    ------
    ValueError
        A coefficient is not finite (it has no sign to count).
    lo, hi : ndarray
        The interval ``[lo, hi]``, holding exactly one simple root when ``cluster``
        is False (the values at its ends then have opposite signs).
    cluster : ndarray of bool
        The interval is narrower than ``tol`` and holds a multiple root or a cluster
        of roots.

    Notes
    -----
    Descartes' rule of signs in the Bernstein basis: the number of sign variations
    of the coefficients bounds the number of roots in the open interval from above
    and has the same parity. An interval with no variation holds no root; one with
    one variation (and non-zero end values) holds exactly one simple root; any other
    is bisected (de Casteljau), and for a bisection tree of depth ``L`` the count of
    variations of the children never exceeds the parent's, so no root is lost
    however close roots lie. Coefficients are computed in floating point, so a root
    whose polynomial value is within rounding of zero over a width ``tol`` is
    reported as a cluster instead of being guessed.
    """
    B = np.asarray(bern, dtype=float)
    finite = np.isfinite(B).all(axis=1)
    if not finite.all():
        # a nan coefficient has no sign: its intervals would be split at every level
        # (2^max_levels of them)
        raise ValueError(f"Bernstein coefficients must be finite; row "
                         f"{int(np.flatnonzero(~finite)[0])} is not")
    owner = np.arange(B.shape[0])
    lo = np.zeros(B.shape[0])
    width = 1.0
    out_o, out_lo, out_hi, out_c = [], [], [], []
    for _level in range(max_levels + 1):
        if B.shape[0] == 0:
            break
        s = np.sign(B)
        none = np.all(s > 0, axis=1) | np.all(s < 0, axis=1)
        flips = (s[:, :-1] * s[:, 1:] <= 0).sum(axis=1)
        single = (flips == 1) & (s[:, 0] * s[:, -1] < 0)
        small = width <= tol or _level == max_levels
        done = single | (~none & small)
        if done.any():
            out_o.append(owner[done])
            out_lo.append(lo[done])
            out_hi.append(lo[done] + width)
            out_c.append(~single[done])
        keep = ~(none | done)
        B, owner, lo = B[keep], owner[keep], lo[keep]
        if B.shape[0] == 0:
            break
        left, right = _split(B)
        width *= 0.5
        B = np.concatenate([left, right])
        owner = np.concatenate([owner, owner])
        lo = np.concatenate([lo, lo + width])
    if not out_o:
        e = np.empty(0)
        return e.astype(int), e, e, e.astype(bool)
    o = np.concatenate(out_o)
    a = np.concatenate(out_lo)
    b = np.concatenate(out_hi)
    c = np.concatenate(out_c)
    order = np.lexsort((a, o))
    return o[order], a[order], b[order], c[order]


def _illinois(fun, a: np.ndarray, b: np.ndarray, fa: np.ndarray, fb: np.ndarray,
              xtol: float) -> np.ndarray:
    """Vectorised Illinois iteration on brackets ``[a, b]`` with ``fa * fb < 0``.

    ``fun(k, x)`` evaluates the function of bracket ``k`` (index array) at ``x``.
    Stops when the bracket is narrower than ``xtol`` or an iterate moves by less
    than ``xtol`` (the secant steps then shrink superlinearly).

    A secant step is kept at least ``xtol / 2`` inside the bracket: when the root lies
    within rounding of one end (the step would land on it, or beyond), the next
    evaluation half a tolerance inside either brackets it to ``xtol / 2`` or moves
    the far end, instead of bisecting the whole bracket step after step (the
    stagnation of the plain method when one end's value is already tiny).
    """
    a, b, fa, fb = (np.array(x, dtype=float) for x in (a, b, fa, fb))
    side = np.zeros(a.shape, dtype=int)
    active = np.ones(a.shape, dtype=bool)
    root = 0.5 * (a + b)
    prev = np.full(a.shape, np.inf)
    for _ in range(200):
        k = np.flatnonzero(active)
        if k.size == 0:
            break
        denom = fb[k] - fa[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = b[k] - fb[k] * (b[k] - a[k]) / denom
        bad = ~np.isfinite(x)
        x = np.where(bad, 0.5 * (a[k] + b[k]), x)
        inset = np.minimum(0.5 * xtol, 0.25 * (b[k] - a[k]))
        x = np.clip(x, a[k] + inset, b[k] - inset)
        fx = fun(k, x)
        root[k] = x
        done = (fx == 0) | (np.abs(x - prev[k]) <= xtol)
        prev[k] = x
        left = np.sign(fx) == np.sign(fa[k])
        up = left & ~done
        dn = ~left & ~done
        ka, kb = k[up], k[dn]
        a[ka], fa[ka] = x[up], fx[up]
        fb[ka] = np.where(side[ka] == 1, 0.5 * fb[ka], fb[ka])
        side[ka] = 1
        b[kb], fb[kb] = x[dn], fx[dn]
        fa[kb] = np.where(side[kb] == -1, 0.5 * fa[kb], fa[kb])
        side[kb] = -1
        tight = ~done & ((b[k] - a[k]) <= xtol)
        root[k[tight]] = 0.5 * (a[k[tight]] + b[k[tight]])
        active[k[done | tight]] = False
    return root


# -- boundary crossings -------------------------------------------------------------------


@dataclass(frozen=True)
class CrossingSet:
    """Stability-boundary crossings of many designs, as flat arrays sorted by design, speed.

    Attributes
    ----------
    design : ndarray of int
        Index of the design of each crossing.
    speed : ndarray
        Crossing speed [m/s].
    hopf : ndarray of bool
        True for a pair ``+-i omega`` crossing (``Delta_{N-1} = 0``), False for a real
        root crossing zero (``a_N = 0``).
    omega : ndarray
        Crossing frequency [rad/s] (0 for a real crossing).
    mode : ndarray of int
        Code into :data:`MODES` (weave, capsize, castering, wobble) of the root that crosses.
    direction : ndarray of int
        +1 when the root moves into the right half-plane as the speed rises
        (destabilising), -1 when it leaves it (stabilising), 0 when undetermined
        (a tangency-like cluster).
    n_designs : int
        Number of designs analysed.
    """

    design: np.ndarray
    speed: np.ndarray
    hopf: np.ndarray
    omega: np.ndarray
    mode: np.ndarray
    direction: np.ndarray
    n_designs: int

    def first(self, mode: int, direction: int) -> np.ndarray:
        """Lowest speed per design of a ``mode`` crossing in ``direction``, ``nan`` if none."""
        out = np.full(self.n_designs, np.nan)
        sel = (self.mode == mode) & (self.direction == direction)
        d, v = self.design[sel], self.speed[sel]
        # sorted by design then speed: the first occurrence is the lowest speed
        first = np.ones(d.size, dtype=bool)
        first[1:] = d[1:] != d[:-1]
        out[d[first]] = v[first]
        return out

    def select(self, mode: int) -> tuple[np.ndarray, np.ndarray]:
        """``(design, speed)`` of every crossing of ``mode``."""
        sel = self.mode == mode
        return self.design[sel], self.speed[sel]


def _reduced(A: np.ndarray) -> np.ndarray:
    """Coefficients with ``a_k / v`` in place of the odd ``a_k`` (exact when ``C = 0``).

    Without structural damping every odd ``a_k`` is an odd polynomial in ``v``; each
    term of ``Delta_{N-1}`` holds ``N/2`` odd factors, so ``Delta_{N-1}`` of the reduced
    coefficients is ``Delta_{N-1} / v^(N/2)``, free of the standstill root ``v = 0``.
    """
    out = A.copy()
    out[1::2, :-1] = A[1::2, 1:]
    out[1::2, -1] = 0.0
    return out


def _boundary(A: np.ndarray, v: np.ndarray, kind: str) -> np.ndarray:
    """The boundary polynomial (``a_N`` or ``Delta_{N-1}``) at ``v`` from coefficients ``A``."""
    a = _eval(A, v)
    return _kind_value(a, kind)


def _kind_value(a: np.ndarray, kind: str) -> np.ndarray:
    if kind == "real":
        return a[-1]
    if kind == "disc":
        return quartic_discriminant(a)
    return hurwitz_determinant(a)


_CHEB: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _interpolation(deg: int) -> tuple[np.ndarray, np.ndarray]:
    """Matrices taking values at :func:`_cheb_nodes` to Bernstein and to Chebyshev coefficients."""
    if deg not in _CHEB:
        t = _cheb_nodes(deg + 1)
        k = np.arange(deg + 1)
        binom = np.array([math.comb(deg, i) for i in k], dtype=float)
        bern = binom * t[:, None] ** k * (1 - t[:, None]) ** (deg - k)
        cheb = np.polynomial.chebyshev.chebvander(2 * t - 1, deg)
        _CHEB[deg] = (np.linalg.inv(bern).T, np.linalg.inv(cheb).T)
    return _CHEB[deg]


def _clenshaw(c: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Chebyshev series ``sum_k c[k] T_k(x)`` per column (Clenshaw's recurrence).

    ``c`` has the coefficients first, ``(deg + 1, n)``, so each step reads one
    contiguous row.
    """
    b1 = np.zeros_like(x)
    b2 = np.zeros_like(x)
    x2 = 2 * x
    for k in range(c.shape[0] - 1, 0, -1):
        b1, b2 = c[k] + x2 * b1 - b2, b1
    return c[0] + x * b1 - b2


def _newton_bracketed(c: np.ndarray, dc: np.ndarray, a: np.ndarray, b: np.ndarray,
                      fa: np.ndarray, tol: float) -> np.ndarray:
    """Newton's method on Chebyshev series ``c`` (``x = 2 t - 1``) kept inside ``[a, b]``.

    ``c`` and its derivative ``dc`` are ``(deg + 1, n)``, one bracket per column.

    Each bracket holds one simple root (``f(a) f(b) < 0``); a Newton step that leaves
    the bracket is replaced by bisection, and the bracket shrinks with every
    evaluation, so convergence is quadratic near the root and never lost.
    """
    a, b, fa = a.copy(), b.copy(), fa.copy()
    # Start from the shorter of the Newton steps from the two ends (the nearer end in
    # the linear model), not the midpoint: a root close to an end of a piece whose
    # polynomial grows like a high power of t (the spurious zero of Delta_5 near
    # standstill of every damped design) took 10-20 linearly converging steps.
    fb = _clenshaw(c, 2 * b - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        sa = fa / _clenshaw(dc, 2 * a - 1)
        sb = fb / _clenshaw(dc, 2 * b - 1)
    x = np.where(np.abs(sa) <= np.abs(sb), a - sa, b - sb)
    x = np.where(np.isfinite(x) & (x > a) & (x < b), x, 0.5 * (a + b))
    out = x.copy()
    k = np.arange(a.size)
    # below this the value is rounding noise: the root is as accurate as it can be
    noise = 4 * np.finfo(float).eps * np.abs(c).sum(axis=0)
    for _ in range(100):
        f = _clenshaw(c, 2 * x - 1)
        df = _clenshaw(dc, 2 * x - 1)
        same = np.sign(f) == np.sign(fa)
        a = np.where(same, x, a)
        fa = np.where(same, f, fa)
        b = np.where(same, b, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = f / df
        nxt = x - step
        inside = np.isfinite(nxt) & (nxt > a) & (nxt < b)
        nxt = np.where(inside, nxt, 0.5 * (a + b))
        done = (np.abs(f) <= noise) | (np.abs(nxt - x) <= tol) | (b - a <= tol)
        out[k[done]] = np.where(np.abs(f[done]) <= noise[done], x[done], nxt[done])
        live = ~done
        if not live.any():
            break
        k, c, dc, a, b, fa, x = (k[live], c[:, live], dc[:, live], a[live], b[live], fa[live],
                                 nxt[live])
        noise = noise[live]
    return out


def _rows_matmul(x: np.ndarray, m: np.ndarray, block: int = 1024) -> np.ndarray:
    """``x @ m`` for a tall ``x`` and a small ``m``, as a stack of ``block``-row products.

    One product of 10^5 rows is threaded by OpenBLAS, whose threads spin for work
    and on a busy 2-core machine made it 10x slower than one thread (3.8 against
    0.4 ms for 16384 x 16 rows); the stacked products of 1024 rows stay on one
    thread (the same dot products, summed in the kernel's own order).
    """
    n = x.shape[0]
    full = n - n % block
    out = np.empty((n, m.shape[1]))
    if full:
        out[:full] = (x[:full].reshape(-1, block, x.shape[1]) @ m).reshape(full, -1)
    if n > full:
        out[full:] = x[full:] @ m
    return out


#: Designs whose boundary polynomial is sampled in one pass of :func:`_roots_of`.
_SAMPLE_BLOCK = 1024

#: Breakpoints (fractions of the speed range) of the pieces interpolated separately.
_PIECES = (0.0, 0.125, 0.25, 0.5, 1.0)


def _roots_of(A: np.ndarray, kind: str, deg: int, v_min: float, v_max: float,
              xtol: float, ids: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """All zeros in [v_min, v_max] of one boundary polynomial of every design.

    On each piece of the range (breakpoints :data:`_PIECES`: the boundaries grow
    like ``v^deg``, and a piece is only resolved relative to its own largest value)
    the polynomial (degree ``deg``) is sampled at ``deg + 1`` Chebyshev points, which
    determines it; its Bernstein coefficients isolate the roots (:func:`real_roots`),
    Newton steps on its Chebyshev series refine each, and Illinois iterations on the
    polynomial evaluated directly polish it to ``xtol``. A cluster (multiple root)
    is kept only if the sign differs on its two sides.
    """
    n_d = A.shape[-1]
    cuts = v_min + (v_max - v_min) * np.asarray(_PIECES)
    p_lo, p_hi = cuts[:-1], cuts[1:]
    n_p = p_lo.size
    h_p = p_hi - p_lo
    nodes = p_lo[:, None] + h_p[:, None] * _cheb_nodes(deg + 1)[None, :]  # (n_p, deg+1)
    powers = (nodes.reshape(-1, 1) ** np.arange(A.shape[1])).T  # (n_j, n_p (deg+1))
    to_bern, to_cheb = _interpolation(deg)
    vals = np.empty((n_d * n_p, deg + 1))  # row = design * n_p + piece
    # in blocks of designs whose values at the nodes stay in the cache
    for s in range(0, n_d, _SAMPLE_BLOCK):
        As = A[:, :, s:s + _SAMPLE_BLOCK]
        # a[k, d, p, m] = sum_j A[k, j, d] v_pm^j, one matrix product
        a = (np.swapaxes(As, 1, 2) @ powers).reshape(A.shape[0], -1, deg + 1)
        vals[s * n_p:(s + As.shape[-1]) * n_p] = _kind_value(a, kind)
    # finite coefficients whose boundary polynomial overflows (Delta_5 has degree 5
    # in them): refused, naming the design (``ids``: the index of each, for messages)
    _refuse_non_finite(~np.isfinite(vals).all(axis=1).reshape(n_d, n_p).any(axis=1), ids,
                       "stability-boundary polynomial values are not all")
    scale = np.abs(vals).max(axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    vals /= scale
    row, lo, hi, cluster = real_roots(_rows_matmul(vals, to_bern),
                                      tol=1e-3 * xtol / (v_max - v_min))
    cheb = np.ascontiguousarray(_rows_matmul(vals[row], to_cheb).T)  # coefficients first
    dcheb = 2.0 * np.polynomial.chebyshev.chebder(cheb, axis=0)  # d/dt, x = 2 t - 1
    owner, piece = row // n_p, row % n_p

    t = 0.5 * (lo + hi)
    ends = np.stack([_clenshaw(cheb, 2 * lo - 1), _clenshaw(cheb, 2 * hi - 1)])
    ok = ~cluster & (ends[0] * ends[1] < 0)
    i = np.flatnonzero(ok)
    if i.size:
        # The polish below starts from a bracket of +-1e-9 of the piece around this
        # estimate: Newton need not go further than a thousandth of it (closer, its
        # steps only wander in the interpolant's rounding noise, up to 20 passes).
        t[i] = _newton_bracketed(cheb[:, i], dcheb[:, i], lo[i], hi[i], ends[0, i],
                                 max(0.1 * xtol / h_p[piece[i]].max(), 1e-12))
    h = h_p[piece]
    # clusters and rounding-level ends: a crossing only where the sign really changes
    keep = np.flatnonzero(ok | (ends[0] * ends[1] < 0))
    owner, v, h = owner[keep], p_lo[piece[keep]] + h[keep] * t[keep], h[keep]
    # The interpolant is accurate relative to its largest value over the whole range,
    # and Delta_5 grows like v^15: polish on the polynomial evaluated at the root
    # itself (relative accuracy there), within 1e-6 of the range of the estimate.
    if owner.size:
        delta = 1e-6 * h
        # a root on a piece's end is found from both pieces: keep one
        order = np.lexsort((v, owner))
        owner, v = owner[order], v[order]
        dup = np.zeros(owner.size, dtype=bool)
        dup[1:] = (owner[1:] == owner[:-1]) & (v[1:] - v[:-1] <= 2e-6 * (v_max - v_min))
        owner, v, delta = owner[~dup], v[~dup], delta[order][~dup]
        if kind == "hopf":
            # A zero of Delta_{N-1} where the two roots of zero sum are a real pair
            # +-mu is no crossing (the caller drops it, on omega^2 = -mu^2 < 0): those
            # clearly so at the estimate (omega^2 < -1e-6; every damped design has one
            # near standstill) are dropped before the polish. Near omega^2 = 0, and
            # where the frequency's quadratic has no real root (its -1 marker), the
            # caller decides on the polished root as before.
            x = _hopf_frequency(_eval(A[:, :, owner], v))
            far = (x < -1e-6) & (x != -1.0)
            owner, v, delta = owner[~far], v[~far], delta[~far]
        todo = np.ones(owner.size, dtype=bool)
        # a tight bracket first (the estimate is usually that good), then a wide one
        for width in (1e-3 * delta, delta):
            j = np.flatnonzero(todo)
            if j.size == 0:
                break
            a = np.maximum(v[j] - width[j], v_min)
            b = np.minimum(v[j] + width[j], v_max)
            Aj = A[:, :, owner[j]]
            fa, fb = _boundary(Aj, a, kind), _boundary(Aj, b, kind)
            ok = fa * fb < 0
            k = j[ok]
            if k.size:
                Ak = Aj[:, :, ok]
                v[k] = _illinois(lambda i, x, Ak=Ak: _boundary(Ak[:, :, i], x, kind),
                                 a[ok], b[ok], fa[ok], fb[ok], xtol)
            todo[k] = False
    return owner, v


def _hopf_frequency(a: np.ndarray) -> np.ndarray:
    """``omega^2`` of the pair ``+-i omega`` where ``Delta_{N-1} = 0`` (``a``: (N+1, m)).

    ``p(i omega) = 0`` splits into an even part ``E(x)`` and an odd part ``O(x)`` in
    ``x = omega^2``; at ``Delta_{N-1} = 0`` they share a root. For N = 4,
    ``O = a_3 - a_1 x`` gives ``x = a_3 / a_1``; for N = 6, ``O = a_5 - a_3 x + a_1 x^2``
    and of its two roots the one where ``E = a_6 - a_4 x + a_2 x^2 - a_0 x^3`` is
    smaller (relative to its terms) is taken. Negative or complex ``x`` marks a
    spurious zero (two real or complex roots with zero sum).
    """
    if a.shape[0] == 5:
        with np.errstate(divide="ignore", invalid="ignore"):
            return a[3] / a[1]
    a0, a1, a2, a3, a4, a5, a6 = a
    disc = a3 * a3 - 4.0 * a1 * a5
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        # stable quadratic roots
        qq = -0.5 * (-a3 - np.copysign(sq, -a3))
        x1 = qq / a1
        x2 = a5 / qq
    best = np.full(a0.shape, -1.0)
    err = np.full(a0.shape, np.inf)
    for x in (x1, x2):
        e = np.abs(a6 - a4 * x + a2 * x * x - a0 * x**3) / (
            np.abs(a6) + np.abs(a4 * x) + np.abs(a2 * x * x) + np.abs(a0 * x**3) + 1e-300)
        better = np.isfinite(x) & (e < err)
        best = np.where(better, x, best)
        err = np.where(better, e, err)
    return np.where(disc >= 0, best, -1.0)


def _lambda_rate(a: np.ndarray, da: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """``d lambda / dv = -(dp/dv) / (dp/dlambda)`` at a root ``lam`` (``a``, ``da``: (N+1, m))."""
    N = a.shape[0] - 1
    p_v = np.zeros(lam.shape, dtype=complex)
    p_l = np.zeros(lam.shape, dtype=complex)
    for k in range(N + 1):
        p_v = p_v * lam + da[k]
    for k in range(N):
        p_l = p_l * lam + (N - k) * a[k]
    with np.errstate(divide="ignore", invalid="ignore"):
        return -p_v / p_l


def _null_vector_beta_share(mats: ModelMatrices, d: np.ndarray, v: np.ndarray,
                            omega: np.ndarray, g: float) -> np.ndarray:
    """``|beta| / max(|phi|, |delta|, |beta|)`` of the null vector of ``P(i omega)`` (3x3)."""
    lam = 1j * omega
    P = ((lam**2)[:, None, None] * mats.M[d]
         + lam[:, None, None] * (v[:, None, None] * mats.C1[d] + mats.C[d])
         + g * mats.K0[d] + (v**2)[:, None, None] * mats.K2[d] + mats.K[d])
    # the null vector is orthogonal to the rows: cross products of row pairs; take
    # the largest of the three for accuracy
    cands = np.stack([np.cross(P[:, 0], P[:, 1]), np.cross(P[:, 1], P[:, 2]),
                      np.cross(P[:, 0], P[:, 2])], axis=1)
    best = np.linalg.norm(cands, axis=2).argmax(axis=1)
    vec = np.abs(cands[np.arange(d.size), best])
    return vec[:, 2] / vec.max(axis=1)


def _cubic_real_root(c0, c1, c2, c3):
    """The real root of largest magnitude-stable form of ``c0 x^3 + c1 x^2 + c2 x + c3``
    when the cubic has one real root (negative discriminant)."""
    b, c, d = c1 / c0, c2 / c0, c3 / c0
    p = c - b * b / 3.0
    q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    delta = (q / 2.0) ** 2 + (p / 3.0) ** 3
    s = np.sqrt(np.maximum(delta, 0.0))
    u = np.cbrt(-q / 2.0 + s)
    w = np.cbrt(-q / 2.0 - s)
    return u + w - b / 3.0


def _rigid_real_label(a: np.ndarray) -> np.ndarray:
    """Mode of the root at zero where ``a_4 = 0`` (rigid), as :func:`classify_modes` names it.

    The other roots are those of ``q = a_0 x^3 + a_1 x^2 + a_2 x + a_3``. Returns a
    code of :data:`MODES`, or -1 for the second (smaller) of two real weave roots.
    """
    c0, c1, c2, c3 = a[0], a[1], a[2], a[3]
    disc = 18 * c0 * c1 * c2 * c3 - 4 * c1**3 * c3 + c1**2 * c2**2 - 4 * c0 * c2**3 \
        - 27 * c0**2 * c3**2
    # Routh count of the cubic's roots with positive real part (c0 > 0)
    r1 = (c1 * c2 - c0 * c3) / np.where(c1 != 0, c1, 1e-300)
    col = np.stack([np.full_like(c1, c0) if np.ndim(c0) == 0 else c0, c1, r1, c3])
    n_pos = (np.sign(col[:-1]) != np.sign(col[1:])).sum(axis=0)
    # three real roots: zero ranks n_pos-th from the top among four real roots
    rank_label = np.array([WEAVE, -1, CAPSIZE, CASTERING])[np.clip(n_pos, 0, 3)]
    r = _cubic_real_root(c0, c1, c2, c3)
    s = 0.5 * (-c1 / c0 - r)  # real part of the cubic's complex pair
    merged = np.minimum(0.0, r) > s
    pair_label = np.where(merged, np.where(r < 0, WEAVE, -1), np.where(r < 0, CAPSIZE, CASTERING))
    return np.where(disc > 0, rank_label, pair_label)


def _rigid_hopf_label(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Weave, or the merged capsize-castering pair, for a rigid Hopf crossing at ``x = omega^2``.

    ``p = (lambda^2 + x)(a_0 lambda^2 + a_1 lambda + a_4 / x)``; as in
    :func:`bikemodel.modes.classify_modes`, the crossing pair is weave unless the
    other two roots are a pair with positive real part or two positive real roots.
    """
    a0, a1, a4 = a[0], a[1], a[4]
    c = a4 / x
    complex_other = a1 * a1 - 4 * a0 * c < 0
    not_weave = (complex_other & (a1 < 0)) | (~complex_other & (a1 < 0) & (c > 0))
    return np.where(not_weave, CAPSIZE, WEAVE)


def boundary_crossings(
    mats: ModelMatrices,
    *,
    v_min: float,
    v_max: float,
    g: float = BENCHMARK_GRAVITY,
    xtol: float = 1e-12,
    chunk: int = 8192,
    design_ids: np.ndarray | None = None,
) -> CrossingSet:
    """Every speed in ``[v_min, v_max]`` where a root crosses the imaginary axis.

    Parameters
    ----------
    mats : ModelMatrices
        Stacked designs, fields ``(n_designs, n, n)``, ``n`` = 2 or 3.
    v_min, v_max : float
        Studied speed range [m/s], ``0 <= v_min < v_max``.
    g : float, optional
        Gravitational acceleration [m/s^2].
    xtol : float, optional
        Accuracy [m/s] to which every crossing is refined (the polynomials'
        rounding limits it to ~1e-13 m/s on the benchmark).
    chunk : int, optional
        Designs per vectorised pass; memory stays flat in the number of designs
        (about 3 kB per rigid and 20 kB per compliant design of a pass).
    design_ids : array of int, optional
        The index to name for each design in error messages (default: its position;
        a caller analysing a subset passes the designs' indices in its own list).

    Returns
    -------
    CrossingSet
        Sorted by design, then speed.

    Raises
    ------
    ParameterError
        A design whose characteristic-polynomial coefficients, or the values of its
        boundary polynomials on the range, are not finite (inf or nan model
        matrices, or a 1e300 kg part whose products overflow): the message names the
        first such design's index (``design_ids``; and how many more there are). Such designs are
        refused rather than given nan speeds: a nan has no sign, and the root
        isolation would otherwise split its intervals at every level, without bound.

    Notes
    -----
    Boundaries (module notes): ``a_N(v)`` (degree ``N`` in ``v``, even) for real
    roots and ``Delta_{N-1}(v)`` (degree ``N (N - 1) / 2`` in ``v``: 6 rigid, 15
    compliant; ``N (N - 2) / 2`` after dividing by ``v^(N/2)`` without damping) for
    pairs.

    * Rigid bicycle (``C = K = 0``): both are polynomials in ``u = v^2``,
      ``a_4 = det(g K0 + u K2)`` and ``Delta_3 / v^2``, each a quadratic in ``u``, solved
      in closed form (every root, however close the two are; a double root is a
      tangency, not a crossing).
    * Otherwise each is sampled at ``degree + 1`` Chebyshev points of the range,
      which determines it, converted to Bernstein form, its roots isolated with
      certainty by :func:`real_roots`, and each refined by Illinois iterations on
      its Chebyshev series.

    A zero of ``Delta_{N-1}`` whose ``omega^2`` (:func:`_hopf_frequency`) is not
    positive is discarded (two roots ``+-mu`` of zero sum off the axis, not a
    crossing). Labels: a real crossing by the place of the zero root among the other
    three (rigid, as :func:`bikemodel.modes.classify_modes` orders them) or as
    capsize (compliant); a pair by the other two roots (rigid: weave, or the merged
    capsize-castering pair) or by its eigenvector (compliant: ``wobble`` when the
    front-assembly rotation ``beta`` is at least half the largest coordinate of the
    null vector of ``P(i omega)``, else ``weave``). Direction: the sign of
    ``Re(d lambda / dv)``, ``d lambda / dv = -(dp/dv) / (dp/dlambda)``.
    """
    M = np.asarray(mats.M)
    if M.ndim != 3:
        raise ValueError("boundary_crossings needs stacked designs, fields (n_designs, n, n)")
    if not (math.isfinite(v_min) and math.isfinite(v_max) and 0 <= v_min < v_max):
        raise ValueError(f"speed range must satisfy 0 <= v_min < v_max, not [{v_min}, {v_max}]")
    n_d = M.shape[0]
    ids = np.arange(n_d) if design_ids is None else np.asarray(design_ids)
    if ids.shape != (n_d,):
        raise ValueError(f"design_ids must hold one index per design ({n_d}), not {ids.shape}")
    parts = []
    for s in range(0, n_d, chunk):
        sub = ModelMatrices(*(np.asarray(getattr(mats, f))[s:s + chunk] for f in
                              ("M", "C1", "K0", "K2", "C", "K")))
        d, *rest = _crossings_chunk(sub, float(v_min), float(v_max), g, xtol, ids[s:s + chunk])
        parts.append((d + s, *rest))
    fields = [np.concatenate([p[i] for p in parts]) for i in range(6)]
    return CrossingSet(*fields, n_designs=n_d)


def _quadratic_roots(c0: np.ndarray, c1: np.ndarray, c2: np.ndarray) -> np.ndarray:
    """Real roots of ``c0 + c1 u + c2 u^2`` (``nan`` where none), shape ``(2, ...)``.

    The stable pair ``q = -(c1 + sign(c1) sqrt(disc)) / 2``, ``u = q / c2, c0 / q``; a
    double root (zero discriminant) is a tangency and gives ``nan``.
    """
    disc = c1 * c1 - 4.0 * c2 * c0
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -0.5 * (c1 + np.copysign(np.sqrt(disc), c1))
        u1 = np.where(c2 != 0, q / c2, -c0 / c1)
        u2 = np.where(c2 != 0, c0 / q, np.nan)
    bad = ~(disc > 0)
    return np.stack([np.where(bad & (c2 != 0), np.nan, u1), np.where(bad, np.nan, u2)])


def _rigid_chunk(A: np.ndarray, v_min: float, v_max: float):
    """Closed-form crossings of undamped rigid designs (``A``: (5, 5, n_d), design last).

    With ``C = K = 0``: ``a_1 = t_1 v``, ``a_2 = b_0 + b_2 u``, ``a_3 = v (c_1 + c_3 u)``,
    ``a_4 = e_0 + e_2 u + e_4 u^2`` (``u = v^2``), so ``a_4 = 0`` and
    ``Delta_3 / v^2 = t_1 a_2 (c_1 + c_3 u) - a_0 (c_1 + c_3 u)^2 - t_1^2 a_4 = 0`` are
    quadratics in ``u``; at a pair crossing ``omega^2 = a_3 / a_1 = (c_1 + c_3 u) / t_1``.
    """
    a0, t1, b0, b2 = A[0, 0], A[1, 1], A[2, 0], A[2, 2]
    c1, c3, e0, e2, e4 = A[3, 1], A[3, 3], A[4, 0], A[4, 2], A[4, 4]
    r0 = t1 * (b0 * c1 - t1 * e0) - a0 * c1 * c1
    r1 = t1 * (b0 * c3 + b2 * c1 - t1 * e2) - 2.0 * a0 * c1 * c3
    r2 = t1 * (b2 * c3 - t1 * e4) - a0 * c3 * c3
    roots = (*_quadratic_roots(e0, e2, e4), *_quadratic_roots(r0, r1, r2))
    lo2, hi2 = v_min * v_min, v_max * v_max
    cols = []
    for col, u in enumerate(roots):
        with np.errstate(invalid="ignore"):
            d = np.flatnonzero((u >= lo2) & (u <= hi2))
        u = u[d]
        v = np.sqrt(u)
        g = {name: x[d] for name, x in (("a0", a0), ("t1", t1), ("b0", b0), ("b2", b2),
                                         ("c1", c1), ("c3", c3), ("e0", e0), ("e2", e2),
                                         ("e4", e4))}
        s3 = g["c1"] + g["c3"] * u  # a3 / v
        a = np.stack([g["a0"], g["t1"] * v, g["b0"] + g["b2"] * u, s3 * v,
                      g["e0"] + u * (g["e2"] + g["e4"] * u)])
        with np.errstate(divide="ignore", invalid="ignore"):
            if col < 2:  # a real root at zero: d lambda/dv = -a4'(v) / a3(v)
                rate = -2.0 * (g["e2"] + 2.0 * g["e4"] * u) / s3
                label = _rigid_real_label(a)
                omega = np.zeros(d.size)
            else:
                x = s3 / g["t1"]
                ok = x > 0
                d, v, u, a, x = d[ok], v[ok], u[ok], a[:, ok], x[ok]
                g = {k: val[ok] for k, val in g.items()}
                omega = np.sqrt(x)
                da = np.stack([np.zeros(d.size), g["t1"], 2.0 * g["b2"] * v,
                               g["c1"] + 3.0 * g["c3"] * u,
                               2.0 * v * (g["e2"] + 2.0 * g["e4"] * u)])
                rate = _lambda_rate(a, da, 1j * omega).real
                label = _rigid_hopf_label(a, x)
        keep = label >= 0
        cols.append((d[keep], v[keep], np.full(keep.sum(), col >= 2), omega[keep],
                     label[keep], np.sign(rate[keep]).astype(int)))
    fields = [np.concatenate([c[i] for c in cols]) for i in range(6)]
    order = np.lexsort((fields[1], fields[0]))
    return tuple(f[order] for f in fields)


def _refuse_non_finite(bad: np.ndarray, ids: np.ndarray | None, what: str) -> None:
    """:class:`ParameterError` naming the first design flagged in ``bad``.

    ``ids`` holds the index to name for each design (default: its position).
    """
    if bad.any():
        idx = np.flatnonzero(bad)
        name = int(idx[0]) if ids is None else int(ids[idx[0]])
        more = f" (and {idx.size - 1} more)" if idx.size > 1 else ""
        raise ParameterError(f"design {name}{more}: its {what} finite "
                             f"(model matrices too large or not numbers); check its "
                             f"parameters")


def _crossings_chunk(mats: ModelMatrices, v_min: float, v_max: float, g: float, xtol: float,
                     ids: np.ndarray | None = None):
    A = _charpoly_last(mats, g)
    _refuse_non_finite(~np.isfinite(A).all(axis=(0, 1)), ids,
                       "characteristic-polynomial coefficients are not all")
    N = A.shape[0] - 1
    compliant = N == 6
    undamped = not np.any(mats.C)
    if not compliant and undamped and not np.any(mats.K):
        return _rigid_chunk(A, v_min, v_max)
    dA = _deriv(A)
    out = []

    # real roots crossing zero: a_N(v) = 0
    d, v = _roots_of(A[-1:], "real", N, v_min, v_max, xtol, ids)  # a_N: its own row
    a = _eval(A[:, :, d], v)
    da = _eval(dA[:, :, d], v)
    with np.errstate(divide="ignore", invalid="ignore"):
        direction = np.sign(-da[-1] / a[-2]).astype(int)
    label = np.full(d.size, CAPSIZE) if compliant else _rigid_real_label(a)
    keep = label >= 0
    out.append((d[keep], v[keep], np.zeros(keep.sum(), bool), np.zeros(keep.sum()),
                label[keep], direction[keep]))

    # pairs crossing the imaginary axis: Delta_{N-1}(v) = 0
    deg = N * (N - 1) // 2 - (N // 2 if undamped else 0)
    H = _reduced(A) if undamped else A
    d, v = _roots_of(H, "hopf", deg, v_min, v_max, xtol, ids)
    aH = _eval(H[:, :, d], v)
    x = _hopf_frequency(aH)
    real = x > 0
    d, v, x = d[real], v[real], x[real]
    a = aH[:, real] if H is A else _eval(A[:, :, d], v)
    da = _eval(dA[:, :, d], v)
    omega = np.sqrt(x)
    direction = np.sign(_lambda_rate(a, da, 1j * omega).real).astype(int)
    if compliant:
        share = _null_vector_beta_share(mats, d, v, omega, g)
        label = np.where(share >= 0.5, WOBBLE, WEAVE)
    else:
        label = _rigid_hopf_label(a, x)
    out.append((d, v, np.ones(d.size, bool), omega, label, direction))
    fields = [np.concatenate([o[i] for o in out]) for i in range(6)]
    order = np.lexsort((fields[1], fields[0]))
    fields = [f[order] for f in fields]
    fields[4] = fields[4].astype(int)
    return tuple(fields)
