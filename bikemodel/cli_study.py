"""``bikemodel study``: the paper's factorial campaigns, or a study file, and their ranking.

::

    bikemodel study [--campaign rigid|wheel|assembly|all | --study FILE]
                    [--out DIR] [--plot] [--json] [--criterion area|range|range+area]
    bikemodel study --sobol N [--seed S] [--no-area] [--out DIR] [--plot] [--json]

``--campaign`` runs the built-in Table 4 campaigns (default ``all``); the
compliance campaigns replace the rigid campaign's least influential factor, so
``wheel`` or ``assembly`` alone still run the rigid campaign first. ``--study``
runs one TOML/JSON study file (schema in ``datasets/studies/README.md``). With
``--out`` every study's results go to DIR (``<name>_results.csv``/``.h5``,
``<name>_correlation.csv``, ``<name>_effects.csv``, ``<name>_ranking.csv``) and,
with ``--plot``, its figures (PNG). A progress bar goes to standard error. ``--sobol N`` (or a study file with a
``[sobol]`` section) runs the Sobol sensitivity study instead (:mod:`bikemodel.cli_sobol`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .cli_sobol import is_sobol_file, run_sobol_command
from .core.fileio import atomic_path, json_ready
from .errors import UsageError
from .study import (
    CAMPAIGNS,
    CRITERIA,
    INDEXES,
    StudyResult,
    correlation_table,
    effects_table,
    least_influential,
    load_study_file,
    ranking,
    rigid_campaign,
    run_campaigns,
    run_study,
)

if TYPE_CHECKING:
    from tqdm import tqdm

    from .core.figures import FigureWorkers

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study`` sub-command."""
    p = sub.add_parser(
        "study",
        help="factorial stability studies (the paper's Table 4 campaigns or a study file)",
        description="Run a full-factorial (or fractional / random) design of bicycle "
        "parameters, compute weave and capsize speeds and the self-stability range and "
        "area of every run, and rank the factors by correlation and effects.",
    )
    which = p.add_mutually_exclusive_group()
    which.add_argument("--campaign", choices=(*CAMPAIGNS, "all"), default=None,
                       help="built-in campaign of the paper (default: all)")
    which.add_argument("--study", metavar="FILE", help="study file (.toml or .json); with a "
                       "[sobol] section, a Sobol study")
    p.add_argument("--sobol", metavar="N", help="Sobol sensitivity study with N base samples "
                   "(a power of 2; N (d + 2) designs) instead of a factorial campaign")
    p.add_argument("--seed", type=int, default=None, help="seed of the Sobol study")
    p.add_argument("--no-area", action="store_true",
                   help="Sobol study without the self-stability area (faster)")
    p.add_argument("--out", metavar="DIR", help="folder for results (CSV, HDF5) and figures")
    p.add_argument("--plot", action="store_true", help="also write the figures (needs --out)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--criterion", choices=CRITERIA, default="area",
                   help="how the least influential factor is chosen (default: area, the "
                   "index the paper calls more reliable)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="threads for the analysis (default 1: the algebraic critical speeds "
                   "are short numpy passes that threads only slow down)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar and no progress lines while drawing figures")
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.sobol is not None or is_sobol_file(args.study):
        if args.campaign:
            raise UsageError("--sobol and --campaign exclude each other")
        return run_sobol_command(args)
    if args.plot and not args.out:
        raise UsageError("--plot needs --out DIR to write the figures into")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, not {args.workers}")
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None and out_dir.exists() and not out_dir.is_dir():
        raise UsageError(f"--out {out_dir}: exists and is not a folder")
    if args.study:
        defn = load_study_file(args.study)
        total = len(defn.design_matrix())
        with _bar(total, args.quiet) as bar:
            results = {defn.name: run_study(defn, workers=args.workers, progress=bar.update)}
    else:
        choice = args.campaign or "all"
        names = list(CAMPAIGNS) if choice == "all" else [choice]
        n_rigid = len(rigid_campaign().design_matrix())
        total = n_rigid * (len(names) + (0 if "rigid" in names else 1))
        with _bar(total, args.quiet) as bar:
            results = run_campaigns(names, workers=args.workers, criterion=args.criterion,
                                    progress=bar.update)
    files: dict[str, dict[str, str]] = {}
    if out_dir is not None:
        from .core.figures import FigureWorkers

        # every campaign's figures go to one set of workers, drawn while the next
        # campaign's files are written; waited for before anything is printed
        with FigureWorkers(max_workers=4) as workers:
            for name, res in results.items():
                files[name] = {k: str(v) for k, v in _write(
                    res, out_dir, args.plot, quiet=args.quiet, workers=workers).items()}
    if args.json:
        print(json.dumps({name: _summary_dict(res, args.criterion, files.get(name, {}))
                          for name, res in results.items()}, indent=2, allow_nan=False))
    else:
        for name, res in results.items():
            print(_summary_text(res, args.criterion))
            for path in files.get(name, {}).values():
                print(f"  wrote {path}")
            print()
    return 0


def _bar(total: int, quiet: bool) -> tqdm:
    from tqdm import tqdm

    # no monitor thread: the figures are drawn by forked workers, which a threaded
    # process does not start (bikemodel.core.figures.FigureWorkers)
    tqdm.monitor_interval = 0
    return tqdm(total=total, unit="run", desc="study", file=sys.stderr, disable=quiet,
                leave=False)


def _write(res: StudyResult, folder: Path, plot: bool, *, quiet: bool = False,
           workers: FigureWorkers | None = None) -> dict[str, Path]:
    from .studyio import save_study

    out: dict[str, Path] = dict(save_study(res, folder))
    name = res.definition.name
    tables = {
        "correlation": correlation_table(res),
        "effects": _flat_effects(effects_table(res)),
        "ranking": ranking(res),
    }
    for kind, df in tables.items():
        path = folder / f"{name}_{kind}.csv"
        with atomic_path(path) as tmp:
            df.to_csv(tmp, float_format="%.8g")
        out[kind] = path
    if plot:
        from .study_plots import save_study_figures

        def drawing(name: str) -> None:  # a figure takes seconds: say which one
            if not quiet:
                print(f"bikemodel study: drawing {folder / name}", file=sys.stderr, flush=True)

        out.update(save_study_figures(res, folder, progress=drawing, workers=workers))
    return out


def _flat_effects(eff: Any) -> Any:
    flat = eff.copy()
    units = {"stable_area": "m/s^2"}
    flat.columns = [f"{idx}_{what}" + (f" [{units.get(idx, 'm/s')}]" if what == "effect" else
                                        " [-]") for idx, what in eff.columns]
    return flat


def _summary_dict(res: StudyResult, criterion: str, files: dict[str, str]) -> dict[str, Any]:
    t = res.table
    rk = ranking(res, criterion=criterion)
    corr = correlation_table(res)
    return {
        "study": res.definition.name,
        "description": res.definition.description,
        "runs": len(t),
        "replaced": res.definition.replaced or None,
        "flags": {f: int(t[f].sum()) for f in ("no_stable_range", "wobble_unstable")},
        "extended_range": int(t["extended_range"].sum()),
        "flagged_runs": res.definition.flagged,
        "mean": {i: json_ready(t[i].mean()) for i in INDEXES},
        "least_influential": least_influential(res, criterion=criterion),
        "criterion": criterion,
        "ranking": [
            {"factor": f, "label": row["label"],
             **{k: json_ready(row[k]) for k in rk.columns if k != "label"}}
            for f, row in rk.iterrows()
        ],
        "correlation": {f: {i: json_ready(corr.loc[f, i]) for i in INDEXES} for f in corr.index},
        "files": files,
        "version": res.version,
    }


def _summary_text(res: StudyResult, criterion: str) -> str:
    d = res.definition
    t = res.table
    rk = ranking(res, criterion=criterion)
    lines = [f"study {d.name}: {len(t)} runs" + (f" - {d.description}" if d.description else "")]
    if d.replaced:
        lines.append(f"  compliance factor replaces {d.replaced!r}")
    flags = ", ".join(f"{f} {int(t[f].sum())}" for f in ("no_stable_range", "wobble_unstable"))
    lines.append(f"  flagged runs: {flags} (statistics: {d.flagged}); "
                 f"swept beyond {d.v_max:g} m/s: {int(t['extended_range'].sum())}")
    lines.append("  mean " + ", ".join(f"{i} {t[i].mean():.4f}" for i in INDEXES))
    lines.append(f"  ranking by influence on self-stability (criterion: {criterion}):")
    lines.append(f"    {'#':>2} {'factor':<10} {'rho_range':>9} {'rho_area':>9} "
                 f"{'effect_range':>12} {'share_range':>11} {'share_area':>10}")
    for k, (f, row) in enumerate(rk.iterrows(), start=1):
        lines.append(
            f"    {k:>2} {row['label']:<10} {row['rho_range']:>9.3f} {row['rho_area']:>9.3f} "
            f"{row['effect_range']:>9.3f} m/s {100 * row['share_range']:>10.1f}% "
            f"{100 * row['share_area']:>9.1f}%"
        )
    lines.append(f"  least influential: {least_influential(res, criterion=criterion)}")
    return "\n".join(lines)
