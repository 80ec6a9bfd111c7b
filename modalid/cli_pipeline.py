"""``modalid pipeline [DATASET] [--out DIR]``: hammer tests to the bicycle's stability, in one go.

Runs a pipeline definition (default: the bundled example modalid/data/example/pipeline.toml,
the paper's fork and wheel on the benchmark bicycle; format in datasets/pipeline/README.md):
raw hammer data -> FRFs -> modes (circle fit) -> k_beta_f, k_beta_w, h_W, k_beta, c_beta
-> compliant bicycle -> eigenvalues, critical speeds; writes a Markdown report with its
figures, summary.json, compliance.json and the mode tables to DIR (default pipeline-out).

Nothing is half-written: everything is built in a temporary folder next to DIR and
renamed into place (:class:`modalid.pipeline_report.OutputFolder`). The 95 %
intervals (``--resamples N``, ``--no-uncertainty``) come from
:mod:`modalid.pipeline_uncertainty`.

The chain itself is :func:`modalid.pipeline.run_pipeline`, the files and the report
:mod:`modalid.pipeline_report`; this module parses the arguments and prints the digest.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

from bikemodel.errors import UsageError

from .data import PIPELINE_EXAMPLE

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    import pandas  # noqa: F401 - the run needs it: imported before the figure process forks

    from bikemodel.core.cli import files_backend
    from bikemodel.core.figures import FigureWorkers

    from .pipeline import run_pipeline
    from .pipeline_definition import load_definition
    from .pipeline_figures import FIGURE_MODULES
    from .pipeline_report import (
        OutputFolder,
        _cwd_relative,
        _g,
        check_output_folder,
        output_files,
    )
    from .pipeline_uncertainty import format_interval

    t0 = time.perf_counter()
    files_backend()  # a command draws into files; only entry points choose a backend
    # The warm figure process, before anything is read: it inherits the modules imported
    # so far (numpy, pandas, the chain and its records) and imports matplotlib on the idle
    # core while this process reads the definition and the tests (OutputFolder ends it).
    workers = FigureWorkers(max_workers=8, warm=FIGURE_MODULES)
    try:
        def say(msg: str) -> None:
            print(f"modalid pipeline: {msg}", file=sys.stderr, flush=True)

        out = Path(args.out)
        check_output_folder(out)
        definition = load_definition(args.dataset)
        check_output_folder(out, [Path(definition.source), definition.fork.test_path,
                                  definition.wheel.test_path, definition.stiffness_path,
                                  *([definition.parameters_path] if definition.parameters_path
                                    else [])])
        say(f"definition {_cwd_relative(definition.source)}")
        settings = definition.uncertainty
        if args.no_uncertainty:
            settings = replace(settings, enabled=False)
        elif args.resamples is not None:
            if args.resamples < 2:
                raise UsageError(f"--resamples {args.resamples}: must be at least 2")
            settings = replace(settings, enabled=True, resamples=args.resamples)
        with OutputFolder(out, workers=workers) as folder:
            # the figures are drawn by worker processes as soon as their results exist: the
            # fork's fit during the wheel's, the others during the uncertainty step
            result = run_pipeline(definition, progress=say, uncertainty=settings,
                                  strict=True if args.strict else None,
                                  on_nominal=folder.start_figures,
                                  on_identified=folder.start_component_figure)
            for w in result.warnings:
                say(f"warning: {w}")
            say("writing the report and figures")
            folder.write(result)
        s = result.stability
        print(f"fork lateral mode {result.fork.frequency_hz:.4f} Hz, wheel diametric mode "
              f"{result.wheel.frequency_hz:.4f} Hz")
        c = result.compliance
        print(f"k_beta = {c.k_beta:.1f} N m/rad, c_beta = {c.c_beta:.2f} N m s/rad, "
              f"h_W = {c.h_W:.4f} m")
        u = result.uncertainty
        if u is not None and {"weave_speed", "capsize_speed"} <= set(u.intervals):
            w, c = u.intervals["weave_speed"], u.intervals["capsize_speed"]
            print(f"weave speed {format_interval(w.value, w.half_width, 'm/s')}, capsize speed "
                  f"{format_interval(c.value, c.half_width, 'm/s')} (95 %, {u.resamples} "
                  "resamples)")
        else:
            print(f"weave speed {_g(s.weave_speed, '.4f')} m/s, capsize speed "
                  f"{_g(s.capsize_speed, '.4f')} m/s")
        print(f"wrote {out / 'report.md'} and {len(output_files(result)) - 1} other files "
              f"({time.perf_counter() - t0:.1f} s)")
        return 0
    except BaseException:
        workers.cancel()
        raise


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``pipeline`` sub-command."""
    p = subparsers.add_parser(
        "pipeline",
        help="the main job: hammer tests -> FRFs -> modes -> compliance -> bicycle stability",
        description=__doc__.split("\n\n")[1],
    )
    p.add_argument("dataset", nargs="?", default=None, metavar="DATASET",
                   help="pipeline definition (TOML, or .json); default the bundled example "
                        f"{PIPELINE_EXAMPLE.name} shipped in the package "
                        f"(modalid/data/example)")
    p.add_argument("--out", default="pipeline-out", metavar="DIR",
                   help="output folder (default: pipeline-out in the current folder)")
    unc = p.add_mutually_exclusive_group()
    unc.add_argument("--resamples", type=int, default=None, metavar="N",
                     help="bootstrap resamples of each mode for the 95 %% intervals "
                          "(default: the definition's [uncertainty], else "
                          "200)")
    unc.add_argument("--no-uncertainty", action="store_true",
                     help="skip the uncertainty step (no intervals, no budget)")
    p.add_argument("--strict", action="store_true",
                   help="every plausibility warning (modal vs static stiffness, h_W, k_beta, "
                        "flagged modes) is an error: exit status 2, nothing written")
    p.set_defaults(func=_run)

