"""Plots of FRFs, circles, shapes, stabilization diagrams (the only modalid module importing matplotlib).

Every function takes ``ax=None`` (or ``axes=None``), draws into it or into a new figure,
and returns what it drew.
"""

from __future__ import annotations

from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from .fit import ModalFit, ModeCircle
from .frf import FRFData
from .shapes import real_shapes

__all__ = [
    "VIEW_NAMES",
    "FRFAxes",
    "plot_automac",
    "plot_circle",
    "plot_frf",
    "plot_indicator",
    "plot_shape",
    "plot_shape_views",
    "plot_stabilization",
    "plot_synthesis",
    "shape_views",
    "write_fit_figures",
]


class FRFAxes(NamedTuple):
    """Axes of :func:`plot_frf`: magnitude, phase, coherence."""

    magnitude: plt.Axes
    phase: plt.Axes
    coherence: plt.Axes


def plot_frf(frf: FRFData, output: str | int = 0, input: str | int = 0, *,
             axes: FRFAxes | None = None, fit: ModalFit | None = None) -> FRFAxes:
    """Magnitude (log), phase and coherence of one FRF, with fitted modes marked.

    Parameters
    ----------
    frf : FRFData
        FRFs.
    output, input : str or int
        Label or index of the output and the input.
    axes : FRFAxes, optional
        Three axes sharing the frequency axis; default a new figure.
    fit : ModalFit, optional
        Natural frequencies to mark with vertical lines.
    """
    o = frf.output_labels.index(output) if isinstance(output, str) else int(output)
    i = frf.input_labels.index(input) if isinstance(input, str) else int(input)
    if axes is None:
        _fig, ax = plt.subplots(3, 1, sharex=True, figsize=(7, 7),
                               gridspec_kw={"height_ratios": [3, 1.5, 1]})
        axes = FRFAxes(*ax)
    f, H = frf.frequency_hz, frf.H[o, i]
    axes.magnitude.semilogy(f, np.abs(H), lw=1)
    axes.magnitude.set_ylabel(f"|H| [{frf.unit}]")
    axes.magnitude.set_title(f"{frf.name}: {frf.form} {frf.output_labels[o]} / "
                             f"{frf.input_labels[i]} ({frf.estimator})")
    axes.phase.plot(f, np.degrees(np.angle(H)), lw=1)
    axes.phase.set_ylabel("phase [deg]")
    axes.phase.set_yticks([-180, -90, 0, 90, 180])
    if frf.coherence is not None:
        axes.coherence.plot(f, frf.coherence[o, i], lw=1)
    axes.coherence.set_ylim(0, 1.05)
    axes.coherence.set_ylabel("coherence")
    axes.coherence.set_xlabel("frequency [Hz]")
    if fit is not None:
        for fw in fit.windowed_frequency_hz:
            for a in axes:
                a.axvline(fw, color="0.6", lw=0.8, ls="--")
    for a in axes:
        a.grid(True, alpha=0.3)
    return axes


def _stagger(x: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Row of each label so that labels in one row are at least their half-widths apart.

    ``x`` and ``width`` in the same units (axes fraction); labels are placed in the
    order of ``x``, each in the lowest row where it clears every label already there.
    """
    rows = np.zeros(x.size, dtype=int)
    placed: list[list[tuple[float, float]]] = []
    for k in np.argsort(x, kind="stable"):
        for r, row in enumerate(placed):
            if all(abs(x[k] - xo) >= 0.5 * (width[k] + wo) for xo, wo in row):
                row.append((x[k], width[k]))
                rows[k] = r
                break
        else:
            placed.append([(x[k], width[k])])
            rows[k] = len(placed) - 1
    return rows


def plot_indicator(fit: ModalFit, *, ax: plt.Axes | None = None, table: bool = True
                   ) -> plt.Axes:
    """The mode indicator the peaks were found on, each identified mode numbered at its peak.

    The numbers sit in a band above the curves, staggered into rows so that no two
    overlap however close the modes are (e.g. the 24.99 and 26.86 Hz modes of the
    fork with its wheel), each joined to its peak by a thin line; the frequencies
    and damping ratios are listed in a table to the right of the axes (``table``),
    with the legend below it.

    Parameters
    ----------
    fit : ModalFit
    ax : matplotlib Axes, optional
        Default a new figure.
    table : bool
        Write the table of modes (number, f [Hz], zeta [%], and the damping flag
        where it is not ``ok``).

    Returns
    -------
    Axes
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9.5, 4), layout="constrained")
    fig = ax.figure
    refs = fit.input_labels if len(fit.input_labels) == fit.indicator.shape[0] \
        else fit.output_labels
    freq = fit.indicator_frequency_hz
    for k, curve in enumerate(fit.indicator):
        ax.semilogy(freq, curve, lw=1, label=f"reference {refs[k]}")
    ax.set_xlim(freq[0], freq[-1])
    peaks = np.asarray(fit.peak_lines_hz, dtype=float)
    tops = np.array([float(fit.indicator[:, int(np.argmin(np.abs(freq - fl)))].max())
                     for fl in peaks])
    positive = fit.indicator[fit.indicator > 0]
    lo = float(positive.min()) if positive.size else 1e-12
    hi = float(max(tops.max() if tops.size else 0.0, positive.max() if positive.size else 1.0))
    fontsize = 8.5
    texts = [str(r + 1) for r in range(peaks.size)]
    # label widths in axes fraction, from the axes' width now, with room to spare for a
    # layout engine that narrows the axes later
    width_pt = max(ax.get_position().width * fig.get_figwidth() * 72.0, 1.0)
    widths = np.array([(0.62 * fontsize * len(t) + 8.0) / width_pt * 1.6 for t in texts])
    xfrac = (peaks - freq[0]) / max(freq[-1] - freq[0], 1e-300)
    rows = _stagger(xfrac, widths) if peaks.size else np.zeros(0, dtype=int)
    n_rows = int(rows.max()) + 1 if rows.size else 0
    row_h = 0.085
    band = 0.04 + n_rows * row_h
    # headroom above the highest peak for the label band (log axis)
    top = 10 ** (np.log10(lo) + (np.log10(hi) - np.log10(lo)) / (1.0 - band - 0.02))
    ax.set_ylim(lo / 1.5, top)
    ax.plot(peaks, tops, "v", color="C3", ms=6, zorder=4, label="identified mode")
    for text, fl, t, r in zip(texts, peaks, tops, rows, strict=True):
        ax.annotate(text, (fl, t), xytext=(fl, 1.0 - 0.03 - r * row_h),
                    textcoords=ax.get_xaxis_transform(), ha="center", va="top",
                    fontsize=fontsize, color="C3",
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "C3", "lw": 0.6},
                    arrowprops={"arrowstyle": "-", "color": "C3", "lw": 0.5, "shrinkA": 0,
                                "shrinkB": 4})
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("RSS mobility per reference\n[(m/s)/N]")
    ax.grid(True, alpha=0.3)
    if table and peaks.size:
        flags = fit.damping_flag if len(fit.damping_flag) == peaks.size else ("ok",) * peaks.size
        lines = ["mode  f [Hz]    ζ [%]"]
        for r, (f, z, fl) in enumerate(zip(fit.frequency_hz, fit.damping_ratio, flags,
                                           strict=True)):
            note = "" if fl == "ok" else f"  {fl}"
            lines.append(f"{r + 1:>4}  {f:<8.4g}  {100 * z:<6.3g}{note}")
        ax.text(1.02, 1.0, "\n".join(lines), transform=ax.transAxes, va="top", ha="left",
                family="monospace", fontsize=8)
    ax.legend(loc="lower left", bbox_to_anchor=(1.02, 0.0), fontsize=8, frameon=False)
    return ax


def plot_circle(circle: ModeCircle, *, ax: plt.Axes | None = None) -> plt.Axes:
    """Nyquist plot of the points fitted, the fitted circle and the resonance point."""
    if ax is None:
        _, ax = plt.subplots(figsize=(4.5, 4.5))
    c = circle.fit
    ring = c.circle()
    ax.plot(ring.real, ring.imag, "-", color="C1", lw=1, label="fitted circle")
    ax.plot(c.points.real, c.points.imag, "o", ms=4, color="C0", label="FRF (mobility)")
    res = c.centre + c.radius * np.exp(1j * c.theta_n)
    ax.plot([c.centre.real, res.real], [c.centre.imag, res.imag], "--", color="C3", lw=1)
    ax.plot(res.real, res.imag, "*", ms=10, color="C3", label="resonance")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("Re Y [(m/s)/N]")
    ax.set_ylabel("Im Y [(m/s)/N]")
    ax.set_title(f"mode {circle.mode}: {c.frequency_hz:.4g} Hz, zeta' {100 * c.damping_ratio:.3g}"
                 f" %\n{circle.output_label} / {circle.input_label}, residual "
                 f"{c.residual:.1e}", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    ax.grid(True, alpha=0.3)
    return ax


#: Names of the views onto the planes of the bicycle frame (x forward, y right, z down).
VIEW_NAMES = {"xz": "side view", "yz": "front view", "xy": "top view"}


def _mode_displacements(fit: ModalFit, mode: int, points: dict,
                        output_points: tuple[str, ...]) -> tuple[list[str], np.ndarray,
                                                                 np.ndarray]:
    ids = list(points)
    xyz = np.array([points[p] for p in ids], dtype=float)
    disp = np.zeros_like(xyz)
    shape = real_shapes(fit.shapes[:, mode - 1])[:, 0]
    index = {p: k for k, p in enumerate(ids)}
    for comp, pid, d in zip(shape, output_points, fit.output_directions, strict=True):
        if pid in index and np.all(np.isfinite(d)):
            disp[index[pid]] += comp * d
    return ids, xyz, disp


def shape_views(points: dict, disp: np.ndarray | None = None) -> tuple[str, str]:
    """The two views a structure's mode shape is best seen in (e.g. ``("xz", "yz")``).

    The first is the structure's own plane, spanned by its two longest extents: the
    rim plane of a wheel, the side of a fork with its wheel. The second looks along
    one of those, so that the motion normal to the first view shows as deformation:
    the fork is then seen from the side and from the front, the wheel in its rim
    plane and edge-on. With ``disp`` (displacement per point, shape ``(n, 3)``) the
    edge-on view keeps the in-plane axis along which the normal motion varies most.

    Parameters
    ----------
    points : dict
        Mesh ``point_id -> (x, y, z)`` [m].
    disp : ndarray, optional
        Displacements of the points, in the order of ``points``.

    Returns
    -------
    (str, str)
        Two planes among ``"xy"``, ``"xz"``, ``"yz"``.
    """
    xyz = np.array(list(points.values()), dtype=float)
    extent = np.ptp(xyz, axis=0)
    order = [int(a) for a in np.argsort(-extent, kind="stable")]
    a0, a1, normal = order
    face = "".join("xyz"[a] for a in sorted((a0, a1)))
    keep = a0
    if disp is not None and np.ptp(disp[:, normal]) > 0:
        def spread(a: int) -> float:
            c = np.corrcoef(xyz[:, a], disp[:, normal])[0, 1] if np.ptp(xyz[:, a]) > 0 else 0
            return abs(float(np.nan_to_num(c))) * float(extent[a])
        keep = max((a0, a1), key=spread)
    edge = "".join("xyz"[a] for a in sorted((keep, normal)))
    return face, edge


def plot_shape(fit: ModalFit, mode: int, *, points: dict, output_points: tuple[str, ...],
               edges: tuple[tuple[str, str], ...] = (), projection: str = "3d",
               scale: float | None = None, ax=None) -> list:
    """A real mode shape drawn on the mesh: undeformed (grey) and deformed (colour).

    In a 2-D projection the deformed points are coloured by their displacement
    normal to the view (blue to red, -1 to 1 of the largest displacement), so the
    motion the projection hides is still there to read; the ``z`` axis, which points
    down in the bicycle frame, is drawn downwards.

    Parameters
    ----------
    fit : ModalFit
        Identified modes.
    mode : int
        Mode number, from 1.
    points : dict
        Mesh ``point_id -> (x, y, z)`` [m].
    output_points : tuple of str
        Point id of each output of ``fit`` (``FRFData.output_points``).
    edges : tuple of (str, str)
        Mesh lines.
    projection : {"3d", "xy", "xz", "yz"}
        3-D view or a projection on two global axes (:func:`shape_views` chooses).
    scale : float, optional
        Largest displacement drawn [m]; default 15 % of the mesh size.
    ax : matplotlib Axes, optional
        A 3-D axes for ``"3d"``.

    Returns
    -------
    list of matplotlib artists
        The lines drawn (and, in 2-D, the coloured points last).
    """
    from matplotlib.ticker import MaxNLocator

    if projection not in ("3d", "xy", "xz", "yz"):
        raise ValueError(f"projection must be one of 3d, xy, xz, yz, not {projection!r}")
    ids, xyz, disp = _mode_displacements(fit, mode, points, output_points)
    index = {p: k for k, p in enumerate(ids)}
    size = float(np.ptp(xyz, axis=0).max()) or 1.0
    peak = float(np.abs(disp).max()) or 1.0
    moved = xyz + disp * ((0.15 * size if scale is None else scale) / peak)
    if projection == "3d":
        if ax is None:
            fig = plt.figure(figsize=(5.5, 5.5))
            ax = fig.add_subplot(projection="3d")
        draw = lambda a, **kw: ax.plot(a[:, 0], a[:, 1], a[:, 2], **kw)
        ax.set_zlabel("z [m]")
        ax.invert_zaxis()      # z points down in the bicycle frame
    else:
        if ax is None:
            _, ax = plt.subplots(figsize=(5, 5), layout="constrained")
        i, j = ("xyz".index(projection[0]), "xyz".index(projection[1]))
        draw = lambda a, **kw: ax.plot(a[:, i], a[:, j], **kw)
        ax.set_aspect("equal", adjustable="datalim")
    lines = []
    ends = np.array([(index[a], index[b]) for a, b in edges if a in index and b in index],
                    dtype=int).reshape(-1, 2)
    if ends.size:   # every mesh line in one polyline, NaN between segments: 2 artists, not 2n
        for at, style in ((xyz, {"color": "0.75", "lw": 1}), (moved, {"color": "C0", "lw": 2})):
            poly = np.full((3 * len(ends), 3), np.nan)
            poly[0::3], poly[1::3] = at[ends[:, 0]], at[ends[:, 1]]
            lines += draw(poly, **style)
    lines += draw(xyz, ls="none", marker="o", ms=3, color="0.6")
    axis_names = ("x", "y", "z") if projection == "3d" else tuple(projection)
    if projection == "3d":   # true proportions, but never so flat that the ticks collide
        both = np.vstack([xyz, moved])
        ax.set_box_aspect(np.maximum(np.ptp(both, axis=0), 0.25 * size))
        lines += draw(moved, ls="none", marker="o", ms=4, color="C3")
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(nbins=3))
        ax.tick_params(labelsize=8)
    else:
        normal = ({0, 1, 2} - {i, j}).pop()
        lines.append(ax.scatter(moved[:, i], moved[:, j], c=disp[:, normal] / peak,
                                cmap="coolwarm", vmin=-1.0, vmax=1.0, s=30, zorder=3,
                                edgecolors="k", linewidths=0.4))
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=5))
        if projection[1] == "z":
            ax.invert_yaxis()  # z points down in the bicycle frame
    ax.set_xlabel(f"{axis_names[0]} [m]")
    ax.set_ylabel(f"{axis_names[1]} [m]")
    row = fit.table.iloc[mode - 1]
    ax.set_title(f"mode {mode}: {fit.frequency_hz[mode - 1]:.4g} Hz, "
                 f"{100 * fit.damping_ratio[mode - 1]:.3g} % (dominant "
                 f"{row['dominant_direction']})", fontsize=9)
    return lines


#: Marker of each stability label of :mod:`modalid.stabilization`.
_STAB_STYLE = {
    "o": {"marker": "o", "ms": 3, "mfc": "none", "color": "0.65", "label": "new"},
    "f": {"marker": "_", "ms": 6, "color": "C0", "label": "stable f"},
    "d": {"marker": "d", "ms": 3, "mfc": "none", "color": "C1", "label": "stable f, zeta"},
    "v": {"marker": "v", "ms": 3, "mfc": "none", "color": "C4", "label": "stable f, vector"},
    "s": {"marker": "+", "ms": 6, "color": "C2", "label": "stable in all"},
}


def plot_stabilization(fit: ModalFit, *, ax: plt.Axes | None = None) -> plt.Axes:
    """Stabilization diagram of a global fit over its mode indicator (CMIF).

    Each pole is drawn at (frequency, model order) with its stability mark; the chosen
    poles are ringed in red and numbered; the CMIF singular values (data form) are drawn
    on a logarithmic right-hand axis behind them.
    """
    g = fit.global_fit
    if g is None:
        raise ValueError("plot_stabilization needs a global (method='lscf') fit")
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 5.5))
    t, st = g.poles, g.stabilization
    back = ax.twinx()
    for k, sv in enumerate(g.indicator):
        back.semilogy(g.frequency_hz, sv, color="0.55" if k else "0.35", lw=0.8,
                      alpha=0.9 if k == 0 else 0.6)
    back.set_ylabel("CMIF singular values [data unit]", color="0.4")
    ax.set_zorder(back.get_zorder() + 1)
    ax.patch.set_visible(False)
    for lab, style in _STAB_STYLE.items():
        m = st.label == lab
        if m.any():
            ax.plot(t.frequency_hz[m], t.order[m], ls="none", **style)
    sel = g.selection.index
    ax.plot(t.frequency_hz[sel], t.order[sel], "o", ms=10, mfc="none", mec="C3", mew=1.5,
            label="chosen")
    for r, k in enumerate(sel):
        ax.axvline(t.frequency_hz[k], color="C3", lw=0.6, alpha=0.5)
        ax.annotate(f"{r + 1}", (t.frequency_hz[k], t.order[k]), textcoords="offset points",
                    xytext=(6, -10), color="C3", fontsize=9, fontweight="bold")
    th = st.thresholds
    ax.set_title(f"{fit.method.upper()} stabilization ({g.selection.mode} selection; f "
                 f"{100 * th.freq_tol:g} %, zeta {100 * th.damping_tol:g} %, MAC "
                 f"{th.mac_min:g})", fontsize=9)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("model order")
    ax.set_xlim(*t.band_hz)
    ax.set_ylim(t.orders[0] - 1, t.orders[-1] + 3)
    ax.legend(fontsize=7, loc="upper left", ncol=3, framealpha=0.9)
    ax.grid(True, alpha=0.25)
    return ax


def plot_synthesis(fit: ModalFit, frf: FRFData, pairs: list[tuple[int, int]], *,
                   axes=None) -> list[plt.Axes]:
    """Measured against synthesised (LSFD) FRF magnitude for (output, input) pairs."""
    g = fit.global_fit
    if g is None:
        raise ValueError("plot_synthesis needs a global (method='lscf') fit")
    if axes is None:
        _, axes = plt.subplots(len(pairs), 1, sharex=True, squeeze=False,
                               figsize=(8, 2.3 * len(pairs) + 0.8))
        axes = list(axes[:, 0])
    fb = g.frequency_hz
    mask = np.isin(frf.frequency_hz, fb)
    for ax, (o, i) in zip(axes, pairs, strict=True):
        ax.semilogy(fb, np.abs(frf.H[o, i][mask]), lw=1.2, color="C0", label="measured")
        ax.semilogy(fb, np.abs(g.lsfd.synthesised[o, i]), "--", lw=1, color="C3",
                    label="synthesised (LSFD)")
        for fw in fit.windowed_frequency_hz:
            ax.axvline(fw, color="0.7", lw=0.6, ls=":")
        ax.set_ylabel(f"|H| [{frf.unit}]", fontsize=8)
        ax.set_title(f"{frf.output_labels[o]} / {frf.input_labels[i]}: FRAC "
                     f"{g.frf_correlation[o, i]:.4f}", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("frequency [Hz]")
    return axes


def plot_automac(fit: ModalFit, *, ax: plt.Axes | None = None) -> plt.Axes:
    """The AutoMAC matrix of the identified shapes, values written in the cells."""
    g = fit.global_fit
    M = g.automac if g is not None else None
    if M is None:
        from .shapes import automac

        M = automac(fit.shapes)
    if ax is None:
        _, ax = plt.subplots(figsize=(1.0 + 0.6 * M.shape[0], 0.6 + 0.6 * M.shape[0]))
    im = ax.imshow(M, vmin=0, vmax=1, cmap="viridis")
    for a in range(M.shape[0]):
        for b in range(M.shape[1]):
            ax.text(b, a, f"{M[a, b]:.2f}", ha="center", va="center", fontsize=7,
                    color="k" if M[a, b] > 0.6 else "w")
    labels = [f"{r + 1}\n{f:.4g}" for r, f in enumerate(fit.frequency_hz)]
    ax.set_xticks(range(M.shape[0]), labels, fontsize=7)
    ax.set_yticks(range(M.shape[0]), [lab.replace("\n", " ") for lab in labels], fontsize=7)
    ax.set_title("AutoMAC of the identified shapes", fontsize=9)
    ax.figure.colorbar(im, ax=ax, fraction=0.046)
    return ax


def write_fit_figures(frf: FRFData, fit: ModalFit, folder, *, save) -> None:
    """Every figure of ``modalid fit --plot``: FRFs, indicator, circles, shapes; and for a
    global fit the stabilization diagram, the synthesis overlay and the AutoMAC.

    ``save(figure, name)`` writes one figure (the caller owns the file handling).
    """
    pairs = []
    for r in range(fit.n_modes):
        A = np.abs(np.nan_to_num(fit.modal_constants[:, :, r]))
        o, i = np.unravel_index(int(np.argmax(A)), A.shape)
        if (o, i) not in pairs:
            pairs.append((int(o), int(i)))
    for o, i in pairs:
        axes = plot_frf(frf, o, i, fit=fit)
        safe = f"{frf.output_labels[o]}_{frf.input_labels[i]}".replace(":", "").replace("+", "p") \
            .replace("-", "m")
        save(axes.magnitude.figure, f"frf_{safe}.png")
    save(plot_indicator(fit).figure, "indicator.png")
    for c in fit.circles:
        save(plot_circle(c).figure, f"circle_mode{c.mode}.png")
    if frf.points and np.all(np.isfinite(frf.output_coordinates)):
        for r in range(1, fit.n_modes + 1):
            axes = plot_shape_views(fit, r, points=frf.points, output_points=frf.output_points,
                                    edges=frf.edges)
            save(axes[0].figure, f"shape_mode{r}.png")
    if fit.global_fit is not None:
        save(plot_stabilization(fit).figure, "stabilization.png")
        save(plot_synthesis(fit, frf, pairs[:4])[0].figure, "synthesis.png")
        save(plot_automac(fit).figure, "automac.png")


def plot_shape_views(fit: ModalFit, mode: int, *, points: dict, output_points: tuple[str, ...],
                     edges: tuple[tuple[str, str], ...] = (),
                     views: tuple[str, str] | None = None, fig=None, axes=None):
    """A mode shape in the two views :func:`shape_views` chooses for the structure.

    Each panel is a :func:`plot_shape` projection titled with its view (side,
    front or top); one colour bar gives the displacement normal to each view.

    Parameters
    ----------
    views : (str, str), optional
        The two planes; default :func:`shape_views` of the mesh and this mode.
    fig : Figure, optional
        Figure for a new pair of axes; ignored when ``axes`` is given.
    axes : (Axes, Axes), optional
        Where to draw.

    Returns
    -------
    (Axes, Axes)
    """
    _, _, disp = _mode_displacements(fit, mode, points, output_points)
    views = views or shape_views(points, disp)
    own = axes is None
    if axes is None:
        if fig is None:
            fig = plt.figure(figsize=(9.5, 4.8), layout="constrained")
        axes = fig.subplots(1, 2)
    fig = axes[0].figure
    drawn = None
    for ax, view in zip(axes, views, strict=True):
        drawn = plot_shape(fit, mode, points=points, output_points=output_points, edges=edges,
                           projection=view, ax=ax)[-1]
        ax.set_title(f"{VIEW_NAMES[view]} ({view[0]}–{view[1]})", fontsize=10)
    bar = fig.colorbar(drawn, ax=list(axes), shrink=0.8, pad=0.02)
    bar.set_label("displacement normal to the view\n(of the largest) [-]", fontsize=9)
    if own:  # a figure of its own: say which mode (in a caller's figure, the caller does)
        row = fit.table.iloc[mode - 1]
        fig.suptitle(f"mode {mode}: {fit.frequency_hz[mode - 1]:.4g} Hz, "
                     f"ζ = {100 * fit.damping_ratio[mode - 1]:.3g} % "
                     f"(dominant {row['dominant_direction']})", fontsize=11)
    return tuple(axes)
