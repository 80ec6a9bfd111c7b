"""Timings of the uncertainty step of ``modalid pipeline`` (issue 11).

Run ``python benchmarks/bench_uncertainty.py [RESAMPLES]`` (default 200). It prints

(a) the wall time of the console command ``modalid pipeline`` in a fresh process with the
    uncertainty step (the default, RESAMPLES resamples) and with ``--no-uncertainty``,
    best of three each;
(b) in process, best of three: the bootstrap of the fork's lateral and the wheel's
    diametric mode and the propagation (stiffness chain for every sample, the batched
    bicycle call, sensitivities), wall time and CPU time of this process (on a shared
    machine the CPU time is the steadier figure).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from pipeline_console import console_time

from modalid.bootstrap import bootstrap_mode
from modalid.formats.hammer import load_test
from modalid.pipeline import _with_modes, run_pipeline
from modalid.pipeline_uncertainty import UncertaintySettings, propagate


def main() -> None:
    resamples = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    print(f"CPUs available: {len(os.sched_getaffinity(0))}; load average "
          f"{os.getloadavg()[0]:.1f}")
    on = console_time("--resamples", str(resamples))
    off = console_time("--no-uncertainty")
    print(f"(a) modalid pipeline, fresh process: {on:.2f} s with {resamples} resamples, "
          f"{off:.2f} s with --no-uncertainty (best of 3)")
    result = run_pipeline(uncertainty=UncertaintySettings(enabled=False))
    d = result.definition
    tests = {c.spec.role: load_test(c.spec.test_path) for c in (result.fork, result.wheel)}
    fitted = _with_modes(d.stiffness, (result.fork.frequency_hz, result.fork.damping_ratio, ""),
                         (result.wheel.frequency_hz, result.wheel.damping_ratio, ""))
    best: dict[str, tuple[float, float]] = {}

    def keep(name: str, wall: float, cpu: float) -> None:
        w, c = best.get(name, (np.inf, np.inf))
        best[name] = (min(w, wall), min(c, cpu))

    for _ in range(3):
        modes = {}
        for comp in (result.fork, result.wheel):
            t, c = time.perf_counter(), time.process_time()
            modes[comp.spec.role] = bootstrap_mode(
                tests[comp.spec.role], comp.fit, comp.selected, resamples=resamples, rng=1,
                estimator=d.estimator, window=d.window)
            keep(f"bootstrap, {comp.spec.role}", time.perf_counter() - t,
                 time.process_time() - c)
        t, c = time.perf_counter(), time.process_time()
        u = propagate(fitted, modes, parameters=d.parameters, speeds=d.speeds,
                      gravity=d.gravity, nominal_stability=result.stability, rng=2)
        keep("propagation", time.perf_counter() - t, time.process_time() - c)
        for step, sec in u.timings:
            keep(f"  {step}", sec, np.nan)
    print(f"(b) in process, {resamples} resamples (best of 3):")
    for name, (wall, cpu) in best.items():
        cpu_text = "" if not np.isfinite(cpu) else f", CPU {cpu:.2f} s"
        print(f"    {name}: {wall:.2f} s{cpu_text}")
    total = sum(best[k][0] for k in ("bootstrap, fork", "bootstrap, wheel", "propagation"))
    print(f"    total uncertainty step: {total:.2f} s")


if __name__ == "__main__":
    main()
