"""How sure are k_beta, v_w and v_c? Uncertainty from the hammer hits to the bicycle.

:func:`propagate` takes the distributions of the measured inputs of the stiffness
chain and carries every joint sample through the chain and the compliant bicycle:

inputs
    * the natural frequency and damping ratio of the fork's lateral and the wheel's
      diametric mode: a bootstrap over hits (:func:`modalid.bootstrap.bootstrap_mode`;
      ``dof`` = the hit-to-hit degrees of freedom behind it);
    * each static test's fitted stiffness ``k_y``: normal about the least-squares value
      with its regression standard error (``dof = n - 2``); it enters eqs. 5 and 8,
      and eqs. 14-15 when the configuration takes the stiffness from the static test;
    * each toleranced geometric or inertial input of the stiffness configuration
      (:class:`modalid.tolerance.Tolerance`: normal with a standard deviation, or
      uniform with a half-width; ``dof`` infinite, GUM type B).

    Inputs are independent of each other (a mode's ``f`` and ``zeta`` come from the
    same resamples and may be correlated with each other; with ``c_beta`` from eq. 32 the
    damping ratios do not enter the chain at all).

propagation
    Sample ``r`` of every input gives a stiffness configuration, and
    :func:`modalid.stiffness_config.compute` (eqs. 1-15 and 32) gives ``I*``,
    ``k_beta_f``, ``k_beta_w``, ``h_W``, ``k_beta``, ``c_beta``; all the resulting
    compliant bicycles go through **one** batched call of
    :func:`bikemodel.stability.analyse_designs` for ``v_w``, ``v_c``, the
    self-stability range and area.

intervals
    ``value +- k u`` with ``value`` the nominal result (the data as measured), ``u`` the
    standard deviation of the samples and the coverage factor ``k`` Student's ``t``
    (97.5 % point) for the effective degrees of freedom of the Welch-Satterthwaite
    formula, ``nu = u_c^4 / sum(u_i^4 / nu_i)`` over the first-order contributions
    ``u_i`` of the inputs (GUM G.4): 1.96 when tolerances dominate, wider when a few
    hits do. The 2.5 and 97.5 % points of the samples are reported alongside.

sensitivities and variance budget
    ``d v / d k_beta``, ``d v / d h_W``, ``d v / d c_beta`` of the root-found speeds
    (:func:`bikemodel.speed_sensitivity.critical_speed_sensitivities`, implicit
    differentiation), times the derivatives of ``k_beta, c_beta, h_W`` with respect to
    each input (central differences through the stiffness chain), give the first-order
    contribution ``(c_i u_i)^2`` of every input to ``var(v_w)`` and ``var(v_c)``; their
    sum is compared with the variance of the samples.

References
----------
JCGM 100:2008 (GUM), sections 5.1 and G.4; JCGM 101:2008 (propagation of distributions
by a Monte Carlo method).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from bikemodel import BicycleParameters, Compliance, StabilityResult
from bikemodel.core.errors import Fork2bikeError
from bikemodel.speed_sensitivity import (
    COMPLIANCE_PARAMETERS,
    SpeedSensitivities,
    critical_speed_sensitivities,
)
from bikemodel.stability import analyse_designs

from .bootstrap import ModeSamples
from .stiffness import StaticFit, StaticTest
from .stiffness_config import TOLERABLE, ModeChoice, StiffnessConfig, StiffnessReport, compute
from .student import t_quantile

#: Bootstrap resamples of the uncertainty step when the definition names none.
DEFAULT_RESAMPLES = 200

__all__ = [
    "CONFIDENCE",
    "DEFAULT_SEED",
    "OUTPUTS",
    "SYMBOLS",
    "BudgetLine",
    "InputUncertainty",
    "Interval",
    "UncertaintyResult",
    "UncertaintySettings",
    "VarianceBudget",
    "format_interval",
    "propagate",
]

#: Level of every interval.
CONFIDENCE = 0.95
#: Seed of the resampling when a definition gives none: runs are reproducible by default.
DEFAULT_SEED = 2026


@dataclass(frozen=True)
class UncertaintySettings:
    """Options of the uncertainty step of :func:`modalid.pipeline.run_pipeline`.

    Attributes
    ----------
    enabled : bool
        Run it (default True).
    resamples : int
        Bootstrap resamples of each mode, i.e. joint samples of the propagation (>= 2;
        default 200).
    seed : int or None
        Seed of every random draw (default :data:`DEFAULT_SEED`); None: a fresh,
        unreproducible one.

    Raises
    ------
    ValueError
        ``resamples`` not an integer >= 2, or ``seed`` not a non-negative integer.
    """

    enabled: bool = True
    resamples: int = DEFAULT_RESAMPLES
    seed: int | None = DEFAULT_SEED

    def __post_init__(self) -> None:
        r = self.resamples
        if isinstance(r, bool) or not isinstance(r, int | np.integer) or r < 2:
            raise ValueError(f"resamples must be an integer >= 2, not {r!r}")
        sd = self.seed
        if sd is not None and (isinstance(sd, bool) or not isinstance(sd, int | np.integer)
                               or sd < 0):
            raise ValueError(f"seed must be a non-negative integer, not {sd!r}")


def format_interval(value: float, half_width: float, unit: str = "") -> str:
    """``"4.3579 ± 0.0010 m/s"``: the half-width to two significant digits, the value to
    the same decimal place."""
    if not (math.isfinite(value) and math.isfinite(half_width) and half_width > 0):
        return f"{value:.4g} {unit}".rstrip()
    digits = max(0, 1 - math.floor(math.log10(half_width)))
    text = f"{value:.{digits}f} ± {half_width:.{digits}f}"
    return f"{text} {unit}".rstrip()


#: Short symbols of the quantities, for table headings.
SYMBOLS: Mapping[str, str] = MappingProxyType({
    "I_star": "I*", "k_beta_f": "k_βf", "k_beta_w": "k_βw", "h_W": "h_W", "k_beta": "k_β",
    "c_beta": "c_β", "weave_speed": "v_w", "capsize_speed": "v_c", "stable_range": "range",
    "stable_area": "area"})

#: Quantities that get an interval: key -> (label, unit). Mode keys first.
OUTPUTS: Mapping[str, tuple[str, str]] = MappingProxyType({
    "f_fork_lateral": ("f, fork lateral mode", "Hz"),
    "zeta_fork_lateral": ("ζ, fork lateral mode", "-"),
    "f_wheel_diametric": ("f, wheel diametric mode", "Hz"),
    "zeta_wheel_diametric": ("ζ, wheel diametric mode", "-"),
    "I_star": ("I* (eq. 1)", "kg m^2"),
    "k_beta_f": ("k_βf", "N m/rad"),
    "k_beta_w": ("k_βw", "N m/rad"),
    "h_W": ("h_W (eq. 14)", "m"),
    "k_beta": ("k_β (eq. 15)", "N m/rad"),
    "c_beta": ("c_β", "N m s/rad"),
    "weave_speed": ("weave speed v_w", "m/s"),
    "capsize_speed": ("capsize speed v_c", "m/s"),
    "stable_range": ("self-stable range v_c - v_w", "m/s"),
    "stable_area": ("self-stability area", "m/s^2"),
})
_CHAIN = ("I_star", "k_beta_f", "k_beta_w", "h_W", "k_beta", "c_beta")
_BIKE = ("weave_speed", "capsize_speed", "stable_range", "stable_area")
_MODE_ROLES = {"fork": ("lateral_mode", "fork_lateral", "fork lateral mode"),
               "wheel": ("diametric_mode", "wheel_diametric", "wheel diametric mode")}
@dataclass(frozen=True)
class InputUncertainty:
    """One measured input and its samples.

    Attributes
    ----------
    key : str
        ``f_fork_lateral``, ``zeta_wheel_diametric``, ``k_y_fork`` (static test), or the
        stiffness-configuration field of a toleranced input (``I_xx``, ``tau_y41``, ...).
    label, unit : str
    nominal : float
        The value the nominal result used.
    sd : float
        Standard uncertainty (standard deviation of the samples for the bootstrap, the
        regression standard error, or the tolerance's).
    dof : float
        Degrees of freedom of ``sd`` (``inf`` for a tolerance).
    source : str
        Where the uncertainty comes from, in words.
    samples : ndarray, shape (R,)
    """

    key: str
    label: str
    unit: str
    nominal: float
    sd: float
    dof: float
    source: str
    samples: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Interval:
    """A 95 % interval ``value +- coverage_factor * sd``.

    Attributes
    ----------
    key, label, unit : str
    value : float
        Nominal result.
    sd : float
        Standard deviation of the samples.
    dof : float
        Effective degrees of freedom (``inf``: normal).
    coverage_factor : float
        Student's ``t`` (97.5 % point) for ``dof``.
    low, high : float
        ``value -+ coverage_factor * sd``.
    percentile_low, percentile_high : float
        2.5 and 97.5 % points of the samples.
    n_valid : int
        Samples with a finite value.
    """

    key: str
    label: str
    unit: str
    value: float
    sd: float
    dof: float
    coverage_factor: float
    low: float
    high: float
    percentile_low: float
    percentile_high: float
    n_valid: int

    @property
    def half_width(self) -> float:
        """``coverage_factor * sd``."""
        return self.coverage_factor * self.sd

    def contains(self, x: float) -> bool:
        """Whether ``low <= x <= high``."""
        return bool(self.low <= x <= self.high)

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "unit": self.unit, "sd": self.sd, "low": self.low,
                "high": self.high, "dof": self.dof if math.isfinite(self.dof) else None,
                "coverage_factor": self.coverage_factor,
                "percentile_low": self.percentile_low,
                "percentile_high": self.percentile_high, "n_valid": self.n_valid}


@dataclass(frozen=True)
class BudgetLine:
    """First-order contribution of one input to the variance of one output.

    Attributes
    ----------
    input : str
        Key of the input.
    label, unit : str
        Of the input.
    sd : float
        Its standard uncertainty.
    coefficient : float
        Sensitivity coefficient ``d output / d input``.
    variance : float
        ``(coefficient * sd)^2``.
    share : float
        ``variance`` over the sum of all lines' (0 when it is 0).
    """

    input: str
    label: str
    unit: str
    sd: float
    coefficient: float
    variance: float
    share: float


@dataclass(frozen=True)
class VarianceBudget:
    """Which input contributes how much of the variance of an output.

    Attributes
    ----------
    output : str
    lines : tuple of BudgetLine
        Largest first.
    linear_variance : float
        Sum of the lines (first-order, independent inputs).
    sampled_variance : float
        Variance of the samples.
    resamples : int
        Samples behind ``sampled_variance``.
    """

    output: str
    lines: tuple[BudgetLine, ...]
    linear_variance: float
    sampled_variance: float
    resamples: int

    @property
    def ratio(self) -> float:
        """``linear_variance / sampled_variance`` (1 within sampling error if linear)."""
        return self.linear_variance / self.sampled_variance if self.sampled_variance > 0 \
            else math.nan

    @property
    def sampling_error(self) -> float:
        """Relative standard error of ``sampled_variance``: ``sqrt(2 / (R - 1))``."""
        return math.sqrt(2.0 / max(self.resamples - 1, 1))

    def to_dict(self) -> dict[str, Any]:
        return {"linear_variance": self.linear_variance,
                "sampled_variance": self.sampled_variance, "ratio": self.ratio,
                "sampling_error": self.sampling_error,
                "inputs": [{"input": b.input, "label": b.label, "unit": b.unit, "sd": b.sd,
                            "coefficient": b.coefficient, "variance": b.variance,
                            "share": b.share} for b in self.lines]}


@dataclass(frozen=True)
class UncertaintyResult:
    """Everything :func:`propagate` computed.

    Attributes
    ----------
    resamples : int
        Joint samples ``R``.
    seed : int or None
        The seed, when the generator was made from one.
    inputs : tuple of InputUncertainty
    samples : Mapping of str to ndarray, shape (R,)
        Every quantity of :data:`OUTPUTS` per sample (NaN where a sample failed or a
        speed was not found).
    intervals : Mapping of str to Interval
    sensitivities : SpeedSensitivities or None
        At the nominal point (None without the bicycle).
    area_sensitivities : dict of str to float
        ``d area / d p`` for ``p`` = k_beta, c_beta, h_W (central differences of the
        batched call) [m/s^2 per unit].
    budgets : Mapping of str to VarianceBudget
        For the chain's outputs and the bicycle's speeds.
    n_failed : int
        Samples the chain rejected (a sampled input out of its domain).
    bracket_step : float
        Speed step [m/s] of the bracketing grid used for the samples.
    warnings : tuple of str
    timings : tuple of (str, float)
        [s].
    """

    resamples: int
    seed: int | None
    inputs: tuple[InputUncertainty, ...]
    samples: Mapping[str, np.ndarray]
    intervals: Mapping[str, Interval]
    sensitivities: SpeedSensitivities | None
    area_sensitivities: dict[str, float]
    budgets: Mapping[str, VarianceBudget]
    n_failed: int
    bracket_step: float
    warnings: tuple[str, ...]
    timings: tuple[tuple[str, float], ...]

    def samples_frame(self):
        """The samples as a :class:`pandas.DataFrame`, one column per quantity and input."""
        import pandas as pd

        cols = {f"input:{i.key}": i.samples for i in self.inputs}
        cols.update(self.samples)
        return pd.DataFrame(cols)

    def to_dict(self) -> dict[str, Any]:
        """``{"intervals": {...}, "uncertainty": {...}}`` for ``summary.json``."""
        return {
            "intervals": {k: iv.to_dict() for k, iv in self.intervals.items()},
            "uncertainty": {
                "confidence": CONFIDENCE, "resamples": self.resamples, "seed": self.seed,
                "method": "bootstrap over hits (rescaled), regression errors of the static "
                          "tests and tolerances of the inputs, propagated by Monte Carlo "
                          "through eqs. 1-15, 32 and the compliant bicycle; intervals "
                          "value +- t(nu_eff) sd",
                "inputs": [{"input": i.key, "label": i.label, "unit": i.unit,
                            "nominal": i.nominal, "sd": i.sd,
                            "dof": i.dof if math.isfinite(i.dof) else None,
                            "source": i.source} for i in self.inputs],
                "sensitivities": (self.sensitivities.to_dict()
                                  if self.sensitivities is not None else None),
                "area_sensitivities": self.area_sensitivities,
                "budget": {k: b.to_dict() for k, b in self.budgets.items()},
                "failed_samples": self.n_failed,
                "bracket_step": self.bracket_step,
                "warnings": list(self.warnings),
                "timings_s": dict(self.timings),
            },
        }


# ---------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------
def _mode_inputs(modes: Mapping[str, ModeSamples], R: int) -> list[InputUncertainty]:
    out = []
    for role, samples in modes.items():
        if role not in _MODE_ROLES:
            raise ValueError(f"modes: unknown component {role!r} (fork, wheel)")
        if samples.resamples != R:
            raise ValueError(f"modes[{role!r}]: {samples.resamples} resamples, expected {R}")
        _, suffix, words = _MODE_ROLES[role]
        src = (f"bootstrap over hits: {samples.n_frfs} FRFs, {samples.dof} degrees of "
               "freedom")
        for kind, arr, nominal, unit in (
                ("f", samples.frequency_hz, samples.nominal_frequency_hz, "Hz"),
                ("zeta", samples.damping_ratio, samples.nominal_damping_ratio, "-")):
            sd = float(np.nanstd(arr, ddof=1))
            out.append(InputUncertainty(
                f"{kind}_{suffix}", f"{'f' if kind == 'f' else 'ζ'}, {words}", unit,
                float(nominal), sd, float(max(samples.dof, 1)), src, np.asarray(arr, float)))
    return out


def _static_inputs(config: StiffnessConfig, R: int, rng: np.random.Generator
                   ) -> list[InputUncertainty]:
    out = []
    for part, test in (("fork", config.fork_static), ("wheel", config.wheel_static)):
        if test is None:
            continue
        fit = test.fit()
        if not (math.isfinite(fit.stiffness_stderr) and fit.stiffness > 0):
            continue
        dof = float(fit.n_points - 2)
        out.append(InputUncertainty(
            f"k_y_{part}", f"k_y, {part} static test", "N/m", fit.stiffness,
            fit.stiffness_stderr, dof,
            f"regression standard error, {fit.n_points} points ({Path(fit.source).name})",
            fit.stiffness + fit.stiffness_stderr * rng.standard_normal(R)))
    return out


def _tolerance_inputs(config: StiffnessConfig, R: int, rng: np.random.Generator
                      ) -> list[InputUncertainty]:
    out = []
    tolerances = getattr(config, "tolerances", None) or {}
    for key, tol in tolerances.items():
        nominal = getattr(config, key)
        if nominal is None:
            continue
        out.append(InputUncertainty(
            key, f"{key} (tolerance)", TOLERABLE.get(key, ""), float(nominal), tol.sd,
            math.inf, f"tolerance {tol.describe()} in {Path(config.source).name}",
            tol.draw(nominal, R, rng)))
    return out


@dataclass(frozen=True)
class _Prefitted(StaticTest):
    """A static test whose least-squares fit is known: ``fit()`` returns it.

    Scaling a test's displacements by ``s`` scales its fitted stiffness by ``1/s`` and
    changes nothing else the chain uses, so a sample's test is the nominal one with the
    fit's stiffness replaced (saving a regression per sample).
    """

    result: StaticFit | None = None

    def fit(self, **options) -> StaticFit:
        return self.result if not options else super().fit(**options)


def _prefitted(test: StaticTest, k_y: float | None = None) -> _Prefitted:
    fit = test.fit()
    if k_y is not None:
        fit = replace(fit, stiffness=float(k_y))
    return _Prefitted(load=test.load, displacement=test.displacement, lines=test.lines,
                      source=test.source, result=fit)


def _apply(config: StiffnessConfig, inputs: list[InputUncertainty], values: dict[str, float]
           ) -> StiffnessConfig:
    """The stiffness configuration with the inputs set to ``values`` (by key)."""
    changes: dict[str, Any] = {}
    for field_name, suffix, _ in _MODE_ROLES.values():
        fk, zk = f"f_{suffix}", f"zeta_{suffix}"
        if fk in values or zk in values:
            old: ModeChoice = getattr(config, field_name)
            changes[field_name] = ModeChoice(values.get(fk, old.frequency_hz),
                                             values.get(zk, old.damping_ratio), old.origin)
    for inp in inputs:
        key = inp.key
        if key not in values or key.startswith(("f_", "zeta_")):
            continue
        if key.startswith("k_y_"):
            part = key[4:]
            test = getattr(config, f"{part}_static")
            changes[f"{part}_static"] = _prefitted(test, values[key])
        else:
            changes[key] = values[key]
    return replace(config, **changes)


def _chain_values(report: StiffnessReport) -> dict[str, float]:
    out = {}
    for key in _CHAIN:
        try:
            out[key] = report.value(key)
        except KeyError:
            out[key] = math.nan
    return out


# ---------------------------------------------------------------------------------------
# Intervals and budgets
# ---------------------------------------------------------------------------------------
def _interval(key: str, value: float, samples: np.ndarray, dof: float) -> Interval:
    label, unit = OUTPUTS[key]
    good = samples[np.isfinite(samples)]
    sd = float(np.std(good, ddof=1)) if good.size > 1 else math.nan
    # Student's t for the degrees of freedom (the normal quantile when infinite); none
    # for a nan (no scatter) or non-positive count, as scipy.special.stdtrit gave
    k = t_quantile(0.5 + CONFIDENCE / 2, dof) if dof > 0 else math.nan
    lo, hi = (np.percentile(good, [100 * (1 - CONFIDENCE) / 2, 100 * (1 + CONFIDENCE) / 2])
              if good.size else (math.nan, math.nan))
    return Interval(key, label, unit, float(value), sd, float(dof), k, value - k * sd,
                    value + k * sd, float(lo), float(hi), int(good.size))


def _welch_satterthwaite(lines: tuple[BudgetLine, ...], dofs: dict[str, float]) -> float:
    """``nu_eff = (sum u_i^2)^2 / sum(u_i^4 / nu_i)`` (GUM G.2b); inf if all are type B."""
    total = sum(b.variance for b in lines)
    den = sum(b.variance**2 / dofs[b.input] for b in lines
              if b.variance > 0 and math.isfinite(dofs[b.input]))
    if total <= 0:
        return math.nan
    return math.inf if den == 0 else total**2 / den


def _budget(output: str, coefficients: dict[str, float], inputs: list[InputUncertainty],
            samples: np.ndarray) -> VarianceBudget:
    lines = []
    for inp in inputs:
        c = coefficients.get(inp.key, 0.0)
        lines.append((inp, c, (c * inp.sd) ** 2))
    total = sum(v for *_, v in lines)
    good = samples[np.isfinite(samples)]
    rows = tuple(sorted((BudgetLine(inp.key, inp.label, inp.unit, inp.sd, float(c), float(v),
                                    float(v / total) if total > 0 else 0.0)
                         for inp, c, v in lines), key=lambda b: -b.variance))
    return VarianceBudget(output, rows, float(total),
                          float(np.var(good, ddof=1)) if good.size > 1 else math.nan,
                          int(good.size))


# ---------------------------------------------------------------------------------------
# The propagation
# ---------------------------------------------------------------------------------------
def propagate(config: StiffnessConfig, modes: Mapping[str, ModeSamples], *,
              parameters: BicycleParameters | None = None,
              speeds: tuple[float, float, float] = (0.0, 10.0, 0.01), gravity: float = 9.81,
              nominal_stability: StabilityResult | None = None,
              rng: np.random.Generator | int | None = None,
              bracket_step: float | None = None) -> UncertaintyResult:
    """Carry the uncertainty of the measured inputs to the stiffness and the bicycle.

    Parameters
    ----------
    config : StiffnessConfig
        The stiffness configuration with the nominal (fitted) modes in place, as
        :func:`modalid.pipeline.run_pipeline` builds it; its ``tolerances`` (if any) are
        sampled.
    modes : mapping
        ``{"fork": ModeSamples, "wheel": ModeSamples}`` (either may be left out): the
        bootstrap of the fork's lateral and the wheel's diametric mode; all with the same
        number of resamples ``R``, which sets the number of joint samples.
    parameters : BicycleParameters, optional
        The bicycle; None stops after the stiffness chain.
    speeds : (float, float, float)
        ``(v_min, v_max, step)`` [m/s] of the nominal analysis.
    gravity : float
        [m/s^2].
    nominal_stability : StabilityResult, optional
        The nominal analysis (computed if not given).
    rng : numpy.random.Generator or int, optional
        Draws of the static tests and tolerances (the modes are sampled already).
    bracket_step : float, optional
        ``dv`` [m/s] passed to :func:`~bikemodel.stability.analyse_designs` for the
        samples (used by its grid method only). Default ``max(step, 0.25)``; the nominal
        design, analysed in the same call, must give the same crossings as the nominal
        analysis, else the definition's ``step`` is used.

    Returns
    -------
    UncertaintyResult

    Raises
    ------
    ValueError
        No modes, or modes with different numbers of resamples.
    """
    clock = time.perf_counter()
    timings: list[tuple[str, float]] = []

    def lap(step: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings.append((step, now - clock))
        clock = now

    if not modes:
        raise ValueError("modes: at least one bootstrapped mode is needed")
    R = next(iter(modes.values())).resamples
    seed = rng if isinstance(rng, int) else None
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    messages: list[str] = []
    inputs = _mode_inputs(modes, R)
    inputs += _static_inputs(config, R, gen)
    inputs += _tolerance_inputs(config, R, gen)

    # fit the static tests once; every sample reuses (or rescales) the fit
    config = replace(config, **{f"{part}_static": _prefitted(getattr(config, f"{part}_static"))
                                for part in ("fork", "wheel")
                                if getattr(config, f"{part}_static") is not None})
    nominal_report = compute(config)
    nominal = _chain_values(nominal_report)
    chain = {key: np.full(R, np.nan) for key in _CHAIN}
    compliances: list[Compliance | None] = []
    n_failed = 0
    for r in range(R):
        values = {inp.key: float(inp.samples[r]) for inp in inputs}
        if not all(math.isfinite(v) for v in values.values()):
            compliances.append(None)
            n_failed += 1
            continue
        try:
            rep = compute(_apply(config, inputs, values))
        except (Fork2bikeError, ValueError, ZeroDivisionError):
            compliances.append(None)
            n_failed += 1
            continue
        for key, v in _chain_values(rep).items():
            chain[key][r] = v
        compliances.append(rep.compliance)
    if n_failed:
        messages.append(f"{n_failed} of {R} samples were rejected by the stiffness chain "
                        "(a sampled input outside its domain, or a re-fit that failed); the "
                        "intervals use the others")
    lap("stiffness chain, every sample")

    # first-order coefficients of the chain's outputs, by central differences
    coef: dict[str, dict[str, float]] = {key: {} for key in _CHAIN}
    for inp in inputs:
        if not inp.sd > 0:
            continue
        h = 1e-3 * inp.sd
        try:
            up = _chain_values(compute(_apply(config, inputs, {inp.key: inp.nominal + h})))
            dn = _chain_values(compute(_apply(config, inputs, {inp.key: inp.nominal - h})))
        except (Fork2bikeError, ValueError, ZeroDivisionError):
            continue
        for key in _CHAIN:
            d = (up[key] - dn[key]) / (2 * h)
            coef[key][inp.key] = float(d) if math.isfinite(d) else 0.0
    lap("chain sensitivities")

    samples: dict[str, np.ndarray] = {}
    for inp in inputs:
        if inp.key in OUTPUTS:
            samples[inp.key] = inp.samples
    samples.update(chain)
    values_nominal: dict[str, float] = {inp.key: inp.nominal for inp in inputs}
    values_nominal.update(nominal)
    sens = None
    area_sens: dict[str, float] = {}
    step_used = math.nan
    if parameters is not None:
        v0, v1, dv = speeds
        comp0 = nominal_report.compliance
        if nominal_stability is None:
            nominal_stability = analyse_designs([parameters], comp0, v_min=v0, v_max=v1,
                                                dv=dv, g=gravity)[0]
        step_used = max(dv, 0.25) if bracket_step is None else float(bracket_step)
        # the nominal design, six perturbed ones (area derivatives) and every sample
        deltas = {"k_beta": 1e-4 * comp0.k_beta, "c_beta": 1e-4 * max(comp0.c_beta, 1.0),
                  "h_W": 1e-5}
        extra = [comp0]
        for key, h in deltas.items():
            lo = max(getattr(comp0, key) - h, 0.0)
            extra += [replace(comp0, **{key: lo + 2 * h}), replace(comp0, **{key: lo})]
        ok = [i for i, c in enumerate(compliances) if c is not None]
        designs = extra + [compliances[i] for i in ok]
        res = analyse_designs([parameters] * len(designs), designs, v_min=v0, v_max=v1,
                              dv=step_used, g=gravity)
        same = (np.isclose(res[0].weave_speed, nominal_stability.weave_speed, rtol=0,
                           atol=1e-9, equal_nan=True)
                and np.isclose(res[0].capsize_speed, nominal_stability.capsize_speed,
                               rtol=0, atol=1e-9, equal_nan=True)
                and len(res[0].wobble_speeds) == len(nominal_stability.wobble_speeds))
        if not same and step_used != dv:
            messages.append(f"the {step_used:g} m/s bracketing grid misses a crossing of the "
                            f"nominal design; the samples were analysed on the {dv:g} m/s grid")
            step_used = dv
            res = analyse_designs([parameters] * len(designs), designs, v_min=v0, v_max=v1,
                                  dv=dv, g=gravity)
        for key in _BIKE:
            arr = np.full(R, np.nan)
            arr[ok] = [getattr(x, key) for x in res[len(extra):]]
            samples[key] = arr
        for j, (key, h) in enumerate(deltas.items()):
            a, b = res[1 + 2 * j], res[2 + 2 * j]
            area_sens[key] = float((a.stable_area - b.stable_area) / (2 * h))
        lap(f"bicycle, {len(designs)} designs in one batch")
        sens = critical_speed_sensitivities(parameters, comp0,
                                            weave_speed=nominal_stability.weave_speed,
                                            capsize_speed=nominal_stability.capsize_speed,
                                            g=gravity)
        s = nominal_stability
        values_nominal.update(weave_speed=s.weave_speed, capsize_speed=s.capsize_speed,
                              stable_range=s.stable_range, stable_area=s.stable_area)
        for out, dp in (("weave_speed", sens.weave), ("capsize_speed", sens.capsize),
                        ("stable_range", {p: sens.capsize[p] - sens.weave[p]
                                          for p in COMPLIANCE_PARAMETERS}),
                        ("stable_area", area_sens)):
            coef[out] = {inp.key: sum(dp[p] * coef[p].get(inp.key, 0.0)
                                      for p in COMPLIANCE_PARAMETERS) for inp in inputs}
        lap("speed sensitivities")

    dofs = {inp.key: inp.dof for inp in inputs}
    budgets = {key: _budget(key, coef[key], inputs, samples[key]) for key in coef
               if key in samples}
    intervals: dict[str, Interval] = {}
    for key in OUTPUTS:
        if key not in samples or not math.isfinite(values_nominal.get(key, math.nan)):
            continue
        if key in budgets:
            dof = _welch_satterthwaite(budgets[key].lines, dofs)
            if math.isnan(dof):
                continue  # the quantity does not depend on any uncertain input
        else:
            dof = dofs.get(key, math.inf)
        iv = _interval(key, values_nominal[key], samples[key], dof)
        if iv.n_valid > 1 and iv.sd > 0:
            intervals[key] = iv
    for key in ("weave_speed", "capsize_speed"):
        b = budgets.get(key)
        if b is not None and math.isfinite(b.ratio) and abs(b.ratio - 1) > 3 * b.sampling_error:
            messages.append(f"the first-order budget of {key} explains {100 * b.ratio:.0f} % "
                            "of the sampled variance: the chain is not linear over the "
                            "inputs' spread, trust the sampled interval")
    return UncertaintyResult(
        resamples=R, seed=seed, inputs=tuple(inputs), samples=MappingProxyType(samples),
        intervals=MappingProxyType(intervals), sensitivities=sens,
        area_sensitivities=area_sens, budgets=MappingProxyType(budgets), n_failed=n_failed,
        bracket_step=step_used, warnings=tuple(messages), timings=tuple(timings))
