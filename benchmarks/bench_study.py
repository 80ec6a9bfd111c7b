"""Speed and memory of the paper's three factorial campaigns (768 designs).

Each design is analysed from 0 to 10 m/s (the default algebraic path) with
weave, capsize and wobble speeds and the self-stability area
(:func:`bikemodel.stability.analyse_designs`), designs handled ``chunk`` at a time
by ``workers`` threads (default 1, the algebraic path's). Target (issue 5): under 5 s
on a 2-core machine, memory bounded by the chunk size.

Run: ``python benchmarks/bench_study.py [--workers N] [--chunk N] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

from bikemodel.study import (
    compliance_campaign,
    least_influential,
    rigid_campaign,
    run_campaigns,
    run_study,
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--chunk", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"cpus: {os.cpu_count()}, workers: {args.workers or 1}, "
          f"chunk: {args.chunk}")
    # Warm-up (imports, LAPACK initialisation), not timed.
    run_study(rigid_campaign(v_max=1.0, dv=0.1), chunk=args.chunk, workers=args.workers)

    best = float("inf")
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        res = run_campaigns(["rigid", "wheel", "assembly"], chunk=args.chunk,
                            workers=args.workers)
        best = min(best, time.perf_counter() - t0)
    n = sum(len(r.table) for r in res.values())
    print(f"all three campaigns: {n} designs x 1001 speeds, best of {args.repeat}: "
          f"{best:.2f} s ({1e3 * best / n:.2f} ms/design)")

    rigid = res["rigid"]
    drop = least_influential(rigid)
    for name, defn in (("rigid", rigid_campaign()),
                       ("wheel", compliance_campaign("wheel", rigid_campaign(), drop)),
                       ("assembly", compliance_campaign("assembly", rigid_campaign(), drop))):
        t0 = time.perf_counter()
        run_study(defn, chunk=args.chunk, workers=args.workers)
        print(f"  {name:<9} 256 designs: {time.perf_counter() - t0:.2f} s")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory of the process: {rss:.0f} MB")


if __name__ == "__main__":
    main()
