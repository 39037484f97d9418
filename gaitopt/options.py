"""How a planning problem is discretised and solved, kept apart from the problem itself.

A :class:`~gaitopt.problem.PlanningProblem` says *what* is planned (swimmer, cycles,
duration, objective, start, bounds); a :class:`Discretisation` says on which collocation
mesh; :class:`SolverOptions` say how IPOPT is run and how its answer is checked. Each is
validated in one pass when it is made (as acados keeps model, constraints and options
apart), so a :class:`~gaitopt.Planner` receives only checked settings.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence, Union

import numpy as np

from .body import check_integer
from ._collocation import SCHEMES, Scheme
from ._optimality import Search
from .errors import InputError
from .limits import MAX_DEGREE, check_limit
from .ipopt_options import check_solver_options

DEFAULT_TOLERANCE = 1e-6  # largest accepted verified pose error, loop closure and collocation disagreement
DEFAULT_SHAPE_TOLERANCE = 1e-6  # a prescribed gait's polynomials against the user's s(t) (gaitopt.simulate_gait)
# The recomputed energy differs from the collocation's by its quadrature error (at most
# ~3e-5 relative on the shipped problems); a stored energy further off is wrong data (issue 16).
DEFAULT_ENERGY_TOLERANCE = 1e-3

ProgressCallback = Callable[[int, float, float], None]
Progress = Union[bool, ProgressCallback]


def _validate_mesh(mesh: Sequence[float]) -> np.ndarray:
    try:
        m = np.asarray(mesh, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"mesh must be a sequence of numbers from 0 to 1, got {mesh!r}") from None
    if m.size < 2 or not np.all(np.isfinite(m)) or m[0] != 0.0 or m[-1] != 1.0 or np.any(np.diff(m) <= 0):
        raise InputError(f"mesh must be increasing interval boundaries from 0 to 1 (at least two), got {m.tolist()!r}")
    m.setflags(write=False)
    return m


@dataclass(frozen=True)
class Discretisation:
    """The collocation mesh: N intervals in normalised time, polynomials of degree d.

    Parameters
    ----------
    intervals
        Number N >= 1 of equal intervals (ignored when ``mesh`` is given).
    degree
        Degree d of the shape and pose polynomials on each interval (1 to 9).
    scheme
        Collocation points: ``"legendre"`` (Gauss-Legendre) or ``"radau"``.
    mesh
        Interval boundaries in normalised time (increasing, from 0 to 1) for an unequal
        mesh; it sets N. ``None``: N equal intervals.
    """

    intervals: int = 40
    degree: int = 3
    scheme: Scheme = "legendre"
    mesh: np.ndarray | None = None

    def __post_init__(self) -> None:
        intervals = check_integer("intervals", self.intervals, 1)
        degree = check_integer("degree", self.degree, 1)
        if degree > MAX_DEGREE:
            raise InputError(f"degree must be at most {MAX_DEGREE}, got {degree}")
        if self.scheme not in SCHEMES:
            raise InputError(f"unknown scheme {self.scheme!r}; accepted: {', '.join(SCHEMES)}")
        mesh = None if self.mesh is None else _validate_mesh(self.mesh)
        if mesh is not None:
            intervals = mesh.size - 1
        check_limit("intervals", intervals)
        object.__setattr__(self, "intervals", intervals)
        object.__setattr__(self, "degree", degree)
        object.__setattr__(self, "mesh", mesh)

    def refined(self, mesh: np.ndarray) -> "Discretisation":
        """The same degree and scheme on another mesh.

        Parameters
        ----------
        mesh
            The new interval boundaries in normalised time (increasing, from 0 to 1).
        """
        return Discretisation(degree=self.degree, scheme=self.scheme, mesh=mesh)


@dataclass(frozen=True)
class SolverOptions:
    """How the NLP is solved and its answer checked.

    Parameters
    ----------
    starts
        The most starts solved on the full mesh; the cheapest verified gait is returned. With
        the global search, the screen's minima within 10% of its best (so often fewer); the
        efficiency's search solves every distinct forward loop, and the displacement's within
        ``max_energy`` every candidate loop, whatever ``starts``; an open free stroke's
        straight start counts as one of them only where the best-ranked loops are solved.
    refine
        How many times a converged gait that fails verification is re-solved on a refined
        mesh, started from it (0 disables). The default 3: on a fresh planner, the
        stretching swimmer's energy-optimal gaits to x = 0.6, 0.686 and 0.7 failed
        verification after two refinements and verified on the third refined mesh
        (N = 252, 240 and 249; measured by hand, see ``benchmarks/README.md``).
    verify_tolerance
        Largest accepted verified pose error, loop closure and collocation disagreement.
    compile
        Evaluate the per-interval functions as compiled C (needs a C compiler and a fixed
        duration): the same operations (common subexpressions shared, so equal to rounding),
        each IPOPT iteration about twice as fast, for seconds of compiling once per model
        (cached on disk, :mod:`gaitopt._compiled`). ``None`` (the default) compiles where that
        pays for itself, the searches that solve every candidate loop
        (``objective="efficiency"``, the displacement within ``max_energy``), when a C compiler
        is found and the duration is fixed; the planner's ``options.compile`` says what it chose.
    progress
        ``True`` prints every IPOPT iteration; a callable ``f(iteration, objective,
        infeasibility)`` receives them; ``False`` is silent.
    check_controllability
        Refuse (``UncontrollableError``) a model that is not gait controllable at the start shape,
        for a problem whose shape path is closed (periodic, or a free stroke back to its start).
    ipopt
        Extra IPOPT options (e.g. ``{"max_iter": 1000}``), checked before anything is built
        (:func:`gaitopt.ipopt_options.check_solver_options`); any IPOPT option is accepted, and
        the caller is responsible for options that name files or libraries.
    threads
        How many independent IPOPT runs (a search's starts: the coarse screen's loops, the
        efficiency's loops, the best-ranked loops) run at once. On Linux each runs in a forked
        process with its own copy of the built solver (:mod:`gaitopt._parallel`; not in a
        daemonic process, such as a dask worker, nor while another thread of the process is in
        a gaitopt solve); elsewhere each in its own thread with its own
        solver instance, where only the function evaluations overlap (the IPOPT shipped with
        CasADi makes MUMPS factorisations take turns between threads). Results do not depend
        on it: every run is the same as one after another. The default is 1, the limit 64; with
        ``progress``, which reports one run at a time, ``threads > 1`` is an ``InputError``.
    search
        The global search of a solve without a warm start, by name:
        ``"screen"`` (default) solves every candidate loop on a coarse mesh and refines the
        best ``starts`` distinct minima; ``"symmetric"`` adds the target's symmetric
        counterparts, solved and mapped back; ``"none"`` solves the ``starts`` best-ranked loops only.
        The target-free objectives have no counterparts: for ``objective="efficiency"`` both
        searches solve every distinct candidate loop that moves along the direction on half the
        mesh, and each distinct optimum found there within 10% of the best again on the full mesh (its optimum is a loop
        of any size, which neither the ranking nor the coarse mesh foresees), so does the
        displacement within ``max_energy`` (every candidate loop), and the displacement under a
        rate bound alone solves its ``starts`` best-ranked loops. ``"growth"`` (the efficiency
        with a ``direction`` only): the screen's search, then its best optimum ``d*`` solved
        again with ``d >= 1.5 d*`` and freed, which reaches the optima of larger loops that no
        candidate loop leads to (stretching's most efficient forward gait: see
        :data:`gaitopt.planner.GROWTH`), at the cost of two more runs and often a finer mesh.
        Should the grown gait be verified on no mesh (it fails verification, or does not
        converge when refined, or cannot be refined), the answer is the one of ``"screen"``
        (refined afresh, up to ``refine`` more meshes), and its ``optimality`` says so.
    """

    starts: int = 4
    refine: int = 3
    verify_tolerance: float = DEFAULT_TOLERANCE
    compile: bool | None = None
    progress: Progress = False
    check_controllability: bool = True
    ipopt: Mapping[str, Any] = field(default_factory=dict)
    search: Search = Search.SCREEN
    threads: int = 1

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "search", Search(self.search))
        except ValueError:
            raise InputError(f"unknown search {self.search!r}; accepted: {', '.join(s.value for s in Search)}") from None
        for name, minimum in (("starts", 1), ("refine", 0), ("threads", 1)):  # the documented limits, for the API as for files
            value = check_integer(name, getattr(self, name), minimum)
            check_limit(name, value)
            object.__setattr__(self, name, value)
        tol = self.verify_tolerance
        if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) or not np.isfinite(tol) or tol <= 0:
            raise InputError(f"verify_tolerance must be a positive number, got {tol!r}")
        object.__setattr__(self, "verify_tolerance", float(tol))
        if self.compile is not None and not isinstance(self.compile, bool):
            raise InputError(f"compile must be True, False or None (compiled where the search solves every candidate loop), got {self.compile!r}")
        if not isinstance(self.check_controllability, bool):
            raise InputError(f"check_controllability must be True or False, got {self.check_controllability!r}")
        if not (isinstance(self.progress, bool) or callable(self.progress)):
            raise InputError(f"progress must be True, False or a callable f(iteration, objective, infeasibility), got {self.progress!r}")
        if self.progress is not False and self.threads > 1:
            raise InputError(f"progress reports one IPOPT run at a time: pass threads=1 (got threads={self.threads}) or progress=False")
        # issue 16: names, types and ranges checked now (IPOPT's own check), and the linear solver loaded
        object.__setattr__(self, "ipopt", MappingProxyType(check_solver_options(self.ipopt)))
