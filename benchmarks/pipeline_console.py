"""Wall time of the console command ``modalid pipeline`` in fresh processes (shared by
``bench_pipeline.py`` and ``bench_uncertainty.py``)."""

from __future__ import annotations

import compileall
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def compile_packages() -> None:
    """Byte-compile ``modalid`` and ``bikemodel`` where they are imported from.

    An installed wheel is compiled by pip at install time; an editable checkout is
    compiled by its first run, unless ``PYTHONDONTWRITEBYTECODE`` is set (as on the
    project's machines), when every run compiles ~60 modules again (~0.2 s). The timings
    are of the installed case.
    """
    import bikemodel
    import modalid

    for pkg in (modalid, bikemodel):
        compileall.compile_dir(os.path.dirname(pkg.__file__), quiet=1)


def python_speed() -> float:
    """Seconds for a fixed pure-Python loop (in cache: it does not see the slow spells of
    memory that the pipeline suffers, see :func:`memory_speed`)."""
    t0 = time.perf_counter()
    s = 0
    for i in range(3_000_000):
        s += i
    return time.perf_counter() - t0


def memory_speed() -> float:
    """Seconds to allocate and fill 200 MB: fresh pages, each a page fault, which on the
    project's virtual machines costs anywhere from 0.1 to 0.5 s here. Imports, forks and
    the figures' allocations pay the same faults, so the pipeline's time follows this far
    more than :func:`python_speed`."""
    import mmap

    import numpy as np

    t0 = time.perf_counter()
    m = mmap.mmap(-1, 200 * 2**20)        # anonymous: fresh pages, returned on close
    a = np.frombuffer(m, dtype=np.uint8)
    a[::4096] = 1                          # one write a page
    t = time.perf_counter() - t0
    del a
    m.close()
    return t


def console_times(*options: str, repeat: int = 3) -> list[float]:
    """Wall times [s] of ``repeat`` runs of ``modalid pipeline OPTIONS --out TMP``, sorted."""
    script = Path(sys.executable).parent / "modalid"
    cmd = [str(script) if script.exists() else shutil.which("modalid"), "pipeline", *options]
    times = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run([*cmd, "--out", os.path.join(tmp, "out")], check=True,
                           capture_output=True)
            times.append(time.perf_counter() - t0)
    return sorted(times)


def console_time(*options: str, repeat: int = 3) -> float:
    """Best wall time [s] of ``modalid pipeline OPTIONS --out TMP`` over ``repeat`` runs."""
    return console_times(*options, repeat=repeat)[0]
