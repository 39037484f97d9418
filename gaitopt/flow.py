"""A 3-D Stokes-flow model of a swimmer's body, to re-simulate RFT gaits in a real viscous flow.

RFT (:mod:`gaitopt.body`) is local: drag ``f = C_par (v.t) t + C_perp (v.n) n`` with a ratio
fixed by hand and no hydrodynamic interaction between the links. This module models the
same body, built from the same :class:`~gaitopt.body.Segment` geometry, as a filament of
radius ``a`` in the plane ``z = 0`` of an unbounded 3-D Stokes flow of viscosity ``mu``,
and answers: how much of a planned gait's displacement and energy survives?

Model
-----
* **Regularized Stokeslets** (Cortez, Fauci & Medovikov 2005, blob
  ``phi_eps(r) = 15 eps^4 / (8 pi (r^2 + eps^2)^{7/2})``) are spread with force density
  ``f(eta)`` along the centre line of every segment. The velocity of the fluid at ``x`` is
  ``u(x) = (1 / 8 pi mu) int [ f (r^2 + 2 eps^2) + (f.r) r ] / (r^2 + eps^2)^{3/2} dl``,
  ``r = x - X(eta)``. On each straight piece of centre line with constant density the
  integral is done in closed form ("regularized Stokeslet segments", Cortez 2018).
* **Blob size** ``eps = sqrt(e) a`` (``e = exp(1)``): along a straight line of these
  Stokeslets with constant density, away from the ends (``s, l - s >> eps``), the velocity
  at the centre line is ``8 pi mu u = [ln(4 s (l - s) / eps^2) (I + t t) + 2 (I - t t)] f``.
  Keller & Rubinow's slender-body theory for a filament of radius ``a`` has the local
  operator ``[ln(4 s (l - s) / a^2) (I + t t) + I - 3 t t] f``; the two agree exactly when
  ``ln(eps^2 / a^2) = 1``, and the tangential and the normal parts give the same condition.
  So ``eps`` is not a free numerical parameter: it is the filament radius, read through
  slender-body theory (tested: a rod agrees with Keller-Rubinow solved independently).
* **Force density**: a polynomial of degree ``degree`` (default 3) in the material
  coordinate of every segment, fixed by a Galerkin projection of the no-slip condition
  ``u(X(eta)) = material velocity``. This is slender-body theory's own assumption (the
  force varies on the scale of the link, not of the radius). A line of Stokeslets cannot
  carry more: the first-kind integral equation is ill-posed on scales below the radius
  (Goetz 2000; Tornberg & Shelley 2004 truncate a Legendre expansion for the same reason),
  and a density free to vary on those scales piles force into the tips without limit
  (the drag of a rod keeps creeping up, ~0.5% per doubling of the degree at slenderness
  0.01). The degree is therefore part of the model; :func:`stokes_verification` reports
  how much the answer moves between degree - 2 and degree (``degree_sensitivity``). At
  degree 3 a rod's drag is within 0.3% of Keller-Rubinow's at the same degree and 1.7%
  (tangential) and 1.3% (normal) above Batchelor's formula at slenderness 0.01.
* **Quadrature** ("the points"): every segment is cut into pieces no longer than
  ``eps / points_per_blob``; the inner integral over each piece is exact, the outer
  (Galerkin) integral uses the piece midpoints. This converges at second order as the
  points are refined (tested), and the error estimate of a re-simulation comes from a
  second run with twice the points.
* **Material velocities** are RFT's: the point ``eta`` of a segment moves with
  ``v = (vx, vy) + omega J p + (dp/ds) u`` at fixed ``eta``, so growing and telescopic links
  add material without moving it, exactly as in :mod:`gaitopt.body`.

Resistance form: for a shape ``s`` the Galerkin matrix is factored once and solved for the
``3 + n`` unit motions, giving ``[F, M] = R(s) xi + V(s) u`` and the power
``[xi; u]^T [[R, V], [V^T, W]] [xi; u]``; then ``A = -R^{-1} V`` and
``M = W - V^T R^{-1} V`` as in RFT (conventions.md). Forces and torques are the body's on
the fluid, in the body frame, torque about the body origin, so the sign conventions are RFT's.

Units: the swimmer's ``c_par`` is read as the slender-body tangential drag coefficient of
a straight rod of the body's length ``l = swimmer.length_scale`` and radius ``a``
(Batchelor 1970: ``C_par = 2 pi mu / (ln(2 l / a) - 3/2)``), which fixes ``mu``; energies are
then in the units of the RFT model and directly comparable.

Cost and where it stops scaling: with ``P`` quadrature pieces (``P ~ points_per_blob
L_total / eps``: 62 for the stretching body of length 2 at slenderness 0.01) one shape
costs the assembly of ``P^2`` closed-form kernels (2 x 2 blocks, in row blocks that stay in
cache) and a product with the basis, ``O(P^2)`` time and ``O(P)`` memory per block; the
Galerkin system itself is tiny (``2 (degree + 1)`` unknowns per segment). A re-simulation
of a gait with N = 40 intervals evaluates ~160 shapes, plus ~80 with twice the points for
the error estimate: about 1 s at slenderness 0.01 (benchmarks/fidelity.py). Measured per
shape (stretching body, 2-core machine under load): 3 ms at P = 92 (slenderness 0.01),
11 ms at P = 182, 58 ms at P = 456 and 0.22 s at P = 910 (slenderness 1e-3). The cost grows
like ``1 / slenderness^2``: at slenderness 1e-3 a re-simulation would take about two
minutes (estimated from the per-shape cost, not measured), and much thinner filaments
would need a fast multipole method, or coarser quadrature away from the diagonal.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from enum import Enum
from typing import TYPE_CHECKING, Any, Callable

import casadi as ca
import numpy as np
from numpy.polynomial import legendre

from . import models, se2
from .body import Swimmer, check_positive
from ._collocation import basis
from .errors import InputError, UnknownNameError

if TYPE_CHECKING:
    from .gait import Gait

BLOB_PER_RADIUS = float(np.sqrt(np.e))  # eps = sqrt(e) a: the regularized line's local operator is slender-body theory's
DEFAULT_DEGREE = 3
DEFAULT_POINTS_PER_BLOB = 1.0
DEFAULT_STEPS = 2  # RK4 steps per interval of the gait's mesh
MAX_SLENDERNESS = 0.1
MIN_SLENDERNESS = 1e-3  # thinner: minutes per re-simulation at O(1 / slenderness^2) (module docstring), and memory to match
_RATIO_RANGE = (0.5, 8.0)
_CHUNK = 24  # kernel rows per block
_MIN_ASPECT = 5.0  # segment length / radius below which the summary warns


class Flow(str, Enum):
    """Which fluid model :func:`gaitopt.verify` re-simulates a gait in."""

    RFT = "rft"  # the planner's own Resistive Force Theory, re-integrated with CVODES
    STOKES = "stokes"  # regularized Stokeslets in 3-D Stokes flow (this module)


def parse_flow(flow: Flow | str) -> Flow:
    """Return ``flow`` as a :class:`Flow`.

    Parameters
    ----------
    flow
        A :class:`Flow` or its value (``"rft"``, ``"stokes"``).

    Raises
    ------
    UnknownNameError
        ``flow`` is not one of the accepted values.
    """
    try:
        return Flow(flow)
    except ValueError:
        raise UnknownNameError(f"unknown flow {flow!r}; accepted: {', '.join(f.value for f in Flow)}") from None


def batchelor_drag(slenderness: float, viscosity: float = 1.0) -> tuple[float, float]:
    """Slender-body theory drag per unit length of a straight rod, ``(C_par, C_perp)``.

    Batchelor (1970), straight cylinder of length ``l`` and radius ``a``:
    ``C_par = 2 pi mu / (ln(2 l / a) - 3/2)``, ``C_perp = 4 pi mu / (ln(2 l / a) - 1/2)``,
    with relative error O(1 / ln(l / a)^2) (the non-uniform force density and the ends).

    Parameters
    ----------
    slenderness
        ``a / l`` (radius over length).
    viscosity
        ``mu``.
    """
    lg = np.log(2.0 / check_positive("slenderness", slenderness))
    mu = check_positive("viscosity", viscosity)
    return 2 * np.pi * mu / (lg - 1.5), 4 * np.pi * mu / (lg - 0.5)


def segment_kernel(targets: np.ndarray, starts: np.ndarray, ends: np.ndarray, eps: float) -> np.ndarray:
    """``8 pi mu`` times the in-plane velocity at ``targets`` due to unit force density on
    straight pieces ``starts -> ends`` (closed form, regularized Stokeslet blob ``eps``).

    Parameters
    ----------
    targets
        (P, 2) field points in the plane z = 0.
    starts, ends
        (Q, 2) end points of the pieces.
    eps
        Blob size.

    Returns
    -------
    numpy.ndarray
        (P, 2, Q, 2): ``8 pi mu u_i(x_p) = sum_q K[p, i, q, j] f_qj``.
    """
    e = ends - starts
    length = np.hypot(e[:, 0], e[:, 1])
    safe = np.where(length > 0, length, 1.0)
    tx, ty = e[:, 0] / safe, e[:, 1] / safe
    dx = targets[:, 0:1] - starts[None, :, 0]
    dy = targets[:, 1:2] - starts[None, :, 1]
    along = dx * tx + dy * ty
    px, py = dx - along * tx, dy - along * ty  # part of x - start normal to the piece
    c2 = px * px + py * py + eps * eps
    c = np.sqrt(c2)

    def primitives(q: np.ndarray) -> tuple[np.ndarray, ...]:
        r = np.sqrt(q * q + c2)
        t0 = np.arcsinh(q / c)  # int dq / r
        return t0, q / (c2 * r), -1.0 / r, t0 - q / r  # int dq / r, dq / r^3, q dq / r^3, q^2 dq / r^3

    lo, hi = primitives(-along), primitives(length[None, :] - along)
    i0, i3, i1, i2 = (b - a for a, b in zip(lo, hi))
    diag = i0 + eps * eps * i3
    K = np.empty((targets.shape[0], 2, starts.shape[0], 2))
    # r = perp - q t:  int [I (r^2 + 2 eps^2) + r r] / (r^2 + eps^2)^{3/2} dq
    K[:, 0, :, 0] = diag + i3 * px * px - 2 * i1 * px * tx + i2 * tx * tx
    K[:, 1, :, 1] = diag + i3 * py * py - 2 * i1 * py * ty + i2 * ty * ty
    K[:, 0, :, 1] = K[:, 1, :, 0] = i3 * px * py - i1 * (px * ty + tx * py) + i2 * tx * ty
    return K


class StokesModel:
    """The regularized-Stokeslet model of a swimmer's body (see the module docstring).

    Parameters
    ----------
    swimmer
        The RFT swimmer whose segments define the body.
    radius
        Filament radius ``a`` (same length unit as the model); slenderness
        ``a / swimmer.length_scale`` must lie in [1e-3, 0.1] (``MIN_SLENDERNESS``, ``MAX_SLENDERNESS``).
    degree
        Polynomial degree of the force density on every segment.
    points_per_blob
        Quadrature pieces per blob size ``eps`` (the piece length is at most ``eps / points_per_blob``).
    max_lengths
        Longest length of each segment over the shapes to be evaluated (fixes the number of
        pieces, which stays constant while lengths change); default: the lengths at the
        upper shape bounds and at the reference shape, whichever is longer.
    viscosity
        ``mu``; default: the value for which Batchelor's tangential coefficient of a rod of
        length ``swimmer.length_scale`` and radius ``a`` equals ``swimmer.c_par``.
    """

    def __init__(
        self,
        swimmer: Swimmer,
        radius: float,
        *,
        degree: int = DEFAULT_DEGREE,
        points_per_blob: float = DEFAULT_POINTS_PER_BLOB,
        max_lengths: Any = None,
        viscosity: float | None = None,
    ) -> None:
        a = check_positive("radius", radius)
        slender = a / swimmer.length_scale
        accepted = f"accepted: {MIN_SLENDERNESS * swimmer.length_scale:g} <= radius <= {MAX_SLENDERNESS * swimmer.length_scale:g}"
        if slender > MAX_SLENDERNESS:
            raise InputError(
                f"radius {a:g} is too thick for a slender body of length {swimmer.length_scale:g}: slenderness "
                f"{slender:g} > {MAX_SLENDERNESS:g}; {accepted}"
            )
        if slender < MIN_SLENDERNESS:
            raise InputError(
                f"radius {a:g} is too thin for this quadrature: slenderness {slender:g} < {MIN_SLENDERNESS:g} would take "
                f"more than minutes and gigabytes per re-simulation (the cost grows like 1 / slenderness^2); {accepted}"
            )
        if isinstance(degree, bool) or not isinstance(degree, (int, np.integer)) or not 0 <= degree <= 32:
            raise InputError(f"degree must be an integer in 0..32, got {degree!r}")
        ppb = check_positive("points_per_blob", points_per_blob)
        self.swimmer = swimmer
        self.radius = a
        self.slenderness = slender
        self.eps = BLOB_PER_RADIUS * a
        self.degree = int(degree)
        self.points_per_blob = ppb
        self.viscosity = (
            float(swimmer.c_par / batchelor_drag(slender)[0]) if viscosity is None else check_positive("viscosity", viscosity)
        )
        self._geometry = _geometry_function(swimmer)
        nseg = len(swimmer.segment_names)
        if max_lengths is None:
            lengths = np.maximum(self.segment_lengths(swimmer.upper[None, :])[0], self.segment_lengths(swimmer.reference_shape[None, :])[0])
        else:
            lengths = np.asarray(max_lengths, dtype=float).reshape(-1)
            if lengths.size != nseg or not np.all(np.isfinite(lengths)) or np.any(lengths < 0):
                raise InputError(f"max_lengths must be {nseg} non-negative numbers, got {max_lengths!r}")
        h = self.eps / ppb
        self.pieces = tuple(int(max(2 * (self.degree + 1), np.ceil(L / h))) for L in lengths)
        # Piece end points (fraction of each segment's domain), midpoints, Legendre basis there.
        self._fractions = [np.linspace(0.0, 1.0, m + 1) for m in self.pieces]
        mids = [0.5 * (f[1:] + f[:-1]) for f in self._fractions]
        blocks = [legendre.legvander(2 * x - 1, self.degree) for x in mids]
        nb = nseg * (self.degree + 1)
        P = sum(self.pieces)
        Phi = np.zeros((P, nb))
        row = 0
        for k, B in enumerate(blocks):
            Phi[row : row + B.shape[0], k * (self.degree + 1) : (k + 1) * (self.degree + 1)] = B
            row += B.shape[0]
        self._phi = Phi  # (P, nb): Legendre basis at the piece midpoints, block-diagonal over segments
        ends = np.cumsum((0,) + self.pieces)
        self._blocks = [((ends[k], ends[k + 1]), (k * (self.degree + 1), (k + 1) * (self.degree + 1))) for k in range(nseg)]
        self._basis = np.kron(Phi, np.eye(2))  # (2P, 2 nb): coefficients -> density on pieces

    @property
    def points(self) -> int:
        """Number of quadrature pieces on the whole body."""
        return int(sum(self.pieces))

    # ------------------------------------------------------------ geometry
    def segment_lengths(self, shapes: np.ndarray) -> np.ndarray:
        """Length of every segment at each of ``shapes`` (m, n) -> (m, n_segments).

        Parameters
        ----------
        shapes
            Shapes, one per row.
        """
        geo = self._evaluate(shapes)
        return np.abs(geo["hi"] - geo["lo"]) * np.linalg.norm(geo["p1"], axis=-1)

    def _evaluate(self, shapes: np.ndarray) -> dict[str, np.ndarray]:
        S = np.atleast_2d(np.asarray(shapes, dtype=float))
        m, n = S.shape[0], self.swimmer.n_shape
        nseg = len(self.swimmer.segment_names)
        out = np.asarray(self._geometry.map(m)(S.T)).T.reshape(m, nseg, -1)  # (m, nseg, 6 + 4 n)
        return {
            "lo": out[..., 0],
            "hi": out[..., 1],
            "p0": out[..., 2:4],
            "p1": out[..., 4:6],
            "dp0": out[..., 6 : 6 + 2 * n].reshape(m, nseg, n, 2).transpose(0, 1, 3, 2),
            "dp1": out[..., 6 + 2 * n :].reshape(m, nseg, n, 2).transpose(0, 1, 3, 2),
        }

    def _pieces(self, geo: dict[str, np.ndarray], c: int) -> tuple[np.ndarray, ...]:
        """Piece ends, midpoints, lengths and the velocity matrix [Bxi | Bu] at the midpoints."""
        starts, ends, mids, dpds = [], [], [], []
        for k, frac in enumerate(self._fractions):
            lo, hi = geo["lo"][c, k], geo["hi"][c, k]
            eta = lo + (hi - lo) * frac
            pts = geo["p0"][c, k][None, :] + eta[:, None] * geo["p1"][c, k][None, :]
            starts.append(pts[:-1])
            ends.append(pts[1:])
            em = 0.5 * (eta[1:] + eta[:-1])
            mids.append(0.5 * (pts[1:] + pts[:-1]))
            dpds.append(geo["dp0"][c, k][None] + em[:, None, None] * geo["dp1"][c, k][None])  # (m_k, 2, n)
        A, B, X = np.vstack(starts), np.vstack(ends), np.vstack(mids)
        Bu = np.concatenate(dpds, axis=0)
        P = X.shape[0]
        Bxi = np.zeros((P, 2, 3))
        Bxi[:, 0, 0] = Bxi[:, 1, 1] = 1.0
        Bxi[:, 0, 2], Bxi[:, 1, 2] = -X[:, 1], X[:, 0]  # omega J p
        Bfull = np.concatenate([Bxi, Bu], axis=2).reshape(2 * P, -1)
        return A, B, X, np.linalg.norm(B - A, axis=1), Bfull

    # ------------------------------------------------------------ mechanics
    def resistance_matrices(self, shapes: Any, *, degrees: tuple[int, ...] | None = None) -> np.ndarray:
        """The full resistance ``K = [[R, V], [V^T, W]]`` ((3 + n) x (3 + n)) at each shape.

        Parameters
        ----------
        shapes
            (m, n) shapes (or one shape).
        degrees
            Force-density degrees to evaluate (each <= ``self.degree``); default ``(self.degree,)``.

        Returns
        -------
        numpy.ndarray
            (len(degrees), m, 3 + n, 3 + n).
        """
        S = np.atleast_2d(np.asarray(shapes, dtype=float))
        degs = (self.degree,) if degrees is None else tuple(int(d) for d in degrees)
        if any(not 0 <= d <= self.degree for d in degs):
            raise InputError(f"degrees must lie in 0..{self.degree}, got {degrees!r}")
        geo = self._evaluate(S)
        nseg, p1 = len(self.pieces), self.degree + 1
        cols = [np.concatenate([np.arange(k * p1, k * p1 + d + 1) for k in range(nseg)]) for d in degs]
        out = np.empty((len(degs), S.shape[0], 3 + self.swimmer.n_shape, 3 + self.swimmer.n_shape))
        scale = 1.0 / (8 * np.pi * self.viscosity)
        for c in range(S.shape[0]):
            A, B, X, ell, Bfull = self._pieces(geo, c)
            P = X.shape[0]
            w = np.repeat(ell, 2)
            WGPhi = np.empty((2 * P, self._basis.shape[1]))
            for r in range(0, P, _CHUNK):  # rows in chunks that stay in cache
                G = segment_kernel(X[r : r + _CHUNK], A, B, self.eps)
                # G @ kron(Phi, I2) as an einsum: BLAS would start threads for this thin
                # product, which on a loaded machine costs far more than the arithmetic
                block = np.zeros((G.shape[0], 2, self._phi.shape[1], 2))
                for (q0, q1), (b0, b1) in self._blocks:  # Phi is block-diagonal over segments
                    block[:, :, b0:b1] = np.einsum("ciqj,qb->cibj", G[:, :, q0:q1], self._phi[q0:q1, b0:b1])
                WGPhi[2 * r : 2 * r + 2 * G.shape[0]] = block.reshape(2 * G.shape[0], -1)
            WGPhi *= (scale * w)[:, None]  # outer midpoint rule, inner exact
            C_all = self._basis.T @ (w[:, None] * Bfull)
            for i, cc in enumerate(cols):
                idx = np.concatenate([2 * cc, 2 * cc + 1])
                idx.sort()
                Gal = self._basis[:, idx].T @ WGPhi[:, idx]
                Gal = 0.5 * (Gal + Gal.T)
                C = C_all[idx]
                K = C.T @ np.linalg.solve(Gal, C)
                out[i, c] = 0.5 * (K + K.T)
        return out

    def connection_and_metric(self, shapes: Any, *, degrees: tuple[int, ...] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Local connection ``A(s)`` (3 x n) and dissipation metric ``M(s)`` (n x n) at each shape.

        Parameters
        ----------
        shapes
            (m, n) shapes.
        degrees
            As in :meth:`resistance_matrices`.

        Returns
        -------
        tuple of numpy.ndarray
            ``A`` of shape (len(degrees), m, 3, n) and ``M`` of shape (len(degrees), m, n, n).
        """
        return _connection_metric(self.resistance_matrices(shapes, degrees=degrees))

    def connection(self, s: Any) -> np.ndarray:
        """``A(s)``: body velocity ``xi = A(s) u`` in Stokes flow.

        Parameters
        ----------
        s
            One shape.
        """
        s = self.swimmer.validate_shape(s, check_bounds=False)
        return self.connection_and_metric(s[None, :])[0][0, 0]

    def metric(self, s: Any) -> np.ndarray:
        """``M(s)``: power ``P = u^T M(s) u`` in Stokes flow.

        Parameters
        ----------
        s
            One shape.
        """
        s = self.swimmer.validate_shape(s, check_bounds=False)
        return self.connection_and_metric(s[None, :])[1][0, 0]


def _connection_metric(K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    R, V, W = K[..., :3, :3], K[..., :3, 3:], K[..., 3:, 3:]
    A = -np.linalg.solve(R, V)
    M = W + np.swapaxes(V, -1, -2) @ A
    return A, 0.5 * (M + np.swapaxes(M, -1, -2))


def _geometry_function(swimmer: Swimmer) -> ca.Function:
    """s -> per segment (lo, hi, p0, p1, dp0/ds, dp1/ds) with p(eta, s) = p0(s) + eta p1(s)."""

    def build() -> ca.Function:
        s, eta = ca.SX.sym("s", swimmer.n_shape), ca.SX.sym("eta")
        rows = []
        for f in swimmer.segment_functions:  # the segments' (p, lo, hi) as functions of (s, eta)
            p, lo, hi = f(s, eta)
            p1 = ca.jacobian(p, eta)
            p0 = ca.substitute(p, eta, 0)
            rows += [lo, hi, p0, p1, ca.vec(ca.jacobian(p0, s)), ca.vec(ca.jacobian(p1, s))]
        return ca.Function("stokes_geometry", [s], [ca.vertcat(*rows)])

    return swimmer.cached(("stokes_geometry",), build)


# ---------------------------------------------------------------- time integration
def _rk4_cycle(A: np.ndarray, M: np.ndarray, U: np.ndarray, widths: np.ndarray, steps: int) -> tuple[np.ndarray, float]:
    """One cycle of ``g_dot = g xi``, ``xi = A u``, by RK4, ``steps`` steps per mesh interval.

    ``A`` (N, 2 steps + 1, 3, n) and ``M`` (N, 2 steps + 1, n, n) at the nodes
    ``x = j / (2 steps)`` of every interval, ``U`` (N, 2 steps + 1, n) the controls there
    (each interval's own polynomial, so a kink between intervals costs no order),
    ``widths`` (N,) the interval durations. Returns the pose after the cycle and the
    energy (Simpson's rule on the same nodes)."""
    xi = np.einsum("kjan,kjn->kja", A, U)
    power = np.einsum("kjn,kjnm,kjm->kj", U, M, U)
    g = np.zeros(3)
    energy = 0.0
    for k, width in enumerate(widths):
        h = width / steps
        for j in range(steps):
            x0, xm, x1 = xi[k, 2 * j], xi[k, 2 * j + 1], xi[k, 2 * j + 2]
            k1 = se2.body_to_lab(g[2], x0)
            k2 = se2.body_to_lab(g[2] + h / 2 * k1[2], xm)
            k3 = se2.body_to_lab(g[2] + h / 2 * k2[2], xm)
            k4 = se2.body_to_lab(g[2] + h * k3[2], x1)
            g = g + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            energy += h / 6 * float(power[k, 2 * j] + 4 * power[k, 2 * j + 1] + power[k, 2 * j + 2])
    return g, energy


def _interval_nodes(gait: "Gait", steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Shapes at the distinct RK4 nodes of one cycle ((2 steps N + 1, n)), the index of each
    interval's nodes into them ((N, 2 steps + 1)), the controls of each interval at its
    nodes ((N, 2 steps + 1, n)) and the interval durations (N,)."""
    b = basis(gait.degree, gait.scheme)
    x = np.linspace(0.0, 1.0, 2 * steps + 1)
    widths = np.diff(gait.mesh) * gait.duration
    L, dL = b.values(x), b.derivatives(x)
    shapes = np.einsum("jr,krn->kjn", L, gait.node_shapes)
    controls = np.einsum("jr,krn->kjn", dL, gait.node_shapes) / widths[:, None, None]
    N = gait.intervals
    index = np.arange(N)[:, None] * 2 * steps + np.arange(2 * steps + 1)[None, :]
    distinct = np.concatenate([shapes[:, :-1].reshape(-1, gait.swimmer.n_shape), shapes[-1:, -1]])
    return distinct, index, controls, widths


@dataclass(frozen=True)
class FlowComparison:
    """Result of :func:`stokes_verification`: a gait in RFT and in 3-D Stokes flow, side by side.

    Attributes
    ----------
    flow
        ``"stokes"``.
    radius, slenderness, blob, viscosity
        Filament radius ``a``, ``a / length_scale``, the blob size ``eps = sqrt(e) a`` and ``mu``.
    degree, points, steps
        Force-density degree per segment, quadrature pieces on the body, RK4 steps per mesh interval.
    rft_displacement, stokes_displacement
        Pose ``(x, y, theta)`` after all K cycles, integrated with the same RK4 nodes.
    rft_energy, stokes_energy
        Dissipated energy over all K cycles (units of the RFT model, see the module docstring).
    displacement_gap
        Relative error of RFT's displacement, ``|d_rft - d_stokes| / |d_stokes|``, with
        ``d = (x / l, y / l, theta)``, ``l = length_scale``.
    energy_gap
        Relative error of RFT's energy, ``(E_rft - E_stokes) / E_stokes`` (signed).
    calibrated_drag_ratio
        The ``C_perp / C_par`` with which RFT, following the same shape trajectory, comes
        nearest the Stokes displacement (scan of [0.5, 8] refined by golden section; RFT's
        matrices are linear in ``(C_par, C_perp)``, so two rebuilt models give all ratios).
        This is the calibration to feed back into planning: ``models.create(name,
        c_par=calibrated_c_par, c_perp=calibrated_c_par * calibrated_drag_ratio)``.
    calibrated_c_par
        With that ratio, the ``C_par`` for which RFT's energy equals the Stokes energy
        (same units as the model's ``c_par``).
    calibration_in_range
        False when the best ratio lies on the edge of the search range [0.5, 8]: no ratio
        makes RFT fit, and the reported one is only that edge.
    shortest_segment
        Shortest segment length along the gait, in filament radii. Below ~5 a link is not
        slender, and neither RFT nor a line of Stokeslets describes it well.
    calibrated_displacement_gap
        ``displacement_gap`` of RFT rebuilt with the calibrated ratio (what no drag ratio can
        fix: hydrodynamic interaction and non-local drag).
    displacement_error, energy_error
        Discretisation error of the Stokes result: the largest change, in the normalised
        displacement and relative energy, when the points are doubled or the time steps halved.
    degree_sensitivity
        Change of the normalised Stokes displacement from degree ``degree - 2`` to ``degree``
        (the model's end-layer uncertainty, not a discretisation error).
    elapsed
        Wall-clock seconds of the whole comparison.
    """

    flow: str
    radius: float
    slenderness: float
    blob: float
    viscosity: float
    degree: int
    points: int
    steps: int
    rft_displacement: tuple[float, float, float]
    stokes_displacement: tuple[float, float, float]
    rft_energy: float
    stokes_energy: float
    displacement_gap: float
    energy_gap: float
    calibrated_drag_ratio: float
    calibrated_c_par: float
    calibration_in_range: bool
    shortest_segment: float
    calibrated_displacement_gap: float
    displacement_error: float
    energy_error: float
    degree_sensitivity: float
    elapsed: float

    def to_dict(self) -> dict[str, Any]:
        """Plain dictionary of the fields."""
        return asdict(self)

    def summary(self) -> str:
        """A few lines for people."""
        f = lambda g: "(" + ", ".join(f"{c:+.5g}" for c in g) + ")"  # noqa: E731
        return "\n".join([
            f"  flow             3-D Stokes, regularized Stokeslets: radius {self.radius:.4g} (slenderness {self.slenderness:.4g}), "
            f"blob {self.blob:.4g}, degree {self.degree}, {self.points} points, {self.steps} RK4 steps per interval",
            f"  displacement     RFT {f(self.rft_displacement)}   Stokes {f(self.stokes_displacement)}",
            f"  energy           RFT {self.rft_energy:.6g}   Stokes {self.stokes_energy:.6g}",
            f"  fidelity gap     displacement {100 * self.displacement_gap:.2f}%, energy {100 * self.energy_gap:+.2f}%",
            f"  calibrated RFT   C_perp/C_par = {self.calibrated_drag_ratio:.4f}, C_par = {self.calibrated_c_par:.4g} "
            f"(displacement gap with it {100 * self.calibrated_displacement_gap:.2f}%)"
            + ("" if self.calibration_in_range else "; on the edge of the search range: no ratio fits"),
            f"  discretisation   displacement {self.displacement_error:.1e}, energy {self.energy_error:.1e} (relative); "
            f"degree {self.degree - 2} -> {self.degree} moves the displacement by {self.degree_sensitivity:.1e}",
            f"  time             {self.elapsed:.2f} s",
        ] + ([f"  warning          the shortest segment is {self.shortest_segment:.2g} radii long: not slender, "
               "so neither RFT nor this line model is reliable there"] if self.shortest_segment < _MIN_ASPECT else []))


def _normalised(g: np.ndarray, length: float) -> np.ndarray:
    return np.array([g[0] / length, g[1] / length, g[2]])


def _cycles(g: np.ndarray, energy: float, K: int) -> tuple[np.ndarray, float]:
    return np.asarray(se2.power(g, K), dtype=float) if K > 1 else g, K * energy


def _rft_parts(sw: Swimmer) -> tuple[Swimmer, Swimmer]:
    """The RFT model rebuilt with (C_par, C_perp) = (1, 1) and (1, 2): its matrices are linear in the two."""
    if sw.name not in models.available():
        raise InputError(f"calibrating the drag ratio rebuilds the model, so it needs a library model; {sw.name!r} is not one")
    params = {k: v for k, v in sw.parameters.items() if k not in ("c_par", "c_perp")}
    return models.create(sw.name, **params, c_par=1.0, c_perp=1.0), models.create(sw.name, **params, c_par=1.0, c_perp=2.0)


def _rft_stack(sw: Swimmer, shapes: np.ndarray) -> np.ndarray:
    """RFT's [[R, V], [V^T, W]] at many shapes: (m, 3 + n, 3 + n)."""
    m = shapes.shape[0]
    R, V, W = (np.asarray(x) for x in sw.rft_function.map(m)(shapes.T))
    n = sw.n_shape
    R = R.T.reshape(m, 3, 3).transpose(0, 2, 1)
    V = V.T.reshape(m, n, 3).transpose(0, 2, 1)
    W = W.T.reshape(m, n, n).transpose(0, 2, 1)
    top = np.concatenate([R, V], axis=2)
    bottom = np.concatenate([np.swapaxes(V, 1, 2), W], axis=2)
    return np.concatenate([top, bottom], axis=1)


def _golden(f: Callable[[float], float], lo: float, hi: float, iterations: int = 60) -> float:
    phi = (np.sqrt(5.0) - 1) / 2
    a, b = lo, hi
    c, d = b - phi * (b - a), a + phi * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iterations):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - phi * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + phi * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


def _rft_split(sw: Swimmer, shapes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RFT's full resistance at ``shapes`` split as ``C_par K_par + C_perp K_perp``."""
    one, two = _rft_parts(sw)
    K1, K2 = _rft_stack(one, shapes), _rft_stack(two, shapes)
    return 2 * K1 - K2, K2 - K1


def _calibrate(
    Kpar: np.ndarray, Kperp: np.ndarray, displacement: Callable[[np.ndarray, np.ndarray], tuple[float, float]], own: float
) -> tuple[float, float, float, bool]:
    """The ratio ``r`` whose RFT displacement is nearest the Stokes one, from a scan of
    [0.5, 8] (and the model's own ratio) refined by golden section. ``displacement(A, M)``
    returns the misfit and the energy of RFT with connection ``A`` and metric ``M``.
    Returns ``r``, its misfit, RFT's energy with ``(C_par, C_perp) = (1, r)``, and whether
    ``r`` lies inside the range."""

    def misfit(r: float) -> float:
        return displacement(*_connection_metric(Kpar + r * Kperp))[0]

    lo, hi = _RATIO_RANGE
    grid = np.unique(np.concatenate([np.geomspace(lo, hi, 25), [own]]))
    values = [misfit(r) for r in grid]
    k = int(np.argmin(values))
    r = _golden(misfit, grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)], iterations=40)
    if misfit(r) > values[k]:
        r = float(grid[k])
    gap, energy = displacement(*_connection_metric(Kpar + r * Kperp))
    return float(r), gap, energy, 0 < k < grid.size - 1


def stokes_verification(
    gait: "Gait",
    *,
    radius: float,
    degree: int = DEFAULT_DEGREE,
    points_per_blob: float = DEFAULT_POINTS_PER_BLOB,
    steps: int = DEFAULT_STEPS,
) -> FlowComparison:
    """Re-simulate ``gait`` in 3-D Stokes flow and compare it with RFT.

    The gait's shape trajectory ``s(t)``, ``u(t)`` (:meth:`Gait.sample`) is followed exactly;
    the pose ``g_dot = g A(s) u`` is integrated by RK4 with ``steps`` steps per interval of
    the gait's mesh for both models (same nodes), over one cycle, then composed K times
    (``A`` is periodic along a closed loop). Error estimate: the Stokes run is repeated
    with one step per interval (time) and, at one step per interval, with twice the points
    (space); the larger change is reported. Also reported: the drag ratio and ``C_par``
    that make RFT reproduce the Stokes displacement and energy best along the gait.

    Parameters
    ----------
    gait
        A gait of a library model (also one loaded from a file).
    radius
        Filament radius (model length units); slenderness ``radius / length_scale`` in (0, 0.1].
    degree
        Force-density degree per segment (:class:`StokesModel`).
    points_per_blob
        Quadrature pieces per blob size.
    steps
        RK4 steps per interval of the gait's mesh (>= 2, even).
    """
    start = time.perf_counter()
    sw = gait.swimmer
    probe = StokesModel(sw, radius, degree=degree, points_per_blob=points_per_blob, max_lengths=np.zeros(len(sw.segment_names)))
    if degree < 2:
        raise InputError(f"degree must be >= 2 (the degree sensitivity compares degree - 2), got {degree!r}")
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 2 or steps % 2:
        raise InputError(f"steps must be an even integer >= 2, got {steps!r}")
    _rft_parts(sw)  # a library model (checked before any work)
    shapes, index, U, widths = _interval_nodes(gait, steps)
    half = steps // 2
    index2, U2 = index[:, ::2], U[:, ::2]  # the nodes of the run with half the steps
    seg_lengths = probe.segment_lengths(shapes)
    lengths, aspect = seg_lengths.max(axis=0), float(seg_lengths.min() / probe.radius)
    model = StokesModel(sw, radius, degree=degree, points_per_blob=points_per_blob, max_lengths=lengths)
    fine = StokesModel(sw, radius, degree=degree, points_per_blob=2 * points_per_blob, max_lengths=lengths)
    K, ell = gait.cycles, sw.length_scale

    def run(A: np.ndarray, M: np.ndarray, idx: np.ndarray, u: np.ndarray, n_steps: int) -> tuple[np.ndarray, float]:
        return _cycles(*_rk4_cycle(A[idx], M[idx], u, widths, n_steps), K)

    A, M = model.connection_and_metric(shapes, degrees=(degree - 2, degree))
    g_st, e_st = run(A[1], M[1], index, U, steps)
    g_lo, _ = run(A[0], M[0], index, U, steps)
    g_half, e_half = run(A[1], M[1], index2, U2, half)
    Af, Mf = fine.connection_and_metric(shapes[::2])
    g_fine, e_fine = run(Af[0], Mf[0], index2 // 2, U2, half)

    m, n = shapes.shape
    A_rft = sw.connections(shapes)
    M_rft = np.asarray(sw.metric_function.map(m)(shapes.T)).T.reshape(m, n, n).transpose(0, 2, 1)
    g_rft, e_rft = run(A_rft, M_rft, index, U, steps)

    d_st, d_rft = _normalised(g_st, ell), _normalised(g_rft, ell)
    scale = max(float(np.linalg.norm(d_st)), 1e-300)

    def calibration_run(A_c: np.ndarray, M_c: np.ndarray) -> tuple[float, float]:
        g, e = run(A_c, M_c, index, U, steps)
        return float(np.linalg.norm(_normalised(g, ell) - d_st)) / scale, e

    ratio, cal_gap, e_unit, inside = _calibrate(*_rft_split(sw, shapes), calibration_run, sw.c_perp / sw.c_par)
    space = float(np.linalg.norm(_normalised(g_fine, ell) - _normalised(g_half, ell)))
    temporal = float(np.linalg.norm(d_st - _normalised(g_half, ell)))
    return FlowComparison(
        flow=Flow.STOKES.value,
        radius=model.radius,
        slenderness=model.slenderness,
        blob=model.eps,
        viscosity=model.viscosity,
        degree=model.degree,
        points=model.points,
        steps=int(steps),
        rft_displacement=tuple(float(v) for v in g_rft),
        stokes_displacement=tuple(float(v) for v in g_st),
        rft_energy=float(e_rft),
        stokes_energy=float(e_st),
        displacement_gap=float(np.linalg.norm(d_rft - d_st)) / scale,
        energy_gap=float((e_rft - e_st) / e_st),
        calibrated_drag_ratio=float(ratio),
        calibrated_c_par=float(e_st / e_unit),
        calibration_in_range=inside,
        shortest_segment=aspect,
        calibrated_displacement_gap=cal_gap,
        displacement_error=max(space, temporal) / scale,
        energy_error=max(abs(e_fine - e_half), abs(e_st - e_half)) / abs(e_st),
        degree_sensitivity=float(np.linalg.norm(d_st - _normalised(g_lo, ell))) / scale,
        elapsed=time.perf_counter() - start,
    )
