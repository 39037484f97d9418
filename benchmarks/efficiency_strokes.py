"""Is the most efficient forward gait the most efficient? Checked against budgeted displacement plans.

Every gait that satisfies the efficiency problem's constraints is a candidate of it, so any
such gait that is more efficient than the efficiency plan's answer shows that answer to be a
local optimum. The candidates here: the farthest forward gaits within an energy budget
(``objective="displacement"``, ``max_energy = k E*`` for ``k`` in ``BUDGETS``, ``E*`` the
efficiency optimum's energy), which may run several strokes per cycle, from the same start
shape, periodic, transverse pinned, T = 1; verified on meshes refined up to ``REFINE`` times.

With the start shape fixed, a gait can leave it, run one efficient stroke several times and
come back: the transit to and from the start (and any turn towards the direction) is then
shared by more strokes, so the efficiency can grow with the number of strokes per cycle.

At ``k = 1`` the budgeted plan must reproduce the answer where that answer is the global
optimum ``eta*`` (a gait with ``E <= E*`` has ``d <= eta* sqrt(E T) <= d*``): a consistency
check of the two formulations, exact for the models whose efficiency has no regularisation
term (the growing model's maximised ratio includes its null-effort term, the budget does not).

The last column is the efficiency plan with ``start="free"``, a relaxation of the fixed start
(the reference shape is one of its choices): an answer below the fixed-start one is a local
optimum of the free-start problem.

For each controllable library model: the efficiency plan's status, efficiency, energy,
strokes per cycle (:func:`strokes`) and time; each budgeted plan's status, efficiency and
strokes; the best verified gain of the budgets above 1; the free-start efficiency plan; the
most efficient loop in any direction (``direction=None``, free start), whose global optimum
bounds them all (the planner's answer to it is a local optimum too).

Run:  python benchmarks/efficiency_strokes.py
Writes benchmarks/results/efficiency_strokes.md and .json; results/efficiency_strokes.txt is its stdout.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import casadi as ca
import numpy as np

import gaitopt
from gaitopt import Status, models

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results"
FORWARD = (1.0, 0.0, 0.0)
BUDGETS = (1.0, 3.0, 6.0)  # energy budgets, in units of the efficiency optimum's energy
REFINE = 4  # mesh refinements allowed to the budgeted plans (their strokes need fine meshes)
PINNED = "zero"  # transverse: no net sideways motion or turn per cycle


def strokes(gait: gaitopt.Gait, samples: int = 4001, retreat: float = 0.05) -> float:
    """Strokes per cycle: the most turning points of any shape variable over one cycle, halved.

    A turning point counts once the variable has retreated from its last extreme by
    ``retreat`` of its range over the cycle, and by at least ``retreat / 100`` of its bound
    span (so that riding a bound, a wiggle of the polynomials or a variable that barely
    moves is not a stroke).
    """
    sw = gait.swimmer
    span = np.asarray(sw.upper, float) - np.asarray(sw.lower, float)
    s, _, _ = gait.sample(np.linspace(0.0, gait.duration, samples))
    counts = []
    for k in range(s.shape[1]):
        x = s[:, k]
        delta = retreat * max(float(np.ptp(x)), span[k] / 100 if np.isfinite(span[k]) else 0.0)
        turns, direction, extreme = 0, 0, x[0]
        for i, v in enumerate(np.concatenate([x, x[1:]])):  # two cycles: the turns of the second, in steady state
            if direction == 0 and abs(v - extreme) > delta:
                direction, extreme = (1 if v > extreme else -1), v
            elif direction * (v - extreme) > 0:
                extreme = v
            elif direction != 0 and abs(v - extreme) > delta:
                turns += i >= x.size
                direction, extreme = -direction, v
        counts.append(turns if delta > 0 else 0)
    return max(counts) / 2


def timed(sw: gaitopt.Swimmer, **options) -> tuple[gaitopt.Gait, float]:
    """One forward plan (transverse pinned, no exception on failure) and its wall-clock time."""
    t = time.perf_counter()
    gait = gaitopt.plan(sw, None, direction=FORWARD, transverse=PINNED, throw=False, **options)
    return gait, time.perf_counter() - t


def summary(gait: gaitopt.Gait, seconds: float) -> dict:
    """The numbers of one plan that the tables report."""
    return {
        "status": gait.status.value,
        "efficiency": gait.efficiency(FORWARD),
        "displacement": float(gait.cycle_displacement[0]),
        "energy": gait.energy_per_cycle,
        "strokes": strokes(gait),
        "intervals": gait.intervals,
        "seconds": seconds,
    }


def run() -> list[dict]:
    """Every controllable model's efficiency plan, its budgeted plans and its free-start plan (printed as they finish)."""
    rows = []
    for name in models.available():
        sw = models.create(name)
        if not gaitopt.controllability(sw).gait_controllable:
            continue
        best, seconds = timed(sw, objective="efficiency", start="reference")  # the default start is free
        row = {"model": name, "optimum": summary(best, seconds), "budgeted": []}
        print(f"{name}: efficiency plan {best.status.value} {best.efficiency(FORWARD):.4g} (E {best.energy_per_cycle:.4g}, "
              f"{row['optimum']['strokes']:g} strokes) in {seconds:.1f} s", flush=True)
        for k in BUDGETS:
            gait, seconds = timed(sw, objective="displacement", max_energy=k * best.energy_per_cycle, refine=REFINE)
            row["budgeted"].append({"budget": k, **summary(gait, seconds)})
            b = row["budgeted"][-1]
            print(f"  E <= {k:g} E*: {b['status']} efficiency {b['efficiency']:.4g}, {b['strokes']:g} strokes, N = {b['intervals']}, "
                  f"{seconds:.1f} s", flush=True)
        free, seconds = timed(sw, objective="efficiency", start="free")
        row["free_start"] = summary(free, seconds)
        print(f"  start free: efficiency plan {free.status.value} {free.efficiency(FORWARD):.4g} in {seconds:.1f} s", flush=True)
        t = time.perf_counter()
        bound = gaitopt.plan(sw, None, objective="efficiency", direction=None, transverse=PINNED, start="free", throw=False)
        row["any_direction"] = {"status": bound.status.value, "efficiency": bound.efficiency(), "seconds": time.perf_counter() - t}
        print(f"  the best loop in any direction, start free: {bound.status.value} {bound.efficiency():.4g}", flush=True)
        rows.append(row)
    return rows


def verified(plan: dict) -> bool:
    """Whether a plan's row (:func:`summary`) is an optimal, verified gait."""
    return plan["status"] == Status.OPTIMAL.value


def write(rows: list[dict]) -> None:
    """The table (``.md``) and the raw numbers (``.json``)."""
    OUT.mkdir(parents=True, exist_ok=True)
    larger = [k for k in BUDGETS if k > 1]
    head = " | ".join(f"E <= {k:g} E*" for k in BUDGETS)
    lines = [
        "# The most efficient forward gait against budgeted displacement plans",
        "",
        f"Run with casadi {ca.__version__} and numpy {np.__version__} (local optima can move with them).",
        "",
        "Command: `python benchmarks/efficiency_strokes.py`. T = 1, start at each model's reference shape,",
        "direction (1, 0, 0), transverse='zero', default parameters and bounds. The efficiency plan is the",
        "default planner's answer (as in `problem_forms.md`); each budget column is the farthest forward gait",
        f"with energy at most k E* (E* the efficiency plan's energy; up to {REFINE} refinements): its efficiency,",
        "strokes per cycle, and its status where it did not verify. A verified budget entry above the efficiency",
        "plan's value is a better gait of the efficiency problem: the plan's answer is then a local optimum.",
        f"Gain: the best verified entry of the budgets {', '.join(f'{k:g}' for k in larger)} over the answer. At k = 1 the",
        "budgeted plan reproduces a global answer. Start free: the efficiency plan with start='free', a relaxation",
        "of the fixed start. Any direction: the most efficient loop with direction=None (|(x, y)|), transverse='zero',",
        "start free, whose global optimum bounds every entry (each forward gait is one of its feasible gaits) and, for a",
        "swimmer that can turn, is the supremum of the forward efficiency (gaitopt.problem); 'yes': above every verified",
        "entry of the row ('NO': the planner's answer in any direction is a local optimum below one of them).",
        "Efficiency = d / sqrt(E T); strokes = most turning points of a shape variable per cycle, halved.",
        "",
        f"| model | efficiency plan (strokes, time) | {head} | gain | start free | any direction (above the row) |",
        "|---|---|" + "---|" * len(BUDGETS) + "---|---|---|",
    ]
    for r in rows:
        o = r["optimum"]
        cells = [f"{b['efficiency']:.4g}, {b['strokes']:g}" + ("" if verified(b) else f" ({b['status']})") for b in r["budgeted"]]
        better = [b["efficiency"] for b in r["budgeted"] if b["budget"] > 1 and verified(b)]
        gain = f"{100 * (max(better) / o['efficiency'] - 1):+.1f}%" if better else "none verified"
        f = r["free_start"]
        plan_text = f"{o['efficiency']:.4g} ({o['strokes']:g}, {o['seconds']:.1f} s)" + ("" if verified(o) else f" {o['status']}")
        free_text = f"{f['efficiency']:.4g}" + ("" if verified(f) else f" ({f['status']})")
        a = r["any_direction"]
        row_values = [p["efficiency"] for p in [o, f, *r["budgeted"]] if verified(p)]
        bounds = all(v <= a["efficiency"] * (1 + 1e-6) for v in row_values)
        any_text = f"{a['efficiency']:.4g} ({'yes' if bounds else 'NO'})" if verified(a) else a["status"]
        lines.append(f"| {r['model']} | {plan_text} | " + " | ".join(cells) + f" | {gain} | {free_text} | {any_text} |")
    text = "\n".join(lines) + "\n"
    (OUT / "efficiency_strokes.md").write_text(text)
    (OUT / "efficiency_strokes.json").write_text(json.dumps(rows, indent=1, allow_nan=False))


def main() -> None:
    """Run, write, print the table."""
    rows = run()
    write(rows)
    print((OUT / "efficiency_strokes.md").read_text())


if __name__ == "__main__":
    main()
