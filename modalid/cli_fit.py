"""``modalid fit INPUT``: natural frequencies, damping ratios and shapes of a tested structure.

INPUT is a raw hammer test (HDF5 file, CSV manifest or UFF time records, FRFs estimated
as by ``modalid frf``) or an FRF file written by ``modalid frf`` or another system
(:mod:`modalid.formats.frffile`, or UFF 58 FRFs/spectra: :mod:`modalid.formats.uff`). Modes are found automatically on the mode indicator, or
near ``--peaks``, within ``--band``, and fitted by the circle fit (default), peak picking,
or all at once by the global poly-reference LSCF + LSFD fit (``--method lscf``, with a
stabilization diagram over ``--orders``); the damping added by the exponential window is
removed, and every damping value carries its method and a flag. Prints the mode table (or, with
``--json``, one JSON object whose ``modes`` list holds ``frequency_hz`` and
``damping_ratio`` per mode); ``--out modes.csv`` writes the table (the input of
``modalid stiffness``), ``--out modes.uff`` the shapes as UFF 55 with the geometry,
``--plot DIR`` writes PNG figures.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from bikemodel.core.fileio import atomic_write

from .cli_frf import add_processing_arguments, read_frf_input
from .errors import DataError, FitError
from .fit import METHODS, ModalFit, fit_modes
from .frf import FRFData

__all__ = ["format_table", "parse_peaks", "register", "write_plots"]


def parse_peaks(text: str) -> tuple[float, ...]:
    """``"73.9,87.4"`` -> ``(73.9, 87.4)``; positive, finite, increasing frequencies [Hz]."""
    out = []
    for item in text.split(","):
        item = item.strip()
        try:
            v = float(item)
        except ValueError:
            raise argparse.ArgumentTypeError(f"--peaks: {item!r} is not a frequency") from None
        if not (np.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"--peaks: {item!r} must be a positive frequency")
        out.append(v)
    if any(b <= a for a, b in itertools.pairwise(out)):
        raise argparse.ArgumentTypeError("--peaks: frequencies must be increasing")
    return tuple(out)


def format_table(fit: ModalFit) -> str:
    """The mode table as aligned text (shapes left out: see ``--out``/``--json``)."""
    head = (f"{'mode':>4} {'f [Hz]':>10} {'zeta [%]':>9} {'zeta by':>10} {'flag':>18} "
            f"{'coh':>6} {'resid':>8} {'zeta sc.':>8} {'MPC':>6} {'dir':>7} {'reference':>10}")
    lines = [head]
    for r in range(fit.n_modes):
        row = fit.table.iloc[r]
        res = "-" if np.isnan(row["circle_residual"]) else f"{row['circle_residual']:.2e}"
        sc = "-" if np.isnan(row["damping_scatter"]) else f"{row['damping_scatter']:.3f}"
        lines.append(f"{r + 1:>4} {fit.frequency_hz[r]:>10.4f} "
                     f"{100 * fit.damping_ratio[r]:>9.4f} {row['damping_method']:>10} "
                     f"{row['damping_flag']:>18} {row['coherence']:>6.3f} {res:>8} "
                     f"{sc:>8} {row['mpc']:>6.3f} "
                     f"{row['dominant_direction'] + ' ' + format(row['dominant_fraction'], '.0%'):>7}"
                     f" {fit.reference_inputs[r]:>10}")
    tau = ("no exponential window" if fit.exp_window_tau is None else
           f"exponential window tau = {fit.exp_window_tau:.4g} s removed from the damping")
    lines.append(f"method: {fit.method}; {tau}")
    return "\n".join(lines)


def write_plots(frf: FRFData, fit: ModalFit, folder: Path) -> list[Path]:
    """PNG figures (:func:`modalid.plots.write_fit_figures`) into ``folder``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bikemodel.core.figures import FigureWorkers

    from .plots import write_fit_figures

    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def save(fig, name: str) -> None:
        # a worker inherits the figure and draws it (the costly part) while the next
        # one is built here
        workers.submit(lambda: fig, folder / name, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(folder / name)

    with FigureWorkers(max_workers=4) as workers:
        write_fit_figures(frf, fit, folder, save=save)
    return written


def _prominence(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (v >= 0 and v < 1e3):
        raise argparse.ArgumentTypeError(f"{text!r}: a prominence in dB, 0 or more")
    return v


def register(subparsers) -> None:
    """Add the ``fit`` sub-command."""
    p = subparsers.add_parser(
        "fit", help="identify modes (frequency, damping, shape) of a test or FRF file",
        description=__doc__.split("\n\n")[0].strip("`") + ".")
    p.add_argument("input", metavar="INPUT",
                   help="raw hammer test (HDF5, CSV manifest or UFF time records) or FRF file "
                        "(.h5/.csv/.uff)")
    p.add_argument("--method", choices=METHODS, default=None,
                   help="circle fit, peak picking with half-power damping, or lscf: the "
                        "global poly-reference fit of all FRFs at once; default circle for "
                        "raw tests and modalid's own FRF files, lscf for FRFs from another "
                        "system")
    p.add_argument("--band", nargs=2, type=float, metavar=("FMIN", "FMAX"),
                   help="frequency band to fit in [Hz]")
    p.add_argument("--peaks", type=parse_peaks, metavar="F1,F2,...",
                   help="approximate natural frequencies [Hz] (default: found automatically)")
    p.add_argument("--min-prominence", type=_prominence, default=10.0, metavar="DB",
                   help="prominence of an automatically found peak [dB] (default 10)")
    p.add_argument("--out", metavar="FILE",
                   help="write the modes: modes.csv (the mode table) or modes.uff/.unv (UFF 55 "
                        "shapes with the geometry, for modal viewers)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="DIR", help="write PNG figures into DIR")
    g = p.add_argument_group("global fit (--method lscf)")
    g.add_argument("--orders", nargs=2, type=int, metavar=("PMIN", "PMAX"),
                   help="model orders to evaluate (default 2 40, capped by the lines)")
    g.add_argument("--order", type=int, metavar="P",
                   help="take the stable poles of model order P instead of the automatic "
                        "selection (--peaks picks the stable poles nearest given frequencies)")
    g.add_argument("--freq-tol", type=float, default=0.01, metavar="REL",
                   help="stability: relative change of frequency between orders (default 0.01)")
    g.add_argument("--damping-tol", type=float, default=0.05, metavar="REL",
                   help="stability: relative change of damping (default 0.05)")
    g.add_argument("--mac-min", type=float, default=0.98, metavar="MAC",
                   help="stability: MAC of the participation vectors (default 0.98)")
    g.add_argument("--min-stable", type=int, metavar="N",
                   help="stable orders a mode needs (default max(3, 30 %% of the orders))")
    add_processing_arguments(p)
    p.set_defaults(func=_run)


def _lscf_options(args: argparse.Namespace) -> dict:
    """The global-fit keywords of :func:`modalid.fit.fit_modes`, checked; {} otherwise."""
    from .stabilization import StabilityThresholds

    given = [f"--{n.replace('_', '-')}" for n in ("orders", "order", "min_stable")
             if getattr(args, n) is not None]
    if args.method != "lscf":
        if given:
            raise DataError(f"{given[0]} applies to --method lscf only")
        return {}
    if args.order is not None and args.peaks is not None:
        raise DataError("--order and --peaks are two ways of choosing poles: give one")
    if args.orders is not None and not 1 <= args.orders[0] < args.orders[1]:
        raise DataError(f"--orders {args.orders[0]} {args.orders[1]}: need 1 <= PMIN < PMAX")
    try:
        th = StabilityThresholds(freq_tol=args.freq_tol, damping_tol=args.damping_tol,
                                 mac_min=args.mac_min, min_stable=args.min_stable)
    except ValueError as exc:
        raise DataError(f"stabilization option: {exc}") from None
    orders = None if args.orders is None else range(args.orders[0], args.orders[1] + 1)
    return {"orders": orders, "order": args.order, "thresholds": th}


def _run(args: argparse.Namespace) -> int:
    from .formats.uff import is_uff_path, save_uff_modes

    if args.out is not None and Path(args.out).suffix.lower() != ".csv" \
            and not is_uff_path(args.out, writing=True):
        raise DataError(f"--out {args.out}: modes are written as .csv (table) or .uff/.unv "
                        "(UFF 55 shapes)")
    if args.band is not None:
        fmin, fmax = args.band
        if not (np.isfinite(fmin) and np.isfinite(fmax) and 0 <= fmin < fmax):
            raise DataError(f"--band {fmin:g} {fmax:g}: need 0 <= FMIN < FMAX")
    frf = read_frf_input(args.input, args)
    if args.method is None:
        # FRFs exported by another analyser: unknown resolution and often several
        # references, where the global fit is the one that holds (README, Choices)
        args.method = "lscf" if frf.estimator == "external" else "circle"
    lscf = _lscf_options(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            fit = fit_modes(frf, method=args.method, band=args.band, peaks=args.peaks,
                            min_prominence_db=args.min_prominence, **lscf)
        except FitError as exc:
            text = str(exc)  # name the file, as every other refusal does
            raise FitError(text if text.startswith(str(args.input)) else
                           f"{args.input}: {text}") from None
        except ValueError as exc:
            raise DataError(f"{args.input}: {exc}") from None
    for w in caught:
        print(f"modalid: warning: {w.message}", file=sys.stderr)
    if args.out is not None and is_uff_path(args.out, writing=True):
        save_uff_modes(fit, frf, args.out)
    elif args.out is not None:
        with atomic_write(args.out, newline="") as fh:
            fit.table.to_csv(fh, index=False, float_format="%.10g")
    if args.plot is not None:
        for path in write_plots(frf, fit, Path(args.plot)):
            print(f"modalid: wrote {path}", file=sys.stderr)
    if args.json:
        doc = fit.to_json_dict()
        doc["input"] = str(args.input)
        doc["rejected_hits"] = [r._asdict() for r in frf.rejected]
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        print(f"{args.input}: {fit.n_modes} mode(s)")
        print(format_table(fit))
    return 0
