"""Quantiles of Student's t distribution, in pure Python (for the pipeline's intervals).

The uncertainty step needs one number per interval, ``t_{0.975}(nu)`` with the
Welch-Satterthwaite degrees of freedom ``nu`` (not an integer in general). Importing
:mod:`scipy.special` for it cost 0.3-0.45 s of a ~4 s command; this module computes it
from the regularized incomplete beta function (Press et al., *Numerical Recipes*, 3rd
ed., section 6.4, continued fraction by the modified Lentz method) and Newton's method,
and a test checks it against :func:`scipy.special.stdtrit` to 1e-12.
"""

from __future__ import annotations

import math
from statistics import NormalDist

__all__ = ["t_cdf", "t_quantile"]

_EPS = 1e-16
_TINY = 1e-300


def _beta_fraction(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (NR eq. 6.4.5), by Lentz."""
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > _TINY else _TINY)
    h = d
    for m in range(1, 10_000):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > _TINY else _TINY)
        c = 1.0 + aa / c
        c = c if abs(c) > _TINY else _TINY
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > _TINY else _TINY)
        c = 1.0 + aa / c
        c = c if abs(c) > _TINY else _TINY
        step = d * c
        h *= step
        if abs(step - 1.0) < _EPS:
            return h
    raise ArithmeticError(f"incomplete beta fraction did not converge (a={a}, b={b}, x={x})")


def _log_gamma_ratio(a: float) -> float:
    """``ln(Gamma(a + 1/2) / Gamma(a))``: the difference of :func:`math.lgamma` for small
    ``a``; for ``a >= 200``, where that difference loses digits (``lgamma(5e6)`` is 7e7),
    its asymptotic series, exact to the last digit there."""
    if a < 200.0:
        return math.lgamma(a + 0.5) - math.lgamma(a)
    return (0.5 * math.log(a) - 1.0 / (8.0 * a) + 1.0 / (192.0 * a**3)
            + 1.0 / (640.0 * a**5) - 17.0 / (14336.0 * a**7))


def t_cdf(t: float, dof: float) -> float:
    """``P(T <= t)`` for Student's t with ``dof > 0`` degrees of freedom (to ~1e-12 up to
    ``dof = 1e4``; beyond, the continued fraction's rounding grows, ~1e-10 at 1e7).

    ``P(T <= -|t|) = I_x(dof/2, 1/2) / 2`` with ``x = dof / (dof + t^2)``, the regularized
    incomplete beta function; ``x`` and ``1 - x`` and the logarithm of the prefactor are
    formed from ``u = t^2 / dof`` so that no digit is lost for large ``dof``.
    """
    if not dof > 0:
        raise ValueError(f"degrees of freedom must be positive, not {dof}")
    if math.isinf(dof):
        return NormalDist().cdf(t)
    if t == 0:
        return 0.5
    a, b = 0.5 * dof, 0.5
    u = t * t / dof
    x, y = 1.0 / (1.0 + u), u / (1.0 + u)          # x and 1 - x
    front = math.exp(_log_gamma_ratio(a) - 0.5 * math.log(math.pi) - a * math.log1p(u)
                     + b * (math.log(u) - math.log1p(u)))
    if x < (a + 1.0) / (a + b + 2.0):
        ibeta = front * _beta_fraction(a, b, x) / a
    else:
        ibeta = 1.0 - front * _beta_fraction(b, a, y) / b
    tail = 0.5 * ibeta
    return 1.0 - tail if t > 0 else tail


def _t_pdf(t: float, dof: float) -> float:
    log_c = _log_gamma_ratio(0.5 * dof) - 0.5 * math.log(dof * math.pi)
    return math.exp(log_c - 0.5 * (dof + 1.0) * math.log1p(t * t / dof))


def _large_dof_quantile(p: float, dof: float) -> float:
    """The quantile's expansion in ``1/dof`` about the normal quantile ``z`` (Abramowitz &
    Stegun 1964, eq. 26.7.5): its first omitted term is ~1e-20 of ``z`` at ``dof = 1e4``."""
    z = NormalDist().inv_cdf(p)
    z2 = z * z
    g1 = (z2 + 1.0) * z / 4.0
    g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0
    g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0
    g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0
    return z + (g1 + (g2 + (g3 + g4 / dof) / dof) / dof) / dof


def t_quantile(p: float, dof: float) -> float:
    """The ``t`` with ``P(T <= t) = p`` for Student's t with ``dof`` degrees of freedom.

    Parameters
    ----------
    p : float
        Probability, ``0 < p < 1``.
    dof : float
        Degrees of freedom, ``> 0`` (not necessarily an integer); ``inf`` gives the
        normal quantile.

    Notes
    -----
    Newton's method on :func:`t_cdf` from the normal quantile, kept inside a bracket
    that bisection shrinks whenever a Newton step would leave it; converged to a
    relative step of 1e-15. From ``dof = 1e4`` on, the expansion of A&S 26.7.5 instead.
    """
    if not 0.0 < p < 1.0:
        raise ValueError(f"p must lie strictly between 0 and 1, not {p}")
    if not dof > 0:
        raise ValueError(f"degrees of freedom must be positive, not {dof}")
    if math.isinf(dof):
        return NormalDist().inv_cdf(p)
    if dof >= 1e4:   # the continued fraction loses digits; the series has none to lose
        return _large_dof_quantile(p, dof)
    if p == 0.5:
        return 0.0
    if p < 0.5:
        return -t_quantile(1.0 - p, dof)
    lo, hi = 0.0, max(1.0, NormalDist().inv_cdf(p))
    while t_cdf(hi, dof) < p:          # heavy tails: the normal quantile is too small
        lo, hi = hi, 2.0 * hi
    t = 0.5 * (lo + hi)
    for _ in range(200):
        f = t_cdf(t, dof) - p
        if f > 0:
            hi = t
        else:
            lo = t
        step = f / _t_pdf(t, dof)
        new = t - step
        if not lo < new < hi:          # Newton would leave the bracket: bisect
            new = 0.5 * (lo + hi)
        if abs(new - t) <= 1e-15 * abs(new):
            return new
        t = new
    return t
