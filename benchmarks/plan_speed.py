"""Planner speed and memory (issue: the gait planner).

For each two-link model, N = 40, d = 3, a forward target of 0.05 body lengths:
  * first plan() call, building included, single start (target: < 1 s);
  * re-solve of a built Planner for 20 nearby targets, median (target: < 0.1 s), warm-started
    from the previous primal-dual solution;
  * the same first call with the multi-start default (4 starts);
  * peak memory (max RSS of a fresh process) of a plan at N = 200 (target: < 500 MB).

Run:  python benchmarks/plan_speed.py
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import time

import numpy as np

import gaitopt
from gaitopt import models

MODELS = ("stretching", "sliding", "growing", "telescopic")


def target_for(sw: gaitopt.Swimmer) -> np.ndarray:
    return np.array([0.05 * sw.length_scale, 0.0, 0.0])


def peak_memory(name: str, intervals: int) -> float:
    code = (
        "import resource, gaitopt, numpy as np\n"
        f"sw = gaitopt.models.create({name!r})\n"
        f"g = gaitopt.plan(sw, (0.05 * sw.length_scale, 0, 0), intervals={intervals}, starts=1, refine=0, throw=False)\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    rows = []
    for name in MODELS:
        sw = models.create(name)
        target = target_for(sw)
        t = time.perf_counter()
        planner = gaitopt.Planner(sw, starts=1)
        gait = planner.solve(target)
        first = time.perf_counter() - t
        rng = np.random.default_rng(0)
        times, iters = [], []
        for _ in range(20):
            near = target * (1 + 0.1 * rng.uniform(-1, 1)) + np.array([0, 0.002, 0.01]) * rng.uniform(-1, 1, 3)
            t = time.perf_counter()
            g = planner.solve(near)
            times.append(time.perf_counter() - t)
            iters.append(g.iterations)
        t = time.perf_counter()
        multi = gaitopt.plan(sw, target)
        t_multi = time.perf_counter() - t
        rows.append(dict(
            model=name, first=first, build=planner.build_time, first_iterations=gait.iterations, status=gait.status.value,
            resolve_median=statistics.median(times), resolve_iterations=statistics.median(iters),
            multi=t_multi, multi_starts=multi.stats["starts"], multi_converged=multi.stats["converged"],
            multi_energy=multi.energy, single_energy=gait.energy, intervals_used=multi.intervals,
            memory_mb=peak_memory(name, 200),
        ))
    print(f"{'model':<11s} {'first [s]':>9s} {'(build)':>8s} {'iters':>5s} {'re-solve med [s]':>16s} {'iters':>5s} "
          f"{'4 starts [s]':>12s} {'conv':>4s} {'E 1 start':>10s} {'E 4 starts':>10s} {'RSS N=200 [MB]':>14s}")
    for r in rows:
        print(f"{r['model']:<11s} {r['first']:9.3f} {r['build']:8.3f} {r['first_iterations']:5d} {r['resolve_median']:16.3f} "
              f"{r['resolve_iterations']:5.0f} {r['multi']:12.3f} {r['multi_converged']:>2d}/{r['multi_starts']:<1d} "
              f"{r['single_energy']:10.4g} {r['multi_energy']:10.4g} {r['memory_mb']:14.0f}")
    print("\nratios to the targets (> 1 meets it): first < 1 s, re-solve < 0.1 s, memory < 500 MB")
    for r in rows:
        print(f"  {r['model']:<11s} first {1.0 / r['first']:.2f}x   re-solve {0.1 / r['resolve_median']:.2f}x   memory {500 / r['memory_mb']:.2f}x")
    if "--json" in sys.argv:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
