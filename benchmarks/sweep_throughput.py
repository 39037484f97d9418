"""Sweep throughput (issue: sweeps at scale).

A 400-target grid (20 x 20 in the plane, |x|, |y| <= 0.04) of the stretching swimmer,
single start, N = 40:
  * plans per second serially and with 2 worker processes (parallel efficiency);
  * against calling gaitopt.plan afresh for every target (measured on 40 of the targets),
    which rebuilds the NLP and cold-starts each time. Target: reuse >= 5x faster.

Run:  python benchmarks/sweep_throughput.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

import gaitopt
from gaitopt.sweeps import load_sweep, sweep

SPEC = """
model = "stretching"
[axes]
x = { from = -0.04, to = 0.04, num = 20 }
y = { from = -0.04, to = 0.04, num = 20 }
[discretisation]
starts = 1
chunk = 20
"""


def main() -> None:
    d = Path(tempfile.mkdtemp())
    (d / "sweep.toml").write_text(SPEC)
    spec = load_sweep(d / "sweep.toml")
    runs = {}
    for workers in (1, 2):
        t = time.perf_counter()
        res = sweep(spec, out=d / f"w{workers}.jsonl", workers=workers, progress=False)
        runs[workers] = (time.perf_counter() - t, res)
    xs = np.linspace(-0.04, 0.04, 20)
    sample = [(x, y) for x in xs[::2] for y in xs[::5]]  # 40 targets spread over the grid
    t = time.perf_counter()
    fresh_ok = 0
    for x, y in sample:
        g = gaitopt.plan(gaitopt.models.stretching(), (x, y, 0.0), starts=1, throw=False)
        fresh_ok += g.succeeded
    fresh = (time.perf_counter() - t) / len(sample)
    rate1 = spec.n_tasks / runs[1][0]
    rate2 = spec.n_tasks / runs[2][0]
    print(f"{spec.n_tasks} targets, stretching, N = 40, single start\n")
    print(f"{'mode':<34s} {'plans/s':>8s} {'failed':>7s}")
    print(f"{'sweep, serial (planner reused)':<34s} {rate1:8.2f} {runs[1][1].failed:7d}")
    print(f"{'sweep, 2 worker processes':<34s} {rate2:8.2f} {runs[2][1].failed:7d}")
    print(f"{'plan() afresh per target (40)':<34s} {1 / fresh:8.2f} {len(sample) - fresh_ok:7d}")
    print(f"\nreuse speed-up over plan() afresh (serial): {rate1 * fresh:.1f}x   (target >= 5x)")
    print(f"parallel speed-up with 2 workers: {rate2 / rate1:.2f}x, parallel efficiency {rate2 / rate1 / 2:.0%}")


if __name__ == "__main__":
    main()
