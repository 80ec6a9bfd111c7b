"""Timings of ``modalid pipeline`` on the bundled example (issues 4, 8 and 11).

Run ``python benchmarks/bench_pipeline.py``. It prints

(a) the wall time of the console command ``modalid pipeline --out DIR`` in a fresh
    process (imports, the whole chain, the figures drawn by the warm figure process's
    children as soon as their results exist, the report), with ``--no-uncertainty`` and
    with the default 200 resamples, best and median of ten and five runs, the packages
    byte-compiled first as an installed wheel is (:func:`pipeline_console.compile_packages`),
    with the load average, a pure-Python loop's time and the time to fault in 200 MB of
    fresh pages, to say how fast the machine ran (the same runs take 30-70 % longer at
    times on the project's virtual machines, and it is the page faults, which imports,
    forks and allocations all pay, that vary: the loop hardly does);
(b) the steps of :func:`modalid.pipeline.run_pipeline` in-process (as recorded in
    ``PipelineResult.timings``), best of three;
(c) writing the outputs of one result with the figures drawn one after the other and by
    forked workers, best of three.
"""

from __future__ import annotations

import os
import tempfile
import time

import matplotlib
from pipeline_console import compile_packages, console_times, memory_speed, python_speed

from modalid.pipeline import run_pipeline
from modalid.pipeline_report import write_output_folder


def main() -> None:
    matplotlib.use("Agg")
    print(f"CPUs available: {len(os.sched_getaffinity(0))}; load average "
          f"{os.getloadavg()[0]:.1f}")
    compile_packages()
    loop, memory = python_speed(), memory_speed()
    off, on = console_times("--no-uncertainty", repeat=10), console_times(repeat=5)
    print(f"(a) modalid pipeline, fresh process: --no-uncertainty best {off[0]:.2f} s, "
          f"median {off[len(off) // 2]:.2f} s of {len(off)}; with the uncertainty step "
          f"(200 resamples) best {on[0]:.2f} s, median {on[len(on) // 2]:.2f} s of {len(on)}; "
          f"reference loop {loop:.3f} s, 200 MB of fresh pages {memory:.3f} s")
    steps: dict[str, float] = {}
    write = {True: float("inf"), False: float("inf")}
    for _ in range(3):
        result = run_pipeline()
        for step, sec in result.timings:
            steps[step] = min(steps.get(step, float("inf")), sec)
        for parallel in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                write_output_folder(result, os.path.join(tmp, "out"), parallel=parallel)
                write[parallel] = min(write[parallel], time.perf_counter() - t0)
    print("(b) in-process, best of 3:")
    for step, sec in steps.items():
        print(f"    {step:<24} {sec:6.3f} s")
    print(f"(c) figures, report and files: {write[False]:.3f} s drawn in turn, "
          f"{write[True]:.3f} s by forked workers (best of 3)")


if __name__ == "__main__":
    main()
