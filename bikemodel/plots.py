"""Figures of the bicycle's eigen analysis (the look of Doria et al., Figures 13-16).

Only this module (and the study plots) import matplotlib. Every function takes
``ax=None`` (or a figure) and returns what it drew.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .damping import DampingStudy
from .eigen import EigenSweep
from .stability import StabilityResult

__all__ = [
    "IMAG_STYLE",
    "MODE_COLOURS",
    "REAL_STYLE",
    "damping_figure",
    "eigenvalue_figure",
    "plot_eigenvalues",
    "plot_mode_shapes",
    "plot_wobble",
    "style_legend_handles",
]

#: Colour of each mode in every figure.
MODE_COLOURS = {
    "weave": "tab:blue",
    "capsize": "tab:red",
    "castering": "tab:green",
    "wobble": "tab:purple",
}

#: Line style of the real and the imaginary parts of the eigenvalues in every figure:
#: lines (not markers), so that they stay distinct however fine the speed grid.
REAL_STYLE = {"ls": "-", "lw": 1.8}
IMAG_STYLE = {"ls": "--", "lw": 1.4}

_BAND = {"color": "0.88", "zorder": 0, "lw": 0}


def _shade_stable(ax: Axes, result: StabilityResult | None, *, label: bool = True) -> None:
    if result is None or not (result.stable_range > 0):
        return
    ax.axvspan(result.weave_speed, result.capsize_speed, **_BAND,
               label=(f"self-stable {result.weave_speed:.3f}-{result.capsize_speed:.3f} m/s"
                      if label else None))


def _mark_speed(ax: Axes, speed: float, text: str, *, colour: str = "0.35") -> None:
    """A vertical line at ``speed`` with ``text`` written up along it, inside the top."""
    if not math.isfinite(speed):
        return
    lo, hi = ax.get_xlim()
    if not lo <= speed <= hi:
        return
    ax.axvline(speed, color=colour, lw=0.9, ls=":")
    ax.annotate(text, (speed, 1.0), xycoords=ax.get_xaxis_transform(), xytext=(-3, -4),
                textcoords="offset points", rotation=90, ha="right", va="top",
                fontsize=9, color=colour,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})


def _positive(x: np.ndarray) -> np.ndarray:
    """``x`` where it is positive, ``nan`` elsewhere (the +Im half of each conjugate pair)."""
    return np.where(x > 1e-9, x, np.nan)


def style_legend_handles() -> list[Line2D]:
    """Legend entries for the two line styles: real part (solid), imaginary part (dashed)."""
    return [Line2D([], [], color="k", **REAL_STYLE, label="real part"),
            Line2D([], [], color="k", **IMAG_STYLE, label="imaginary part")]


def plot_eigenvalues(
    sweep: EigenSweep,
    *,
    result: StabilityResult | None = None,
    ax: Axes | None = None,
    ylim: tuple[float, float] | None = (-10.0, 10.0),
    include_wobble: bool = False,
    legend: bool = True,
) -> Axes:
    """Real parts (solid) and imaginary parts (dashed) of the eigenvalues against speed.

    One colour per mode (:data:`MODE_COLOURS`); the legend names the modes and the
    two line styles. Only the positive imaginary part of each conjugate pair is drawn.

    Parameters
    ----------
    sweep : EigenSweep
        Tracked, labelled eigenvalues.
    result : StabilityResult, optional
        When given, the self-stable band ``[v_w, v_c]`` is shaded and both speeds
        are marked.
    ax : matplotlib Axes, optional
        Where to draw; a new figure is made if omitted.
    ylim : (float, float) or None
        Limits of the vertical axis [1/s]; ``None`` to fit all roots.
    include_wobble : bool
        Draw the wobble roots here too (their imaginary part, ~70 rad/s, is far
        above the others; :func:`eigenvalue_figure` shows it in its own panels).
    legend : bool
        Draw the legend (to the right of the axes).

    Returns
    -------
    Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(8.5, 5))
    v = sweep.speeds
    ax.set_xlim(v[0], v[-1])
    _shade_stable(ax, result)
    handles: dict[str, Line2D] = {}
    for j, name in enumerate(sweep.labels):
        if name == "wobble" and not include_wobble:
            continue
        lam = sweep.eigenvalues[:, j]
        colour = MODE_COLOURS.get(name, "k")
        (line,) = ax.plot(v, lam.real, color=colour, **REAL_STYLE,
                          label=name if name not in handles else "_nolegend_")
        handles.setdefault(name, line)
        ax.plot(v, _positive(lam.imag), color=colour, **IMAG_STYLE, label="_nolegend_")
    ax.axhline(0.0, color="k", lw=0.7)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if result is not None:
        _mark_speed(ax, result.weave_speed, f"$v_w$ = {result.weave_speed:.3f} m/s")
        _mark_speed(ax, result.capsize_speed, f"$v_c$ = {result.capsize_speed:.3f} m/s")
    ax.set_xlabel("speed v [m/s]")
    ax.set_ylabel(r"eigenvalue $\lambda$ [1/s]")
    ax.grid(True, alpha=0.25)
    if legend:
        band = [p for p in ax.patches if not p.get_label().startswith("_")]
        ax.legend(handles=[*handles.values(), *style_legend_handles(), *band],
                  loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
    return ax


def _wobble_root(sweep: EigenSweep) -> np.ndarray:
    lam = sweep.mode("wobble")
    return lam[np.arange(lam.shape[0]), lam.imag.argmax(axis=1)]


def plot_wobble(
    sweep: EigenSweep,
    *,
    result: StabilityResult | None = None,
    axes: tuple[Axes, Axes] | None = None,
) -> tuple[Axes, Axes]:
    """Wobble real part [1/s] (solid) and frequency [Hz] (dashed), in two panels.

    Separate axes, not twin axes: a frequency curve drawn over a real-part scale
    reads as a change of stability where there is none.

    Parameters
    ----------
    sweep : EigenSweep
        A compliant sweep (with ``wobble`` roots).
    result : StabilityResult, optional
        Shades the self-stable band and marks every speed where the wobble changes
        stability (``result.wobble_speeds``).
    axes : (Axes, Axes), optional
        Real-part and frequency axes; default a new figure.

    Returns
    -------
    (Axes, Axes)
        The real-part axes and the frequency axes.
    """
    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(8.5, 4.5), sharex=True)
    re_ax, f_ax = axes
    lam = _wobble_root(sweep)
    colour = MODE_COLOURS["wobble"]
    v = sweep.speeds
    for ax in (re_ax, f_ax):
        ax.set_xlim(v[0], v[-1])
        _shade_stable(ax, result, label=False)
        ax.grid(True, alpha=0.25)
    re_ax.plot(v, lam.real, color=colour, **REAL_STYLE, label="wobble, real part")
    re_ax.axhline(0.0, color="k", lw=0.7)
    re_ax.set_ylabel("wobble Re λ\n[1/s]")
    f_ax.plot(v, lam.imag / (2 * np.pi), color=colour, **IMAG_STYLE,
              label="wobble, Im λ / 2π")
    f_ax.set_ylabel("wobble frequency\n[Hz]")
    f_ax.set_xlabel("speed v [m/s]")
    if result is not None:
        for x in result.wobble_speeds:
            _mark_speed(re_ax, x, f"{x:.3f} m/s", colour=colour)
    for ax in (re_ax, f_ax):
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
    return re_ax, f_ax


def eigenvalue_figure(
    sweep: EigenSweep,
    *,
    result: StabilityResult | None = None,
    title: str | None = None,
    ylim: tuple[float, float] | None = (-10.0, 10.0),
) -> Figure:
    """The eigenvalue plot of Figures 13, 14 and 16, with wobble panels when compliant.

    The same figure is drawn by ``modalid pipeline``, ``bikemodel stability --plot``
    and the notebook: real parts solid, imaginary parts dashed, one colour per mode,
    the self-stable band shaded and ``v_w``, ``v_c`` marked; with compliance, the
    wobble's real part and frequency in two further panels.

    Returns
    -------
    Figure
        One axes (rigid) or three (compliant: eigenvalues, wobble real part,
        wobble frequency), sharing the speed axis.
    """
    from .core.figures import inch_margins

    compliant = "wobble" in sweep.labels
    if compliant:
        fig, (top, mid, bottom) = plt.subplots(
            3, 1, figsize=(9, 8), sharex=True, gridspec_kw={"height_ratios": [3.2, 1, 1]})
    else:
        fig, top = plt.subplots(figsize=(9, 5.2))
    # fixed margins (a layout engine costs two more draws): two-line labels on the left,
    # the legends (at most ~2.5 in wide) on the right, the title's lines on top
    lines = title.count("\n") + 1 if title else 0
    fig.subplots_adjust(hspace=0.12, **inch_margins(fig, left=0.95, right=2.55,
                                                     top=0.3 + 0.23 * lines, bottom=0.55))
    plot_eigenvalues(sweep, result=result, ax=top, ylim=ylim)
    if compliant:
        top.set_xlabel("")
        mid.set_xlabel("")
        plot_wobble(sweep, result=result, axes=(mid, bottom))
    if title:
        fig.suptitle(title)
    return fig


def _vector_frame(ax: Axes, rim: float = 1.15) -> None:
    """Draw the frame of a vector diagram on plain axes: circles of amplitude 0.5 and 1
    (labelled), a rim, and spokes every 45 degrees (labelled), as a polar plot shows them.

    Plain axes without ticks, not a :class:`~matplotlib.projections.polar.PolarAxes`,
    which costs twice as much to draw (its theta and r axes are full tick machinery).
    Arrows then go to ``(amp cos(phase), amp sin(phase))`` in data coordinates.
    """
    t = np.linspace(0.0, 2 * np.pi, 181)
    grid = {"color": "0.72", "lw": 0.8, "zorder": 0}
    for r in (0.5, 1.0):
        ax.plot(r * np.cos(t), r * np.sin(t), **grid)
        a = np.radians(112.5)
        ax.text(r * np.cos(a), r * np.sin(a), f"{r:g}", fontsize=8, ha="center",
                va="center", bbox={"fc": "white", "ec": "none", "pad": 0.5})
    ax.plot(rim * np.cos(t), rim * np.sin(t), color="k", lw=1.0, zorder=0)
    for deg in range(0, 360, 45):
        a = np.radians(deg)
        ax.plot([0, rim * np.cos(a)], [0, rim * np.sin(a)], **grid)
        ax.text(1.33 * np.cos(a), 1.3 * np.sin(a), f"{deg}°", fontsize=8, ha="center",
                va="center")
    ax.set_aspect("equal")
    ax.set_xlim(-1.5, 1.5)
    ax.set_ylim(-1.42, 1.42)
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)


def plot_mode_shapes(
    sweep: EigenSweep, speed: float, *, fig: Figure | None = None
) -> Figure:
    """Vector diagrams of each mode at one speed (the look of Figure 15).

    For every eigenvalue with non-negative imaginary part, a polar diagram shows
    one arrow per coordinate (lean phi, steer delta and, with compliance, beta):
    its length is the amplitude relative to the largest coordinate of the mode and
    its angle the phase relative to that coordinate. A legend names the
    coordinates by colour, and each diagram lists amplitude and phase underneath,
    so no label is drawn where arrows can crowd it.

    Parameters
    ----------
    sweep : EigenSweep
        Tracked, labelled eigen analysis.
    speed : float
        Speed [m/s]; the nearest speed of the sweep is used.
    fig : Figure, optional
        Figure to draw in.

    Returns
    -------
    Figure
    """
    from .core.figures import inch_margins

    i = int(np.argmin(np.abs(sweep.speeds - speed)))
    n = len(sweep.coordinates)
    cols = [j for j in range(len(sweep.labels)) if sweep.eigenvalues[i, j].imag >= -1e-12]
    # keep one root of each conjugate pair (the first column of a pair in the sweep order)
    keep: list[int] = []
    for j in cols:
        lam = sweep.eigenvalues[i, j]
        if any(abs(lam - sweep.eigenvalues[i, k].conjugate()) < 1e-9 and abs(lam.imag) > 1e-9
               for k in keep):
            continue
        keep.append(j)
    n_cols = 2 if len(keep) == 4 else min(len(keep), 3)
    n_rows = math.ceil(len(keep) / n_cols)
    own = fig is None
    if fig is None:
        fig = plt.figure(figsize=(3.6 * n_cols + 1.9, 3.9 * n_rows + 0.6))
    coord_names = {"phi": r"lean $\varphi$", "delta": r"steer $\delta$",
                   "beta": r"compliance $\beta$"}
    coord_short = {"phi": r"$\varphi$", "delta": r"$\delta$", "beta": r"$\beta$"}
    coord_colours = ("tab:blue", "tab:orange", "tab:green")
    for k, j in enumerate(keep):
        ax = fig.add_subplot(n_rows, n_cols, k + 1)
        _vector_frame(ax)
        vec = sweep.eigenvectors[i, :n, j]
        ref = vec[np.abs(vec).argmax()]
        rel = vec / ref
        rows = []
        for c in range(n):
            amp, ph = float(np.abs(rel[c])), float(np.angle(rel[c]))
            name = coord_short[sweep.coordinates[c]]
            if amp < 0.005:  # no arrow and no phase for a coordinate that does not move
                rows.append(f"{name} 0")
                continue
            ax.annotate("", xy=(amp * np.cos(ph), amp * np.sin(ph)), xytext=(0, 0),
                        arrowprops={"arrowstyle": "-|>", "color": coord_colours[c], "lw": 2,
                                    "shrinkA": 0, "shrinkB": 0})
            rows.append(f"{name} {amp:.2f} ∠{np.degrees(ph):+.0f}°")
        lam = sweep.eigenvalues[i, j]
        if lam.imag > 1e-9:
            what = (f"λ = {lam.real:.2f} ± {lam.imag:.2f}j 1/s\n"
                    f"{lam.imag / (2 * np.pi):.2f} Hz")
        else:
            what = f"λ = {lam.real:.2f} 1/s\n(real root)"
        ax.set_title(f"{sweep.labels[j]}\n{what}", fontsize=10)
        ax.set_xlabel("   ".join(rows), fontsize=9, labelpad=2)
    handles = [Line2D([], [], color=coord_colours[c], lw=2.5,
                      label=coord_names[sweep.coordinates[c]]) for c in range(n)]
    if own:
        # fixed margins (a layout engine costs two more draws): each diagram has three
        # title lines above it and a line of amplitudes below, the legend ~1.9 in
        fig.subplots_adjust(wspace=0.35, hspace=0.62,
                            **inch_margins(fig, left=0.45, right=1.95, top=1.3, bottom=0.5))
    fig.legend(handles=handles, loc="center right", fontsize=10, frameon=False,
               title="amplitude / phase\nrelative to the\nlargest coordinate",
               title_fontsize=9)
    fig.suptitle(f"Mode shapes at v = {sweep.speeds[i]:.2f} m/s", fontsize=12)
    return fig


def damping_figure(
    study: DampingStudy,
    *,
    curve: DampingStudy | None = None,
    critical: tuple[float, float] | None = None,
    k_index: int = 0,
    title: str | None = None,
) -> Figure:
    """The damping study (Doria et al., Figure 22): wobble against speed for several c_beta.

    Left, for ``study.k_beta[k_index]``: the wobble's real part (solid) and
    frequency (dashed) against speed, one colour per ``c_beta``, each onset marked
    where the real part crosses zero. Right: the wobble onset speed against
    ``c_beta`` (a line through ``curve`` if given, markers at the study's values),
    with the self-stable band ``[v_w, v_c]`` shaded.

    Parameters
    ----------
    study : DampingStudy
        :func:`bikemodel.damping.damping_study` at the values to draw.
    curve : DampingStudy, optional
        The same study on a dense ``c_beta`` grid, for the onset line.
    critical : (float, float), optional
        ``(c_beta*, speed)``: a critical damping [N m s/rad] and the speed [m/s]
        it was computed for (:func:`bikemodel.damping.critical_damping`), marked.
    k_index : int
        Which ``k_beta`` the left panels show.
    title : str, optional

    Returns
    -------
    Figure
        Three axes: wobble real part, wobble frequency, onset against ``c_beta``.
    """
    if not 0 <= k_index < study.k_beta.size:
        raise IndexError(f"k_index {k_index} outside the study's {study.k_beta.size} k_beta")
    fig = plt.figure(figsize=(12, 6.2), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=[1.25, 1])
    re_ax = fig.add_subplot(grid[0, 0])
    f_ax = fig.add_subplot(grid[1, 0], sharex=re_ax)
    on_ax = fig.add_subplot(grid[:, 1])
    v = study.speeds
    cmap = plt.get_cmap("viridis")
    n_c = study.c_beta.size
    colours = [cmap(0.85 * j / max(n_c - 1, 1)) for j in range(n_c)]
    top = int(np.argmax(study.c_beta))
    vw, vc = study.weave_speed[k_index, top], study.capsize_speed[k_index, top]
    for ax in (re_ax, f_ax):
        ax.set_xlim(v[0], v[-1])
        if math.isfinite(vw) and math.isfinite(vc) and vc > vw:
            ax.axvspan(vw, vc, **_BAND)
        ax.grid(True, alpha=0.25)
    for j, c in enumerate(study.c_beta):
        lam = study.wobble_eigenvalue[k_index, j]
        onset = study.wobble_onset[k_index, j]
        what = f"onset {onset:.2f} m/s" if math.isfinite(onset) else \
            f"stable to {study.v_max:g} m/s"
        re_ax.plot(v, lam.real, color=colours[j], **REAL_STYLE,
                   label=f"$c_\\beta$ = {c:.4g} N·m·s/rad: {what}")
        f_ax.plot(v, lam.imag / (2 * np.pi), color=colours[j], **IMAG_STYLE)
        if math.isfinite(onset):
            re_ax.plot(onset, 0.0, "o", ms=7, mfc="white", mec=colours[j], mew=2, zorder=5)
    re_ax.axhline(0.0, color="k", lw=0.7)
    re_ax.set_ylabel("wobble real part Re λ [1/s]")
    f_ax.set_ylabel("wobble frequency Im λ / 2π [Hz]")
    f_ax.set_xlabel("speed v [m/s]")
    re_ax.tick_params(labelbottom=False)
    re_ax.set_title(f"$k_\\beta$ = {study.k_beta[k_index]:.4g} N·m/rad, "
                    f"$h_W$ = {study.h_W:.3g} m: wobble against speed", fontsize=10)
    handles, labels = re_ax.get_legend_handles_labels()
    f_ax.legend(handles=[*style_legend_handles(),
                         Line2D([], [], ls="none", marker="o", mfc="white", mec="k", mew=2,
                                label="wobble onset (root-found)")],
                loc="upper left", fontsize=8)
    re_ax.legend(handles, labels, loc="lower right", fontsize=8)

    # onset against c_beta, one line per k_beta
    if math.isfinite(vw) and math.isfinite(vc) and vc > vw:
        on_ax.axhspan(vw, vc, **_BAND,
                      label=f"self-stable {vw:.3f}-{vc:.3f} m/s")
    for i, k in enumerate(study.k_beta):
        colour = "k" if study.k_beta.size == 1 else plt.get_cmap("tab10")(i)
        if curve is not None:
            ci = int(np.argmin(np.abs(curve.k_beta - k)))
            on_ax.plot(curve.c_beta, curve.wobble_onset[ci], color=colour, lw=1.6,
                       label=f"$k_\\beta$ = {k:.4g} N·m/rad")
        pts = study.wobble_onset[i]
        fill = colours if study.k_beta.size == 1 else [colour] * n_c
        on_ax.scatter(study.c_beta, pts, s=45, c=fill, edgecolors="k", zorder=5,
                      label=None if curve is not None else f"$k_\\beta$ = {k:.4g} N·m/rad")
        never = ~np.isfinite(pts)   # stable over the whole range: an arrow at the top
        if never.any():
            on_ax.scatter(study.c_beta[never], np.full(never.sum(), study.v_max), s=60,
                          marker="^", c=[f for f, m in zip(fill, never) if m], edgecolors="k",
                          zorder=5, clip_on=False)
    if critical is not None:
        c_star, at = critical
        on_ax.axvline(c_star, color="0.35", ls=":", lw=1)
        on_ax.annotate(f"$c_\\beta^*$ = {c_star:.2f} N·m·s/rad:\nonset at {at:.3f} m/s"
                       + ("" if study.k_beta.size == 1 else
                          f"\n($k_\\beta$ = {study.k_beta[k_index]:.4g} N·m/rad)"),
                       (c_star, at), xytext=(8, -28), textcoords="offset points", fontsize=9,
                       arrowprops={"arrowstyle": "->", "color": "0.35"})
    on_ax.set_ylim(study.v_min, study.v_max)
    on_ax.set_xlim(0.0, 1.05 * max(float(study.c_beta.max()),
                                   float(curve.c_beta.max()) if curve is not None else 0.0))
    on_ax.set_xlabel(r"damping $c_\beta$ [N·m·s/rad]")
    on_ax.set_ylabel("wobble onset speed [m/s]")
    on_ax.set_title("wobble onset against damping (unstable above the line;\n"
                    f"▲: stable up to {study.v_max:g} m/s)", fontsize=10)
    on_ax.grid(True, alpha=0.25)
    on_ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(title or "Damping study (Doria et al., section 5.3, Fig. 22)")
    return fig
