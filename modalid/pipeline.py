"""The end-to-end job: from the hammer tests of a fork and a wheel to the bicycle's stability.

:func:`run_pipeline` chains the whole toolkit on a *pipeline definition*
(:func:`load_definition`, format in ``datasets/pipeline/README.md``):

1. **FRFs** of each raw hammer test, H1 by default (paper section 2.1):
   :func:`modalid.frf.estimate_frf`, with the hit checks leaving out double impacts and
   overloads;
2. **modes** by the circle fit (:func:`modalid.fit.fit_modes`); the fork's lateral mode
   and the wheel's diametric mode are chosen among the fitted modes by an expected
   frequency band or the frequency they should be nearest to (sections 2.2-2.3);
3. **stiffness** (sections 2.5-2.7): the ``modalid stiffness`` configuration named by the
   definition (fork geometry, inertias, wheel inertia or trifilar data, static tests,
   damping rule) with its two modes replaced by the fitted ones gives ``k_beta_f``
   (eq. 3), ``k_beta_w`` (eq. 7), ``h_W`` (eq. 14), ``k_beta`` (eq. 15) and ``c_beta``
   (eq. 32): :func:`modalid.stiffness_config.compute`;
4. **bicycle** (section 3, Appendix 1): the compliant Whipple-Carvallo model of the
   definition's bicycle with that compliance, its eigenvalues against speed and its weave
   and capsize speeds (section 5.1), and the rigid bicycle for comparison.

When a hammer test carries its true modes (the bundled synthetic tests do), the chain is
also run with the true frequencies, so that the report can show what the identification
error does to every downstream number.

The definition format is :mod:`modalid.pipeline_definition`, the result records
:mod:`modalid.pipeline_results`. Nothing here writes files or draws:
:mod:`modalid.pipeline_report` writes the report, the figures and the tables.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from bikemodel import eigen_sweep, stability_indexes

from .bootstrap import bootstrap_mode
from .errors import DataError, FitError, ModalidError, PlausibilityError
from .fit import ModalFit, fit_modes
from .formats.hammer import load_test
from .frf import estimate_frf
from .pipeline_checks import plausibility_warnings
from .pipeline_definition import ComponentSpec, PipelineDefinition, load_definition
from .pipeline_results import ComponentResult, ModeComparison, PipelineResult
from .pipeline_uncertainty import (
    UncertaintyResult,
    UncertaintySettings,
    format_interval,
    propagate,
)
from .records import HammerTest
from .shapes import mac
from .stiffness_config import ModeChoice, StiffnessConfig, compute

__all__ = ["run_pipeline"]


def _true_modes(test: HammerTest, fit: ModalFit) -> tuple[ModeComparison, ...]:
    """Each fitted mode against the test's true mode nearest in frequency, if it has any."""
    truth = test.metadata.get("true_modes") if isinstance(test.metadata, Mapping) else None
    if not isinstance(truth, Mapping) or "frequency_hz" not in truth:
        return ()
    f_true = np.asarray(truth["frequency_hz"], dtype=float)
    z_true = np.asarray(truth.get("damping_ratio", [math.nan] * f_true.size), dtype=float)
    desc = list(truth.get("description", [""] * f_true.size))
    macs = np.full((fit.n_modes, f_true.size), math.nan)
    if str(test.metadata.get("generator", "")).startswith("modalid.synth"):
        # the bundled generator knows the shapes too
        from . import synth

        if test.name in synth.STRUCTURES:
            tm = synth.true_modes(test.name)
            if np.allclose(tm.frequency_hz, f_true) and set(tm.dof_labels) <= set(
                    fit.output_labels):
                rows = [fit.output_labels.index(lab) for lab in tm.dof_labels]
                macs = mac(fit.shapes[rows], tm.shapes)
    out = []
    for r in range(fit.n_modes):
        k = int(np.argmin(np.abs(f_true - fit.frequency_hz[r])))
        out.append(ModeComparison(r, float(fit.frequency_hz[r]), float(fit.damping_ratio[r]),
                                  float(f_true[k]), float(z_true[k]), str(desc[k]),
                                  float(macs[r, k])))
    return tuple(out)


def _identify(spec: ComponentSpec, d: PipelineDefinition, messages: list[str],
              note: Callable[[str], None]) -> tuple[ComponentResult, HammerTest]:
    note(f"{spec.role}: reading {spec.test_path}")
    test = load_test(spec.test_path)
    note(f"{spec.role}: FRFs ({d.estimator}) of {len(test.measurements)} measurements")
    try:
        frf = estimate_frf(test, estimator=d.estimator, window=d.window, form="accelerance")
    except ValueError as exc:
        if isinstance(exc, ModalidError):
            raise
        raise DataError(f"{spec.test_path}: {exc}") from None
    messages.extend(str(r) for r in frf.rejected)
    note(f"{spec.role}: fitting modes ({d.method})")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fit = fit_modes(frf, method=d.method, band=spec.band_hz, peaks=spec.peaks_hz)
        except (FitError, DataError) as exc:
            # name the file and the definition's fields, not only the test's name
            raise type(exc)(f"{spec.test_path} ([{spec.role}] of {d.source}): {exc}") from None
    messages.extend(f"{spec.test_path}: {w.message}" for w in caught)
    dominant = list(zip(fit.table["dominant_direction"].astype(str),
                        fit.table["dominant_fraction"].astype(float), strict=True))
    selected = spec.selector.select(fit.frequency_hz, dominant)
    note(f"{spec.role}: {spec.mode_name} mode = mode {selected + 1}, "
         f"{fit.frequency_hz[selected]:.4f} Hz, zeta {100 * fit.damping_ratio[selected]:.3f} %")
    return ComponentResult(spec=spec, test_name=test.name,
                           n_measurements=len(test.measurements),
                           n_hits=sum(len(m.hits) for m in test.measurements), frf=frf,
                           fit=fit, selected=selected, comparison=_true_modes(test, fit)), test


def _fitted_origin(c: ComponentResult) -> str:
    return f"fitted: {c.spec.test_path}, mode {c.selected + 1}, {c.spec.selector.describe()}"


def _with_modes(config: StiffnessConfig, fork: tuple[float, float | None, str],
                wheel: tuple[float, float | None, str]) -> StiffnessConfig:
    """The stiffness configuration with its fork lateral and wheel diametric modes replaced."""
    return replace(config, lateral_mode=ModeChoice(*fork), diametric_mode=ModeChoice(*wheel))


def _uncertainty(d: PipelineDefinition, settings: UncertaintySettings,
                 components: tuple[tuple[ComponentResult, HammerTest], ...],
                 fitted: StiffnessConfig, stability, messages: list[str],
                 note: Callable[[str], None]) -> UncertaintyResult | None:
    """Bootstrap the two chosen modes and propagate (:mod:`modalid.pipeline_uncertainty`)."""
    note(f"uncertainty: bootstrap over hits, {settings.resamples} resamples of each mode, "
         "propagated through the chain and the bicycle")
    if d.method not in ("circle", "peak"):
        messages.append(f"{d.source}: [processing] method = {d.method!r} has no vectorised "
                        "re-fit: the bootstrap re-fits each resample with fit_modes on a band "
                        "around the mode (slow; its scatter is not checked against the "
                        "nominal fit's, as it is for the circle fit and peak picking)")
    streams = np.random.default_rng(settings.seed).spawn(len(components) + 1)
    modes = {}
    for (comp, test), gen in zip(components, streams, strict=False):
        try:
            modes[comp.spec.role] = bootstrap_mode(
                test, comp.fit, comp.selected, resamples=settings.resamples, rng=gen,
                estimator=d.estimator, window=d.window)
        except FitError as exc:
            messages.append(f"{comp.spec.test_path}: no uncertainty for the {comp.spec.mode_name} "
                            f"mode ({exc}); the intervals are left out")
            return None
        m = modes[comp.spec.role]
        if m.n_single_hit:
            messages.append(f"{comp.spec.test_path}: {m.n_single_hit} measurement(s) with a "
                            "single accepted hit add no scatter to the bootstrap")
    result = propagate(fitted, modes, parameters=d.parameters, speeds=d.speeds,
                       gravity=d.gravity, nominal_stability=stability, rng=streams[-1])
    messages.extend(result.warnings)
    return replace(result, seed=settings.seed)


def run_pipeline(definition: PipelineDefinition | str | Path | None = None, *,
                 progress: Callable[[str], None] | None = None,
                 uncertainty: UncertaintySettings | None = None,
                 strict: bool | None = None,
                 on_nominal: Callable[[PipelineResult], None] | None = None,
                 on_identified: Callable[[ComponentResult], None] | None = None
                 ) -> PipelineResult:
    """Run the whole chain: hammer tests -> FRFs -> modes -> stiffness -> bicycle stability.

    Parameters
    ----------
    definition : PipelineDefinition or path-like, optional
        A definition, or its file (read with :func:`load_definition`); default the
        bundled example.
    progress : callable, optional
        Called with a short line of text at each step (e.g. ``print`` to stderr).
    uncertainty : UncertaintySettings, optional
        Overrides the definition's ``[uncertainty]`` table (on with 200 resamples by
        default): the bootstrap over hits of the two chosen modes, propagated with the
        static tests' and the tolerances' uncertainty to 95 % intervals
        (:mod:`modalid.pipeline_uncertainty`), in ``PipelineResult.uncertainty``.
    strict : bool, optional
        Every plausibility warning (:mod:`modalid.pipeline_checks`) is an error; default
        the definition's ``[checks] strict``.
    on_nominal : callable, optional
        Called with the result of the nominal chain (``uncertainty`` None) before the
        uncertainty step starts, e.g. to draw its figures meanwhile
        (:meth:`modalid.pipeline_report.OutputFolder.start_figures`).
    on_identified : callable, optional
        Called with the fork's, then the wheel's :class:`ComponentResult` as soon as
        each is identified, e.g. to draw its fit figure meanwhile
        (:meth:`modalid.pipeline_report.OutputFolder.start_component_figure`).

    Returns
    -------
    PipelineResult

    Raises
    ------
    BikemodelError
        Bad input (a file, a field, a hammer test, a mode that cannot be found or
        fitted): ``InputFileError``, ``ParameterError``, ``DataError``,
        ``HitQualityError`` or ``FitError`` with a one-line message; a chosen mode not
        found within its selector's tolerance or along its direction (``ParameterError``);
        in strict mode, any failed plausibility check (:class:`PlausibilityError`).

    Notes
    -----
    The chosen modes feed eq. 3, ``k_beta_f = (2 pi f_lat)^2 I*`` with ``I*`` of eq. 1,
    and eq. 7, ``k_beta_w = (2 pi f_diam)^2 I_xx``; then eqs. 14-15 give
    ``h_W = (k_beta_w / k_beta_f) ((2/3) L)^2 / r_F`` and
    ``k_beta = k_beta_w + (k_beta_w^2 / k_beta_f) ((2/3) L)^2 / r_F^2``, and eq. 32
    ``c_beta = 20 sqrt(k_beta / 2000)`` unless the stiffness configuration asks for a
    measured damping ratio. The stiffness configuration's ``stiffness_from`` still
    decides whether the modal or the static stiffness feeds eqs. 14-15.
    """
    d = definition if isinstance(definition, PipelineDefinition) else load_definition(
        definition)
    note = progress or (lambda _msg: None)
    messages: list[str] = []
    timings: list[tuple[str, float]] = []
    clock = time.perf_counter()

    def lap(step: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings.append((step, now - clock))
        clock = now

    fork, fork_test = _identify(d.fork, d, messages, note)
    if on_identified is not None:
        on_identified(fork)
    lap("fork: FRFs and modes")
    wheel, wheel_test = _identify(d.wheel, d, messages, note)
    if on_identified is not None:
        on_identified(wheel)
    lap("wheel: FRFs and modes")

    note("stiffness: sections 2.5-2.7 with the fitted modes")
    fitted = _with_modes(
        d.stiffness,
        (fork.frequency_hz, fork.damping_ratio, _fitted_origin(fork)),
        (wheel.frequency_hz, wheel.damping_ratio, _fitted_origin(wheel)))
    report = compute(fitted)
    messages.extend(report.warnings)
    for config, role in ((fitted.fork_stiffness_from, "fork"),
                         (fitted.wheel_stiffness_from, "wheel")):
        if config != "modal":
            messages.append(f"{d.stiffness_path}: [{role}] stiffness_from = {config!r}: the "
                            f"fitted {role} mode is only a cross-check, it does not feed "
                            "eqs. 14-15")
    compliance = report.compliance
    checks = plausibility_warnings(fork, wheel, report, d.checks)
    if checks and (d.checks.strict if strict is None else strict):
        raise PlausibilityError(f"{d.source}: implausible result (strict): "
                                + "; ".join(w.removeprefix("plausibility: ") for w in checks))
    messages[:0] = checks     # first: they concern the result, the others its inputs
    lap("stiffness chain")

    note(f"bicycle: eigenvalues and critical speeds, {d.speeds[0]:g}-{d.speeds[1]:g} m/s")
    start, stop, step = d.speeds
    stability = stability_indexes(d.parameters, compliance=compliance, v_min=start,
                                  v_max=stop, dv=step, g=d.gravity)
    rigid = stability_indexes(d.parameters, compliance=None, v_min=start, v_max=stop, dv=step,
                              g=d.gravity)
    sweep = eigen_sweep(d.parameters, d.speed_grid, compliance=compliance, g=d.gravity)
    true_stiffness = true_stability = None
    if fork.true_mode is not None and wheel.true_mode is not None:
        tf, tw = fork.true_mode, wheel.true_mode
        true_config = _with_modes(
            d.stiffness,
            (tf.true_frequency_hz, tf.true_damping_ratio, f"true mode of {d.fork.test_path}"),
            (tw.true_frequency_hz, tw.true_damping_ratio, f"true mode of {d.wheel.test_path}"))
        true_stiffness = compute(true_config)
        true_stability = stability_indexes(d.parameters, compliance=true_stiffness.compliance,
                                           v_min=start, v_max=stop, dv=step, g=d.gravity)
    lap("bicycle stability")
    note(f"bicycle: v_w = {stability.weave_speed:.4f} m/s, v_c = "
         f"{stability.capsize_speed:.4f} m/s")
    nominal = PipelineResult(
        definition=d, fork=fork, wheel=wheel, stiffness=report, compliance=compliance,
        stability=stability, rigid=rigid, sweep=sweep, true_stiffness=true_stiffness,
        true_stability=true_stability, warnings=tuple(messages), timings=tuple(timings),
        uncertainty=None, plausibility=checks)
    settings = d.uncertainty if uncertainty is None else uncertainty
    if not settings.enabled:
        return nominal
    if on_nominal is not None:
        on_nominal(nominal)
    unc = _uncertainty(d, settings, ((fork, fork_test), (wheel, wheel_test)), fitted,
                       stability, messages, note)
    lap("uncertainty")
    if unc is not None and "weave_speed" in unc.intervals:
        iv = unc.intervals["weave_speed"]
        note(f"uncertainty: v_w = {format_interval(iv.value, iv.half_width, 'm/s')} (95 %)")
    return replace(nominal, warnings=tuple(messages), timings=tuple(timings),
                   uncertainty=unc)
