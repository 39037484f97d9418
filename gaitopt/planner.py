"""Plan optimal gaits (cheapest to a target, fastest, most efficient, free strokes): build the NLP once, solve it many times.

The path of a planning call, from :func:`plan` to the verified :class:`~gaitopt.Gait`:

1. ``Planner(swimmer, **options)`` splits the options (:func:`split_options`) into a checked
   ``PlanningProblem``, ``Discretisation`` and ``SolverOptions``, and builds the base :class:`_Stage`.
2. ``solve(target)`` checks the target, computes ``g_c`` and runs the current stage's starts (a given
   gait or a warm start, then bracket loops); converged runs are verified, cheapest first.
3. A run that converged but failed verification is solved again, from itself, on a refined mesh (a new stage).
4. The chosen run becomes the one ``Gait``, with its verification and ``SolverReport``; a failed
   status raises ``PlanningError(gait.failure(), gait=gait)`` unless ``throw=False``.
"""

from __future__ import annotations

import heapq
import queue
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, fields, replace
from typing import Any, Mapping, Sequence

import casadi as ca
import numpy as np

from . import _compiled as compiled, _guesses as guesses, _interrupt as interrupt, _parallel, _search, lie, se2
from ._callbacks import Progress, StopWhen, print_progress
from ._interval import IntervalKernels
from ._optimality import STILL_SEARCH, OptimalityEvidence, Search
from .body import Swimmer, check_integer
from .controllability import controllability
from .errors import InputError, PlanningError, UncontrollableError, UnknownNameError
from .gait import Gait, SolverReport, StartReport, Status, Verification
from .limits import MIN_LOOP_DISPLACEMENT, check_target_reach
from .options import Discretisation, SolverOptions
from .problem import EndCondition, PlanningProblem, cycle_displacement, make_problem, validate_target
from ._transcription import Transcription
from .verification import interval_defects, verify_polynomials

_IPOPT_DEFAULTS: dict[str, Any] = {
    "tol": 1e-10,
    "constr_viol_tol": 1e-10,
    "acceptable_tol": 1e-7,
    "acceptable_constr_viol_tol": 1e-9,
    "max_iter": 300,
    "print_level": 0,
    "sb": "yes",
    "mu_strategy": "adaptive",
}
# Warm start from a previous primal-dual solution: start close to the central path. A warm
# start that needs more than a few tens of iterations has usually lost its branch of local
# minima (the optimum moved to another family of loops); a fresh loop from the brackets
# is then cheaper, so the warm solve is capped and falls back on one.
# The barrier restarts at mu = 1e-3 with bound pushes to match: from a tiny mu an iterate
# that rides its bounds can take only tiny steps towards a moved target (measured: median
# 10-18 instead of 15-24 IPOPT iterations for 10% target changes, far fewer fallbacks).
_WARM: dict[str, Any] = {
    "max_iter": 50,
    "warm_start_init_point": "yes",
    "mu_init": 1e-3,
    "warm_start_bound_push": 1e-3,
    "warm_start_bound_frac": 1e-3,
    "warm_start_slack_bound_push": 1e-3,
    "warm_start_slack_bound_frac": 1e-3,
    "warm_start_mult_bound_push": 1e-3,
}
# Re-solve of a maximised objective (displacement, efficiency) on a refined mesh, from the
# gait that failed verification, resampled: nearly feasible and nearly optimal, riding the
# same bounds (also the half mesh's optima re-solved on the full mesh, _search.every_loop).
# IPOPT's default barrier restarts at mu = 0.1, pushes it off its bounds, and nothing in a
# linear or ratio objective pulls it back (sliding's most efficient forward gait: 300
# iterations to a violation of 0.58 from a start violating 2.7e-5). So the barrier starts at
# mu = 1e-7: monotone (_REFINE; from 1e-4 it found a spurious optimum of stretching's), or,
# for the efficiency, adaptive but never above mu_max = 1e-6, with bound pushes to match
# (_REFINE_EFFICIENCY, session 22). The monotone barrier's iterate can creep for a hundred
# iterations once mu falls to 3e-11 (stretching's fixed start, N = 112: 157 iterations for
# 0.04% of efficiency). Measured over 26 efficiency plans (the 18 of
# benchmarks/problem_forms.py, the free start's growth for six models, the fixed start's for
# stretching and Purcell), the capped adaptive barrier against the monotone one: no answer
# lower by more than 0.02%, five higher (sliding's free-start growth 0.1591 against 0.1262,
# verified on 88 intervals; stretching's fixed-start growth 0.1275 in 13 s against the
# search's 0.1181 after 52 s, its grown gait stopped at the iteration limit on 453 intervals;
# Purcell's fixed-start growth 0.05175 against 0.04952, telescopic's fixed start 0.07544
# against 0.07534, growing's free start 0.83274 against 0.83208), stretching's free-start
# growth in 6.5 s against 9.3 s (two refinements, not three), 91 s against 137 s in all. A
# mu_max of 1e-5 made stretching's and telescopic's fixed starts refine once more and its
# free-start growth fall back to the search's 0.1240; without the small bound pushes sliding's
# growth kept 0.1262. The displacement within an energy budget keeps the monotone barrier: with
# the capped one (benchmarks/efficiency_strokes.py, session 22) sliding's farthest gait within
# 6 E* stopped at the iteration limit on 158 intervals (monotone: verified on 161 in 6.8 s), and
# by hand stretching's within 6 x 23.56 on 348 (monotone: verified on 351). An energy to a
# target keeps the default barrier first (measured: a monotone barrier made growing's re-solves in
# benchmarks/plan_speed.py take 30 instead of 22 iterations, on a mesh of 54 instead of 46
# intervals); either way the other barrier is the fallback. Multipliers do not carry over
# to the new mesh, so this is not _WARM.
_REFINE: dict[str, Any] = {"mu_strategy": "monotone", "mu_init": 1e-7}
_REFINE_EFFICIENCY: dict[str, Any] = {"mu_strategy": "adaptive", "mu_init": 1e-7, "mu_max": 1e-6, "bound_push": 1e-7, "bound_frac": 1e-7}
# The displacement's re-solves on a refined mesh creep towards their optimum with short steps
# (a gait of several strokes per cycle within an energy budget, resampled from a mesh that did
# not resolve it: IPOPT's first primal infeasibility was 12 on stretching's 198 intervals), so
# their iteration limit, and that of the half mesh's optima re-solved on the full mesh
# (_search.every_loop), is 1000 instead of 300 (the user's max_iter still rules). Measured
# (session 26, benchmarks/efficiency_strokes.py's budgets): stretching within 3 and 6 x 23.92
# and sliding within 6 x 1.516 stopped at 300 on 198, 307 and 160 intervals, both barriers,
# in 27, 50 and 25 s; with 1000 they verified on 253, 349 and 160 in 30, 54 and 29 s (368,
# 719 and 569 iterations on the mesh that had failed). Within 3 x 23.56 the same plan had
# verified after 298.
_REFINE_DISPLACEMENT: dict[str, Any] = {**_REFINE, "max_iter": 1000}


# The efficiency's re-solve on a refined mesh, started from the failed gait's primal and dual
# values: every interval of the refined mesh lies in one of the old mesh, so the old
# multipliers carry over (Transcription.refined_multipliers) and the barrier need not find
# them again. The capped barrier of _REFINE_EFFICIENCY, with warm-start pushes to match; the
# cold re-solve is the fallback. Measured (session 26, 10 efficiency plans: each model's fixed
# or free start, with and without search="growth"): 727 iterations of re-solves on refined
# meshes against 1044, 8.8 s against 16.8 s; stretching's fixed start 61 against 226
# (0.11811 against 0.11815: a nearby optimum of the same mesh), its free-start growth 229
# against 253, telescopic's fixed start 49 against 70 (0.07534 against 0.07544), its
# fixed-start growth 241 against 266 (0.1277 against 0.1275); the other five the same optima.
# A monotone barrier from mu = 1e-9 took 1485 (stretching's free-start growth hit the
# iteration limit on 88 intervals).
_REFINE_CARRIED: dict[str, Any] = {
    **_REFINE_EFFICIENCY,
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-7,
    "warm_start_bound_frac": 1e-7,
    "warm_start_slack_bound_push": 1e-7,
    "warm_start_slack_bound_frac": 1e-7,
    "warm_start_mult_bound_push": 1e-7,
}


def _refine_options(problem: PlanningProblem) -> dict[str, Any]:
    """IPOPT's options of a re-solve on a refined mesh (see _REFINE)."""
    if problem.objective == "displacement":
        return _REFINE_DISPLACEMENT
    return _REFINE_EFFICIENCY if problem.objective == "efficiency" else _REFINE


# Secant predictor of a warm start: used when the new target continues the last step (the
# cosine of the two steps at least _SECANT_MIN_COS, at most _SECANT_MAX_STEP times as long).
_SECANT_MIN_COS = 0.9
_SECANT_MAX_STEP = 1.5
_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# A re-solve on a refined mesh moves the energy by the mesh's error (well under 1% from the
# base mesh): one that converges more than 1% above the gait it started from has left that
# gait's basin, and the other barrier is tried too (measured, session 25: telescopic to
# (0, 0.4, 0), K = 3, whose 39.42 failed verification on N = 40; the default barrier's
# re-solve on N = 47 ended at 49.94).
_LEFT_BASIN_RTOL = 0.01
# A converged minimum more than 1% cheaper than the best verified one, that failed verification
# (its mesh too coarse for it), is refined before the verified one is returned (measured,
# session 25: Purcell of body length 2 to (0.1, 0.1, 0.25), 28.18 failed on N = 40 and the
# default plan returned a verified 29.43).
_UNVERIFIED_CHEAPER = 0.01
# The growth step of the efficiency's search (search="growth"): its best optimum d* (on the
# base mesh) solved again with the displacement held at d >= GROWTH d*, which is the
# energy-optimal gait there, and then freed. The candidate loops through the start shape reach
# the optima of small loops; this reaches those of larger ones. Measured (session 15, each
# model forward with the transverse motion pinned, against search="screen"): stretching's free
# start 0.12283 -> 0.13304 (18.4 s against 7.8 s; session 14's energy-optimal gait to x = 0.779,
# 0.1269, had beaten the screen's answer) and fixed start 0.11815 -> 0.15580 (33.3 s against
# 12.7 s, d = 3.42: more strokes, the fixed start's missing maximiser), the 4-link swimmer's
# fixed start 0.07444 -> 0.07911, growing's free start 0.83100 -> 0.83274; sliding, telescopic,
# Purcell unchanged (1-2 s more). By hand, a separate energy plan to 1.5 d* from the screen's
# answer, then freed, reached other optima: stretching's free start 0.1398 and telescopic's
# fixed start 0.07571 (more), stretching's fixed start 0.1279 (less); 2 d* found nothing that
# 1.5 d* did not. Not the default: the larger gaits need finer meshes, and the plan took
# 2.4-2.6x as long for stretching.
GROWTH = 1.5


@dataclass(eq=False)  # compared by identity (runs may share a label; their arrays cannot be compared with ==)
class _Attempt:
    label: str
    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    status: str
    iterations: int
    violation: float
    solve_time: float
    eligible: bool = True  # may be the answer (not a growth step's run that gained nothing, see Planner._grown)
    grown: bool = False  # a growth step's run (Planner._grown) or its re-solve: verified on no mesh, it gives way to the search's best

    @property
    def converged(self) -> bool:
        return self.status in _CONVERGED


# What halving an interval is predicted to divide its local error by (refined_mesh): 4 for
# a kink of the control inside it (an error of order h^2); the smooth parts gain h^(d+1)
# (16 for d = 3) and more. A maximised objective's re-solve (displacement, efficiency) takes
# 16: with 4 its meshes went far beyond the tolerance (stretching's most efficient forward
# gait, fixed start: N = 90, defects summing to 9.1e-6, then 189 with 6e-8). Measured with 16
# against 4 (session 15; all verified, the same optima to 0.04%, growing's 0.59761 on 47
# intervals against 0.59786 on 53): that gait 12.6 s against 17.5 s (N = 123 against 189),
# from the free start 7.4 / 9.3 s (104 / 134), sliding 4.2 / 5.5 s and 4.1 / 4.8 s, growing
# 4.6 / 5.0 s, Purcell 4.5 / 5.8 s, telescopic 13.2 / 14.4 s (63 / 89); 8 fell between, and up
# to 2 N halvings per refinement gained nothing. An energy to a target keeps 4: there a gait
# that still fails after the refinements sends the planner to its second search, with
# repeated strokes, which finds the far targets' better minima; with 16, stretching to
# (0.8, 0, 0) verified its first search's energy 50.96 on the third refinement instead of
# the second search's 39.47 (to (0.6, 0, 0) 16 gave the same gait in 22.7 s against 27.9 s).
REDUCTION_AT_A_KINK = 4.0
REDUCTION_MAXIMISED = 16.0


def objective_decade(objective: float) -> int:
    """The power of ten ``k >= 0`` that brings a small objective to order one: ``10^k |f|`` in [0.3, 3).

    Warm starts scale their objective by ``10^k`` (IPOPT's ``obj_scaling_factor``; the
    optimum is unchanged). IPOPT's gradient-based scaling only ever scales an objective
    down; a small one (the growing model's energies are ~0.03) then weighs little against
    the barrier terms, and a warm start moves along the central path slowly: growing
    re-solves took a median of 25 IPOPT iterations unscaled (``benchmarks/plan_speed.py``).
    """
    f = abs(float(objective))
    if not np.isfinite(f) or f == 0.0:
        return 0
    return max(0, int(np.round(-np.log10(f))))


# IPOPT's tolerances are absolute (tol 1e-10, its barrier down to mu_min = 1e-11): the barrier
# terms outweigh a tiny maximised objective and hold the iterate away from the bounds that make
# its optimum. Measured (session 28, stretching forward, the displacement within max_rate = r,
# T = 1, whose small loops move d ~ 0.0098 r^2): unscaled, d / r^2 = 0.00992 at r = 1e-2,
# 0.00666 at 1e-3, 7.4e-6 at 1e-4 and -3.3e-5 at 1e-5 (backwards), each reported optimal;
# with the objective scaled to order one, 0.00994, 0.00983, 0.00982 and 0.00998. So the
# displacement and the efficiency are scaled by 10^k (IPOPT's obj_scaling_factor; the optimum
# is unchanged), k the objective_decade of the best candidate loop's score (or of an open free
# stroke's straight start, which moves at first order, if larger), when k >= 3 (a score below
# ~0.003). The scores underestimate the optima by up to 10x (the efficiency's d / L:
# stretching's 0.0192 and telescopic's 0.0069 against optima of 0.118 and 0.075; the fastest
# gaits within |u| <= 2, whose loops are shrunk to the bound: stretching's 0.0163 against
# d = 0.109), and above this threshold the bias was below 1e-7 relative (stretching's and
# growing's fastest forward gaits, d = 0.10868 and 0.24892, scaled by 10: they moved by 3e-8 and
# 1.3e-8), so every shipped and benchmarked plan keeps its measured path.
SCALED_DECADE = 3


def _objective_scaling(problem: PlanningProblem, scored_loops: Sequence[tuple[guesses.Loop, float]]) -> float:
    """IPOPT's ``obj_scaling_factor`` of a maximised objective: ``10^k`` when its predicted value is below
    ~0.003 in magnitude (``k = objective_decade(predicted) >= SCALED_DECADE``), else 1; refuses, from a fixed
    start on a closed shape path, a displacement that no loop resolves (:func:`_check_loop_displacement`).

    The prediction is the best candidate loop's score (``scored_loops[0]``), or an open stroke's
    straight start's if larger (it moves at first order, :func:`gaitopt._guesses.straight_stroke_score`),
    or, from a free start whose loops predict a scaled objective, the best loop's near the bounds too
    (:func:`gaitopt._guesses.free_start_score`). Its magnitude: a loop that moves backwards, run in
    reverse, moves as far forwards (``g^-1``), which the search may find.
    """
    predicted = scored_loops[0][1] if scored_loops else 0.0
    if not _closed_path(problem):
        predicted = max(predicted, guesses.straight_stroke_score(problem, problem.nominal_start))
    elif problem.objective == "displacement" and not problem.free_start:  # a free start's loops may lie elsewhere
        _check_loop_displacement(problem, predicted)
    if problem.free_start and objective_decade(predicted) >= SCALED_DECADE:  # and move more there (looked at only when it matters)
        predicted = max(predicted, guesses.free_start_score(problem), key=abs)
    k = objective_decade(predicted)
    return 10.0**k if k >= SCALED_DECADE else 1.0


def _check_loop_displacement(problem: PlanningProblem, best: float) -> None:
    """Refuse a displacement objective on a closed shape path from a fixed start whose best candidate loop
    moves ``best``, less than :data:`~gaitopt.limits.MIN_LOOP_DISPLACEMENT`, per cycle within its bounds
    (IPOPT would lose it in its tolerance on the dynamics)."""
    if 0 < best < MIN_LOOP_DISPLACEMENT:  # a loop that moves nowhere forward is another matter (the search finds no motion)
        rates = ", ".join("none" if not np.isfinite(r) else f"{r:g}" for r in problem.max_rate)
        raise InputError(
            f"objective='displacement': the best candidate loop from the start shape within the bounds (max_rate = [{rates}], "
            f"duration = {problem.nominal_duration:g}, the shape bounds) moves {best:.3g} per cycle along the direction, below "
            f"{MIN_LOOP_DISPLACEMENT:g}, the smallest displacement the solver resolves (it holds the dynamics to 1e-10; "
            "gaitopt.limits): raise max_rate or the duration, choose another direction or start, or use the model in other units"
        )


def refined_mesh(mesh: np.ndarray, defects: np.ndarray, tolerance: float, reduction: float = REDUCTION_AT_A_KINK) -> np.ndarray:
    """Halve, repeatedly, the intervals of ``mesh`` whose local errors ``defects`` are largest.

    Halving an interval is predicted to divide its error by ``reduction``, shared between
    the halves. The largest predicted error is halved until their sum is below
    ``tolerance / 4``, with at most ``N`` halvings; where the error is a kink of the control
    (the usual reason for a failed verification), this adds a few levels of small intervals
    around it and leaves the rest alone. The neighbours of every refined interval are
    halved once as well, so the mesh grows to at most ``3 N``.

    Parameters
    ----------
    mesh
        The N + 1 interval ends, from 0 to 1.
    defects
        The local error of each interval (:func:`gaitopt.verification.interval_defects`).
    tolerance
        The verification's tolerance.
    reduction
        The predicted gain of one halving: 4 for a kink (:data:`REDUCTION_AT_A_KINK`); the
        planner's re-solves of a maximised objective take :data:`REDUCTION_MAXIMISED`.
    """
    mesh, defects = np.asarray(mesh, float), np.asarray(defects, float)
    heap = [(-e, a, b) for e, a, b in zip(defects, mesh[:-1], mesh[1:])]
    heapq.heapify(heap)
    total, added = float(defects.sum()), 0
    while heap and (added == 0 or total > tolerance / 4) and added < defects.size:
        e, a, b = heapq.heappop(heap)
        e, m = -e, (a + b) / 2
        total -= e * (1 - 1 / reduction)
        half = e / (2 * reduction)
        heapq.heappush(heap, (-half, a, m))
        heapq.heappush(heap, (-half, m, b))
        added += 1
    points = {a for _, a, _ in heap} | {1.0}
    # The re-optimised gait moves its kinks a little: halve the neighbours of every refined
    # interval too, so that a kink that moves stays in fine intervals.
    refined = [k for k in range(defects.size) if any(mesh[k] < q < mesh[k + 1] for q in points)]
    for k in refined:
        for j in (k - 1, k + 1):
            if 0 <= j < defects.size and j not in refined:
                points.add((mesh[j] + mesh[j + 1]) / 2)
    return np.array(sorted(points))



# The front door's keywords, by the object they make (``solver_options`` is SolverOptions.ipopt).
_PROBLEM_OPTIONS = (
    "cycles", "duration", "objective", "start", "lower", "upper", "max_rate", "null_effort",
    "direction", "transverse", "max_energy", "periodic", "end",
)
_DISCRETISATION_OPTIONS = tuple(f.name for f in fields(Discretisation))
_SOLVER_OPTIONS = tuple(f.name for f in fields(SolverOptions) if f.name != "ipopt") + ("solver_options",)
_MAX_CACHED_STAGES = 4  # refined meshes kept built (each was made for one failing gait)


def split_options(swimmer: Swimmer, options: Mapping[str, Any]) -> tuple[PlanningProblem, Discretisation, SolverOptions]:
    """The planning problem, discretisation and solver options named by the keywords of :class:`Planner`.

    Parameters
    ----------
    swimmer
        The model.
    options
        Keyword options of :class:`Planner` (any subset).

    Raises
    ------
    UnknownNameError
        An option that none of the three objects takes.
    """
    unknown = [k for k in options if k not in _PROBLEM_OPTIONS + _DISCRETISATION_OPTIONS + _SOLVER_OPTIONS]
    if unknown:
        accepted = ", ".join(_PROBLEM_OPTIONS + _DISCRETISATION_OPTIONS + _SOLVER_OPTIONS)
        raise UnknownNameError(f"unknown planner option {unknown[0]!r}; accepted: {accepted}")
    problem = make_problem(swimmer, **{k: v for k, v in options.items() if k in _PROBLEM_OPTIONS})
    discretisation = Discretisation(**{k: v for k, v in options.items() if k in _DISCRETISATION_OPTIONS})
    solver = {k: v for k, v in options.items() if k in _SOLVER_OPTIONS}
    if "solver_options" in solver:
        solver["ipopt"] = solver.pop("solver_options")
    return problem, discretisation, SolverOptions(**solver)


def check_planner(problem: PlanningProblem, discretisation: Discretisation, solver: SolverOptions) -> SolverOptions:
    """Every check of :class:`Planner` on its three parts before it builds an NLP.

    Also run for each group of a sweep when its file is loaded (:func:`gaitopt.sweeps.load_sweep`).

    Parameters
    ----------
    problem
        The planning problem.
    discretisation
        Its discretisation.
    solver
        The solver options.

    Returns
    -------
    SolverOptions
        ``solver``, with ``compile`` decided when it was left to the planner (``None``).

    Raises
    ------
    InputError
        A combination the planner does not take (compiling a free duration, a search the problem has no use for, ...).
    UncontrollableError
        The model is not gait controllable at the start (unless ``check_controllability`` is off).
    """
    if not isinstance(discretisation, Discretisation) or not isinstance(solver, SolverOptions):
        raise InputError("discretisation must be a Discretisation and solver a SolverOptions")
    if solver.compile and problem.free_duration:
        raise InputError("compile=True needs a fixed duration; a free duration (objective 'time' or a range) uses CasADi's own derivatives")
    check_search(problem, solver.search)
    if solver.compile is None:
        solver = replace(solver, compile=_compiles_by_default(problem))
    if solver.check_controllability and _closed_path(problem):
        # an open stroke moves at first order, where the scallop theorem does not reach
        # up to the deepest brackets: the search stops at the first depth that spans se(2), so
        # only a model about to be refused pays for them, and its verdict is not one of a
        # default depth that a user could not change for plan
        report = controllability(problem.swimmer, at=problem.nominal_start, max_depth=lie.MAX_DEPTH, check_bounds=False)
        if not report.gait_controllable:
            at = tuple(round(float(v), 6) for v in problem.nominal_start)
            where = f"its reference shape {at} (the start is free: checked there)" if problem.free_start else f"s0 = {at}"
            raise UncontrollableError(
                f"{problem.swimmer.name} is not gait controllable at {where}: "
                f"{report.explanation} (the API's check_controllability=False tries anyway)"
            )
    return solver


class _Stage:
    """One mesh of a planner: the transcription of its problem there, and its IPOPT solvers.

    It keeps the last two verified solutions on this mesh for warm starts.
    """

    def __init__(
        self, problem: PlanningProblem, discretisation: Discretisation, options: SolverOptions, displacement_row: bool = False,
        kernels: IntervalKernels | None = None, objective_scaling: float = 1.0,
    ) -> None:
        t0 = time.perf_counter()
        self.problem, self.discretisation, self.options = problem, discretisation, options
        self.objective_scaling = objective_scaling  # IPOPT's obj_scaling_factor of every run (see SCALED_DECADE)
        d = discretisation
        self.transcription = tr = Transcription(
            problem, d.intervals, d.degree, d.scheme, mesh=d.mesh, compile=options.compile, displacement_row=displacement_row, kernels=kernels
        )
        self._hessian = tr.hessian_function()
        self._jacobian = tr.jacobian_function()
        self._gradient = tr.gradient_function()
        self._progress = None
        if options.progress:
            report_fn = print_progress if options.progress is True else options.progress
            self._progress = Progress(tr.layout.n_x, tr.lbg.size, tr.layout.n_p, tr.lbg, tr.ubg, report_fn)
        self.solver = self._make_solver({})
        self.warm_solvers: dict[int, ca.Function] = {}  # by the decade of the objective's scaling
        self._refine_solver: ca.Function | None = None
        self._carried_solver: ca.Function | None = None
        self._stop = threading.Event()  # set: the runs of run_all stop at their next iteration
        self._thread_solvers: list[tuple[ca.Function, StopWhen]] | None = None  # built on first use (threads where no fork: run_all)
        self._retired: list[tuple[ca.Function, StopWhen]] = []  # solvers a run may still be using after a double Ctrl-C
        self.forget()
        self.build_time = time.perf_counter() - t0

    def forget(self) -> None:
        """Drop the warm-start memory."""
        self.last: _Attempt | None = None
        self.last_g_c: np.ndarray | None = None
        self.prev: _Attempt | None = None  # the verified solution before the last one
        self.prev_g_c: np.ndarray | None = None

    def remember(self, attempt: _Attempt, g_c: np.ndarray) -> None:
        """Keep a verified solution as the next warm start."""
        self.prev, self.prev_g_c = self.last, self.last_g_c
        self.last, self.last_g_c = attempt, g_c

    def _make_solver(self, start_options: Mapping[str, Any], iteration_callback: ca.Callback | None = None) -> ca.Function:
        # precedence: the user's options, then the kind of start's (_WARM, _REFINE), then the
        # problem's objective scaling (SCALED_DECADE), then gaitopt's defaults
        scaling = {"obj_scaling_factor": self.objective_scaling} if self.objective_scaling != 1.0 else {}
        opts = {**_IPOPT_DEFAULTS, **scaling, **start_options, **self.options.ipopt}
        # every derivative is supplied (none is taken through a compiled function, hence
        # no_nlp_grad); the multipliers of the parameters are not needed
        nlp_opts: dict[str, Any] = {"ipopt": opts, "print_time": False, "error_on_fail": False, "calc_lam_p": False, "no_nlp_grad": True}
        nlp_opts["jac_g"] = self._jacobian
        if self._hessian is not None:
            nlp_opts["hess_lag"] = self._hessian
            nlp_opts["grad_f"] = self._gradient
        callback = self._progress if iteration_callback is None else iteration_callback
        if callback is not None:
            nlp_opts["iteration_callback"] = callback
        return ca.nlpsol("gait", "ipopt", self.transcription.solver_nlp, nlp_opts)

    def warm_solver(self, decade: int) -> ca.Function:
        """The warm-start solver whose objective is scaled by ``10**decade``."""
        if decade not in self.warm_solvers:
            self.warm_solvers[decade] = self._make_solver({**_WARM, "obj_scaling_factor": 10.0**decade})
        return self.warm_solvers[decade]

    @property
    def refine_differs(self) -> bool:
        """Whether the refined-mesh solver differs from the default one (the user's IPOPT options may set both barriers alike)."""
        return {**_IPOPT_DEFAULTS, **_refine_options(self.problem), **self.options.ipopt} != {**_IPOPT_DEFAULTS, **self.options.ipopt}

    @property
    def refine_solver(self) -> ca.Function:
        """The solver of a re-solve from a failed gait resampled on this (refined) mesh (see _REFINE)."""
        if self._refine_solver is None:
            self._refine_solver = self._make_solver(_refine_options(self.problem))
        return self._refine_solver

    @property
    def carried_solver(self) -> ca.Function:
        """The solver of the efficiency's re-solve on this (refined) mesh from a coarser mesh's primal and dual values (see _REFINE_CARRIED)."""
        if self._carried_solver is None:
            self._carried_solver = self._make_solver(_REFINE_CARRIED)
        return self._carried_solver

    def run(
        self, solver: ca.Function, label: str, x0: np.ndarray, p: np.ndarray, lam_x: Any = 0, lam_g: Any = 0, in_thread: bool = False,
        displacement_floor: float | None = None,
    ) -> _Attempt:
        """One IPOPT run from ``x0`` (with multipliers for a warm start); ``in_thread``: a worker of :meth:`run_all`;
        ``displacement_floor``: a lower bound on ``d`` (a stage built with the displacement row only)."""
        tr = self.transcription
        if self._progress is not None:
            self._progress.iteration = 0
        t = time.perf_counter()
        lbg = tr.lbg
        if displacement_floor is not None:
            lbg = lbg.copy()
            lbg[tr.displacement_row] = displacement_floor
        args = dict(x0=x0, p=p, lbx=tr.lbx, ubx=tr.ubx, lbg=lbg, ubg=tr.ubg, lam_x0=lam_x, lam_g0=lam_g)
        with _parallel.solving():  # no fork while it runs (see gaitopt._parallel)
            out = solver(**args) if in_thread else interrupt.call(solver, **args)  # SIGINT reaches the main thread only
        elapsed = time.perf_counter() - t
        st = solver.stats()
        g = np.asarray(out["g"]).ravel()
        viol = float(np.max(np.maximum(lbg - g, 0) + np.maximum(g - tr.ubg, 0), initial=0.0))
        return _Attempt(
            label,
            np.asarray(out["x"]).ravel(),
            np.asarray(out["lam_x"]).ravel(),
            np.asarray(out["lam_g"]).ravel(),
            float(out["f"]),
            str(st.get("return_status", "unknown")),
            int(st.get("iter_count", -1)),
            viol,
            elapsed,
        )

    def _new_thread_solvers(self) -> list[tuple[ca.Function, StopWhen]]:
        """One default solver per thread of :meth:`run_all` (none for ``threads=1``), each stopped by ``self._stop``."""
        tr, out = self.transcription, []
        for _ in range(self.options.threads if self.options.threads > 1 else 0):
            stop = StopWhen(tr.layout.n_x, tr.lbg.size, tr.layout.n_p, self._stop)
            out.append((self._make_solver({}, stop), stop))  # the callback must outlive its solver
        return out

    @property
    def thread_solvers(self) -> list[tuple[ca.Function, StopWhen]]:
        """The solvers of :meth:`run_all`'s threads, with their stop callbacks (built on first use)."""
        if self._thread_solvers is None:
            self._thread_solvers = self._new_thread_solvers()
        return self._thread_solvers

    def run_all(self, starts: Sequence[tuple[str, np.ndarray]], p: np.ndarray) -> list[_Attempt]:
        """Runs of the default solver from each ``(label, x0)``, in order; up to ``options.threads`` at once.

        On Linux the runs go to forked processes (:mod:`gaitopt._parallel`): the IPOPT shipped
        with CasADi makes MUMPS factorisations, most of an iteration, take turns between threads.
        Elsewhere (or in a daemonic process) they run in threads: CasADi releases the GIL while
        IPOPT runs, so the function evaluations overlap. An ``nlpsol`` must not be called from two
        threads at once, so each thread takes its own instance (they share the derivative
        functions). Either way each run is the same as it would be alone. If a run raises, or
        Ctrl-C arrives (in the main thread: IPOPT in a thread or a child does not see it), the
        running ones stop (threads at their next iteration, children at once) and the rest are dropped.

        Parameters
        ----------
        starts
            ``(label, x0)`` of each run: the start's name and its NLP vector.
        p
            The NLP's parameters (:meth:`Transcription.parameters`).

        Returns
        -------
        list
            One attempt per start, in the order of ``starts``.
        """
        threads = min(self.options.threads, len(starts))
        if threads <= 1:
            return [self.run(self.solver, label, x0, p) for label, x0 in starts]
        interrupt.install()
        if _parallel.can_fork():
            forked = _parallel.forked_runs(lambda label, x0: self.run(self.solver, label, x0, p, in_thread=True), starts, threads)
            if forked is not None:  # else another thread is in a solve: threads, below
                return forked
        free: queue.SimpleQueue[ca.Function] = queue.SimpleQueue()
        for solver, _ in self.thread_solvers[:threads]:
            free.put(solver)

        def work(label: str, x0: np.ndarray) -> _Attempt:
            solver = free.get()
            try:
                return self.run(solver, label, x0, p, in_thread=True)
            finally:
                free.put(solver)

        self._stop.clear()
        pool = ThreadPoolExecutor(threads, thread_name_prefix="gaitopt-ipopt")
        try:
            futures = [pool.submit(work, label, x0) for label, x0 in starts]
            return [f.result() for f in futures]
        except BaseException:  # Ctrl-C (raised in this thread) or a failed run: stop the running ones at their next iteration
            self._stop.set()
            raise
        finally:
            try:
                pool.shutdown(wait=True, cancel_futures=True)
            except BaseException:  # a second Ctrl-C while they stop: runs may still use these solvers, the next call takes new ones
                self._retired += self.thread_solvers
                self._thread_solvers = None  # the next call takes new ones
                raise

    def report(self, a: _Attempt) -> StartReport:
        """The typed record of a run."""
        return StartReport(a.label, self.discretisation.intervals, a.status, a.iterations, a.objective, a.violation, a.converged)

    def guess_from_loop(self, loop: guesses.Loop | guesses.Stroke, s0: np.ndarray) -> np.ndarray:
        """NLP vector of a bracket loop (or an open stroke) from ``s0``."""
        tr = self.transcription
        shapes, poses = guesses.loop_nodes(self.problem, s0, loop, tr.node_times())
        return tr.pack(shapes, poses, self.problem.nominal_duration, s0)

    def guess_from_gait(self, gait: Gait, solve_poses: bool = False) -> np.ndarray:
        """NLP vector of a gait sampled at this mesh's nodes.

        ``solve_poses`` replaces the gait's interpolated poses by the ones that solve this
        mesh's pose rows (:meth:`Transcription.pack`): for a re-solve on a refined mesh, where
        the interpolated poses leave the coarse mesh's residuals (measured up to 0.5, against
        2.7e-5, on sliding's most efficient forward gait). A gait from another, coarser
        problem (the screen's N = 12) keeps its poses, which reach the target: solved poses
        there cost more iterations (measured: 401 against 366 over compare_models' sliding
        targets, 517 against 352 over Purcell's).
        """
        tr, pb = self.transcription, self.problem
        tau = tr.node_times()
        shapes, _, poses = gait.sample(tau.ravel() * gait.duration)
        n = pb.swimmer.n_shape
        shapes = np.clip(shapes, pb.lower, pb.upper)
        T = float(np.clip(gait.duration, *pb.duration)) if pb.free_duration else pb.nominal_duration
        return tr.pack(shapes.reshape(*tau.shape, n), None if solve_poses else poses.reshape(*tau.shape, 3), T, gait.start_shape)

    def sketch(self, a: _Attempt, target: np.ndarray | None = None) -> Gait:
        """Run ``a`` as an unverified gait on this mesh: a start for another mesh, its ``energy``
        the run's objective over all cycles; ``target`` (default: the pose it reaches) as given."""
        pb, tr, d = self.problem, self.transcription, self.discretisation
        shapes, poses, T, _ = tr.unpack(a.x)
        if target is None:
            target = np.asarray(se2.power(np.asarray(tr.final_pose(a.x)).ravel(), pb.cycles), dtype=float)
        return Gait(
            swimmer=pb.swimmer, target=np.asarray(target, float), cycles=pb.cycles, duration=T, objective=pb.objective,
            status=Status.OPTIMAL, energy=a.objective * pb.cycles, effort=float("nan"), intervals=d.intervals, degree=d.degree,
            scheme=d.scheme, node_shapes=shapes, node_poses=poses, mesh=tr.mesh, periodic=pb.periodic,
            end_shape=_end_shape(pb, shapes[0, 0]), direction=pb.direction,
        )

    def candidate(self, a: _Attempt, g_star: np.ndarray | None) -> _Candidate:
        """Run ``a`` unpacked and verified; its status says whether it converged and passed.

        Without a target (the displacement and efficiency objectives) the candidate's target
        is the pose its collocation solution reaches, which the verification then checks.
        """
        pb, tr, d = self.problem, self.transcription, self.discretisation
        shapes, poses, T, _ = tr.unpack(a.x)
        energy, effort, _ = (float(v) * pb.cycles for v in tr.costs(a.x, tr.parameters(_cycle_target(pb, g_star))))
        if g_star is None:
            g_star = np.asarray(se2.power(np.asarray(tr.final_pose(a.x)).ravel(), pb.cycles), dtype=float)
        v = verify_polynomials(
            pb.swimmer, shapes, poses, tr.mesh, d.degree, d.scheme, T, pb.cycles, g_star, energy, tolerance=self.options.verify_tolerance,
            periodic=pb.periodic, end_shape=_end_shape(pb, shapes[0, 0]),
        )
        status = Status.NOT_CONVERGED if not a.converged else Status.OPTIMAL if v.passed else Status.VERIFICATION_FAILED
        return _Candidate(a, g_star, shapes, poses, T, energy, effort, v, status)

    def gait(self, c: _Candidate, solver: SolverReport | None, optimality: OptimalityEvidence | None = None) -> Gait:
        """The :class:`Gait` of a candidate, with how it was found."""
        pb, d = self.problem, self.discretisation
        return Gait(
            swimmer=pb.swimmer, target=c.target, cycles=pb.cycles, duration=c.duration, objective=pb.objective,
            status=c.status, energy=c.energy, effort=c.effort, intervals=d.intervals, degree=d.degree, scheme=d.scheme,
            node_shapes=c.node_shapes, node_poses=c.node_poses, mesh=self.transcription.mesh, verification=c.verification,
            solver=solver, regularization=pb.regularization.value, regularization_weight=pb.regularization_weight,
            periodic=pb.periodic, end_shape=_end_shape(pb, c.node_shapes[0, 0]), direction=pb.direction,
            optimality=optimality,
        )


def _closed_path(pb: PlanningProblem) -> bool:
    """Whether the shape path is closed: a periodic gait, or a free stroke back to its start shape (``end="start"``,
    or an end shape equal to a fixed start), where net motion needs brackets (the scallop theorem)."""
    if pb.end is EndCondition.START:
        return True
    return pb.end is EndCondition.SHAPE and not pb.free_start and bool(np.allclose(pb.end_shape, pb.nominal_start, rtol=0.0, atol=1e-12))


def _has_loops(pb: PlanningProblem) -> bool:
    """Whether the model has candidate loops: they pair two shape variables (the scallop has one)."""
    return pb.swimmer.n_shape > 1


def _searches_every_loop(pb: PlanningProblem) -> bool:
    """Whether the global search of a target-free problem solves every candidate loop: the efficiency, and the
    displacement within an energy budget (the efficiency's dual: both optima are loops of any size)."""
    return pb.objective == "efficiency" or (pb.objective == "displacement" and pb.max_energy is not None)


def _compiles_by_default(pb: PlanningProblem) -> bool:
    """``compile=None``: compiled C for the searches of every candidate loop, where a C compiler is found (see Planner)."""
    return _searches_every_loop(pb) and not pb.free_duration and compiled.available()


def _cycle_target(pb: PlanningProblem, g_star: np.ndarray | None) -> np.ndarray:
    """The NLP's cycle displacement parameter ``g_c`` (zeros, unused, without a target)."""
    return np.zeros(3) if g_star is None else cycle_displacement(g_star, pb.cycles)


def _stands_still(pb: PlanningProblem, g_c: np.ndarray) -> bool:
    """Whether the gait that does not move is the global optimum: a target at the start pose
    (``g_c`` the identity, exactly) for the energy or the effort, with the shape free to end where it starts."""
    return pb.objective in ("energy", "effort") and not np.any(g_c) and (pb.periodic or pb.end is not EndCondition.SHAPE)


def _end_shape(pb: PlanningProblem, start: np.ndarray) -> np.ndarray | None:
    """The shape a gait of ``pb`` must end at (its start shape when periodic; None: a free end)."""
    if pb.end is EndCondition.SHAPE:
        return pb.end_shape
    return None if pb.end is EndCondition.FREE else start


@dataclass(frozen=True)
class _Candidate:
    """A run's gait before it is chosen: its polynomials, costs, verification and status."""

    attempt: _Attempt
    target: np.ndarray
    node_shapes: np.ndarray
    node_poses: np.ndarray
    duration: float
    energy: float
    effort: float
    verification: Verification
    status: Status


class Planner:
    """A gait planner: the NLP of one problem, built once, solved for many targets.

    ``Planner(problem, discretisation, solver)`` takes the three validated objects;
    ``Planner(swimmer, **options)`` makes them from keywords (:func:`split_options`).

    Parameters
    ----------
    problem
        A :class:`~gaitopt.problem.PlanningProblem` (from :func:`~gaitopt.problem.make_problem`),
        or the swimmer, with the problem's settings among ``options``.
    discretisation
        The collocation mesh (with a problem only; default :class:`~gaitopt.options.Discretisation()`).
    solver
        How to solve and verify (with a problem only; default :class:`~gaitopt.options.SolverOptions()`).
    **options
        With a swimmer, any of these keywords.

        Problem (:func:`~gaitopt.problem.make_problem`):

        * ``cycles``: number K >= 1 of repetitions of the gait; each cycle displaces by
          ``g_c = exp(log(g*) / K)``.
        * ``duration``: cycle duration T, or a range ``(T_min, T_max)`` to let the optimiser choose it.
        * ``objective``: ``"energy"`` (dissipation, the default), ``"effort"`` (``int |u|^2 dt``), ``"time"``,
          or the target-free ``"displacement"`` and ``"efficiency"`` (below).
        * ``start``: start shape ``s0 = s(0) = s(T)``; ``"reference"`` for the reference shape, ``"free"``
          to let the optimiser choose it within the bounds; ``None`` (default): the reference shape,
          or free for ``"efficiency"`` (:func:`gaitopt.problem.default_start`).
        * ``lower``, ``upper``: shape bounds (default: the model's), enforced along the whole dense trajectory.
        * ``max_rate``: bound on ``|u_i|``: a number for all, a sequence per variable (``None`` =
          unbounded), or ``None`` for the model's default (the growing model bounds its growth rate).
        * ``null_effort``: where the dissipation metric is singular (growing links), the weight of the
          effort term added along its null directions: ``None`` for ``1e-3 lambda_max(M(s0))``, or
          ``0`` to rely on rate bounds alone (``planner.problem.regularization`` says which).
        * ``direction``, ``transverse``, ``max_energy``: for ``objective="displacement"`` (the
          largest displacement per cycle) and ``"efficiency"`` (the largest ``d / sqrt(E T)``),
          which take no target: the weights on ``(x, y, theta)`` of the displacement ``d``
          (``None``: ``|(x, y)|``), ``"zero"`` to pin its other components to 0, and an energy
          budget per cycle.
        * ``periodic``, ``end``: ``periodic=False`` plans a free stroke over one horizon T whose
          end shape is ``end`` (a shape, ``"free"`` or ``"start"``). An open stroke (``end`` free, or a
          shape other than a fixed start) also starts from the straight stroke
          (:func:`gaitopt._guesses.open_strokes`; one of ``starts`` where the best-ranked loops are
          solved, besides a global search) and is not refused for a model that is not gait
          controllable: it moves at first order.

        Discretisation (:class:`~gaitopt.options.Discretisation`): ``intervals`` N (default 40),
        ``degree`` d (default 3), ``scheme`` (``"legendre"``, the default, or ``"radau"``),
        ``mesh`` (interval boundaries in normalised time for an unequal mesh; it sets N).

        Solver (:class:`~gaitopt.options.SolverOptions`):

        * ``starts`` (default 4): number of starts solved on the full mesh (the best verified gait is returned):
          with the global search, the cheapest distinct minima of the coarse screen (those within
          10% of the best); without it, the best-ranked bracket loops. The efficiency's search solves
          every distinct forward loop, and the displacement's within ``max_energy`` every candidate loop,
          whatever ``starts``.
        * ``search``: the global search of a solve without a warm start: ``"screen"`` (default:
          every candidate loop, and its images under the problem's symmetries and time reversal,
          solved on a coarse mesh of 12 intervals, :mod:`gaitopt._search`), ``"symmetric"`` (the
          screen of the target's symmetric counterparts too, mapped back; the gait's
          ``optimality`` says whether they agreed), ``"none"`` (the former default) or, for the
          efficiency with a ``direction``, ``"growth"``. The efficiency objective's search (any
          but ``"none"``) solves every distinct candidate loop that moves along the direction
          instead, on half the mesh, and each distinct optimum found there within 10% of the best
          again on the full mesh (:func:`gaitopt._search.every_loop`; a mesh below 24 intervals is not halved)
          (``"growth"`` then solves its best optimum ``d*`` again with
          ``d >= 1.5 d*`` and frees it: the optima of larger loops, :data:`GROWTH`; should that
          gait be verified on no mesh, the answer is the search's best, refined afresh), and the
          displacement's within ``max_energy`` every candidate loop (backward ones included: two
          of Purcell's found its optimum); under a rate bound alone the displacement's starts are
          its best-ranked loops. When a screened search
          to a target fails (no start converges, or its gait still fails verification after
          the refinements), it runs once more with every loop also run several times per
          cycle: a target beyond one stroke (measured: stretching to (0.8, 0, 0), which
          failed in 111 s, verifies at energy 39.47 in 66 s).
        * ``solver_options``: extra IPOPT options (e.g. ``{"max_iter": 1000}``).
        * ``progress``: ``True`` prints every IPOPT iteration; a callable ``f(iteration, objective,
          infeasibility)`` receives them.
        * ``check_controllability`` (default True): refuse (``UncontrollableError``) a model that is not gait
          controllable at the start shape.
        * ``verify_tolerance`` (default 1e-06): largest accepted verified pose error, loop closure and collocation disagreement.
        * ``refine`` (default 3): how many times a converged gait that fails verification is re-solved on a
          refined mesh, started from it (0 disables). Each time, the intervals of the failed gait whose own
          integration error (:func:`gaitopt.verification.interval_defects`) is largest are halved
          (repeatedly) until the predicted error is a quarter of the tolerance, and their
          neighbours once (:func:`refined_mesh`: at most ``3 N`` intervals). Gaits that ride a
          bound have kinks inside a few intervals and need it there; the re-optimised gait
          moves its kinks, so a second refinement looks at its own defects again (halving every
          interval instead was measured to fail where this passes: stretching's most efficient
          forward gait failed with a pose error of 5.4e-6 on 180 intervals).
        * ``threads``: how many independent runs (a search's starts) overlap, each in a forked
          process on Linux, else in its own thread (default 1; the results do not depend on it).
          Not with ``progress``.
        * ``compile``: evaluate the per-interval functions as compiled C (``gaitopt._compiled``):
          IPOPT iterations about twice as fast, for seconds of compiling once per model
          (cached on disk; every mesh and start shares the libraries). Needs a C compiler and a
          fixed duration. The default ``None`` compiles the searches that solve every candidate
          loop (the efficiency; the displacement within ``max_energy``: over a thousand IPOPT
          iterations) where a compiler is found, and nothing else (measured on the most
          efficient forward gaits: stretching 33.7 s plain, 21.1 s compiling, 16.9 s from the
          cache; telescopic 34.2, 18.7, 13.4 s; sliding 8.8, 6.8, 4.5 s). The six models'
          efficiency answers are the same; the 4-link swimmer's free-start one is one stroke
          instead of two, of equal efficiency (compiled C reorders common subexpressions, and
          that optimum is degenerate). A single energy plan does not pay for the compiling.
    """

    def __init__(
        self,
        problem: PlanningProblem | Swimmer,
        discretisation: Discretisation | None = None,
        solver: SolverOptions | None = None,
        **options: Any,
    ) -> None:
        t0 = time.perf_counter()
        if isinstance(problem, Swimmer):
            if discretisation is not None or solver is not None:
                raise InputError("Planner(swimmer, **options) takes keywords; pass a PlanningProblem to give a Discretisation and SolverOptions")
            problem, discretisation, solver = split_options(problem, options)
        elif isinstance(problem, PlanningProblem):
            if options:
                raise InputError(f"Planner(problem, discretisation, solver) takes no keywords, got {', '.join(options)}")
        else:
            raise InputError(f"Planner needs a PlanningProblem or a gaitopt Swimmer, got {type(problem).__name__}")
        discretisation = Discretisation() if discretisation is None else discretisation
        solver = SolverOptions() if solver is None else solver
        solver = check_planner(problem, discretisation, solver)
        self.problem: PlanningProblem = problem
        self.discretisation: Discretisation = discretisation
        self.options: SolverOptions = solver
        # the candidate loops of a maximised objective, ranked by it: the starts of its searches, and the scale of its objective
        self._scored_loops = [] if problem.needs_target else guesses.scored_objective_loops(problem, problem.nominal_start)
        self._scaling = 1.0 if problem.needs_target else _objective_scaling(problem, self._scored_loops)
        # one interval's functions, shared by every mesh's NLP (the base, half, coarse and refined meshes)
        self._kernels = IntervalKernels(problem, discretisation.degree, discretisation.scheme)
        self._base = self._new_stage(discretisation)
        self._stage = self._base  # the mesh that solves the next target
        self._refined: dict[bytes, _Stage] = {}
        self._coarse: _Stage | None = None  # the global search's coarse mesh, built on first use
        self._half: _Stage | None = None  # half the mesh, for the search of every loop (_search.every_loop), built on first use
        self._growth: _Stage | None = None  # the efficiency's growth step's NLP (with the displacement row), built on first use
        self.build_time = time.perf_counter() - t0

    @property
    def transcription(self) -> Transcription:
        """The NLP on the base mesh."""
        return self._base.transcription

    def reset(self) -> None:
        """Forget every previous solution (no warm start) and return to the base mesh.

        After ``reset`` a solve depends only on its own arguments, not on what this planner
        solved before. Built NLPs are kept.
        """
        self._stage = self._base
        for stage in (self._base, *self._refined.values()):
            stage.forget()

    # ------------------------------------------------------------------ solve
    def solve(
        self, target: Sequence[float] | None = None, *, initial_guess: Gait | None = None, throw: bool = True, starts: int | None = None
    ) -> Gait:
        """Plan a gait to ``target = (x, y, theta)`` (relative to the start pose).

        The displacement and efficiency objectives take no target (``solve()``); their
        starts are loops ranked by the objective itself, and the best converged run is the
        answer (refined if it fails verification, never replaced by a worse local optimum;
        but with ``search="growth"``, a grown gait that is verified on no mesh, because it fails
        verification, does not converge when refined or cannot be refined, gives way to the
        search's best, which is then refined afresh, up to ``refine`` more meshes).

        With no ``initial_guess``, the first start is the previous solution of this
        planner (warm-started from its primal and dual values) when there is one, and the
        others are loops from the bracket analysis (and, for an open free stroke without a
        warm start, the straight stroke first). When the new target continues the step
        between the last two targets (a row of a grid), the warm start is extrapolated
        from the last two solutions; a small objective is scaled to order one for it
        (:func:`objective_decade`). A warm start that has not converged
        after 50 IPOPT iterations (unless ``solver_options`` sets ``max_iter``) gives way
        to a loop even when ``starts=1``. The cheapest verified gait is returned. A target at
        the start pose (the energy or the effort, the shape free to end where it starts) is
        answered by the gait that does not change shape, their global minimum, with no search
        (its evidence says ``"still gait"``), and is no warm start for the next target.

        Parameters
        ----------
        target
            The pose ``g* = (x, y, theta)`` after K cycles; ``None`` for the displacement
            and efficiency objectives.
        initial_guess
            A gait to start from (on the base mesh), instead of the warm start.
        throw
            Raise :class:`~gaitopt.errors.PlanningError` on failure; with ``False``, return the
            gait with its failed ``status``.
        starts
            Number of starts for this solve (default: the planner's ``starts``).

        Raises
        ------
        InputError
            A target that is not 3 finite numbers, or a target given to (missing from) an
            objective that takes none (needs one).
        PlanningError
            No start converged, or no converged gait passed verification (unless ``throw=False``).
        """
        t0 = time.perf_counter()
        g_star = self._validate_target(target)
        count = self.options.starts if starts is None else check_integer("starts", starts, 1)
        if initial_guess is not None and not isinstance(initial_guess, Gait):
            raise InputError(f"initial_guess must be a Gait, got {type(initial_guess).__name__}")
        g_c = _cycle_target(self.problem, g_star)
        stage = self._base if initial_guess is not None else self._stage
        runs: list[StartReport] = []
        reported: list[_Attempt] = []  # the runs' attempts, in the same order
        build_time = stage.build_time
        screened: tuple[Any, ...] | None = None  # what the global search found (see _search.screen)
        refinements = 0  # of this solve (the stage may be a refined mesh of an earlier one)
        refined_from: float | None = None  # the objective of the gait a refinement re-solves
        strokes = False  # the second search, with repeated strokes (see _attempts)
        first = (stage, count, initial_guess)
        # the growth step's gait, the first mesh's best, may be verified on no mesh (it fails, its
        # re-solve does not converge or it cannot be refined): then the first mesh's other runs are
        # selected from again, and refined afresh (measured, session 17:
        # Purcell's fixed start, its grown 0.0591 failed on N = 94 and did not converge on 210,
        # where the search's 0.0486 verified on the base mesh)
        retry: list[_Attempt] | None = None  # the first mesh's runs but the grown ones, once they failed
        fallback: list[_Attempt] | None = None
        unverified = False  # whether the retry ran
        origin: _Attempt | None = None  # the first mesh's run that the answer is (or was refined from)
        # a verified minimum of the first mesh kept aside while a cheaper one, which failed
        # verification there, is refined (_UNVERIFIED_CHEAPER); with its stage
        verified: tuple[_Candidate, _Stage] | None = None
        carried: tuple[np.ndarray, np.ndarray] | None = None  # a refinement's multipliers, carried over from the coarser mesh
        while True:
            # a failed re-solve on a refined mesh leaves the rest to the search with repeated strokes, when it will run
            second_search_follows = refinements > 0 and not strokes and screened is not None and self.problem.needs_target and _has_loops(self.problem)
            # nor is a maximised objective's best run replaced by a fresh loop's optimum, another
            # and generally worse one (measured, session 16: stretching's fixed-start growth optimum
            # 0.1547 failed on N = 460 at the iteration limit, and a fresh loop there verified 0.0905)
            maximised_refinement = refinements > 0 and not self.problem.needs_target
            if retry is not None:  # already reported
                attempts, retry = retry, None
            else:
                attempts, screen = self._attempts(
                    stage, g_c, g_star, count, initial_guess, refining=refinements > 0, refined_from=refined_from, strokes=strokes,
                    fall_back=not (second_search_follows or maximised_refinement), other_barrier=fallback is None, carried=carried,
                )
                screened = screen if screen is not None else screened
                if refinements > 0 and fallback is not None:  # re-solves of the grown gait: labelled so
                    attempts = [replace(a, label=f"{a.label}, grown gait", grown=True) for a in attempts]
                runs += [stage.report(a) for a in attempts]
                reported += attempts
            chosen, cheaper = self._select(stage, attempts, g_star)
            if refinements == 0:
                if cheaper is not None and chosen.status is Status.OPTIMAL and self.problem.needs_target and self.options.refine > 0:
                    verified, chosen = (chosen, stage), cheaper  # refine the cheaper one; the verified one stands by
                origin = chosen.attempt
                if origin.grown:
                    fallback = [a for a in attempts if not a.grown]
            if verified is not None and chosen.status is not Status.OPTIMAL and (
                chosen.status is Status.NOT_CONVERGED or refinements >= self.options.refine
            ):
                break  # the cheaper minimum's refinement failed: the verified one is the answer (below)
            if chosen.status is not Status.OPTIMAL and not strokes and screened is not None and self.problem.needs_target and _has_loops(self.problem) and (
                chosen.status is Status.NOT_CONVERGED or refinements >= self.options.refine
            ):
                # The global search from single strokes failed: search again with every loop
                # also run several times per cycle, from the base mesh (issue 13's far targets).
                strokes, refinements = True, 0
                stage, count, initial_guess = first
                continue
            defects = None  # the local errors of a gait that failed verification, to refine the mesh from
            if chosen.status is Status.VERIFICATION_FAILED and refinements < self.options.refine:
                failed = stage.gait(chosen, None)
                try:
                    defects = interval_defects(failed)  # through interrupt.call: Ctrl-C is a KeyboardInterrupt
                except RuntimeError:  # CVODES gave up on the failed gait's intervals: no refined mesh, report its failed verification
                    pass
            if defects is None:
                if chosen.status is not Status.OPTIMAL and fallback and any(a.converged and a.eligible for a in fallback):
                    retry, fallback, refinements, unverified = fallback, None, 0, True
                    stage, count, initial_guess = first
                    continue
                break
            # the mesh proved too coarse: solve again on a refined one, from this candidate
            if not chosen.attempt.grown:  # a grown gait may yet fail (and give way to the search's best)
                stage.remember(chosen.attempt, g_c)  # the best warm start on this mesh
            initial_guess, count, refined_from = failed, 1, chosen.attempt.objective
            coarse, stage = stage, self._refine(stage, defects)
            carried = None
            if self.problem.objective == "efficiency":  # see _REFINE_CARRIED
                carried = stage.transcription.refined_multipliers(coarse.transcription, chosen.attempt.lam_x, chosen.attempt.lam_g)
            refinements += 1
            build_time += stage.build_time
        if verified is not None and (chosen.status is not Status.OPTIMAL or verified[0].attempt.objective <= chosen.attempt.objective):
            (chosen, stage), origin = verified, verified[0].attempt
        if chosen.status is Status.OPTIMAL:
            if chosen.attempt.label != guesses.STILL_LABEL:  # no warm start for the next target: it has no loop
                stage.remember(chosen.attempt, g_c)
            self._stage = stage
        report = SolverReport(
            runs=tuple(runs),
            chosen=reported.index(chosen.attempt),  # by identity (_Attempt compares so)
            build_time=build_time,
            solve_time=time.perf_counter() - t0,
            refined_from=None if stage is self._base else self.discretisation.intervals,
        )
        gait = stage.gait(chosen, report, self._evidence(runs, screened, report.chosen, None if origin is None else reported.index(origin), unverified))
        if throw and not gait.succeeded:
            raise PlanningError(gait.failure(), gait=gait)
        return gait

    def _attempts(
        self, stage: _Stage, g_c: np.ndarray, g_star: np.ndarray, count: int, initial_guess: Gait | None, refining: bool = False,
        refined_from: float | None = None, strokes: bool = False, fall_back: bool = True, other_barrier: bool = True,
        carried: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> tuple[list[_Attempt], tuple[Any, ...] | None]:
        """IPOPT runs on ``stage``: a given gait (``refining``: the failed gait of a coarser mesh) or
        a warm start, then the global search (or bracket loops); with what the coarse screen found, when it ran.

        ``strokes``: the second search of a solve whose first failed: the screen tries every
        loop run several times per cycle too (:func:`gaitopt._guesses.ranked_loops`), with no
        given gait or warm start first. ``fall_back``: whether runs that all fail may be
        followed by loops on this mesh (not when the search with repeated strokes follows, nor
        for a maximised objective's refinement). ``other_barrier``: whether a refinement's re-solve
        that fails is tried again with the other barrier (not for a growth step's gait, which the
        search's best replaces: measured, Purcell's fixed start, 2 x 300 iterations on N = 210, 36 s;
        its one re-solve is from the carried multipliers where there are any).
        ``refined_from``: the objective of the refined gait; a re-solve of a minimised objective
        that converges more than :data:`_LEFT_BASIN_RTOL` above it is tried with the other barrier too.
        ``carried``: the refined gait's multipliers on this mesh (``lam_x``, ``lam_g``), the
        efficiency's first re-solve (:data:`_REFINE_CARRIED`), before the barriers.
        """
        pb, tr = self.problem, stage.transcription
        p = tr.parameters(g_c)
        attempts: list[_Attempt] = []
        screen = None
        if strokes and not refining:
            pass  # the given gait or warm start already failed in the first search
        elif initial_guess is not None:
            if refining:
                x0 = stage.guess_from_gait(initial_guess, solve_poses=True)
                barriers = [(stage.solver, "refined mesh, default barrier"), (stage.refine_solver, "refined mesh")]
                if not pb.needs_target:  # a maximised objective: the small barrier first (see _REFINE)
                    barriers.reverse()
                if not stage.refine_differs or not other_barrier:  # the user's options make the two the same, or a grown gait (see above)
                    barriers = barriers[:1]
                starts: list[tuple[ca.Function, str, Any, Any]] = [(solver, label, 0, 0) for solver, label in barriers]
                if carried is not None:  # the coarse mesh's multipliers first, then the cold barriers (see _REFINE_CARRIED)
                    carried_start = (stage.carried_solver, "refined mesh, multipliers carried over", *carried)
                    starts = [carried_start] + starts if other_barrier else [carried_start]  # a grown gait: one re-solve
                for solver, label, lam_x, lam_g in starts:
                    attempts.append(stage.run(solver, label, x0, p, lam_x, lam_g))
                    a = attempts[-1]
                    left_basin = pb.needs_target and refined_from is not None and a.objective > (1 + _LEFT_BASIN_RTOL) * refined_from
                    if a.converged and not left_basin:  # else the cheaper of the two converged is selected (_select)
                        break
            else:
                attempts.append(stage.run(stage.solver, "given gait", stage.guess_from_gait(initial_guess), p))
            count -= 1
        elif _stands_still(pb, g_c):
            # the target is the start pose: standing still costs nothing, the global minimum of the
            # energy and the effort (both >= 0), so one run from it instead of a search (whose optima
            # would be rounding noise, 1e-18 to 1e-7, and take a sweep's origin cell seconds)
            attempts.append(stage.run(stage.solver, guesses.STILL_LABEL, stage.guess_from_loop(guesses.still(pb), pb.nominal_start), p))
            count = 0  # should it fail, the fallback below runs a loop
        elif self._near(stage, g_c):
            x0, lam_x, lam_g = self._warm_point(stage, g_c)
            attempts.append(stage.run(stage.warm_solver(objective_decade(stage.last.objective)), "warm start", x0, p, lam_x, lam_g))
            count -= 1
        if not strokes and not refining and not attempts:
            # A free stroke with an open end moves at first order: the straight stroke is a start
            # (the only one of a model that no loop moves, e.g. the scallop), not after a given gait
            # or a warm start. It takes one of the best-ranked loops' ``count``; the global searches run whole.
            straight = guesses.open_strokes(pb, pb.nominal_start, g_c)
            attempts += stage.run_all([(st.label, stage.guess_from_loop(st, pb.nominal_start)) for st in straight], p)
            if self.options.search is Search.NONE or not (pb.needs_target or _searches_every_loop(pb)):
                count = max(count - len(straight), 0)
        if count <= 0 and not any(a.converged for a in attempts) and fall_back:
            # The given or warm start failed: fall back on a loop from the brackets. Not when a
            # re-solve on a refined mesh failed and the search with repeated strokes follows
            # (solve, fall_back=False): a fresh loop on the fine mesh is slow and rarely converges where the
            # resampled gait did not (measured: stretching to (0.8, 0, 0), 47 s on 263 intervals
            # for two runs stopped at their iteration limit, before the second search verified).
            count = 1
        if count > 0 and self.options.search is not Search.NONE and pb.needs_target and _has_loops(pb):
            if self.options.search is Search.SYMMETRIC:
                screen = _search.screen_symmetric(self._coarse_stage(), g_c, g_star, strokes)
            else:
                screen = _search.screen(self._coarse_stage(), g_c, g_star, strokes)
            attempts += stage.run_all([(f.run_label, stage.guess_from_gait(f.gait)) for f in _search.to_refine(screen[0], count)], p)
            if any(a.converged for a in attempts):
                count = 0
        if count > 0:  # no global search, or nothing of it converged: the best-ranked loops
            s0 = pb.nominal_start
            if pb.needs_target:
                loops = guesses.ranked_loops(pb, s0, g_c, count)
            elif self.options.search is Search.NONE or not _searches_every_loop(pb) or refining:  # refining: the fallback, one loop
                loops = [loop for loop, _ in self._scored_loops[:count]]
            else:
                # The global search of the efficiency (every distinct candidate loop that moves
                # along the direction) and of the displacement within an energy budget (every
                # candidate loop), on this mesh. Their optima are loops of any size, which the loops' ranking cannot foresee, and the
                # coarse screen cannot rank them either: these optima ride the bounds with kinks
                # that 12 intervals do not resolve. Measured on the forward gaits (transverse pinned):
                # stretching 0.128 against 0.118 from the 4 best-ranked loops (0.098 at best on
                # N = 12), the 4-link swimmer 0.0744 against 0.0672; the other four models equal.
                # (With casadi 3.8.2 and numpy 2.4.6, session 11, both give stretching 0.118: its
                # 0.128 was a narrow basin, reached from one loop only.)
                # Purcell's farthest gait within the energy of its efficiency answer: 0.1356 (that
                # gait: the two formulations agree) from 2 of its 8 loops, 0.1188 from the 4 best-ranked
                # (session 11, when that answer was one stroke; since the energy floor's smoothing it is four).
                # For the displacement under a rate bound all loops gained nothing on four models,
                # at up to 6x the time. Since session 16 the loops run on half the mesh (_search.every_loop).
                loops = [loop for loop, _ in self._scored_loops[: _search.ALL_LOOPS]]
                screen = ([], len(loops))
            half = self._half_stage() if screen is not None else None
            if half is not None:  # every loop on half the mesh first (see _search)
                re_solved, skipped = _search.every_loop(half, stage, loops, g_c)
                attempts += re_solved
                screen = (skipped, len(loops))  # the optima not re-solved count in the evidence
            else:
                attempts += stage.run_all([(loop.label, stage.guess_from_loop(loop, s0)) for loop in loops], p)
            if screen is not None and self.options.search is Search.GROWTH and stage is self._base:
                attempts += self._grown(stage, attempts, p)
        if not attempts:  # issue 16: no loop from the brackets (e.g. the scallop, controllability unchecked)
            towards = f"reaches towards ({', '.join(f'{float(v):g}' for v in g_c)})" if pb.needs_target else f"increases the {pb.objective}"
            raise PlanningError(f"no initial loop {towards}: the brackets at s0 vanish (see gaitopt.controllability)")
        return attempts, screen

    def _grown(self, stage: _Stage, attempts: list[_Attempt], p: np.ndarray) -> list[_Attempt]:
        """The growth step of the efficiency's search (:data:`GROWTH`): the best converged run,
        re-solved with ``d >= GROWTH d*`` and then without it; one attempt (both runs' iterations),
        eligible as the answer only if it beats that run by more than ``DISTINCT_RTOL``; none
        when nothing converged or the best does not move forward."""
        best = min((a for a in attempts if a.converged), key=lambda a: a.objective, default=None)
        if best is None:
            return []
        tr = stage.transcription
        d = float(tr.displacement(tr.final_pose(best.x)))  # the quantity the growth row bounds
        if not d > 0:
            return []
        if self._growth is None:  # the same NLP with the displacement as a row, built on first use
            self._growth = self._new_stage(self.discretisation, displacement_row=True)
            self.build_time += self._growth.build_time
        label = f"grown to {GROWTH:g} d of {best.label}"
        grown = self._growth.run(self._growth.solver, label, best.x, p, displacement_floor=GROWTH * d)
        if not grown.converged:
            return [replace(grown, grown=True)]
        freed = stage.run(stage.solver, f"{label}, freed", grown.x, p)
        # no better than the best loop (e.g. that loop run twice per cycle, of the same efficiency):
        # not the answer, whose refinement would cost more for nothing (measured: Purcell's free start, 31 s against 3 s)
        gained = freed.converged and freed.objective < best.objective - _search.DISTINCT_RTOL * abs(best.objective)
        return [replace(freed, iterations=grown.iterations + freed.iterations, solve_time=grown.solve_time + freed.solve_time, eligible=gained, grown=True)]

    def _new_stage(self, discretisation: Discretisation, options: SolverOptions | None = None, displacement_row: bool = False) -> _Stage:
        """A stage of this planner's problem on ``discretisation``: its interval kernels and objective scaling shared."""
        return _Stage(
            self.problem, discretisation, self.options if options is None else options, displacement_row=displacement_row,
            kernels=self._kernels, objective_scaling=self._scaling,
        )

    def _half_stage(self) -> _Stage | None:
        """The half mesh of the search of every loop (:func:`gaitopt._search.every_loop`), built once; None for a small mesh."""
        if self._half is None:
            half = _search.half_discretisation(self.discretisation)
            if half is None:
                return None
            self._half = self._new_stage(half)
            self.build_time += self._half.build_time
        return self._half

    def _coarse_stage(self) -> _Stage:
        """The coarse mesh of the global search (:mod:`gaitopt._search`), built once."""
        if self._coarse is None:
            self._coarse = self._new_stage(_search.coarse_discretisation(self.discretisation), _search.coarse_solver_options(self.options))
            self.build_time += self._coarse.build_time
        return self._coarse

    def _evidence(
        self, runs: list[StartReport], screened: tuple[Any, ...] | None, chosen: int, origin: int | None = None, unverified: bool = False
    ) -> OptimalityEvidence:
        """What the search found: the distinct converged minima on the final mesh, then coarse ones not refined.

        For a minimised objective: the runs of every mesh but the first mesh's run ``origin``
        that the answer was refined from (and its equals there), which is the answer's own
        minimum unless the answer's objective is more than :data:`_LEFT_BASIN_RTOL` from it.

        For a maximised objective: the returned run's value (if it converged), then the other distinct optima
        of the first mesh (not the run ``origin``, by default ``chosen``, that is the answer or was
        refined into it, nor others of its value within ``DISTINCT_RTOL``), largest first, then
        those of the half mesh that were not re-solved (``screened[0]``, marked ``coarse``);
        ``unverified``: the growth step's optimum, the largest, was verified on no mesh.
        """
        pb = self.problem
        straight = sum(r.label.startswith(guesses.STRAIGHT_LABEL) for r in runs)  # open strokes' straight starts
        if not pb.needs_target:
            origin = chosen if origin is None else origin
            answer, first, at_origin = runs[chosen], runs[origin].intervals, runs[origin].objective
            others = sorted(
                (r for i, r in enumerate(runs) if r.converged and r.intervals == first and i not in (chosen, origin)
                 and abs(r.objective - at_origin) > _search.DISTINCT_RTOL * abs(at_origin)),
                key=lambda r: r.objective,
            )
            head = [answer.objective] if answer.converged else []  # a failed plan's iterate is no optimum
            values = _search.distinct(head + [r.objective for r in others], key=float)
            # the half mesh's optima that were not re-solved (_search.every_loop), unless one is an optimum found above
            # (within the screen's 1% between meshes, as for the energy's coarse minima below)
            coarse = [f.objective for f in (screened[0] if screened is not None else [])
                      if all(abs(f.objective - v) > _search.REFINE_WITHIN / 10 * abs(v) for v in values)]
            first_mesh = sorted((-v for v in values[len(head):]), reverse=True)
            values = [-v for v in values[: len(head)]] + first_mesh + sorted((-v for v in coarse), reverse=True)
            searched = Search.GROWTH if self.options.search is Search.GROWTH else Search.SCREEN
            label = searched.value if screened is not None else "warm start" if any(r.label == "warm start" for r in runs) else Search.NONE.value
            tried = screened[1] if screened is not None else len(runs) - straight
            return OptimalityEvidence(
                label, tried, len(values), tuple(values), coarse=len(coarse), quantity=pb.objective, straight=straight, unverified=unverified
            )
        K = pb.cycles
        # the first mesh's run that a converged answer was refined from (and its equals there) is
        # that answer's minimum, not another one, unless the answer left its basin (_LEFT_BASIN_RTOL)
        kept = [r for r in runs if r.converged]
        o = runs[origin] if origin is not None and origin != chosen else None
        if o is not None and runs[chosen].converged and abs(runs[chosen].objective - o.objective) <= _LEFT_BASIN_RTOL * abs(o.objective):
            kept = [r for r in kept if r.intervals != o.intervals or abs(r.objective - o.objective) > _search.DISTINCT_RTOL * abs(o.objective)]
        if screened is None:
            labels = {r.label for r in runs}
            label = STILL_SEARCH if guesses.STILL_LABEL in labels else "warm start" if "warm start" in labels else Search.NONE.value
            energies = _search.distinct(sorted(r.objective * K for r in kept), key=float)
            return OptimalityEvidence(label, len(runs) - straight, len(energies), tuple(energies), straight=straight)
        found, tried = screened[0], screened[1]
        full = _search.distinct(sorted(r.objective * K for r in kept if r.label != "warm start"), key=float)
        # a coarse minimum that was re-solved on the full mesh is counted there, whatever its coarse
        # energy (labels may repeat: each full-mesh run accounts for one coarse minimum of its label)
        refined = Counter(r.label for r in runs if r.converged)  # a re-solve that failed leaves its coarse minimum counted
        coarse = []
        for f in found:  # cheapest first, as the search re-solved them
            if refined[f.run_label] > 0:
                refined[f.run_label] -= 1
            elif all(abs(f.objective - e) > _search.REFINE_WITHIN / 10 * abs(e) for e in full):
                coarse.append(f.objective)
        agree, labels = (screened[2], screened[3]) if len(screened) > 2 else (None, ())
        return OptimalityEvidence(
            self.options.search.value, tried, len(full) + len(coarse), tuple(full + coarse), coarse=len(coarse), symmetric_agree=agree, counterparts=labels,
            straight=straight,
        )

    def _validate_target(self, target: Sequence[float] | None) -> np.ndarray | None:
        return _checked_target(self.problem, target)

    def _select(self, stage: _Stage, attempts: list[_Attempt], g_star: np.ndarray | None) -> tuple[_Candidate, _Candidate | None]:
        """The cheapest converged run that passes verification; else the cheapest converged, else the least infeasible.

        With it, the cheapest converged run when that one failed verification and is cheaper
        than the verified one by more than :data:`_UNVERIFIED_CHEAPER` (else ``None``): the
        solve refines it, keeping the verified one in case it fails.
        For a maximised displacement only the best converged run counts: a worse local
        optimum that verifies is not the answer (the best one is refined instead).
        """
        converged = sorted((a for a in attempts if a.converged and a.eligible), key=lambda a: a.objective)
        if not self.problem.needs_target:
            converged = converged[:1]
        first_failed: _Candidate | None = None
        for a in converged:
            c = stage.candidate(a, g_star)
            if c.status is Status.OPTIMAL:
                cheaper = first_failed is not None and first_failed.attempt.objective < (1 - _UNVERIFIED_CHEAPER) * a.objective
                return c, first_failed if cheaper else None
            first_failed = first_failed or c
        if first_failed is not None:
            return first_failed, None
        return stage.candidate(min(attempts, key=lambda a: a.violation), g_star), None

    def _refine(self, stage: _Stage, defects: np.ndarray) -> _Stage:
        """The stage on a mesh refined around the worst intervals of a failed gait, given their ``defects`` (:func:`refined_mesh`). Built once per mesh."""
        reduction = REDUCTION_AT_A_KINK if self.problem.needs_target else REDUCTION_MAXIMISED  # see REDUCTION_MAXIMISED
        fine = refined_mesh(stage.transcription.mesh, defects, self.options.verify_tolerance, reduction)
        key = fine.tobytes()
        if key not in self._refined:
            if len(self._refined) >= _MAX_CACHED_STAGES:
                self._refined.pop(next(iter(self._refined)))
            self._refined[key] = self._new_stage(stage.discretisation.refined(fine))
        refined = self._refined[key]
        refined.forget()
        return refined

    def _warm_point(self, stage: _Stage, g_c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Initial primal-dual point of a warm start towards cycle displacement ``g_c``.

        The last solution, or, when the new target continues the step from the solution
        before it (as along a row of a sweep's grid), the secant extrapolation
        ``x_last + t (x_last - x_prev)`` of the two: a first-order predictor along the
        family of optimal gaits, as in numerical continuation. The multipliers are the last
        ones. ``benchmarks/sweep_throughput.py`` measures what it saves on a sweep grid.
        """
        last, prev = stage.last, stage.prev
        if prev is not None:
            scale = self.problem.swimmer.pose_scale
            d_old = (se2.log(stage.last_g_c) - se2.log(stage.prev_g_c)) * scale
            d_new = (se2.log(g_c) - se2.log(stage.last_g_c)) * scale
            dot, old2, new2 = float(d_new @ d_old), float(d_old @ d_old), float(d_new @ d_new)
            t = dot / old2 if old2 > 0 else 0.0
            if 0 < t <= _SECANT_MAX_STEP and dot >= _SECANT_MIN_COS * np.sqrt(old2 * new2):
                tr = stage.transcription
                return np.clip(last.x + t * (last.x - prev.x), tr.lbx, tr.ubx), last.lam_x, last.lam_g
        return last.x, last.lam_x, last.lam_g

    def _near(self, stage: _Stage, g_c: np.ndarray) -> bool:
        """Whether the stage's last solution is a useful warm start for cycle displacement ``g_c``."""
        if stage.last is None or not stage.last.converged or stage.last_g_c is None:
            return False
        scale = self.problem.swimmer.pose_scale
        a, b = se2.log(g_c) * scale, se2.log(stage.last_g_c) * scale
        return bool(np.linalg.norm(a - b) <= 0.5 * max(np.linalg.norm(a), np.linalg.norm(b)))


def check_search(problem: PlanningProblem, search: Search) -> None:
    """Refuse a global search that does not apply to ``problem``.

    Parameters
    ----------
    problem
        The planning problem.
    search
        The search of its :class:`~gaitopt.options.SolverOptions`.

    Raises
    ------
    InputError
        ``search="growth"`` for anything but the efficiency along a direction.
    """
    if search is Search.GROWTH and not (problem.objective == "efficiency" and problem.direction is not None):
        raise InputError(
            f"search='growth' grows the best optimum of objective='efficiency' along its direction; got objective={problem.objective!r}"
            + (", direction=None" if problem.objective == "efficiency" else "") + " (search='screen' is the default)"
        )


def plan(swimmer: Swimmer, target: Sequence[float] | None, *, initial_guess: Gait | None = None, throw: bool = True, **options: Any) -> Gait:
    """Plan a gait in one call: ``Planner(swimmer, **options).solve(target, ...)``.

    Parameters
    ----------
    swimmer
        The model.
    target
        The pose ``g* = (x, y, theta)`` after K cycles; ``None`` for the displacement and efficiency objectives.
    initial_guess
        A gait to start from.
    throw
        Raise :class:`~gaitopt.errors.PlanningError` on failure (else return the failed gait).
    **options
        Any keyword of :class:`Planner`.
    """
    # the target is checked against the objective before the NLP is built
    if isinstance(swimmer, Swimmer) and not {"discretisation", "solver"} & options.keys():
        problem, discretisation, solver = split_options(swimmer, options)
        _checked_target(problem, target)
        return Planner(problem, discretisation, solver).solve(target, initial_guess=initial_guess, throw=throw)
    if isinstance(swimmer, PlanningProblem):
        _checked_target(swimmer, target)
    return Planner(swimmer, **options).solve(target, initial_guess=initial_guess, throw=throw)  # or Planner's error


def _checked_target(pb: PlanningProblem, target: Sequence[float] | None) -> np.ndarray | None:
    """The target as a float array (``None`` for the objectives without one), or an :class:`InputError`."""
    if pb.needs_target:
        if target is None:
            raise InputError(f"objective={pb.objective!r} needs a target pose (x, y, theta)")
        g = validate_target(target)
        check_target_reach(g, pb.swimmer.length_scale, pb.cycles)  # before an overflow in the NLP
        cycle_displacement(g, pb.cycles)  # a turn by a multiple of 2 pi while translating: no cycle reaches it
        return g
    if target is not None:
        raise InputError(f"objective={pb.objective!r} maximises a displacement and takes no target; got target={target!r} (pass None)")
    return None
