"""The default start shape: the model's reference shape s* against a free start (issue 18).

Every problem in ``problems/`` that is meant to succeed, plus Purcell's swimmer to x = 0.1
and the stretching swimmer to x = 0.1, is planned twice with the file's own settings: once
from the reference shape (``start=None``; the problem file's ``start = "reference"``) and
once with ``start="free"`` (the optimiser also chooses s0 = s(T)). Printed per problem:
status, energy, total IPOPT iterations of the runs on the full mesh (the coarse screen not counted), wall-clock solve time (building
included), and the ratios reference / free. A ratio of energies above 1 is what a
reference start costs a user who only wants the cheapest gait.

Run:  python benchmarks/start_shape.py      (writes benchmarks/results/start_shape.txt)
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from gaitopt.problem_file import load_problem

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results" / "start_shape.txt"
PROBLEMS = (
    "stretching_forward", "stretching_turn", "sliding_lateral", "growing_forward",
    "telescopic_combined", "purcell_forward", "nlink4_combined",
)
EXTRA = (("purcell_forward", (0.1, 0.0, 0.0)), ("stretching_forward", (0.1, 0.0, 0.0)))  # larger targets


def run(name: str, target: tuple[float, float, float] | None, start: str | None) -> dict:
    pb = load_problem(ROOT / "problems" / f"{name}.toml")
    t = time.perf_counter()
    gait = pb.planner(start=start).solve(np.asarray(pb.target if target is None else target), throw=False)
    elapsed = time.perf_counter() - t
    return {
        "status": gait.status.value,
        "energy": gait.energy,
        "iterations": gait.solver.total_iterations,
        "time": elapsed,
        "s0": gait.start_shape,
    }


def main() -> None:
    lines: list[str] = []

    def say(text: str = "") -> None:
        print(text, flush=True)
        lines.append(text)

    say("start shape: the reference shape s* (start=None) against start='free'; each problem file's own settings")
    say("(energy over all cycles; iterations: every run on the full mesh, not the global search's coarse screen; time: building and solving, wall clock)")
    say()
    say(f"{'problem':<36s} {'status ref/free':<22s} {'E ref':>10s} {'E free':>10s} {'E ref/free':>10s} "
        f"{'it ref':>7s} {'it free':>7s} {'t ref':>7s} {'t free':>7s}  free s0")
    cases = [(n, None) for n in PROBLEMS] + list(EXTRA)
    ratios = []
    for name, target in cases:
        ref, free = run(name, target, None), run(name, target, "free")
        label = name if target is None else f"{name} to x = {target[0]:g}"
        ratio = ref["energy"] / free["energy"]
        both_ok = ref["status"] == free["status"] == "optimal"
        if both_ok:
            ratios.append((label, ratio, ref["time"] / free["time"]))
        s0 = ", ".join(f"{v:.3g}" for v in free["s0"])
        say(f"{label:<36s} {ref['status'] + '/' + free['status']:<22s} {ref['energy']:10.4g} {free['energy']:10.4g} "
            f"{ratio:10.3f} {ref['iterations']:7d} {free['iterations']:7d} {ref['time']:7.2f} {free['time']:7.2f}  ({s0})")
    say()
    if ratios:
        e = np.array([r[1] for r in ratios])
        tr = np.array([r[2] for r in ratios])
        say(f"over the {len(ratios)} problems where both succeed: energy of the reference start / free start "
            f"min {e.min():.3f}, median {np.median(e):.3f}, max {e.max():.3f}; time reference / free "
            f"min {tr.min():.2f}, median {np.median(tr):.2f}, max {tr.max():.2f}")
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
