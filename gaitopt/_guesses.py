"""Initial loops for the gait NLP, derived from the bracket analysis.

A small loop in the plane of shape variables (i, j) enclosing signed area ``a`` moves the
swimmer by ``a [Z_i, Z_j]`` to leading order (eq. 2.10), and a figure-eight loop by a
depth-3 bracket. Candidate loops are therefore:

* planar circles in every pair (i, j), on either side of the start shape and in both
  orientations;
* for three shape variables, the single ellipse whose projected areas solve the
  least-squares fit of the depth-2 brackets to the target (a bivector in R^3 is always a
  single plane, so one ellipse realises it);
* for two shape variables, figure-eights ``(sin 2phi, sin phi)`` and ``(sin phi, sin 2phi)``,
  which generate the depth-3 words.

Each candidate is ranked by how well its bracket prediction, checked by a cheap Lie-group
simulation, points at the target, then scaled so that its displacement matches the
target's size while staying inside the bounds. For a target beyond the reach of one
stroke, the global search also tries each loop run several times per cycle
(:func:`ranked_loops`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np

from . import lie, se2
from .body import Swimmer
from .problem import EndCondition, PlanningProblem

_STEPS = 96  # Lie-group midpoint steps of the cheap simulation (a guess needs ~1e-3 accuracy)
_MAX_RADIUS = 0.45  # in units of the room to the nearest bound; 0.5 touches it
MAX_STROKES = 4  # the most strokes per cycle of a repeated candidate loop (ranked_loops)
ELLIPSE_LABEL = "ellipse(least-squares areas)"  # the one candidate made for the target's direction
STRAIGHT_LABEL = "straight stroke"  # the start of every open free stroke's label (open_strokes)
STILL_LABEL = "still gait"  # the start of a target at the start pose: no shape change (planner._stands_still)


@dataclass(frozen=True)
class Loop:
    """A closed shape loop ``s(phi) = s0 + r * sum_k (a_k (cos k m phi - 1) + b_k sin k m phi)``, run ``m`` times.

    ``m = folds`` repeats the stroke ``m`` times per cycle (a cycle of ``m`` strokes moves by
    about ``m`` times one stroke's displacement).
    """

    label: str
    a: np.ndarray  # (2, n): harmonics 1 and 2, cosine part
    b: np.ndarray  # (2, n): sine part
    radius: float = 1.0
    folds: int = 1

    def shape(self, s0: np.ndarray, phi: np.ndarray) -> np.ndarray:
        phi = self.folds * np.asarray(phi, float)[:, None]
        out = np.repeat(s0[None, :], phi.shape[0], axis=0).astype(float)
        for k in (1, 2):
            out += self.radius * (self.a[k - 1] * (np.cos(k * phi) - 1) + self.b[k - 1] * np.sin(k * phi))
        return out

    def rate(self, phi: np.ndarray) -> np.ndarray:
        m = self.folds
        phi = m * np.asarray(phi, float)[:, None]
        out = 0.0
        for k in (1, 2):
            out = out + self.radius * k * m * (-self.a[k - 1] * np.sin(k * phi) + self.b[k - 1] * np.cos(k * phi))
        return out

    def scaled(self, radius: float) -> "Loop":
        return replace(self, radius=float(radius))

    def repeated(self, folds: int, radius: float) -> "Loop":
        """This stroke run ``folds`` times per cycle, at ``radius``."""
        return replace(self, label=f"{self.label}, {folds} strokes", radius=float(radius), folds=int(folds))

    def mirrored(self, sym: "Symmetry") -> "Loop":
        """The image under ``sym`` of this loop through a start ``s0`` that ``sym`` fixes (``s - s0`` maps by ``P``)."""
        return replace(self, label=f"{self.label} {sym.label}", a=self.a @ sym.P.T, b=self.b @ sym.P.T)

    def reversed(self) -> "Loop":
        """``s(-phi)``: the same loop run backwards, through ``s0`` at ``phi = 0``; it moves by exactly ``g^-1``
        (the steps of :func:`displacement` are the inverse ones, in reverse order)."""
        return replace(self, label=f"{self.label}, reversed", b=-self.b)

    def vector(self) -> np.ndarray:
        """The scaled coefficients and the strokes per cycle in one vector: equal vectors are the same loop."""
        return np.concatenate([self.a.ravel() * self.radius, self.b.ravel() * self.radius, [self.folds]])


@dataclass(frozen=True)
class Stroke:
    """An open stroke ``s(phi) = s0 + delta phi / (2 pi)``: the straight line from ``s0`` to ``s0 + delta``.

    The guess of a free stroke with an open end (``end`` free or a shape), which moves at first
    order, ``g ~ exp(A(s0) delta)``: the scallop theorem forbids net motion to closed paths only,
    so a model that no loop moves (one shape variable) still swims by such a stroke. It has the
    interface of :class:`Loop` that :func:`loop_nodes` and :func:`displacement` use.
    """

    label: str
    delta: np.ndarray

    def shape(self, s0: np.ndarray, phi: np.ndarray) -> np.ndarray:
        return s0[None, :] + np.asarray(phi, float)[:, None] / (2 * np.pi) * self.delta[None, :]

    def rate(self, phi: np.ndarray) -> np.ndarray:
        return np.repeat(self.delta[None, :] / (2 * np.pi), np.size(phi), axis=0)


def open_strokes(pb: PlanningProblem, s0: np.ndarray, g_c: np.ndarray | None) -> list[Stroke]:
    """The straight strokes that start a free stroke with an open end (none for a closed one).

    To an end shape: the line to it. With a free end: the shape change whose first-order motion
    ``A(s0) delta`` best matches the target's ``log g_c`` (least squares, rows weighted by the
    model's pose scale as the loops' ranking is), or, without a target, climbs the maximised
    displacement fastest (``delta`` along ``A(s0)^T w``; without a direction, along the x or y row
    of ``A``, the larger); scaled to stay inside the bounds (at most 90% of the way to the nearest
    one along the line).
    """
    if pb.periodic or pb.end is EndCondition.START:
        return []
    if pb.end is EndCondition.SHAPE:
        delta = np.asarray(pb.end_shape, float) - s0
        return [Stroke(f"{STRAIGHT_LABEL} to the end shape", delta)] if np.linalg.norm(delta) > 1e-14 else []
    A = pb.swimmer.connections(s0[None, :])[0]  # (3, n)
    if pb.needs_target and g_c is not None:
        delta = np.linalg.lstsq(_normalised(pb, A.T).T, _normalised(pb, se2.log(g_c)), rcond=None)[0]
        label = f"{STRAIGHT_LABEL} towards the target"
    else:
        if pb.direction is None:  # |(x, y)|: either way in the plane
            delta = A[int(np.argmax(np.linalg.norm(A[:2], axis=1)))]
        else:
            delta = A.T @ np.asarray(pb.direction, float)
        label = f"{STRAIGHT_LABEL} along the direction"
    if not np.all(np.isfinite(delta)) or np.linalg.norm(delta) < 1e-14:
        return []
    lo, hi = np.asarray(pb.lower, float), np.asarray(pb.upper, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(delta > 0, (hi - s0) / delta, np.where(delta < 0, (lo - s0) / delta, np.inf))
    reach = float(np.min(room))  # the largest step along delta that stays inside
    if pb.needs_target and g_c is not None:
        scale = min(1.0, 0.9 * reach)  # the first-order step, unless it leaves the bounds
    else:
        scale = 0.9 * reach
    return [Stroke(label, delta * scale)] if np.isfinite(scale) and scale > 0 else []


def straight_stroke_score(pb: PlanningProblem, s0: np.ndarray) -> float:
    """The displacement ``d`` (:func:`objective_displacement`) of a free stroke's straight start
    (:func:`open_strokes`), shrunk as the loops are to the rate bounds (:func:`rate_peak`).

    Parameters
    ----------
    pb
        A target-free planning problem.
    s0
        The start shape.

    Returns
    -------
    float
        ``d`` of the first straight start, 0 when there is none (a closed shape path).
    """
    strokes = open_strokes(pb, s0, None)
    if not strokes:
        return 0.0
    stroke = strokes[0]
    peak = rate_peak(pb, stroke)
    if peak > 1:
        stroke = replace(stroke, delta=stroke.delta * 0.9 / peak)
    return objective_displacement(pb, displacement(pb, s0, stroke))


def free_start_score(pb: PlanningProblem) -> float:
    """The best candidate loop's score (:func:`scored_objective_loops`) from the shapes halfway from the
    nominal start to each bound along each shape axis (0 if none): a free start's optimum may lie
    where the brackets are larger (sliding's reference shape is symmetric, and there the x-part of
    its depth-2 bracket vanishes: within max_rate = 1e-3 its loops score 4e-12 there, 1.4e-8
    halfway to a bound of its second shape variable).

    Parameters
    ----------
    pb
        A target-free planning problem (its nominal start and shape bounds).
    """
    s0, lo, hi = pb.nominal_start, np.asarray(pb.lower, float), np.asarray(pb.upper, float)
    shapes = []
    for i in range(s0.size):
        for bound in (lo[i], hi[i]):
            if np.isfinite(bound):
                s = s0.copy()
                s[i] += 0.5 * (bound - s0[i])
                shapes.append(s)
    scores = [scored[0][1] for scored in (scored_objective_loops(pb, s) for s in shapes) if scored]
    return max(scores, key=abs, default=0.0)


def rate_peak(pb: PlanningProblem, loop: Loop | Stroke) -> float:
    """The largest ratio of a loop's (or a stroke's) shape rate, run over the nominal duration, to its rate bound (0 if none is bounded).

    Parameters
    ----------
    pb
        The planning problem (its ``max_rate``, inf where unbounded, and ``nominal_duration``).
    loop
        The loop or stroke, one traversal per cycle.
    """
    bounded = np.isfinite(pb.max_rate)
    if not bounded.any():
        return 0.0
    phi = (np.arange(_STEPS) + 0.5) * (2 * np.pi / _STEPS)
    return float(np.max(np.abs(loop.rate(phi))[:, bounded] * (2 * np.pi / pb.nominal_duration) / pb.max_rate[bounded]))


def objective_displacement(pb: PlanningProblem, g: np.ndarray) -> float:
    """``d`` of a pose ``g`` for a target-free objective: ``w . g`` along its direction ``w``, else ``|(x, y)|``.

    Parameters
    ----------
    pb
        The planning problem (its ``direction``).
    g
        A pose ``(x, y, theta)``.
    """
    return float(np.hypot(g[0], g[1])) if pb.direction is None else float(np.asarray(pb.direction, float) @ g)


def still(pb: PlanningProblem) -> Loop:
    """The gait that does not change shape: the loop of radius 0."""
    n = pb.swimmer.n_shape
    return Loop(STILL_LABEL, np.zeros((2, n)), np.zeros((2, n)), radius=0.0)


def _room(pb: PlanningProblem, s0: np.ndarray) -> np.ndarray:
    room = np.minimum(s0 - pb.lower, pb.upper - s0)
    span = pb.upper - pb.lower
    return np.maximum(room, 0.05 * span)  # a start on a bound still gets a usable loop


def candidate_loops(pb: PlanningProblem, s0: np.ndarray, direction: np.ndarray) -> list[Loop]:
    """All candidate loops (unit radius) for moving along ``direction`` (normalised se(2))."""
    sw, n = pb.swimmer, pb.swimmer.n_shape
    rho = _room(pb, s0)
    E = np.eye(n)
    loops = []
    for i, j in combinations(range(n), 2):
        for side in (1.0, -1.0):
            for orient in (1.0, -1.0):
                a = np.zeros((2, n))
                b = np.zeros((2, n))
                a[0] = side * rho[i] * E[i]
                b[0] = orient * rho[j] * E[j]
                name = f"circle({sw.shape_names[i]}, {sw.shape_names[j]}, {'+' if side * orient > 0 else '-'}, side {'+' if side < 0 else '-'})"
                loops.append(Loop(name, a, b))
        if n == 2:
            for orient in (1.0, -1.0):
                for first in (i, j):
                    second = j if first == i else i
                    a = np.zeros((2, n))
                    b = np.zeros((2, n))
                    b[1] = orient * 0.5 * rho[first] * E[first]
                    b[0] = rho[second] * E[second]
                    loops.append(Loop(f"eight({sw.shape_names[first]} twice, {'+' if orient > 0 else '-'})", a, b))
    if n == 3:
        ellipse = _bivector_ellipse(pb, s0, rho, direction)
        if ellipse is not None:
            loops.append(ellipse)
    return loops


def _bivector_ellipse(pb: PlanningProblem, s0: np.ndarray, rho: np.ndarray, direction: np.ndarray) -> Loop | None:
    """The ellipse whose (scaled) projected areas best produce ``direction`` through depth-2 brackets."""
    sw = pb.swimmer
    pairs = list(combinations(range(3), 2))
    Bm = np.asarray(lie.bracket_function(sw, pairs)(s0)) * sw.pose_scale[:, None]
    Bm = Bm * np.array([rho[i] * rho[j] for i, j in pairs])[None, :]  # per unit scaled area
    c, *_ = np.linalg.lstsq(Bm, direction, rcond=None)
    if not np.all(np.isfinite(c)) or np.linalg.norm(c) == 0:
        return None
    w = np.array([c[2], -c[1], c[0]])  # Hodge dual of the bivector (c01, c02, c12)
    a = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 * np.linalg.norm(w) else [0.0, 1.0, 0.0])
    a = a / np.linalg.norm(a) * np.sqrt(np.linalg.norm(w))
    bvec = np.cross(w, a) / np.dot(a, a)  # a x b = w
    ax = np.zeros((2, 3))
    bx = np.zeros((2, 3))
    ax[0], bx[0] = a * rho, bvec * rho
    peak = np.max(np.abs(np.concatenate([2 * a, bvec])))  # extent in units of rho
    return Loop(ELLIPSE_LABEL, ax / peak, bx / peak)


def _loop_poses(pb: PlanningProblem, s0: np.ndarray, loop: Loop, phi: np.ndarray) -> np.ndarray:
    """Poses after each of the ``_STEPS`` equal steps of one traversal (and the start), by a
    Lie-group midpoint rule at the step midpoints ``phi``."""
    A = pb.swimmer.connections(loop.shape(s0, phi))
    xi = np.einsum("skn,sn->sk", A, loop.rate(phi)) * (2 * np.pi / _STEPS)
    poses = [np.zeros(3)]
    for step in xi:
        poses.append(se2.compose(poses[-1], se2.exp(step)))
    return np.array(poses)


def displacement(pb: PlanningProblem, s0: np.ndarray, loop: Loop) -> np.ndarray:
    """Pose after one traversal, by a Lie-group midpoint rule (for ranking and scaling only)."""
    return _loop_poses(pb, s0, loop, (np.arange(_STEPS) + 0.5) * (2 * np.pi / _STEPS))[-1]


def _normalised(pb: PlanningProblem, v: np.ndarray) -> np.ndarray:
    return np.asarray(v, float) * pb.swimmer.pose_scale


def ranked_loops(pb: PlanningProblem, s0: np.ndarray, g_c: np.ndarray, count: int, strokes: bool = False) -> list[Loop]:
    """The ``count`` best candidate loops for cycle displacement ``g_c``, scaled to it.

    With ``strokes``, the loops follow again, each run ``m`` times per cycle: ``m`` the
    fewest strokes of its largest size (:data:`_MAX_RADIUS`) that would move as far as
    ``g_c``, at least 2 and at most :data:`MAX_STROKES`, each scaled to ``1/m`` of the way.
    The planner asks for them when a search from single strokes failed (see
    :meth:`gaitopt.Planner.solve`): a single stroke has to discover the repetition by itself,
    which IPOPT rarely does. How far one stroke reaches does not tell beforehand: the
    stretching swimmer's energy to (0.8, 0, 0) failed from single strokes (a gait of energy
    53.3 on N = 40 that failed verification, then 300 iterations on N = 263), while
    telescopic's turn of 0.3 rad, farther in units of its loops' reach, was planned from them.

    Parameters
    ----------
    pb
        The planning problem.
    s0
        The start shape the loops pass through.
    g_c
        The cycle displacement to reach.
    count
        How many loops, best-ranked first (the repeated strokes come after them).
    strokes
        Whether to add the repeated strokes (the global search's second screen).
    """
    target = _normalised(pb, se2.log(g_c))
    size = np.linalg.norm(target)
    direction = target / size if size > 0 else np.array([1.0, 0.0, 0.0])
    r0 = 0.2
    scored = []
    for loop in candidate_loops(pb, s0, direction):
        d1 = _normalised(pb, se2.log(displacement(pb, s0, loop.scaled(r0))))
        n1 = np.linalg.norm(d1)
        if n1 < 1e-14:
            continue
        scored.append((float(d1 @ direction / n1), loop, n1))
    scored.sort(key=lambda t: -t[0])
    out, repeated = [], []
    for _score, loop, n1 in scored[: max(count, 1)]:
        d2 = _normalised(pb, se2.log(displacement(pb, s0, loop.scaled(r0 / 2))))
        n2 = max(np.linalg.norm(d2), 1e-300)
        order = float(np.clip(np.log2(n1 / n2), 1.5, 3.5))

        def radius_for(distance: float, n1: float = n1, order: float = order) -> float:  # bound now, called later
            return float(min(r0 * (distance / n1) ** (1 / order), _MAX_RADIUS)) if distance > 0 else r0

        out.append(loop.scaled(radius_for(size)))
        repeated.append((loop, radius_for))
    if strokes and size > 0:
        for loop, radius_for in repeated:
            reach = np.linalg.norm(_normalised(pb, se2.log(displacement(pb, s0, loop.scaled(_MAX_RADIUS)))))
            m = int(np.clip(np.ceil(size / max(reach, 1e-300)), 2, MAX_STROKES))
            out.append(loop.repeated(m, radius_for(size / m)))
    return out


def loop_nodes(pb: PlanningProblem, s0: np.ndarray, loop: Loop, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shapes and poses of ``loop`` at normalised times ``tau`` (any shape array), for the NLP guess."""
    flat = np.asarray(tau, float).ravel()
    shapes = np.clip(loop.shape(s0, 2 * np.pi * flat), pb.lower, pb.upper)
    grid = np.linspace(0.0, 1.0, _STEPS + 1)
    P = _loop_poses(pb, s0, loop, 2 * np.pi * ((grid[:-1] + grid[1:]) / 2))
    pose_at = np.column_stack([np.interp(flat, grid, P[:, k]) for k in range(3)])
    return shapes.reshape(*np.shape(tau), -1), pose_at.reshape(*np.shape(tau), 3)


def objective_loops(pb: PlanningProblem, s0: np.ndarray, count: int) -> list[Loop]:
    """The ``count`` best loops for the target-free objectives (:func:`scored_objective_loops`)."""
    return [loop for loop, _ in scored_objective_loops(pb, s0)[:count]]


def scored_objective_loops(pb: PlanningProblem, s0: np.ndarray) -> list[tuple[Loop, float]]:
    """Every candidate loop for the target-free objectives with its score, ranked by the objective itself, best first.

    Parameters
    ----------
    pb
        A target-free planning problem.
    s0
        The start shape of the loops.

    Returns
    -------
    list
        ``(loop, score)`` pairs, best first, without repeated starts (:func:`_without_repeated_starts`);
        a rate-bounded loop's unshrunk version (the displacement's ``", full size"``) carries its shrunk
        version's score. The planner also scales a tiny objective by the best score (``gaitopt.planner.SCALED_DECADE``).

    Every candidate loop (:func:`candidate_loops`) is tried at the largest radius and, for
    the efficiency (whose optimum may be a loop of any size), at half of it (labelled
    ``", half size"``, so that a solver report names the two apart); a loop whose
    rates exceed a rate bound is shrunk until it respects it, and for the displacement
    objective the unshrunk loop follows it as another start (it has found better optima).
    Scores: the displacement ``d`` along the direction (``|(x, y)|`` without one) of the
    cheap simulation, and for the efficiency ``d / L`` with ``L`` the metric length of the
    loop (the efficiency of the loop run at constant power).

    For the efficiency, a loop that moves against the direction (``d <= 0``) is replaced by
    its reversal (:meth:`Loop.reversed`, which moves by ``g^-1``), and loops that move along
    it in neither sense (e.g. not at all) are dropped while any loop does; repeats are
    dropped. A backward start must first shrink to nothing and then grow the other way; for
    a circle the reversal is the circle of the other orientation, already a candidate.
    Without the backward starts, the six library models (forward, transverse pinned) kept
    five optima and found stretching's 0.1% lower (0.1278 against 0.1280, a neighbouring
    optimum), with the efficiency search 1.1-3.2x faster (``benchmarks/problem_forms.py``
    times it).
    """
    sw = pb.swimmer
    w = None if pb.direction is None else np.asarray(pb.direction, float)
    aim = np.array([1.0, 0.0, 0.0]) if w is None else _normalised(pb, w)
    phi = (np.arange(_STEPS) + 0.5) * (2 * np.pi / _STEPS)
    radii = (_MAX_RADIUS, _MAX_RADIUS / 2) if pb.objective == "efficiency" else (_MAX_RADIUS,)

    def score(loop: Loop) -> float:
        """``d`` of one traversal, per metric length ``L`` for the efficiency."""
        d = objective_displacement(pb, displacement(pb, s0, loop))
        if pb.objective != "efficiency":
            return d
        shapes, rates = loop.shape(s0, phi), loop.rate(phi)
        M = np.asarray(sw.metric_function.map(_STEPS)(shapes.T)).T.reshape(_STEPS, sw.n_shape, sw.n_shape)
        length = float(np.sum(np.sqrt(np.maximum(np.einsum("si,sij,sj->s", rates, M, rates), 0.0)))) * (2 * np.pi / _STEPS)
        return d / length if length > 0 else -np.inf

    scored = []
    for k, base in enumerate(candidate_loops(pb, s0, aim / np.linalg.norm(aim))):
        for radius in radii:
            loop = base.scaled(radius)
            if radius != radii[0]:  # the efficiency's smaller start: named apart from the same loop at full size
                loop = replace(loop, label=f"{base.label}, half size")
            versions = [loop]
            peak = rate_peak(pb, loop)
            if peak > 1:
                shrunk = loop.scaled(radius * 0.9 / peak)
                versions = [replace(shrunk, label=f"{loop.label}, within the rate bound")]
                if pb.objective == "displacement":
                    versions.append(replace(loop, label=f"{loop.label}, full size"))
            d = score(versions[0])
            reversal = 0
            if pb.objective == "efficiency" and d <= 0:  # run it backwards instead (see above)
                backwards = versions[0].reversed()
                versions, d, reversal = [backwards], score(backwards), 1
            for j, version in enumerate(versions):
                scored.append((-d, j, reversal, k, version))
    if pb.objective == "efficiency" and any(t[0] < 0 for t in scored):
        scored = [t for t in scored if t[0] < 0]  # only the loops that move along the direction
    scored.sort(key=lambda t: t[:4])  # a loop before its repeat as another's reversal
    score_of = {id(t[4]): -t[0] for t in scored}
    return [(loop, score_of[id(loop)]) for loop in _without_repeated_starts(pb, s0, [t[4] for t in scored])]


def _without_repeated_starts(pb: PlanningProblem, s0: np.ndarray, loops: list[Loop]) -> list[Loop]:
    """``loops`` without repeats and without those that are the mirror image of an earlier one, for a symmetry of
    the problem (:func:`symmetries`) that fixes ``s0`` (and a free stroke's end shape) and leaves the maximised objective
    unchanged (weights ``w`` with ``D w = w``; ``|(x, y)|`` under every ``D``): the mirror image
    of a loop ends, exactly, in the mirror image of its gait, with the same objective, so it
    would only repeat a start (measured: half of the stretching swimmer's starts).

    Where the objective is ``|(x, y)|`` (no ``direction``) and the shape ends where it
    starts, the reversal of a loop (and of each mirror image) is dropped too: Stokes flow is
    kinematically reversible, so a gait run backwards moves by ``g^-1``, whose translation has
    the same length, at the same energy and within the same (symmetric) rate bounds, and the
    pinned rotation stays 0 (:func:`reversal_keeps_the_objective`).
    """
    w = None if pb.direction is None else np.asarray(pb.direction, float)
    syms = [
        sym for sym in symmetries(pb)
        if np.allclose(sym.shape(s0), s0, atol=1e-12) and (w is None or np.allclose(sym.D * w, w))
        and (pb.end_shape is None or np.allclose(sym.shape(pb.end_shape), pb.end_shape, atol=1e-12))  # a free stroke's end
    ]
    reversible = reversal_keeps_the_objective(pb)
    kept: list[Loop] = []
    for loop in loops:
        images = [loop] + [loop.mirrored(sym) for sym in syms]
        if reversible:
            images += [im.reversed() for im in images]
        vectors = [im.vector() for im in images]
        if not any(np.allclose(v, k.vector(), rtol=0, atol=1e-9) for v in vectors for k in kept):
            kept.append(loop)
    return kept


def reversal_keeps_the_objective(pb: PlanningProblem) -> bool:
    """Whether every gait of ``pb`` run backwards is a gait of ``pb`` with the same objective.

    True for the target-free objectives of the distance ``|(x, y)|`` in any direction
    (``direction=None``) whose shape ends where it starts (periodic gaits, or free strokes
    with ``end="start"``): the reversed gait ``s(T - t)`` moves by ``g^-1 = (-R(-theta) (x, y), -theta)``,
    whose translation has the same length, at the same energy, and keeps every constraint
    (rate bounds are symmetric, a pinned rotation stays 0, an energy budget holds).

    Parameters
    ----------
    pb
        The planning problem.
    """
    return not pb.needs_target and pb.direction is None and pb.end is EndCondition.START


# ---------------------------------------------------------------------- symmetries
_SYMMETRY_CHECK_SHAPES = 3  # random shapes at which a candidate symmetry's equivariance is checked
_SYMMETRY_RTOL = 1e-9


@dataclass(frozen=True)
class Symmetry:
    """A reflection of the body: shape ``s -> P s + c`` and pose ``g -> D g``.

    ``D`` holds the signs of ``(x, y, theta)``: ``(1, -1, -1)`` for the reflection across
    the body x-axis, ``(-1, 1, -1)`` across the y-axis and ``(-1, -1, 1)`` for their
    composition (a half turn). The local connection and the metric are equivariant,
    ``A(P s + c) P = diag(D) A(s)`` and ``P^T M(P s + c) P = M(s)``, so a gait ``s(t)``
    moving by ``g`` maps to the gait ``P s(t) + c`` moving by ``D g`` at the same energy.
    """

    label: str
    P: np.ndarray
    c: np.ndarray
    D: np.ndarray

    def shape(self, s: np.ndarray) -> np.ndarray:
        """Mapped shapes ``P s + c``.

        Parameters
        ----------
        s
            Any array whose last axis is the shape.
        """
        return np.asarray(s, float) @ self.P.T + self.c

    def pose(self, g: np.ndarray) -> np.ndarray:
        """Mapped poses ``D g``.

        Parameters
        ----------
        g
            Any array whose last axis is ``(x, y, theta)``.
        """
        return np.asarray(g, float) * self.D


def _candidate_symmetries(sw: Swimmer) -> list[Symmetry]:
    n = sw.n_shape
    out = []
    if sw.mirror is not None:
        out.append(Symmetry("mirror", np.asarray(sw.mirror[0], float), np.asarray(sw.mirror[1], float), np.array([1.0, -1.0, -1.0])))
    J = np.eye(n)[::-1]
    out += [
        Symmetry("mirror", -np.eye(n), np.zeros(n), np.array([1.0, -1.0, -1.0])),  # chains: every joint angle negated
        Symmetry("fore-aft", J, np.zeros(n), np.array([-1.0, 1.0, -1.0])),  # chains: the joint order reversed
        Symmetry("half turn", -J, np.zeros(n), np.array([-1.0, -1.0, 1.0])),
    ]
    return out


def _is_symmetry(sw: Swimmer, sym: Symmetry, lower: np.ndarray, upper: np.ndarray) -> bool:
    lo, hi = sym.shape(lower), sym.shape(upper)
    if not (np.allclose(np.minimum(lo, hi), lower) and np.allclose(np.maximum(lo, hi), upper)):
        return False
    rng = np.random.default_rng(0)
    for s in lower + (0.1 + 0.8 * rng.random((_SYMMETRY_CHECK_SHAPES, sw.n_shape))) * (upper - lower):
        s2 = sym.shape(s)
        A, A2 = sw.connection(s, check_bounds=False), sw.connection(s2, check_bounds=False)
        M, M2 = sw.metric(s, check_bounds=False), sw.metric(s2, check_bounds=False)
        scale_a, scale_m = max(np.abs(A).max(), 1e-300), max(np.abs(M).max(), 1e-300)
        if np.abs(A2 @ sym.P - sym.D[:, None] * A).max() > _SYMMETRY_RTOL * scale_a * 1e3:
            return False
        if np.abs(sym.P.T @ M2 @ sym.P - M).max() > _SYMMETRY_RTOL * scale_m * 1e3:
            return False
    return True


def symmetries(pb: PlanningProblem) -> list[Symmetry]:
    """The reflections of ``pb``'s swimmer that map the planning problem onto itself.

    Candidates are the model's declared mirror map (:attr:`Swimmer.mirror`) and, for
    chains, the negated and reversed joint angles; each is kept only where it is a
    symmetry of this problem: the connection and metric are equivariant (checked
    numerically at a few shapes), the bounds and rate bounds map onto themselves, and a
    fixed start shape is its own image. For each kept symmetry, the target ``D g`` has
    the same optimal energy as ``g``.

    Parameters
    ----------
    pb
        The planning problem.
    """
    sw = pb.swimmer
    out: list[Symmetry] = []
    for sym in _candidate_symmetries(sw):
        if any(s.label == sym.label for s in out):
            continue  # the declared mirror map wins over the generic chain candidate
        if pb.start is not None and not np.allclose(sym.shape(pb.start), pb.start, atol=1e-12):
            continue
        perm = np.abs(sym.P)
        if not np.allclose(perm @ np.where(np.isfinite(pb.max_rate), pb.max_rate, -1.0), np.where(np.isfinite(pb.max_rate), pb.max_rate, -1.0)):
            continue
        if _is_symmetry(sw, sym, pb.lower, pb.upper):
            out.append(sym)
    return out


def symmetric_closure(pb: PlanningProblem, loops: list[Loop]) -> list[Loop]:
    """``loops`` with the images of each under the problem's symmetries and time reversal.

    A loop for the counterpart target ``D g`` (or ``g^-1``), mapped back, is a loop for
    ``g`` at the same energy; adding these images makes the set of starts the same for a
    target and for its counterparts, so that symmetric targets meet the same local minima
    (a figure-eight through ``s0`` and its mirror image are not the same loop from ``s0``).
    The least-squares ellipse is made for the target's own direction and is equivariant
    already; it is not mapped. Duplicates are dropped.

    Parameters
    ----------
    pb
        The planning problem.
    loops
        Candidate loops (scaled), through the problem's start shape.
    """
    syms = symmetries(pb)
    out = list(loops)
    vectors = [loop.vector() for loop in out]
    for loop in loops:
        if loop.label.startswith(ELLIPSE_LABEL):  # also repeated
            continue  # made for this target's direction: its images serve the counterparts' targets
        images = [replace(loop, label=f"{loop.label} reversed", b=-loop.b)]  # replace: keeps folds
        for sym in syms:  # s0 is fixed, so s - s0 maps by P alone
            m = loop.mirrored(sym)
            images += [m, replace(m, label=f"{m.label} reversed", b=-m.b)]
        for im in images:
            v = im.vector()
            if not any(np.allclose(v, w, rtol=0, atol=1e-9) for w in vectors):
                vectors.append(v)
                out.append(im)
    return out
