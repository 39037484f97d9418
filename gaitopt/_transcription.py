"""Direct collocation of a :class:`~gaitopt.problem.PlanningProblem` into an NLP.

Time is normalised, ``t = T tau`` with ``tau`` in [0, 1], split into N intervals (equal
unless the planner refined the mesh locally).
On each interval the shape ``s`` and the pose ``g = (x, y, theta)`` are polynomials of
degree d through their node values. The shape rate is the derivative of the shape
polynomial, ``v = ds/dtau = T u``, so no separate control variable is needed, and the
pose obeys ``dg/dtau = g xi``: a purely geometric equation, independent of ``T``.

The body velocity ``xi`` (per unit tau) is a variable at each collocation point, tied to
the shape rate by the RFT force balance ``R(s) xi + V(s) v = 0`` (paper eq. G07_2)
instead of ``xi = -R^{-1} V v``: the balance is cheap to differentiate twice, while the
symbolic inverse makes the Hessian of the Lagrangian several times more expensive.

* Energy  ``E = int u^T M u dt = (1/T) int [xi; v]^T [[R, V], [V^T, W]] [xi; v] dtau``
  (equal to ``v^T M v`` where the balance holds; Gauss quadrature on the collocation points);
* effort  ``int |u|^2 dt = (1/T) int |v|^2 dtau``;
* displacement (no target): ``-d`` with ``d = w . g(1)`` or ``|(x, y)(1)|``, linear (or
  nearly) in the last interval's pose nodes;
* efficiency (no target): ``-d / sqrt(e T)``, where the energy per cycle ``e`` is an extra
  variable tied to the intervals' energies by one equality row (``e`` enters as
  ``sqrt(e^2 + floor^2)``: IPOPT's relaxed bound lets it dip just below its floor).
  Lifting ``e`` keeps the Hessian block diagonal: the objective's own Hessian touches
  only ``g(1)`` and ``e``.

A target pose, periodicity and the end shape of a free stroke are linear constraints (and,
on request, the displacement ``d`` as a row whose bounds a run may set); an
energy budget (``max_energy``) and the efficiency's energy row are the only nonlinear rows
besides the collocation residuals, and come last.

Bounds are imposed on the Bernstein coefficients of each interval's polynomials, which
by the convex-hull property bounds the *whole* dense trajectory, not only the nodes.

One interval's equations are an SX Function (:mod:`gaitopt._interval`, built once per problem
and shared by its meshes), mapped over the N intervals; the NLP is an MX graph of that map,
so building costs one interval's derivatives, not N. The Hessian
of the Lagrangian is block diagonal over the intervals (the coupling constraints are
linear), so it is supplied to IPOPT as the mapped SX Hessian of one interval's
Lagrangian, scattered into a fixed sparsity: far cheaper than differentiating the map
twice through the MX graph.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from ._collocation import Basis
from ._interval import IntervalKernels
from .errors import InputError
from .problem import EndCondition, PlanningProblem

# CasADi's map may evaluate the per-interval functions on several threads (GAITOPT_THREADS).
# Off by default: it speeds the Hessian of large meshes by ~1.5x on 2 cores, but slows small
# problems and oversubscribes the cores under process-level parallelism (sweeps).
_THREADS = max(1, int(os.environ.get("GAITOPT_THREADS", "1")))
_PARALLEL: tuple = ("thread", _THREADS) if _THREADS > 1 else ()
_ENERGY_FLOOR = 1e-10  # lower bound of the lifted energy per cycle (efficiency objective)


@dataclass(frozen=True)
class Layout:
    """Where the NLP variables and parameters live."""

    n: int
    intervals: int
    degree: int
    n_nodes: int  # N (d + 1)
    shape_slice: slice
    pose_slice: slice
    velocity_slice: slice  # body velocities xi at the N d collocation points
    duration_index: int | None
    start_slice: slice | None
    n_x: int
    n_p: int
    energy_index: int | None = None  # the lifted energy per cycle (efficiency objective)


class Transcription:
    """The NLP of one planning problem on one mesh.

    Parameters ``p`` of the NLP: the cycle displacement ``g_c`` (3), then the start shape
    (n, when fixed) and the duration (1, when fixed), so that one built NLP serves many
    targets.
    """

    def __init__(
        self, problem: PlanningProblem, intervals: int, degree: int, scheme: str, *, mesh: np.ndarray | None = None, compile: bool = False,
        displacement_row: bool = False, kernels: IntervalKernels | None = None,
    ) -> None:
        self.problem = problem
        self.compiled = bool(compile)
        if kernels is None:
            kernels = IntervalKernels(problem, degree, scheme)
        elif not kernels.matches(problem, degree, scheme):
            raise InputError(f"the kernels are another problem's or of other polynomials (degree {kernels.degree}, {kernels.scheme!r})")
        self.kernels = kernels  # one interval's functions, shared by this problem's meshes
        # a row d = w . g(1), unbounded in lbg/ubg (the planner's growth step bounds it per run): a
        # target-free objective with a direction only; None otherwise (see displacement_row)
        self.displacement_row: int | None = None
        self._with_displacement_row = bool(displacement_row) and not problem.needs_target and problem.direction is not None
        # interval widths in normalised time (summing to 1); uniform unless refined locally
        self.widths = np.full(intervals, 1.0 / intervals) if mesh is None else np.diff(np.asarray(mesh, float))
        self._H = ca.DM(self.widths).T  # 1 x N, mapped over the intervals
        self.basis: Basis = kernels.basis
        sw = problem.swimmer
        n, N, d = sw.n_shape, intervals, degree
        nn = N * (d + 1)
        nx = (n + 3) * nn + 3 * N * d
        idx_T = None
        if problem.free_duration:
            idx_T, nx = nx, nx + 1
        start_sl = None
        if problem.free_start:
            start_sl, nx = slice(nx, nx + n), nx + n
        idx_e = None
        if problem.objective == "efficiency":
            idx_e, nx = nx, nx + 1
        n_p = 3 + (0 if problem.free_start else n) + (0 if problem.free_duration else 1)
        self.layout = Layout(
            n, N, d, nn, slice(0, n * nn), slice(n * nn, (n + 3) * nn), slice((n + 3) * nn, (n + 3) * nn + 3 * N * d),
            idx_T, start_sl, nx, n_p, idx_e,
        )
        self.interval_function = kernels.function
        self._build()

    # ---------------------------------------------------------------- the NLP
    def _equations(
        self, F: ca.Function, w: ca.MX, p: ca.MX
    ) -> tuple[list[ca.MX], list[ca.MX], list[np.ndarray], list[np.ndarray], tuple[ca.MX, ...], ca.MX, ca.MX]:
        """Equalities, inequalities with their bounds, the costs, T and the final pose, from interval function F.

        The nonlinear energy rows (efficiency, budget), when any, are the last inequality
        block (:meth:`_energy_rows`).
        """
        pb, L = self.problem, self.layout
        n, N, d = L.n, L.intervals, L.degree
        S, G, Xi = self._mx_blocks(w)
        g_c = p[:3]
        k = 3
        if pb.free_start:
            s0 = w[L.start_slice]
        else:
            s0, k = p[k : k + n], k + n
        T = w[L.duration_index] if pb.free_duration else p[k]
        out = F.map(N, *_PARALLEL)(S, G, Xi, self._H)
        res, s_end, g_end, energy, effort, null_effort, bern, rate = out
        first = [r * (d + 1) for r in range(N)]
        S0, G0 = S[:, first], G[:, first]
        g_final = g_end[:, -1]
        eqs = [
            ca.vec(res),
            ca.vec(S0[:, 1:] - s_end[:, :-1]),
            ca.vec(G0[:, 1:] - g_end[:, :-1]),
            S0[:, 0] - s0,
            G0[:, 0],
        ]
        if pb.end is EndCondition.START:
            eqs.append(s_end[:, -1] - s0)
        elif pb.end is EndCondition.SHAPE:
            eqs.append(s_end[:, -1] - ca.DM(pb.end_shape))
        if pb.needs_target:
            eqs.append(g_final - g_c)
        elif pb.pinned_components:
            eqs.append(g_final[list(pb.pinned_components)])
        n_eq = sum(e.numel() for e in eqs)
        # how each block of rows maps onto a refined mesh (Transcription.refined_multipliers):
        # per interval (with the power of the width its multipliers scale by), per boundary, or global
        kinds: list[tuple[str, int]] = [("interval", 1), ("boundary", 0), ("boundary", 0)] + [("global", 0)] * (len(eqs) - 3)
        ineqs = [ca.vec(bern)]
        kinds.append(("interval", 1))
        lbg = [np.zeros(n_eq), np.tile(pb.lower, (d - 1) * N)]
        ubg = [np.zeros(n_eq), np.tile(pb.upper, (d - 1) * N)]
        if pb.end is EndCondition.FREE and self.basis.tau[-1] < 1:
            # the last Bernstein coefficient of an interval is its end value: the next interval's
            # start node elsewhere, s0 or the end shape otherwise, but here bounded by nothing
            # (not a node of the Legendre scheme; Radau's last node is bounded as a variable)
            ineqs.append(s_end[:, -1])
            kinds.append(("global", 0))
            lbg.append(np.asarray(pb.lower, float))
            ubg.append(np.asarray(pb.upper, float))
        bounded = np.flatnonzero(np.isfinite(pb.max_rate))
        if bounded.size:
            rate_b = ca.reshape(rate, n, d * N)[bounded.tolist(), :]  # ds/dtau = T u
            if pb.free_duration:  # |ds/dtau| <= max_rate T: two rows, each linear in (s, T)
                cap = ca.repmat(ca.DM(pb.max_rate[bounded]), 1, d * N) * T
                ineqs += [ca.vec(rate_b - cap), ca.vec(rate_b + cap)]
                kinds += [("interval", 2), ("interval", 2)]
                m = rate_b.numel()
                lbg += [np.full(m, -np.inf), np.zeros(m)]
                ubg += [np.zeros(m), np.full(m, np.inf)]
            else:  # T is fixed: one two-sided row each (half the slacks in IPOPT's KKT system)
                cap = np.tile(pb.max_rate[bounded] * pb.nominal_duration, d * N)
                ineqs += [ca.vec(rate_b)]
                kinds.append(("interval", 2))
                lbg += [-cap]
                ubg += [cap]
        if self._with_displacement_row:  # linear in the final pose nodes, so among the constant-Jacobian rows
            self.displacement_row = n_eq + sum(int(i.numel()) for i in ineqs)
            ineqs.append(self.displacement(g_final))
            kinds.append(("global", 0))
            lbg.append(np.array([-np.inf]))
            ubg.append(np.array([np.inf]))
        costs = (ca.sum2(energy), ca.sum2(effort), ca.sum2(null_effort))
        rows, lo_rows, hi_rows = self._energy_rows(costs, T, w)
        if rows is not None:
            ineqs.append(rows)
            kinds.append(("global", 0))
            lbg.append(lo_rows)
            ubg.append(hi_rows)
        self._row_kinds = [(kind, power, int(block.numel())) for (kind, power), block in zip(kinds, eqs + ineqs)]
        return eqs, ineqs, lbg, ubg, costs, T, g_final

    def refined_multipliers(self, coarse: "Transcription", lam_x: np.ndarray, lam_g: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """The multipliers of a solution on ``coarse`` carried over to this mesh, a refinement of it.

        Every interval of this mesh lies in one interval of ``coarse``, its parent. Its rows
        take the parent's multipliers times the width ratio to the power recorded for each
        block when the NLP is built: the collocation residuals, force balances and shape bounds
        are integrated over the interval, so their multipliers scale with ``h``; the rate
        bounds, ``ds/dtau = (S C) / h``, with ``h^2``. A boundary between intervals takes the
        costate of continuity interpolated linearly between its parent's ends (exact where the
        boundary is an old one); the global rows (start, periodicity, end shape, target or
        pinned motion, energy) and variables are copied.

        Parameters
        ----------
        coarse
            The transcription of the same problem, with the same polynomials, on the coarser mesh.
        lam_x, lam_g
            The multipliers of the bounds and of the constraints of a solution on ``coarse``.

        Returns
        -------
        tuple or None
            ``(lam_x, lam_g)`` on this mesh; ``None`` when this mesh is not a refinement of
            ``coarse`` or its NLP has other rows.
        """
        L0, L = coarse.layout, self.layout
        if coarse.problem is not self.problem or L0.degree != L.degree or coarse.basis.scheme != self.basis.scheme:
            return None
        if [k[:2] for k in coarse._row_kinds] != [k[:2] for k in self._row_kinds]:
            return None
        old, new = coarse.mesh, self.mesh
        N0, N = L0.intervals, L.intervals
        tol = 1e-12  # the mesh points are sums of widths: an old point and a new one may differ by rounding
        parent = np.clip(np.searchsorted(old, (new[:-1] + new[1:]) / 2, side="right") - 1, 0, N0 - 1)
        if np.any(new[:-1] < old[parent] - tol) or np.any(new[1:] > old[parent + 1] + tol):
            return None  # an interval that straddles an old boundary
        ratio = self.widths / coarse.widths[parent]
        # the new boundaries (times new[1:-1]) in the old intervals: interval k and the fraction of it
        k = np.clip(np.searchsorted(old, new[1:-1] + tol, side="right") - 1, 0, N0 - 1)
        frac = np.clip((new[1:-1] - old[k]) / coarse.widths[k], 0.0, 1.0)
        lam_g = np.asarray(lam_g, float).ravel()
        out, start = [], 0
        for (kind, power, size0), (_, _, size) in zip(coarse._row_kinds, self._row_kinds):
            block, start = lam_g[start : start + size0], start + size0
            if kind == "global":
                out.append(block)
            elif kind == "interval":
                out.append((block.reshape(N0, -1)[parent] * (ratio**power)[:, None]).ravel())
            elif N0 == 1 or N == 1:  # a boundary block with no old boundary to start from
                out.append(np.zeros(size))
            else:
                b = block.reshape(N0 - 1, -1)
                ends = np.vstack([b[:1], b, b[-1:]])  # at the old mesh points 0..N0, the first and last from their neighbours
                out.append((ends[k] * (1 - frac)[:, None] + ends[k + 1] * frac[:, None]).ravel())
        lam_x = np.asarray(lam_x, float).ravel()
        carried_x = np.zeros(L.n_x)
        carried_x[L.shape_slice] = (lam_x[L0.shape_slice].reshape(N0, -1)[parent] * ratio[:, None]).ravel()
        for a, b in ((L0.duration_index, L.duration_index), (L0.energy_index, L.energy_index)):
            if a is not None and b is not None:
                carried_x[b] = lam_x[a]
        if L0.start_slice is not None and L.start_slice is not None:
            carried_x[L.start_slice] = lam_x[L0.start_slice]
        return carried_x, np.concatenate(out)

    def _energy_rows(self, costs: tuple[ca.MX, ...], T: ca.MX, w: ca.MX) -> tuple[ca.MX | None, np.ndarray, np.ndarray]:
        """The nonlinear energy rows and their bounds: ``E + reg - e = 0`` (efficiency), ``E <= max_energy``."""
        pb, L = self.problem, self.layout
        energy_tau, _, null_tau = costs
        rows, lo, hi = [], [], []
        if L.energy_index is not None:
            rows.append((energy_tau + pb.regularization_weight * null_tau) / T - w[L.energy_index])
            lo.append(0.0)
            hi.append(0.0)
        if pb.max_energy is not None:
            rows.append(energy_tau / T)
            lo.append(-np.inf)
            hi.append(pb.max_energy)
        if not rows:
            return None, np.zeros(0), np.zeros(0)
        return ca.vertcat(*rows), np.array(lo), np.array(hi)

    def _energy_row_weights(self) -> np.ndarray:
        """(rows x 3): weights of (energy, effort, null effort) per unit tau, times T, in each energy row."""
        pb, L = self.problem, self.layout
        out = []
        if L.energy_index is not None:
            out.append((1.0, 0.0, pb.regularization_weight))
        if pb.max_energy is not None:
            out.append((1.0, 0.0, 0.0))
        return np.array(out, dtype=float).reshape(-1, 3)

    def displacement(self, g_final: ca.MX | ca.SX) -> ca.MX | ca.SX:
        """``d``: ``w . g`` for a direction ``w``, else ``|(x, y)|``, of the final pose."""
        w = self.problem.direction
        if w is None:
            return ca.sqrt(g_final[0] ** 2 + g_final[1] ** 2)
        return ca.dot(ca.DM(w), g_final)

    def _terminal(self, g_final: ca.MX, w: ca.MX, T: ca.MX) -> ca.MX:
        """The objective's terms outside the interval costs (0 for the target objectives)."""
        pb, L = self.problem, self.layout
        if pb.objective == "displacement":
            return -self.displacement(g_final)
        if pb.objective == "efficiency":
            # IPOPT relaxes the floor of e by 1e-8 (bound_relax_factor), so e may dip below 0 while
            # a loop collapses (measured on the 20-interval screen: CasADi's "NaN detected"
            # warnings and rejected steps): sqrt(e^2 + floor^2) is e itself, to 1e-20 / e, and never 0
            e = w[L.energy_index]
            return -self.displacement(g_final) / ca.sqrt(ca.sqrt(e * e + _ENERGY_FLOOR**2) * T)
        return ca.MX(0)

    def _objective(self, costs: tuple[ca.MX, ...], T: ca.MX, g_final: ca.MX, w: ca.MX) -> ca.MX:
        pb = self.problem
        energy_tau, effort_tau, null_tau = costs
        if pb.objective == "energy":
            return energy_tau / T + pb.regularization_weight * null_tau / T
        if pb.objective == "effort":
            return effort_tau / T
        if pb.objective == "time":
            return T
        return self._terminal(g_final, w, T)

    def _build(self) -> None:
        pb, L = self.problem, self.layout
        w = ca.MX.sym("w", L.n_x)
        p = ca.MX.sym("p", L.n_p)
        # ``nlp`` is the graph of the SX interval function, which CasADi can differentiate
        # and expand (the constant Jacobian of the linear constraints comes from it).
        # ``solver_nlp``, what nlpsol gets, is the same NLP evaluated through the compiled
        # functions when asked for; its derivatives are supplied separately (the planner).
        eqs, ineqs, lbg, ubg, costs, T, g_final = self._equations(self.interval_function, w, p)
        self.n_energy_rows = self._energy_row_weights().shape[0]
        linear = ineqs[:-1] if self.n_energy_rows else ineqs
        self.nlp = {"x": w, "p": p, "f": self._objective(costs, T, g_final, w), "g": ca.vertcat(*eqs, *ineqs)}
        self._linear_constraints = ca.Function("linear_constraints", [w, p], [ca.vertcat(*eqs[1:], *linear)])
        self._energy_row_function = ca.Function("energy_rows", [w, p], [ineqs[-1] if self.n_energy_rows else ca.MX(0, 1)])
        self.final_pose = ca.Function("final_pose", [w], [g_final])
        if self.compiled:
            eqs, ineqs, _, _, costs, T, g_final = self._equations(self.kernels.local(self.interval_function, True), w, p)
        self.nlp_g = ca.Function("constraints", [w, p], [ca.vertcat(*eqs, *ineqs)])
        self.nlp_f = ca.Function("objective", [w, p], [self._objective(costs, T, g_final, w)])
        self.solver_nlp: dict[str, ca.MX] | ca.Function = self.nlp
        if self.compiled:
            self.solver_nlp = ca.Function("nlp", [w, p], [self.nlp_f(w, p), self.nlp_g(w, p)], ["x", "p"], ["f", "g"])
        self.lbg = np.concatenate(lbg)
        self.ubg = np.concatenate(ubg)
        # per-cycle energy and effort of a solution (without the regularisation term)
        self.costs = ca.Function("costs", [w, p], [c / T for c in costs])
        lbx = np.full(L.n_x, -np.inf)
        ubx = np.full(L.n_x, np.inf)
        lbx[L.shape_slice] = np.tile(pb.lower, L.n_nodes)
        ubx[L.shape_slice] = np.tile(pb.upper, L.n_nodes)
        if pb.free_duration:
            lbx[L.duration_index], ubx[L.duration_index] = pb.duration
        if pb.free_start:
            lbx[L.start_slice], ubx[L.start_slice] = pb.lower, pb.upper
        if L.energy_index is not None:
            # e > 0 for any moving gait; a positive floor keeps sqrt(e T) real where IPOPT relaxes the bound
            lbx[L.energy_index] = _ENERGY_FLOOR
        self.lbx, self.ubx = lbx, ubx

    # ---------------------------------------------------------------- derivatives
    def _local_to_global(self) -> Callable[[np.ndarray, int], np.ndarray]:
        L = self.layout
        n, d = L.n, L.degree
        nS, nG = n * (d + 1), 3 * (d + 1)

        def to_global(i: np.ndarray, k: int) -> np.ndarray:
            i = np.asarray(i)
            return np.where(
                i < nS,
                k * nS + i,
                np.where(i < nS + nG, L.pose_slice.start + k * nG + (i - nS), L.velocity_slice.start + k * 3 * d + (i - nS - nG)),
            )

        return to_global

    def _mx_blocks(self, w: ca.MX) -> tuple[ca.MX, ca.MX, ca.MX]:
        L = self.layout
        return (
            ca.reshape(w[L.shape_slice], L.n, L.n_nodes),
            ca.reshape(w[L.pose_slice], 3, L.n_nodes),
            ca.reshape(w[L.velocity_slice], 3, L.intervals * L.degree),
        )

    def jacobian_function(self) -> ca.Function:
        """Constraint Jacobian: the mapped Jacobian of one interval's residuals stacked on the
        constant Jacobian of the linear constraints (continuity, periodicity, bounds, rates)."""
        L = self.layout
        N, d = L.intervals, L.degree
        local, rows, cols = self.kernels.residual_jacobian(self.compiled)
        to_global = self._local_to_global()
        m = 6 * d
        R = np.concatenate([rows + k * m for k in range(N)])
        C = np.concatenate([to_global(cols, k) for k in range(N)])
        sparsity, order = _ccs(R, C, m * N, L.n_x)
        w = ca.MX.sym("x", L.n_x)
        p = ca.MX.sym("p", L.n_p)
        blocks = local.map(N, *_PARALLEL)(*self._mx_blocks(w), self._H)
        J_res = ca.MX(sparsity, ca.vec(blocks)[order])
        wl, pl = ca.SX.sym("w", L.n_x), ca.SX.sym("p", L.n_p)
        lin = self._linear_constraints.expand()(wl, pl)
        J_lin = ca.Function("J", [wl, pl], [ca.jacobian(lin, wl)])(np.zeros(L.n_x), np.ones(L.n_p))  # constant
        jac = ca.vertcat(J_res, ca.MX(J_lin))
        if self.n_energy_rows:
            jac = ca.vertcat(jac, self._energy_rows_jacobian(w, p))
        return ca.Function("constraint_jacobian", [w, p], [self.nlp_g(w, p), jac], ["x", "p"], ["g", "jac_g_x"])

    def _energy_rows_jacobian(self, w: ca.MX, p: ca.MX) -> ca.MX:
        """Jacobian of the energy rows (:meth:`_energy_rows`) in ``w``.

        With T fixed, each row is ``sum_k c . costs_k / T`` (minus the lifted energy ``e``):
        its Jacobian is assembled from one interval's gradient of its weighted costs, mapped
        (compiled when asked for) and scattered, as the residuals' is. CasADi's reverse mode
        through the whole mesh's graph, used with a free T, cost 1.7 ms of the Jacobian's
        1.95 ms per evaluation (telescopic, N = 40, compiled), ~20% of an IPOPT iteration.
        """
        pb, L = self.problem, self.layout
        if pb.free_duration:  # T couples every interval: CasADi's reverse mode
            return ca.jacobian(self._energy_row_function(w, p), w)
        N = L.intervals
        local, entries = self.kernels.cost_jacobian(self.compiled)
        to_global = self._local_to_global()
        cols = np.concatenate([to_global(entries, k) for k in range(N)])  # every interval variable belongs to one interval
        sparsity, order = _ccs(np.zeros(cols.size, dtype=int), cols, 1, L.n_x)
        mapped, blocks_in = local.map(N, *_PARALLEL), self._mx_blocks(w)
        T = p[L.n_p - 1]
        rows = []
        for r, c in enumerate(self._energy_row_weights()):
            blocks = mapped(*blocks_in, self._H, ca.repmat(ca.DM(c) / T, 1, N))
            row = ca.MX(sparsity, ca.vec(blocks)[order])
            if r == 0 and L.energy_index is not None:  # ... - e
                row = row - ca.MX(ca.DM.triplet([0], [L.energy_index], [1.0], 1, L.n_x))
            rows.append(row)
        return ca.vertcat(*rows)

    def _cost_weights(self, T: ca.MX, lam_f: ca.MX | float = 1.0, lam_rows: ca.MX | None = None) -> ca.MX:
        """Weights of (energy, effort, null effort) per unit tau in the objective, times lam_f,
        plus those of the energy rows times their multipliers ``lam_rows``."""
        pb = self.problem
        scale = {"energy": (1, 0, pb.regularization_weight), "effort": (0, 1, 0)}.get(pb.objective, (0, 0, 0))
        weights = ca.vertcat(*[lam_f * c / T for c in scale])
        if lam_rows is not None and self.n_energy_rows:
            weights = weights + ca.mtimes(ca.DM(self._energy_row_weights()).T, lam_rows) / T
        return weights

    def _terminal_function(self) -> tuple[ca.MX, ca.MX, ca.MX]:
        """Symbols ``w``, ``p`` and the objective's terminal term in them (see :meth:`_terminal`)."""
        L = self.layout
        w = ca.MX.sym("x", L.n_x)
        p = ca.MX.sym("p", L.n_p)
        G = self._mx_blocks(w)[1]
        g_final = ca.mtimes(G[:, L.n_nodes - L.degree - 1 :], ca.DM(self.basis.D))
        return w, p, self._terminal(g_final, w, p[L.n_p - 1])

    def gradient_function(self) -> ca.Function | None:
        """Objective and its gradient, from one interval's weighted costs (None when T is free).

        The interval's gradient is the energy rows' one (:meth:`_energy_rows_jacobian`), with the
        objective's cost weights: its nonzeros, mapped and scattered into a column.
        """
        pb, L = self.problem, self.layout
        if pb.free_duration:
            return None
        N = L.intervals
        local, entries = self.kernels.cost_jacobian(self.compiled)
        to_global = self._local_to_global()
        # every interval variable belongs to one interval; the others (a free start shape, the
        # lifted energy) are structural zeros here, densified below, the terminal term's aside
        index = np.concatenate([to_global(entries, k) for k in range(N)])
        sparsity, order = _ccs(index, np.zeros(index.size, dtype=int), L.n_x, 1)
        w = ca.MX.sym("x", L.n_x)
        p = ca.MX.sym("p", L.n_p)
        blocks = local.map(N, *_PARALLEL)(*self._mx_blocks(w), self._H, ca.repmat(self._cost_weights(p[L.n_p - 1]), 1, N))
        grad = ca.MX(sparsity, ca.vec(blocks)[order])
        if not pb.needs_target:
            wt, pt, term = self._terminal_function()
            grad = grad + ca.Function("terminal_gradient", [wt, pt], [ca.gradient(term, wt)])(w, p)
        grad = ca.densify(grad)  # IPOPT takes the gradient's nonzeros as a dense vector
        return ca.Function("objective_gradient", [w, p], [self.nlp_f(w, p), grad], ["x", "p"], ["f", "grad_f_x"])

    def hessian_function(self) -> ca.Function | None:
        """Exact Hessian of the Lagrangian, assembled from one interval's (None when T is free).

        With a free duration the objective couples T with every interval; CasADi's
        automatic Hessian is used then.
        """
        pb, L = self.problem, self.layout
        if pb.free_duration:
            return None
        N, d = L.intervals, L.degree
        local, rows, cols = self.kernels.lagrangian_hessian(self.compiled)
        to_global = self._local_to_global()
        R = np.concatenate([to_global(rows, k) for k in range(N)])
        C = np.concatenate([to_global(cols, k) for k in range(N)])
        sparsity, order = _ccs(R, C, L.n_x, L.n_x)

        w = ca.MX.sym("x", L.n_x)
        p = ca.MX.sym("p", L.n_p)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.lbg.size)
        lam_rows = lam_g[self.lbg.size - self.n_energy_rows :] if self.n_energy_rows else None
        wts = self._cost_weights(p[L.n_p - 1], lam_f, lam_rows)
        lam_res = ca.reshape(lam_g[: 6 * d * N], 6 * d, N)
        blocks = local.map(N, *_PARALLEL)(*self._mx_blocks(w), self._H, lam_res, ca.repmat(wts, 1, N))
        nz = ca.vec(blocks)[order]
        Hg = ca.MX(sparsity, nz)
        if not pb.needs_target:  # the terminal term's Hessian: final pose and lifted energy only
            wt, pt, term = self._terminal_function()
            H_term = ca.Function("terminal_hessian", [wt, pt], [ca.triu(ca.hessian(term, wt)[0])])
            Hg = Hg + lam_f * H_term(w, p)
        return ca.Function("hessian_of_lagrangian", [w, p, lam_f, lam_g], [Hg], ["x", "p", "lam_f", "lam_g"], ["triu_hess"])

    # ---------------------------------------------------------------- packing
    def parameters(self, g_c: np.ndarray) -> np.ndarray:
        pb = self.problem
        parts = [np.asarray(g_c, float)]
        if not pb.free_start:
            parts.append(pb.start)
        if not pb.free_duration:
            parts.append([pb.duration])
        return np.concatenate(parts)

    def pack(self, shapes: np.ndarray, poses: np.ndarray | None, duration: float, start: np.ndarray) -> np.ndarray:
        """NLP vector from node arrays ``shapes`` (N, d+1, n) and ``poses`` (N, d+1, 3).

        The body velocities at the collocation points are filled in from the connection;
        ``poses=None`` fills in the poses that solve this mesh's pose collocation equations
        (:meth:`_collocated_poses`).
        """
        L = self.layout
        shapes = np.asarray(shapes, float).reshape(L.intervals, L.degree + 1, L.n)
        xi = self._body_velocities(shapes)
        if poses is None:
            poses = self._collocated_poses(xi)
        w = np.zeros(L.n_x)
        w[L.shape_slice] = shapes.reshape(L.n_nodes, L.n).ravel()
        w[L.pose_slice] = np.asarray(poses).reshape(L.n_nodes, 3).ravel()
        w[L.velocity_slice] = xi.ravel()
        if L.duration_index is not None:
            w[L.duration_index] = duration
        if L.start_slice is not None:
            w[L.start_slice] = start
        if L.energy_index is not None:  # the lifted energy: the guess's own (regularised) energy
            energy, _, null = (float(c) for c in self.costs(w, self.parameters(np.zeros(3))))
            w[L.energy_index] = max(energy + self.problem.regularization_weight * null, 1e-12)
        return w

    def _body_velocities(self, shapes: np.ndarray) -> np.ndarray:
        """Body velocities per unit tau, ``xi = A(s) ds/dtau``, at the collocation points: (N, d, 3)."""
        L = self.layout
        v = np.einsum("rj,krn->kjn", self.basis.C, shapes) / self.widths[:, None, None]  # ds/dtau at collocation points
        A = self.problem.swimmer.connections(shapes[:, 1:, :].reshape(-1, L.n))  # (N d, 3, n)
        return np.einsum("ckn,cn->ck", A, v.reshape(-1, L.n)).reshape(L.intervals, L.degree, 3)

    def _collocated_poses(self, xi: np.ndarray) -> np.ndarray:
        """Node poses (N, d+1, 3) from the identity that satisfy the pose rows exactly, for body velocities ``xi``.

        The rows ``G C_j = h R(theta_j) xi_j`` of one interval are linear in ``theta`` alone
        (``theta' = omega``), then linear in ``(x, y)`` once ``theta`` is known: two small solves
        per interval, each starting where the previous interval's polynomial ends. A gait
        sampled on a refined mesh keeps its shapes exactly (each new interval lies in an old
        one) but its interpolated poses leave residuals of the old, coarse mesh; these poses
        leave none, so the re-solve starts nearly feasible.
        """
        L, b = self.layout, self.basis
        C0, C1 = b.C[0, :], b.C[1:, :].T  # row j: the weights of node 0 and of nodes 1..d in G C_j
        poses = np.zeros((L.intervals, L.degree + 1, 3))
        start = np.zeros(3)
        for k, h in enumerate(self.widths):
            poses[k, 0] = start
            theta = np.linalg.solve(C1, h * xi[k, :, 2] - C0 * start[2])
            c, s = np.cos(theta), np.sin(theta)
            rates = np.stack([c * xi[k, :, 0] - s * xi[k, :, 1], s * xi[k, :, 0] + c * xi[k, :, 1]], axis=1)
            poses[k, 1:, :2] = np.linalg.solve(C1, h * rates - np.outer(C0, start[:2]))
            poses[k, 1:, 2] = theta
            start = b.D @ poses[k]
        return poses

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """Node arrays, duration and start shape of an NLP vector."""
        L, pb = self.layout, self.problem
        w = np.asarray(w, float).ravel()
        shapes = w[L.shape_slice].reshape(L.intervals, L.degree + 1, L.n)
        poses = w[L.pose_slice].reshape(L.intervals, L.degree + 1, 3)
        T = float(w[L.duration_index]) if L.duration_index is not None else float(pb.duration)
        s0 = w[L.start_slice].copy() if L.start_slice is not None else np.array(pb.start)
        return shapes, poses, T, s0

    @property
    def mesh(self) -> np.ndarray:
        """Interval boundaries in normalised time, N + 1 values from 0 to 1."""
        return np.concatenate([[0.0], np.cumsum(self.widths)[:-1], [1.0]])

    def node_times(self) -> np.ndarray:
        """Normalised times tau of the nodes, shape (N, d + 1)."""
        lo = self.mesh[:-1]
        return lo[:, None] + self.widths[:, None] * self.basis.tau[None, :]


def _ccs(rows: np.ndarray, cols: np.ndarray, n_rows: int, n_cols: int) -> tuple[ca.Sparsity, list[int]]:
    """CasADi sparsity of the nonzeros at (``rows``, ``cols``), and the permutation that puts
    values given in that order into its column-major (CCS) order."""
    order = np.lexsort((rows, cols))
    colind = np.searchsorted(cols[order], np.arange(n_cols + 1))
    return ca.Sparsity(n_rows, n_cols, colind.tolist(), rows[order].tolist()), order.tolist()
