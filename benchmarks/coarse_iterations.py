"""The coarse screen's iteration limit against the optimum of large targets.

The default global search (:mod:`gaitopt._search`) first solves every candidate loop on a
coarse mesh (N = 12) with loose tolerances and an iteration limit,
``gaitopt._search.COARSE_OPTIONS["max_iter"]``, then refines the best few. A loop stopped by
the limit is ranked by an unconverged energy, so the best basin can be dropped before it is
refined; a loop run to convergence on N = 12 can also rank above one that is better on the
full mesh. This script plans large targets (0.125-0.5 body lengths, a turn of 1.5 rad, and
compare_models.py's combined move of Purcell's swimmer of body length 2, K = 1) with the
default ``gaitopt.plan(swimmer, target)`` and the screen's limit set to each of ``--limits``
in turn, and prints the energy, the final mesh size and the wall time, and the README's main
problem with each limit for scale (after one solve to warm up).

Run:  python benchmarks/coarse_iterations.py [--limits 100,200,300]
Writes benchmarks/results/coarse_iterations.txt.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import gaitopt
from gaitopt import _search, models

ROOT = Path(__file__).resolve().parent.parent
OUT = Path(__file__).resolve().parent / "results"

# (model, its parameters, target (x, y, theta) in the model's units); body lengths with default
# parameters: stretching 2, sliding 1, growing 2, telescopic 4, purcell 3
SHORT_PURCELL = {"link_lengths": (2 / 3, 2 / 3, 2 / 3)}  # compare_models.py's, body length 2
TARGETS: list[tuple[str, dict, tuple[float, float, float]]] = [
    ("stretching", {}, (0.5, 0.0, 0.0)),
    ("stretching", {}, (0.7, 0.0, 0.0)),
    ("stretching", {}, (0.8, 0.0, 0.0)),
    ("stretching", {}, (0.0, 0.3, 0.0)),
    ("stretching", {}, (0.0, 0.0, 1.5)),
    ("sliding", {}, (0.5, 0.0, 0.0)),
    ("purcell", {}, (0.5, 0.0, 0.0)),
    ("purcell", SHORT_PURCELL, (0.1, 0.1, 0.25)),
    ("telescopic", {}, (0.5, 0.0, 0.0)),
    ("growing", {}, (0.5, 0.0, 0.0)),
]


def timed_plan(model: str, parameters: dict, target: tuple[float, float, float]) -> tuple[gaitopt.Gait, float]:
    """The default plan of ``target`` (build and solve), never raising on a failed solve."""
    t = time.perf_counter()
    gait = gaitopt.plan(models.create(model, **parameters), target, throw=False)
    return gait, time.perf_counter() - t


def main_problem() -> tuple[gaitopt.Gait, float]:
    """The README's main problem at default settings, as ``gaitopt plan`` solves it."""
    problem = gaitopt.load_problem(ROOT / "problems" / "stretching_forward.toml")
    t = time.perf_counter()
    gait = problem.planner().solve(np.asarray(problem.target), throw=False)
    return gait, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description="the coarse screen's iteration limit against large targets' optima")
    ap.add_argument("--limits", default="100,200,300", help="comma-separated values of the screen's max_iter")
    args = ap.parse_args()
    limits = [int(v) for v in args.limits.split(",")]
    shipped = _search.COARSE_OPTIONS["max_iter"]
    results: dict[int, list[tuple[gaitopt.Gait, float]]] = {}
    mains: dict[int, tuple[gaitopt.Gait, float]] = {}
    main_problem()  # warm-up: the first solve of a process pays for loading and first calls
    try:
        for limit in limits:
            _search.COARSE_OPTIONS["max_iter"] = limit
            mains[limit] = main_problem()
            results[limit] = []
            for model, parameters, target in TARGETS:
                results[limit].append(timed_plan(model, parameters, target))
                gait, wall = results[limit][-1]
                print(f"max_iter {limit}: {model} {parameters or ''} {target}: E {gait.energy:.6g}, N {len(gait.mesh) - 1}, {wall:.1f} s", flush=True)
    finally:
        _search.COARSE_OPTIONS["max_iter"] = shipped

    lines = [
        f"The coarse screen's iteration limit (shipped: {shipped}): `python benchmarks/coarse_iterations.py --limits {args.limits}`",
        "Default gaitopt.plan(model, target) (K = 1); energy, final mesh N, status, wall time (build and solve).",
        "README main problem (problems/stretching_forward.toml): "
        + "; ".join(f"max_iter {lim}: E {g.energy:.6g}, {w:.2f} s" for lim, (g, w) in mains.items()),
        "",
        f"{'model':10s} {'target':18s} " + " ".join(f"{'E @' + str(lim):>10} {'N':>4} {'s':>6}" for lim in limits) + "  best / E @first",
    ]
    for row, (model, parameters, target) in enumerate(TARGETS):
        cells, energies = [], []
        for lim in limits:
            gait, wall = results[lim][row]
            energies.append(gait.energy if gait.succeeded else np.inf)
            mark = "" if gait.succeeded else "!"
            cells.append(f"{gait.energy:10.5g}{mark} {len(gait.mesh) - 1:4d} {wall:6.1f}")
        name = model + ("*" if parameters else "")
        lines.append(f"{name:10s} {str(target):18s} " + " ".join(cells) + f"  {min(energies) / energies[0]:.4f}")
    lines += ["", f"* links of {SHORT_PURCELL['link_lengths'][0]:.4g} (body length 2, as in compare_models.py). "
              "! marks a failed solve. Timings vary by some tens of percent between runs on this machine."]
    text = "\n".join(lines)
    print(text)
    OUT.mkdir(exist_ok=True)
    (OUT / "coarse_iterations.txt").write_text(text + "\n")


if __name__ == "__main__":
    main()
