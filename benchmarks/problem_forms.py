"""The most efficient and the fastest forward gait of every model, and the speed of those plans.

1. Table: for every gait-controllable library model (default parameters, start at the
   reference shape, T = 1), the most efficient forward gait (``objective="efficiency"``,
   ``direction=(1, 0, 0)``, ``transverse="zero"``), the same with ``start="free"`` (GSP's
   problem: the loop anywhere in shape space; from a fixed start the efficiency generally has
   no maximiser, see :mod:`gaitopt.problem`) and the fastest one under the rate bound
   ``|u_i| <= 2`` (``objective="displacement"``, same direction): efficiency ``d / sqrt(E T)``,
   speed ``d / T``, energy per cycle, the final mesh (every plan starts from the default 40
   intervals and refines where verification asks for it), and the loop's size: its metric length
   ``L = int sqrt(u^T M u) dt`` and its extent (the largest range of a shape variable, as a
   fraction of that variable's bound span). Each plan is timed serially and with
   ``threads=THREADS``, each the fastest of ``REPEATS`` runs (and their median), as ratios to the main
   problem timed the same way, alternately with that plan's runs (the goal: <= 3).
   The efficiency plans compile by default (``compile=None``); the run uses an empty cache of
   compiled libraries and times each efficiency plan's first run (which compiles, for a model's
   first) apart from the timed runs.
   A third efficiency row: the free start with ``search="growth"`` (the best loop's optimum
   grown to ``d >= 1.5 d*`` and freed); a fourth: the most efficient loop in any direction
   (``direction=None``, ``transverse="zero"``, free start), whose global optimum bounds every
   forward answer (each forward gait is one of its feasible gaits) and, for a swimmer that can
   turn, is the forward efficiency's supremum (:mod:`gaitopt.problem`).
2. Figure: efficiency against metric length for Purcell's, the sliding and the stretching swimmer:
   the energy-optimal forward gaits to a row of distances (each a feasible gait of the
   efficiency problem), with the efficiency optimum (fixed start) marked, by the default search
   and by ``search="growth"``, and the bound of the best loop in any direction.
3. Speed goal: each new problem file (``problems/purcell_most_efficient.toml``,
   ``stretching_fastest_turn.toml``, ``purcell_free_stroke.toml``) planned in this run, its
   time divided by that of the README's main problem (``problems/stretching_forward.toml``),
   each the fastest of ``REPEATS`` runs including the NLP build, the two alternated. Goal: <= 3.

Run:  python benchmarks/problem_forms.py
Writes benchmarks/results/problem_forms.md, problem_forms.png, problem_forms.json and problem_forms.txt.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

import gaitopt
from gaitopt import models
from gaitopt.planner import check_planner, split_options
from gaitopt.problem import unit_weights

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results"
FORWARD = (1.0, 0.0, 0.0)
ANY_DIRECTION = "most efficient in any direction, free start"
RATE = 2.0
FIGURE_MODELS = ("purcell", "sliding", "stretching")
FRACTIONS = np.linspace(0.15, 1.6, 7)  # distances of the energy-optimal family, in units of the efficiency optimum's
NEW_PROBLEMS = ("purcell_most_efficient", "stretching_fastest_turn", "purcell_free_stroke")
MAIN = "stretching_forward"  # the README's main problem
REPEATS = 3
THREADS = 2  # this machine's cores


def metric_length(gait: gaitopt.Gait, samples: int = 2001) -> float:
    """``int_0^T sqrt(u^T M(s) u) dt`` of one cycle (trapezoidal rule on a fine grid)."""
    sw = gait.swimmer
    t = np.linspace(0.0, gait.duration, samples)
    s, u, _ = gait.sample(t)
    M = np.asarray(sw.metric_function.map(samples)(s.T)).T.reshape(samples, sw.n_shape, sw.n_shape)
    speed = np.sqrt(np.maximum(np.einsum("ti,tij,tj->t", u, M, u), 0.0))
    return float(np.trapezoid(speed, t))


def extent(gait: gaitopt.Gait) -> float:
    """The largest range of a shape variable over the gait, as a fraction of its bound span."""
    sw = gait.swimmer
    s = gait.shapes
    return float(np.max((s.max(axis=0) - s.min(axis=0)) / (np.asarray(sw.upper) - np.asarray(sw.lower))))


def displacement(gait: gaitopt.Gait) -> float:
    """``d`` of one cycle: along the gait's direction, or ``|(x, y)|`` without one."""
    g = gait.cycle_displacement
    return float(np.hypot(g[0], g[1])) if gait.direction is None else float(unit_weights(np.asarray(gait.direction, float)) @ g)  # as Gait.efficiency


def row(name: str, form: str, gait: gaitopt.Gait) -> dict:
    return {
        "model": name,
        "form": form,
        "status": gait.status.value,
        "displacement": displacement(gait),
        "efficiency": gait.efficiency(),
        "speed": displacement(gait) / gait.duration,
        "energy": gait.energy_per_cycle,
        "metric_length": metric_length(gait),
        "extent": extent(gait),
        "intervals": gait.intervals,
    }


def timed_against_main(run: Callable[[], gaitopt.Gait], threads: int = 1) -> tuple[list[float], list[float], gaitopt.Gait]:
    """The times of ``REPEATS`` runs of ``run`` and of as many of the main problem (with
    ``threads``), alternated, and the last run's gait (each run finds the same one).

    One run varies by up to 30% on this machine, and its speed drifts over the half hour of
    this benchmark (session 20, by hand: the same plan's IPOPT iterations took 2.4 to 5.7 ms
    within minutes; the main problem's medians 2.06-3.45 s in one run); a ratio to the main
    problem timed next to it is not that drift's. The other load on the machine only slows a
    run down, so the fastest run is the estimate of a plan's own time (as ``timeit``'s); the
    medians are reported too.
    """
    main, times, gait = [], [], None
    for _ in range(REPEATS):
        t = time.perf_counter()
        gaitopt.solve_problem(ROOT / "problems" / f"{MAIN}.toml", threads=threads)
        main.append(time.perf_counter() - t)
        t = time.perf_counter()
        gait = run()
        times.append(time.perf_counter() - t)
    return times, main, gait


def timing(times: list[float], main: list[float], suffix: str = "") -> dict:
    """A row's timing fields: its fastest run and median, the main problem's, and the two ratios."""
    return {
        f"seconds{suffix}": min(times), f"seconds_median{suffix}": float(np.median(times)), f"seconds_all{suffix}": times,
        f"main_seconds{suffix}": min(main), f"main_seconds_median{suffix}": float(np.median(main)), f"main_seconds_all{suffix}": main,
        f"ratio{suffix}": min(times) / min(main), f"ratio_median{suffix}": float(np.median(times) / np.median(main)),
    }


def timed_plan(sw: gaitopt.Swimmer, options: dict) -> tuple[list[float], list[float], gaitopt.Gait]:
    """:func:`timed_against_main` of ``gaitopt.plan(sw, None, **options)``."""
    return timed_against_main(lambda: gaitopt.plan(sw, None, throw=False, **options), options.get("threads", 1))


def table_rows() -> list[dict]:
    """Every plan twice, serial and with ``threads=THREADS``; ratios to the main problem timed alternately with it."""
    rows = []
    for name in models.available():
        sw = models.create(name)
        if not gaitopt.controllability(sw).gait_controllable:
            continue
        for form, options in (
            ("most efficient", {"objective": "efficiency", "start": "reference"}),  # the default start is free
            ("most efficient, free start", {"objective": "efficiency", "start": "free"}),
            ("most efficient, free start, growth", {"objective": "efficiency", "start": "free", "search": "growth"}),
            (ANY_DIRECTION, {"objective": "efficiency", "start": "free", "direction": None}),
            (f"fastest, |u| <= {RATE:g}", {"objective": "displacement", "max_rate": RATE}),
        ):
            options = {"direction": FORWARD, "transverse": "zero", **options}
            first = None
            if options["objective"] == "efficiency":  # compiled by default: the first plan of a model compiles (fresh cache)
                t = time.perf_counter()
                gaitopt.plan(sw, None, throw=False, **options)
                first = time.perf_counter() - t
            times, main, gait = timed_plan(sw, options)
            rows.append({**row(name, form, gait), **timing(times, main)})
            rows[-1]["seconds_first"] = first
            rows[-1]["compiled"] = check_planner(*split_options(sw, options)).compile  # the planner's choice, without building its NLP
            times, main, threaded = timed_plan(sw, {**options, "threads": THREADS})
            rows[-1].update(timing(times, main, "_threads"))
            rows[-1]["threads_same"] = bool(threaded.status == gait.status and threaded.efficiency() == rows[-1]["efficiency"])
            print(f"  {name:11s} {form:18s} {rows[-1]['status']:20s} efficiency {rows[-1]['efficiency']:.4g}  speed {rows[-1]['speed']:.4g}"
                  f"  {rows[-1]['seconds']:.2f} s ({rows[-1]['ratio']:.2f}x), threads {rows[-1]['seconds_threads']:.2f} s", flush=True)
    return rows


def figure_data() -> dict:
    data = {}
    for name in FIGURE_MODELS:
        sw = models.create(name)
        best = gaitopt.plan(sw, None, objective="efficiency", direction=FORWARD, transverse="zero", start="reference")
        grown = gaitopt.plan(sw, None, objective="efficiency", direction=FORWARD, transverse="zero", start="reference", search="growth", throw=False)
        bound = gaitopt.plan(sw, None, objective="efficiency", direction=None, transverse="zero", start="free", throw=False)
        planner = gaitopt.Planner(sw)
        family = []
        for d in FRACTIONS * best.cycle_displacement[0]:
            gait = planner.solve((d, 0.0, 0.0), throw=False)
            if gait.succeeded:
                family.append({"distance": float(d), "efficiency": gait.efficiency(FORWARD), "metric_length": metric_length(gait)})
        data[name] = {
            "optimum": {"efficiency": best.efficiency(), "metric_length": metric_length(best)},
            "growth": {"status": grown.status.value, "efficiency": grown.efficiency(), "metric_length": metric_length(grown), "distance": float(grown.cycle_displacement[0]),
                       "unverified": bool(grown.optimality is not None and grown.optimality.unverified),
                       "runs": [{"intervals": r.intervals, "status": r.ipopt_status, "iterations": r.iterations, "objective": r.objective, "label": r.label} for r in grown.solver.runs]},
            "energy_optimal": family,
            "any_direction": {"status": bound.status.value, "efficiency": bound.efficiency(), "metric_length": metric_length(bound),
                              "displacement": [float(v) for v in bound.cycle_displacement]},
        }
        top = max((f["efficiency"] for f in family), default=float("nan"))
        print(f"  {name}: optimum {best.efficiency():.4g}, with search='growth' {grown.efficiency():.4g} ({grown.status.value}); "
              f"energy-optimal family up to {top:.4g}; any direction {bound.efficiency():.4g} ({bound.status.value})", flush=True)
    return data


def _best_run(runs: list[dict]) -> str:
    """The best converged run of a failed plan, as text (its efficiency is minus the objective)."""
    ok = [r for r in runs if r["status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")]
    if not ok:
        return "none converged"
    r = min(ok, key=lambda r: r["objective"])
    return f"{-r['objective']:.4g} on N = {r['intervals']}, failed verification; {len(runs)} runs"


def _bound_text(d: dict, family: list[dict]) -> str:
    """The figure's bound, the best loop in any direction, and whether every plotted gait lies below it."""
    b = d["any_direction"]
    if b["status"] != "optimal":
        return f"; the best loop in any direction: {b['status']}."
    x, y, _ = b["displacement"]
    plotted = [f["efficiency"] for f in family] + [d["optimum"]["efficiency"]]
    if d["growth"]["status"] == "optimal":
        plotted.append(d["growth"]["efficiency"])
    below = all(e <= b["efficiency"] * (1 + 1e-6) for e in plotted)
    return (f"; the best loop in any direction (free start) {b['efficiency']:.4g}, moving along ({x:.3g}, {y:.3g}), "
            f"above every gait plotted: {'yes' if below else 'NO'}.")


def speed_goal() -> dict:
    """Each new problem file timed alternately with the main problem; the main problem's own times (the first of them) for the text."""
    out: dict = {"reference": {"problem": MAIN}, "problems": []}
    for stem in NEW_PROBLEMS:
        times, main, gait = timed_against_main(lambda: gaitopt.solve_problem(ROOT / "problems" / f"{stem}.toml"))
        out["problems"].append({"problem": stem, "status": gait.status.value, **timing(times, main)})
        p = out["problems"][-1]
        print(f"  {stem}: {p['seconds']:.2f} s = {p['ratio']:.2f} x the main problem ({p['main_seconds']:.2f} s)", flush=True)
    return out


def main_times(rows: list[dict], speed: dict) -> None:
    """The range of the main problem's fastest runs over the run (serial and threaded), into ``speed["reference"]``."""
    serial = [r["main_seconds"] for r in rows] + [p["main_seconds"] for p in speed["problems"]]
    threaded = [r["main_seconds_threads"] for r in rows]
    speed["reference"].update(seconds=(min(serial), float(np.median(serial)), max(serial)), seconds_threads=(min(threaded), float(np.median(threaded)), max(threaded)))


def _span(seconds: tuple[float, float, float]) -> str:
    """``(min, median, max)`` as text: ``median (min-max)``."""
    return f"{seconds[1]:.2f} ({seconds[0]:.2f}-{seconds[2]:.2f})"


def write(rows: list[dict], fig: dict, speed: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    OUT.mkdir(parents=True, exist_ok=True)
    lines = [
        "# The most efficient and the fastest forward gait of every model",
        "",
        f"Run with casadi {ca.__version__} and numpy {np.__version__} (local optima can move with them).",
        "",
        "Command: `python benchmarks/problem_forms.py`. T = 1, start at each model's reference shape, default",
        f"parameters and bounds (free start: start='free'); forward = direction (1, 0, 0) with transverse='zero'; fastest under |u_i| <= {RATE:g};",
        "in any direction: direction=None (d = |(x, y)|) with transverse='zero' (no net rotation), whose global optimum bounds every forward row's",
        "efficiency (each forward gait is one of its feasible gaits; the planner's answer is a local optimum, so a row above it shows it local).",
        "Efficiency = d / sqrt(E T); metric length = int sqrt(u^T M u) dt; extent = largest range of a shape",
        "variable over its bound span. Every plan starts on the default 40 intervals; N is the final mesh.",
        f"Time: the fastest of {REPEATS} plans, build included (the machine's other load only slows a run down); ratio: to the fastest of {REPEATS}",
        f"runs of the main problem `problems/{speed['reference']['problem']}.toml` timed alternately with that row's plans (its fastest runs",
        f"{_span(speed['reference']['seconds'])} s over this run: the machine's speed drifts; goal <= 3); 'of medians': the ratio of the two medians.",
        f"The last columns: the same with `threads={THREADS}`, against the main problem with `threads={THREADS}`",
        f"({_span(speed['reference']['seconds_threads'])} s); every threaded plan found the same gait: "
        f"{'yes' if all(r['threads_same'] for r in rows) else 'NO'}.",
        "C: compiled C by default (`compile=None`: the efficiency's search, where a C compiler is found). The libraries",
        "of this run are compiled afresh (an empty `GAITOPT_CACHE`): 'first run' is each efficiency plan's first run,",
        "which for a model's first efficiency plan includes compiling its libraries (Purcell's were compiled by",
        "`purcell_most_efficient.toml` above; every start and mesh shares them); 'time' is the fastest of the runs after it.",
        "",
        f"| model | gait | status | efficiency | speed | energy | metric length | extent | N | C | first run (s) | time (s) | ratio | of medians "
        f"| threads={THREADS} (s) | ratio | of medians |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        first = "-" if r["seconds_first"] is None else f"{r['seconds_first']:.2f}"
        lines.append(
            f"| {r['model']} | {r['form']} | {r['status']} | {r['efficiency']:.4g} | {r['speed']:.4g} | {r['energy']:.4g} | "
            f"{r['metric_length']:.4g} | {r['extent']:.3f} | {r['intervals']} | {'yes' if r['compiled'] else 'no'} | {first} | "
            f"{r['seconds']:.2f} | {r['ratio']:.2f} | {r['ratio_median']:.2f} | {r['seconds_threads']:.2f} | {r['ratio_threads']:.2f} | {r['ratio_median_threads']:.2f} |"
        )
    lines += ["", "## Efficiency against loop size (the figure)", ""]
    for name, d in fig.items():
        fam = d["energy_optimal"]
        top = max(fam, key=lambda f: f["efficiency"]) if fam else None
        lines.append(
            f"- {name}: efficiency optimum {d['optimum']['efficiency']:.4g}, with `search=\"growth\"` "
            + (f"{d['growth']['efficiency']:.4g} (d = {d['growth']['distance']:.3g}" + (
                "; the search's best, as the grown gait was verified on no mesh: " + _best_run(d["growth"]["runs"]) + ")" if d["growth"].get("unverified") else ")")
               if d["growth"]["status"] == "optimal" else
               f"{d['growth']['status']} (its best converged run: " + _best_run(d["growth"]["runs"]) + ")")
            + f"; the best of {len(fam)} energy-optimal gaits"
            + (f" {top['efficiency']:.4g} (to x = {top['distance']:.3g})" if top else ": none verified")
            + _bound_text(d, fam)
        )
    ref = speed["reference"]
    lines += [
        "",
        f"## Speed goal (each the fastest of {REPEATS} runs, build included, alternated with the main problem's; goal <= 3x)",
        "",
        f"Main problem `problems/{ref['problem']}.toml`: its fastest runs {_span(ref['seconds'])} s over this run.",
        "",
        "| problem | status | time (s) | main problem (s) | ratio | of medians |",
        "|---|---|---|---|---|---|",
    ]
    for p in speed["problems"]:
        lines.append(f"| `problems/{p['problem']}.toml` | {p['status']} | {p['seconds']:.2f} | {p['main_seconds']:.2f} | {p['ratio']:.2f} | {p['ratio_median']:.2f} |")
    text = "\n".join(lines) + "\n"
    (OUT / "problem_forms.md").write_text(text)
    (OUT / "problem_forms.txt").write_text(text)
    (OUT / "problem_forms.json").write_text(json.dumps({"table": rows, "figure": fig, "speed": speed}, indent=1))

    figure, axes = plt.subplots(1, len(fig), figsize=(5 * len(fig), 4))
    for ax, (name, d) in zip(np.atleast_1d(axes), fig.items()):
        fam = d["energy_optimal"]
        ax.plot([f["metric_length"] for f in fam], [f["efficiency"] for f in fam], "o-", label="energy-optimal gaits to x = d (T = 1)")
        ax.plot(d["optimum"]["metric_length"], d["optimum"]["efficiency"], "*", ms=16, label="efficiency optimum")
        if d["growth"]["status"] == "optimal":  # a failed plan has no optimum to mark (the table says so)
            ax.plot(d["growth"]["metric_length"], d["growth"]["efficiency"], "P", ms=12, label='efficiency optimum, search="growth"')
        if d["any_direction"]["status"] == "optimal":
            ax.axhline(d["any_direction"]["efficiency"], ls="--", c="k", lw=1, label="bound: the best loop in any direction (free start)")
        ax.set_xlabel("metric length of the loop, int sqrt(u^T M u) dt")
        ax.set_ylabel("efficiency d / sqrt(E T)")
        ax.set_title(name)
        ax.set_ylim(top=1.4 * max([d["any_direction"]["efficiency"]] * (d["any_direction"]["status"] == "optimal") + [f["efficiency"] for f in fam] + [d["optimum"]["efficiency"]]))
        ax.legend(loc="upper left", fontsize="small")
    figure.tight_layout()
    figure.savefig(OUT / "problem_forms.png", dpi=120)


def main() -> None:
    os.environ["GAITOPT_CACHE"] = tempfile.mkdtemp(prefix="gaitopt-bench-cache-")  # every compile of this run is timed
    print("speed goal: the main problem and the problem files", flush=True)
    speed = speed_goal()
    print("table: most efficient and fastest forward gaits", flush=True)
    rows = table_rows()
    main_times(rows, speed)
    print("figure: efficiency against loop size", flush=True)
    fig = figure_data()
    write(rows, fig, speed)
    print((OUT / "problem_forms.md").read_text())


if __name__ == "__main__":
    main()
