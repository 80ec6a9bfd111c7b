"""Critical speeds and self-stability indexes, vectorised over designs.

Definitions (Doria et al., sections 5.1-5.2; Meijaard et al. 2007, section 5)
--------------------------------------------------------------------------------
weave speed ``v_w``
    The lowest speed in the studied range at which the real part of the weave
    pair crosses zero from positive to negative (weave becomes stable).
capsize speed ``v_c``
    The lowest speed in the studied range at which the capsize root crosses zero
    from negative to positive (capsize becomes unstable).
self-stability range
    ``v_c - v_w`` [m/s]. It is reported as computed, so a design whose capsize
    speed lies below its weave speed has a negative range (it is never
    self-stable); ``nan`` when either speed is missing.
self-stability area
    The area [m/s^2] between the speed axis and the real parts of the weave and
    capsize eigenvalues over the speeds where both are negative::

        A = integral from v_w to v_c of  -max(Re lambda_weave(v), Re lambda_capsize(v)) dv

    i.e. the area enclosed between the axis and the less stable of the two
    curves, which rises from the weave curve at ``v_w`` to the capsize curve at
    ``v_c``. It is 0 when ``v_c <= v_w`` and ``nan`` when either is missing. The
    integrand is smooth except where the two curves cross; those crossings are
    located by root finding and each smooth piece is integrated with 24-point
    Gauss-Legendre quadrature, which is exact to rounding for these analytic
    curves (the paper instead fitted polynomials to the curves).
wobble speeds
    Every speed in the studied range where the real part of the wobble pair
    changes sign (compliant model only).
weave formation speed
    The speed where the two real roots that become the weave pair meet
    (about 0.684 m/s on the benchmark).

Root finding
------------
Sign changes are bracketed on a speed grid (step ``dv``) from one batched
eigenvalue call for all designs and speeds, and every bracket of every design is
then refined at once by a vectorised Illinois (modified regula falsi) iteration to
``xtol = 1e-12`` m/s. Two crossings closer together than ``dv`` may be missed;
make ``dv`` smaller to resolve them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .charpoly import (
    CAPSIZE,
    WEAVE,
    WOBBLE,
    boundary_crossings,
    double_root_candidates,
    double_root_newton,
)
from .compliant import model_matrices
from .core.fileio import json_ready
from .core.units import BENCHMARK_GRAVITY
from .modes import CAPSIZE_COLUMN, WEAVE_COLUMN, WOBBLE_COLUMN, classify_modes
from .parameters import BicycleParameters, Compliance
from .polyeig import eigenvalues_from_blocks
from .statespace import reduced_matrices
from .whipple import ModelMatrices

__all__ = [
    "StabilityResult",
    "analyse_designs",
    "beyond_any_bicycle",
    "critical_speeds",
    "stability_arrays",
    "stability_indexes",
]

_XTOL = 1e-12
_N_GAUSS = 24


@dataclass(frozen=True)
class StabilityResult:
    """Critical speeds and self-stability indexes of one design.

    Attributes
    ----------
    weave_speed, capsize_speed : float
        ``v_w`` and ``v_c`` [m/s]; ``nan`` when there is no such crossing in the range.
    stable_range : float
        ``v_c - v_w`` [m/s] (negative when capsize goes unstable before weave
        stabilises); ``nan`` if either speed is missing.
    stable_area : float
        Self-stability area [m/s^2] (see module docs); 0 when ``v_c <= v_w``.
    wobble_speeds : tuple of float
        Speeds [m/s] where the wobble pair changes stability, ascending.
    wobble_unstable_in_range : bool
        Wobble is unstable somewhere between ``v_w`` and ``v_c`` (then the bicycle
        is not self-stable there, whatever the range says).
    weave_formation_speed : float
        Speed [m/s] where the weave pair forms from two real roots; ``nan`` if not
        in the range.
    v_min, v_max : float
        Studied speed range [m/s].
    compliant : bool
        Whether the model had front-assembly compliance.
    """

    weave_speed: float
    capsize_speed: float
    stable_range: float
    stable_area: float
    wobble_speeds: tuple[float, ...]
    wobble_unstable_in_range: bool
    weave_formation_speed: float
    v_min: float
    v_max: float
    compliant: bool

    @property
    def self_stable(self) -> bool:
        """True when there is a non-empty speed range with every mode stable."""
        return bool(self.stable_range > 0) and not self.wobble_unstable_in_range

    def to_dict(self) -> dict[str, object]:
        """Plain-``dict`` form with the keys of the ``bikemodel stability --json`` output."""
        return json_ready({
            "weave_speed": self.weave_speed,
            "capsize_speed": self.capsize_speed,
            "stable_range": self.stable_range,
            "stable_area": self.stable_area,
            "wobble_speeds": list(self.wobble_speeds),
            "wobble_unstable_in_range": self.wobble_unstable_in_range,
            "weave_formation_speed": self.weave_formation_speed,
            "self_stable": self.self_stable,
            "v_min": self.v_min,
            "v_max": self.v_max,
            "compliant": self.compliant,
        })


class _Batch:
    """Designs of one size prepared for fast evaluation of ``A(v)`` at (design, speed) pairs."""

    def __init__(self, mats: ModelMatrices, g: float, compliant: bool):
        self.n = mats.n_dof
        self.compliant = compliant
        self.r = reduced_matrices(mats, g=g)  # the one kernel (bikemodel.statespace)

    def modes(self, idx: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Classified eigenvalues for design ``idx[k]`` at speed ``v[k]``, shape (k, 2n)."""
        vv = v[:, None, None]
        r = self.r
        # A = [[0, I], [-P, -Q]] with P = PK + v^2 P2, Q = v Q1 + QC: its eigenvalues from
        # the characteristic polynomial (bikemodel.polyeig; LAPACK only where a
        # factorisation fails its check)
        lam = eigenvalues_from_blocks(r.PK[idx] + vv**2 * r.P2[idx],
                                      vv * r.Q1[idx] + r.QC[idx]).eigenvalues
        return classify_modes(lam, compliant=self.compliant)


# Functions of the classified eigenvalues whose zeros are the events of interest.
#: Shortest stable range taken as real [m/s]: far above the crossings' 1e-12 tolerance.
_MIN_RANGE = 1e-6


def _weave_re(lam: np.ndarray) -> np.ndarray:
    return lam[:, WEAVE_COLUMN].real


def _capsize_re(lam: np.ndarray) -> np.ndarray:
    return lam[:, CAPSIZE_COLUMN].real


def _wobble_re(lam: np.ndarray) -> np.ndarray:
    return lam[:, WOBBLE_COLUMN].real


def _weave_split(lam: np.ndarray) -> np.ndarray:
    # Positive while the weave roots are real and distinct (their gap), negative
    # once they form a complex pair (minus the imaginary part): zero where they meet.
    w = lam[:, WEAVE_COLUMN:WEAVE_COLUMN + 2]
    return np.where(np.abs(w[:, 0].imag) > 0.0, -np.abs(w[:, 0].imag), w[:, 0].real - w[:, 1].real)


def _weave_minus_capsize(lam: np.ndarray) -> np.ndarray:
    return lam[:, WEAVE_COLUMN].real - lam[:, CAPSIZE_COLUMN].real


def _refine(
    batch: _Batch,
    fun: Callable[[np.ndarray], np.ndarray],
    idx: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    fa: np.ndarray,
    fb: np.ndarray,
    xtol: float = _XTOL,
) -> np.ndarray:
    """Vectorised Illinois iteration for roots of ``fun`` bracketed by ``[a, b]``."""
    a, b, fa, fb = (np.array(x, dtype=float) for x in (a, b, fa, fb))
    root = np.full(a.shape, np.nan)
    active = np.ones(a.shape, dtype=bool)
    side = np.zeros(a.shape, dtype=int)
    root_est = np.full(a.shape, np.inf)
    for _ in range(200):
        if not active.any():
            break
        k = np.flatnonzero(active)
        denom = fb[k] - fa[k]
        x = np.where(denom != 0, b[k] - fb[k] * (b[k] - a[k]) / np.where(denom != 0, denom, 1), 0)
        mid = 0.5 * (a[k] + b[k])
        width = b[k] - a[k]
        # Fall back to bisection when the secant point is not finite; keep it at least
        # xtol inside the bracket: a root within rounding of one end then gets
        # bracketed to 2 xtol by the next step, where landing on (or past) the end
        # bisected the whole bracket again and again (20+ passes on a few designs).
        x = np.where(np.isfinite(x), x, mid)
        inset = np.minimum(xtol, 0.25 * width)
        x = np.clip(x, a[k] + inset, b[k] - inset)
        fx = fun(batch.modes(idx[k], x))
        # Converged when the bracket is tight or the new point moved the root
        # estimate by less than the tolerance (the secant step has then shrunk
        # quadratically; the bracket may stay wide on the side Illinois keeps).
        step = np.abs(x - root_est[k])
        root_est[k] = x
        done = (fx == 0.0) | (width <= 2 * xtol) | (step <= xtol)
        root[k[done]] = np.where(width[done] <= 2 * xtol, mid[done], x[done])
        active[k[done]] = False
        k, x, fx = k[~done], x[~done], fx[~done]
        left = np.sign(fx) == np.sign(fa[k])
        # Root in [x, b]: move a; Illinois halves f(b) if b was kept twice in a row.
        ka, kb = k[left], k[~left]
        a[ka], fa[ka] = x[left], fx[left]
        fb[ka] = np.where(side[ka] == 1, 0.5 * fb[ka], fb[ka])
        side[ka] = 1
        b[kb], fb[kb] = x[~left], fx[~left]
        fa[kb] = np.where(side[kb] == -1, 0.5 * fa[kb], fa[kb])
        side[kb] = -1
        converged = (b - a) <= 2 * xtol
        fin = active & converged
        root[fin] = 0.5 * (a[fin] + b[fin])
        active &= ~converged
    return root


def _crossings(
    batch: _Batch,
    fun: Callable[[np.ndarray], np.ndarray],
    grid: np.ndarray,
    values: np.ndarray,
    direction: int,
) -> tuple[np.ndarray, np.ndarray]:
    """All zeros of ``fun`` along ``grid`` for every design: (design index, speed) arrays.

    ``values`` has shape (n_designs, n_grid); ``direction`` is +1 for crossings
    from negative to positive, -1 for positive to negative, 0 for both.
    """
    s = np.sign(values)
    exact = s == 0
    change = s[:, :-1] * s[:, 1:] < 0
    if direction > 0:
        change &= s[:, 1:] > 0
    elif direction < 0:
        change &= s[:, 1:] < 0
    d, j = np.nonzero(change)
    roots = _refine(batch, fun, d, grid[j], grid[j + 1], values[d, j], values[d, j + 1])
    de, je = np.nonzero(exact)
    if de.size:
        if direction:
            # keep an exact grid zero only if the sign on its two sides fits the direction
            before = np.where(je > 0, s[de, np.maximum(je - 1, 0)], 0)
            after = np.where(je < s.shape[1] - 1, s[de, np.minimum(je + 1, s.shape[1] - 1)], 0)
            ok = (after == direction) & (before == -direction)
            de, je = de[ok], je[ok]
        d = np.concatenate([d, de])
        roots = np.concatenate([roots, grid[je]])
    order = np.lexsort((roots, d))
    return d[order], roots[order]


def _first_per_design(n: int, d: np.ndarray, r: np.ndarray) -> np.ndarray:
    out = np.full(n, np.nan)
    # d, r sorted by design then speed: the first occurrence is the lowest speed
    first = np.unique(d, return_index=True)[1]
    out[d[first]] = r[first]
    return out


def _analyse_batch(
    batch: _Batch, grid: np.ndarray, v_min: float, v_max: float, area_wanted: bool = True,
    formation_wanted: bool = True,
) -> list[StabilityResult]:
    n_d = batch.r.PK.shape[0]
    D = np.repeat(np.arange(n_d), grid.size)
    V = np.tile(grid, n_d)
    lam = batch.modes(D, V).reshape(n_d, grid.size, -1)
    flat = lam.reshape(-1, lam.shape[-1])

    def values(fun: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        return fun(flat).reshape(n_d, grid.size)

    dw, rw = _crossings(batch, _weave_re, grid, values(_weave_re), -1)
    dc, rc = _crossings(batch, _capsize_re, grid, values(_capsize_re), +1)
    if formation_wanted:
        df, rf = _crossings(batch, _weave_split, grid, values(_weave_split), -1)
    else:
        df, rf = np.empty(0, dtype=int), np.empty(0)
    v_w = _first_per_design(n_d, dw, rw)
    v_c = _first_per_design(n_d, dc, rc)
    v_f = _first_per_design(n_d, df, rf)
    wob_unstable = np.zeros(n_d, dtype=bool)
    if batch.compliant:
        wob_re = values(_wobble_re)
        dwob, rwob = _crossings(batch, _wobble_re, grid, wob_re, 0)
    else:
        dwob = rwob = np.empty(0)
    wobble = [tuple(float(x) for x in rwob[dwob == i]) for i in range(n_d)]
    if batch.compliant:
        # Unstable inside (v_w, v_c): at a grid point inside, or changing sign inside.
        inside = (grid[None, :] > v_w[:, None]) & (grid[None, :] < v_c[:, None])
        wob_unstable = np.any(inside & (wob_re > 0), axis=1)
        for i in range(n_d):
            if any(v_w[i] < x < v_c[i] for x in wobble[i]):
                wob_unstable[i] = True

    if area_wanted:
        area = _areas(batch, grid, values(_weave_minus_capsize), v_w, v_c)
    else:
        ok = np.isfinite(v_w) & np.isfinite(v_c)
        area = np.where(ok & (v_c <= v_w), 0.0, np.nan)
    rng = v_c - v_w
    # Where the weave and capsize roots meet at one speed (a never-stable bicycle, e.g.
    # trail -0.02 m) the two crossings are the same point found twice: their difference
    # is round-off (3e-13 m/s), not a stable range.
    degenerate = np.abs(rng) < _MIN_RANGE
    rng = np.where(degenerate, 0.0, rng)
    area = np.where(degenerate, 0.0, area)
    return _results(v_w, v_c, rng, area, wobble, wob_unstable, v_f, v_min, v_max,
                    batch.compliant)


def _areas(
    batch: _Batch, grid: np.ndarray, diff: np.ndarray, v_w: np.ndarray, v_c: np.ndarray
) -> np.ndarray:
    n_d = v_w.size
    area = np.full(n_d, np.nan)
    ok = np.isfinite(v_w) & np.isfinite(v_c)
    area[ok & (v_c <= v_w)] = 0.0
    todo = np.flatnonzero(ok & (v_c > v_w))
    if todo.size == 0:
        return area
    # Where the weave and capsize curves cross between v_w and v_c.
    dx, rx = _crossings(batch, _weave_minus_capsize, grid, diff, 0)
    return _gauss_area(batch, area, todo, dx, rx, v_w, v_c)


def _gauss_area(batch: _Batch, area: np.ndarray, todo: np.ndarray, dx: np.ndarray,
                rx: np.ndarray, v_w: np.ndarray, v_c: np.ndarray) -> np.ndarray:
    """Gauss-Legendre area on the smooth pieces of [v_w, v_c] split at the speeds ``rx``."""
    # every design's breakpoints v_w < inner crossings < v_c, sorted; consecutive
    # breakpoints of one design bound a smooth piece
    x, wts = np.polynomial.legendre.leggauss(_N_GAUSS)
    wanted = np.zeros(v_w.size, dtype=bool)
    wanted[todo] = True
    dx = np.asarray(dx, dtype=int)
    rx = np.asarray(rx, dtype=float)
    inner = wanted[dx] & (rx > v_w[dx]) & (rx < v_c[dx]) if dx.size else dx.astype(bool)
    pd = np.concatenate([todo, todo, dx[inner]])
    pv = np.concatenate([v_w[todo], v_c[todo], rx[inner]])
    order = np.lexsort((pv, pd))
    pd, pv = pd[order], pv[order]
    same = pd[1:] == pd[:-1]
    seg_d, seg_a, seg_b = pd[:-1][same], pv[:-1][same], pv[1:][same]
    half = 0.5 * (seg_b - seg_a)
    nodes = (0.5 * (seg_a + seg_b))[:, None] + half[:, None] * x[None, :]
    lam = batch.modes(np.repeat(seg_d, _N_GAUSS), nodes.ravel())
    top = np.maximum(lam[:, WEAVE_COLUMN].real, lam[:, CAPSIZE_COLUMN].real).reshape(nodes.shape)
    seg_area = -(top * wts[None, :]).sum(axis=1) * half
    area[todo] = 0.0
    np.add.at(area, seg_d, seg_area)
    return area


def _formation_speeds(batch: _Batch, mats: ModelMatrices, v_min: float, v_max: float,
                      g: float) -> np.ndarray:
    """Lowest speed in the range where the weave pair forms from two real roots.

    Candidates are the zeros of the rigid quartic's discriminant
    (:func:`~bikemodel.charpoly.double_root_candidates`; for the compliant model,
    of its rigid front-frame corner), each polished by Newton's method on the fold
    ``p = dp/dlambda = 0`` of the model itself
    (:func:`~bikemodel.charpoly.double_root_newton`), started from the mean of the
    two closest roots there. A candidate is the formation speed when the weave roots
    are real just below it and a pair just above it (eigenvalues,
    :func:`~bikemodel.modes.classify_modes`).
    """
    n_d = mats.M.shape[0]
    out = np.full(n_d, np.nan)
    if batch.compliant:
        corner = ModelMatrices(*(getattr(mats, f)[:, :2, :2] for f in
                                 ("M", "C1", "K0", "K2", "C", "K")))
        rigid = _Batch(corner, g, compliant=False)
        d, v = double_root_candidates(corner, v_min=v_min, v_max=v_max, g=g)
        # the weave roots merging there
        lam = _closest_pair(rigid.modes(d, v)) if d.size else v
    else:
        d, v = double_root_candidates(mats, v_min=v_min, v_max=v_max, g=g)
        lam = _closest_pair(batch.modes(d, v)) if d.size else v
    # The discriminant cancels badly near its zeros (1e-6 m/s off); the fold point
    # p = dp/dlambda = 0 is a simple root in (lambda, v), found to rounding by Newton.
    if d.size:
        sub = ModelMatrices(*(getattr(mats, f)[d] for f in ("M", "C1", "K0", "K2", "C", "K")))
        _, v, ok = double_root_newton(sub, lam, v, g=g)
        ok &= (v >= v_min) & (v <= v_max)
        d, v = _verified_formation(batch, d[ok], v[ok], v_min, v_max)
    order = np.lexsort((v, d))
    out = _first_per_design_into(out, d[order], v[order])
    if batch.compliant:
        # A soft front assembly moves the fold far from the rigid corner's: scan the
        # designs still without one for the weave roots turning complex (0.05 m/s
        # steps of eigenvalues), then polish each bracket on the fold by Newton.
        todo = np.flatnonzero(np.isnan(out))
        if todo.size:
            grid = np.linspace(v_min, v_max, max(3, math.ceil((v_max - v_min) / 0.05) + 1))
            lam = batch.modes(np.repeat(todo, grid.size), np.tile(grid, todo.size))
            split = _weave_split(lam).reshape(todo.size, grid.size)
            r, c = np.nonzero((split[:, :-1] > 0) & (split[:, 1:] <= 0))
            if r.size:
                w = lam.reshape(todo.size, grid.size, -1)[r, c, :2].real.mean(axis=1)
                sub = ModelMatrices(*(getattr(mats, f)[todo[r]] for f in
                                      ("M", "C1", "K0", "K2", "C", "K")))
                _, vf, ok = double_root_newton(sub, w, 0.5 * (grid[c] + grid[c + 1]), g=g)
                ok &= (vf >= v_min) & (vf <= v_max)
                dd, vf = _verified_formation(batch, todo[r][ok], vf[ok], v_min, v_max)
                order = np.lexsort((vf, dd))
                out = _first_per_design_into(out, dd[order], vf[order])
    return out


def _closest_pair(lam: np.ndarray) -> np.ndarray:
    """Mean real part of the two closest eigenvalues of each row (the double root's start)."""
    dist = np.abs(lam[:, :, None] - lam[:, None, :])
    n = lam.shape[1]
    dist[:, np.arange(n), np.arange(n)] = np.inf
    flat = dist.reshape(lam.shape[0], -1).argmin(axis=1)
    i, j = np.divmod(flat, n)
    rows = np.arange(lam.shape[0])
    return 0.5 * (lam[rows, i].real + lam[rows, j].real)


def _verified_formation(batch: _Batch, d: np.ndarray, v: np.ndarray, v_min: float,
                        v_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Keep the folds where the weave roots are real just below and a pair just above."""
    if d.size == 0:
        return d, v
    h = np.maximum(1e-7 * np.maximum(v, 1.0), 1e-9)
    below = batch.modes(d, np.maximum(v - h, v_min))[:, 0]
    above = batch.modes(d, np.minimum(v + h, v_max))[:, 0]
    forms = (below.imag == 0) & (above.imag != 0)
    return d[forms], v[forms]


def _first_per_design_into(out: np.ndarray, d: np.ndarray, v: np.ndarray) -> np.ndarray:
    first = np.ones(d.size, dtype=bool)
    first[1:] = d[1:] != d[:-1]
    out[d[first]] = v[first]
    return out


_N_SAMPLE = 9  # points of [v_w, v_c] where the weave and capsize curves are compared


def _algebraic_arrays(batch: _Batch, mats: ModelMatrices, v_min: float, v_max: float,
                      g: float, area_wanted: bool = True, formation_wanted: bool = True,
                      ids: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The indexes of :func:`_analyse_batch_algebraic` as arrays, one entry per design.

    Keys ``v_w, v_c, area, wobble_unstable, v_f`` (length ``n_designs``) and
    ``wobble_design, wobble_speed`` (every wobble crossing, sorted by design and
    speed): what :class:`StabilityResult` holds, without building one per design
    (the Sobol study reads these directly). ``ids``: each design's index for error
    messages.
    """
    n_d = mats.M.shape[0]
    cs = boundary_crossings(mats, v_min=v_min, v_max=v_max, g=g, xtol=_XTOL, design_ids=ids)
    v_w = cs.first(WEAVE, -1)
    v_c = cs.first(CAPSIZE, +1)
    v_f = (_formation_speeds(batch, mats, v_min, v_max, g) if formation_wanted
           else np.full(n_d, np.nan))
    dwob, rwob = cs.select(WOBBLE)

    area = np.full(n_d, np.nan)
    ok = np.isfinite(v_w) & np.isfinite(v_c)
    area[ok & (v_c <= v_w)] = 0.0
    todo = np.flatnonzero(ok & (v_c > v_w))
    wob_unstable = np.zeros(n_d, dtype=bool)
    if todo.size and not area_wanted:
        area[todo] = np.nan
        if batch.compliant:  # wobble at the middle of the range, as below
            lam = batch.modes(todo, 0.5 * (v_w[todo] + v_c[todo]))
            wob_unstable[todo] = _wobble_re(lam) > 0
            inside = (rwob > v_w[dwob]) & (rwob < v_c[dwob])
            wob_unstable[dwob[inside]] = True
    elif todo.size:
        t = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, _N_SAMPLE))
        pts = v_w[todo, None] + (v_c - v_w)[todo, None] * t[None, :]
        lam = batch.modes(np.repeat(todo, _N_SAMPLE), pts.ravel())
        diff = _weave_minus_capsize(lam).reshape(pts.shape)
        r, c = np.nonzero(np.sign(diff[:, :-1]) * np.sign(diff[:, 1:]) < 0)
        rx = _refine(batch, _weave_minus_capsize, todo[r], pts[r, c], pts[r, c + 1],
                     diff[r, c], diff[r, c + 1])
        area = _gauss_area(batch, area, todo, todo[r], rx, v_w, v_c)
        if batch.compliant:
            mid = _wobble_re(lam).reshape(pts.shape)[:, _N_SAMPLE // 2]
            wob_unstable[todo] = mid > 0
            inside = (rwob > v_w[dwob]) & (rwob < v_c[dwob])
            wob_unstable[dwob[inside]] = True
    return {"v_w": v_w, "v_c": v_c, "area": area, "wobble_unstable": wob_unstable,
            "v_f": v_f, "wobble_design": dwob, "wobble_speed": rwob}


def _analyse_batch_algebraic(batch: _Batch, mats: ModelMatrices, v_min: float, v_max: float,
                             g: float, area_wanted: bool = True,
                             formation_wanted: bool = True,
                             ids: np.ndarray | None = None) -> list[StabilityResult]:
    """:func:`_analyse_batch` without a grid: crossings from the characteristic polynomial.

    Critical speeds come from :func:`~bikemodel.charpoly.boundary_crossings`. The
    area integrates the real parts as the grid path does; the speeds where the
    weave and capsize curves cross are bracketed on ``_N_SAMPLE`` Chebyshev points of
    each design's own [v_w, v_c] and root-found. Wobble is unstable inside
    (v_w, v_c) when it crosses there or, crossing nowhere inside, is unstable at the
    middle of the range.
    """
    n_d = mats.M.shape[0]
    out = _algebraic_arrays(batch, mats, v_min, v_max, g, area_wanted, formation_wanted, ids)
    v_w, v_c, area, v_f = out["v_w"], out["v_c"], out["area"], out["v_f"]
    wob_unstable, dwob, rwob = out["wobble_unstable"], out["wobble_design"], out["wobble_speed"]
    starts = np.searchsorted(dwob, np.arange(n_d + 1))
    wobble = [tuple(float(x) for x in rwob[starts[i]:starts[i + 1]]) for i in range(n_d)]
    rng = v_c - v_w
    return _results(v_w, v_c, rng, area, wobble, wob_unstable, v_f, v_min, v_max,
                    batch.compliant)


def stability_arrays(mats: ModelMatrices, *, v_min: float = 0.0, v_max: float = 10.0,
                     g: float = BENCHMARK_GRAVITY, area: bool = True,
                     chunk: int = 2048,
                     design_ids: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Weave and capsize speeds, area and wobble flag of stacked designs, as arrays.

    The algebraic path of :func:`analyse_designs` for stacked model matrices, without
    the weave formation speed and without a :class:`StabilityResult` per design (for
    studies of 10^5 designs and more, which only need these columns). Designs are
    analysed ``chunk`` at a time (the area's eigenvalues of 8192 designs at once
    added ~140 MB to the Sobol study's peak against 2048).

    Returns
    -------
    dict
        ``weave_speed``, ``capsize_speed``, ``stable_area`` (``nan`` where
        ``area=False`` and there is a range) and ``wobble_unstable_in_range`` (bool),
        one entry per design, equal to the fields of ``analyse_designs(mats,
        v_min=v_min, v_max=v_max, area=area, formation=False)``.

    Raises
    ------
    ParameterError
        A design with non-finite characteristic-polynomial coefficients
        (:func:`~bikemodel.charpoly.boundary_crossings`), named by its entry in
        ``design_ids`` (default: its position in ``mats``).
    """
    _check_speeds(v_min, v_max)  # no speed grid to build (_check_range's)
    if mats.M.ndim != 3:
        raise ValueError("stacked model matrices need a leading design axis")
    n_d = mats.M.shape[0]
    compliant = mats.n_dof == 3
    keys = ("weave_speed", "capsize_speed", "stable_area", "wobble_unstable_in_range")
    res = {k: np.empty(n_d, dtype=bool if k.startswith("wobble") else float) for k in keys}
    for s in range(0, n_d, chunk):
        sub = ModelMatrices(*(getattr(mats, f)[s:s + chunk] for f in
                              ("M", "C1", "K0", "K2", "C", "K")))
        ids = (np.arange(s, s + sub.M.shape[0]) if design_ids is None
               else np.asarray(design_ids)[s:s + chunk])
        out = _algebraic_arrays(_Batch(sub, g, compliant), sub, v_min, v_max, g, area, False,
                                ids)
        for k, src in zip(keys, ("v_w", "v_c", "area", "wobble_unstable")):
            res[k][s:s + chunk] = out[src]
    return res


#: Fastest forward speed analysed [m/s]: far beyond any ridden bicycle (the record is
#: under 90 m/s), low enough that the speed polynomials (degree up to 30 in v) stay
#: far from overflow and a speed range means something.
MAX_SPEED = 1000.0


def beyond_any_bicycle(name: str, speed: float) -> str | None:
    """``"NAME = V m/s is beyond any bicycle (at most 1000 m/s)"`` when ``speed`` exceeds
    :data:`MAX_SPEED`, else None: the one wording of every record and function that
    refuses such a speed (each raises its own error class with it)."""
    if speed > MAX_SPEED:
        return f"{name} = {speed:g} m/s is beyond any bicycle (at most {MAX_SPEED:g} m/s)"
    return None


def _results(v_w, v_c, rng, area, wobble, wob_unstable, v_f, v_min: float, v_max: float,
             compliant: bool) -> list[StabilityResult]:
    """One :class:`StabilityResult` per design from the per-design arrays (both paths)."""
    return [
        StabilityResult(
            weave_speed=float(v_w[i]), capsize_speed=float(v_c[i]), stable_range=float(rng[i]),
            stable_area=float(area[i]), wobble_speeds=wobble[i],
            wobble_unstable_in_range=bool(wob_unstable[i]), weave_formation_speed=float(v_f[i]),
            v_min=v_min, v_max=v_max, compliant=compliant,
        )
        for i in range(len(v_w))
    ]


def _check_speeds(v_min: float, v_max: float) -> None:
    for name, val in (("v_min", v_min), ("v_max", v_max)):
        if not math.isfinite(val):
            raise ValueError(f"{name} must be finite, not {val!r}")
    if v_min < 0 or v_max <= v_min:
        raise ValueError(f"speed range must satisfy 0 <= v_min < v_max, not [{v_min}, {v_max}]")
    if (msg := beyond_any_bicycle("v_max", v_max)) is not None:
        raise ValueError(msg)


def _check_range(v_min: float, v_max: float, dv: float) -> np.ndarray:
    _check_speeds(v_min, v_max)
    if not math.isfinite(dv):
        raise ValueError(f"dv must be finite, not {dv!r}")
    if dv <= 0:
        raise ValueError(f"dv must be positive, not {dv!r}")
    n = max(math.ceil((v_max - v_min) / dv - 1e-9), 1) + 1
    return np.linspace(v_min, v_max, n)


def analyse_designs(
    designs: Sequence[BicycleParameters] | ModelMatrices,
    compliances: Compliance | Sequence[Compliance | None] | None = None,
    *,
    v_min: float = 0.0,
    v_max: float = 10.0,
    dv: float = 0.01,
    g: float = BENCHMARK_GRAVITY,
    chunk: int | None = None,
    workers: int | None = None,
    method: Literal["algebraic", "grid"] = "algebraic",
    area: bool = True,
    formation: bool = True,
) -> list[StabilityResult]:
    """Critical speeds and stability indexes of many designs, vectorised.

    Parameters
    ----------
    designs : sequence of BicycleParameters, or ModelMatrices
        The bicycles; or their model matrices stacked along a leading design axis
        (e.g. :func:`bikemodel.whipple.whipple_matrices` of
        :class:`bikemodel.design.ParameterColumns`), which skips building one
        bicycle at a time (2x2 fields: rigid, 3x3: compliant).
    compliances : Compliance or sequence of (Compliance or None), optional
        One compliance for all designs, one per design, or ``None`` (rigid).
        Must be ``None`` with stacked matrices (the compliance is in them).
    v_min, v_max : float, optional
        Studied speed range [m/s].
    dv : float, optional
        Step of the bracketing grid [m/s] of ``method="grid"`` (validated, unused by
        the algebraic method). Critical speeds are root-found to 1e-12 m/s whatever
        ``dv`` is; ``dv`` only limits how close two crossings of one mode may lie
        and still both be found.
    g : float, optional
        Gravitational acceleration [m/s^2].
    chunk : int, optional
        Designs evaluated per batch: bounds the memory to about
        ``workers * chunk * n_grid * 600`` bytes. By default about 50 000 eigenproblems
        a batch (``50000 // n_grid`` designs), split so every worker gets work.
    workers : int, optional
        Threads sharing the chunks (LAPACK releases the GIL); default
        ``min(4, os.cpu_count())`` for ``method="grid"`` and 1 for the algebraic
        method, whose batches are short numpy passes that hold the GIL (two threads
        were 0.6 s against 0.28 s for the paper's three campaigns on a shared 2-core
        machine, and no faster on 8192 designs).
    method : {"algebraic", "grid"}, optional
        ``"algebraic"`` (default): every crossing from the characteristic
        polynomial's Routh-Hurwitz boundaries (:mod:`bikemodel.charpoly`), none
        missed however close; eigenvalues are computed only for the area and the
        weave formation speed. ``"grid"``: sign changes of the eigenvalues' real
        parts bracketed on a ``dv`` grid and root-found (the independent
        cross-check of the tests).
    area : bool, optional
        Compute the self-stability area (default). ``False`` skips its quadrature
        on the real parts (the largest cost of the algebraic path): ``stable_area``
        is then ``nan`` wherever there is a range (still 0 where ``v_c <= v_w``).
    formation : bool, optional
        Find the weave formation speed (default); ``False`` leaves it ``nan``.

    Returns
    -------
    list of StabilityResult
        In the order of ``designs``.

    Notes
    -----
    The two methods agree to 1e-9 m/s on every crossing the grid resolves (the
    benchmark, the paper's Table 5 cases, the 768 designs of its three campaigns
    and thousands of random designs; ``tests/test_charpoly.py``).
    """
    if method not in ("algebraic", "grid"):
        raise ValueError(f"method must be 'algebraic' or 'grid', not {method!r}")
    for name, flag in (("area", area), ("formation", formation)):
        if not isinstance(flag, bool):
            raise TypeError(f"{name} must be True or False, not {flag!r}")
    grid = _check_range(v_min, v_max, dv)
    stacked = designs if isinstance(designs, ModelMatrices) else None
    if stacked is not None:
        if stacked.M.ndim != 3:
            raise ValueError("stacked model matrices need a leading design axis")
        if compliances is not None:
            raise ValueError("give no compliances with stacked model matrices")
        n_stacked = stacked.M.shape[0]
        designs = [None] * n_stacked  # type: ignore[list-item]
        compliances = [Compliance.assembly() if stacked.n_dof == 3 else None] * n_stacked
    designs = list(designs)
    if compliances is None or isinstance(compliances, Compliance):
        comps: list[Compliance | None] = [compliances] * len(designs)
    else:
        comps = list(compliances)
        if len(comps) != len(designs):
            raise ValueError(
                f"got {len(comps)} compliances for {len(designs)} designs; give one per design"
            )
    if chunk is not None and chunk < 1:
        raise ValueError(f"chunk must be at least 1, not {chunk!r}")
    if workers is None:
        workers = 1 if method == "algebraic" else min(4, os.cpu_count() or 1)
    if workers < 1:
        raise ValueError(f"workers must be at least 1, not {workers!r}")
    if chunk is None and method == "algebraic":
        # no grid: a batch costs ~60 eigenproblems a design (area, formation speed)
        per_worker = math.ceil(len(designs) / workers) if designs else 1
        chunk = max(1, min(2048, per_worker))
    if chunk is None:
        # Large batches amortise the per-call cost of LAPACK and of the classification;
        # past ~50 000 eigenproblems they only cost memory. Keep every worker busy.
        per_worker = math.ceil(len(designs) / workers) if designs else 1
        chunk = max(1, min(max(8, 50_000 // grid.size), per_worker))
    parts: list[tuple[list[int], bool]] = []
    for compliant in (False, True):
        idx = [i for i, c in enumerate(comps) if (c is not None) == compliant]
        parts.extend((idx[s : s + chunk], compliant) for s in range(0, len(idx), chunk))

    def run(part: tuple[list[int], bool]) -> list[StabilityResult]:
        members, compliant = part
        if stacked is not None:
            mats = ModelMatrices(*(getattr(stacked, f)[members] for f in
                                   ("M", "C1", "K0", "K2", "C", "K")))
        else:
            mats = ModelMatrices.stack([model_matrices(designs[i], comps[i]) for i in members])
        if method == "algebraic":
            return _analyse_batch_algebraic(_Batch(mats, g, compliant), mats, v_min, v_max, g,
                                            area, formation, np.asarray(members))
        return _analyse_batch(_Batch(mats, g, compliant), grid, v_min, v_max, area, formation)

    results: list[StabilityResult | None] = [None] * len(designs)
    n_threads = min(workers, max(len(parts), 1))
    if n_threads == 1:  # one batch or one worker: no pool to start and join
        outs = map(run, parts)
        for (members, _), out in zip(parts, outs):
            for i, res in zip(members, out):
                results[i] = res
        return results  # type: ignore[return-value]
    # LAPACK releases the GIL, so threads share the batched eigenvalue work.
    with ThreadPoolExecutor(max_workers=n_threads) as pool:
        for (members, _), out in zip(parts, pool.map(run, parts)):
            for i, res in zip(members, out):
                results[i] = res
    return results  # type: ignore[return-value]


def stability_indexes(
    params: BicycleParameters,
    *,
    compliance: Compliance | None = None,
    v_min: float = 0.0,
    v_max: float = 10.0,
    dv: float = 0.01,
    g: float = BENCHMARK_GRAVITY,
    method: Literal["algebraic", "grid"] = "algebraic",
) -> StabilityResult:
    """Critical speeds and self-stability indexes of one bicycle (see module docs).

    Examples
    --------
    >>> r = stability_indexes(BicycleParameters.benchmark())
    >>> round(r.weave_speed, 9), round(r.capsize_speed, 9)
    (4.292382536, 6.024262015)
    """
    return analyse_designs(
        [params], compliance, v_min=v_min, v_max=v_max, dv=dv, g=g, method=method
    )[0]


def critical_speeds(
    params: BicycleParameters,
    *,
    compliance: Compliance | None = None,
    v_min: float = 0.0,
    v_max: float = 10.0,
    dv: float = 0.01,
    g: float = BENCHMARK_GRAVITY,
    method: Literal["algebraic", "grid"] = "algebraic",
) -> tuple[float, float, tuple[float, ...]]:
    """``(weave_speed, capsize_speed, wobble_speeds)`` [m/s]; see :func:`stability_indexes`."""
    r = stability_indexes(params, compliance=compliance, v_min=v_min, v_max=v_max, dv=dv, g=g,
                          method=method)
    return r.weave_speed, r.capsize_speed, r.wobble_speeds
