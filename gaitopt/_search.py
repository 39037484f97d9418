"""Global search for the energy-optimal gait: symmetric counterparts and coarse screening.

IPOPT finds local minima, and different initial loops end in gaits of different energy
(issue 12 measured 39% and 66% worse answers from the 4-start default). Two facts help:

* **Symmetry.** For a reflection of the body that maps the problem onto itself
  (:func:`gaitopt._guesses.symmetries`), the target ``D g`` has the same optimal energy as
  ``g``, and so has the inverse target ``g^-1`` (time reversal: the reversed loop moves by
  ``g^-1`` at the same energy, for any model). :func:`mirrored_gait` and
  :func:`reversed_gait` map a gait of one target onto a gait of its counterpart, exactly.
* **Screening.** Every candidate loop, solved on a coarse mesh with a loose tolerance,
  costs a fraction of a full solve; the coarse energies rank the local minima well enough
  to refine only the best few on the full mesh.
* **Half the mesh.** The target-free objectives whose optima are loops of any size (the
  efficiency, the displacement within an energy budget) ride the bounds with kinks that 12
  intervals do not resolve, so the coarse energies cannot rank their optima; every candidate
  loop is solved on half the planner's mesh instead, and every distinct optimum found there
  within :data:`REFINE_WITHIN` of the best is re-solved on the full mesh (:func:`every_loop`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from . import _guesses as guesses, se2
from ._collocation import basis
from ._guesses import Symmetry
from .gait import Gait
from .problem import cycle_displacement

if TYPE_CHECKING:
    from .options import Discretisation, SolverOptions
    from .planner import _Attempt, _Stage
    from .problem import PlanningProblem

ALL_LOOPS = 1000  # more than there are candidate loops


def mirrored_gait(gait: Gait, symmetry: Symmetry) -> Gait:
    """The image of ``gait`` under ``symmetry``: shapes ``P s + c``, poses ``D g``, target ``D g*``.

    Parameters
    ----------
    gait
        A gait of the swimmer that ``symmetry`` belongs to.
    symmetry
        A reflection of the body (:func:`gaitopt._guesses.symmetries`).

    Returns
    -------
    Gait
        The mirrored gait, with the same energy; its verification is not carried over (``None``).
    """
    return replace(
        gait,
        target=symmetry.pose(gait.target),
        node_shapes=symmetry.shape(gait.node_shapes),
        node_poses=symmetry.pose(gait.node_poses),
        verification=None,
    )


def reversed_gait(gait: Gait) -> Gait:
    """``gait`` run backwards in time: ``s_r(t) = s(T - t)``, moving by ``g_c^-1`` per cycle.

    The body velocity reverses with the shape rate, so the reversed cycle moves by the
    inverse displacement, ``g_r(t) = g_c^-1 g(T - t)``, and dissipates the same energy.
    The polynomials are re-sampled at the nodes of the reversed mesh (the collocation
    nodes are not symmetric in time), so the result is exact to interpolation accuracy.

    Parameters
    ----------
    gait
        Any gait.

    Returns
    -------
    Gait
        The reversed gait, to target ``g*^-1``; its verification is not carried over (``None``).
    """
    b = basis(gait.degree, gait.scheme)
    mesh = 1.0 - gait.mesh[::-1]
    tau = mesh[:-1, None] + np.diff(mesh)[:, None] * b.tau[None, :]
    T = gait.duration
    shapes, _, poses = gait.sample(np.clip(T * (1.0 - tau.ravel()), 0.0, T))
    g_c_inv = se2.inverse(gait.cycle_displacement)
    local = np.array([se2.compose(g_c_inv, g) for g in poses])
    return replace(
        gait,
        target=np.asarray(se2.inverse(gait.target), float),
        mesh=mesh,
        node_shapes=shapes.reshape(*tau.shape, -1),
        node_poses=local.reshape(*tau.shape, 3),
        verification=None,
    )


# ---------------------------------------------------------------------- screening
COARSE_INTERVALS = 12
# Loose settings of the coarse screen: its energies only rank the local minima (the coarse
# mesh is itself ~0.5% off). Its iteration limit is that of the full mesh's default IPOPT
# options (300): the best loop of a large target can need more than 100 iterations on N = 12,
# and a loop stopped early is ranked by an unconverged energy. benchmarks/coarse_iterations.py
# (10 large targets): with 100, the default plans of stretching forward 0.5 and 0.7 and
# sliding forward 0.5 ended 15-26% above their energies with 300 (21.20, 38.56, 27.60 against
# 18.45, 30.72, 21.87), three more 0.3-4%; 200 still missed sliding's. The screen is chaotic
# all the same: Purcell of body length 2 to (0.1, 0.1, 0.25) ends at 28.03 with 200 or 300,
# 26.52 with 100 (an unconverged coarse loop that refined into a better basin). The README
# main problem's loops all converge within 100: its energy is the same and its time within
# the noise (2.57, 2.20, 2.17 s with 100, 200, 300 in one run). (60 had missed telescopic
# (0.2, 0.2, 0.2), K = 2, on benchmarks/optimality.py.)
COARSE_OPTIONS: dict[str, Any] = {
    "tol": 1e-6,
    "acceptable_tol": 1e-4,
    "constr_viol_tol": 1e-7,
    "acceptable_constr_viol_tol": 1e-6,
    "max_iter": 300,
}
DISTINCT_RTOL = 1e-3  # coarse optima closer than this in energy are taken as the same minimum
REFINE_WITHIN = 0.10  # coarse optima more than 10% worse than the best are not refined (the screen's, the half mesh's)


@dataclass(frozen=True)
class Screened:
    """One local minimum found by the coarse screen: its loop, objective (all cycles) and gait;
    or one optimum of the half mesh that was not re-solved (:func:`every_loop`), its objective
    the NLP's, per cycle."""

    label: str
    objective: float
    gait: Gait  # on the coarse (or half) mesh, not verified

    @property
    def run_label(self) -> str:
        """The label of its re-solve on the full mesh."""
        return f"{self.label} (screened)"


def coarse_discretisation(discretisation: "Discretisation") -> "Discretisation":
    """The screen's mesh: :data:`COARSE_INTERVALS` equal intervals, the same polynomials.

    Parameters
    ----------
    discretisation
        The planner's own discretisation.
    """
    from .options import Discretisation

    return Discretisation(intervals=min(COARSE_INTERVALS, discretisation.intervals), degree=discretisation.degree, scheme=discretisation.scheme)


def coarse_solver_options(options: "SolverOptions") -> "SolverOptions":
    """The screen's solver settings: the user's IPOPT options under :data:`COARSE_OPTIONS`, one start, no refinement.

    Parameters
    ----------
    options
        The planner's own solver options.
    """
    return replace(options, starts=1, refine=0, compile=False, progress=False, check_controllability=False, ipopt={**options.ipopt, **COARSE_OPTIONS})


HALF_MESH_MIN = 2 * COARSE_INTERVALS  # a mesh of fewer intervals is not halved: its loops run on it directly


def half_discretisation(discretisation: "Discretisation") -> "Discretisation | None":
    """The mesh of :func:`every_loop`: half the intervals (equal), the same polynomials; ``None``
    for a mesh of fewer than :data:`HALF_MESH_MIN` intervals.

    Parameters
    ----------
    discretisation
        The planner's own discretisation.
    """
    from .options import Discretisation

    if discretisation.intervals < HALF_MESH_MIN:
        return None
    return Discretisation(intervals=discretisation.intervals // 2, degree=discretisation.degree, scheme=discretisation.scheme)


def every_loop(
    half: "_Stage", full: "_Stage", loops: list[guesses.Loop], g_c: np.ndarray
) -> tuple[list["_Attempt"], list[Screened]]:
    """The global search of a target-free objective that solves every candidate loop: each loop
    on ``half`` (:func:`half_discretisation`), then each distinct optimum found there (objectives
    closer than :data:`DISTINCT_RTOL` are one) within :data:`REFINE_WITHIN` of the best on
    ``full``, from that gait, by the small barrier of a refined mesh; when none of those
    converges, every loop on ``full``.

    An IPOPT iteration on half the mesh costs about 60% as much, and the loops' runs there
    took fewer iterations: measured (session 16) on the most efficient forward gaits,
    telescopic's free start 766 iterations against 1141, and 11 loops but 3 distinct optima.
    ``benchmarks/problem_forms.py`` (session 16): stretching's and telescopic's fixed starts
    9.75 s and 9.84 s against 12.6 s and 13.1 s in session 15's run, on a machine whose main
    problem took 43% longer; the answers as good or better but telescopic's free start (0.0764,
    -0.03%): stretching's free start 0.1240 against 0.1228, growing's 0.8321 against 0.8310.

    The optima more than :data:`REFINE_WITHIN` below the best on the half mesh are not
    re-solved (as the screen's, :func:`to_refine`). Measured (session 20, the 18 efficiency
    plans of ``benchmarks/problem_forms.py`` but growth): every answer came from a half-mesh
    optimum within 1% of the best, or was reached from one as well (within 0.03%), while the
    half mesh moved an optimum by up to 11% (telescopic's free start: 0.0688 to 0.0764, the
    best); stretching's fixed start re-solved 9 optima, 7 of them 15-23% below the best.

    Parameters
    ----------
    half
        The planner's stage on the half mesh.
    full
        The stage of the solve (the base mesh).
    loops
        The candidate loops, from the problem's nominal start shape.
    g_c
        The cycle displacement parameter (zeros: the objectives take no target).

    Returns
    -------
    tuple
        The runs on ``full``, in the order of their optima on the half mesh, best first; and
        the half mesh's distinct optima that were not re-solved (their objectives per cycle,
        best first), for the optimality evidence (none when every loop was solved on ``full``).
    """
    s0 = half.problem.nominal_start
    found = half.run_all([(loop.label, half.guess_from_loop(loop, s0)) for loop in loops], half.transcription.parameters(g_c))
    optima = distinct(sorted((a for a in found if a.converged), key=lambda a: a.objective), key=lambda a: a.objective)
    near = [a for a in optima if a.objective - optima[0].objective <= REFINE_WITHIN * abs(optima[0].objective)]
    skipped = [Screened(a.label, a.objective, half.sketch(a)) for a in optima[len(near):]]
    solver = full.refine_solver if full.refine_differs else full.solver
    p = full.transcription.parameters(g_c)
    attempts = [full.run(solver, f"{a.label} (half mesh)", full.guess_from_gait(half.sketch(a)), p) for a in near]
    if not any(a.converged for a in attempts):  # every loop on the full mesh: nothing is left unsolved there
        attempts += full.run_all([(loop.label, full.guess_from_loop(loop, s0)) for loop in loops], p)
        skipped = []
    return attempts, skipped


def screen(coarse: "_Stage", g_c: np.ndarray, target: np.ndarray, strokes: bool = False) -> tuple[list[Screened], int]:
    """Solve every candidate loop on the coarse stage; the distinct minima, cheapest first.

    Parameters
    ----------
    coarse
        A planner stage on a coarse mesh with loose IPOPT settings (:func:`coarse_solver_options`).
    g_c
        The cycle displacement ``g_c``.
    target
        The target pose ``g* = (x, y, theta)`` after K cycles.
    strokes
        Also every loop run several times per cycle (:func:`gaitopt._guesses.ranked_loops`).

    Returns
    -------
    tuple
        The distinct converged minima (objectives closer than :data:`DISTINCT_RTOL` are one),
        cheapest first, and the number of loops tried.
    """
    pb, tr = coarse.problem, coarse.transcription
    p = tr.parameters(g_c)
    s0 = pb.nominal_start
    loops = guesses.symmetric_closure(pb, guesses.ranked_loops(pb, s0, g_c, ALL_LOOPS, strokes=strokes))
    found = []
    for loop, a in zip(loops, coarse.run_all([(loop.label, coarse.guess_from_loop(loop, s0)) for loop in loops], p)):
        if a.converged:
            found.append(Screened(loop.label, a.objective * pb.cycles, coarse.sketch(a, target)))
    found.sort(key=lambda f: f.objective)
    return distinct(found, key=lambda f: f.objective), len(loops)


def distinct(items: list, key: Callable[[Any], float]) -> list:
    """The items whose ``key`` differs from every earlier kept one by more than :data:`DISTINCT_RTOL`.

    Parameters
    ----------
    items
        Sorted cheapest first.
    key
        The objective of an item.
    """
    kept: list = []
    for it in items:
        if all(abs(key(it) - key(k)) > DISTINCT_RTOL * abs(key(k)) for k in kept):
            kept.append(it)
    return kept


def to_refine(found: list[Screened], count: int) -> list[Screened]:
    """The screened minima worth refining: at most ``count``, within :data:`REFINE_WITHIN` of the best.

    Parameters
    ----------
    found
        Distinct minima, cheapest first (:func:`screen`).
    count
        The most to refine.
    """
    if not found:
        return []
    return [f for f in found if f.objective <= found[0].objective * (1 + REFINE_WITHIN)][:count]


def counterparts(pb: "PlanningProblem", target: np.ndarray) -> list[tuple[str, np.ndarray, Callable[[Gait], Gait]]]:
    """The symmetric counterparts of ``target``: ``(label, target', map)`` with the same optimal energy.

    ``map`` takes a gait of ``target'`` to a gait of ``target`` (every map is an involution,
    so it also takes a gait of ``target`` to one of ``target'``).

    Parameters
    ----------
    pb
        The planning problem (its symmetries: :func:`gaitopt._guesses.symmetries`).
    target
        The pose ``g*``.
    """
    from .problem import EndCondition

    g = np.asarray(target, float)
    reversible = pb.end is EndCondition.START  # a stroke to another end shape does not run backwards from s0
    out: list[tuple[str, np.ndarray, Callable[[Gait], Gait]]] = []
    for sym in guesses.symmetries(pb):
        if pb.end_shape is not None and not np.allclose(sym.shape(pb.end_shape), pb.end_shape, atol=1e-12):
            continue
        out.append((sym.label, sym.pose(g), lambda gait, s=sym: mirrored_gait(gait, s)))
        if reversible:
            out.append((f"{sym.label} + reversal", np.asarray(se2.inverse(sym.pose(g))), lambda gait, s=sym: mirrored_gait(reversed_gait(gait), s)))
    if reversible:
        out.append(("reversal", np.asarray(se2.inverse(g)), reversed_gait))
    return out


def screen_symmetric(
    coarse: "_Stage", g_c: np.ndarray, target: np.ndarray, strokes: bool = False
) -> tuple[list[Screened], int, bool, tuple[str, ...]]:
    """:func:`screen` of the target and of each of its :func:`counterparts`, their minima mapped back.

    Parameters
    ----------
    coarse
        The coarse stage (see :func:`screen`).
    g_c
        The cycle displacement of ``target``.
    target
        The target pose ``g*``.
    strokes
        Also the repeated strokes (see :func:`screen`).

    Returns
    -------
    tuple
        The distinct minima of all the screens as gaits for ``target``, cheapest first; the
        number of loops tried; whether every counterpart's cheapest minimum agreed with the
        target's own within :data:`DISTINCT_RTOL`; the counterparts' labels.
    """
    own, tried = screen(coarse, g_c, target, strokes)
    found, agree, labels = list(own), bool(own), []
    for label, g2, back in counterparts(coarse.problem, target):
        other, n = screen(coarse, cycle_displacement(g2, coarse.problem.cycles), g2, strokes)
        tried += n
        labels.append(label)
        if not other:
            agree = False
            continue
        agree = agree and abs(other[0].objective - own[0].objective) <= DISTINCT_RTOL * abs(own[0].objective)
        found += [Screened(f"{f.label} ({label}, mapped back)", f.objective, replace(back(f.gait), target=np.asarray(target, float))) for f in other]
    found.sort(key=lambda f: f.objective)
    return distinct(found, key=lambda f: f.objective), tried, agree, tuple(labels)
