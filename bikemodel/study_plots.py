"""Figures of a parametric study: correlation bars (Figures 19-21), effects, eigenvalue overview.

Every function takes ``ax=None`` (or ``fig=None`` for multi-panel figures) and
returns what it drew. Matplotlib is imported here only.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.container import BarContainer
from matplotlib.figure import Figure

from .core.figures import FigureWorkers
from .errors import ParameterError
from .study import INDEXES, StudyResult

__all__ = [
    "plot_correlations",
    "plot_effects",
    "plot_eigenvalue_overview",
    "plot_speeds_by_factor",
    "save_study_figures",
]

INDEX_LABELS = {
    "weave_speed": "weave speed",
    "capsize_speed": "capsize speed",
    "stable_range": "self-stability range",
    "stable_area": "self-stability area",
}

#: How figures typeset a factor's name.
FACTOR_SYMBOLS = {
    "rR": r"$r_R$", "rF": r"$r_F$", "mH": r"$m_H$", "xB": r"$x_B$", "zB": r"$z_B$",
    "w": r"$w$", "c": r"$c$", "lam": r"$\lambda$", "k_beta": r"$k_\beta$",
    "c_beta": r"$c_\beta$", "h_W": r"$h_W$",
}


def _label(name: str, label: str | None = None) -> str:
    key = label or name
    return FACTOR_SYMBOLS.get(key, FACTOR_SYMBOLS.get(name, key))


def plot_correlations(
    corr: pd.DataFrame,
    *,
    labels: Sequence[str] | None = None,
    ax: Axes | None = None,
    title: str = "",
) -> list[BarContainer]:
    """Grouped bar chart of correlation coefficients, one group per index (Figures 19-21).

    Parameters
    ----------
    corr : pandas.DataFrame
        :func:`bikemodel.study.correlation_table`: rows factors, columns indexes.
    labels : sequence of str, optional
        Display labels of the factors (default: the row names, typeset).
    ax : matplotlib.axes.Axes, optional
    title : str, optional

    Returns
    -------
    list of matplotlib.container.BarContainer
        One per factor, in row order.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 4.5))
    cols = [c for c in INDEXES if c in corr.columns]
    n_f = len(corr.index)
    if labels is None:
        labels = [_label(n) for n in corr.index]
    elif len(labels) != n_f:
        raise ParameterError(f"{len(labels)} labels for {n_f} factors")
    else:
        labels = [_label(n, lab) for n, lab in zip(corr.index, labels)]
    width = 0.8 / n_f
    x = np.arange(len(cols))
    cmap = plt.get_cmap("tab10" if n_f <= 10 else "tab20")
    bars = []
    for j, name in enumerate(corr.index):
        vals = corr.loc[name, cols].to_numpy(float)
        bars.append(ax.bar(x - 0.4 + (j + 0.5) * width, np.nan_to_num(vals), width,
                           label=labels[j], color=cmap(j % cmap.N), edgecolor="k",
                           linewidth=0.4))
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.set_xticks(x, [INDEX_LABELS.get(c, c) for c in cols])
    ax.set_ylim(-1.0, 1.0)
    ax.set_ylabel(r"correlation coefficient $\rho_{xy}$ [-]")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(ncol=min(n_f, 5), fontsize="small", loc="lower left")
    if title:
        ax.set_title(title)
    return bars


def plot_effects(
    effects: pd.DataFrame,
    index: str = "stable_range",
    *,
    top: int = 15,
    labels: dict[str, str] | None = None,
    ax: Axes | None = None,
    title: str = "",
) -> BarContainer:
    """Horizontal bars of the largest main and two-factor interaction effects of one index.

    Parameters
    ----------
    effects : pandas.DataFrame
        :func:`bikemodel.study.effects_table`.
    index : str
        One of :data:`bikemodel.study.INDEXES`.
    top : int, keyword-only
        Number of terms shown, by decreasing absolute effect.
    labels : dict, optional
        Display label per factor name.
    ax, title : optional

    Returns
    -------
    matplotlib.container.BarContainer
        Main effects in blue, interactions in orange; each bar is annotated with the
        term's share of the index's variance.
    """
    if index not in INDEXES:
        raise ParameterError(f"index must be one of {', '.join(INDEXES)}, not {index!r}")
    if not isinstance(top, int) or top < 1:
        raise ParameterError(f"top must be a positive integer, not {top!r}")
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 0.35 * min(top, len(effects)) + 1.2))
    eff = effects[(index, "effect")]
    share = effects[(index, "share")]
    order = eff.abs().sort_values(ascending=False).index[:top][::-1]
    labels = labels or {}

    def term_label(term: str) -> str:
        return r" $\times$ ".join(_label(n, labels.get(n)) for n in term.split(":"))

    colors = ["tab:orange" if ":" in t else "tab:blue" for t in order]
    bars = ax.barh(np.arange(len(order)), eff[order].to_numpy(), color=colors, edgecolor="k",
                   linewidth=0.4)
    ax.set_yticks(np.arange(len(order)), [term_label(t) for t in order])
    for k, t in enumerate(order):
        v = eff[t]
        ax.annotate(f"{100 * share[t]:.1f}%", (v, k), xytext=(3 if v >= 0 else -3, 0),
                    textcoords="offset points", va="center", ha="left" if v >= 0 else "right",
                    fontsize="x-small")
    ax.axvline(0.0, color="k", linewidth=0.8)
    unit = {"stable_area": "m/s$^2$"}.get(index, "m/s")
    ax.set_xlabel(f"effect on {INDEX_LABELS[index]}, low to high level [{unit}]")
    lim = 1.25 * float(eff[order].abs().max() or 1.0)
    ax.set_xlim(-lim, lim)
    ax.grid(axis="x", alpha=0.3)
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color="tab:blue", label="main effect"),
                       Patch(color="tab:orange", label="two-factor interaction")],
              fontsize="small", loc="lower right")
    ax.set_title(title or f"Effects on {INDEX_LABELS[index]} (share of variance)")
    return bars


def _factor_axis_label(factor, labels: dict[str, str] | None = None) -> tuple[str, float]:
    """Axis label with unit and the scale from SI to the shown unit (angles in degrees)."""
    from .study import unit_of

    name = _label(factor.name, (labels or {}).get(factor.name, factor.label))
    unit = unit_of(factor.name)
    if unit == "rad":
        return f"{name} [deg]", 180.0 / math.pi
    unit = {"kg m^2": "kg·m²", "N m/rad": "N·m/rad", "-": "-"}.get(unit, unit)
    return f"{name} [{unit}]", 1.0


def plot_speeds_by_factor(
    result: StudyResult,
    *,
    fig: Figure | None = None,
) -> tuple[Figure, np.ndarray]:
    """Weave and capsize speed of every run against the level of each factor.

    One panel per factor: at each of its levels, the weave speed ``v_w`` (blue)
    and capsize speed ``v_c`` (red) of every run at that level (dots, spread
    sideways so they do not hide each other), their means joined by lines, and
    the mean self-stable range between them shaded. A factor that matters moves
    the two lines apart or together; the panel title gives the mean range at the
    first and at the last level. This is the reader's view of
    the whole study that Figure 17's small multiples give only run by run.

    Parameters
    ----------
    result : StudyResult
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    (Figure, numpy.ndarray of Axes)
        The axes grid, shape ``(n_rows, n_cols)``; unused panels hidden.
    """
    defn = result.definition
    table = result.table
    factors = defn.factors
    n = len(factors)
    n_cols = min(4, n)
    n_rows = math.ceil(n / n_cols)
    if fig is None:
        fig = plt.figure(figsize=(3.3 * n_cols, 2.9 * n_rows + 1.0), layout="constrained")
    axes = fig.subplots(n_rows, n_cols, squeeze=False, sharey=True)
    vw = table["weave_speed"].to_numpy(float)
    vc = table["capsize_speed"].to_numpy(float)
    finite = np.concatenate([vw[np.isfinite(vw)], vc[np.isfinite(vc)]])
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    pad = 0.05 * (hi - lo or 1.0)
    rng = np.random.default_rng(0)  # the sideways spread only; fixed so figures repeat
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        f = factors[k]
        x = table[f.name].to_numpy(float)
        xlabel, scale = _factor_axis_label(f)
        means_w, means_c = [], []
        for j, level in enumerate(f.levels):
            at = np.isclose(x, level, rtol=1e-9, atol=1e-12)
            for vals, dx, colour in ((vw, -0.13, "tab:blue"), (vc, 0.13, "tab:red")):
                y = vals[at]
                y = y[np.isfinite(y)]
                ax.plot(j + dx + rng.uniform(-0.07, 0.07, y.size), y, "o", ms=2.5,
                        color=colour, alpha=0.3, mew=0)
            means_w.append(np.nanmean(vw[at]) if at.any() else np.nan)
            means_c.append(np.nanmean(vc[at]) if at.any() else np.nan)
        pos = np.arange(len(f.levels))
        ax.fill_between(pos, means_w, means_c, color="tab:green", alpha=0.15, lw=0)
        ax.plot(pos, means_w, "-s", color="tab:blue", lw=2, ms=5)
        ax.plot(pos, means_c, "-s", color="tab:red", lw=2, ms=5)
        ax.set_xticks(pos, [f"{lv * scale:.4g}" for lv in f.levels])
        ax.set_xlim(-0.5, len(f.levels) - 0.5)
        ax.set_xlabel(xlabel)
        first, last = means_c[0] - means_w[0], means_c[-1] - means_w[-1]
        ax.set_title(f"{_label(f.name, f.label)}: mean range {first:.2f} → {last:.2f} m/s",
                     fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
        if k % n_cols == 0:
            ax.set_ylabel("speed [m/s]")
    axes.flat[0].set_ylim(lo - pad, hi + pad)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig.legend(handles=[
        Line2D([], [], color="tab:blue", marker="s", lw=2, label="weave speed $v_w$ (mean)"),
        Line2D([], [], color="tab:red", marker="s", lw=2, label="capsize speed $v_c$ (mean)"),
        Line2D([], [], color="0.4", marker="o", ls="none", alpha=0.5, label="one run"),
        Patch(color="tab:green", alpha=0.3, label="mean self-stable range"),
    ], loc="outside lower center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle(_campaign_title(result, f"weave and capsize speeds of the {len(table)} runs "
                                         "by factor level"))
    return fig, axes


def _campaign_title(result: StudyResult, what: str) -> str:
    d = result.definition
    head = f"{d.name}: {what}"
    return head + (f"\n{d.description}" if d.description else "")


def _level_code(result: StudyResult, run: int) -> str:
    """The run's factor levels, e.g. ``x_B+ c- ...`` (index of the level for 3+ levels)."""
    row = result.table.iloc[run]
    parts = []
    for f in result.definition.factors:
        j = int(np.argmin(np.abs(np.asarray(f.levels) - float(row[f.name]))))
        mark = ("−" if j == 0 else "+") if len(f.levels) == 2 else str(j + 1)
        parts.append(f"{_label(f.name, f.label)}{mark}")
    return " ".join(parts)


def plot_eigenvalue_overview(
    result: StudyResult,
    *,
    runs: Sequence[int] | None = None,
    n_speeds: int = 201,
    ylim: tuple[float, float] = (-10.0, 6.0),
    fig: Figure | None = None,
) -> tuple[Figure, np.ndarray]:
    """Eigenvalue plots of chosen runs (Figure 17), each titled by its factor levels.

    Each panel draws the run's eigenvalues against speed in the look of
    :func:`bikemodel.plots.plot_eigenvalues` (real parts solid, imaginary parts
    dashed, one colour per mode, self-stable band shaded) and is titled with the
    run's self-stable range and its level of every factor (``+``/``−`` for the
    high/low level of a two-level factor, the level number otherwise). By default
    the four runs with the widest and the four with the narrowest range (a
    reader looks for what the extremes have in common); a red title marks a
    flagged run.

    Parameters
    ----------
    result : StudyResult
    runs : sequence of int, optional
        Runs to draw (default: the extremes, see above).
    n_speeds : int, keyword-only
        Speeds per panel (eigenvalues tracked over these speeds).
    ylim : (float, float), keyword-only
        Eigenvalue limits [1/s].
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    (Figure, numpy.ndarray of Axes)
        The axes grid, shape ``(n_rows, n_cols)``.
    """
    from .eigen import eigen_sweep
    from .plots import plot_eigenvalues
    from .stability import StabilityResult

    table = result.table
    if runs is None:
        order = table["stable_range"].sort_values(kind="stable").index.to_numpy()
        pick = np.concatenate([order[::-1][:4], order[:4][::-1]]) if len(order) > 8 else order
        runs_arr = np.array(list(dict.fromkeys(int(i) for i in pick)), dtype=int)
    else:
        runs_arr = np.asarray(runs, dtype=int)
    if runs_arr.size == 0 or runs_arr.min() < 0 or runs_arr.max() >= len(table):
        raise ParameterError(f"runs must be between 0 and {len(table) - 1}")
    if not isinstance(n_speeds, int) or n_speeds < 2:
        raise ParameterError(f"n_speeds must be an integer >= 2, not {n_speeds!r}")
    defn = result.definition
    v = np.linspace(0.0, defn.v_max, n_speeds)
    x = table[list(defn.factor_names)].to_numpy(float)
    n = runs_arr.size
    n_cols = min(4, n)
    n_rows = math.ceil(n / n_cols)
    if fig is None:
        fig = plt.figure(figsize=(3.6 * n_cols, 3.1 * n_rows + 1.0), layout="constrained")
    axes = fig.subplots(n_rows, n_cols, squeeze=False, sharex=True, sharey=True)
    flagged = (table["no_stable_range"] | table["wobble_unstable"]).to_numpy()
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        i = int(runs_arr[k])
        params, comp = defn.run_inputs(x[i])
        sweep = eigen_sweep(params, v, compliance=comp)
        row = table.iloc[i]
        vw, vc = float(row["weave_speed"]), float(row["capsize_speed"])
        band = StabilityResult(weave_speed=vw, capsize_speed=vc, stable_range=vc - vw,
                               stable_area=math.nan, wobble_speeds=(),
                               wobble_unstable_in_range=False, weave_formation_speed=math.nan,
                               v_min=0.0, v_max=defn.v_max, compliant=comp is not None)
        plot_eigenvalues(sweep, result=band, ax=ax, ylim=ylim, legend=False)
        for t in list(ax.texts):  # the speed marks: too many labels for a small panel
            t.remove()
        rng_txt = f"range {vc - vw:.2f} m/s" if vc > vw else "no self-stable range"
        words = _level_code(result, i).split()
        half = (len(words) + 1) // 2 if len(words) > 4 else len(words)
        code = " ".join(words[:half]) + ("\n" + " ".join(words[half:]) if words[half:] else "")
        ax.set_title(f"run {i}: {rng_txt}\n{code}", fontsize=8.5,
                     color="tab:red" if flagged[i] else "k")
        ax.set_xlabel("speed v [m/s]" if k // n_cols == n_rows - 1 or k + n_cols >= n else "")
        ax.set_ylabel("λ [1/s]" if k % n_cols == 0 else "")
        ax.tick_params(labelsize=8)
    from matplotlib.lines import Line2D

    from .plots import MODE_COLOURS, style_legend_handles

    names = [m for m in MODE_COLOURS if m != "wobble"]
    fig.legend(handles=[*(Line2D([], [], color=MODE_COLOURS[m], lw=2, label=m) for m in names),
                        *style_legend_handles()],
               loc="outside lower center", ncol=5, fontsize=9, frameon=False)
    what = ("eigenvalues of the runs with the widest and the narrowest self-stable range"
            if runs is None else "eigenvalues of selected runs")
    fig.suptitle(_campaign_title(result, what + " (shaded: self-stable; levels: + high, "
                                         "− low, or the level's number)"))
    return fig, axes


def save_study_figures(result: StudyResult, folder: str | os.PathLike, *,
                       overview: bool = True, dpi: int = 120,
                       progress: Callable[[str], None] | None = None,
                       parallel: bool | None = None,
                       workers: FigureWorkers | None = None) -> dict[str, Path]:
    """Write the study's figures as PNG into ``folder``, atomically, and close them.

    Files, each titled with the study's name: ``<name>_correlation.png``
    (:func:`plot_correlations`), ``<name>_effects_range.png`` and
    ``<name>_effects_area.png`` (:func:`plot_effects`), ``<name>_speeds.png``
    (:func:`plot_speeds_by_factor`) and, with ``overview``,
    ``<name>_eigenvalues.png`` (:func:`plot_eigenvalue_overview` of the extreme runs).

    Parameters
    ----------
    progress : callable, optional
        Called with the file name before each figure is drawn (the command prints
        it, so a user sees what the seconds are spent on).
    parallel : bool, optional
        Draw in forked worker processes (:class:`~bikemodel.core.figures.FigureWorkers`;
        default where that is safe); the files are the same either way.
    workers : FigureWorkers, optional
        Hand the figures to these workers instead and return at once: the caller waits
        (``workers.wait()``) before using the files.

    Returns
    -------
    dict
        ``"figure_correlation"``, ``"figure_effects_range"``, ... -> path.
    """
    from .study import correlation_table, effects_table

    folder = Path(folder)
    name = result.definition.name
    labels = [f.label for f in result.definition.factors]
    label_map = {f.name: f.label for f in result.definition.factors}
    corr, eff = correlation_table(result), effects_table(result)

    def correlation() -> Figure:
        fig, ax = plt.subplots(figsize=(9, 4.5), layout="constrained")
        plot_correlations(corr, labels=labels, ax=ax,
                          title=f"{name}: correlation of the stability indexes with the factors")
        return fig

    def effects(idx: str) -> Figure:
        fig, ax = plt.subplots(figsize=(7, 6), layout="constrained")
        plot_effects(eff, idx, labels=label_map, ax=ax,
                     title=f"{name}: effects on the {INDEX_LABELS[idx]} (share of variance)")
        return fig

    makers: dict[str, Callable[[], Figure]] = {
        "correlation": correlation,
        "effects_range": lambda: effects("stable_range"),
        "effects_area": lambda: effects("stable_area"),
        "speeds": lambda: plot_speeds_by_factor(result)[0],
    }
    if overview:
        makers["eigenvalues"] = lambda: plot_eigenvalue_overview(result)[0]
    out: dict[str, Path] = {}
    # drawn by forked workers where that is safe (bikemodel.core.figures.FigureWorkers),
    # else one after the other: the same files either way
    own = workers is None
    pool = FigureWorkers(parallel=parallel) if own else workers
    try:
        for kind, make in makers.items():
            if progress is not None:
                progress(f"{name}_{kind}.png")
            out[f"figure_{kind}"] = folder / f"{name}_{kind}.png"
            pool.submit(make, out[f"figure_{kind}"], dpi=dpi)
        if own:
            pool.wait()
    except BaseException:
        if own:
            pool.cancel()
        raise
    return out
