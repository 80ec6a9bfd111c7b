"""The output folder of ``modalid pipeline``: report.md, figures, summary and tables.

:func:`format_report` renders a :class:`~modalid.pipeline_results.PipelineResult` as
Markdown, :func:`write_outputs` writes every file of :data:`OUTPUT_FILES` into a folder,
and :func:`write_output_folder` publishes a whole run into ``DIR``.

Nothing is half-written: everything is built in a hidden folder next to DIR, which then
takes DIR's place in one step (see the notes above :func:`_publish`), so DIR holds one
complete run at every moment, whatever is killed when. On any error the build folder is
removed and DIR is untouched.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import secrets
import shutil
from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Self

import numpy as np

from bikemodel.core.fileio import atomic_write, write_json
from bikemodel.core.version import __version__
from bikemodel.errors import InputFileError
from bikemodel.parameters import save_compliance

from . import pipeline_figures
from .pipeline_figures import FIGURE_MODULES, FIGURE_SAVE, nominal_figures
from .pipeline_results import ComponentResult, PipelineResult
from .pipeline_uncertainty import SYMBOLS, format_interval

if TYPE_CHECKING:
    from bikemodel.core.figures import FigureWorkers

__all__ = [
    "OUTPUT_FILES",
    "UNCERTAINTY_FILES",
    "OutputFolder",
    "check_output_folder",
    "format_report",
    "input_path",
    "output_files",
    "write_output_folder",
    "write_outputs",
]

#: Every file ``modalid pipeline`` writes into DIR, and what it holds.
OUTPUT_FILES: Mapping[str, str] = {
    "report.md": "the report (Markdown, figures embedded by relative path)",
    "summary.json": "every number of the run (PipelineResult.summary())",
    "compliance.json": "k_beta, c_beta, h_W: the compliance file bikemodel reads",
    "fork_modes.csv": "modes fitted on the fork test (the table of `modalid fit --out`)",
    "wheel_modes.csv": "modes fitted on the wheel test",
    "fork_fit.png": "fork: mode indicator, circle fit and shape of the lateral mode",
    "wheel_fit.png": "wheel: mode indicator, circle fit and shape of the diametric mode",
    "eigenvalues.png": "eigenvalues of the compliant bicycle against speed (as Fig. 16)",
    "mode_shapes.png": "vector diagrams of the modes at the definition's modes_speed (Fig. 15)",
    "uncertainty.png": "95 % intervals: sample distributions of the modes, k_β, h_W, v_w, v_c "
                       "and range, and the variance budget of v_w and v_c",
    "uncertainty_samples.csv": "every joint sample of the uncertainty propagation (inputs "
                               "and results; UncertaintyResult.samples_frame())",
}
#: The files written only when the uncertainty step ran.
UNCERTAINTY_FILES = ("uncertainty.png", "uncertainty_samples.csv")

_SYMBOLS = {"k_beta_f": "k_βf", "k_beta_w": "k_βw", "h_W": "h_W", "k_beta": "k_β",
            "c_beta": "c_β", "I_star": "I*"}


def _cwd_relative(path: str | os.PathLike) -> str:
    """A path relative to the working folder when it lies inside it, else as is."""
    p = Path(path)
    with contextlib.suppress(ValueError):
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    return str(p)


def input_path(path: str | os.PathLike, folder: str | os.PathLike) -> str:
    """How an output file names an input: never as an absolute path of this machine.

    A file of the example shipped in the package is named inside it
    (``modalid/data/example/fork.h5``); any other is relative to the output ``folder``
    (``../tests/fork.h5``), so a report and its summary stay true when the folder and its
    inputs move together.
    """
    from bikemodel.data import DATA_DIR

    from .data import EXAMPLE_DIR

    p = Path(path).absolute()
    for pkg, root in (("modalid/data/example", EXAMPLE_DIR), ("bikemodel/data", DATA_DIR)):
        with contextlib.suppress(ValueError):
            inside = p.relative_to(root.absolute()).as_posix()
            return pkg if inside == "." else f"{pkg}/{inside}"
    return Path(os.path.relpath(p, Path(folder).absolute())).as_posix()


def _input_folders(summary: Any) -> set[Path]:
    """The folders of the files a summary names by absolute path (messages name files there)."""
    found: set[Path] = set()

    def walk(x: Any) -> None:
        if isinstance(x, dict):
            for v in x.values():
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
        elif isinstance(x, str) and os.path.isabs(x) and os.path.exists(x):
            found.add(Path(x).parent)

    walk(summary)
    return found


def _relative_text(text: str, folders: set[Path], folder: Path) -> str:
    """``text`` with the absolute ``folders`` replaced as :func:`input_path` names them."""
    for d in sorted(folders, key=lambda d: -len(str(d))):
        shown = input_path(d, folder)
        # only where the folder starts a path (not inside one already made relative)
        text = re.sub(rf"(?<![\w.~/-]){re.escape(f'{d}{os.sep}')}",
                      "" if shown == "." else f"{shown}/", text)
    return text


def _relative_inputs(summary: Any, folder: Path, folders: set[Path] | None = None) -> Any:
    """``summary`` with every input it names by absolute path named by :func:`input_path`."""
    folders = _input_folders(summary) if folders is None else folders
    if isinstance(summary, dict):
        return {k: _relative_inputs(v, folder, folders) for k, v in summary.items()}
    if isinstance(summary, list):
        return [_relative_inputs(v, folder, folders) for v in summary]
    if isinstance(summary, str):
        if os.path.isabs(summary) and os.path.exists(summary):
            return input_path(summary, folder)
        return _relative_text(summary, folders, folder)
    return summary


def _g(x: float | None, fmt: str = ".6g") -> str:
    return "—" if x is None or not math.isfinite(x) else format(x, fmt)


# ---------------------------------------------------------------------------------------
# The report
# ---------------------------------------------------------------------------------------
def _modes_table(c: ComponentResult) -> list[str]:
    truth = {m.index: m for m in c.comparison}
    head = "| mode | f [Hz] | ζ [%] | dominant | "
    rule = "|---:|---:|---:|:---:|"
    if truth:
        head += "true f [Hz] | true ζ [%] | Δf [%] | Δζ [%] | MAC | description |"
        rule += "---:|---:|---:|---:|---:|:---|"
    lines = [head, rule]
    for r in range(c.fit.n_modes):
        mark = "**" if r == c.selected else ""
        row = (f"| {mark}{r + 1}{mark} | {mark}{c.fit.frequency_hz[r]:.4f}{mark} | "
               f"{100 * c.fit.damping_ratio[r]:.4f} | "
               f"{c.fit.table.iloc[r]['dominant_direction']} |")
        if truth:
            t = truth[r]
            row += (f" {t.true_frequency_hz:.4g} | {100 * t.true_damping_ratio:.4g} | "
                    f"{100 * t.frequency_error:+.5f} | {100 * t.damping_error:+.2f} | "
                    f"{_g(t.mac, '.5f')} | {t.description} |")
        lines.append(row)
    return lines


def output_files(result: PipelineResult) -> list[str]:
    """The names of :data:`OUTPUT_FILES` a run writes (the uncertainty files only if it ran)."""
    return [name for name in OUTPUT_FILES
            if result.uncertainty is not None or name not in UNCERTAINTY_FILES]


def _interval_text(result: PipelineResult, key: str, unit: str) -> str:
    u = result.uncertainty
    if u is None or key not in u.intervals:
        return "—"
    iv = u.intervals[key]
    return f"{format_interval(iv.value, iv.half_width)} {unit}"


def _uncertainty_section(result: PipelineResult, figure: str | None) -> list[str]:
    u = result.uncertainty
    L = ["## 4. Uncertainty: 95 % intervals, sensitivities, variance budget", ""]
    L.append(f"{u.resamples} joint samples (seed {u.seed}): each chosen mode re-fitted on "
             f"{u.resamples} bootstrap resamples of the accepted hits (rescaled for the few "
             "hits per point), each static test's stiffness drawn from its regression "
             "standard error, each toleranced input of the stiffness configuration drawn "
             "from its tolerance; every sample through eqs. 1–15 and 32 and, in one batched "
             "call of `analyse_designs`, the compliant bicycle (critical speeds root-found to "
             "1e-12 m/s). Interval = value ± t·sd, "
             "sd of the samples, t for the Welch–Satterthwaite degrees of freedom of the "
             "first-order budget (GUM G.4). Not included: errors common to every hit "
             "(sensor calibration, mass loading, the fit's own bias) and the model's.")
    L.append("")
    L.append("| quantity | value | 95 % interval | sd | dof | sample 2.5–97.5 % |")
    L.append("|---|---:|---:|---:|---:|---:|")
    for iv in u.intervals.values():
        dof = "∞" if not np.isfinite(iv.dof) else (">999" if iv.dof > 999 else f"{iv.dof:.0f}")
        L.append(f"| {iv.label} | {iv.value:.7g} {iv.unit} | "
                 f"{format_interval(iv.value, iv.half_width)} | {iv.sd:.3g} | {dof} | "
                 f"{iv.percentile_low:.7g} – {iv.percentile_high:.7g} |")
    L.append("")
    if u.sensitivities is not None:
        sv = u.sensitivities
        L.append("Sensitivities of the root-found speeds at the nominal point (implicit "
                 "differentiation of Re λ = 0):")
        L.append("")
        L.append("| speed | ∂/∂k_β [(m/s)/(N·m/rad)] | ∂/∂h_W [(m/s)/m] | "
                 "∂/∂c_β [(m/s)/(N·m·s/rad)] |")
        L.append("|---|---:|---:|---:|")
        for name, d in (("v_w", sv.weave), ("v_c", sv.capsize)):
            L.append(f"| {name} | {d['k_beta']:.4g} | {d['h_W']:.4g} | {d['c_beta']:.4g} |")
        L.append("")
    shown = [k for k in ("k_beta", "weave_speed", "capsize_speed") if k in u.budgets]
    if shown:
        L.append("Variance budget (first order: (∂y/∂x · u_x)² per input, as a share of the "
                 "sum; independent inputs):")
        L.append("")
        L.append("| input | u | source | " + " | ".join(
            f"share of var({SYMBOLS[k]})" for k in shown) + " |")
        L.append("|---|---:|---|" + "---:|" * len(shown))
        shares = {k: {b.input: b.share for b in u.budgets[k].lines} for k in shown}
        for inp in u.inputs:
            cells = " | ".join(f"{100 * shares[k].get(inp.key, 0.0):.1f} %" for k in shown)
            L.append(f"| {inp.label} | {inp.sd:.3g} {inp.unit} | {inp.source} | {cells} |")
        L.append("| first-order sum / sampled variance | | | " + " | ".join(
            f"{u.budgets[k].ratio:.3f} (±{u.budgets[k].sampling_error:.2f})" for k in shown)
                 + " |")
        L.append("")
    if figure:
        L.append(f"![Sample distributions, 95 % intervals and variance budget]({figure})")
        L.append("")
    return L


def format_report(result: PipelineResult, *, figures: Mapping[str, str] | None = None,
                  folder: str | os.PathLike | None = None) -> str:
    """The Markdown report of a pipeline run.

    Parameters
    ----------
    result : PipelineResult
    figures : mapping, optional
        Relative paths of the figures by role (``"fork_fit"``, ``"wheel_fit"``,
        ``"eigenvalues"``, ``"mode_shapes"``, ``"uncertainty"``); roles left out are
        not embedded.
    folder : path-like, optional
        The folder the report is written to: inputs are then named relative to it
        (:func:`input_path`); by default relative to the working folder where possible.
    """
    figures = dict(figures or {})

    def _show(path: str | os.PathLike) -> str:
        return _cwd_relative(path) if folder is None else input_path(path, folder)

    d = result.definition
    ref = d.reference
    st = result.stiffness
    ts = result.true_stiffness
    L: list[str] = [f"# {d.title}", ""]
    L.append(f"`modalid pipeline` {__version__} on `{_show(d.source)}`. The steps follow "
             "Doria et al. (sections 2 and 5.1): hammer tests → FRFs (H1, section 2.1) → "
             "modes (circle fit) → fork and wheel stiffness (sections 2.5–2.6) → equivalent "
             "front assembly (section 2.7) → compliant Whipple–Carvallo bicycle (section 3, "
             "Appendix 1) → eigenvalues and critical speeds (section 5.1).")
    L.append("")
    L.append("| result | value | 95 % interval |")
    L.append("|---|---:|---:|")
    L.append(f"| fork lateral mode | {result.fork.frequency_hz:.4f} Hz | "
             f"{_interval_text(result, 'f_fork_lateral', 'Hz')} |")
    L.append(f"| wheel diametric mode | {result.wheel.frequency_hz:.4f} Hz | "
             f"{_interval_text(result, 'f_wheel_diametric', 'Hz')} |")
    c = result.compliance
    L.append(f"| k_β | {c.k_beta:.1f} N·m/rad | {_interval_text(result, 'k_beta', 'N·m/rad')} |")
    L.append(f"| c_β | {c.c_beta:.2f} N·m·s/rad | "
             f"{_interval_text(result, 'c_beta', 'N·m·s/rad')} |")
    L.append(f"| h_W | {c.h_W:.4f} m | {_interval_text(result, 'h_W', 'm')} |")
    s = result.stability
    L.append(f"| weave speed v_w | {_g(s.weave_speed, '.4f')} m/s | "
             f"{_interval_text(result, 'weave_speed', 'm/s')} |")
    L.append(f"| capsize speed v_c | {_g(s.capsize_speed, '.4f')} m/s | "
             f"{_interval_text(result, 'capsize_speed', 'm/s')} |")
    L.append(f"| self-stable range | {_g(s.stable_range, '.4f')} m/s | "
             f"{_interval_text(result, 'stable_range', 'm/s')} |")
    L.append(f"| self-stability area | {_g(s.stable_area, '.4f')} m/s² | "
             f"{_interval_text(result, 'stable_area', 'm/s²')} |")
    L.append("")
    if result.uncertainty is None:
        L.append("The uncertainty step was turned off (`--no-uncertainty` or "
                 "`[uncertainty] enabled = false`).")
        L.append("")
    if result.plausibility:
        L.append("**Implausible result.** These checks failed (tolerances in "
                 "`[checks]`, `datasets/pipeline/README.md`); the numbers above follow from "
                 "the chosen modes but should not be trusted:")
        L.append("")
        L.extend(f"- {w.removeprefix('plausibility: ')}" for w in result.plausibility)
        L.append("")

    # ---- 1. modes ----------------------------------------------------------------------
    L.append("## 1. Hammer tests, FRFs and modes")
    L.append("")
    for comp, what, eq in ((result.fork, "fork", "eq. 3"), (result.wheel, "wheel", "eq. 7")):
        spec = comp.spec
        L.append(f"### {what.capitalize()}: `{_show(spec.test_path)}`")
        L.append("")
        rej = comp.frf.rejected
        L.append(f"{comp.n_measurements} measurements (point, hammer direction), "
                 f"{comp.n_hits} hits, {len(rej)} rejected by the hit checks; "
                 f"{comp.frf.estimator} FRFs, {d.method} fit. The **{spec.mode_name}** mode "
                 f"(used in {eq}) is {spec.selector.describe()}: mode {comp.selected + 1} "
                 "(bold).")
        L.append("")
        L.extend(_modes_table(comp))
        L.append("")
        if not comp.comparison:
            L.append("The test carries no true modes to compare with.")
            L.append("")
        if rej:
            L.append("Rejected hits:")
            L.append("")
            L.extend(f"- {r.point_id} / {r.excitation_id} hit {r.hit_id}: {r.reason}"
                     for r in rej)
            L.append("")
        key = f"{what}_fit"
        if key in figures:
            L.append(f"![{what}: mode indicator, circle fit and shape of the {spec.mode_name} "
                     f"mode]({figures[key]})")
            L.append("")

    # ---- 2. stiffness ------------------------------------------------------------------
    L.append("## 2. Stiffness chain (sections 2.5–2.7)")
    L.append("")
    L.append(f"Inputs other than the modes from `{_show(d.stiffness_path)}`.")
    L.append("")
    cols = "| quantity | value | unit | equation | with the true modes | paper | note |"
    L.append(cols)
    L.append("|---|---:|---|:---:|---:|---:|---|")
    true_values = {q.key: q.value for q in ts.quantities} if ts is not None else {}
    for q in st.quantities:
        tv = true_values.get(q.key)
        pv = ref.get(q.key)
        note = q.note.replace("|", "/")
        L.append(f"| {q.symbol} | {q.value:.7g} | {q.unit} | {q.equation} | "
                 f"{_g(tv, '.7g') if ts is not None else '—'} | {_g(pv)} | {note} |")
    L.append("")
    L.append("k_βf = (2π f_lat)² I* (eq. 3, I* of eq. 1); k_βw = (2π f_diam)² I_xx (eq. 7); "
             "h_W = (k_βw / k_βf) ((2/3) L)² / r_F (eq. 14); "
             "k_β = k_βw + (k_βw² / k_βf) ((2/3) L)² / r_F² (eq. 15); c_β = 20 √(k_β / 2000) "
             "(eq. 32) unless the stiffness configuration gives a damping ratio.")
    L.append("")
    L.append(f"Compliance written to `compliance.json`: k_β = {c.k_beta:.6g} N·m/rad, "
             f"c_β = {c.c_beta:.6g} N·m·s/rad, h_W = {c.h_W:.6g} m.")
    L.append("")

    # ---- 3. bicycle --------------------------------------------------------------------
    L.append("## 3. Compliant bicycle: eigenvalues and critical speeds (section 5.1)")
    L.append("")
    bike = _show(d.parameters_path) if d.parameters_path else "the built-in benchmark"
    v0, v1, dv = d.speeds
    L.append(f"Bicycle `{bike}`, g = {d.gravity:g} m/s², speeds {v0:g}–{v1:g} m/s "
             f"(grid {dv:g} m/s, crossings root-found to 1e-12 m/s). v_w: the weave mode "
             "becomes stable; v_c: the capsize mode becomes unstable.")
    L.append("")
    L.append("| model | v_w [m/s] | v_c [m/s] | range [m/s] | area [m/s²] |")
    L.append("|---|---:|---:|---:|---:|")

    def row(name: str, r) -> str:
        return (f"| {name} | {_g(r.weave_speed, '.4f')} | {_g(r.capsize_speed, '.4f')} | "
                f"{_g(r.stable_range, '.4f')} | {_g(r.stable_area, '.4f')} |")

    L.append(row("rigid front assembly (this run)", result.rigid))
    if "rigid_weave_speed" in ref or "rigid_capsize_speed" in ref:
        L.append(f"| rigid, paper (Table 5, row 1) | {_g(ref.get('rigid_weave_speed'), '.3f')} "
                 f"| {_g(ref.get('rigid_capsize_speed'), '.3f')} | — | — |")
    L.append(row("**compliant, identified modes**", s))
    if result.true_stability is not None:
        L.append(row("compliant, the datasets' true modes", result.true_stability))
    if any(k in ref for k in ("weave_speed", "capsize_speed", "stable_range")):
        L.append(f"| compliant, paper (Table 5, row 3) | {_g(ref.get('weave_speed'), '.3f')} | "
                 f"{_g(ref.get('capsize_speed'), '.3f')} | "
                 f"{_g(ref.get('stable_range'), '.3f')} | — |")
    L.append("")
    if s.wobble_speeds:
        L.append("Wobble changes stability at " + ", ".join(f"{x:.4f}" for x in
                                                              s.wobble_speeds) + " m/s"
                 + (" — inside the weave–capsize range, so the bicycle is not self-stable "
                    "there." if s.wobble_unstable_in_range else "."))
    else:
        L.append(f"Wobble stays stable from {v0:g} to {v1:g} m/s.")
    wob = result.sweep.mode("wobble")
    top = wob[np.arange(wob.shape[0]), wob.imag.argmax(axis=1)]
    i5 = int(np.argmin(np.abs(result.sweep.speeds - d.modes_speed)))
    L.append(f"Its frequency is {top[0].imag / (2 * np.pi):.2f} Hz at "
             f"{result.sweep.speeds[0]:g} m/s and {top[i5].imag / (2 * np.pi):.2f} Hz at "
             f"{result.sweep.speeds[i5]:g} m/s (real part {top[0].real:.2f} and "
             f"{top[i5].real:.2f} 1/s).")
    L.append("")
    if "eigenvalues" in figures:
        L.append(f"![Eigenvalues of the compliant bicycle against speed]"
                 f"({figures['eigenvalues']})")
        L.append("")
    if "mode_shapes" in figures:
        L.append(f"![Mode shapes at {d.modes_speed:g} m/s]({figures['mode_shapes']})")
        L.append("")
    if ref:
        L.append(f"Paper values: {d.reference_source or d.source}.")
        L.append("")

    if result.uncertainty is not None:
        L.extend(_uncertainty_section(result, figures.get("uncertainty")))

    # ---- files, warnings, timings ------------------------------------------------------
    L.append("## Files")
    L.append("")
    L.extend(f"- `{name}`: {OUTPUT_FILES[name]}" for name in output_files(result))
    L.append("")
    if result.warnings:
        L.append("## Warnings")
        L.append("")
        L.extend(f"- {w}" for w in result.warnings)
        L.append("")
    L.append("## Timings")
    L.append("")
    L.append(", ".join(f"{step}: {sec:.2f} s" for step, sec in result.timings) + ".")
    L.append("")
    return "\n".join(L)


# ---------------------------------------------------------------------------------------
# Figures and files
# ---------------------------------------------------------------------------------------
def _figures_markdown(result: PipelineResult) -> dict[str, str]:
    """The report's figure keys and files: those of
    :func:`~modalid.pipeline_figures.nominal_figures`, and the
    uncertainty figure when there are intervals."""
    names = list(nominal_figures(result))
    if result.uncertainty is not None:
        names.append("uncertainty.png")
    return {name.removesuffix(".png"): name for name in names}


def write_outputs(result: PipelineResult, folder: str | os.PathLike, *,
                  final: str | os.PathLike | None = None,
                  workers: FigureWorkers | None = None,
                  nominal_figures_done: bool = False) -> list[Path]:
    """Write the files of :func:`output_files` into ``folder`` (which must exist).

    Each file is written atomically. Inputs are named relative to ``final`` (the folder
    the files will end up in, default ``folder``; see :func:`input_path`). The figures
    are drawn by ``workers`` (default: one at a time, in this process), and waited for
    before returning; ``nominal_figures_done`` skips those :meth:`OutputFolder.start_figures`
    already handed to ``workers``. Returns the paths written, in the order of
    :data:`OUTPUT_FILES`.
    """
    from bikemodel.core.figures import FigureWorkers

    out = Path(folder)
    named = Path(final) if final is not None else out
    workers = workers if workers is not None else FigureWorkers(parallel=False)
    if result.uncertainty is not None:
        workers.submit(partial(pipeline_figures.uncertainty_figure, result.uncertainty,
                               title=result.definition.title),
                       out / "uncertainty.png", **FIGURE_SAVE)
    if not nominal_figures_done:
        for name, make in nominal_figures(result).items():
            workers.submit(make, out / name, **FIGURE_SAVE)
    if result.uncertainty is not None:
        with atomic_write(out / "uncertainty_samples.csv", newline="") as fh:
            result.uncertainty.samples_frame().to_csv(fh, index_label="sample",
                                                      float_format="%.12g")
    for comp in (result.fork, result.wheel):
        with atomic_write(out / f"{comp.spec.role}_modes.csv", newline="") as fh:
            comp.fit.table.to_csv(fh, index=False, float_format="%.10g")
    save_compliance(result.compliance, out / "compliance.json")
    raw = result.summary()
    summary = _relative_inputs(raw, named)
    summary["outputs"] = output_files(result)
    write_json(out / "summary.json", summary)
    report = format_report(result, figures=_figures_markdown(result), folder=named)
    with atomic_write(out / "report.md") as fh:
        fh.write(_relative_text(report, _input_folders(raw), named))
    workers.wait()
    return [out / name for name in output_files(result)]


def check_output_folder(out: Path, inputs: Sequence[Path] = ()) -> None:
    """Refuse an output folder that cannot be created or written (before any work).

    ``inputs`` are the files the run reads: a folder that holds one of them (or is one)
    is refused, since publishing a run replaces the whole folder.
    """
    if out.exists() and not out.is_dir():
        raise InputFileError(f"--out {out}: exists and is not a folder")
    parent = out.absolute().parent
    if not parent.is_dir():
        raise InputFileError(f"--out {out}: the parent folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputFileError(f"--out {out}: the parent folder {parent} is not writable")
    for name in OUTPUT_FILES:
        p = out / name
        if p.exists() and not p.is_file():
            raise InputFileError(f"--out {out}: {name} there is not a file; remove it or "
                                 "choose another folder")
    target = out.resolve()
    for path in inputs:
        src = Path(path).resolve()
        if src == target or target in src.parents:
            raise InputFileError(f"--out {out}: holds the input {path}; publishing a run "
                                 "replaces the whole folder, choose another")


# --- publishing a run: build beside DIR, then swap the folders in one step -------------
#
# A run is written into a hidden sibling ``.DIR.run-<pid>-<token>`` and swapped with DIR by
# one renameat2(RENAME_EXCHANGE) (Linux >= 3.15): at every instant DIR is either the
# previous complete run or the new one, whatever is killed when, and two runs into the
# same DIR each swap in a complete folder (the last one wins). The sibling then holds the
# previous run and is removed. Other files in DIR (not run outputs) are carried over into
# the new folder as hard links just before the swap. Where the exchange is not available DIR is first renamed
# aside (a moment with no DIR, never a mix). Siblings left by killed runs (their process
# is gone) are removed by the next run.

_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap the folders ``a`` and ``b`` atomically; False if the system cannot."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    rc = fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (38, 22, 95):  # ENOSYS, EINVAL (flag or file system), EOPNOTSUPP
        return False
    raise OSError(err, os.strerror(err), str(b))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_runs(out: Path) -> list[Path]:
    """Remove the hidden build folders of killed runs into ``out``; return them."""
    parent = out.absolute().parent
    removed = []
    with contextlib.suppress(OSError):
        for p in parent.glob(f".{out.name}.run-*"):
            try:
                pid = int(p.name.rsplit(".run-", 1)[1].split("-")[0])
            except (IndexError, ValueError):
                continue
            if pid != os.getpid() and not _alive(pid):
                shutil.rmtree(p, ignore_errors=True)
                removed.append(p)
    return removed


def _carry_over(out: Path, tmp: Path) -> None:
    """Hard-link the entries of ``out`` that are not run outputs into ``tmp``.

    Files of the user's own in DIR (notes, other results) survive the swap; hard links
    cost no copy and keep the files identical.
    """
    if not out.is_dir():
        return
    for entry in out.iterdir():
        if entry.name in OUTPUT_FILES or (tmp / entry.name).exists():
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.copytree(entry, tmp / entry.name, symlinks=True, copy_function=_link)
        else:
            _link(entry, tmp / entry.name)


def _link(src, dst) -> None:
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError:
        shutil.copy2(src, dst, follow_symlinks=False)


def _publish(tmp: Path, out: Path) -> None:
    """Make the finished folder ``tmp`` the folder ``out`` in one step."""
    _carry_over(out, tmp)
    try:
        os.rename(tmp, out)  # no previous run: plain rename (fails if out is a folder)
        return
    except OSError:
        if not out.is_dir():
            raise
    if _exchange(tmp, out):
        shutil.rmtree(tmp, ignore_errors=True)  # now the previous run
        return
    old = out.absolute().parent / f".{out.name}.run-{os.getpid()}-{secrets.token_hex(4)}-old"
    os.rename(out, old)
    os.rename(tmp, out)
    shutil.rmtree(old, ignore_errors=True)


class OutputFolder:
    """A run's output folder under construction: built beside DIR, published in one step.

    ``with OutputFolder(out) as folder: ... folder.write(result)`` builds the run in a
    hidden sibling of ``out`` and swaps it in (see the notes above :func:`_publish`);
    leaving the block by an exception (before or during :meth:`write`) kills the figure
    workers, removes the sibling and leaves ``out`` untouched. :meth:`start_figures`
    hands the figures that need no uncertainty step to worker processes
    (:class:`~bikemodel.core.figures.FigureWorkers`), so that they are drawn while the
    caller computes the intervals (the CLI passes it to
    :func:`~modalid.pipeline.run_pipeline` as ``on_nominal``).

    Parameters
    ----------
    out : path-like
        DIR.
    parallel : bool, optional
        Draw the figures in forked workers (default where that is safe, see
        :class:`~bikemodel.core.figures.FigureWorkers`); the files are the same either way.
    workers : FigureWorkers, optional
        Workers to draw with, e.g. started earlier so that their warm figure process is
        ready sooner (the CLI starts them first thing); default new ones, with a warm
        figure process (``warm=FIGURE_MODULES``). The folder ends them (``close`` after
        the figures, ``cancel`` on failure). ``parallel`` is then ignored.

    Raises
    ------
    InputFileError
        ``out`` cannot be written; nothing of this run is left behind.
    """

    def __init__(self, out: str | os.PathLike, *, parallel: bool | None = None,
                 workers: FigureWorkers | None = None):
        from bikemodel.core.figures import FigureWorkers

        self.out = Path(out)
        # a warm figure process from the start: it imports matplotlib (and what the
        # figures' records need) on an idle core while the chain runs
        self.workers = workers if workers is not None else FigureWorkers(
            parallel=parallel, max_workers=8, warm=FIGURE_MODULES)
        self._started: set[str] = set()
        self._nominal_started = False
        try:
            remove_stale_runs(self.out)
        except BaseException:
            self.workers.cancel()
            raise
        # Build next to DIR (same file system, so the swap is one rename); os.mkdir
        # honours the umask, unlike tempfile.mkdtemp's private 0o700 folder.
        self.build = (self.out.absolute().parent
                      / f".{self.out.name}.run-{os.getpid()}-{secrets.token_hex(4)}")
        try:
            os.mkdir(self.build)
        except OSError as exc:
            self.workers.cancel()
            raise InputFileError(f"--out {self.out}: cannot be written ({exc})") from None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is not None:
            self.abort()

    def start_component_figure(self, comp: ComponentResult) -> None:
        """Start drawing the fit figure of the fork or the wheel, as soon as it is
        identified (:func:`~modalid.pipeline.run_pipeline`'s ``on_identified``)."""
        from bikemodel.core.fileio import immediate_writes

        name = f"{comp.spec.role}_fit.png"
        with immediate_writes():
            self.workers.submit(partial(pipeline_figures.fit_figure, comp), self.build / name,
                                **FIGURE_SAVE)
        self._started.add(name)

    def start_figures(self, result: PipelineResult) -> None:
        """Start drawing the figures that do not depend on the uncertainty step (those
        :meth:`start_component_figure` has not started)."""
        from bikemodel.core.fileio import immediate_writes

        with immediate_writes():
            for name, make in nominal_figures(result).items():
                if name not in self._started:
                    self.workers.submit(make, self.build / name, **FIGURE_SAVE)
        self._nominal_started = True

    def write(self, result: PipelineResult) -> None:
        """Write every file of the run, wait for the figures, then publish the folder."""
        from bikemodel.core.fileio import immediate_writes

        try:
            if not self._nominal_started:
                self.start_figures(result)
            with immediate_writes():
                write_outputs(result, self.build, final=self.out, workers=self.workers,
                              nominal_figures_done=True)
            self.workers.close()
            _publish(self.build, self.out)
        except OSError as exc:  # the with-block's exit aborts the build
            raise InputFileError(f"--out {self.out}: cannot be written ({exc})") from None

    def abort(self) -> None:
        """Kill the figure workers and remove the build folder; ``out`` is untouched."""
        self.workers.cancel()
        shutil.rmtree(self.build, ignore_errors=True)


def write_output_folder(result: PipelineResult, out: str | os.PathLike, *,
                        parallel: bool | None = None) -> None:
    """Write a run's files into the folder ``out`` without ever leaving it half-written.

    ``out`` holds one complete run at every moment (the previous one until the new one
    is complete, see the notes above :func:`_publish`). ``parallel`` as
    :class:`OutputFolder`.

    Raises
    ------
    InputFileError
        ``out`` cannot be written; nothing of this run is left behind.
    """
    with OutputFolder(out, parallel=parallel) as folder:
        folder.write(result)
