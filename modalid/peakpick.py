"""Peak picking: natural frequency at the peak, damping from the half-power bandwidth.

For a single mode in **mobility** form, ``Y = i omega A / (omega_n^2 - omega^2 +
2 i zeta omega_n omega)``, ``1/|Y|^2`` is proportional to ``1 + u^2`` with
``u = (omega^2 - omega_n^2) / (2 zeta omega_n omega)``, so the half-power points
(``|Y|^2 = |Y|_max^2 / 2``, ``u = +-1``) satisfy exactly ``omega_2 - omega_1 =
2 zeta omega_n`` and ``omega_1 omega_2 = omega_n^2`` (Ewins 2000, section 4.2). This
module therefore works on mobility; in other forms the same formula is an
approximation of order ``zeta^2``.

The half-power band of a lightly damped mode may hold very few spectral lines; the
damping read from it is then mostly interpolation. :func:`half_power` warns
(:class:`ResolutionWarning`) when fewer than ``min_lines`` lines lie strictly inside.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np

from .errors import FitError
from .prominence import prominent_peaks

__all__ = ["PeakEstimate", "ResolutionWarning", "find_mode_peaks", "half_power",
           "mode_indicator"]


class ResolutionWarning(UserWarning):
    """Too few spectral lines inside a half-power band for the damping to be reliable."""


class PeakEstimate(NamedTuple):
    """Result of :func:`half_power` on one FRF.

    Attributes
    ----------
    frequency_hz : float
        Natural frequency [Hz] (vertex of a parabola through ``1/|H|^2`` at the three
        lines around the maximum).
    damping_ratio : float
        ``(f_2 - f_1) / (2 f_n)`` [-].
    peak_index : int
        Line of the maximum of ``|H|``.
    f_lower, f_upper : float
        Half-power frequencies [Hz] (quadratic interpolation of ``1/|H|^2``).
    n_lines : int
        Spectral lines strictly inside ``(f_lower, f_upper)``.
    peak_value : complex
        ``H`` at ``peak_index``.
    reliable : bool
        ``n_lines >= min_lines``.
    """

    frequency_hz: float
    damping_ratio: float
    peak_index: int
    f_lower: float
    f_upper: float
    n_lines: int
    peak_value: complex
    reliable: bool


def mode_indicator(H: np.ndarray) -> np.ndarray:
    """Root-sum-square FRF magnitude per reference, one curve per reference.

    Parameters
    ----------
    H : ndarray, complex, shape (n_outputs, n_inputs, n_freq)
        FRFs; NaN entries (unmeasured pairs) count as zero.

    Returns
    -------
    ndarray, shape (n_ref, n_freq)
        ``sqrt(sum_j |H_jk|^2)`` over the outputs for each input ``k`` when there are no
        more inputs than outputs (roving accelerometer), otherwise over the inputs for each
        output (roving hammer).

    Notes
    -----
    A mode excited by one reference only stands out clearly on that reference's curve.
    The singular values of ``H(f)`` (CMIF) mix references: where a strongly excited mode's
    tail crosses a weakly excited neighbour, the second singular value shows a kink that
    looks like a peak, and the neighbour's own peak rises little above the valley.
    """
    Hz = np.abs(np.nan_to_num(np.asarray(H, dtype=complex))) ** 2
    axis = 0 if Hz.shape[1] <= Hz.shape[0] else 1
    return np.sqrt(Hz.sum(axis=axis))


def find_mode_peaks(frequency_hz: np.ndarray, indicator: np.ndarray, *,
                    min_prominence_db: float = 10.0, max_peaks: int | None = None
                    ) -> np.ndarray:
    """Lines of the peaks of a mode indicator that stand out of their surroundings.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Frequencies [Hz].
    indicator : ndarray, shape (n_freq,) or (n_curves, n_freq)
        Positive indicator curves, e.g. :func:`mode_indicator` of the mobility. Peaks
        are sought on every curve, most prominent first; a peak within 1 % in frequency
        (or 3 lines) of one already kept is the same mode and is dropped.
    min_prominence_db : float
        Minimum prominence in dB (``20 log10``) of a peak over the higher of the two
        valleys that separate it from higher peaks
        (:func:`modalid.prominence.prominent_peaks`).
    max_peaks : int, optional
        Keep at most this many, the most prominent.

    Returns
    -------
    ndarray of int
        Peak lines in increasing frequency; peaks on the first or last line excluded.
    """
    f = np.asarray(frequency_hz, dtype=float)
    curves = np.atleast_2d(np.asarray(indicator, dtype=float))
    if curves.shape[-1] != f.size:
        raise ValueError("indicator and frequency_hz must have the same number of lines")
    df = float(np.mean(np.diff(f)))
    cand: list[tuple[float, int]] = []
    for c in curves:
        # finite dB whatever the curve holds (an overflowed |H|^2 is inf)
        c = np.nan_to_num(c, nan=0.0, posinf=np.finfo(float).max, neginf=0.0)
        db = 20 * np.log10(np.maximum(c, np.finfo(float).tiny))
        idx, prominences = prominent_peaks(db, min_prominence_db)
        cand += [(float(pr), int(k)) for k, pr in zip(idx, prominences, strict=True)]
    found: list[int] = []
    for _, k in sorted(cand, reverse=True):
        if all(abs(f[k] - f[j]) > max(0.01 * f[k], 3 * df) for j in found):
            found.append(k)
    if max_peaks is not None:
        found = found[:max_peaks]
    return np.sort(np.array(found, dtype=int))


def _crossing(f: np.ndarray, y: np.ndarray, i0: int, i1: int, level: float) -> float:
    """Frequency between lines ``i0 < i1`` where ``y`` equals ``level``.

    ``y = 1/|H|^2`` is close to a parabola in ``f`` near a mode, so a parabola through the
    bracketing lines and the next line towards the peak is used (error of order
    ``df^3``); it falls back to linear interpolation if the parabola has no root there.
    """
    t = (level - y[i0]) / (y[i1] - y[i0])
    linear = float(f[i0] + t * (f[i1] - f[i0]))
    i2 = i0 - 1 if y[i1] > y[i0] else i1 + 1     # the next line towards the peak
    if not 0 <= i2 < y.size:
        return linear
    idx = np.array(sorted((i0, i1, i2)))
    c = np.polyfit(f[idx] - f[i0], y[idx] - level, 2)
    roots = np.roots(c)
    roots = roots[np.isreal(roots)].real + f[i0]
    roots = roots[(roots >= f[i0]) & (roots <= f[i1])]
    return float(roots[0]) if roots.size == 1 else linear


def half_power(frequency_hz: np.ndarray, H: np.ndarray, peak_index: int | None = None, *,
               min_lines: int = 4) -> PeakEstimate:
    """Half-power (3 dB) estimate of one mode from a single FRF.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Frequencies [Hz].
    H : ndarray, complex, shape (n_freq,)
        One FRF, preferably mobility (exact for a viscous single mode, see the module
        notes).
    peak_index : int, optional
        A line near the peak; the local maximum of ``|H|`` reached by climbing from
        it is used. Default: the global maximum.
    min_lines : int
        Fewer lines than this inside the half-power band raise a
        :class:`ResolutionWarning` and mark the estimate unreliable.

    Returns
    -------
    PeakEstimate

    Raises
    ------
    FitError
        The peak is on the first or last line, or ``|H|`` does not fall to half power
        on one side within the data.
    """
    f = np.asarray(frequency_hz, dtype=float)
    a2 = np.abs(np.asarray(H)) ** 2
    if not np.all(np.isfinite(a2)):
        raise FitError("FRF contains NaN or inf values")
    a2 = np.maximum(a2, np.finfo(float).tiny)   # 1/|H|^2 below; mobility is 0 at 0 Hz
    k = int(np.argmax(a2)) if peak_index is None else int(peak_index)
    while 0 < k < a2.size - 1 and (a2[k - 1] > a2[k] or a2[k + 1] > a2[k]):
        k = k - 1 if a2[k - 1] > a2[k + 1] else k + 1
    if k <= 0 or k >= a2.size - 1:
        raise FitError(f"peak at {f[k]:g} Hz is on the edge of the frequency range "
                       f"{f[0]:g}-{f[-1]:g} Hz")
    inv = 1.0 / a2
    # vertex of the parabola through 1/|H|^2 (exactly quadratic near a single mode)
    x, y = f[k - 1:k + 2], inv[k - 1:k + 2]
    c2, c1, c0 = np.polyfit(x - f[k], y, 2)
    if c2 > 0:
        fn = float(f[k] - c1 / (2 * c2))
        inv_pk = float(c0 - c1**2 / (4 * c2))
        if not (x[0] <= fn <= x[2]) or inv_pk <= 0:
            fn, inv_pk = float(f[k]), float(inv[k])
    else:
        fn, inv_pk = float(f[k]), float(inv[k])
    level = 2.0 * inv_pk
    lo = np.flatnonzero(inv[:k + 1] >= level)
    hi = np.flatnonzero(inv[k:] >= level)
    if lo.size == 0 or hi.size == 0:
        raise FitError(f"the peak at {fn:.4g} Hz does not fall to half power within "
                       f"{f[0]:g}-{f[-1]:g} Hz")
    i_lo = int(lo[-1])
    i_hi = k + int(hi[0])
    f1 = _crossing(f, inv, i_lo, i_lo + 1, level)
    f2 = _crossing(f, inv, i_hi - 1, i_hi, level)
    zeta = (f2 - f1) / (2.0 * fn)
    n_lines = int(np.count_nonzero((f > f1) & (f < f2)))
    reliable = n_lines >= min_lines
    if not reliable:
        warnings.warn(f"only {n_lines} spectral line(s) inside the half-power band "
                      f"{f1:.4g}-{f2:.4g} Hz of the mode at {fn:.4g} Hz (at least "
                      f"{min_lines} wanted): the damping estimate is unreliable",
                      ResolutionWarning, stacklevel=2)
    return PeakEstimate(fn, float(zeta), k, f1, f2, n_lines, complex(H[k]), reliable)
