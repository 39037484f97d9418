"""The gait-planning problem, kept apart from its discretisation.

A :class:`PlanningProblem` holds the validated settings of one planning task: the
swimmer, the number of cycles ``K``, the cycle duration ``T`` (fixed or free), the
objective, the start shape, bounds and rate bounds, and how a degenerate dissipation
metric is handled. :func:`make_problem` checks every argument in one pass, before any
NLP is built.

Problem forms (the objective and what the gait must reach):

* ``"energy"``, ``"effort"``, ``"time"``: the cheapest gait to a given target pose;
* ``"displacement"``: the largest displacement ``d`` per cycle, with ``d = w . g_c``
  (``w`` the ``direction`` weights on ``(x, y, theta)``, normalised to ``|w| = 1``, ``g_c``
  the pose after one cycle in the start frame) or ``d = |(x, y)|`` when ``direction`` is
  ``None``; no target.
  ``transverse="zero"`` pins the components of ``g_c`` with zero weight to 0;
* ``"efficiency"``: the largest ``d / sqrt(E T)`` (``E`` the energy per cycle): for a
  loop run at constant power, the displacement per unit metric length of the loop;
  periodic gaits only. Where the null effort is regularised (shape directions that
  dissipate nothing, e.g. the growing swimmer), ``E`` in the maximised ratio includes the
  term ``w int |P^T u|^2 dt``, while ``Gait.efficiency()`` reports the physical ``E``
  alone, so it is the higher of the two; ``null_effort=0`` maximises the physical ratio
  (under the rate bounds that then keep it finite).
  Its default start is free (:func:`default_start`), GeometricSystemPlotter's problem, the
  loop anywhere in shape space: Purcell's forward answer (transverse pinned) is 0.0642 at
  every T. Two things leave the efficiency without a maximiser, and the answer is then a
  local optimum of a few strokes, which can change with T, the mesh or rounding:

  - a fixed start (e.g. ``start="reference"``): a gait that leaves the start, repeats an
    efficient stroke and comes back shares the transit among more strokes, so its
    efficiency grows with their number, towards that of the stroke alone (Purcell's from
    its reference shape at T = 1: 0.0571 with four strokes until session 16, 0.0486 with one since);
  - a direction that the swimmer's best loop (with no net turn) does not move along from
    any of its points (a free start elsewhere on a loop turns its start frame by the body's
    orientation there): a loop C that turns by the angle mapping that loop's motion ``v``
    onto the direction, the loop m times, then C backwards move by ``C v^m C^-1``, a pure
    translation ``m |v|`` along the direction (C's own translation cancels), at efficiency
    ``m |v| / (2 L_C + m L)`` (``L = sqrt(E T)`` of each piece at constant power), which
    tends to the loop's own. The stretching swimmer's best loop moves sideways (0.1696)
    and keeps its orientation throughout, so its forward answer (0.1240, which turns by up
    to 1.27 rad within the cycle) lies below that supremum; ``search="growth"`` and finer
    meshes reach farther (0.1330; from the reference shape ``search="growth"`` returns 0.1275,
    verified on 165 intervals, against the search's 0.1181; the grown gait of sessions 19-21,
    of many strokes, climbed to 0.1579 on 195 intervals and 0.1592 on 453, at IPOPT's
    iteration limit, verified on neither; ``benchmarks/results/problem_forms.json``).

  The bound to compare with: a gait along a direction ``w`` on (x, y) alone (no weight on
  theta) with ``transverse="zero"`` is a feasible gait of ``direction=None`` with
  ``transverse="zero"`` (``|(x, y)| >= w . (x, y)`` for ``|w| = 1``, no rotation), the best
  loop in any direction, so the global optimum of that problem (free start) bounds every
  such answer, from a fixed start too; the planner's answer to it is a local optimum as
  well (growing's falls below its forward answer). ``tests/test_problem_forms.py`` checks
  the bound and the supremum for stretching; ``benchmarks/problem_forms.py`` tabulates both
  problems for every model. A free transverse motion is no such gait: Purcell's forward
  efficiency with ``transverse="free"`` is 0.0888, turning 0.54 rad per cycle. To probe a
  fixed start's strokes, compare its answer with ``objective="displacement"`` under
  ``max_energy`` budgets of a few times its energy (``benchmarks/efficiency_strokes.py``).

``periodic=False`` makes a free stroke: one horizon of length ``T`` whose end shape is
``end`` (a shape, ``"free"`` or ``"start"``) instead of the start shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
import reprlib
from typing import Any, Literal, Sequence, Union

import numpy as np

from . import se2
from .body import Swimmer, check_integer, degrees_hint, real_array
from .errors import InputError
from .limits import check_duration, check_energy_budget, check_limit, check_solver_bound

Objective = Literal["energy", "effort", "time", "displacement", "efficiency"]
OBJECTIVES: tuple[str, ...] = ("energy", "effort", "time", "displacement", "efficiency")
# objectives that take no target pose: they maximise a displacement
TARGET_FREE_OBJECTIVES: tuple[str, ...] = ("displacement", "efficiency")
DISSIPATION_OBJECTIVES: tuple[str, ...] = ("energy", "efficiency")  # those whose energy regularises null directions (null_effort)
Start = Union[None, Literal["free", "reference"], Sequence[float]]
Transverse = Literal["free", "zero"]
TRANSVERSE: tuple[str, ...] = ("free", "zero")
End = Union[None, Literal["free", "start"], Sequence[float]]

# Below this fraction of the largest eigenvalue of M(s0), a direction dissipates nothing.
NULL_RTOL = 1e-9
# Weight of the effort term added on null directions of M, relative to the largest eigenvalue of M(s0).
NULL_EFFORT_WEIGHT = 1e-3


class EndCondition(str, Enum):
    """What the shape must be at the end of the horizon ``T`` (one cycle)."""

    START = "start"  # s(T) = s(0): a periodic gait, or a free stroke that returns to its start shape
    SHAPE = "shape"  # s(T) = a given shape (PlanningProblem.end_shape)
    FREE = "free"  # s(T) is chosen by the optimiser


class Regularization(str, Enum):
    """How the planner makes the energy problem well posed where M(s) is singular."""

    NONE = "none"  # M is positive definite along the start shape
    RATE_BOUND = "rate_bound"  # null_effort=0: every null direction of M must be rate bounded
    EFFORT_TERM = "effort_term"  # a small effort term is added on the null directions (default)


@dataclass(frozen=True)
class PlanningProblem:
    """Validated settings of a gait-planning problem (see :class:`gaitopt.Planner`), made by :func:`make_problem`.

    Parameters
    ----------
    swimmer
        The model.
    cycles
        Number K of repetitions of the gait.
    duration
        Cycle duration T, or the range ``(T_min, T_max)`` of a free one.
    objective
        What is optimised (:data:`OBJECTIVES`).
    start
        Start shape ``s(0)``; ``None`` when the optimiser chooses it.
    lower, upper
        Shape bounds.
    max_rate
        Bounds on ``|u_i|`` (``inf`` where unbounded).
    null_directions
        Orthonormal basis (n x k) of the null space of ``M(s0)``.
    regularization, regularization_weight
        What is added to the energy along those null directions, and its weight.
    direction
        Unit weights ``w`` on ``(x, y, theta)`` of the maximised displacement; ``None`` for ``|(x, y)|``.
    transverse
        ``"zero"`` pins the components of the displacement outside ``direction`` to 0.
    max_energy
        Energy budget per cycle (displacement objective), or ``None``.
    periodic
        ``False`` for a free stroke.
    end, end_shape
        The end condition of the shape (:class:`EndCondition`) and, for ``SHAPE``, the end shape.
    """

    swimmer: Swimmer
    cycles: int
    duration: float | tuple[float, float]
    objective: Objective
    start: np.ndarray | None  # None: the optimiser chooses the start shape ("free")
    lower: np.ndarray
    upper: np.ndarray
    max_rate: np.ndarray  # inf where unbounded
    null_directions: np.ndarray  # n x k, orthonormal null space of M(s0) (k may be 0)
    regularization: Regularization
    regularization_weight: float
    direction: np.ndarray | None = None  # weights w on (x, y, theta); None: |(x, y)| (displacement objectives)
    transverse: Transverse = "free"  # "zero": the components of g_c with zero weight are pinned to 0
    max_energy: float | None = None  # energy budget per cycle (displacement objectives)
    periodic: bool = True
    end: EndCondition = EndCondition.START
    end_shape: np.ndarray | None = None  # the end shape when end is EndCondition.SHAPE

    @property
    def needs_target(self) -> bool:
        """Whether the problem is solved for a target pose (the energy, effort and time objectives)."""
        return self.objective not in TARGET_FREE_OBJECTIVES

    @property
    def pinned_components(self) -> tuple[int, ...]:
        """Indices of ``(x, y, theta)`` pinned to 0 at the end of a cycle (``transverse="zero"``)."""
        if self.needs_target or self.transverse != "zero":
            return ()
        if self.direction is None:
            return (2,)  # |(x, y)| in any direction: only the rotation is transverse
        return tuple(int(k) for k in np.flatnonzero(self.direction == 0))

    @property
    def free_duration(self) -> bool:
        return isinstance(self.duration, tuple)

    @property
    def free_start(self) -> bool:
        return self.start is None

    @property
    def nominal_start(self) -> np.ndarray:
        """The start shape, or the reference shape (clipped to the bounds) when it is free."""
        if self.start is not None:
            return self.start
        return np.clip(self.swimmer.reference_shape, self.lower, self.upper)

    @property
    def nominal_duration(self) -> float:
        if isinstance(self.duration, tuple):
            return float(np.sqrt(self.duration[0] * self.duration[1]))
        return float(self.duration)


def _bounds(sw: Swimmer, value: Any, default: np.ndarray, name: str) -> np.ndarray:
    if value is None:
        return np.array(default, dtype=float)
    arr = real_array(name, value, f"{sw.n_shape} numbers ({', '.join(sw.shape_names)})").reshape(-1)
    if arr.size != sw.n_shape or not np.all(np.isfinite(arr)):
        raise InputError(f"{name} must be {sw.n_shape} finite numbers ({', '.join(sw.shape_names)}), got {value!r}")
    for var, v, lo, hi in zip(sw.shape_names, arr, sw.lower, sw.upper):
        if not lo <= v <= hi:  # the model is valid there only (its verification checks the same bounds)
            raise InputError(
                f"{name} of {var} = {v:g} is outside the model's bounds [{lo:g}, {hi:g}] "
                "(planning bounds narrow the model's; widen them with the model's parameters)" + degrees_hint(v, lo, hi, var)
            )
    return arr


def _rates(sw: Swimmer, max_rate: Any) -> np.ndarray:
    if max_rate is None:
        return np.array([np.inf if r is None else r for r in sw.max_rate], dtype=float)
    if np.isscalar(max_rate):
        return np.full(sw.n_shape, check_solver_bound("max_rate", max_rate))
    rates = list(max_rate)
    if len(rates) != sw.n_shape:
        raise InputError(f"max_rate must be a number or {sw.n_shape} entries ({', '.join(sw.shape_names)}), got {max_rate!r}")
    return np.array([np.inf if r is None else check_solver_bound(f"max_rate of {n}", r) for n, r in zip(sw.shape_names, rates)])


def default_start(objective: str) -> str | None:
    """The start shape when none is given: ``"free"`` for the efficiency, else ``None`` (the reference shape).

    From a fixed start the efficiency generally has no maximiser (see the module docstring);
    from a free start it is GeometricSystemPlotter's problem, the loop anywhere in shape space.

    Parameters
    ----------
    objective
        The objective's name (``"energy"``, ..., ``"efficiency"``).
    """
    return "free" if objective == "efficiency" else None


def make_problem(
    swimmer: Swimmer,
    *,
    cycles: int = 1,
    duration: float | Sequence[float] = 1.0,
    objective: Objective = "energy",
    start: Start = None,
    lower: Sequence[float] | None = None,
    upper: Sequence[float] | None = None,
    max_rate: float | Sequence[float | None] | None = None,
    null_effort: float | None = None,
    direction: Sequence[float] | None = None,
    transverse: Transverse = "free",
    max_energy: float | None = None,
    periodic: bool = True,
    end: End = None,
) -> PlanningProblem:
    """Check every planning argument and return the :class:`PlanningProblem`.

    Parameters
    ----------
    swimmer
        The model.
    cycles
        Number ``K >= 1`` of repetitions of the gait (1 for a free stroke).
    duration
        Cycle duration ``T``, or a range ``(T_min, T_max)`` (energy, effort and time objectives).
    objective
        ``"energy"``, ``"effort"``, ``"time"`` (to a target), ``"displacement"`` or
        ``"efficiency"`` (no target; see the module docstring).
    start
        Start shape ``s(0)``; ``"reference"`` for the reference shape, ``"free"`` for the
        optimiser's choice; ``None`` (the default) for :func:`default_start`: the reference
        shape, or ``"free"`` for ``objective="efficiency"``.
    lower, upper
        Shape bounds (default: the model's).
    max_rate
        Bound on ``|u_i|``: a number, a sequence per variable (``None`` = unbounded) or ``None``.
    null_effort
        Where the dissipation metric is singular (the growing model's tip growth dissipates
        nothing): ``None`` adds ``NULL_EFFORT_WEIGHT * lambda_max(M(s0))`` times the effort
        along the null directions of ``M(s0)`` to the energy; a number sets that weight;
        ``0`` adds nothing and then requires a rate bound on every null direction.
    direction
        Weights ``w`` on ``(x, y, theta)`` of the displacement to maximise (not all zero),
        normalised to ``|w| = 1`` (so ``(10, 0, 0)`` is ``(1, 0, 0)``); ``None`` for the
        distance ``|(x, y)|`` (with ``transverse="zero"`` and the efficiency: the best loop in any
        direction, which bounds every efficiency along a direction on (x, y); see the module
        docstring). Displacement objectives only.
    transverse
        ``"free"`` or ``"zero"`` (pin the components of the displacement outside ``direction``).
    max_energy
        Energy budget per cycle, ``E <= max_energy`` (displacement objectives).
    periodic
        ``False`` for a free stroke: the shape need not return to its start.
    end
        End shape of a free stroke: a shape, ``"free"`` or ``"start"`` (default ``"free"``);
        must be ``None`` for a periodic gait.

    Raises
    ------
    InputError
        An unknown objective, ``cycles < 1``, a non-positive duration, bounds that are
        inverted or exclude the start shape, ``"time"`` without rate bounds, a zero
        ``direction``, ``"efficiency"`` of a free stroke, ``cycles > 1`` with a free
        stroke, a displacement objective that nothing keeps finite, ...
    ShapeBoundsError
        The start shape lies outside the bounds.
    """
    if not isinstance(swimmer, Swimmer):
        raise InputError(f"swimmer must be a gaitopt Swimmer, got {type(swimmer).__name__}")
    cycles = check_integer("cycles", cycles, 1)
    check_limit("cycles", cycles)
    check_objective(objective)
    if isinstance(duration, (list, tuple, np.ndarray)):
        if len(duration) != 2:
            raise InputError(f"duration must be a number or a range (T_min, T_max), got {duration!r}")
        lo_t, hi_t = check_duration("duration T_min", duration[0]), check_duration("duration T_max", duration[1])
        if lo_t >= hi_t:
            raise InputError(f"duration range must have T_min < T_max, got {duration!r}")
        dur: float | tuple[float, float] = (lo_t, hi_t)
    else:
        dur = check_duration("duration", duration)
    lo = _bounds(swimmer, lower, swimmer.lower, "lower")
    hi = _bounds(swimmer, upper, swimmer.upper, "upper")
    for i, name in enumerate(swimmer.shape_names):
        if not lo[i] < hi[i]:
            raise InputError(f"bounds of {name} must have lower < upper, got [{lo[i]:g}, {hi[i]:g}]")
    rates = _rates(swimmer, max_rate)
    if objective == "time":
        if not isinstance(dur, tuple):
            raise InputError("objective='time' needs a free duration: pass duration=(T_min, T_max) (in a problem file's [gait]: duration = [T_min, T_max])")
        unbounded = [n for n, r in zip(swimmer.shape_names, rates) if not np.isfinite(r)]
        if unbounded:
            raise InputError(
                f"objective='time' needs a rate bound on every shape variable; unbounded: {', '.join(unbounded)} (pass max_rate=...; in a problem file's [gait]: max_rate = ...)"
            )
    form = _problem_form(swimmer, objective, dur, rates, cycles, direction, transverse, max_energy, periodic, end)
    if start is None:
        start = default_start(objective)
    elif isinstance(start, str) and start == "reference":  # as in a problem file
        start = None
    if isinstance(start, str):
        if start != "free":
            raise InputError(f"start must be None (or 'reference'), 'free' or a shape, got {start!r}")
        s0 = None
    elif start is None:
        s0 = swimmer.reference_shape.copy()
    else:
        s0 = swimmer.validate_shape(start, check_bounds=False, name="start")
    if s0 is not None:
        _check_inside(swimmer, s0, lo, hi, "start")
        s0.setflags(write=False)

    ref = s0 if s0 is not None else np.clip(swimmer.reference_shape, lo, hi)
    M = swimmer.metric(ref, check_bounds=False)
    w, V = np.linalg.eigh(0.5 * (M + M.T))
    null = V[:, w <= NULL_RTOL * max(w.max(), 1e-300)]
    if null_effort is not None:
        if isinstance(null_effort, bool) or not isinstance(null_effort, (int, float)) or not np.isfinite(null_effort) or null_effort < 0:
            raise InputError(f"null_effort must be None or a number >= 0, got {null_effort!r}")
        if objective not in DISSIPATION_OBJECTIVES:
            raise InputError(f"null_effort weighs a term of the dissipated energy: it is for the energy and efficiency objectives, not {objective!r}")
    if form["end_shape"] is not None:
        _check_inside(swimmer, form["end_shape"], lo, hi, "end")
    if objective == "displacement" and form["max_energy"] is not None and not np.all(np.isfinite(rates)):
        # the energy budget bounds the path length only along directions that dissipate
        _require_bounded_null(swimmer, null, rates, "with max_energy the displacement objective is unbounded")
    reg, weight = Regularization.NONE, 0.0
    if objective in DISSIPATION_OBJECTIVES and null.shape[1] > 0:
        if null_effort is None or null_effort > 0:
            reg = Regularization.EFFORT_TERM
            weight = NULL_EFFORT_WEIGHT * float(w.max()) if null_effort is None else float(null_effort)
        else:
            _require_bounded_null(swimmer, null, rates, f"with null_effort=0 the {objective} problem is ill-posed")
            reg = Regularization.RATE_BOUND
    return PlanningProblem(
        swimmer=swimmer,
        cycles=int(cycles),
        duration=dur,
        objective=objective,
        start=s0,
        lower=lo,
        upper=hi,
        max_rate=rates,
        null_directions=null,
        regularization=reg,
        regularization_weight=weight,
        **form,
    )


def _require_bounded_null(swimmer: Swimmer, null: np.ndarray, rates: np.ndarray, why: str) -> None:
    """Raise unless every shape variable along a null direction of the metric is rate bounded."""
    bounded = np.isfinite(rates)
    if null.shape[1] and not np.allclose(null[~bounded, :], 0.0, atol=1e-9):
        free = [n for i, n in enumerate(swimmer.shape_names) if not bounded[i] and np.abs(null[i]).max() > 1e-9]
        raise InputError(
            f"the dissipation metric of {swimmer.name} is singular along {', '.join(free)}: {why} "
            "unless those rates are bounded (pass max_rate=...; in a problem file's [gait]: max_rate = ...)"
        )


def _check_inside(swimmer: Swimmer, s: np.ndarray, lo: np.ndarray, hi: np.ndarray, name: str) -> None:
    from .errors import ShapeBoundsError

    for i, var in enumerate(swimmer.shape_names):
        if not lo[i] <= s[i] <= hi[i]:
            raise ShapeBoundsError(
                f"{name}: {var} = {s[i]:g} is outside the planning bounds [{lo[i]:g}, {hi[i]:g}]" + degrees_hint(s[i], lo[i], hi[i], var)
            )


def _problem_form(
    swimmer: Swimmer,
    objective: str,
    duration: float | tuple[float, float],
    rates: np.ndarray,
    cycles: int,
    direction: Any,
    transverse: Any,
    max_energy: Any,
    periodic: Any,
    end: Any,
) -> dict[str, Any]:
    """Validate the problem form (direction, transverse, energy budget, periodicity, end) in one pass."""
    target_free = objective in TARGET_FREE_OBJECTIVES
    if not isinstance(periodic, (bool, np.bool_)):
        raise InputError(f"periodic must be True or False, got {periodic!r}")
    if transverse not in TRANSVERSE:
        raise InputError(f"transverse must be one of {', '.join(TRANSVERSE)}, got {transverse!r}")
    w = None
    if direction is not None:
        if not target_free:
            raise InputError(f"direction is for the displacement and efficiency objectives, not {objective!r} (which takes a target)")
        w = unit_weights(checked_direction(direction, "or None"))  # d (and the efficiency) do not scale with them
        w.setflags(write=False)
    if transverse == "zero" and not target_free:
        raise InputError(f"transverse='zero' is for the displacement and efficiency objectives, not {objective!r} (its target fixes every component)")
    if transverse == "zero" and w is not None and np.all(w != 0):
        raise InputError(
            f"transverse='zero' pins the components of the displacement that direction does not weight, and direction "
            f"{tuple(float(v) for v in direction)} weights all three: give some a zero weight, or leave transverse 'free'"
        )
    budget = None
    if max_energy is not None:
        if objective != "displacement":
            raise InputError(f"max_energy bounds the displacement objective only, not {objective!r}")
        budget = check_energy_budget(max_energy)
    if target_free and isinstance(duration, tuple):
        raise InputError(f"objective={objective!r} needs a fixed duration (it maximises the displacement in the time T), got the range {duration!r}")
    if objective == "efficiency" and not periodic:
        raise InputError(
            "objective='efficiency' is for periodic gaits only (pass periodic=True, or objective='displacement' for a free stroke; "
            "in a problem file's [gait]: periodic = true, or objective = \"displacement\")"
        )
    if objective == "displacement" and budget is None and not np.all(np.isfinite(rates)):
        unbounded = [n for n, r in zip(swimmer.shape_names, rates) if not np.isfinite(r)]
        raise InputError(
            "objective='displacement' needs a bound that keeps the displacement finite: a rate bound on every shape "
            f"variable (unbounded: {', '.join(unbounded)}; pass max_rate=...) or an energy budget (max_energy=...); "
            "in a problem file's [gait]: max_rate = ... or max_energy = ..."
        )
    end_kind, end_shape = EndCondition.START, None
    if periodic:
        if end is not None:
            raise InputError(f"end is for free strokes (periodic=False); a periodic gait ends at its start shape, got end={_shown(end)}")
    else:
        if cycles != 1:
            raise InputError(f"a free stroke (periodic=False) is one horizon: cycles must be 1, got {cycles}")
        if end is None or (isinstance(end, str) and end == "free"):
            end_kind = EndCondition.FREE
        elif isinstance(end, str):
            if end != "start":
                raise InputError(f"end must be 'free', 'start' or a shape, got {end!r}")
        else:
            end_kind = EndCondition.SHAPE
            end_shape = swimmer.validate_shape(end, check_bounds=False, name="end")
            end_shape.setflags(write=False)
    return {
        "direction": w,
        "transverse": transverse,
        "max_energy": budget,
        "periodic": bool(periodic),
        "end": end_kind,
        "end_shape": end_shape,
    }


def check_objective(objective: Any) -> None:
    """Raise :class:`InputError` unless ``objective`` is one of :data:`OBJECTIVES`.

    Parameters
    ----------
    objective
        The value to check.
    """
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r}; accepted: {', '.join(OBJECTIVES)}")


def validate_target(target: Any) -> np.ndarray:
    """Return ``target = (x, y, theta)`` as a float array, or raise :class:`InputError`."""
    g = real_array("target", target, "3 real numbers (x, y, theta)").reshape(-1)  # issue 16: no complex
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise InputError(f"target must be 3 finite numbers (x, y, theta), got {target!r}")
    return g


def _shown(value: Any) -> str:
    """``value`` for a message: an array-like as plain numbers (no ``np.float64(...)``), shortened."""
    if isinstance(value, (tuple, list, np.ndarray)):
        try:
            value = np.asarray(value).tolist()
        except ValueError:  # ragged
            pass
    return reprlib.repr(value)


def checked_direction(direction: Any, alternative: str = "") -> np.ndarray:
    """Direction weights ``w`` on ``(x, y, theta)`` as a flat float array: 3 finite numbers, not all zero.

    A row or column of 3 is flattened, as a target is (:func:`validate_target`).

    Parameters
    ----------
    direction
        The weights given.
    alternative
        What else the caller accepts, for the message (e.g. ``"or None"``).

    Raises
    ------
    InputError
        Anything but 3 finite real numbers (the message names the value), or all zero.
    """
    accepted = f"3 finite weights on (x, y, theta){' ' + alternative if alternative else ''}"
    w = real_array("direction", direction, accepted)
    if w.size != 3:
        raise InputError(f"direction must be {accepted}, got {_shown(direction)} (shape {w.shape})")
    w = w.reshape(-1)
    if not np.all(np.isfinite(w)):
        raise InputError(f"direction must be {accepted}, got {_shown(direction)}")
    if not np.any(w != 0):
        raise InputError(f"direction must not be all zero: give the weights on (x, y, theta) of the displacement, got {_shown(direction)}")
    return w


def unit_weights(w: np.ndarray) -> np.ndarray:
    """Direction weights ``w`` (not all zero) scaled to ``|w| = 1``, without overflow or underflow.

    Parameters
    ----------
    w
        Three finite weights on ``(x, y, theta)``, not all zero.
    """
    w = np.asarray(w, dtype=float) / float(np.max(np.abs(w)))  # first to order one: the norm of 1e200 overflows
    return w / float(np.linalg.norm(w))


def cycle_displacement(target: np.ndarray, cycles: int) -> np.ndarray:
    """``g_c = exp(log(g*) / K)``: the per-cycle pose whose K-fold repetition is ``g*``.

    The logarithm is undefined for a turn by a non-zero multiple of 2 pi with a translation;
    such a target is refused for every K (for K = 1 too: the planner's initial loops aim
    along ``log(g_c)``).
    """
    try:
        return np.asarray(se2.power(target, 1.0 / cycles), dtype=float)
    except ValueError:
        raise InputError(
            f"target {tuple(float(v) for v in target)} turns by a non-zero multiple of 2 pi while translating: "
            + ("no repeated cycle reaches it" if cycles > 1 else "the planner's initial loops aim along its logarithm, which is undefined there")
            + "; change theta slightly"
        ) from None
