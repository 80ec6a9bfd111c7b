"""The one mode-labelling contract of the bicycle: names, column order and the two rules.

Every result of :mod:`bikemodel` that holds the roots of the bicycle in columns uses the
order of :data:`MODE_NAMES`: ``weave, weave, capsize, castering`` for the four roots of
the rigid bicycle and, with compliance, ``wobble, wobble`` for the two extra roots; a
conjugate pair has its root with positive imaginary part first. Below the speed where
the weave pair forms (about 0.684 m/s on the benchmark) the two real roots that merge
into it are both called ``weave``; their order within the pair's two columns is each
rule's own (tracking keeps a root in its column, the intrinsic rule puts the larger
first), so compare them as a set. Index the columns by name, with
:data:`WEAVE_COLUMN`, :data:`CAPSIZE_COLUMN`, :data:`CASTERING_COLUMN`,
:data:`WOBBLE_COLUMN` (first column of each mode; :mod:`bikemodel.charpoly`'s
``WEAVE``, ``CAPSIZE``, ... are mode ids, not columns) or
:func:`columns`, never by bare numbers.

Two rules put roots into that order, and they agree (``tests/test_modes.py``, on the
benchmark, the paper's compliance presets and the 768 designs of its three campaigns):

* :func:`classify_modes` -- *intrinsic*: from the eigenvalues at one speed alone,
  vectorised over speeds and designs (what the root finders of :mod:`bikemodel.stability`
  and :mod:`bikemodel.damping` evaluate at arbitrary speeds);
* :func:`track_modes` + :func:`label_tracks` -- *by continuity*: roots followed from
  speed to speed by a minimum-cost assignment, each track then named by
  :func:`classify_modes` where the modes are best separated (what
  :func:`bikemodel.eigen.eigen_sweep` does), robust where the intrinsic rule's
  assumptions fail (e.g. an overdamped wobble).
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np

__all__ = [
    "CAPSIZE_COLUMN",
    "CASTERING_COLUMN",
    "MODE_NAMES",
    "WEAVE_COLUMN",
    "WOBBLE_COLUMN",
    "classify_modes",
    "columns",
    "label_tracks",
    "min_cost_assignment",
    "track_modes",
]

#: Mode name of each column of a labelled set of roots (rigid: the first four).
MODE_NAMES = ("weave", "weave", "capsize", "castering", "wobble", "wobble")
#: First column of each mode in :data:`MODE_NAMES` order (weave and wobble are pairs).
WEAVE_COLUMN, CAPSIZE_COLUMN, CASTERING_COLUMN, WOBBLE_COLUMN = 0, 2, 3, 4


def columns(name: str, *, compliant: bool = True) -> list[int]:
    """The columns of mode ``name`` (``"weave"``, ``"capsize"``, ``"castering"``, ``"wobble"``)."""
    names = MODE_NAMES if compliant else MODE_NAMES[:4]
    cols = [j for j, lab in enumerate(names) if lab == name]
    if not cols:
        raise KeyError(f"no mode {name!r}; modes are {sorted(set(names))}")
    return cols


def classify_modes(eigvals: np.ndarray, *, compliant: bool) -> np.ndarray:
    """Order eigenvalues at each speed by mode, from the eigenvalues alone.

    Parameters
    ----------
    eigvals : ndarray, shape (..., 2n)
        Eigenvalues at one speed per row (any leading shape), ``2n`` = 4 (rigid)
        or 6 (compliant).
    compliant : bool
        Whether the last two roots are the wobble pair.

    Returns
    -------
    ndarray, shape (..., 2n)
        Columns in the order of :data:`MODE_NAMES` (weave, weave, capsize,
        castering[, wobble, wobble]); each conjugate pair has the root with
        positive imaginary part first.

    Notes
    -----
    The rules, vectorised over speeds and designs, rest on the structure of the
    benchmark-like bicycle: castering is the most negative root, weave starts as
    the two positive real roots of the inverted pendulum at standstill, and wobble
    (with compliance) has a frequency of tens of hertz.

    1. With compliance, the wobble pair is the pair with the largest imaginary part
       (about 70-90 rad/s against weave's few rad/s at bicycle speeds).
    2. Of the four remaining roots:

       * all real: the two largest are weave, then capsize, then castering;
       * one complex pair and two real roots: the pair is weave, the larger real
         root capsize and the smaller castering -- unless both real roots lie
         above the pair's real part, in which case (seen at low speed on long
         bicycles) capsize and castering have merged into the pair while weave is
         still two real roots;
       * two complex pairs: weave is the pair with the larger real part, and the
         other is the merged capsize-castering pair (capsize the +Im root).

    A design whose wobble is overdamped (two real roots) breaks rule 1;
    :func:`bikemodel.eigen.eigen_sweep`, which tracks roots by continuity, is the robust
    choice.
    """
    lam = np.asarray(eigvals)
    n2 = lam.shape[-1]
    expected = 6 if compliant else 4
    if n2 != expected:
        raise ValueError(f"expected {expected} eigenvalues per speed, got {n2}")
    out = np.empty(lam.shape, dtype=complex)
    rest = lam
    if compliant:
        # Sort by |Im| descending, ties broken by Im descending so +Im comes first.
        order = np.lexsort((-lam.imag, -np.abs(lam.imag)), axis=-1)
        by_imag = np.take_along_axis(lam, order, axis=-1)
        out[..., 4:6] = by_imag[..., :2]
        rest = by_imag[..., 2:]
    # LAPACK returns real roots of a real matrix with an imaginary part of exactly 0.
    s = np.take_along_axis(rest, np.lexsort((-rest.imag, -rest.real), axis=-1), axis=-1)
    is_c = s.imag != 0
    n_complex = is_c.sum(axis=-1)
    # rows with one pair: the pair first (+Im first), then the real roots descending
    t = np.take_along_axis(s, np.argsort(~is_c, axis=-1, kind="stable"), axis=-1)
    merged = (n_complex == 2) & (t[..., 3].real > t[..., 0].real)
    one_pair = np.stack([t[..., 0], t[..., 1], t[..., 2], t[..., 3]], axis=-1)
    one_pair_merged = np.stack([t[..., 2], t[..., 3], t[..., 0], t[..., 1]], axis=-1)
    chosen = np.where(
        (n_complex == 2)[..., None],
        np.where(merged[..., None], one_pair_merged, one_pair),
        s,  # no pair, or two pairs: already weave, weave, capsize, castering
    )
    out[..., :4] = chosen
    return out


@lru_cache(maxsize=8)
def _permutations(m: int) -> np.ndarray:
    """Every permutation of ``range(m)``, shape ``(m!, m)``."""
    return np.array(list(itertools.permutations(range(m))), dtype=np.intp).reshape(-1, m)


def min_cost_assignment(cost: np.ndarray) -> np.ndarray:
    """Column of each row in a minimum-cost assignment of a square cost matrix.

    Parameters
    ----------
    cost : ndarray, shape (m, m)
        Finite costs; ``cost[i, j]`` of assigning row ``i`` to column ``j``.

    Returns
    -------
    ndarray of int, shape (m,)
        ``cols`` minimising ``sum_i cost[i, cols[i]]``.

    Notes
    -----
    When every row's cheapest column differs, that choice is optimal (its cost is the
    sum of the row minima, a lower bound). Otherwise: a bicycle has at most 6 roots (4
    for the Whipple model), so every one of the ``m! <= 720`` assignments is summed and
    the cheapest taken: exact, and about 20 microseconds, against 0.6 s for importing
    :func:`scipy.optimize.linear_sum_assignment` (used for ``m > 8``; a test checks both
    give the same assignment).
    """
    c = np.asarray(cost, dtype=float)
    m = c.shape[0]
    nearest = np.argmin(c, axis=1)
    if np.unique(nearest).size == m:
        # every row's cheapest column is its own: no assignment costs less than the sum
        # of the row minima, so this one is optimal (the usual case along a sweep)
        return nearest
    if m > 8:
        from scipy.optimize import linear_sum_assignment

        return linear_sum_assignment(c)[1]
    perms = _permutations(m)
    return perms[int(np.argmin(c[np.arange(m), perms].sum(axis=1)))]


def track_modes(eigvals: np.ndarray, eigvecs: np.ndarray | None = None) -> np.ndarray:
    """Column permutation that follows each root continuously from speed to speed.

    Parameters
    ----------
    eigvals : ndarray, shape (n_speeds, m)
        Eigenvalues per speed, speeds in ascending (or any monotonic) order.
    eigvecs : ndarray, shape (n_speeds, k, m), optional
        Eigenvectors (columns), used with the eigenvalues in the assignment.

    Returns
    -------
    ndarray of int, shape (n_speeds, m)
        ``perm[i]`` reorders speed ``i`` so that column ``j`` is the same root at
        every speed.

    Notes
    -----
    Between neighbouring speeds the roots are matched by a minimum-cost assignment
    (:func:`min_cost_assignment`) whose cost is the distance
    between eigenvalues, scaled by the typical step of the sweep, plus ``1 - MAC``
    of the eigenvectors when given. The first prediction uses linear extrapolation
    from the two previous speeds, so roots that cross in the complex plane are not
    swapped.
    """
    lam = np.asarray(eigvals)
    n_speeds, m = lam.shape
    perm = np.empty((n_speeds, m), dtype=int)
    perm[0] = np.arange(m)
    vecs = None
    if eigvecs is not None:
        vecs = eigvecs / np.linalg.norm(eigvecs, axis=1, keepdims=True)
    prev = lam[0]
    prev2 = None
    for i in range(1, n_speeds):
        pred = prev if prev2 is None else 2 * prev - prev2
        cur = lam[i]
        scale = max(np.abs(cur - pred).min(), 1e-12) + 1e-9 * max(np.abs(cur).max(), 1.0)
        cost = np.abs(pred[:, None] - cur[None, :]) / (scale + np.abs(prev - pred).max())
        if vecs is not None:
            a = vecs[i - 1][:, perm[i - 1]]
            b = vecs[i]
            mac = np.abs(a.conj().T @ b) ** 2
            cost = cost + (1.0 - mac)
        cols = min_cost_assignment(cost)
        perm[i] = cols
        prev2, prev = prev, cur[cols]
    return perm


def label_tracks(tracked: np.ndarray, *, compliant: bool) -> tuple[np.ndarray, tuple[str, ...]]:
    """Name tracked roots and put their columns in :data:`MODE_NAMES` order.

    Parameters
    ----------
    tracked : ndarray, shape (n_speeds, 2n)
        Roots whose column ``j`` is the same root at every speed (:func:`track_modes`),
        speeds ascending.
    compliant : bool
        Whether the roots include the wobble pair (``2n = 6``).

    Returns
    -------
    order : ndarray of int, shape (2n,)
        Column order that puts ``tracked`` in :data:`MODE_NAMES` order.
    labels : tuple of str
        The mode name of each column after reordering.

    Notes
    -----
    Each track is named by :func:`classify_modes` at the last (highest) speed, where the
    modes are best separated, by nearest root; within a pair the root with positive
    imaginary part at that speed comes first.
    """
    n2 = tracked.shape[-1]
    ref = tracked[-1]
    ordered = classify_modes(ref, compliant=compliant)
    names = MODE_NAMES[:n2]
    labels = [""] * n2
    free = list(range(n2))
    for k, target in enumerate(ordered):
        j = min(free, key=lambda col: abs(ref[col] - target))
        labels[j] = names[k]
        free.remove(j)
    order = sorted(range(n2), key=lambda j: (names.index(labels[j]), -ref[j].imag))
    return np.array(order), tuple(labels[j] for j in order)
