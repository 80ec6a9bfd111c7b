"""Figure of a Sobol study beside the paper's correlation bars.

One row per stability index: on the left the Pearson correlation coefficients of a
two-level factorial campaign (the paper's Figures 19-21, e.g. the rigid or assembly
campaign of :mod:`bikemodel.study`), on the right the Sobol first-order (``S1``) and
total (``ST``) indices with their bootstrap confidence intervals, factors in the same
order. Matplotlib is imported here only.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .core.figures import save_figure
from .sensitivity import SobolResult
from .study_plots import FACTOR_SYMBOLS

__all__ = ["plot_sobol", "save_sobol_figure"]

_INDEX_LABELS = {
    "weave_speed": "weave speed $v_w$",
    "capsize_speed": "capsize speed $v_c$",
    "stable_range": "self-stability range",
    "stable_area": "self-stability area",
}


def plot_sobol(
    result: SobolResult,
    correlation: pd.DataFrame | None = None,
    *,
    correlation_title: str = "factorial campaign (Pearson)",
    fig: Figure | None = None,
) -> tuple[Figure, np.ndarray]:
    """Sobol indices of each output, beside the correlation bars of a factorial study.

    Parameters
    ----------
    result : SobolResult
    correlation : pandas.DataFrame, optional
        :func:`bikemodel.study.correlation_table` of a factorial campaign: rows
        factors, columns the indexes. Factors absent from it (not in that campaign)
        show no bar. ``None``: only the Sobol panels.
    correlation_title : str, keyword-only
        Title of the correlation column.
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    (Figure, ndarray of Axes)
        Axes of shape ``(n_outputs, 2)`` (or ``(n_outputs, 1)`` without correlation).
    """
    outputs = list(result.study.outputs)
    names = list(result.study.factor_names)
    ticks = [FACTOR_SYMBOLS.get(n, n) for n in names]
    n_col = 2 if correlation is not None else 1
    if fig is None:
        fig = plt.figure(figsize=(5.5 * n_col + 1, 2.6 * len(outputs)))
    axes = np.atleast_2d(fig.subplots(len(outputs), n_col, sharex=True, squeeze=False))
    x = np.arange(len(names))
    for r, out in enumerate(outputs):
        ax = axes[r, -1]
        t = result.indices[out]
        for dx, stat, color in ((-0.2, "S1", "tab:blue"), (0.2, "ST", "tab:orange")):
            ax.bar(x + dx, t[stat].to_numpy(), 0.4, yerr=t[f"{stat}_conf"].to_numpy(),
                   color=color, edgecolor="k", linewidth=0.4, capsize=2,
                   label={"S1": "first order $S_1$", "ST": "total $S_T$"}[stat])
        ax.axhline(0, color="k", linewidth=0.6)
        ax.set_ylim(-0.05, 1.0)
        ax.set_ylabel(f"{_INDEX_LABELS[out]}\nSobol index [-]", fontsize="small")
        ax.grid(axis="y", alpha=0.3)
        if r == 0:
            n_des = len(result.runs)
            ax.set_title(f"Sobol indices, N = {result.study.n_base} ({n_des} designs), "
                         f"{100 * result.study.conf_level:.0f} % bootstrap CI",
                         fontsize="medium")
            ax.legend(fontsize="small", loc="upper right")
        if correlation is not None:
            axc = axes[r, 0]
            rho = np.array([correlation.loc[n, out] if n in correlation.index else np.nan
                            for n in names], dtype=float)
            colors = ["tab:green" if v >= 0 else "tab:red" for v in np.nan_to_num(rho)]
            axc.bar(x, np.nan_to_num(rho), 0.6, color=colors, edgecolor="k", linewidth=0.4)
            for j in np.flatnonzero(np.isnan(rho)):
                axc.text(x[j], 0.02, "n/a", ha="center", va="bottom", fontsize="x-small",
                         rotation=90)
            axc.axhline(0, color="k", linewidth=0.6)
            axc.set_ylim(-1, 1)
            axc.set_ylabel(f"{_INDEX_LABELS[out]}\n" + r"$\rho_{xy}$ [-]", fontsize="small")
            axc.grid(axis="y", alpha=0.3)
            if r == 0:
                axc.set_title(correlation_title, fontsize="medium")
    for ax in axes[-1]:
        ax.set_xticks(x, ticks)
    fig.tight_layout()
    return fig, axes


def save_sobol_figure(result: SobolResult, folder: str | os.PathLike,
                      correlation: pd.DataFrame | None = None, *,
                      correlation_title: str = "factorial campaign (Pearson)",
                      dpi: int = 120) -> Path:
    """Write :func:`plot_sobol` as ``<name>.png`` into ``folder`` (atomically)."""
    fig, _ = plot_sobol(result, correlation, correlation_title=correlation_title)
    return save_figure(fig, Path(folder) / f"{result.study.name}.png", dpi=dpi)
