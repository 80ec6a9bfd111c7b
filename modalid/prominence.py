"""Peaks of a sampled curve and their topographic prominence (numpy only).

Used to find a second hammer impact (:func:`modalid.quality.find_double_hit`) and the
peaks of a mode indicator (:func:`modalid.peakpick.find_peak_lines`). The definitions
are those of :func:`scipy.signal.find_peaks` with only ``prominence`` given (a test
checks equal results on random curves); scipy's import costs about 1 s, which was the
largest single item of ``modalid pipeline``'s start.

Definitions
-----------
A **peak** is a sample, or a run of equal samples (a plateau), with a lower sample on
either side; the first and last samples are never peaks. A plateau's peak is its middle
sample (the left one of the two middle samples of an even run).

The **prominence** of a peak of height ``h`` at ``k``: from ``k`` go left until a
sample higher than ``h`` or the start of the curve, and take the lowest sample passed,
``b_left``; likewise to the right, ``b_right``. Then ``prominence = h - max(b_left,
b_right)``: how far one must descend from the peak before climbing to higher ground.
"""

from __future__ import annotations

import numpy as np

__all__ = ["prominent_peaks"]


def prominent_peaks(x: np.ndarray, min_prominence: float = 0.0
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Peaks of ``x`` whose prominence is at least ``min_prominence``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Finite samples (ValueError otherwise).
    min_prominence : float
        Smallest prominence kept (same unit as ``x``).

    Returns
    -------
    indices : ndarray of int
        Sample of each peak, increasing.
    prominences : ndarray
        Their prominences.

    Notes
    -----
    Work is ``O(n)`` in numpy plus a Python loop over the peaks that could reach the
    prominence (height at least ``min(x) + min_prominence``): lower peaks stop no
    line from a higher one (a line ends only at *higher* ground), so dropping them and
    merging the valleys on either side leaves every other prominence unchanged.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x must be one-dimensional, has shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x must be finite")
    empty = np.empty(0, dtype=np.intp), np.empty(0)
    if x.size < 3:
        return empty
    # runs of equal samples: first index and value of each
    start = np.flatnonzero(np.r_[True, x[1:] != x[:-1]])
    end = np.r_[start[1:], x.size] - 1
    v = x[start]
    if v.size < 3:
        return empty
    is_peak = np.r_[False, (v[1:-1] > v[:-2]) & (v[1:-1] > v[2:]), False]
    runs = np.flatnonzero(is_peak & (v >= v.min() + min_prominence))
    if runs.size == 0:
        return empty
    heights = v[runs]
    # lowest sample between consecutive kept peaks, before the first, after the last
    bounds = np.r_[0, runs, v.size - 1]
    lows = np.minimum.reduceat(v, bounds[:-1])       # [bounds[i], bounds[i + 1]), last to the end
    left = _bases(heights, lows[:-1])
    right = _bases(heights[::-1], lows[1:][::-1])[::-1]
    prom = heights - np.maximum(left, right)
    keep = prom >= min_prominence
    index = (start[runs] + end[runs]) // 2
    return index[keep], prom[keep]


def _bases(heights: np.ndarray, valleys: np.ndarray) -> np.ndarray:
    """Lowest sample between each peak and the nearest higher peak on its left (or the
    start): ``valleys[i]`` is the lowest sample between peak ``i - 1`` and peak ``i``."""
    base = np.empty_like(heights)
    stack: list[tuple[float, float]] = []      # (height, lowest sample back to the next)
    for i, (h, low) in enumerate(zip(heights.tolist(), valleys.tolist(), strict=True)):
        while stack and stack[-1][0] <= h:
            low = min(low, stack.pop()[1])
        base[i] = low
        stack.append((h, low))
    return base
