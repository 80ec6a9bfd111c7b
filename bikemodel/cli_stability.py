"""``bikemodel stability`` and ``bikemodel eigenvalues``: the bicycle against speed.

Both take the same model options: the bicycle (``--params FILE``, default the
benchmark) and its front-assembly compliance, one of

* ``--compliance none|wheel|assembly``: rigid (default), or the paper's two cases;
* ``--compliance-file FILE``: a JSON file with ``k_beta``, ``c_beta``, ``h_W``
  (as written by ``modalid stiffness``);
* ``--k-beta X --h-w Z [--c-beta Y]``: given values; without ``--c-beta`` the
  damping follows eq. 32, ``c_beta = 20 sqrt(k_beta / 2000)``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path

import numpy as np

from .core.fileio import atomic_write
from .eigen import eigen_sweep, speed_grid
from .errors import UsageError
from .parameters import (
    BicycleParameters,
    Compliance,
    damping_from_stiffness,
    load_compliance,
    load_parameters,
)
from .stability import MAX_SPEED, StabilityResult, stability_indexes

__all__ = ["parse_speeds", "register"]


def parse_speeds(text: str) -> tuple[float, float, float]:
    """Parse ``START:STOP:STEP`` [m/s] into floats, checking ``0 <= START < STOP`` and ``STEP > 0``."""
    parts = text.split(":")
    if len(parts) != 3:
        raise UsageError(f"--speeds {text!r}: expected START:STOP:STEP, e.g. 0:10:0.01")
    try:
        start, stop, step = (float(x) for x in parts)
    except ValueError:
        raise UsageError(f"--speeds {text!r}: START, STOP and STEP must be numbers") from None
    if not all(math.isfinite(x) for x in (start, stop, step)):
        raise UsageError(f"--speeds {text!r}: values must be finite")
    if start < 0 or stop <= start:
        raise UsageError(f"--speeds {text!r}: need 0 <= START < STOP")
    if stop > MAX_SPEED:
        raise UsageError(f"--speeds {text!r}: STOP beyond any bicycle (at most "
                         f"{MAX_SPEED:g} m/s)")
    if step <= 0 or step > stop - start:
        raise UsageError(f"--speeds {text!r}: STEP must be positive and at most STOP - START")
    if (stop - start) / step > 1e6:
        raise UsageError(f"--speeds {text!r}: more than a million speeds; use a larger STEP")
    return start, stop, step


def add_model_options(p: argparse.ArgumentParser) -> None:
    """Options choosing the bicycle and its compliance (shared by several commands)."""
    p.add_argument("--params", metavar="FILE",
                   help="bicycle parameter file (JSON, 25 benchmark keys); default: the benchmark")
    p.add_argument("--compliance", choices=("none", "wheel", "assembly"), default=None,
                   help="rigid (none, default), the paper's compliant wheel, or front assembly")
    p.add_argument("--compliance-file", metavar="FILE",
                   help="compliance file (JSON with k_beta, c_beta, h_W)")
    p.add_argument("--k-beta", type=float, metavar="X", help="stiffness k_beta [N m/rad]")
    p.add_argument("--c-beta", type=float, metavar="Y",
                   help="damping c_beta [N m s/rad] (default: eq. 32 from k_beta)")
    p.add_argument("--h-w", type=float, metavar="Z", help="compliance axis height h_W [m]")
    p.add_argument("--gravity", type=float, default=9.81, metavar="G",
                   help="gravitational acceleration [m/s^2] (default 9.81, the benchmark's)")


def model_from_args(args: argparse.Namespace) -> tuple[BicycleParameters, Compliance | None, str]:
    """The bicycle, its compliance (or None) and a short description, from parsed options."""
    params = load_parameters(args.params) if args.params else BicycleParameters.benchmark()
    explicit = any(x is not None for x in (args.k_beta, args.c_beta, args.h_w))
    chosen = [name for name, used in (
        ("--compliance", args.compliance is not None),
        ("--compliance-file", args.compliance_file is not None),
        ("--k-beta/--c-beta/--h-w", explicit),
    ) if used]
    if len(chosen) > 1:
        raise UsageError(f"give only one of {', '.join(chosen)}")
    if not math.isfinite(args.gravity) or not 0 < args.gravity <= 100:
        raise UsageError(f"--gravity must be a positive number of at most 100 m/s^2 (a "
                         f"planet's), not {args.gravity!r}")
    if args.compliance_file:
        comp = load_compliance(args.compliance_file)
        return params, comp, f"compliance from {args.compliance_file}"
    if explicit:
        if args.k_beta is None or args.h_w is None:
            raise UsageError("--k-beta and --h-w are both needed (with --c-beta optional)")
        c_beta = args.c_beta if args.c_beta is not None else damping_from_stiffness(args.k_beta)
        comp = Compliance(k_beta=args.k_beta, c_beta=c_beta, h_W=args.h_w)
        return params, comp, "compliance from the command line"
    if args.compliance == "wheel":
        return params, Compliance.wheel(), "compliant wheel (paper, Fig. 14)"
    if args.compliance == "assembly":
        return params, Compliance.assembly(), "compliant front assembly (paper, Fig. 16)"
    return params, None, "rigid"


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``stability`` and ``eigenvalues`` sub-commands."""
    p = sub.add_parser(
        "stability",
        help="weave, capsize and wobble speeds and the self-stability indexes",
        description="Critical speeds (root-found) and self-stability range and area of a "
        "bicycle, rigid or with front-assembly compliance.",
    )
    add_model_options(p)
    p.add_argument("--speeds", default="0:10:0.01", metavar="START:STOP:STEP",
                   help="speed range studied [m/s]; STEP spaces the plot's speeds and the "
                   "grid of --method grid (default 0:10:0.01)")
    p.add_argument("--method", choices=("algebraic", "grid"), default="algebraic",
                   help="algebraic (default): crossings from the characteristic polynomial, "
                   "none missed; grid: sign changes of the eigenvalues on the STEP grid")
    p.add_argument("--plot", metavar="FILE", help="write the eigenvalue plot (PNG, SVG or PDF)")
    p.add_argument("--modes-plot", metavar="FILE",
                   help="write the mode-shape vector diagrams (Fig. 15) at --modes-speed")
    p.add_argument("--modes-speed", type=float, default=5.0, metavar="V",
                   help="speed of the mode-shape diagrams [m/s] (default 5)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run_stability)

    e = sub.add_parser(
        "eigenvalues",
        help="eigenvalues per speed with their mode labels",
        description="Eigenvalues of the bicycle at each speed, tracked and labelled by mode.",
    )
    add_model_options(e)
    e.add_argument("--speeds", required=True, metavar="START:STOP:STEP",
                   help="speeds [m/s], e.g. 0:10:0.1")
    out = e.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print JSON")
    out.add_argument("--csv", metavar="FILE", help="write a CSV file (use - for standard output)")
    e.set_defaults(func=_run_eigenvalues)


_PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def _check_plot_path(path: str | None, option: str) -> None:
    if path and not path.lower().endswith(_PLOT_SUFFIXES):
        raise UsageError(f"{option} {path!r}: the file name must end in .png, .svg or .pdf")


def _summary(result: StabilityResult, description: str, comp: Compliance | None) -> str:
    def fmt(x: float, unit: str) -> str:
        return f"{x:.6f} {unit}" if math.isfinite(x) else "none in range"

    lines = [f"model: {description}"]
    if comp is not None:
        lines.append(f"  k_beta = {comp.k_beta:g} N m/rad, c_beta = {comp.c_beta:g} N m s/rad, "
                     f"h_W = {comp.h_W:g} m")
    lines += [
        f"speed range studied: {result.v_min:g} to {result.v_max:g} m/s",
        f"weave speed v_w:     {fmt(result.weave_speed, 'm/s')}",
        f"capsize speed v_c:   {fmt(result.capsize_speed, 'm/s')}",
        f"self-stable range:   {fmt(result.stable_range, 'm/s')}",
        f"self-stable area:    {fmt(result.stable_area, 'm/s^2')}",
        f"weave forms at:      {fmt(result.weave_formation_speed, 'm/s')}",
    ]
    if result.compliant:
        if result.wobble_speeds:
            speeds = ", ".join(f"{x:.4f}" for x in result.wobble_speeds)
            lines.append(f"wobble changes stability at: {speeds} m/s")
        else:
            lines.append("wobble: no change of stability in the range")
        if result.wobble_unstable_in_range:
            lines.append("warning: wobble is unstable inside the weave-capsize range, so the "
                         "bicycle is not self-stable there")
    return "\n".join(lines)


def _run_stability(args: argparse.Namespace) -> int:
    start, stop, step = parse_speeds(args.speeds)
    _check_plot_path(args.plot, "--plot")
    _check_plot_path(args.modes_plot, "--modes-plot")
    if args.plot and args.modes_plot and Path(args.plot).absolute() == Path(
            args.modes_plot).absolute():
        raise UsageError(f"--plot and --modes-plot name the same file {args.plot!r}")
    if not (math.isfinite(args.modes_speed) and start <= args.modes_speed <= stop):
        raise UsageError(f"--modes-speed {args.modes_speed} lies outside --speeds "
                         f"{start:g}-{stop:g} m/s")
    params, comp, description = model_from_args(args)
    result = stability_indexes(params, compliance=comp, v_min=start, v_max=stop, dv=step,
                               g=args.gravity, method=args.method)
    if args.plot or args.modes_plot:
        _write_plots(args, params, comp, result, speed_grid(start, stop, step), description)
    if args.json:
        out = result.to_dict()
        out["model"] = description
        out["compliance"] = comp.to_dict() if comp else None
        print(json.dumps(out, indent=2))
    else:
        print(_summary(result, description, comp))
        for path in (args.plot, args.modes_plot):
            if path:
                print(f"wrote {path}")
    return 0


def _write_plots(args, params, comp, result, speeds, description) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from .core.figures import save_figure
    from .plots import eigenvalue_figure, plot_mode_shapes

    if len(speeds) > 20001:
        speeds = np.linspace(speeds[0], speeds[-1], 20001)
    sweep = eigen_sweep(params, speeds, compliance=comp, g=args.gravity)
    if args.plot:
        save_figure(eigenvalue_figure(sweep, result=result, title=f"Eigenvalues: {description}"),
                    args.plot)
    if args.modes_plot:
        if not speeds[0] <= args.modes_speed <= speeds[-1]:
            raise UsageError(f"--modes-speed {args.modes_speed} lies outside --speeds")
        save_figure(plot_mode_shapes(sweep, args.modes_speed), args.modes_plot)


def _run_eigenvalues(args: argparse.Namespace) -> int:
    start, stop, step = parse_speeds(args.speeds)
    params, comp, description = model_from_args(args)
    speeds = speed_grid(start, stop, step)
    sweep = eigen_sweep(params, speeds, compliance=comp, g=args.gravity)
    if args.json:
        out = {
            "model": description,
            "speeds": sweep.speeds.tolist(),
            "labels": list(sweep.labels),
            "real": sweep.eigenvalues.real.tolist(),
            "imag": sweep.eigenvalues.imag.tolist(),
        }
        print(json.dumps(out))
        return 0
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["speed [m/s]", "mode", "real [1/s]", "imag [1/s]"])
    for i, v in enumerate(sweep.speeds):
        for j, name in enumerate(sweep.labels):
            lam = sweep.eigenvalues[i, j]
            writer.writerow([f"{v:.10g}", name, f"{lam.real:.12g}", f"{lam.imag:.12g}"])
    if args.csv and args.csv != "-":
        with atomic_write(args.csv, newline="") as fh:
            fh.write(buf.getvalue())
        print(f"wrote {args.csv} ({len(sweep.speeds)} speeds x {len(sweep.labels)} roots)")
    else:
        sys.stdout.write(buf.getvalue())
    return 0

