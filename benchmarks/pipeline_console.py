"""Wall time of the console command ``modalid pipeline`` in fresh processes (shared by
``bench_pipeline.py`` and ``bench_uncertainty.py``)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def console_time(*options: str, repeat: int = 3) -> float:
    """Best wall time [s] of ``modalid pipeline OPTIONS --out TMP`` over ``repeat`` runs."""
    script = Path(sys.executable).parent / "modalid"
    cmd = [str(script) if script.exists() else shutil.which("modalid"), "pipeline", *options]
    best = float("inf")
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            subprocess.run([*cmd, "--out", os.path.join(tmp, "out")], check=True,
                           capture_output=True)
            best = min(best, time.perf_counter() - t0)
    return best
