"""Modal identification of a set of FRFs: peaks, per-FRF fits, global modes, shapes.

:func:`fit_modes` works on the **mobility** form of the FRFs (the exact circle and the
exact half-power relations hold for viscous damping in mobility):

1. the modes are located on the peaks of a mode indicator (root-sum-square FRF per
   reference, :func:`modalid.peakpick.mode_indicator`), or near the frequencies given
   by the user;
2. every FRF that responds strongly at a mode (peak magnitude at least
   ``strong_fraction`` of the strongest) is fitted on its own, by the circle fit or by
   peak picking; the mode's frequency and damping are the means over those FRFs,
   weighted by the squared peak magnitude;
3. the modal constants of the other FRFs are found by linear least squares with the
   mode's pole fixed (single mode plus a constant residual), so that weak and nodal DOFs
   still get a consistent complex amplitude;
4. the shape is the column of modal constants of the input that excites the mode most;
5. if an exponential window was applied, the damping it added is removed
   (:func:`modalid.windows.correct_exponential_window`).
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np

from .circlefit import CircleFit, circle_fit
from .errors import FitError
from .frf import FRFData
from .indicators import cmif
from .localfit import local_sdof_fit
from .peakpick import ResolutionWarning, find_mode_peaks, half_power, mode_indicator
from .shapes import mode_table, normalise_shapes
from .windows import correct_exponential_window

if TYPE_CHECKING:
    import pandas as pd

if TYPE_CHECKING:
    from .stabilization import StabilityThresholds

__all__ = ["METHODS", "ModalFit", "ModeCircle", "OverlapWarning", "fit_modes"]

#: Methods accepted by :func:`fit_modes`.
METHODS: tuple[str, ...] = ("circle", "peak", "lscf")


class OverlapWarning(UserWarning):
    """Two identified modes' half-power bands overlap: a single-mode fit is biased."""


class ModeCircle(NamedTuple):
    """The circle fit of one mode on its strongest FRF, for plotting."""

    mode: int
    output_label: str
    input_label: str
    fit: CircleFit


@dataclass(frozen=True)
class ModalFit:
    """Modes identified from a set of FRFs.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_modes,)
        Undamped natural frequencies [Hz], corrected for the exponential window.
    damping_ratio : ndarray, shape (n_modes,)
        Viscous damping ratios [-], corrected for the exponential window.
    windowed_frequency_hz, windowed_damping_ratio : ndarray, shape (n_modes,)
        The same as fitted, before the correction.
    shapes : ndarray, complex, shape (n_outputs, n_modes)
        Complex shapes, largest component 1.
    modal_constants : ndarray, complex, shape (n_outputs, n_inputs, n_modes)
        ``A_jk`` of each mode [1/kg] (NaN for unmeasured pairs).
    output_labels : tuple of str
    input_labels : tuple of str
    output_directions : ndarray, shape (n_outputs, 3)
    reference_inputs : tuple of str
        Input whose column gave each shape.
    method : {"circle", "peak"}
    table : pandas.DataFrame
        :func:`modalid.shapes.mode_table`.
    circles : tuple of ModeCircle
        Strongest FRF's circle per mode (circle method only).
    indicator_frequency_hz : ndarray, shape (n_band,)
    indicator : ndarray, shape (n_ref, n_band)
        The mode indicator (per-reference root-sum-square mobility) the peaks were found on.
    peak_lines_hz : ndarray, shape (n_modes,)
        Indicator peak of each mode [Hz].
    exp_window_tau : float or None
        [s].
    warnings : tuple of str
        Resolution warnings and skipped peaks.
    damping_method : tuple of str
        How each damping ratio was obtained (``"half-power"``, ``"circle"``,
        ``"local-sdof"``, ``"lscf"``).
    damping_flag : tuple of str
        ``"ok"``, ``"resolution-limited"`` or ``"overlapping"`` per mode
        (:data:`modalid.shapes.DAMPING_FLAGS`): a value not ``"ok"`` is not to be
        taken at face value.
    global_fit : modalid.globalfit.GlobalFitDetails or None
        Poles per order, stabilization, selection and quality (``method="lscf"`` only).
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    windowed_frequency_hz: np.ndarray
    windowed_damping_ratio: np.ndarray
    shapes: np.ndarray
    modal_constants: np.ndarray
    output_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    output_directions: np.ndarray
    reference_inputs: tuple[str, ...]
    method: str
    table: pd.DataFrame
    circles: tuple[ModeCircle, ...]
    indicator_frequency_hz: np.ndarray
    indicator: np.ndarray
    peak_lines_hz: np.ndarray
    exp_window_tau: float | None
    warnings: tuple[str, ...]
    damping_method: tuple[str, ...] = ()
    damping_flag: tuple[str, ...] = ()
    global_fit: object | None = None

    @property
    def n_modes(self) -> int:
        """Number of modes."""
        return int(self.frequency_hz.size)

    def to_json_dict(self) -> dict:
        """JSON-serialisable summary: ``{"modes": [{frequency_hz, damping_ratio, ...}]}``."""
        modes = []
        for r in range(self.n_modes):
            row = self.table.iloc[r]
            modes.append({
                "mode": r + 1,
                "frequency_hz": float(self.frequency_hz[r]),
                "damping_ratio": float(self.damping_ratio[r]),
                "windowed_frequency_hz": float(self.windowed_frequency_hz[r]),
                "windowed_damping_ratio": float(self.windowed_damping_ratio[r]),
                "method": self.method,
                "damping_method": str(row["damping_method"]),
                "damping_flag": str(row["damping_flag"]),
                "coherence": _num(row["coherence"]),
                "circle_residual": _num(row["circle_residual"]),
                "damping_scatter": _num(row["damping_scatter"]),
                "mpc": _num(row["mpc"]),
                "dominant_direction": str(row["dominant_direction"]),
                "reference_input": self.reference_inputs[r],
                "shape": {lab: [float(v.real), float(v.imag)]
                          for lab, v in zip(self.output_labels, self.shapes[:, r],
                                            strict=True)},
            })
        doc = {"method": self.method, "exp_window_tau_s": self.exp_window_tau,
               "warnings": list(self.warnings), "modes": modes}
        if self.global_fit is not None:
            doc["lscf"] = self.global_fit.to_json_dict()
        return doc


def _num(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def _local_peak(a: np.ndarray, p: int, half: int) -> int | None:
    """Line of the maximum of ``a`` within ``p +- half``, None if on the window's edge."""
    lo, hi = max(p - half, 0), min(p + half + 1, a.size)
    k = lo + int(np.argmax(a[lo:hi]))
    if (k == lo and lo > 0) or (k == hi - 1 and hi < a.size) or k in (0, a.size - 1):
        return None
    return k


def _fixed_pole_constant(f: np.ndarray, Y: np.ndarray, fn: float, zeta: float) -> complex:
    """Least-squares ``A`` of ``Y = i w A / (wn^2 - w^2 + 2 i zeta wn w) + R`` with the pole fixed."""
    w, wn = 2 * np.pi * f, 2 * np.pi * fn
    basis = 1j * w / (wn**2 - w**2 + 2j * zeta * wn * w)
    M = np.column_stack([basis, np.ones_like(basis)])
    sol, *_ = np.linalg.lstsq(M, Y, rcond=None)
    return complex(sol[0])


def fit_modes(frf: FRFData, *, method: Literal["circle", "peak", "lscf"] = "circle",
              band: tuple[float, float] | None = None, peaks: tuple[float, ...] | None = None,
              min_prominence_db: float = 10.0, max_modes: int | None = None,
              strong_fraction: float = 0.3, min_lines: int = 4,
              resolution_lines: float = 2.0, orders: Sequence[int] | None = None, order: int | None = None,
              thresholds: StabilityThresholds | None = None) -> ModalFit:
    """Identify the modes of a set of FRFs.

    Parameters
    ----------
    frf : FRFData
        FRFs in any form (converted to mobility internally).
    method : {"circle", "peak", "lscf"}
        Kennedy-Pancu circle fit (default), peak picking with half-power damping (real
        modal constants by quadrature picking on the peak line), or the
        global poly-reference LSCF + LSFD fit of all FRFs at once
        (:func:`modalid.globalfit.fit_lscf`, which takes ``band``, ``peaks``, ``orders``,
        ``order`` and ``thresholds``; the other options are for the single-mode methods).
    band : (float, float), optional
        Frequency band ``(fmin, fmax)`` [Hz] to work in.
    peaks : tuple of float, optional
        Approximate natural frequencies [Hz]; each is snapped to the indicator's maximum
        within 1 % (or 3 lines). Default: detected automatically.
    min_prominence_db : float
        Prominence of an automatically detected peak [dB].
    max_modes : int, optional
        Keep at most this many automatically detected peaks (the most prominent).
    strong_fraction : float
        FRFs whose peak magnitude is at least this fraction of the strongest are
        fitted individually.
    min_lines : int
        Lines wanted inside each half-power band by :func:`~modalid.peakpick.half_power`.
    resolution_lines : float
        A mode whose half-power band ``2 zeta f_n`` holds fewer lines is warned about and
        its damping re-estimated by the local single-mode fit where that is determined
        (see ``damping_flag``).
    orders : sequence of int, optional
        LSCF model orders (default 2-40).
    order : int, optional
        LSCF: take the stable poles of this order instead of the automatic selection.
    thresholds : StabilityThresholds, optional
        LSCF stabilization thresholds.

    Returns
    -------
    ModalFit

    Raises
    ------
    ValueError
        Unknown ``method`` or an option out of range.
    FitError
        No peak found, a given peak outside the band, or a given peak that cannot be fitted.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, not {method!r}")
    if not 0 < strong_fraction <= 1:
        raise ValueError(f"strong_fraction must lie in (0, 1], not {strong_fraction}")
    if method == "lscf":
        from .globalfit import fit_lscf

        if band is not None and not float(band[0]) < float(band[1]):
            raise FitError(f"band must be FMIN < FMAX, got {band[0]:g} {band[1]:g}")
        return fit_lscf(frf, band=band, orders=orders, thresholds=thresholds, peaks=peaks,
                        order=order)
    data = frf.to_form("mobility")
    if data.frequency_hz[0] == 0:   # no mode at 0 Hz, and the conversion may be undefined there
        data = data.band(data.frequency_hz[1], data.frequency_hz[-1])
    if band is not None:
        fmin, fmax = map(float, band)
        if not fmin < fmax:
            raise FitError(f"band must be FMIN < FMAX, got {fmin:g} {fmax:g}")
        data = data.band(fmin, fmax)
    f = data.frequency_hz
    df = float(np.mean(np.diff(f)))
    Y = data.H
    measured = np.all(np.isfinite(Y), axis=-1)       # (n_out, n_in)
    if not measured.any():
        raise FitError(f"FRF {frf.name!r}: no measured (finite) FRF in the band")
    ind = mode_indicator(np.where(measured[..., None], Y, 0))
    auto = peaks is None
    cmif_only: set[int] = set()
    if auto:
        # the per-reference curves and the CMIF's lower singular values: a weak mode in a
        # strong neighbour's skirt stands out on sigma_2 when the references excite the
        # two differently (indicators module)
        curves = np.vstack([ind, cmif(np.where(measured[..., None], Y, 0))[1:]])
        lines = list(find_mode_peaks(f, curves, min_prominence_db=min_prominence_db,
                                     max_peaks=max_modes))
        # where a strong mode's skirt crosses sigma_2 the CMIF shows a kink that is no
        # mode; such a candidate without a local maximum on any FRF is dropped quietly
        on_ind = find_mode_peaks(f, ind, min_prominence_db=min_prominence_db)
        cmif_only = {p for p in lines
                     if not np.any(np.abs(f[on_ind] - f[p]) <= max(0.01 * f[p], 3 * df))}
        if not lines:
            raise FitError(f"FRF {frf.name!r}: no peak stands {min_prominence_db:g} dB above "
                           f"its surroundings in {f[0]:g}-{f[-1]:g} Hz; give --peaks")
    else:
        lines = []
        for F in peaks:
            if not f[0] < F < f[-1]:
                raise FitError(f"peak {F:g} Hz lies outside the band {f[0]:g}-{f[-1]:g} Hz")
            half = max(int(np.ceil(0.01 * F / df)), 3)
            p = int(np.argmin(np.abs(f - F)))
            lo, hi = max(p - half, 1), min(p + half + 1, f.size - 1)
            # the highest interior maximum of any reference curve in the window
            best_k, best_v = p, -np.inf
            for curve in ind:
                k = lo + int(np.argmax(curve[lo:hi]))
                if lo < k < hi - 1 and curve[k] > best_v:
                    best_k, best_v = k, float(curve[k])
            lines.append(best_k)
    messages: list[str] = []
    res_modes = []
    for p in lines:
        try:
            res_modes.append(_fit_one(f, Y, measured, p, method=method,
                                      strong_fraction=strong_fraction, min_lines=min_lines))
        except FitError as exc:
            if not auto:
                raise FitError(f"mode near {f[p]:.4g} Hz: {exc}") from None
            if p in cmif_only and "local maximum" in str(exc):
                continue
            messages.append(f"skipped the peak at {f[p]:.4g} Hz: {exc}")
    if not res_modes:
        raise FitError(f"FRF {frf.name!r}: none of the peaks could be fitted "
                       f"({'; '.join(messages)})")
    flags = _resolution_and_overlap(f, Y, res_modes, method=method,
                                    resolution_lines=resolution_lines, messages=messages)
    fw = np.array([m["f"] for m in res_modes])
    zw = np.array([m["zeta"] for m in res_modes])
    f_true, z_true = correct_exponential_window(fw, zw, data.exp_window_tau)
    if data.exp_window_tau is not None and np.any(z_true <= 0):
        bad = ", ".join(f"{x:.4g} Hz" for x in f_true[z_true <= 0])
        messages.append(f"the exponential window (tau = {data.exp_window_tau:g} s) adds more "
                        f"damping than was fitted at {bad}: the damping there is meaningless")
    A = np.stack([m["A"] for m in res_modes], axis=-1)       # (n_out, n_in, n_modes)
    ref = []
    shapes = np.zeros((A.shape[0], A.shape[2]), dtype=complex)
    for r in range(A.shape[2]):
        power = np.nansum(np.abs(A[:, :, r]) ** 2, axis=0)
        i = int(np.argmax(power))
        ref.append(data.input_labels[i])
        shapes[:, r] = np.nan_to_num(A[:, i, r])
    shapes = normalise_shapes(shapes)
    table = mode_table(f_true, z_true, method=method, shapes=shapes,
                       output_labels=data.output_labels, directions=data.output_directions,
                       coherence=np.array([_coh_at(data, m) for m in res_modes]),
                       residual=np.array([m["residual"] for m in res_modes]),
                       scatter=np.array([m["scatter"] for m in res_modes]),
                       damping_method=[m["dmethod"] for m in res_modes], damping_flag=flags)
    circles = tuple(ModeCircle(r + 1, data.output_labels[m["best"][0]],
                               data.input_labels[m["best"][1]], m["circle"])
                    for r, m in enumerate(res_modes) if m["circle"] is not None)
    for msg in messages:
        warnings.warn(msg, ResolutionWarning if "spectral line" in msg else
                      OverlapWarning if "fit them together" in msg else UserWarning,
                      stacklevel=2)
    return ModalFit(
        frequency_hz=np.asarray(f_true), damping_ratio=np.asarray(z_true),
        windowed_frequency_hz=fw, windowed_damping_ratio=zw, shapes=shapes,
        modal_constants=A, output_labels=data.output_labels, input_labels=data.input_labels,
        output_directions=data.output_directions, reference_inputs=tuple(ref), method=method,
        table=table, circles=circles, indicator_frequency_hz=f, indicator=ind,
        peak_lines_hz=np.array([m["line_hz"] for m in res_modes]),
        exp_window_tau=data.exp_window_tau, warnings=tuple(messages),
        damping_method=tuple(table["damping_method"]), damping_flag=tuple(table["damping_flag"]),
    )


def _coh_at(data: FRFData, m: dict) -> float:
    if data.coherence is None:
        return float("nan")
    o, i = m["best"]
    return float(data.coherence[o, i, m["best_line"]])


def _fit_one(f: np.ndarray, Y: np.ndarray, measured: np.ndarray, p: int, *, method: str,
             strong_fraction: float, min_lines: int) -> dict:
    """Fit the mode at indicator line ``p`` on every strong FRF; constants for all."""
    n_out, n_in, _ = Y.shape
    mag = np.where(measured, np.abs(np.nan_to_num(Y[:, :, p])), 0.0)
    strong = np.argwhere(mag >= strong_fraction * mag.max())
    strong = strong[np.argsort(-mag[tuple(strong.T)])]
    fits, weights, resid, scat, circles, methods = [], [], [], [], [], []
    local_A: dict[tuple[int, int], complex] = {}
    hp_lines: list[int] = []
    best, best_line = None, p
    errors = []
    for o, i in strong:
        a = np.abs(Y[o, i])
        k = _local_peak(a, p, max(3, int(np.ceil(0.01 * f[p] / np.mean(np.diff(f))))))
        if k is None:
            continue
        try:
            if method == "circle":
                try:
                    c = circle_fit(f, Y[o, i], k)
                    fits.append((c.frequency_hz, c.damping_ratio))
                    resid.append(c.residual)
                    scat.append(c.damping_scatter)
                    circles.append((o, i, c))
                    used = "circle"
                except FitError:
                    # too few lines near resonance for a circle: the same model by least
                    # squares on the lines there (localfit module)
                    lf = local_sdof_fit(f, Y[o, i], k, label=f"mode near {f[k]:.4g} Hz")
                    fits.append((lf.frequency_hz, lf.damping_ratio))
                    resid.append(np.nan)
                    scat.append(lf.damping_rel_error)
                    local_A[(int(o), int(i))] = lf.modal_constant
                    used = "local-sdof"
            else:
                with warnings.catch_warnings():
                    # resolution is judged once per mode, on the final estimate
                    warnings.simplefilter("ignore", ResolutionWarning)
                    pk = half_power(f, Y[o, i], k, min_lines=min_lines)
                fits.append((pk.frequency_hz, pk.damping_ratio))
                resid.append(np.nan)
                scat.append(np.nan)
                hp_lines.append(_half_power_lines(Y[o, i], pk))
                used = "half-power"
        except FitError as exc:
            errors.append(str(exc))
            continue
        methods.append(used)
        weights.append(mag[o, i] ** 2)
        if best is None:
            best, best_line = (int(o), int(i)), k
    if not fits:
        raise FitError(errors[0] if errors else "no FRF has a local maximum there")
    wts = np.array(weights) / np.sum(weights)
    fr = np.array(fits)
    fn, zeta = float(wts @ fr[:, 0]), float(wts @ fr[:, 1])
    # modal constants of every measured FRF
    A = np.full((n_out, n_in), np.nan + 0j)
    half_bw_lines = fn * zeta / np.mean(np.diff(f))
    m = max(int(np.ceil(2 * half_bw_lines)), 3)
    lo, hi = max(p - m, 0), min(p + m + 1, f.size)
    circle_A = {(o, i): c.modal_constant for o, i, c in circles} | local_A
    for o, i in np.argwhere(measured):
        key = (int(o), int(i))
        if key in circle_A:
            A[o, i] = circle_A[key]
        elif method == "peak":
            # Quadrature picking: the picked line's mobility over the mode's own kernel
            # i w / (wn^2 - w^2 + 2 i zeta wn w) (exact for the mode, wherever the line lies
            # about wn), of which the real part: near wn the other modes' mobility is in
            # quadrature (their receptance is real there), so it goes into the imaginary
            # part and is dropped. Peak picking assumes real normal modes.
            w, wn = 2 * np.pi * f[best_line], 2 * np.pi * fn
            kernel = 1j * w / (wn**2 - w**2 + 2j * zeta * wn * w)
            A[o, i] = (Y[o, i, best_line] / kernel).real
        else:
            A[o, i] = _fixed_pole_constant(f[lo:hi], Y[o, i, lo:hi], fn, zeta)
    best_circle = circles[0][2] if circles else None
    return {"f": fn, "zeta": zeta, "A": A, "best": best, "best_line": best_line,
            "dmethod": methods[0], "hp_lines": hp_lines[0] if hp_lines else None,
            "line_hz": float(f[p]), "circle": best_circle,
            "residual": float(np.nansum(wts * np.array(resid)))
            if method == "circle" and np.isfinite(resid).any() else np.nan,
            "scatter": float(wts @ np.array(scat)) if method == "circle" else np.nan}


def _half_power_lines(Y: np.ndarray, pk) -> float:
    """Lines the half-power estimate rests on: lines inside its band, and contiguous lines
    at or above half the peak line's power; 0 when the band does not bracket the peak.

    A peak that is one line standing alone (the true resonance between two lines) can
    give an interpolated half-power band that looks wide; these counts do not."""
    if not pk.f_lower < pk.frequency_hz < pk.f_upper:
        return 0.0
    a2 = np.abs(Y) ** 2
    k = pk.peak_index
    above = a2 >= 0.5 * a2[k]
    lo = k
    while lo > 0 and above[lo - 1]:
        lo -= 1
    hi = k
    while hi < a2.size - 1 and above[hi + 1]:
        hi += 1
    # n lines above half the line maximum span about n - 1 line spacings
    return float(min(pk.n_lines, hi - lo))


def _resolution_and_overlap(f: np.ndarray, Y: np.ndarray, modes: list[dict], *, method: str,
                            resolution_lines: float, messages: list[str]) -> list[str]:
    """Damping flag of each mode; better local estimates where the resolution is coarse.

    Every mode whose half-power band ``2 zeta f_n`` holds fewer than ``resolution_lines``
    lines is warned about, without exception. For peak picking the local single-mode
    least-squares fit (:func:`modalid.localfit.local_sdof_fit`) on the strongest FRF
    replaces the half-power values where it is determined (flag ``"ok"`` if its
    relative damping error is below 5 %, else ``"resolution-limited"``). Two modes whose
    bands ``f_n (1 +- 2 zeta)`` overlap (the points the circle fit selects, down to a
    fifth of the peak power) are both flagged ``"overlapping"``: each was fitted alone
    while the other bent its FRFs.
    """
    df = float(np.mean(np.diff(f)))
    flags = ["ok"] * len(modes)
    for r, m in enumerate(modes):
        n_band = 2 * m["zeta"] * m["f"] / df
        if m["hp_lines"] is not None:
            # lines above half power: an interpolated band can look wide when the peak
            # is one line standing alone
            n_band = min(n_band, m["hp_lines"])
        if n_band >= resolution_lines:
            continue
        head = (f"mode {r + 1} near {m['f']:.4g} Hz: its half-power band holds "
                f"{n_band:.2g} spectral lines (< {resolution_lines:g})")
        if m["dmethod"] == "half-power":
            o, i = m["best"]
            try:
                lf = local_sdof_fit(f, Y[o, i], m["best_line"],
                                    label=f"mode {r + 1} near {m['f']:.4g} Hz")
            except FitError as exc:
                flags[r] = "resolution-limited"
                messages.append(f"{head}: the half-power damping is resolution-limited, "
                                f"and {exc}")
                continue
            messages.append(f"{head}: half-power damping {100 * m['zeta']:.3g} % replaced by "
                            f"the local single-mode fit's {100 * lf.damping_ratio:.3g} % "
                            f"(relative error {lf.damping_rel_error:.2g})")
            m.update(f=lf.frequency_hz, zeta=lf.damping_ratio, dmethod="local-sdof")
            flags[r] = "ok" if lf.damping_rel_error < 0.05 else "resolution-limited"
        elif m["dmethod"] == "local-sdof":
            rel = m["scatter"]
            flags[r] = "ok" if np.isfinite(rel) and rel < 0.05 else "resolution-limited"
            messages.append(f"{head}: too few points for a circle, damping from the local "
                            f"single-mode fit (relative error {rel:.2g})")
        else:
            messages.append(f"{head}: the circle's damping rests on few points")
    order = np.argsort([m["f"] for m in modes])
    for a, b in itertools.pairwise(order):
        ma, mb = modes[a], modes[b]
        if ma["f"] * (1 + 2 * ma["zeta"]) > mb["f"] * (1 - 2 * mb["zeta"]):
            flags[a] = flags[b] = "overlapping"
            messages.append(f"modes {a + 1} and {b + 1} at {ma['f']:.4g} and {mb['f']:.4g} Hz: "
                            "their half-power bands (+- 2 zeta f, the points a circle fit "
                            "takes) overlap, so each single-mode fit is biased by the other; "
                            "fit them together: --method lscf")
    return flags
