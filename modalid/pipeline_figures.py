"""The figures of ``modalid pipeline``: what each shows, and how each is made.

:func:`nominal_figures` gives the four figures that need no uncertainty step as
file name -> figure maker; the uncertainty step adds ``uncertainty.png``
(:func:`uncertainty_figure`). Every maker is a :func:`functools.partial` of a
module-level function, so that a warm figure process
(:class:`bikemodel.core.figures.FigureWorkers` with ``warm=FIGURE_MODULES``) can be sent
it pickled; each imports its plotting module when called, so that a process that only
builds the makers never imports matplotlib. This module itself imports only numpy.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .pipeline_results import ComponentResult, PipelineResult

__all__ = ["FIGURE_DPI", "FIGURE_MODULES", "FIGURE_SAVE", "fit_figure", "nominal_figures",
           "uncertainty_figure"]

def _fit_right_column(ax) -> None:
    """Narrow ``ax`` so that the legend and the table right of it fit in the figure.

    The fixed margins suit the bundled tests; a test's own labels (reference names, a
    mode's name) can be longer. Only those two artists are measured, not the whole
    figure, as a layout engine would.
    """
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    side = [t for t in ax.texts if t.get_transform() == ax.transAxes
            and t.get_position()[0] >= 1.0]
    if ax.get_legend() is not None:
        side.append(ax.get_legend())
    need = max((a.get_window_extent(renderer).width for a in side), default=0.0) / fig.dpi
    pos = ax.get_position()
    # the column starts 2 % of the axes' width right of them and must end 0.15 in short
    # of the figure's edge: x1 + 0.02 (x1 - x0) + need <= 1 - 0.15 in
    right = (1.0 - (need + 0.15) / fig.get_figwidth() + 0.02 * pos.x0) / 1.02
    if right < pos.x1:
        ax.set_position([pos.x0, pos.y0, max(right, pos.x0 + 0.4) - pos.x0, pos.height])


def fit_figure(comp: ComponentResult):
    """Indicator with the chosen mode marked, its circle fit and its shape in two views."""
    import matplotlib.pyplot as plt

    from . import plots

    # Fixed margins, not a layout engine, which draws the figure twice more to measure it:
    # the indicator's table and legend need ~2.5 in on its right, the colour bar ~1 in.
    fig = plt.figure(figsize=(13, 8))
    ax = fig.add_subplot(fig.add_gridspec(1, 1, left=0.07, right=0.80, top=0.955,
                                          bottom=0.595)[0])
    grid = fig.add_gridspec(1, 3, left=0.07, right=0.965, top=0.48, bottom=0.065,
                            wspace=0.36)
    plots.plot_indicator(comp.fit, ax=ax)
    sel = comp.spec.selector
    if sel.band_hz is not None:
        ax.axvspan(*sel.band_hz, color="C2", alpha=0.12,
                   label=f"{comp.spec.mode_name} mode band")
    else:
        ax.axvline(sel.near_hz, color="C2", ls=":", label=f"{comp.spec.mode_name} mode\n"
                   f"expected near {sel.near_hz:g} Hz")
    ax.legend(loc="lower left", bbox_to_anchor=(1.02, 0.0), fontsize=8, frameon=False)
    _fit_right_column(ax)
    title = (f"{comp.test_name}: mode indicator; mode {comp.selected + 1} is the "
             f"{comp.spec.mode_name} mode ({sel.describe()})")
    pos = ax.get_position()
    title = textwrap.fill(title, width=max(int(pos.width * fig.get_figwidth() * 72.0
                                               / (0.56 * 10)), 40))
    extra = title.count("\n") * 0.17 / fig.get_figheight()   # each further 10-pt line
    if extra:
        ax.set_position([pos.x0, pos.y0, pos.width, pos.height - extra])
    ax.set_title(title, fontsize=10)
    circle = next((c for c in comp.fit.circles if c.mode == comp.selected + 1), None)
    if circle is not None:
        plots.plot_circle(circle, ax=fig.add_subplot(grid[0, 0]))
    else:  # peak picking: no circle; the indicator around the mode instead
        zoom = fig.add_subplot(grid[0, 0])
        plots.plot_indicator(comp.fit, ax=zoom, table=False)
        half = max(10 * comp.damping_ratio * comp.frequency_hz, 1.0)
        zoom.set_xlim(comp.frequency_hz - half, comp.frequency_hz + half)
        zoom.get_legend().remove()
        zoom.set_title(f"mode {comp.selected + 1} ({comp.fit.method}): "
                       f"{comp.frequency_hz:.4g} Hz", fontsize=9)
    frf = comp.frf
    if frf.points and np.all(np.isfinite(frf.output_coordinates)):
        views = (fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[0, 2]))
        plots.plot_shape_views(comp.fit, comp.selected + 1, points=frf.points,
                               output_points=frf.output_points, edges=frf.edges, axes=views)
        for a in views:
            a.set_title(f"mode {comp.selected + 1} shape, {a.get_title()}", fontsize=9)
    return fig


FIGURE_DPI = 110

#: How the figures are saved: at FIGURE_DPI, PNG at zlib level 1 (the default, 6, costs
#: ~0.05 s more a figure for files ~10 % smaller).
FIGURE_SAVE = {"dpi": FIGURE_DPI, "pil_kwargs": {"compress_level": 1}}

#: What the figure makers need imported: the warm figure process imports these ahead.
FIGURE_MODULES = ("pandas", "matplotlib.pyplot", "modalid.plots", "bikemodel.plots",
                  "modalid.uncertainty_plots", "modalid.pipeline_results",
                  "modalid.pipeline_figures")


def eigenvalue_figure(*args, **kwargs):
    """:func:`bikemodel.plots.eigenvalue_figure`, imported when called."""
    from bikemodel.plots import eigenvalue_figure

    return eigenvalue_figure(*args, **kwargs)


def mode_shapes_figure(*args, **kwargs):
    """:func:`bikemodel.plots.plot_mode_shapes`, imported when called."""
    from bikemodel.plots import plot_mode_shapes

    return plot_mode_shapes(*args, **kwargs)


def uncertainty_figure(*args, **kwargs):
    """:func:`modalid.uncertainty_plots.uncertainty_figure`, imported when called."""
    from .uncertainty_plots import uncertainty_figure

    return uncertainty_figure(*args, **kwargs)


def nominal_figures(result: PipelineResult) -> dict[str, Callable[[], Any]]:
    """The figures of a run that need no uncertainty step: file name -> figure maker."""
    c = result.compliance
    title = (f"{result.definition.title}\nk_β = {c.k_beta:.0f} N·m/rad, "
             f"c_β = {c.c_beta:.1f} N·m·s/rad, h_W = {c.h_W:.3f} m (identified)")
    # partials of module-level functions, so that a warm figure process can be sent them
    return {
        "fork_fit.png": partial(fit_figure, result.fork),
        "wheel_fit.png": partial(fit_figure, result.wheel),
        "eigenvalues.png": partial(eigenvalue_figure, result.sweep, result=result.stability,
                                   title=title),
        "mode_shapes.png": partial(mode_shapes_figure, result.sweep,
                                   result.definition.modes_speed),
    }
