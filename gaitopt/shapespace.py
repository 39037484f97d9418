"""Shape-space pictures: the local connection, its curvature and the body frame that fits them.

Geometric locomotion reads a swimmer with two shape variables ``s = (s_i, s_j)`` (or a 2-D
slice of a larger shape space) from three fields over its shape space (Hatton & Choset's
"kinematic cartography", the figures of GeometricSystemPlotter):

* the **local connection** ``A(s)`` (3 x 2), ``xi = A(s) u`` (conventions.md); its rows
  are covector fields, one per group direction x, y, theta;
* the **constraint curvature function** (CCF), the total Lie bracket::

      F(s) = dA(e_i, e_j) + [A_i, A_j] = d xi_j/d s_i - d xi_i/d s_j + [xi_i, xi_j]  (3-vector)

  with ``xi_i = A e_i`` and the se(2) bracket of conventions.md. This is *exactly* the
  group part at ``g = e`` of the depth-2 bracket ``[Z_i, Z_j](s)`` (paper eq. 2.5,
  convention ``[X, Y] = DY.X - DX.Y``), so it is computed with
  :func:`gaitopt.bracket_function` (no finite differences); the tests check it against the
  finite difference of the connection and against small loops;
* the **dissipation metric** ``M(s)``.

Integrating the CCF over the area a loop encloses estimates the loop's net displacement:
for the small square ``+e_i, +e_j, -e_i, -e_j`` (counter-clockwise in the ``(s_i, s_j)``
plane) ``log g = eps^2 F(s) + O(eps^3)`` (conventions.md), and for any closed loop ``c``::

      g_c  ~=  integral over the plane of  w_c(s) F(s) ds_i ds_j,

with ``w_c(s)`` the winding number of ``c`` around ``s`` (counter-clockwise loops count
positively, clockwise ones negatively, a region enclosed twice counts twice). The error is
of third order in the loop's size (the Magnus expansion's next terms): relative error
``O(eps)``. :meth:`ShapeSpace.estimate` evaluates the area integral through Green's
theorem, ``iint w F = oint Phi ds_j`` with ``Phi(s_i, s_j) = int^{s_i} F(t, s_j) dt``
(Gauss-Legendre quadrature along each edge of the loop and inside ``Phi``), so
self-intersecting loops and either direction need no special treatment.

**Body frames.** The estimate depends on the body frame. A new frame ``g' = g beta(s)``,
``beta(s) = (p(s), phi(s))`` in SE(2) the pose of the new frame in the model's body frame,
has (from ``xi' = g'^{-1} g'_dot``)::

      A'   = Ad_{beta^{-1}} A + beta^{-1} d beta,
      A'_v = R(phi)^T (A_v + J p A_omega + dp),     A'_omega = A_omega + d phi,
      F'   = Ad_{beta^{-1}} F                          (the curvature is gauge covariant),
      g'_c = beta(s0)^{-1} g_c beta(s0)                 (net displacement, loop from s0),

(``J`` = rotation by +90 degrees; Hatton & Choset write ``xi = -A u``, whence their minus
sign in front of ``beta^{-1} d beta``). The frames (:class:`FrameKind`):

* ``"model"``: the model's own frame (conventions.md);
* ``"linkK"``: the frame of the model's K-th segment (1-based, in ``swimmer.segment_names``
  order): origin at the segment's material midpoint, x-axis along it (oriented to point
  forward, along the model's x-axis, at the reference shape);
* ``"minimum_perturbation"``: Hatton & Choset's minimum-perturbation coordinates, the
  ``beta`` that minimises ``iint |A'|^2 ds`` on the grid: ``|A'_omega|^2`` depends on
  ``phi`` only (a Neumann Poisson problem, ``Laplace phi = -div A_omega``) and
  ``|A'_v|^2 = |A_v + J p A_omega + dp|^2`` on ``p`` only (a linear least-squares problem
  that keeps the coupling of ``p`` with the rotation). Both are discretised on the grid's
  edges and solved by conjugate gradients (numpy only); ``phi`` has zero mean over the grid.
  Between grid nodes ``beta`` is interpolated by tensor cubics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from types import MappingProxyType
from typing import Any, Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from . import se2
from .body import Swimmer, degrees_hint
from .errors import GaitoptError, InputError, UnknownNameError
from .gait import Gait
from .lie import bracket_function
from .limits import MAX_SHAPE_GRID

DEFAULT_GRID = 31
MIN_GRID = 5
_GL_EDGE = np.polynomial.legendre.leggauss(4)  # per loop edge
_GL_INNER = np.polynomial.legendre.leggauss(16)  # inside Phi = int F ds_i
_LOOP_SAMPLES = 512  # polygon vertices of one cycle of a Gait


class FrameKind(str, Enum):
    """Kinds of body frame: the model's, a link's, or the minimum-perturbation frame."""

    MODEL = "model"
    LINK = "link"
    MINIMUM_PERTURBATION = "minimum_perturbation"


class ShapeFigure(str, Enum):
    """The figures of :mod:`gaitopt.plot_shape`: ``connection``, ``ccf``, ``metric``, ``trajectory`` (needs a gait)."""

    CONNECTION = "connection"
    CCF = "ccf"
    METRIC = "metric"
    TRAJECTORY = "trajectory"


def frame_names(swimmer: Swimmer) -> tuple[str, ...]:
    """Accepted ``frame`` names for ``swimmer``: ``model``, ``minimum_perturbation``, ``link1`` ...

    Parameters
    ----------
    swimmer
        The model; ``linkK`` runs over its segments (``swimmer.segment_names``).
    """
    links = tuple(f"link{k + 1}" for k in range(len(swimmer.segment_names)))
    return (FrameKind.MODEL.value, FrameKind.MINIMUM_PERTURBATION.value, *links)


def parse_frame(swimmer: Swimmer, frame: str | FrameKind) -> tuple[FrameKind, int | None]:
    """``(kind, segment index)`` of a frame name, after checking it.

    Parameters
    ----------
    swimmer
        The model.
    frame
        One of :func:`frame_names` (or a :class:`FrameKind` other than ``LINK``).

    Raises
    ------
    UnknownNameError
        ``frame`` is not one of the accepted names.
    """
    name = frame.value if isinstance(frame, FrameKind) else frame
    accepted = frame_names(swimmer)
    if not isinstance(name, str) or name not in accepted:
        raise UnknownNameError(f"unknown frame {frame!r} for model {swimmer.name!r}; accepted: {', '.join(accepted)}")
    if name.startswith(FrameKind.LINK.value):
        return FrameKind.LINK, int(name[len(FrameKind.LINK.value):]) - 1
    return FrameKind(name), None


# ---------------------------------------------------------------- SE(2) on arrays (..., 3)
def _rotate(phi: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R(phi) v`` for 2-vectors ``v`` (..., 2)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def _J(v: np.ndarray) -> np.ndarray:
    """Rotation by +90 degrees of 2-vectors (..., 2)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def ad_inverse(offset: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """``Ad_{beta^{-1}} xi = (R(phi)^T (v + omega J p), omega)`` for ``beta = (p, phi)``.

    Parameters
    ----------
    offset
        ``beta`` (..., 3).
    xi
        se(2) vectors ``(vx, vy, omega)`` (..., 3), broadcast against ``offset``.
    """
    beta, xi = np.asarray(offset, float), np.asarray(xi, float)
    v = xi[..., :2] + xi[..., 2:3] * _J(beta[..., :2])
    return np.concatenate([_rotate(-beta[..., 2], v), xi[..., 2:3]], axis=-1)


def change_frame(connection: np.ndarray, offset: np.ndarray, offset_derivative: np.ndarray) -> np.ndarray:
    """The connection in the body frame ``g' = g beta(s)``: ``A' = Ad_{beta^{-1}} A + beta^{-1} d beta``.

    Parameters
    ----------
    connection
        ``A`` (..., 3, k): columns are body velocities per unit rate of k shape variables.
    offset
        ``beta(s) = (p, phi)`` (..., 3), the new frame's pose in the old body frame.
    offset_derivative
        ``d beta / d s`` (..., 3, k), the same k shape variables.

    Returns
    -------
    numpy.ndarray
        ``A'`` (..., 3, k); column ``i`` is ``Ad_{beta^{-1}} A_i + (R(phi)^T dp/ds_i, dphi/ds_i)``.
    """
    A = np.moveaxis(np.asarray(connection, float), -1, -2)  # (..., k, 3)
    dB = np.moveaxis(np.asarray(offset_derivative, float), -1, -2)
    beta = np.asarray(offset, float)[..., None, :]
    left = np.concatenate([_rotate(-beta[..., 2], dB[..., :2]), dB[..., 2:3]], axis=-1)
    return np.moveaxis(ad_inverse(beta, A) + left, -1, -2)


def curvature_fd(axes: tuple[np.ndarray, np.ndarray], connection: np.ndarray) -> np.ndarray:
    """``dA + [A_1, A_2]`` of a connection on a grid, by second-order finite differences.

    Parameters
    ----------
    axes
        The grid's coordinates ``(s_1 (n1,), s_2 (n2,))``.
    connection
        ``A`` on the grid, (n1, n2, 3, 2).

    Returns
    -------
    numpy.ndarray
        (n1, n2, 3); equals :attr:`ShapeSpace.ccf` up to O(h^2) (a check of the sign conventions).
    """
    A = np.asarray(connection, float)
    d2_1 = np.gradient(A[..., 1], axes[0], axis=0, edge_order=2)
    d1_2 = np.gradient(A[..., 0], axes[1], axis=1, edge_order=2)
    a, b = A[..., 0], A[..., 1]
    br = np.stack([-a[..., 2] * b[..., 1] + b[..., 2] * a[..., 1], a[..., 2] * b[..., 0] - b[..., 2] * a[..., 0],
                   np.zeros(a.shape[:-1])], axis=-1)
    return d2_1 - d1_2 + br


# ---------------------------------------------------------------- minimum perturbation
def _edge_weights(n1: int, n2: int, h1: float, h2: float) -> tuple[np.ndarray, np.ndarray]:
    """Trapezoidal area weights of the horizontal (s_1) and vertical (s_2) grid edges."""
    wh = np.full((n1 - 1, n2), h1 * h2)
    wh[:, [0, -1]] *= 0.5
    wv = np.full((n1, n2 - 1), h1 * h2)
    wv[[0, -1], :] *= 0.5
    return wh, wv


def _least_squares_on_edges(
    h: tuple[float, float], a: tuple[np.ndarray, np.ndarray], omega: tuple[np.ndarray, np.ndarray] | None, tol: float
) -> np.ndarray:
    """Minimise ``sum_edges w |a_e + D x + [omega_e J x_mid]|^2`` over node values ``x`` (CG, normal equations).

    ``a = (a_h, a_v)``: (n1-1, n2, c) and (n1, n2-1, c) edge data; ``omega`` (edge scalars)
    adds the coupling term for ``c = 2``. Without it the solution has zero mean.
    """
    ah, av = a
    n1, n2, c = ah.shape[0] + 1, ah.shape[1], ah.shape[2]
    wh, wv = _edge_weights(n1, n2, *h)

    def L(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rh = (x[1:] - x[:-1]) / h[0]
        rv = (x[:, 1:] - x[:, :-1]) / h[1]
        if omega is not None:
            rh = rh + omega[0][..., None] * _J((x[1:] + x[:-1]) / 2)
            rv = rv + omega[1][..., None] * _J((x[:, 1:] + x[:, :-1]) / 2)
        return rh, rv

    def LT(rh: np.ndarray, rv: np.ndarray) -> np.ndarray:
        out = np.zeros((n1, n2, c))
        out[1:] += rh / h[0]
        out[:-1] -= rh / h[0]
        out[:, 1:] += rv / h[1]
        out[:, :-1] -= rv / h[1]
        if omega is not None:  # J^T = -J
            qh = -omega[0][..., None] * _J(rh) / 2
            qv = -omega[1][..., None] * _J(rv) / 2
            out[1:] += qh
            out[:-1] += qh
            out[:, 1:] += qv
            out[:, :-1] += qv
        return out

    def normal(x: np.ndarray) -> np.ndarray:
        rh, rv = L(x)
        return LT(wh[..., None] * rh, wv[..., None] * rv)

    b = -LT(wh[..., None] * ah, wv[..., None] * av)
    x = np.zeros_like(b)
    r = b.copy()
    if omega is None:
        r -= r.mean(axis=(0, 1))
    d = r.copy()
    rr = float(np.sum(r * r))
    stop = (tol * np.sqrt(float(np.sum(b * b)))) ** 2
    for _ in range(20 * b.size):
        if rr <= stop:
            break
        q = normal(d)
        alpha = rr / float(np.sum(d * q))
        x += alpha * d
        r -= alpha * q
        if omega is None:
            r -= r.mean(axis=(0, 1))
        rr_new = float(np.sum(r * r))
        d = r + (rr_new / rr) * d
        rr = rr_new
    else:
        raise GaitoptError(f"the minimum-perturbation solve did not converge on the {n1} x {n2} grid "
                           f"(relative residual {np.sqrt(rr / max(stop, 1e-300)) * tol:.1e} > {tol:g}); try another grid")
    if omega is None:
        x -= x.mean(axis=(0, 1))
    return x


def minimum_perturbation_offset(
    axes: tuple[np.ndarray, np.ndarray], connection: np.ndarray, *, tol: float = 1e-12
) -> np.ndarray:
    """Hatton & Choset's minimum-perturbation frame on a grid: ``beta`` minimising ``iint |A'|^2``.

    Parameters
    ----------
    axes
        The uniform grid's coordinates ``(s_1 (n1,), s_2 (n2,))``.
    connection
        ``A`` on the grid in the current frame, (n1, n2, 3, 2).
    tol
        Relative residual at which the conjugate-gradient solves stop.

    Returns
    -------
    numpy.ndarray
        ``beta = (p_x, p_y, phi)`` on the grid (n1, n2, 3): the new frame's pose in the
        current one. ``phi`` solves the Neumann Poisson problem ``Laplace phi = -div A_omega``
        (zero mean); ``p`` minimises ``iint |A_v + J p A_omega + dp|^2`` (module docstring).
    """
    s1, s2 = (np.asarray(a, float) for a in axes)
    A = np.asarray(connection, float)
    h = (float(s1[1] - s1[0]), float(s2[1] - s2[0]))
    mid_h = (A[1:] + A[:-1]) / 2  # horizontal edges: column 0 (d/ds_1)
    mid_v = (A[:, 1:] + A[:, :-1]) / 2
    phi = _least_squares_on_edges(h, (mid_h[:, :, 2:3, 0], mid_v[:, :, 2:3, 1]), None, tol)[..., 0]
    p = _least_squares_on_edges(h, (mid_h[:, :, :2, 0], mid_v[:, :, :2, 1]), (mid_h[:, :, 2, 0], mid_v[:, :, 2, 1]), tol)
    return np.concatenate([p, phi[..., None]], axis=-1)


def _cubic_weights(x: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First of 4 neighbouring nodes and the 4 Lagrange weights of cubic interpolation at ``x``."""
    h = axis[1] - axis[0]
    i = np.clip(np.floor((x - axis[0]) / h).astype(int) - 1, 0, len(axis) - 4)
    t = (x - axis[0]) / h - i  # position in units of h from node i
    nodes = np.arange(4.0)
    w = np.ones((len(x), 4))
    for a in range(4):
        for b in range(4):
            if a != b:
                w[:, a] *= (t - nodes[b]) / (nodes[a] - nodes[b])
    return i, w


def _interpolate(axes: tuple[np.ndarray, np.ndarray], values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Tensor-cubic interpolation of grid ``values`` (n1, n2, k) at ``points`` (m, 2)."""
    i, wi = _cubic_weights(points[:, 0], axes[0])
    j, wj = _cubic_weights(points[:, 1], axes[1])
    out = np.zeros((len(points), values.shape[-1]))
    for a in range(4):
        for b in range(4):
            out += (wi[:, a] * wj[:, b])[:, None] * values[i + a, j + b]
    return out


# ---------------------------------------------------------------- link frames
def _link_offset_function(swimmer: Swimmer, k: int) -> ca.Function:
    """CasADi ``s -> (beta, d beta/ds)`` of the frame of segment ``k`` (midpoint, along the segment)."""
    key = ("shape_space_link_frame", k)
    if key not in swimmer._cache:
        s, eta = swimmer.shape_symbol, ca.SX.sym("eta")
        seg = swimmer.segment_functions[k]  # p(eta, s), lo(s), hi(s) of the model's geometry
        p, lo, hi = seg(s, eta)
        tangent = ca.jacobian(p, eta)
        mid = (lo + hi) / 2
        pm, tm = ca.substitute(p, eta, mid), ca.substitute(tangent, eta, mid)
        probe = ca.Function("t", [s], [tm])
        sign = 1.0 if float(np.asarray(probe(swimmer.reference_shape))[0, 0]) >= 0 else -1.0
        beta = ca.vertcat(pm, ca.atan2(sign * tm[1], sign * tm[0]))
        swimmer._cache[key] = ca.Function("link_frame", [s], [beta, ca.jacobian(beta, s)], ["s"], ["beta", "dbeta"])
    return swimmer._cache[key]


# ---------------------------------------------------------------- result
@dataclass(frozen=True, eq=False)
class LoopEstimate:
    """A loop's net displacement predicted by the CCF next to the true one, in one body frame.

    Attributes
    ----------
    frame
        The body frame both are expressed in.
    start_shape
        ``s0`` in the slice's two variables.
    estimate
        ``iint w(s) F(s) ds`` (x, y, theta) in that frame.
    true
        The loop's net displacement ``g'_c = beta(s0)^{-1} g_c beta(s0)`` (x, y, theta).
    off_slice
        Largest distance of a gait from the slice in the fixed variables (0 for 2-D models
        and hand-made loops): the estimate integrates the gait's projection.
    length_scale
        The swimmer's length scale, used to weigh translations against rotations.
    """

    frame: str
    start_shape: np.ndarray
    estimate: np.ndarray
    true: np.ndarray
    off_slice: float
    length_scale: float

    @property
    def error(self) -> np.ndarray:
        """``estimate - true`` (x, y, theta)."""
        return self.estimate - self.true

    @property
    def relative_error(self) -> float:
        """``|estimate - true| / |true|`` with x, y divided by the length scale."""
        w = np.array([1 / self.length_scale, 1 / self.length_scale, 1.0])
        return float(np.linalg.norm(w * self.error) / np.linalg.norm(w * self.true))


def is_closed(gait: Gait) -> bool:
    """Whether a gait's shape returns to its start: periodic, or a free stroke ending where it began.

    Parameters
    ----------
    gait
        The gait.
    """
    if gait.periodic:
        return True
    end = gait.sample([gait.duration])[0][0]  # where it ends, required or not (a prescribed stroke records no end shape)
    return bool(np.allclose(end, gait.start_shape, rtol=0.0, atol=1e-8))


@dataclass(frozen=True, eq=False)
class ShapeSpace:
    """Fields over a 2-D shape space (or slice) on a uniform grid, in one body frame.

    Grid arrays have leading axes ``(n1, n2)``: axis 0 runs over ``axes[0]`` (the first free
    variable ``s_i``), axis 1 over ``axes[1]`` (``s_j``). Build with :func:`shape_space`.

    Attributes
    ----------
    swimmer
        The model.
    frame
        Name of the body frame (:func:`frame_names`).
    variables
        Names of the two free shape variables ``(s_i, s_j)``.
    free
        Their indices in the model's shape.
    fixed
        Values of the other shape variables on the slice (empty for 2-D models).
    axes
        Grid coordinates ``(s_i values (n1,), s_j values (n2,))``.
    shapes
        Full model shapes at the grid nodes (n1, n2, n).
    connection
        ``A'(s)`` in this frame, columns of the free variables (n1, n2, 3, 2).
    ccf
        ``F'(s) = [Z_i, Z_j]`` in this frame (n1, n2, 3).
    metric
        ``M(s)`` restricted to the free variables (n1, n2, 2, 2) (frame independent).
    offset
        ``beta(s)``: this frame's pose in the model's body frame (n1, n2, 3).
    _offset_at
        Internal: ``beta`` and its shape derivative between grid nodes (set by :func:`shape_space`).
    """

    swimmer: Swimmer = field(repr=False)
    frame: str
    variables: tuple[str, str]
    free: tuple[int, int]
    fixed: Mapping[str, float]
    axes: tuple[np.ndarray, np.ndarray] = field(repr=False)
    shapes: np.ndarray = field(repr=False)
    connection: np.ndarray = field(repr=False)
    ccf: np.ndarray = field(repr=False)
    metric: np.ndarray = field(repr=False)
    offset: np.ndarray = field(repr=False)
    _offset_at: Callable[[np.ndarray], np.ndarray] = field(repr=False, compare=False)

    # ------------------------------------------------------------ evaluation off the grid
    def full_shapes(self, points: Any) -> np.ndarray:
        """Model shapes (m, n) of slice points ``(s_i, s_j)`` (m, 2).

        Parameters
        ----------
        points
            Slice coordinates, (m, 2) or (2,).
        """
        return _embed(self.swimmer, self.free, self.fixed, np.atleast_2d(np.asarray(points, float)))

    def offset_at(self, points: Any) -> np.ndarray:
        """``beta(s)`` (m, 3) at slice points (m, 2) (interpolated for the minimum-perturbation frame).

        Parameters
        ----------
        points
            Slice coordinates, (m, 2) or (2,).
        """
        return self._offset_at(np.atleast_2d(np.asarray(points, float)))

    def ccf_at(self, points: Any) -> np.ndarray:
        """``F'(s) = Ad_{beta(s)^{-1}} [Z_i, Z_j](s)`` (m, 3) at slice points (m, 2).

        Parameters
        ----------
        points
            Slice coordinates, (m, 2) or (2,).
        """
        pts = np.atleast_2d(np.asarray(points, float))
        f = bracket_function(self.swimmer, [tuple(self.free)])
        F = np.asarray(f.map(len(pts))(self.full_shapes(pts).T)).T
        return ad_inverse(self.offset_at(pts), F)

    def conjugate(self, displacement: Any, start: Any) -> np.ndarray:
        """A loop's displacement in this frame, ``beta(s0)^{-1} g beta(s0)``, from the model frame's ``g``.

        Parameters
        ----------
        displacement
            ``g`` (x, y, theta): the net displacement in the model's frame.
        start
            ``s0`` in slice coordinates (2,).
        """
        beta = self.offset_at(start)[0]
        return np.asarray(se2.compose(se2.compose(se2.inverse(beta), displacement), beta), float)

    def frame_poses(self, shapes: Any, poses: Any) -> np.ndarray:
        """Lab poses of this frame along a motion: ``g(t) beta(s(t))``.

        Parameters
        ----------
        shapes
            Model shapes along the motion (m, n).
        poses
            Model-frame lab poses along the motion (m, 3).
        """
        S = np.atleast_2d(np.asarray(shapes, float))
        beta = self.offset_at(S[:, list(self.free)])
        return np.array([se2.compose(g, b) for g, b in zip(np.atleast_2d(poses), beta)])

    # ------------------------------------------------------------ the CCF estimate
    def _check_inside(self, pts: np.ndarray, what: str) -> None:
        lo = np.array([a[0] for a in self.axes])
        hi = np.array([a[-1] for a in self.axes])
        tol = 1e-9 * (hi - lo)
        bad = np.any((pts < lo - tol) | (pts > hi + tol), axis=1)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise InputError(
                f"{what} leaves the grid: point {k} ({pts[k, 0]:.4g}, {pts[k, 1]:.4g}) is outside "
                f"[{lo[0]:.4g}, {hi[0]:.4g}] x [{lo[1]:.4g}, {hi[1]:.4g}] of ({', '.join(self.variables)})"
            )

    def area_integral(self, loop: Any) -> np.ndarray:
        """``iint w(s) F'(s) ds_i ds_j`` over the plane, ``w`` the winding number of the polygon ``loop``.

        Parameters
        ----------
        loop
            Vertices of a closed polygon in slice coordinates (m, 2); the last vertex joins
            the first (repeating it is allowed). Any direction, any self-intersections.
        """
        P = _polygon(loop)
        self._check_inside(P, "the loop")
        Q = np.roll(P, -1, axis=0)
        xe, we = _GL_EDGE
        te = (xe + 1) / 2
        pts = (P[:, None, :] + te[None, :, None] * (Q - P)[:, None, :]).reshape(-1, 2)
        ds2 = ((Q[:, 1] - P[:, 1])[:, None] * we[None, :] / 2).reshape(-1)
        c = 0.5 * (P[:, 0].min() + P[:, 0].max())
        xi, wi = _GL_INNER
        ti = (xi + 1) / 2
        inner = np.column_stack([(c + ti[None, :] * (pts[:, 0:1] - c)).reshape(-1), np.repeat(pts[:, 1], len(ti))])
        F = self.ccf_at(inner).reshape(len(pts), len(ti), 3)
        phi = (pts[:, 0] - c)[:, None] * np.einsum("g,pgk->pk", wi / 2, F)
        return ds2 @ phi

    def project(self, gait: Gait, samples: int = _LOOP_SAMPLES) -> tuple[np.ndarray, float]:
        """One cycle of a gait in slice coordinates, ``samples + 1`` points (closed), and its largest distance from the slice.

        Parameters
        ----------
        gait
            A gait of this shape space's model (same name and parameters).
        samples
            Number of equal time steps over the cycle.
        """
        sw = self.swimmer
        if gait.swimmer.name != sw.name or dict(gait.swimmer.parameters) != dict(sw.parameters):
            raise InputError(f"the gait is of model {gait.swimmer.name!r} with parameters {dict(gait.swimmer.parameters)}, "
                             f"this shape space of {sw.name!r} with {dict(sw.parameters)}")
        S = gait.sample(np.linspace(0.0, gait.duration, int(samples) + 1))[0]
        idx = [sw.index(n) for n in self.fixed]
        off = float(np.max(np.abs(S[:, idx] - np.array(list(self.fixed.values()))))) if idx else 0.0
        return S[:, list(self.free)], off

    def estimate(self, loop: Gait | Any) -> LoopEstimate:
        """The CCF's estimate of a loop's net displacement, next to the true displacement.

        Parameters
        ----------
        loop
            A :class:`~gaitopt.Gait` (one cycle, sampled at 512 points; for a model with
            more than two shape variables its projection on the slice is integrated, and
            its true displacement is its own), or the vertices (m, 2) of a closed polygon in
            slice coordinates, traversed at constant rate along each edge, whose true
            displacement is integrated by CVODES (:func:`gaitopt.simulate_piecewise`).

        Returns
        -------
        LoopEstimate
            Both in this frame; the true displacement is conjugated by ``beta(s0)``.

        Raises
        ------
        InputError
            ``loop`` is a free stroke that does not return to its start shape (:func:`is_closed`).
        """
        if isinstance(loop, Gait):
            if not is_closed(loop):
                raise InputError(
                    "the CCF estimate is for closed loops; this gait is a free stroke that ends at "
                    f"{tuple(round(float(v), 6) for v in loop.shapes[-1])}, not at its start shape"
                )
            P, off = self.project(loop)
            P = P[:-1]
            g_model = loop.cycle_displacement
        else:
            P = _polygon(loop)
            off = 0.0
            g_model = self._integrate_polygon(P)
        est = self.area_integral(P)
        return LoopEstimate(
            frame=self.frame,
            start_shape=_frozen(P[0]),
            estimate=_frozen(est),
            true=_frozen(self.conjugate(g_model, P[0])),
            off_slice=off,
            length_scale=self.swimmer.length_scale,
        )

    def _integrate_polygon(self, P: np.ndarray) -> np.ndarray:
        from ._simulate import simulate_piecewise

        full = self.full_shapes(np.vstack([P, P[:1]]))
        pieces = [(1.0, d) for d in np.diff(full, axis=0)]
        return simulate_piecewise(self.swimmer, pieces, shape0=full[0]).poses[-1]


def _embed(swimmer: Swimmer, free: tuple[int, int], fixed: Mapping[str, float], points: np.ndarray) -> np.ndarray:
    """Model shapes (m, n) of slice points (m, 2): the free variables from ``points``, the others ``fixed``."""
    out = np.empty((len(points), swimmer.n_shape))
    for name, value in fixed.items():
        out[:, swimmer.index(name)] = value
    out[:, list(free)] = points
    return out


def _polygon(loop: Any) -> np.ndarray:
    try:
        P = np.asarray(loop, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"a loop is an (m, 2) array of slice coordinates or a Gait, got {type(loop).__name__}") from None
    if P.ndim != 2 or P.shape[1] != 2 or P.shape[0] < 3 or not np.all(np.isfinite(P)):
        raise InputError(f"a loop is an (m, 2) array of finite slice coordinates with m >= 3, got shape {P.shape}")
    if np.allclose(P[0], P[-1]):
        P = P[:-1]
    return P


def _frozen(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def check_grid(grid: Any) -> tuple[int, int]:
    """Points per axis of a shape-space grid: an integer, or a pair, each in ``MIN_GRID..MAX_SHAPE_GRID``.

    Parameters
    ----------
    grid
        The grid size given.

    Raises
    ------
    InputError
        Not such an integer or pair; the message says what is accepted.
    """
    vals = (grid, grid) if isinstance(grid, (int, np.integer)) and not isinstance(grid, bool) else grid
    try:
        n1, n2 = vals
        ok = all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) and MIN_GRID <= v <= MAX_SHAPE_GRID for v in (n1, n2))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError(
            f"grid must be an integer in {MIN_GRID}..{MAX_SHAPE_GRID} or a pair of them (points per axis; gaitopt.limits), got {grid!r}"
        )
    return int(n1), int(n2)


def _slice(swimmer: Swimmer, fixed: Mapping[str, float] | None) -> tuple[tuple[int, int], dict[str, float]]:
    fixed = dict(fixed or {})
    values: dict[str, float] = {}
    for name, value in fixed.items():
        i = swimmer.index(name)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise InputError(f"fixed value of {name!r} must be a number, got {value!r}") from None
        if not (swimmer.lower[i] <= v <= swimmer.upper[i]):
            raise InputError(
                f"fixed {name} = {v:g} is outside its bounds [{swimmer.lower[i]:g}, {swimmer.upper[i]:g}]"
                + degrees_hint(v, swimmer.lower[i], swimmer.upper[i], name)
            )
        values[swimmer.shape_names[i]] = v
    free = tuple(i for i, n in enumerate(swimmer.shape_names) if n not in values)
    if swimmer.n_shape < 2:
        raise InputError(f"a shape space is 2-D: model {swimmer.name!r} has one shape variable ({swimmer.shape_names[0]}), so it has no shape-space figure")
    if len(free) != 2:
        raise InputError(
            f"a shape space is 2-D: model {swimmer.name!r} has shape ({', '.join(swimmer.shape_names)}), so fix "
            f"{swimmer.n_shape - 2} of them with fixed={{name: value}} (on the command line: --fixed NAME=VALUE; fixed now: {sorted(values) or 'none'})"
        )
    return (free[0], free[1]), values


def shape_space(
    swimmer: Swimmer,
    grid: int | tuple[int, int] = DEFAULT_GRID,
    frame: str | FrameKind = FrameKind.MODEL,
    fixed: Mapping[str, float] | None = None,
    ranges: Sequence[Sequence[float]] | None = None,
) -> ShapeSpace:
    """The connection, the CCF and the metric of a 2-D shape space (or slice) on a grid.

    Parameters
    ----------
    swimmer
        The model.
    grid
        Points per axis (an integer, or a pair for the two free variables), at least 5.
    frame
        Body frame, one of :func:`frame_names`: ``"model"``, ``"minimum_perturbation"``
        or ``"linkK"`` (module docstring).
    fixed
        ``{name: value}`` for all but two shape variables (needed when the model has more
        than two); the other two, in model order, are the slice's ``(s_i, s_j)``.
    ranges
        ``((lo_i, hi_i), (lo_j, hi_j))`` of the grid; default the model's bounds.

    Returns
    -------
    ShapeSpace
        Immutable; ``ccf`` is ``[Z_i, Z_j]`` at ``g = e`` (:func:`gaitopt.bracket`) mapped by
        ``Ad_{beta^{-1}}`` into the frame.

    Raises
    ------
    InputError
        A bad grid, a fixed value out of bounds, a range outside the model's bounds, or the
        wrong number of fixed variables.
    UnknownNameError
        An unknown frame or shape variable name.
    """
    n1, n2 = check_grid(grid)
    kind, link = parse_frame(swimmer, frame)
    free, fixed_values = _slice(swimmer, fixed)
    if ranges is None:
        bounds = [(float(swimmer.lower[i]), float(swimmer.upper[i])) for i in free]
    else:
        try:
            bounds = [(float(lo), float(hi)) for lo, hi in ranges]
        except (TypeError, ValueError):
            raise InputError(f"ranges must be two pairs (lo, hi), got {ranges!r}") from None
        if len(bounds) != 2:
            raise InputError(f"ranges must be two pairs (lo, hi), got {ranges!r}")
        for (lo, hi), i in zip(bounds, free):
            nm = swimmer.shape_names[i]
            if not (swimmer.lower[i] <= lo < hi <= swimmer.upper[i]):
                raise InputError(f"range ({lo:g}, {hi:g}) of {nm} must satisfy "
                                 f"{swimmer.lower[i]:g} <= lo < hi <= {swimmer.upper[i]:g}")
    axes = (np.linspace(*bounds[0], n1), np.linspace(*bounds[1], n2))
    for a in axes:
        a.setflags(write=False)
    nodes = np.stack(np.meshgrid(axes[0], axes[1], indexing="ij"), axis=-1).reshape(-1, 2)
    flat = _embed(swimmer, free, fixed_values, nodes)
    S = flat.reshape(n1, n2, swimmer.n_shape)
    m = len(flat)
    A_model = swimmer.connections(flat)[:, :, list(free)].reshape(n1, n2, 3, 2)
    F_model = np.asarray(bracket_function(swimmer, [free]).map(m)(flat.T)).T.reshape(n1, n2, 3)
    M_all = np.asarray(swimmer.metric_function.map(m)(flat.T)).T.reshape(m, swimmer.n_shape, swimmer.n_shape)
    M = M_all[:, list(free)][:, :, list(free)].reshape(n1, n2, 2, 2)

    free_list = list(free)
    if kind is FrameKind.MODEL:
        offset = np.zeros((n1, n2, 3))
        dbeta = np.zeros((n1, n2, 3, 2))

        def offset_at(p: np.ndarray) -> np.ndarray:
            return np.zeros((len(p), 3))
    elif kind is FrameKind.LINK:
        fn = _link_offset_function(swimmer, int(link))
        out = fn.map(m)(flat.T)
        offset = np.asarray(out[0]).T.reshape(n1, n2, 3)
        dfull = np.asarray(out[1]).reshape(3, m, swimmer.n_shape).transpose(1, 0, 2)
        dbeta = dfull[:, :, free_list].reshape(n1, n2, 3, 2)

        def offset_at(p: np.ndarray) -> np.ndarray:
            return np.asarray(fn.map(len(p))(_embed(swimmer, free, fixed_values, p).T)[0]).T
    else:
        offset = minimum_perturbation_offset(axes, A_model)
        dbeta = np.stack([np.gradient(offset, axes[0], axis=0, edge_order=2),
                          np.gradient(offset, axes[1], axis=1, edge_order=2)], axis=-1)
        grid_offset = offset.copy()

        def offset_at(p: np.ndarray) -> np.ndarray:
            return _interpolate(axes, grid_offset, p)

    A = change_frame(A_model, offset, dbeta)
    F = ad_inverse(offset, F_model)
    return ShapeSpace(
        swimmer=swimmer,
        frame=frame.value if isinstance(frame, FrameKind) else frame,
        variables=(swimmer.shape_names[free[0]], swimmer.shape_names[free[1]]),
        free=free,
        fixed=MappingProxyType(fixed_values),
        axes=axes,
        shapes=_frozen(S),
        connection=_frozen(A),
        ccf=_frozen(F),
        metric=_frozen(M),
        offset=_frozen(offset),
        _offset_at=offset_at,
    )
