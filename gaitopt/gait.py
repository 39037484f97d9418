"""The results of planning: :class:`Gait`, its :class:`Verification` and :class:`SolverReport`.

Immutable data classes only; the machinery that makes them lives in ``planner`` and
``verification``, which import this module (never the other way round).
"""

from __future__ import annotations

import json
import reprlib
from dataclasses import asdict, dataclass, field, replace
from enum import Enum
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import models, se2
from .body import Swimmer, frozen_array
from ._collocation import basis
from ._optimality import OptimalityEvidence
from .errors import InputError
from .options import DEFAULT_ENERGY_TOLERANCE
from .problem import TARGET_FREE_OBJECTIVES, checked_direction, unit_weights

FORMAT = "gaitopt.gait/2"
PRESCRIBED_OBJECTIVE = "prescribed"  # the objective of a user-given gait (gaitopt.simulate_gait)
_OLD_FORMATS = ("gaitopt.gait/1",)  # read as well: the same gait, with solver statistics as a loose mapping


_MORE_CYCLES = "more cycles, "  # a remedy of NOT_CONVERGED that a free stroke (one cycle) cannot take


class Status(str, Enum):
    """Outcome of a planning run; each member carries its ``message`` and what to try (``remedy``)."""

    message: str
    remedy: str

    def __new__(cls, value: str, message: str, remedy: str) -> "Status":
        member = str.__new__(cls, value)
        member._value_ = value
        member.message = message
        member.remedy = remedy
        return member

    OPTIMAL = ("optimal", "IPOPT converged and the gait passed its independent verification", "")
    NOT_CONVERGED = (
        "not_converged",
        "IPOPT did not converge from any start (the gait is the least infeasible iterate)",
        f"the target may be out of reach; try {_MORE_CYCLES}a longer duration, wider bounds or rate bounds, or more intervals",
    )
    VERIFICATION_FAILED = (
        "verification_failed",
        "the gait converged but failed its verification (the re-integration disagrees)",
        "use more intervals or a higher degree (or allow mesh refinement, refine > 0)",
    )
    PRESCRIBED = ("prescribed", "a user-given gait (gaitopt.simulate_gait), simulated and verified, not optimised", "")


@dataclass(frozen=True)
class Verification:
    """Result of :func:`gaitopt.verify`: the gait re-integrated independently of the optimiser.

    Attributes
    ----------
    pose_error
        Integrated final pose minus the target, ``(dx, dy, dtheta)``.
    pose_error_norm
        Euclidean norm of ``pose_error``.
    loop_closure
        ``|s(KT) - s(0)|`` of the integrated shape; for a free stroke ``|s(T) - end_shape|``
        (0 when its end is free).
    energy
        Dissipated energy over the K cycles, recomputed by quadrature along the integration.
    energy_error
        Difference from the collocation energy, relative to that energy, or to
        :func:`gaitopt.verification.energy_resolution` over ``energy_tolerance`` where that
        is larger (``1e-9`` of the model's energy scale): a gait that dissipates nothing (it
        does not move, or moves only along directions that dissipate nothing) is not failed on
        the noise of two near-zero numbers.
    collocation_error
        Distance between the integrated and the collocation cycle displacement.
    integrator
        Which integrator, with its tolerances.
    rtol, atol
        The integrator's relative and absolute tolerances.
    tolerance
        The accepted size of the pose error, loop closure and collocation disagreement.
    passed
        Whether ``pose_error_norm``, ``loop_closure``, ``collocation_error`` and
        ``bound_violation`` are all below ``tolerance``, and ``energy_error`` below
        ``energy_tolerance``.
    energy_tolerance
        The accepted relative difference between the stored and the recomputed energy.
    bound_violation
        How far the gait's shape polynomials leave the model's shape bounds (sampled densely
        on every interval, its ends included); 0 inside them.
    """

    pose_error: tuple[float, float, float]
    pose_error_norm: float
    loop_closure: float
    energy: float
    energy_error: float
    collocation_error: float
    integrator: str
    rtol: float
    atol: float
    tolerance: float
    passed: bool
    energy_tolerance: float = DEFAULT_ENERGY_TOLERANCE
    bound_violation: float = 0.0  # a default: gait files written before it was checked still load

    def exceeded(self) -> list[str]:
        """The checks that fail, as ``"name value > tolerance"`` texts: empty when it passes (the rule of ``passed``).

        A NaN error (a failed integration) fails its check.
        """
        checks = [
            ("pose_error_norm", self.pose_error_norm, self.tolerance),
            ("loop_closure", self.loop_closure, self.tolerance),
            ("collocation_error", self.collocation_error, self.tolerance),
            ("energy_error", self.energy_error, self.energy_tolerance),
            ("bound_violation", self.bound_violation, self.tolerance),
        ]
        return [f"{name} {value:g} > {limit:g}" for name, value, limit in checks if not value <= limit]

    def bounds_note(self) -> str:
        """How far the shapes leave the model's bounds, for people; empty within the tolerance
        (IPOPT's bound relaxation leaves ~1e-11 on gaits that ride a bound)."""
        if self.bound_violation > self.tolerance:
            return f"the shapes leave the model's bounds by up to {self.bound_violation:.2e}"
        return ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (see :meth:`from_dict`)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Verification":
        """Rebuild a verification from :meth:`to_dict` output.

        Parameters
        ----------
        data
            The dictionary.

        Raises
        ------
        InputError
            A field of the wrong type or range (``KeyError``: one missing).
        """
        errors = data["pose_error"]
        if not isinstance(errors, (list, tuple)) or len(errors) != 3:
            raise InputError(f"pose_error must be 3 numbers, got {errors!r}")
        if not isinstance(data["passed"], bool):
            raise InputError(f"passed must be true or false, got {data['passed']!r}")
        if not isinstance(data["integrator"], str):
            raise InputError(f"integrator must be a text, got {data['integrator']!r}")
        # the errors are non-negative or NaN (a failed integration); the tolerances positive
        tolerances = ("rtol", "atol", "tolerance", "energy_tolerance")
        numbers = {
            k: _real(data, k, where="verification field", **({"positive": True} if k in tolerances else {"nonnegative": True, "allow_nan": True}))
            for k in data if k not in ("pose_error", "passed", "integrator")
        }
        pose_error = tuple(_real({"pose_error": e}, "pose_error", where="verification field", allow_nan=True) for e in errors)
        for k in ("rtol", "atol"):  # as verify() takes them (an edited record must not fail there, unnamed)
            if k in numbers and not numbers[k] < 1:
                raise InputError(f"verification field {k!r} must be in (0, 1), got {data[k]!r}")
        record = cls(**{**data, **numbers, "pose_error": pose_error})
        failed = record.exceeded()
        if record.passed and failed:  # a hand-edited or corrupted record; `gaitopt verify` re-checks the gait
            raise InputError(f"passed is true, but {', '.join(failed)} (its tolerance)")
        return record


@dataclass(frozen=True)
class StartReport:
    """One IPOPT run from one initial point.

    Attributes
    ----------
    label
        Where it started: ``"warm start"``, ``"given gait"``, ``"refined mesh"``, ``"refined mesh,
        default barrier"`` or ``"refined mesh, multipliers carried over"`` (a re-solve from the gait
        that failed verification on a coarser mesh, with a small barrier (from mu = 1e-7), IPOPT's
        default one, or, for the efficiency first, from the coarser mesh's multipliers too;
        ``", grown gait"`` appended for the re-solves of ``search="growth"``'s grown gait), a loop's label, or an open free stroke's
        straight start (``"straight stroke ..."``).
    intervals
        Number of mesh intervals it was solved on.
    ipopt_status
        IPOPT's return status.
    iterations
        IPOPT iterations.
    objective
        The NLP objective at its end (energy plus any regularisation term).
    constraint_violation
        Largest constraint violation at its end.
    converged
        Whether IPOPT reported success.
    """

    label: str
    intervals: int
    ipopt_status: str
    iterations: int
    objective: float
    constraint_violation: float
    converged: bool

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "StartReport":
        """Rebuild a run's report from its :func:`dataclasses.asdict` output, every field checked.

        Parameters
        ----------
        data
            The dictionary (one of a gait file's ``solver.runs``).

        Raises
        ------
        InputError
            A field of the wrong type (``KeyError``, ``TypeError``: one missing or unknown).
        """
        report = cls(**data)
        kinds = {"label": str, "ipopt_status": str, "intervals": int, "iterations": int, "objective": float,
                 "constraint_violation": float, "converged": bool}
        for name, kind in kinds.items():
            value = getattr(report, name)
            if not _of_kind(value, kind):
                what = {str: "a text", int: "an integer", float: "a number", bool: "true or false"}[kind]
                raise InputError(f"gait key 'solver.runs' has {name} = {value!r}; it must be {what}")
        return replace(report, intervals=int(report.intervals), iterations=int(report.iterations),
                       objective=float(report.objective), constraint_violation=float(report.constraint_violation))


def _of_kind(value: Any, kind: type) -> bool:
    """Whether a JSON value is of ``kind``: a text, true/false, or a number (integral for ``int``; a bool is no number)."""
    if kind in (str, bool):
        return isinstance(value, kind)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return kind is float or float(value).is_integer()


@dataclass(frozen=True)
class SolverReport:
    """What the solver did for one :class:`Gait`: every IPOPT run, and which one gave the gait.

    Attributes
    ----------
    runs
        Every IPOPT run, in order, over every mesh tried (the base mesh first).
    chosen
        Index in ``runs`` of the run that gave the gait.
    build_time
        Seconds spent building the NLPs used (the base mesh's and any refined mesh's).
    solve_time
        Seconds spent in initial guesses, IPOPT and verification.
    refined_from
        Number of intervals of the base mesh when the gait comes from a refined mesh, else ``None``.
    """

    runs: tuple[StartReport, ...]
    chosen: int
    build_time: float
    solve_time: float
    refined_from: int | None = None

    @property
    def best(self) -> StartReport:
        """The run that gave the gait."""
        return self.runs[self.chosen]

    @property
    def ipopt_status(self) -> str:
        """IPOPT's status of the run that gave the gait."""
        return self.best.ipopt_status

    @property
    def iterations(self) -> int:
        """IPOPT iterations of the run that gave the gait."""
        return self.best.iterations

    @property
    def constraint_violation(self) -> float:
        """Constraint violation of the run that gave the gait."""
        return self.best.constraint_violation

    @property
    def start(self) -> str:
        """Label of the run that gave the gait."""
        return self.best.label

    @property
    def starts(self) -> int:
        """Number of IPOPT runs, over every mesh."""
        return len(self.runs)

    @property
    def total_iterations(self) -> int:
        """IPOPT iterations of every run."""
        return sum(r.iterations for r in self.runs)

    @property
    def final_mesh_runs(self) -> tuple[StartReport, ...]:
        """The runs on the gait's own mesh."""
        return tuple(r for r in self.runs if r.intervals == self.best.intervals)

    @property
    def start_labels(self) -> list[str]:
        """Labels of the runs on the gait's mesh."""
        return [r.label for r in self.final_mesh_runs]

    @property
    def iterations_per_start(self) -> list[int]:
        """IPOPT iterations of the runs on the gait's mesh."""
        return [r.iterations for r in self.final_mesh_runs]

    @property
    def start_objectives(self) -> list[float]:
        """Objectives of the converged runs on the gait's mesh."""
        return [r.objective for r in self.final_mesh_runs if r.converged]

    @property
    def converged(self) -> int:
        """Number of converged runs on the gait's mesh."""
        return len(self.start_objectives)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (see :meth:`from_dict`)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "SolverReport":
        """Rebuild a solver report from :meth:`to_dict` output.

        Parameters
        ----------
        data
            The dictionary.
        """
        runs = tuple(StartReport.from_dict(r) for r in data["runs"])
        if not runs:
            raise InputError("gait key 'solver.runs' must list the IPOPT runs, got none")
        chosen, refined = data["chosen"], data.get("refined_from")
        if isinstance(chosen, bool) or not isinstance(chosen, int) or not 0 <= chosen < len(runs):
            raise InputError(f"gait key 'solver.chosen' must be an integer in 0..{len(runs) - 1} (an index into its {len(runs)} runs), got {chosen!r}")
        if refined is not None and (isinstance(refined, bool) or not isinstance(refined, int) or refined < 1):
            raise InputError(f"gait key 'solver.refined_from' must be a number of intervals (a positive integer) or null, got {refined!r}")
        return cls(runs, chosen, float(data["build_time"]), float(data["solve_time"]), refined)


@dataclass(frozen=True, eq=False)
class Gait:
    """A gait: K repetitions of one shape loop of duration T, or (``periodic=False``) one free stroke.

    The gait is stored as its collocation polynomials (``node_shapes``, ``node_poses``:
    values at the nodes of each of the N intervals of one cycle, whose boundaries in
    normalised time are ``mesh``) and sampled densely by :meth:`sample` anywhere in
    ``[0, K T]``. ``energy`` and ``effort`` are totals over the K cycles. The answers as
    users quote them: :attr:`displacement_per_cycle`, :attr:`speed`, :meth:`efficiency`,
    :attr:`energy_per_cycle`.

    Attributes
    ----------
    swimmer
        The model.
    target
        The target pose ``g* = (x, y, theta)`` after K cycles; for the displacement and
        efficiency objectives and prescribed gaits, the pose the gait reaches.
    cycles
        Number K of cycles.
    duration
        Cycle duration T.
    objective
        What was optimised (``"energy"``, ``"effort"``, ``"time"``, ``"displacement"``,
        ``"efficiency"``), or ``"prescribed"`` for a user-given gait.
    status
        The outcome (:class:`Status`).
    energy, effort
        ``int u^T M u dt`` and ``int |u|^2 dt`` over the K cycles.
    intervals, degree, scheme
        The collocation: N intervals, polynomials of degree d, Legendre or Radau points.
    node_shapes, node_poses
        Node values of one cycle, shapes ``(N, d+1, n)`` and ``(N, d+1, 3)``.
    mesh
        The N + 1 interval boundaries in normalised time, from 0 to 1.
    verification
        The independent re-integration (:func:`gaitopt.verify`).
    solver
        How IPOPT found the gait; ``None`` for a gait that the planner did not make.
    regularization, regularization_weight
        What was added to the energy where the dissipation metric is singular (growing links):
        ``"none"``, ``"rate_bound"`` or ``"effort_term"`` with that term's weight
        (:class:`gaitopt.problem.Regularization`).
    periodic
        Whether the shape returns to its start (``False``: a free stroke, one cycle).
    end_shape
        The shape the gait must end at: its start shape when periodic, ``None`` for a free end.
    direction
        Weights on ``(x, y, theta)`` of the displacement it maximised (``None``: ``|(x, y)|``
        or no displacement objective); the default of :meth:`efficiency`.
    optimality
        What the planner's global search found: the distinct local optima and their
        energies (or, for a maximised objective, its values), and whether symmetric
        counterparts agreed (``None`` for a gait that the planner did not make).
    """

    swimmer: Swimmer = field(repr=False)
    target: np.ndarray
    cycles: int
    duration: float
    objective: str
    status: Status
    energy: float
    effort: float
    intervals: int
    degree: int
    scheme: str
    node_shapes: np.ndarray = field(repr=False)
    node_poses: np.ndarray = field(repr=False)
    mesh: np.ndarray = field(repr=False)
    verification: Verification | None = field(repr=False, default=None)
    solver: SolverReport | None = field(repr=False, default=None)
    regularization: str = "none"
    regularization_weight: float = 0.0
    periodic: bool = True
    end_shape: np.ndarray | None = field(repr=False, default=None)
    direction: np.ndarray | None = None
    optimality: OptimalityEvidence | None = field(repr=False, default=None)

    def __post_init__(self) -> None:
        for name in ("target", "node_shapes", "node_poses", "mesh"):
            object.__setattr__(self, name, frozen_array(getattr(self, name)))
        object.__setattr__(self, "status", Status(self.status))
        if self.periodic and self.end_shape is None:
            object.__setattr__(self, "end_shape", self.node_shapes[0, 0])
        for name in ("end_shape", "direction"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, frozen_array(getattr(self, name)))

    # ------------------------------------------------------------ derived data
    @property
    def start_shape(self) -> np.ndarray:
        """``s(0) = s(T)``."""
        return self.node_shapes[0, 0].copy()

    @property
    def cycle_displacement(self) -> np.ndarray:
        """Pose ``g(T)`` after one cycle (the collocation solution's; ``g_c`` of the problem)."""
        b = basis(self.degree, self.scheme)
        return self.node_poses[-1].T @ b.D

    @property
    def displacement_per_cycle(self) -> np.ndarray:
        """``(x, y, theta)`` after one cycle, in the start frame (:attr:`cycle_displacement`)."""
        return self.cycle_displacement

    @property
    def energy_per_cycle(self) -> float:
        """Dissipated energy of one cycle, ``E / K``."""
        return self.energy / self.cycles

    @property
    def speed(self) -> float:
        """Translation speed ``|(x, y)| / T`` of one cycle."""
        return float(np.hypot(*self.cycle_displacement[:2]) / self.duration)

    def efficiency(self, direction: Any = None) -> float:
        """``d / sqrt(E T)`` of one cycle, ``d = w . g_c / |w|`` for weights ``w`` on ``(x, y, theta)`` or ``|(x, y)|``.

        For a loop run at constant power: the displacement per unit metric length of the loop.
        The weights are normalised, so ``(10, 0, 0)`` gives the efficiency of ``(1, 0, 0)``.
        A displacement no larger than the gait's measured pose error (its verification's
        collocation disagreement, its pose error per cycle, or the integrator's ``atol``,
        whichever is largest) has efficiency 0, whatever its energy (e.g. a gait that does not
        move, or moves only along directions that dissipate nothing); a displacement beyond it
        with no energy has efficiency ``inf`` (signed).

        Parameters
        ----------
        direction
            The weights ``w``; ``None`` for the gait's own :attr:`direction`, or ``|(x, y)|``
            when it has none.

        Raises
        ------
        InputError
            Weights that are not 3 finite numbers, or all zero.
        """
        w = self.direction if direction is None else direction
        g = self.cycle_displacement
        if w is None:
            d = float(np.hypot(g[0], g[1]))
        else:
            d = float(unit_weights(checked_direction(w, "or None")) @ g)
        if abs(d) <= self._pose_resolution():
            return 0.0
        e = self.energy_per_cycle
        return d / float(np.sqrt(e * self.duration)) if e > 0 else float(np.copysign(np.inf, d))

    def _pose_resolution(self) -> float:
        """How well the verification knows a cycle's pose (0 without a finite verification)."""
        v = self.verification
        if v is None:
            return 0.0
        errors = [e for e in (v.collocation_error, v.pose_error_norm / self.cycles, v.atol) if np.isfinite(e)]
        return max(errors, default=0.0)

    @property
    def succeeded(self) -> bool:
        """Whether the status is :attr:`Status.OPTIMAL`."""
        return self.status is Status.OPTIMAL

    @property
    def times(self) -> np.ndarray:
        """Node times over all K cycles (and the final time ``K T``)."""
        b = basis(self.degree, self.scheme)
        lo, width = self.mesh[:-1], np.diff(self.mesh)
        one = (lo[:, None] + width[:, None] * b.tau[None, :]).ravel()
        t = (np.arange(self.cycles)[:, None] + one[None, :]).ravel() * self.duration
        return np.unique(np.concatenate([t, [self.cycles * self.duration]]))

    @property
    def shapes(self) -> np.ndarray:
        """Shapes at :attr:`times`."""
        return self.sample(self.times)[0]

    @property
    def controls(self) -> np.ndarray:
        """Controls ``u = ds/dt`` at :attr:`times`."""
        return self.sample(self.times)[1]

    @property
    def poses(self) -> np.ndarray:
        """Poses at :attr:`times`."""
        return self.sample(self.times)[2]

    def failure(self) -> str:
        """Why the gait is not optimal, with the numbers and what to try (empty when it is).

        The one text used by :class:`~gaitopt.errors.PlanningError`, the CLI and sweeps.
        """
        st = self.status
        v, r = self.verification, self.solver
        if st is Status.OPTIMAL or (st is Status.PRESCRIBED and (v is None or v.passed)):
            return ""
        numbers = "" if v is None else (
            f": pose error {v.pose_error_norm:.2e}, {' '.join(self.closure(v))}, "
            f"collocation disagreement {v.collocation_error:.2e}"
            + (f", shapes {v.bound_violation:.2e} outside the bounds" if v.bound_violation > v.tolerance else "")
            + f" (tolerance {v.tolerance:g}), energy rel. diff {v.energy_error:.1e} (tolerance {v.energy_tolerance:g})"
        )
        if st is Status.PRESCRIBED:  # its poses and their verification integrate the same polynomials
            hints = []
            if v.bound_violation > v.tolerance:
                hints.append("its shapes leave the model's bounds (simulated with check_bounds=False), where the model is not valid")
            if max(v.pose_error_norm, v.loop_closure, v.collocation_error) > v.tolerance or v.energy_error > v.energy_tolerance:
                hints.append(
                    "the simulation and the verification are independent integrations of the same shapes and drift apart "
                    f"over the {self.cycles} cycle(s); pass tighter rtol and atol to simulate_gait (prescribed.rtol, atol "
                    "in a problem file), or a larger verify_tolerance"
                )
            return f"the prescribed gait failed its verification{numbers}. Hint: {'; '.join(hints)}."
        details = ""
        remedy = st.remedy
        if st is Status.VERIFICATION_FAILED and v is not None:
            details = numbers
        elif st is Status.NOT_CONVERGED and r is not None:
            details = (
                f" ({r.starts} start{'s' if r.starts != 1 else ''}; best: {r.ipopt_status}, constraint violation "
                f"{r.constraint_violation:.2e} after {r.iterations} iterations)"
            )
            if self.has_target and not self.periodic:  # a free stroke has one cycle
                remedy = remedy.replace(_MORE_CYCLES, "")
            if not self.has_target:  # the status's remedy speaks of a target this problem does not have
                keeps = "max_rate, max_energy and the shape bounds" if self.objective == "displacement" else "max_rate and the shape bounds"
                remedy = f"check that {keeps} are not extreme (they keep the {self.objective} finite), or try more intervals"
            if r.ipopt_status == "Maximum_Iterations_Exceeded":
                remedy = f"IPOPT stopped at its iteration limit: raise max_iter (solver_options={{'max_iter': ...}}; max_iter in [solver] of a problem file); or {remedy}"
            if self.has_target and abs(float(self.target[2])) > 2 * np.pi:
                remedy += f"; theta is in radians ({float(self.target[2]):g} rad is {abs(float(self.target[2])) / (2 * np.pi):.3g} turns)"
        return f"{st.message}{details}. Hint: {remedy}."

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shapes, controls ``u = ds/dt`` and poses at times ``t`` (leading axis over t).

        Parameters
        ----------
        t
            Times in ``[0, K T]``: a number or a sequence.
        """
        try:
            t = np.atleast_1d(np.asarray(t, dtype=float))
        except (TypeError, ValueError):
            raise InputError(f"sample times must be numbers, got {t!r}") from None
        if t.ndim != 1:
            raise InputError(f"sample times must be a number or a 1-d sequence, got an array of shape {t.shape}")
        total = self.cycles * self.duration
        if np.any(~np.isfinite(t)) or np.any(t < -1e-12 * total) or np.any(t > total * (1 + 1e-12)):
            raise InputError(f"sample times must lie in [0, {total:g}] (K T), got min {t.min():g}, max {t.max():g}")
        b = basis(self.degree, self.scheme)
        N, T = self.intervals, self.duration
        tt = np.clip(t, 0.0, total) / T
        cycle = np.minimum(np.floor(tt), self.cycles - 1)
        tau = tt - cycle
        k = np.clip(np.searchsorted(self.mesh, tau, side="right") - 1, 0, N - 1)
        width = np.diff(self.mesh)[k]
        x = (tau - self.mesh[k]) / width
        L, dL = b.values(x), b.derivatives(x)
        shapes = np.einsum("tr,trn->tn", L, self.node_shapes[k])
        controls = np.einsum("tr,trn->tn", dL, self.node_shapes[k]) / (width * T)[:, None]
        local = np.einsum("tr,trn->tn", L, self.node_poses[k])
        gc = self.cycle_displacement
        poses = np.empty_like(local)
        for c in np.unique(cycle).astype(int):
            offset = se2.power(gc, c) if c else np.zeros(3)
            sel = cycle == c
            poses[sel] = np.array([se2.compose(offset, g) for g in local[sel]])
        return shapes, controls, poses

    # ------------------------------------------------------------ persistence
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary with the swimmer's name and parameters (see :meth:`load`)."""
        return {
            "format": FORMAT,
            "model": self.swimmer.name,
            "parameters": _plain(dict(self.swimmer.parameters)),
            "target": self.target.tolist(),
            "cycles": self.cycles,
            "duration": self.duration,
            "objective": self.objective,
            "status": self.status.value,
            "energy": self.energy,
            "effort": self.effort,
            "intervals": self.intervals,
            "mesh": self.mesh.tolist(),
            "degree": self.degree,
            "scheme": self.scheme,
            "node_shapes": self.node_shapes.tolist(),
            "node_poses": self.node_poses.tolist(),
            "verification": None if self.verification is None else self.verification.to_dict(),
            "solver": None if self.solver is None else _plain(self.solver.to_dict()),
            "regularization": self.regularization,
            "regularization_weight": self.regularization_weight,
            "periodic": self.periodic,
            "end_shape": None if self.end_shape is None else self.end_shape.tolist(),
            "direction": None if self.direction is None else self.direction.tolist(),
            "optimality": None if self.optimality is None else self.optimality.to_dict(),
        }

    def save(self, path: str | Path) -> None:
        """Write the gait as JSON.

        Parameters
        ----------
        path
            The file to write (a ``str`` or ``os.PathLike``).

        Raises
        ------
        InputError
            ``path`` is not a path, or the file cannot be written; the message names it.
        """
        from .limits import file_path

        target = file_path(path, "gait")
        text = json.dumps(self.to_dict(), indent=1)
        try:
            target.write_text(text)
        except OSError as exc:
            raise InputError(f"cannot write gait file {str(target)!r}: {exc.strerror or exc}") from None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, swimmer: Swimmer | None = None) -> "Gait":
        """Rebuild a gait from :meth:`to_dict` output (the swimmer from its name and parameters).

        Every key is checked first (:func:`check_gait_dict`), in one pass.

        Parameters
        ----------
        data
            The dictionary (e.g. a parsed gait file).
        swimmer
            The model, for a user-built one; it must have the name and parameters stored
            in ``data``. Default: the library model ``data["model"]`` built from them.

        Raises
        ------
        InputError
            ``data`` is not a gait: the message names the first bad key and what is accepted.
        """
        fields = check_gait_dict(data, swimmer)
        return cls(**fields)

    @classmethod
    def load(cls, path: str | Path, *, swimmer: Swimmer | None = None) -> "Gait":
        """Read a gait written by :meth:`save`, checking it first (see :meth:`from_dict`).

        Its :attr:`verification` is the file's record, as saved; :func:`gaitopt.verify` checks the
        gait again (``gaitopt show`` and ``gaitopt verify`` do).

        Parameters
        ----------
        path
            The gait file (JSON).
        swimmer
            The model, for a user-built one (see :meth:`from_dict`).

        Raises
        ------
        InputError
            ``path`` is not a ``str`` or ``os.PathLike``; the file cannot be read, is not
            UTF-8 JSON, is too large, or is not a gait; the message names the file.
        """
        from .limits import MAX_GAIT_FILE_BYTES, read_limited

        try:
            data = json.loads(read_limited(path, MAX_GAIT_FILE_BYTES, "gait").decode("utf-8"))
        except OSError as exc:
            raise InputError(f"cannot read gait file {str(path)!r}: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"gait file {str(path)!r} is not UTF-8 text (byte {exc.start})") from None
        except (json.JSONDecodeError, RecursionError) as exc:
            raise InputError(f"gait file {str(path)!r} is not valid JSON: {exc}") from None
        try:
            return cls.from_dict(data, swimmer=swimmer)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Gait):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def closure(self, verification: Verification, digits: int = 2) -> tuple[str, str]:
        """How a verification's :attr:`~Verification.loop_closure` reads for this gait: ``("loop closure", value)``,
        for a free stroke ``("end-shape error", value)``, or ``("end shape", "free (not checked)")`` when its end is free.

        Parameters
        ----------
        verification
            The verification of this gait (its own, or a new one of :func:`gaitopt.verify`).
        digits
            Digits after the point of the value.
        """
        if self.periodic:
            return "loop closure", f"{verification.loop_closure:.{digits}e}"
        if self.end_shape is None:
            return "end shape", "free (not checked)"
        return "end-shape error", f"{verification.loop_closure:.{digits}e}"

    @property
    def has_target(self) -> bool:
        """Whether the gait was planned to a given target; else (target-free objectives, prescribed
        gaits) :attr:`target` is only the pose it reaches."""
        return self.objective not in TARGET_FREE_OBJECTIVES and self.objective != PRESCRIBED_OBJECTIVE

    def title(self) -> str:
        """One line naming the gait: a gait (or free stroke) of its model to its target, or
        reaching a pose for the target-free objectives and prescribed gaits (no target was given)."""
        kind = "gait" if self.periodic else "free stroke"
        pose = f"(x, y, theta) = ({', '.join(f'{c:.6g}' for c in rounding_noise_to_zero(self.target))})"
        return f"{kind} of {self.swimmer.name} {'to target' if self.has_target else 'reaching'} {pose}"

    def summary(self) -> str:
        """A few lines for people: status, energy, errors, iterations and time."""
        v = self.verification
        lines = [
            self.title(),
            f"  status        {self.status.value}",
            f"  objective     {self.objective}; energy {self.energy:.6g}, effort {self.effort:.6g} (over {self.cycles} cycle{'s' if self.cycles > 1 else ''})",
            f"  duration      T = {self.duration:.6g} per cycle, K = {self.cycles}",
            f"  per cycle     displacement ({', '.join(f'{c:.6g}' for c in rounding_noise_to_zero(self.cycle_displacement))}), speed {self.speed:.6g}, "
            f"efficiency {self.efficiency():.6g}, energy {self.energy_per_cycle:.6g}",
        ]
        if v is not None:
            closure, value = self.closure(v)
            label = "verified     " if v.passed else "NOT verified "  # a prescribed gait keeps its status when it fails
            lines.append(f"  {label} pose error {v.pose_error_norm:.2e}, {closure} {value}, energy rel. diff {v.energy_error:.1e} ({v.integrator})")
            if v.bounds_note():
                lines.append(f"  bounds        {v.bounds_note()}")
        r = self.solver
        if r is not None:
            objs, what = r.start_objectives, "objectives"
            if self.objective in TARGET_FREE_OBJECTIVES:  # the NLP minimises minus the maximised quantity
                objs, what = [-o for o in objs], f"{self.objective} values"
            spread = f"; {what} of converged starts {min(objs):.4g} .. {max(objs):.4g}" if len(objs) > 1 else ""
            lines.append(
                f"  solver        {r.iterations} IPOPT iterations; starts {r.starts}, converged {r.converged}"
                f"{spread}; N = {self.intervals}, d = {self.degree}; build {r.build_time:.3f} s, solve {r.solve_time:.3f} s"
            )
        if self.optimality is not None:
            lines.append(f"  optimality    {self.optimality.summary()}")
        if self.status is Status.PRESCRIBED and self.failure():
            lines.append(f"  FAILED        {self.failure()}")
        return "\n".join(lines)


FAR_SPANS = 10.0  # how far (in spans of its bounds) a drawn gait's shape variable may lie beyond them


def far_beyond_bounds(gait: Gait) -> str:
    """Why ``gait`` cannot be drawn: a shape variable more than :data:`FAR_SPANS` spans beyond the
    model's bounds (a garbage iterate, or a hand-edited file); empty when it can.

    Parameters
    ----------
    gait
        The gait.
    """
    sw = gait.swimmer
    lo, hi = np.asarray(sw.lower, float), np.asarray(sw.upper, float)
    for i, var in enumerate(sw.shape_names):
        reach = gait.node_shapes[..., i]
        if reach.min() < lo[i] - FAR_SPANS * (hi[i] - lo[i]) or reach.max() > hi[i] + FAR_SPANS * (hi[i] - lo[i]):
            return (
                f"the gait's {var} ranges over [{reach.min():g}, {reach.max():g}], more than {FAR_SPANS:g} spans beyond "
                f"the model's bounds [{lo[i]:g}, {hi[i]:g}]"
            )
    return ""


def rounding_noise_to_zero(v: np.ndarray) -> np.ndarray:
    """``v`` with entries below 1e-12 of its largest set to 0 (for printing: -3.9e-33 is a 0).

    Parameters
    ----------
    v
        The numbers to print.
    """
    v = np.asarray(v, float)
    return np.where(np.abs(v) <= 1e-12 * max(float(np.abs(v).max()), 1e-300), 0.0, v)


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, Enum):
        return x.value
    return x


def _tuples(params: Mapping[str, Any]) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in params.items()}


_REQUIRED = (
    "format", "model", "parameters", "target", "cycles", "duration", "objective", "status", "energy", "effort",
    "intervals", "degree", "scheme", "node_shapes", "node_poses",
)
_OPTIONAL = ("mesh", "verification", "solver", "regularization", "regularization_weight", "periodic", "end_shape", "direction", "optimality")
_OLD_ONLY = ("iterations", "build_time", "solve_time", "stats")  # format 1's solver statistics, not read


def _real(
    data: Mapping[str, Any], key: str, *, positive: bool = False, nonnegative: bool = False, allow_nan: bool = False, where: str = "gait key"
) -> float:
    """``data[key]`` as a float (``bool`` is not a number), or :class:`InputError` naming ``where`` and ``key``."""
    v = data[key]
    ok = not isinstance(v, bool) and isinstance(v, (int, float)) and (np.isfinite(v) or (allow_nan and np.isnan(v)))
    if ok and not np.isnan(v):
        ok = (v > 0 or not positive) and (v >= 0 or not nonnegative)
    if not ok:
        what = "a positive" if positive else "a non-negative" if nonnegative else "a finite"
        raise InputError(f"{where} {key!r} must be {what} number{' (or NaN)' if allow_nan else ''}, got {v!r}")
    return float(v)


def _int(data: Mapping[str, Any], key: str, lo: int, hi: int) -> int:
    v = data[key]
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise InputError(f"gait key {key!r} must be an integer in {lo}..{hi}, got {v!r}")
    return v


def _array(data: Mapping[str, Any], key: str, shape: tuple[int, ...], why: str = "") -> np.ndarray:
    try:
        a = np.array(data[key], dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"gait key {key!r} must be a regular array of numbers of shape {shape}") from None
    if a.shape != shape:
        raise InputError(f"gait key {key!r} must have shape {shape}{f' ({why})' if why else ''}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"gait key {key!r} holds a value that is not finite")
    return a


def check_gait_dict(data: Any, swimmer: Swimmer | None = None) -> dict[str, Any]:
    """Check a gait dictionary (:meth:`Gait.to_dict` output) in one pass; return the Gait's fields.

    Parameters
    ----------
    data
        The parsed gait file.
    swimmer
        A model given by the caller: it must match the stored model name and parameters.

    Raises
    ------
    InputError
        The first problem found: a key missing or unknown, a value of the wrong type,
        size or range, arrays that do not fit intervals, degree and model, an unknown
        status, or a swimmer other than the stored one.
    """
    from ._collocation import SCHEMES
    from .limits import MAX_CYCLES, MAX_DEGREE, MAX_INTERVALS, MAX_REFINE, check_duration, check_target_reach
    from .problem import OBJECTIVES, Regularization

    if not isinstance(data, Mapping):
        raise InputError(f"a gait file holds a JSON object, got {type(data).__name__}")
    fmt = data.get("format")
    if fmt != FORMAT and fmt not in _OLD_FORMATS:
        raise InputError(f"not a gaitopt gait file (format {fmt!r}, expected {FORMAT!r})")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise InputError(f"gait keys missing: {', '.join(missing)}")
    accepted = _REQUIRED + _OPTIONAL + (_OLD_ONLY if fmt in _OLD_FORMATS else ())
    unknown = [k for k in data if k not in accepted]
    if unknown:
        raise InputError(f"unknown gait key {unknown[0]!r}; accepted: {', '.join(accepted)}")
    model, params = data["model"], data["parameters"]
    if not isinstance(model, str):
        raise InputError(f"gait key 'model' must be a model's name, got {model!r}")
    if swimmer is None and model not in models.available():
        raise InputError(
            f"gait key 'model' must be one of {', '.join(models.available())}, got {model!r} (a gait of a swimmer "
            "of your own loads with Gait.load(path, swimmer=...); the CLI reads gaits of the library's models only)"
        )
    if not isinstance(params, Mapping):
        raise InputError(f"gait key 'parameters' must be an object, got {params!r}")
    if swimmer is None:
        try:
            swimmer = models.create(model, **_tuples(params))
        except (InputError, ValueError, TypeError) as exc:
            raise InputError(f"gait key 'parameters' does not build model {model!r}: {exc}") from None
    elif not isinstance(swimmer, Swimmer):
        raise InputError(f"swimmer must be a gaitopt Swimmer, got {type(swimmer).__name__}")
    elif swimmer.name != model or _plain(dict(swimmer.parameters)) != _plain(dict(params)):
        raise InputError(
            f"the gait was planned for {model!r} with parameters {dict(params)}, not for the given swimmer "
            f"{swimmer.name!r} with parameters {_plain(dict(swimmer.parameters))}"
        )
    target = _array(data, "target", (3,), "x, y, theta")
    cycles = _int(data, "cycles", 1, MAX_CYCLES)
    try:
        check_target_reach(target, swimmer.length_scale, cycles)  # as a problem file's: far beyond, verification overflows
    except InputError as exc:
        raise InputError(f"gait key 'target': {exc}") from None
    intervals = _int(data, "intervals", 1, MAX_INTERVALS * 3**MAX_REFINE)  # refined meshes grow (at most 3x each)
    degree = _int(data, "degree", 1, MAX_DEGREE)
    duration = check_duration("gait key 'duration'", _real(data, "duration", positive=True))  # the planner's and simulate_gait's range
    energy, effort = _real(data, "energy", nonnegative=True), _real(data, "effort", nonnegative=True)
    objectives = OBJECTIVES + (PRESCRIBED_OBJECTIVE,)
    if data["objective"] not in objectives:
        raise InputError(f"gait key 'objective' must be one of {', '.join(objectives)}, got {data['objective']!r}")
    if data["status"] not in [s.value for s in Status]:
        raise InputError(f"gait key 'status' must be one of {', '.join(s.value for s in Status)}, got {data['status']!r}")
    if data["scheme"] not in SCHEMES:
        raise InputError(f"gait key 'scheme' must be one of {', '.join(SCHEMES)}, got {data['scheme']!r}")
    node_shapes = _array(data, "node_shapes", (intervals, degree + 1, swimmer.n_shape), "from intervals, degree and the model")
    node_poses = _array(data, "node_poses", (intervals, degree + 1, 3), "from intervals and degree")
    if data.get("mesh") is None:
        mesh = np.linspace(0.0, 1.0, intervals + 1)
    else:
        mesh = _array(data, "mesh", (intervals + 1,), "intervals + 1")
        if mesh[0] != 0.0 or mesh[-1] != 1.0 or np.any(np.diff(mesh) <= 0):
            bad = int(np.argmax(np.diff(mesh) <= 0)) if np.any(np.diff(mesh) <= 0) else None
            where = f"mesh[{bad}] = {float(mesh[bad])!r} is followed by {float(mesh[bad + 1])!r}" if bad is not None else f"it runs from {float(mesh[0])!r} to {float(mesh[-1])!r}"
            raise InputError(f"gait key 'mesh' must increase from 0 to 1 ({intervals + 1} values); {where}")
    if fmt in _OLD_FORMATS and not isinstance(data.get("stats", {}), Mapping):
        raise InputError(f"gait key 'stats' must be an object, got {data['stats']!r}")
    regularization = data.get("regularization", "none")
    if regularization not in [r.value for r in Regularization]:
        raise InputError(f"gait key 'regularization' must be one of {', '.join(r.value for r in Regularization)}, got {regularization!r}")
    weight = _real(data, "regularization_weight", nonnegative=True) if "regularization_weight" in data else 0.0
    ver = data.get("verification")
    if ver is not None:
        names = list(Verification.__dataclass_fields__)
        if not isinstance(ver, Mapping) or set(ver) - set(names):
            raise InputError(f"gait key 'verification' must be an object with keys among {', '.join(names)}")
        try:
            ver = Verification.from_dict(ver)
        except (TypeError, ValueError, KeyError) as exc:
            raise InputError(f"gait key 'verification' is malformed: {exc}") from None
    solver = _optional_record(data, "solver", SolverReport.from_dict)
    optimality = _optional_record(data, "optimality", OptimalityEvidence.from_dict)
    if optimality is not None and "quantity" not in data["optimality"] and data["objective"] in TARGET_FREE_OBJECTIVES:
        # saved before evidence said what it holds: the negated maximised values, in that order
        values = tuple(-v for v in optimality.energies)
        optimality = replace(optimality, energies=values, quantity=str(data["objective"]))
    return _checked_form(dict(
        swimmer=swimmer, target=target, cycles=cycles, duration=duration, objective=data["objective"], status=data["status"],
        energy=energy, effort=effort, intervals=intervals, degree=degree, scheme=data["scheme"], node_shapes=node_shapes,
        node_poses=node_poses, mesh=mesh, verification=ver, solver=solver, regularization=regularization,
        regularization_weight=weight, optimality=optimality, **_form_fields(data, swimmer.n_shape),
    ))


def _checked_form(fields: dict[str, Any]) -> dict[str, Any]:
    """``fields`` of a gait file, refused where they combine as no problem does (as :func:`gaitopt.problem.make_problem`)."""
    if fields["objective"] == "efficiency" and not fields["periodic"]:
        raise InputError("gait key 'periodic' is false, but objective 'efficiency' is for periodic gaits only (a free stroke maximises the displacement)")
    if not fields["periodic"] and fields["cycles"] != 1:
        raise InputError(f"gait key 'periodic' is false, but 'cycles' is {fields['cycles']}: a free stroke is one horizon (cycles 1)")
    return fields


def _optional_record(data: Mapping[str, Any], key: str, build: Any) -> Any:
    """``build(data[key])``, or ``None`` where the key is absent or null; a malformed record is an InputError."""
    value = data.get(key)
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise InputError(f"gait key {key!r} must be an object (as Gait.save writes it) or null, got {reprlib.repr(value)}")
    try:
        return build(value)
    except InputError:  # already names the key and what is accepted
        raise
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise InputError(f"gait key {key!r} is malformed: {exc!r}") from None


def _form_fields(data: Mapping[str, Any], n: int) -> dict[str, Any]:
    """The problem-form keys of a gait file (``periodic``, ``end_shape``, ``direction``), checked."""
    periodic = data.get("periodic", True)
    if not isinstance(periodic, bool):
        raise InputError(f"gait key 'periodic' must be true or false, got {periodic!r}")
    end_shape = None if data.get("end_shape") is None else _array(data, "end_shape", (n,), "one value per shape variable")
    direction = None if data.get("direction") is None else _array(data, "direction", (3,), "weights on x, y, theta")
    if direction is not None:
        try:
            checked_direction(direction, "or null")
        except InputError as exc:
            raise InputError(f"gait key {exc}") from None
    return {"periodic": periodic, "end_shape": end_shape, "direction": direction}
