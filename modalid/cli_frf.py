"""``modalid frf INPUT --out FILE``: estimate FRFs and coherence of a hammer test and save them.

INPUT is a raw hammer test: an HDF5 file, a CSV manifest (folder or ``manifest.csv``) or
a UFF file of time records, read by :func:`modalid.formats.hammer.load_test`. Each hit is checked for double impacts
and overloads (rejected hits are listed on standard error and left out of the average),
conditioned (DC removal, force gate, exponential window) and averaged into H1 (default)
or H2 FRFs. The output file (``.h5``/``.csv``, :mod:`modalid.formats.frffile`, or ``.uff``: UFF 58,
:mod:`modalid.formats.uff`) is what ``modalid fit`` reads.

The helpers here (:func:`add_processing_arguments`, :func:`read_frf_input`) are shared
with ``modalid fit``, which accepts the same processing options for raw input.
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

from .errors import DataError
from .formats.frffile import is_frf_file, load_frf, save_frf
from .frf import ESTIMATORS, FORMS, FRFData, estimate_frf
from .windows import WindowSettings

__all__ = ["add_processing_arguments", "read_frf_input", "register", "window_from_args"]

#: Default end value of the exponential window applied by the command line.
DEFAULT_EXP_FINAL = 0.01


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be positive")
    return v


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return v


def add_processing_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the FRF estimation from raw hits (shared by ``frf`` and ``fit``)."""
    g = p.add_argument_group("FRF estimation (raw hammer-test input)")
    g.add_argument("--estimator", choices=ESTIMATORS, default="H1",
                   help="H1 (default, unbiased by response noise) or H2 (by force noise)")
    ex = g.add_mutually_exclusive_group()
    ex.add_argument("--exp-final", type=_positive_float, default=None, metavar="V",
                    help="exponential window on force and response decaying from the "
                         f"trigger to V at the record end (default {DEFAULT_EXP_FINAL})")
    ex.add_argument("--exp-tau", type=_positive_float, default=None, metavar="SECONDS",
                    help="exponential window with this time constant [s]")
    ex.add_argument("--no-exp-window", action="store_true",
                    help="no exponential window")
    g.add_argument("--no-force-gate", action="store_true",
                   help="do not gate the force around the pulse")
    g.add_argument("--zero-pad", type=_positive_int, default=1, metavar="N",
                   help="FFT length as a multiple of the record length (default 1)")
    g.add_argument("--csv-delimiter", choices=(",", ";", "tab"), default=None,
                   help="field delimiter of a CSV test's files (default: detected)")
    g.add_argument("--csv-decimal", choices=(".", ","), default=None,
                   help="decimal mark of a CSV test's files (default: detected)")


def window_from_args(args: argparse.Namespace) -> WindowSettings:
    """The :class:`WindowSettings` the processing options ask for."""
    if args.no_exp_window:
        tau, final = None, None
    elif args.exp_tau is not None:
        tau, final = args.exp_tau, None
    else:
        tau, final = None, DEFAULT_EXP_FINAL if args.exp_final is None else args.exp_final
    try:
        return WindowSettings(force_gate=not args.no_force_gate, exp_tau_s=tau, exp_final=final)
    except ValueError as exc:
        raise DataError(f"window option: {exc}") from None


def read_frf_input(path: str, args: argparse.Namespace) -> FRFData:
    """FRFs from ``path``: read an FRF file as is, or estimate them from a raw test.

    Rejected hits are reported on standard error; progress goes to standard error.
    """
    from tqdm import tqdm

    from .formats.hammer import load_test
    from .formats.uff import is_uff_path, load_uff_frf, uff_kind

    p = Path(path)
    if not p.exists():
        raise DataError(f"{p}: no such file or folder")
    if is_frf_file(p):
        return load_frf(p)
    if is_uff_path(p) and uff_kind(p) == "frf":
        return load_uff_frf(p)
    delimiter = {"tab": "\t"}.get(args.csv_delimiter, args.csv_delimiter)
    test = load_test(p, delimiter=delimiter, decimal=args.csv_decimal)
    progress = functools.partial(tqdm, file=sys.stderr, desc=f"FRFs of {test.name}",
                                 unit="point", leave=False,
                                 disable=len(test.measurements) < 10 or None)
    try:
        frf = estimate_frf(test, estimator=args.estimator, window=window_from_args(args),
                           zero_pad=args.zero_pad, progress=progress)
    except ValueError as exc:
        if isinstance(exc, DataError):
            raise
        raise DataError(f"{p}: {exc}") from None
    for r in frf.rejected:
        print(f"modalid: warning: {r}", file=sys.stderr)
    return frf


def register(subparsers) -> None:
    """Add the ``frf`` sub-command."""
    p = subparsers.add_parser(
        "frf", help="estimate FRFs and coherence of a hammer test",
        description=__doc__.split("\n\n")[0].strip("`") + ".",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("input", metavar="INPUT",
                   help="raw hammer test: HDF5 file, CSV manifest (folder or manifest.csv) or "
                        "UFF time records")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="FRF file to write: .h5/.hdf5, .csv, or .uff/.unv (UFF 58 records)")
    p.add_argument("--uff-binary", action="store_true",
                   help="with --out FILE.uff: binary 58b records instead of ASCII")
    p.add_argument("--form", choices=FORMS, default="accelerance",
                   help="FRF form to store")
    add_processing_arguments(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from .formats.uff import is_uff_path, save_uff_frf, uff_kind

    out = Path(args.out)
    if out.suffix.lower() not in (".h5", ".hdf5", ".csv", ".uff", ".unv"):
        raise DataError(f"--out {out}: FRF files must end in .h5, .hdf5, .csv, .uff or .unv")
    if args.uff_binary and not is_uff_path(out, writing=True):
        raise DataError(f"--uff-binary: --out {out} is not a .uff/.unv file")
    if is_frf_file(Path(args.input)) or (is_uff_path(args.input) and Path(args.input).is_file()
                                         and uff_kind(args.input) == "frf"):
        raise DataError(f"{args.input}: already an FRF file; 'modalid frf' needs a raw test")
    frf = read_frf_input(args.input, args)
    if args.form != frf.form and frf.frequency_hz[0] == 0:
        # integrating to mobility or receptance is undefined at 0 Hz: leave that line out
        frf = frf.band(frf.frequency_hz[1], frf.frequency_hz[-1])
    frf = frf.to_form(args.form)
    if is_uff_path(out, writing=True):
        save_uff_frf(frf, out, binary=args.uff_binary)
    else:
        save_frf(frf, out)
    tau = "none" if frf.exp_window_tau is None else f"{frf.exp_window_tau:.4g} s"
    print(f"{out}: {len(frf.output_labels)} outputs x {len(frf.input_labels)} inputs x "
          f"{frf.frequency_hz.size} lines (every {frf.frequency_hz[1] - frf.frequency_hz[0]:.4g} Hz), "
          f"{frf.form} [{frf.unit}], {frf.estimator}, exponential window tau {tau}, "
          f"{len(frf.rejected)} hit(s) rejected")
    return 0
