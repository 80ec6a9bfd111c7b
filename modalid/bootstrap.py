"""Bootstrap over hammer hits: the scatter of a fitted mode's frequency and damping.

Every FRF of a hammer test is an average over the hits taken at one (point, excitation)
pair (:func:`modalid.frf.estimate_frf`). The hits are independent repetitions of the same
experiment, so the scatter between them measures how much the average, and the modes
fitted to it, would change had the test been repeated. :func:`bootstrap_mode`
resamples the accepted hits of every measurement with replacement, re-averages the
spectra and re-fits the chosen mode, ``resamples`` times:

1. each accepted hit is conditioned and transformed **once**
   (:func:`hit_spectra`: the same checks, windows and FFT as :func:`estimate_frf`),
   keeping only the lines around the mode;
2. a resample is a set of weights on the hits of each measurement, so the resampled
   cross- and auto-spectra of *all* resamples are one matrix product per measurement
   (``G_xf[r] = sum_k w_rk X_k conj(F_k)``, vectorised over resamples);
3. only the chosen mode is re-fitted, on the lines and the FRFs the nominal fit used
   (the circle fit of every strong FRF vectorised over resamples,
   :func:`circle_fit_batch`; peak picking per resample), and combined with the
   weights of :func:`modalid.fit.fit_modes` (squared peak magnitude), then corrected for
   the exponential window.

Why a bootstrap over hits, and not the coherence-based FRF variance
-------------------------------------------------------------------
The textbook random error of an H1 estimate, ``var|H| / |H|^2 = (1 - gamma^2) /
(2 K gamma^2)`` (Bendat & Piersol 2010, eq. 9.90), assumes Gaussian noise, a stationary
random excitation and many averages. A hammer test has ``K = 3`` hits, transient
records, force-dependent noise (quantisation, jitter of the pulse) and errors
correlated across lines; and the fit combines many FRFs nonlinearly. Resampling the hits
uses the real hit-to-hit scatter and the real fit, with no such assumption.

Small-sample correction
-----------------------
The plain bootstrap of a mean of ``K`` values has variance ``(K - 1) / K`` times the
variance of the mean: with three hits, two thirds, i.e. intervals 18 % too narrow. The
resampled weights are therefore rescaled about the plain average,
``w_k = 1/K + sqrt(K / (K - 1)) (n_k / K - 1/K)`` with ``n_k`` the count of hit ``k``
in the resample (the rescaling bootstrap of Rao & Wu 1988), which makes the bootstrap
variance of every averaged spectrum exact and that of smooth functions of them (H1,
the fitted modes) right to first order. A measurement with a single accepted hit has no
scatter to resample; it is kept at its value (the result says how many there were).

What it does not capture
------------------------
Errors common to every hit: a miscalibrated sensor, mass loading by the accelerometer,
the bias of the estimator itself (leakage, the circle-fit point selection, residual
effects of neighbouring modes, an exponential window's correction). The coverage test
of the test suite measures on simulated tests that these are small against the scatter
of the bundled tests.

References
----------
J. S. Bendat, A. G. Piersol (2010), *Random Data*, 4th ed., Wiley, section 9.2.
J. N. K. Rao, C. F. J. Wu (1988), "Resampling inference with complex survey data",
J. Am. Stat. Assoc. 83:231-241, doi:10.1080/01621459.1988.10478591.
B. Efron, R. J. Tibshirani (1993), *An Introduction to the Bootstrap*, Chapman & Hall.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from .circlefit import _select, circle_steps
from .errors import FitError, HitQualityError
from .fit import ModalFit, fit_modes
from .frf import ESTIMATORS, FRFData, convert_form
from .peakpick import half_power
from .quality import QualitySettings, check_hit
from .records import HammerTest
from .windows import WindowSettings, condition_hit, correct_exponential_window

__all__ = [
    "HitSpectra",
    "ModeSamples",
    "bootstrap_mode",
    "bootstrap_weights",
    "circle_fit_batch",
    "hit_spectra",
    "resampled_frfs",
]


# ---------------------------------------------------------------------------------------
# Spectra of every accepted hit
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class HitSpectra:
    """Conditioned spectra of every accepted hit of a test, on a band of lines.

    Attributes
    ----------
    frequency_hz : ndarray, shape (n_freq,)
        Lines kept [Hz].
    force : tuple of ndarray, complex, shape (n_hits_m, n_freq)
        Force spectra of the accepted hits of each measurement [N s].
    response : tuple of ndarray, complex, shape (n_hits_m, n_channels_m, n_freq)
        Response spectra [(m/s^2) s].
    rows : tuple of ndarray of int
        Row of each channel of each measurement in ``output_labels``.
    column : tuple of int
        Column (``input_labels``) of each measurement.
    output_labels, input_labels : tuple of str
        As in :class:`modalid.frf.FRFData`.
    estimator : {"H1", "H2"}
    exp_window_tau : float or None
        [s].
    """

    frequency_hz: np.ndarray
    force: tuple[np.ndarray, ...]
    response: tuple[np.ndarray, ...]
    rows: tuple[np.ndarray, ...]
    column: tuple[int, ...]
    output_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    estimator: str
    exp_window_tau: float | None

    @property
    def n_hits(self) -> np.ndarray:
        """Accepted hits of each measurement."""
        return np.array([F.shape[0] for F in self.force])


def hit_spectra(test: HammerTest, *, estimator: Literal["H1", "H2"] = "H1",
                window: WindowSettings | None = None,
                quality: QualitySettings | None | Literal["off"] = None, zero_pad: int = 1,
                band_hz: tuple[float, float] | None = None) -> HitSpectra:
    """Spectra of every hit that :func:`modalid.frf.estimate_frf` would average.

    The same hit checks, conditioning and FFT as :func:`~modalid.frf.estimate_frf`
    (with the same arguments), so that averaging the spectra with equal weights gives
    its FRFs exactly; only the lines in ``band_hz`` are kept.

    Parameters
    ----------
    test : HammerTest
    estimator, window, quality, zero_pad
        As for :func:`~modalid.frf.estimate_frf`.
    band_hz : (float, float), optional
        Lines kept [Hz] (default: all).

    Returns
    -------
    HitSpectra

    Raises
    ------
    HitQualityError
        Every hit of a measurement was rejected.
    """
    if estimator not in ESTIMATORS:
        raise ValueError(f"estimator must be one of {', '.join(ESTIMATORS)}, not {estimator!r}")
    window = WindowSettings() if window is None else window
    quality = QualitySettings() if quality is None else (None if quality == "off" else quality)
    first = test.measurements[0].hits[0]
    n_fft = int(zero_pad) * first.n_samples
    freq = np.fft.rfftfreq(n_fft, 1.0 / first.fs)
    keep = np.ones(freq.size, bool) if band_hz is None else (
        (freq >= band_hz[0]) & (freq <= band_hz[1]))
    outputs: dict[str, int] = {}
    for m in test.measurements:
        for lab in m.output_labels:
            outputs.setdefault(lab, len(outputs))
    inputs = test.excitation_ids
    forces, responses, rows, cols = [], [], [], []
    taus: set[float | None] = set()
    for m in test.measurements:
        F, X = [], []
        for hit in m.hits:
            if quality is not None and check_hit(hit, channel_names=m.channel_names,
                                                 settings=quality):
                continue
            c = condition_hit(hit, window)
            taus.add(None if c.exp_tau_s is None else round(c.exp_tau_s, 9))
            F.append(np.fft.rfft(c.force, n_fft)[keep])
            X.append(np.fft.rfft(c.response, n_fft, axis=-1)[:, keep])
        if not F:
            raise HitQualityError(f"{m.hits[0].source}: every hit at point {m.point_id} / "
                                  f"excitation {m.excitation_id} was rejected")
        forces.append(np.array(F))
        responses.append(np.array(X))
        rows.append(np.array([outputs[lab] for lab in m.output_labels]))
        cols.append(inputs.index(m.excitation_id))
    tau = next(iter(taus)) if len(taus) == 1 else None
    return HitSpectra(frequency_hz=freq[keep], force=tuple(forces), response=tuple(responses),
                      rows=tuple(rows), column=tuple(cols), output_labels=tuple(outputs),
                      input_labels=tuple(inputs), estimator=estimator, exp_window_tau=tau)


def bootstrap_weights(n_hits: int, resamples: int, rng: np.random.Generator) -> np.ndarray:
    """Rescaled bootstrap weights of the hits of one measurement (see the module notes).

    Parameters
    ----------
    n_hits : int
        Accepted hits ``K``.
    resamples : int
        Number of resamples ``R``.
    rng : numpy.random.Generator

    Returns
    -------
    ndarray, shape (R, K)
        ``w_rk = 1/K + sqrt(K/(K-1)) (n_rk/K - 1/K)``, each row summing to 1, with
        ``n_rk`` the multinomial count of hit ``k`` in resample ``r``; all ``1`` for
        ``K = 1``. Weights may be slightly negative (a hit drawn no time, ``K <= 3``).
    """
    if n_hits == 1:
        return np.ones((resamples, 1))
    draws = rng.integers(0, n_hits, size=(resamples, n_hits))
    counts = np.stack([(draws == k).sum(axis=1) for k in range(n_hits)], axis=1)
    c = np.sqrt(n_hits / (n_hits - 1.0))
    return 1.0 / n_hits + c * (counts / n_hits - 1.0 / n_hits)


def resampled_frfs(spectra: HitSpectra, weights: tuple[np.ndarray, ...] | None = None
                   ) -> np.ndarray:
    """Accelerance FRFs of every resample [(m/s^2)/N].

    Parameters
    ----------
    spectra : HitSpectra
    weights : tuple of ndarray, shape (R, n_hits_m), optional
        Weights of the hits of each measurement per resample; default one resample
        with equal weights (the nominal FRFs of :func:`~modalid.frf.estimate_frf`).

    Returns
    -------
    ndarray, complex, shape (R, n_outputs, n_inputs, n_freq)
        NaN where a pair was not measured (or an auto-spectrum came out non-positive).
    """
    if weights is None:
        weights = tuple(np.full((1, F.shape[0]), 1.0 / F.shape[0]) for F in spectra.force)
    R = weights[0].shape[0]
    H = np.full((R, len(spectra.output_labels), len(spectra.input_labels),
                 spectra.frequency_hz.size), np.nan + 0j)
    for W, F, X, rows, col in zip(weights, spectra.force, spectra.response, spectra.rows,
                                  spectra.column, strict=True):
        K, C, n_f = X.shape
        # sum over hits as one matrix product: (R, K) @ (K, C * n_freq)
        cross = (W @ (X * np.conj(F)[:, None, :]).reshape(K, -1)).reshape(R, C, n_f)
        if spectra.estimator == "H1":
            auto = W @ (np.abs(F) ** 2)                       # (R, n_freq)
            with np.errstate(divide="ignore", invalid="ignore"):
                est = np.where(auto[:, None, :] > 0, cross / auto[:, None, :], np.nan)
        else:
            auto = (W @ (np.abs(X) ** 2).reshape(K, -1)).reshape(R, C, n_f)
            with np.errstate(divide="ignore", invalid="ignore"):
                est = np.where(auto > 0, auto / np.conj(cross), np.nan)
        H[:, rows, col, :] = est
    return H


# ---------------------------------------------------------------------------------------
# The circle fit, vectorised over resamples
# ---------------------------------------------------------------------------------------
def circle_fit_batch(frequency_hz: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequency and damping of :func:`modalid.circlefit.circle_fit`, many at once.

    The steps :func:`~modalid.circlefit.circle_fit` runs on its one FRF
    (:func:`~modalid.circlefit.circle_steps`: algebraic then geometric circle, sweep-rate
    start, least squares on the angle law, damping as the mean of the pairwise
    estimates), on a fixed set of lines for every row of ``Y`` at once.

    Parameters
    ----------
    frequency_hz : ndarray, shape (n,)
        Lines fitted [Hz] (at least 5).
    Y : ndarray, complex, shape (B, n)
        Mobility on those lines, one FRF per row.

    Returns
    -------
    frequency_hz, damping_ratio : ndarray, shape (B,)
        As fitted (windowed); NaN where the fit fails for the reasons
        :func:`~modalid.circlefit.circle_fit` raises :class:`FitError`.
    """
    c = circle_steps(frequency_hz, Y)
    ok = c.failure == 0
    return np.where(ok, c.wn / (2 * np.pi), np.nan), np.where(ok, c.zeta, np.nan)


# ---------------------------------------------------------------------------------------
# The bootstrap of one mode
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModeSamples:
    """Bootstrap distribution of one fitted mode.

    Attributes
    ----------
    frequency_hz, damping_ratio : ndarray, shape (R,)
        Natural frequency [Hz] and damping ratio [-] of each resample, corrected for the
        exponential window like the nominal fit; NaN where the re-fit failed.
    nominal_frequency_hz, nominal_damping_ratio : float
        The fit of the data as measured (:func:`modalid.fit.fit_modes`).
    method : str
        Fit method.
    n_failed : int
        Resamples whose re-fit failed.
    n_single_hit : int
        Measurements with one accepted hit (no scatter to resample).
    n_frfs : int
        FRFs the mode's frequency and damping are averaged over.
    dof : int
        Degrees of freedom of the hit-to-hit scatter behind them: ``sum (K_m - 1)`` over
        the measurements whose FRFs enter the fit (``K_m`` accepted hits each). The
        standard deviation of the samples is estimated from so many independent
        residuals, so a 95 % interval uses Student's ``t`` with this many degrees of
        freedom (about 2.45 standard deviations for 6, 2.09 for 20).
    """

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    nominal_frequency_hz: float
    nominal_damping_ratio: float
    method: str
    n_failed: int
    n_single_hit: int
    n_frfs: int
    dof: int

    @property
    def resamples(self) -> int:
        """Number of resamples ``R``."""
        return int(self.frequency_hz.size)


def _plan(f: np.ndarray, Y: np.ndarray, p: int, method: str, strong_fraction: float,
          ) -> list[tuple[int, int, int, int, int]]:
    """The FRFs :func:`modalid.fit.fit_modes` fits a mode on: (o, i, k, lo, hi) each.

    Mirrors the selection of ``fit._fit_one``: the measured FRFs whose magnitude at the
    indicator line ``p`` is at least ``strong_fraction`` of the strongest, with a local
    maximum near ``p``; for the circle fit also the lines of the circle.
    """
    from .fit import _local_peak

    measured = np.all(np.isfinite(Y), axis=-1)
    mag = np.where(measured, np.abs(np.nan_to_num(Y[:, :, p])), 0.0)
    strong = np.argwhere(mag >= strong_fraction * mag.max())
    strong = strong[np.argsort(-mag[tuple(strong.T)])]
    half = max(3, int(np.ceil(0.01 * f[p] / np.mean(np.diff(f)))))
    plan = []
    for o, i in strong:
        a = np.abs(Y[o, i])
        k = _local_peak(a, p, half)
        if k is None:
            continue
        if method == "circle":
            a2 = a**2
            while 0 < k < a2.size - 1 and (a2[k - 1] > a2[k] or a2[k + 1] > a2[k]):
                k = k - 1 if a2[k - 1] > a2[k + 1] else k + 1
            lo, hi = _select(f, a2, k, 2)
            # circle_fit's own checks (FitError there): the same conditions give NaN here
            if (k - lo < 2 or hi - 1 - k < 2
                    or not np.isfinite(circle_fit_batch(f[lo:hi], Y[o, i, lo:hi][None])[0][0])):
                continue
        else:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    half_power(f, Y[o, i], k)
            except FitError:
                continue
            lo, hi = 0, f.size
        plan.append((int(o), int(i), int(k), int(lo), int(hi)))
    return plan


def _combine(fits: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weighted mean over the FRFs (axis 1), leaving out failed fits (NaN) as fit_modes does."""
    good = np.isfinite(fits)
    wts = np.where(good, weights, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (np.where(good, fits, 0.0) * wts).sum(axis=1) / wts.sum(axis=1)


def _fast_refit(f: np.ndarray, nominal: np.ndarray, boot: np.ndarray, p: int, method: str,
                strong_fraction: float, min_lines: int):
    """Vectorised re-fit of the mode at line ``p``: (f, zeta, plan), or None if no plan."""
    plan = _plan(f, nominal, p, method, strong_fraction)
    if not plan:
        return None
    R = boot.shape[0]
    fits_f = np.full((R, len(plan)), np.nan)
    fits_z = np.full_like(fits_f, np.nan)
    for j, (o, i, k, lo, hi) in enumerate(plan):
        if method == "circle":
            fits_f[:, j], fits_z[:, j] = circle_fit_batch(f[lo:hi], boot[:, o, i, lo:hi])
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for r in range(R):
                    try:
                        pk = half_power(f, boot[r, o, i], k, min_lines=min_lines)
                    except FitError:
                        continue
                    fits_f[r, j], fits_z[r, j] = pk.frequency_hz, pk.damping_ratio
    mag2 = np.stack([np.abs(boot[:, o, i, p]) ** 2 for o, i, *_ in plan], axis=1)
    return _combine(fits_f, mag2), _combine(fits_z, mag2), plan


def bootstrap_mode(test: HammerTest, fit: ModalFit, mode: int, *, resamples: int = 200,
                   rng: np.random.Generator | int | None = None,
                   estimator: Literal["H1", "H2"] = "H1", window: WindowSettings | None = None,
                   quality: QualitySettings | None | Literal["off"] = None, zero_pad: int = 1,
                   strong_fraction: float = 0.3, min_lines: int = 4) -> ModeSamples:
    """Bootstrap over hits of one mode's natural frequency and damping ratio.

    Parameters
    ----------
    test : HammerTest
        The raw test the mode was fitted on.
    fit : ModalFit
        The nominal fit (:func:`modalid.fit.fit_modes` of :func:`~modalid.frf.estimate_frf`
        of ``test`` with the same ``estimator``, ``window``, ``quality``, ``zero_pad``).
    mode : int
        Index of the mode in ``fit`` (0-based).
    resamples : int
        Number of resamples ``R`` (>= 2).
    rng : numpy.random.Generator or int, optional
        Source of the resampling; an int seeds a new generator (same seed, same
        samples). None: a fresh unpredictable generator.
    estimator, window, quality, zero_pad
        FRF options of the nominal fit.
    strong_fraction, min_lines
        Fit options of the nominal fit (:func:`~modalid.fit.fit_modes`).

    Returns
    -------
    ModeSamples

    Raises
    ------
    ValueError
        ``resamples < 2`` or ``mode`` out of range.

    Notes
    -----
    The lines and FRFs that enter the re-fit are those of the nominal fit (the
    selection is not repeated per resample). Methods without a vectorised re-fit
    (other than ``"circle"`` and ``"peak"``) are re-fitted with
    :func:`~modalid.fit.fit_modes` per resample, near the nominal frequency: slower.
    """
    if not (isinstance(resamples, int | np.integer) and resamples >= 2):
        raise ValueError(f"resamples must be an integer >= 2, not {resamples!r}")
    if not 0 <= mode < fit.n_modes:
        raise ValueError(f"mode must lie in 0..{fit.n_modes - 1}, not {mode!r}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    fw = float(fit.windowed_frequency_hz[mode])
    zw = float(fit.windowed_damping_ratio[mode])
    f_peak = float(fit.peak_lines_hz[mode])
    first = test.measurements[0].hits[0]
    df = first.fs / (int(zero_pad) * first.n_samples)
    half_band = max(8 * zw * fw, 0.02 * fw) + 12 * df
    lo_hz = max(min(fw, f_peak) - half_band, df / 2)     # never the 0 Hz line
    spectra = hit_spectra(test, estimator=estimator, window=window, quality=quality,
                          zero_pad=zero_pad, band_hz=(lo_hz, max(fw, f_peak) + half_band))
    weights = tuple(bootstrap_weights(int(k), resamples, gen) for k in spectra.n_hits)
    f = spectra.frequency_hz
    nominal = convert_form(resampled_frfs(spectra)[0], f, from_form="accelerance",
                           to_form="mobility")
    boot = convert_form(resampled_frfs(spectra, weights), f, from_form="accelerance",
                        to_form="mobility")
    p = int(np.argmin(np.abs(f - f_peak)))
    method = fit.method
    tau = spectra.exp_window_tau
    n_single = int(np.sum(spectra.n_hits == 1))
    fast = None
    if method in ("circle", "peak"):
        fast = _fast_refit(f, nominal, boot, p, method, strong_fraction, min_lines)
        if fast is not None:
            # the vectorised re-fit must reproduce the nominal fit on the data as measured;
            # if fit_modes took another route (e.g. a local fit where a circle failed),
            # re-fit with fit_modes itself
            f0, z0 = _fast_refit(f, nominal, nominal[None], p, method, strong_fraction,
                                 min_lines)[:2]
            if not (abs(f0[0] / fw - 1) < 1e-7 and abs(z0[0] / zw - 1) < 1e-4):
                fast = None
    if fast is not None:
        f_s, z_s, plan = fast
        n_frfs = len(plan)
        used = {(o, i) for o, i, *_ in plan}
    else:
        f_s, z_s = np.full(resamples, np.nan), np.full(resamples, np.nan)
        frf0 = FRFData(frequency_hz=f, H=nominal, coherence=None, form="mobility",
                       output_labels=spectra.output_labels, input_labels=spectra.input_labels,
                       output_points=spectra.output_labels,
                       output_coordinates=np.zeros((len(spectra.output_labels), 3)),
                       output_directions=np.zeros((len(spectra.output_labels), 3)),
                       exp_window_tau=tau)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for r in range(resamples):
                try:
                    fr = fit_modes(replace(frf0, H=boot[r]), method=method, peaks=(f_peak,),
                                   strong_fraction=strong_fraction, min_lines=min_lines)
                except FitError:
                    continue
                f_s[r] = fr.windowed_frequency_hz[0]
                z_s[r] = fr.windowed_damping_ratio[0]
        n_frfs = int(np.sum(np.all(np.isfinite(nominal), axis=-1)))
        used = {tuple(x) for x in np.argwhere(np.all(np.isfinite(nominal), axis=-1))}
    dof = sum(int(k) - 1 for k, rows, col in zip(spectra.n_hits, spectra.rows, spectra.column,
                                                 strict=True)
              if any((int(o), col) in used for o in rows))
    f_true, z_true = correct_exponential_window(f_s, z_s, tau)
    failed = ~(np.isfinite(f_true) & np.isfinite(z_true))
    return ModeSamples(frequency_hz=np.asarray(f_true, float),
                       damping_ratio=np.asarray(z_true, float),
                       nominal_frequency_hz=float(fit.frequency_hz[mode]),
                       nominal_damping_ratio=float(fit.damping_ratio[mode]), method=method,
                       n_failed=int(failed.sum()), n_single_hit=n_single, n_frfs=n_frfs,
                       dof=dof)
