"""Gait and total controllability verdicts (paper Theorem 2.10 and Corollary 2.12).

Gait controllability at a shape ``s*`` (Theorem 2.10): the group parts of the brackets of
depth >= 2 span se(2), condition ``h_2(s*) + h_3(s*) + ... = se(2)`` (label
``abovecondition``). Ranks are decided on dimensionless vectors ``(vx / l, vy / l, omega)``,
``l`` the swimmer's length scale, each bracket normalised to unit length, so that the
verdict does not depend on units: the rank is the number of singular values above ``rtol``
times the largest.

Total controllability follows from it here. Proposition 2.7: "Let us assume that system
(2.1) is gait controllable at a given shape s* and that the shape-reduced system
s_dot = F(s) u is totally controllable. Then also system (2.1) is totally controllable"
(steer the shape to ``s*``, swim there by gaits, then steer to the final shape; the group
equivariance of the fields places the last leg). For every gaitopt model ``F = I``, so the
shape system is ``s_dot = u``: any shape path in the connected box of admissible shapes is
followed exactly, and the shape system is totally controllable (Corollary 2.12 states it for
constant ``F`` of rank ``n``). Hence ``total_controllable == gait_controllable``.

Numbers as LaTeX numbers the paper's source ``seed/000_371145b53209f956.txt`` (one counter
per section for definitions, theorems, propositions and corollaries); labels
``PCimpliesTC`` (Proposition 2.7), ``th:gaitcontrollable`` (Theorem 2.10) and ``gait_tot``
(Corollary 2.12).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from . import lie
from .body import Swimmer, check_integer
from .errors import InputError

DEFAULT_RTOL = 1e-8
# A bracket smaller than this fraction of the largest one is rounding noise of an exact zero
# (e.g. [Z_b+, Z_b-] of the growing model); it is left out before the columns are normalised.
_ZERO_COLUMN = 1e-10
_DIRECTION_NAMES = ("x-translation", "y-translation", "rotation")


@dataclass(frozen=True)
class BracketValue:
    """One bracket of the report: its word (shape names), label, depth and value ``(vx, vy, omega)``."""

    word: Any
    label: str
    depth: int
    value: tuple[float, float, float]


@dataclass(frozen=True)
class ControllabilityReport:
    """Result of :func:`controllability`.

    Attributes
    ----------
    model
        Name of the swimmer.
    shape, shape_names
        The shape ``s*`` examined and the names of its variables.
    drag
        ``(C_par, C_perp)``.
    brackets
        Brackets of the Hall basis by depth (2, 3, ...) up to the depth examined.
    rank
        Dimension of the span of all brackets of depth >= 2 (3 = all of se(2)).
    minimal_depth
        Smallest depth at which the span reaches se(2), ``None`` if it never does.
    max_depth
        Deepest brackets examined (``minimal_depth`` when reached, else the limit asked).
    singular_values
        Relative singular values (largest = 1) of the normalised bracket matrix.
    tolerance
        The relative tolerance ``rtol`` of the rank decision.
    margin
        Smallest relative singular value of the span over ``tolerance`` (> 1: full rank,
        and by how much); 0 when the span is not full.
    gait_controllable
        Whether the brackets span se(2) at ``s*`` (Theorem 2.10).
    total_controllable
        Whether the swimmer is totally controllable; equal to ``gait_controllable``, as
        ``s_dot = u`` is a totally controllable shape system (Proposition 2.7).
    missing_directions
        Unit body-frame directions ``(vx, vy, omega)`` that the brackets do not reach.
    """

    model: str
    shape: tuple[float, ...]
    shape_names: tuple[str, ...]
    drag: tuple[float, float]
    brackets: Mapping[int, tuple[BracketValue, ...]]
    rank: int
    minimal_depth: int | None
    max_depth: int
    singular_values: tuple[float, ...]
    tolerance: float
    margin: float
    gait_controllable: bool
    total_controllable: bool
    missing_directions: tuple[tuple[float, float, float], ...]

    @property
    def explanation(self) -> str:
        """The verdict in words: what the brackets span, and why (or what is missing)."""
        return _explain(self)

    def __str__(self) -> str:
        lines = [
            f"model {self.model} at s = ({', '.join(f'{n}={v:.6g}' for n, v in zip(self.shape_names, self.shape))}),"
            f" C_par = {self.drag[0]:g}, C_perp = {self.drag[1]:g}",
        ]
        for d, items in self.brackets.items():
            for b in items:
                v = ", ".join(f"{c:+.7f}" for c in b.value)
                lines.append(f"  depth {d}  {b.label:<40s} ({v})")
        sv = ", ".join(f"{x:.3g}" for x in self.singular_values) or "none: no brackets"
        lines.append(f"  rank {self.rank} (relative singular values {sv}; tolerance {self.tolerance:g})")
        limited = "" if self.gait_controllable else f" (brackets up to depth {self.max_depth})"
        lines.append(f"  gait controllable: {self.gait_controllable}{limited}; total controllable: {self.total_controllable}")
        lines.append("")
        lines.append(self.explanation)
        return "\n".join(lines)


def _rank_analysis(matrix: np.ndarray, pose_scale: np.ndarray, rtol: float) -> tuple[int, np.ndarray, np.ndarray]:
    """Rank, relative singular values and the left singular vectors (physical units) of a 3 x m matrix."""
    if matrix.size == 0:
        return 0, np.zeros(0), np.eye(3)
    X = pose_scale[:, None] * matrix
    norms = np.linalg.norm(X, axis=0)
    if norms.max() == 0:
        return 0, np.zeros(min(3, X.shape[1])), np.eye(3)
    keep = norms > _ZERO_COLUMN * norms.max()
    X = X[:, keep] / norms[keep]
    U, sv, _ = np.linalg.svd(X)
    rel = sv / sv[0]
    rank = int(np.sum(rel > rtol))
    return rank, rel, U


def controllability(
    swimmer: Swimmer,
    at: Sequence[float] | None = None,
    max_depth: int = 4,
    *,
    rtol: float = DEFAULT_RTOL,
    check_bounds: bool = True,
) -> ControllabilityReport:
    """Gait and total controllability of ``swimmer`` at shape ``at`` (default: its reference shape).

    Brackets of the Hall basis are added depth by depth, from 2 to ``max_depth``,
    stopping at the first depth whose span is all of se(2).

    Parameters
    ----------
    swimmer
        The model.
    at
        Shape ``s*``; the model's reference shape when ``None``.
    max_depth
        Deepest brackets to try (2..6).
    rtol
        Relative tolerance of the rank decision.
    check_bounds
        Whether a shape ``at`` outside the model's bounds is an error.

    Returns
    -------
    ControllabilityReport
    """
    max_depth = check_integer("max_depth", max_depth, 2, lie.MAX_DEPTH)
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise InputError(f"rtol must be a number in (0, 1), got {rtol!r}")
    s = swimmer.reference_shape if at is None else swimmer.validate_shape(at, check_bounds=check_bounds, name="at")
    basis = [w for w in lie.hall_basis(swimmer.n_shape, max_depth) if lie.depth(w) >= 2]
    by_depth: dict[int, tuple[BracketValue, ...]] = {}
    columns: list[np.ndarray] = []
    rank, rel, U = 0, np.zeros(0), np.eye(3)
    minimal = None
    examined = 1
    for d in range(2, max_depth + 1):
        words = [w for w in basis if lie.depth(w) == d]
        examined = d
        if words:
            vals = np.asarray(lie.bracket_function(swimmer, words)(s))
            by_depth[d] = tuple(
                BracketValue(lie.word_names(swimmer, w), lie.word_label(swimmer, w), d, tuple(float(x) for x in vals[:, k]))
                for k, w in enumerate(words)
            )
            columns.extend(vals[:, k] for k in range(len(words)))
        rank, rel, U = _rank_analysis(np.column_stack(columns) if columns else np.zeros((3, 0)), swimmer.pose_scale, rtol)
        if rank == 3:
            minimal = d
            break
    missing = [tuple(float(round(c, 12)) + 0.0 for c in v) for v in _missing_basis(U[:, rank:], swimmer.pose_scale)]
    gait = rank == 3
    # F = I for every gaitopt model: the shape system s_dot = u is totally controllable, so
    # gait controllability gives total controllability (Proposition 2.7, Corollary 2.12).
    total = gait
    margin = float(rel[2] / rtol) if rank == 3 else 0.0
    return ControllabilityReport(
        model=swimmer.name,
        shape=tuple(float(x) for x in s),
        shape_names=swimmer.shape_names,
        drag=(swimmer.c_par, swimmer.c_perp),
        brackets=MappingProxyType(by_depth),
        rank=rank,
        minimal_depth=minimal,
        max_depth=examined,
        singular_values=tuple(float(x) for x in rel),
        tolerance=float(rtol),
        margin=margin,
        gait_controllable=gait,
        total_controllable=total,
        missing_directions=tuple(missing),
    )


def _missing_basis(U: np.ndarray, pose_scale: np.ndarray) -> list[np.ndarray]:
    """Unit physical directions spanning the unreached subspace; coordinate axes when they span it."""
    k = U.shape[1]
    if k == 0:
        return []
    P = U @ U.T  # projector onto the unreached subspace (scaled coordinates; axes are preserved)
    axes = [np.eye(3)[j] for j in range(3) if np.linalg.norm(P[:, j]) > 1 - 1e-9]
    if len(axes) == k:
        return axes
    out = []
    for j in range(k):
        v = U[:, j] / pose_scale
        v = v / np.linalg.norm(v)
        out.append(v * np.sign(v[np.argmax(np.abs(v))]))
    return out


def _describe(direction: tuple[float, float, float]) -> str:
    k = int(np.argmax(np.abs(direction)))
    if abs(abs(direction[k]) - 1) < 1e-9:
        return _DIRECTION_NAMES[k]
    return "(" + ", ".join(f"{c:+.3f}" for c in direction) + ")"


def _explain(r: ControllabilityReport) -> str:
    n_shape = len(r.shape_names)
    where = f"The {r.model} swimmer at its shape ({', '.join(f'{v:.4g}' for v in r.shape)})"
    if r.gait_controllable:
        depth_text = "its depth-2 brackets already span" if r.minimal_depth == 2 else f"its brackets up to depth {r.minimal_depth} span"
        reason = ""
        if r.minimal_depth and r.minimal_depth > 2:
            d2 = r.brackets.get(2, ())
            scale = max((float(np.linalg.norm(b.value)) for b in d2), default=0.0)
            zero = [b.label for b in d2 if float(np.linalg.norm(b.value)) <= _ZERO_COLUMN * max(scale, 1e-300)]
            if len(d2) == 1:
                reason = f" Depth 2 is not enough: with {n_shape} shape variables there is a single bracket of depth 2."
            elif zero:
                reason = (
                    f" Depth 2 is not enough: {', '.join(zero)} vanish{'es' if len(zero) == 1 else ''} (the controls involved "
                    "produce no velocity of their own), so the depth-2 brackets span less than se(2)."
                )
            else:
                reason = f" Depth 2 is not enough: its {len(d2)} brackets are linearly dependent."
        return (
            f"{where} is gait controllable: {depth_text} all of se(2) (smallest relative singular value "
            f"{r.singular_values[2]:.3g}, {r.margin:.3g} times the tolerance {r.tolerance:g}).{reason} "
            "Small periodic loops of shape can therefore displace it in every direction, and "
            "concatenated loops reach any pose while returning to the same shape (Theorem 2.10). "
            f"Its shape rates are controlled directly (F = I, rank {n_shape}), so it is also "
            "totally controllable (Proposition 2.7, Corollary 2.12)."
        )
    miss = ", ".join(_describe(d) for d in r.missing_directions)
    extra = ""
    if n_shape == 1:
        extra = (
            " With a single shape variable every periodic shape path is reciprocal and the only "
            "bracket, [Z, Z], vanishes: this is Purcell's scallop theorem."
        )
    if n_shape > 1 and r.max_depth < lie.MAX_DEPTH:  # deeper brackets may still span what these miss
        return (
            f"{where} is not shown gait controllable: the brackets up to depth {r.max_depth} span only a "
            f"{r.rank}-dimensional subspace of se(2), missing {miss}. Deeper brackets may span more: check "
            f"again with a larger depth (up to {lie.MAX_DEPTH}; max_depth in the API, --depth on the CLI). "
            "Until then gaitopt will not plan gaits for it."
        )
    return (
        f"{where} is not gait controllable: the brackets up to depth {r.max_depth} span only a "
        f"{r.rank}-dimensional subspace of se(2). Periodic gaits cannot produce net motion along: "
        f"{miss}.{extra} gaitopt will not plan gaits for it."
    )


@dataclass(frozen=True)
class ControllabilityScan:
    """Verdicts over a grid of drag ratios (rows) and shapes (columns).

    Attributes
    ----------
    model
        Name of the swimmer.
    drag_ratios
        The ratios ``C_perp / C_par`` of the rows.
    shapes
        The shapes of the columns.
    rank, minimal_depth, margin, gait_controllable, total_controllable
        Arrays (rows x columns) of the reports' fields; ``minimal_depth`` is -1 where
        se(2) is never reached.
    reports
        The :class:`ControllabilityReport` of every grid point.
    """

    model: str
    drag_ratios: tuple[float, ...]
    shapes: tuple[tuple[float, ...], ...]
    rank: np.ndarray
    minimal_depth: np.ndarray
    margin: np.ndarray
    gait_controllable: np.ndarray
    total_controllable: np.ndarray
    reports: tuple[tuple[ControllabilityReport, ...], ...] = field(repr=False)

    @property
    def all_gait_controllable(self) -> bool:
        """Whether every grid point is gait controllable."""
        return bool(np.all(self.gait_controllable))


def controllability_scan(
    model: str | Callable[..., Swimmer],
    *,
    drag_ratios: Sequence[float] | None = None,
    shapes: Sequence[Sequence[float]] | None = None,
    max_depth: int = 4,
    rtol: float = DEFAULT_RTOL,
    **parameters: Any,
) -> ControllabilityScan:
    """Controllability over a grid of drag ratios ``C_perp / C_par`` and shapes.

    Parameters
    ----------
    model
        A library model name or a factory ``f(**parameters) -> Swimmer``.
    drag_ratios
        Values of ``C_perp / C_par`` (``C_par`` taken from ``parameters``, default 1).
        Default: the model's own drag only.
    shapes
        Shapes to test; default the reference shape.
    max_depth
        Deepest brackets to try (2..6), as in :func:`controllability`.
    rtol
        Relative tolerance of the rank decision, as in :func:`controllability`.
    **parameters
        Further model parameters.
    """
    from . import models

    factory = (lambda **kw: models.create(model, **kw)) if isinstance(model, str) else model
    c_par = float(parameters.pop("c_par", 1.0))
    base = factory(c_par=c_par, **parameters)
    ratios = (base.c_perp / base.c_par,) if drag_ratios is None else tuple(float(r) for r in drag_ratios)
    if not ratios or any(not np.isfinite(r) or r <= 0 for r in ratios):
        raise InputError(f"drag_ratios must be positive finite numbers, got {drag_ratios!r}")
    grid_shapes = (tuple(base.reference_shape),) if shapes is None else tuple(tuple(float(v) for v in s) for s in shapes)
    if not grid_shapes:
        raise InputError("shapes must not be empty")
    for sh in grid_shapes:
        base.validate_shape(sh, name="shapes entry")
    reports = []
    for r in ratios:
        sw = factory(c_par=c_par, c_perp=r * c_par, **{k: v for k, v in parameters.items() if k != "c_perp"})
        reports.append(tuple(controllability(sw, at=sh, max_depth=max_depth, rtol=rtol) for sh in grid_shapes))
    def grid(f: Callable[[ControllabilityReport], Any], dtype: Any) -> np.ndarray:
        return np.array([[f(rep) for rep in row] for row in reports], dtype=dtype)
    return ControllabilityScan(
        model=base.name,
        drag_ratios=ratios,
        shapes=grid_shapes,
        rank=grid(lambda r: r.rank, int),
        minimal_depth=grid(lambda r: -1 if r.minimal_depth is None else r.minimal_depth, int),
        margin=grid(lambda r: r.margin, float),
        gait_controllable=grid(lambda r: r.gait_controllable, bool),
        total_controllable=grid(lambda r: r.total_controllable, bool),
        reports=tuple(reports),
    )
