"""Optimality of the default planner (issue 12): is the returned gait the best one?

A committed set of targets across every model (turns, lateral and combined moves, 0.05-0.2
body lengths, K = 1-3, and the traps the issue measured), each planned by the default
``gaitopt.plan(swimmer, target, cycles=K, ...)`` and by an exhaustive reference:

* every candidate loop of :func:`gaitopt._guesses.candidate_loops` as a start (``search="none"``,
  all loops, on the default mesh N = 40, at most 150 IPOPT iterations each);
* the same for the symmetric counterparts of the target (the mirror images ``D g`` of every
  symmetry of the problem, :func:`gaitopt._guesses.symmetries`, the inverse ``g^-1``, and
  both), each best gait mapped back (:mod:`gaitopt._search`) and re-solved for the target;
* the two cheapest of these solved again on a finer mesh (N = 80).

The reference energy is the least verified energy found: on N = 80, or of a counterpart on
N = 40 (the same optimum by symmetry; a mapped-back start can fall into another minimum). (Targets 1 and 2 were cached from
an earlier, costlier definition: all loops on N = 80 for the target itself; 800 s for target 2
on the shared machine, which is why the loops now run on N = 40.) Printed per target: the
default's energy over the reference's (goal: <= 1.01), and the wall time of both. The time
of the README's main problem (``problems/stretching_forward.toml``: stretching forward
0.05, default settings) is measured in the same run, and the default's times are given as
multiples of it (goals: median <= 1.5x, slowest <= 4x).

The reference is expensive (minutes per target); it is cached in
``benchmarks/results/optimality_reference.json`` and recomputed only for targets missing
there (``--reference`` only computes missing references, ``--force`` recomputes them; ``--only 1,5``
restricts a run to some targets, for working in pieces).

Run:  python benchmarks/optimality.py [--only I,J,...] [--reference] [--force]
Writes benchmarks/results/optimality.txt (the printed table) and the reference cache.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

import gaitopt
from gaitopt import _search, models
from gaitopt.limits import MAX_STARTS

ROOT = Path(__file__).resolve().parent.parent
OUT = Path(__file__).resolve().parent / "results"
CACHE = OUT / "optimality_reference.json"
REFERENCE_INTERVALS = 80
ALL_STARTS = MAX_STARTS  # more than there are candidate loops (at most 17): every one is a start
REFINED = 2  # the cheapest gaits found on N = 40 that are solved again on N = 80
REFERENCE_IPOPT = {"max_iter": 150}  # starts still unconverged by then end far from the best (measured on targets 1-2)

# (model, target (x, y, theta) in the model's units, cycles K, extra planning options, note).
# Body lengths (Swimmer.length_scale) with default parameters: stretching 2, sliding 1,
# growing 2, telescopic 4, purcell 3.
TARGETS: list[tuple[str, tuple[float, float, float], int, dict, str]] = [
    ("stretching", (0.0, 0.05, 0.0), 1, {}, "lateral 0.025 BL (issue: 39% worse)"),
    # narrow bounds: sigma <= 1.4 (the model's own lower bound pi/12: wider bounds than the
    # model's are refused since session 8; this row had sigma >= 0.15, issue: 1.961 vs 1.439)
    ("stretching", (-0.02, 0.03, 0.2), 2, {"lower": (np.pi / 12, 0.5, 0.5), "upper": (1.4, 1.5, 1.5)}, "combined, narrow bounds"),
    ("stretching", (0.0, 0.0, 0.3), 1, {}, "turn 0.3 rad"),
    ("stretching", (0.1, 0.1, 0.25), 2, {}, "combined 0.07 BL"),
    ("stretching", (0.0, 0.2, 0.0), 3, {}, "lateral 0.1 BL"),
    ("stretching", (0.4, 0.0, 0.0), 3, {}, "forward 0.2 BL"),
    ("sliding", (0.0, 0.05, 0.0), 1, {}, "lateral 0.05 BL"),
    ("sliding", (0.0, 0.0, 0.4), 2, {}, "turn 0.4 rad"),
    ("sliding", (0.05, 0.05, 0.2), 1, {}, "combined 0.07 BL"),
    ("sliding", (0.2, 0.0, 0.0), 3, {}, "forward 0.2 BL"),
    ("growing", (0.0, 0.1, 0.0), 1, {}, "lateral 0.05 BL"),
    ("growing", (0.0, 0.0, 0.5), 2, {}, "turn 0.5 rad"),
    ("growing", (0.1, 0.1, 0.25), 1, {}, "combined 0.07 BL"),
    ("growing", (0.3, 0.0, 0.0), 3, {}, "forward 0.15 BL"),
    ("telescopic", (0.0, 0.08, 0.0), 1, {}, "lateral 0.02 BL (issue: 66% worse)"),
    ("telescopic", (0.0, 0.0, 0.3), 1, {}, "turn 0.3 rad"),
    ("telescopic", (0.2, 0.2, 0.2), 2, {}, "combined 0.07 BL"),
    ("telescopic", (0.0, 0.4, 0.0), 3, {}, "lateral 0.1 BL"),
    ("purcell", (0.15, 0.0, 0.0), 1, {}, "forward 0.05 BL"),
    ("purcell", (0.0, 0.15, 0.0), 2, {}, "lateral 0.05 BL"),
    ("purcell", (0.0, 0.0, 0.3), 1, {}, "turn 0.3 rad"),
    ("purcell", (0.2, 0.2, 0.3), 3, {}, "combined 0.09 BL"),
]


def key(i: int) -> str:
    model, target, cycles, options, _ = TARGETS[i]
    return json.dumps([model, list(target), cycles, {k: list(v) for k, v in options.items()}])


def _best(gaits: list[gaitopt.Gait]) -> gaitopt.Gait | None:
    ok = [g for g in gaits if g.succeeded]
    return min(ok, key=lambda g: g.energy) if ok else None


def reference(i: int) -> dict:
    """The exhaustive reference of target ``i``: all loops, symmetric counterparts, then N = 80."""
    model, target, cycles, options, _ = TARGETS[i]
    t0 = time.perf_counter()
    sw = models.create(model)
    planner = gaitopt.Planner(sw, cycles=cycles, starts=ALL_STARTS, search="none", solver_options=REFERENCE_IPOPT, **options)
    g = np.asarray(target, float)
    counterparts = [("own", g, lambda gait: gait)] + _search.counterparts(planner.problem, g)  # (label, target, map back)
    found, candidates = {}, []
    for label, g2, back in counterparts:
        planner.reset()
        other = planner.solve(g2, throw=False)
        found[label] = other.energy if other.succeeded else None
        if other.succeeded and label != "own":
            planner.reset()
            other = planner.solve(g, initial_guess=back(other), starts=1, throw=False)
            found[f"{label}, mapped back"] = other.energy if other.succeeded else None
        if other.succeeded:
            candidates.append(other)
    # the distinct best minima again on the fine mesh
    fine = gaitopt.Planner(sw, cycles=cycles, intervals=REFERENCE_INTERVALS, search="none", **options)
    refined = []
    for gait in sorted(candidates, key=lambda c: c.energy)[:REFINED]:
        fine.reset()
        refined.append(fine.solve(g, initial_guess=gait, starts=1, throw=False))
    found[f"N = {REFERENCE_INTERVALS}"] = [r.energy if r.succeeded else None for r in refined]
    best = _best(refined) or _best(candidates)
    return {
        "key": key(i),
        "energy": None if best is None else best.energy,
        "found": found,
        "time": time.perf_counter() - t0,
    }


def reference_energy(ref: dict) -> float:
    """The least energy the reference found: on N = 80, or for a counterpart (the same by symmetry)."""
    values = [ref["energy"]] + [v for v in ref["found"].values() if isinstance(v, float)]
    values += [v for vs in ref["found"].values() if isinstance(vs, list) for v in vs if v is not None]
    values = [v for v in values if v is not None]
    return min(values) if values else float("nan")


def default(i: int) -> tuple[gaitopt.Gait, float]:
    model, target, cycles, options, _ = TARGETS[i]
    sw = models.create(model)
    t = time.perf_counter()
    gait = gaitopt.plan(sw, target, cycles=cycles, throw=False, **options)
    return gait, time.perf_counter() - t


def evidence(gait: gaitopt.Gait) -> str:
    ev = gait.optimality
    return "" if ev is None else f"{ev.local_optima} minima"


def main_problem(**overrides: str) -> tuple[gaitopt.Gait, float]:
    """The README's main problem at default settings, as ``gaitopt plan`` solves it (build and solve)."""
    problem = gaitopt.load_problem(ROOT / "problems" / "stretching_forward.toml")
    t = time.perf_counter()
    gait = problem.planner(**overrides).solve(np.asarray(problem.target), throw=False)
    return gait, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description="optimality of the default planner against an exhaustive reference")
    ap.add_argument("--only", default="", help="comma-separated target numbers (1-based); default all")
    ap.add_argument("--reference", action="store_true", help="only compute the missing references of the selected targets")
    ap.add_argument("--force", action="store_true", help="recompute the references of the selected targets")
    args = ap.parse_args()
    selected = [int(v) - 1 for v in args.only.split(",") if v.strip()] or list(range(len(TARGETS)))
    cache = json.loads(CACHE.read_text()) if CACHE.exists() else {}
    OUT.mkdir(exist_ok=True)
    for i in selected:
        if args.force or key(i) not in cache:
            print(f"reference of target {i + 1} ...", flush=True)
            cache[key(i)] = reference(i)
            CACHE.write_text(json.dumps(cache, indent=1))
            print(f"  {cache[key(i)]}", flush=True)
    if args.reference:
        return

    old_gait, old_time = main_problem(search="none")  # the default before the global search
    main_gait, main_time = main_problem()
    lines = [
        "Optimality of the default planner: `python benchmarks/optimality.py`" + (f" --only {args.only}" if args.only else ""),
        f"README main problem (problems/stretching_forward.toml, default settings): energy {main_gait.energy:.6g}, "
        f"{main_gait.status.value}, plan time {main_time:.2f} s (build and solve) in this run; "
        f"without the global search (search='none', the former default): energy {old_gait.energy:.6g}, {old_time:.2f} s "
        f"(ratio {main_time / old_time:.2f}x)",
        "",
        f"{'#':>2} {'model':10s} {'target (x, y, theta)':24s} {'K':>1} {'default E':>10} {'reference E':>11} {'ratio':>7} "
        f"{'t default':>9} {'x main':>6} {'t ref':>6}  status; note",
    ]
    ratios, times = [], []
    for i in selected:
        model, target, cycles, options, note = TARGETS[i]
        gait, wall = default(i)
        ref = cache[key(i)]
        ref_e = reference_energy(ref)
        ratio = gait.energy / ref_e
        if gait.succeeded:
            ratios.append(ratio)
        times.append(wall)
        lines.append(
            f"{i + 1:2d} {model:10s} {str(tuple(target)):24s} {cycles:1d} {gait.energy:10.5g} {ref_e:11.5g} "
            f"{ratio:7.4f} {wall:8.2f}s {wall / main_time:5.2f}x {ref['time']:5.0f}s  {gait.status.value}, {evidence(gait)}; {note}"
            + (f"; options {options}" if options else "")
        )
        print(lines[-1], flush=True)
    worst = max(ratios) if ratios else float("nan")
    lines += [
        "",
        f"energy ratio default / reference: worst {worst:.4f}, {sum(r <= 1.01 for r in ratios)} of {len(selected)} targets within 1% "
        f"({len(selected) - len(ratios)} not optimal); goal: all within 1%",
        f"default plan time / main problem time: median {statistics.median(times) / main_time:.2f}x (goal <= 1.5x), "
        f"slowest {max(times) / main_time:.2f}x (goal <= 4x)",
    ]
    print("\n".join(lines[-3:]))
    name = "optimality.txt" if not args.only else "optimality_partial.txt"
    (OUT / name).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
