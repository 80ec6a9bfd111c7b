"""The figure of the pipeline's uncertainty: sample distributions, intervals and budget.

Imports matplotlib; :mod:`modalid.pipeline_report` calls it after choosing a backend.
"""

from __future__ import annotations

import textwrap

import numpy as np

from .pipeline_uncertainty import SYMBOLS, UncertaintyResult, format_interval

__all__ = ["HISTOGRAM_KEYS", "plot_budget", "plot_samples", "uncertainty_figure"]

#: The quantities shown as histograms, in panel order.
HISTOGRAM_KEYS = ("f_fork_lateral", "f_wheel_diametric", "k_beta", "h_W", "weave_speed",
                  "capsize_speed", "stable_range")


def plot_samples(result: UncertaintyResult, key: str, *, ax=None):
    """Histogram of one quantity's samples about its nominal value, with the 95 % interval.

    The x axis is the deviation from the nominal value (in the quantity's unit), so that
    small spreads of large values stay legible.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    ax = ax if ax is not None else plt.figure().add_subplot()
    iv = result.intervals[key]
    x = np.asarray(result.samples[key], dtype=float)
    x = x[np.isfinite(x)] - iv.value
    # deviations in a power of ten of the unit that keeps the ticks short
    span = max(float(np.max(np.abs(x))) if x.size else 0.0, iv.half_width, 1e-300)
    power = 0 if span >= 0.01 else 3 * int(np.floor(np.log10(span) / 3))
    scale = 10.0**power
    # one filled outline, not a patch per bin: the same picture, a fraction of the drawing
    ax.hist(x / scale, bins=max(10, min(40, x.size // 6)), color="C0", alpha=0.8,
            histtype="stepfilled", label=f"{x.size} samples", zorder=2)
    ax.axvspan((iv.low - iv.value) / scale, (iv.high - iv.value) / scale, color="C1",
               alpha=0.2, label="95 % interval", zorder=1)
    ax.axvline(0.0, color="k", lw=1.2, label="nominal", zorder=3)
    unit = iv.unit if power == 0 else f"10$^{{{power}}}$ {iv.unit}"
    ax.set_xlabel(f"{iv.label} − {iv.value:.8g} [{unit}]", fontsize=8)
    ax.set_ylabel("samples", fontsize=8)
    ax.set_title(format_interval(iv.value, iv.half_width, iv.unit), fontsize=9)
    ax.tick_params(labelsize=7)
    return ax


def plot_budget(result: UncertaintyResult, *, outputs=("weave_speed", "capsize_speed"),
                ax=None):
    """Horizontal bars: each input's share of the variance of ``v_w`` and ``v_c``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    ax = ax if ax is not None else plt.figure().add_subplot()
    outputs = [o for o in outputs if o in result.budgets]
    inputs = [i for i in result.inputs
              if any(b.share > 0.001 for o in outputs for b in result.budgets[o].lines
                     if b.input == i.key)]
    y = np.arange(len(inputs))
    height = 0.8 / max(len(outputs), 1)
    for j, out in enumerate(outputs):
        share = {b.input: b.share for b in result.budgets[out].lines}
        ratio = result.budgets[out].ratio
        ax.barh(y + (j - (len(outputs) - 1) / 2) * height,
                [100 * share.get(i.key, 0.0) for i in inputs], height=height,
                color=f"C{j + 2}",
                label=f"var({SYMBOLS[out]}); first-order sum = "
                      f"{100 * ratio:.0f} % of sampled")
    ax.set_yticks(y, [textwrap.fill(i.label, 18) for i in inputs], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 105)
    ax.set_xlabel("share of the variance [%]", fontsize=8)
    ax.set_title("variance budget (first order)", fontsize=9)
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.22), frameon=False)
    ax.tick_params(labelsize=7)
    return ax


def uncertainty_figure(result: UncertaintyResult, *, title: str | None = None):
    """Histograms of the main quantities (:data:`HISTOGRAM_KEYS`) and the variance budget.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    keys = [k for k in HISTOGRAM_KEYS if k in result.intervals]
    fig, axes = plt.subplots(2, 4, figsize=(14, 7))
    flat = list(axes.ravel())
    for ax, key in zip(flat, keys, strict=False):
        plot_samples(result, key, ax=ax)
    flat[0].legend(fontsize=6, loc="upper left")
    budget_ax = flat[len(keys)] if len(keys) < len(flat) else None
    for ax in flat[len(keys) + 1:]:
        ax.set_visible(False)
    if budget_ax is not None and result.budgets:
        plot_budget(result, ax=budget_ax)
    head = (f"95 % intervals from {result.resamples} joint samples "
            f"(bootstrap over hits, static-test and tolerance draws), seed {result.seed}")
    fig.suptitle(head if title is None else f"{title}\n{head}", fontsize=10)
    # Fixed margins instead of tight_layout (0.4 s of a ~1 s figure): every label here
    # has a bounded size (fonts 7-9, the budget's input names wrapped at 18 characters).
    fig.subplots_adjust(left=0.045, right=0.99, bottom=0.14,
                        top=0.87 if title is not None else 0.9, wspace=0.42, hspace=0.42)
    return fig
