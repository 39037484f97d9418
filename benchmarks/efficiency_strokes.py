"""Is the most efficient forward gait the most efficient? Checked against budgeted displacement plans.

Every gait that satisfies the efficiency problem's constraints is a candidate of it, so any
such gait that is more efficient than the efficiency plan's answer shows that answer to be a
local optimum. The candidates here: the farthest forward gaits within an energy budget
(``objective="displacement"``, ``max_energy = k E*`` for ``k`` in ``BUDGETS``, ``E*`` the
efficiency optimum's energy), which may run several strokes per cycle, from the same start
shape, periodic, transverse pinned, T = 1; verified on meshes refined up to ``REFINE`` times.

With the start shape fixed, a gait can leave it, run one efficient stroke several times and
come back: the transit to and from the start (and any turn towards the direction) is then
shared by more strokes, so the efficiency can grow with the number of strokes per cycle,
towards that of the best stroke anywhere in shape space. The last column is that
comparison's other end: the efficiency plan with ``start="free"`` (no transit).

For each controllable library model: the efficiency plan's efficiency, energy, strokes per
cycle (the most reversals of any shape variable's rate, halved) and time; each budgeted
plan's status, efficiency and strokes; the free-start efficiency plan.

Run:  python benchmarks/efficiency_strokes.py
Writes benchmarks/results/efficiency_strokes.md, .json and .txt (this script's stdout).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import gaitopt
from gaitopt import models

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results"
FORWARD = (1.0, 0.0, 0.0)
BUDGETS = (1.0, 3.0, 6.0)  # energy budgets, in units of the efficiency optimum's energy
REFINE = 4  # mesh refinements allowed to the budgeted plans (their strokes need fine meshes)


def strokes(gait: gaitopt.Gait, samples: int = 4001, retreat: float = 0.05) -> float:
    """Strokes per cycle: the most turning points of any shape variable over one cycle, halved.

    A turning point counts once the variable has retreated from its last extreme by
    ``retreat`` of its range over the cycle (so that riding a bound, or a wiggle of the
    polynomials, is not a stroke).
    """
    s, _, _ = gait.sample(np.linspace(0.0, gait.duration, samples))
    counts = []
    for k in range(s.shape[1]):
        x = s[:, k]
        delta = retreat * float(np.ptp(x))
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
    t = time.perf_counter()
    gait = gaitopt.plan(sw, None, direction=FORWARD, transverse="zero", throw=False, **options)
    return gait, time.perf_counter() - t


def summary(gait: gaitopt.Gait, seconds: float) -> dict:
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
    rows = []
    for name in models.available():
        sw = models.create(name)
        if not gaitopt.controllability(sw).gait_controllable:
            continue
        best, seconds = timed(sw, objective="efficiency")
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
        rows.append(row)
    return rows


def write(rows: list[dict]) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    head = " | ".join(f"E <= {k:g} E*" for k in BUDGETS)
    lines = [
        "# The most efficient forward gait against budgeted displacement plans",
        "",
        "Command: `python benchmarks/efficiency_strokes.py`. T = 1, start at each model's reference shape,",
        "direction (1, 0, 0), transverse='zero', default parameters and bounds. The efficiency plan is the",
        "default planner's answer (as in `problem_forms.md`); each budget column is the farthest forward gait",
        f"with energy at most k E* (E* the efficiency plan's energy; up to {REFINE} refinements): its efficiency,",
        "strokes per cycle, and whether it verified. A verified budget entry above the efficiency plan's",
        "value is a better gait of the efficiency problem: the plan's answer is then a local optimum.",
        "The last column: the efficiency plan with start='free' (no transit from the reference shape).",
        "Efficiency = d / sqrt(E T); strokes = most reversals of a shape rate per cycle, halved.",
        "",
        f"| model | efficiency plan (strokes, time) | {head} | best verified gain | start free |",
        "|---|---|" + "---|" * len(BUDGETS) + "---|---|",
    ]
    for r in rows:
        o = r["optimum"]
        cells = []
        verified = [b["efficiency"] for b in r["budgeted"] if b["status"] == "optimal"]
        for b in r["budgeted"]:
            mark = "" if b["status"] == "optimal" else f" ({b['status']})"
            cells.append(f"{b['efficiency']:.4g}, {b['strokes']:g}{mark}")
        gain = max(verified, default=float("nan")) / o["efficiency"] - 1
        gain_text = f"{100 * gain:+.1f}%" if np.isfinite(gain) else "none verified"
        f = r["free_start"]
        free_text = f"{f['efficiency']:.4g}" + ("" if f["status"] == "optimal" else f" ({f['status']})")
        lines.append(
            f"| {r['model']} | {o['efficiency']:.4g} ({o['strokes']:g}, {o['seconds']:.1f} s) | " + " | ".join(cells)
            + f" | {gain_text} | {free_text} |"
        )
    text = "\n".join(lines) + "\n"
    (OUT / "efficiency_strokes.md").write_text(text)
    (OUT / "efficiency_strokes.json").write_text(json.dumps(rows, indent=1))


def main() -> None:
    rows = run()
    write(rows)
    print((OUT / "efficiency_strokes.md").read_text())


if __name__ == "__main__":
    main()
