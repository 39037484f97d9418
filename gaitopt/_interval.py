"""One collocation interval's equations and their derivatives, built once per problem.

The transcription (:mod:`gaitopt._transcription`) maps these SX functions over the N
intervals of a mesh. They depend on the problem and the polynomials (degree, scheme), not
on the mesh: the interval's width is an input. A planner transcribes one problem on several
meshes (its base mesh, half of it, the screen's coarse mesh, every refined mesh), so it builds
one :class:`IntervalKernels` and hands it to each: the symbolic derivatives, the C code that
names a compiled library and the library's loading are done once, not once per mesh
(measured, session 20: building the stretching swimmer's efficiency NLP, compiled, on a refined
mesh of 88 or 112 intervals took 0.10-0.13 s instead of 0.25-0.42 s).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property

import casadi as ca
import numpy as np

from . import se2
from ._collocation import Basis, basis
from ._compiled import compile_function
from .problem import PlanningProblem


class IntervalKernels:
    """The per-interval functions of a problem's transcription, shared by its meshes.

    Inputs of every function: the interval's node shapes ``S`` (n x d+1), node poses ``G``
    (3 x d+1), body velocities ``Xi`` at the collocation points (3 x d) and width ``h`` in
    normalised time, then (derivatives) multipliers or cost weights. Each derivative comes
    with the sparsity of its nonzeros in the interval's variables ``z = (vec S, vec G, vec Xi)``.

    Parameters
    ----------
    problem
        The planning problem (its swimmer, and its null directions for the null effort).
    degree
        Polynomial degree d of the collocation.
    scheme
        Collocation points, ``"legendre"`` or ``"radau"``.
    """

    def __init__(self, problem: PlanningProblem, degree: int, scheme: str) -> None:
        self.problem = problem
        self.degree, self.scheme = degree, scheme
        self.basis: Basis = basis(degree, scheme)
        self._compiled: dict[str, ca.Function] = {}  # by name: the libraries, loaded
        self._expressions: dict[str, tuple[list[ca.SX], list[ca.SX]]] = {}  # a derivative's inputs and outputs, by name
        self._sparsity: dict[str, tuple[np.ndarray, ...]] = {}  # (rows, cols) of its nonzeros, by name
        self._made: dict[str, ca.Function] = {}  # the functions made, by name and flag

    def matches(self, problem: PlanningProblem, degree: int, scheme: str) -> bool:
        """Whether these kernels are the ones of ``problem`` with these polynomials."""
        return problem is self.problem and degree == self.degree and scheme == self.scheme

    def local(self, function: ca.Function, compiled: bool) -> ca.Function:
        """``function`` as the NLP evaluates it: compiled when asked for (once per kernel)."""
        if not compiled:
            return function
        name = function.name()
        if name not in self._compiled:
            self._compiled[name] = compile_function(function)
        return self._compiled[name]

    def symbols(self) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
        """Fresh symbols ``S``, ``G``, ``Xi``, ``h`` and ``z = (vec S, vec G, vec Xi)``."""
        n, d = self.problem.swimmer.n_shape, self.degree
        S = ca.SX.sym("S", n, d + 1)
        G = ca.SX.sym("G", 3, d + 1)
        Xi = ca.SX.sym("Xi", 3, d)
        return S, G, Xi, ca.SX.sym("h"), ca.vertcat(ca.vec(S), ca.vec(G), ca.vec(Xi))

    @cached_property
    def function(self) -> ca.Function:
        """The interval's equations: collocation residuals (pose rows, then RFT force balances),
        end shape and pose, energy, effort and null effort, Bernstein coefficients of ``s`` and of ``ds/dtau``."""
        sw, b, pb = self.problem.swimmer, self.basis, self.problem
        S, G, Xi, h, _ = self.symbols()
        residuals, balances, energy, effort, null_effort = [], [], 0, 0, 0
        P = pb.null_directions
        for j in range(self.degree):
            v = ca.mtimes(S, b.C[:, j]) / h  # ds/dtau at collocation point j
            dG = ca.mtimes(G, b.C[:, j]) / h
            sj, gj, xi = S[:, j + 1], G[:, j + 1], Xi[:, j]
            force, power = sw.force_power_function(sj, xi, v)
            balances.append(force)
            residuals.append(dG - se2.body_to_lab(gj[2], xi))
            energy += b.B[j] * h * power
            effort += b.B[j] * h * ca.sumsqr(v)
            if P.shape[1]:
                null_effort += b.B[j] * h * ca.sumsqr(ca.mtimes(P.T, v))
        outputs = [
            ca.vertcat(*residuals, *balances),
            ca.mtimes(S, b.D),
            ca.mtimes(G, b.D),
            energy,
            effort,
            null_effort,
            ca.vec(ca.mtimes(S, b.bernstein[:, 1:-1])),  # interior Bernstein coefficients of s (the end ones are node values)
            ca.vec(ca.mtimes(S, b.bernstein_rate) / h),  # n x d Bernstein coefficients of ds/dtau
        ]
        return ca.Function(
            "interval", [S, G, Xi, h], outputs, ["S", "G", "Xi", "h"],
            ["residual", "s_end", "g_end", "energy", "effort", "null_effort", "bern", "rate"],
        )

    @staticmethod
    def _weighted(outputs: list[ca.SX], weights: ca.SX) -> ca.SX:
        """``weights . (energy, effort, null effort)`` from the interval function's outputs."""
        _, _, _, energy, effort, null_effort, _, _ = outputs
        return weights[0] * energy + weights[1] * effort + weights[2] * null_effort

    def _function(self, name: str, compiled: bool, build: Callable[[], tuple[list[ca.SX], list[ca.SX]]]) -> ca.Function:
        """The derivative function ``name`` from its inputs and outputs (``build``, run once),
        compiled when asked for; made once per flag.

        The derivative functions are built with common-subexpression elimination only when
        compiled: it shortens the C code, but in the virtual machine it costs more at build
        time (~0.1 s) than it saves in a solve.
        """
        key = f"{name}/{'compiled' if compiled else 'sx'}"
        if key not in self._made:
            if name not in self._expressions:
                self._expressions[name] = build()
            inputs, outputs = self._expressions[name]
            self._made[key] = self.local(ca.Function(name, inputs, outputs, {"cse": compiled}), compiled)
        return self._made[key]

    def residual_jacobian(self, compiled: bool) -> tuple[ca.Function, np.ndarray, np.ndarray]:
        """The residuals' Jacobian in ``z``: its nonzeros (inputs ``S, G, Xi, h``), their rows and columns."""
        f = self._function("interval_jacobian", compiled, self._residual_jacobian)
        return f, *self._sparsity["interval_jacobian"]

    def _residual_jacobian(self) -> tuple[list[ca.SX], list[ca.SX]]:
        S, G, Xi, h, z = self.symbols()
        J = ca.jacobian(self.function(S, G, Xi, h)[0], z)
        self._sparsity["interval_jacobian"] = tuple(_read_only(a) for a in J.sparsity().get_triplet())
        return [S, G, Xi, h], [ca.vertcat(*J.nonzeros())]

    def cost_jacobian(self, compiled: bool) -> tuple[ca.Function, np.ndarray]:
        """The weighted costs' gradient in ``z`` as a sparse row: its nonzeros (inputs ``S, G, Xi, h, weights``) and their columns
        (the objective's gradient and the energy rows' Jacobian, with their own weights)."""
        f = self._function("interval_cost_jacobian", compiled, self._cost_jacobian)
        return f, self._sparsity["interval_cost_jacobian"][1]

    def _cost_jacobian(self) -> tuple[list[ca.SX], list[ca.SX]]:
        S, G, Xi, h, z = self.symbols()
        weights = ca.SX.sym("weights", 3)
        grad = ca.jacobian(self._weighted(self.function(S, G, Xi, h), weights), z)  # 1 x nz, sparse
        self._sparsity["interval_cost_jacobian"] = tuple(_read_only(a) for a in grad.sparsity().get_triplet())
        return [S, G, Xi, h, weights], [ca.vertcat(*grad.nonzeros())]

    def lagrangian_hessian(self, compiled: bool) -> tuple[ca.Function, np.ndarray, np.ndarray]:
        """The upper triangle of the Hessian in ``z`` of ``lam . residuals + weights . costs``:
        its nonzeros (inputs ``S, G, Xi, h, lam, weights``), their rows and columns."""
        f = self._function("interval_hessian", compiled, self._lagrangian_hessian)
        return f, *self._sparsity["interval_hessian"]

    def _lagrangian_hessian(self) -> tuple[list[ca.SX], list[ca.SX]]:
        S, G, Xi, h, z = self.symbols()
        lam = ca.SX.sym("lam", 6 * self.degree)
        weights = ca.SX.sym("weights", 3)  # multipliers of energy, effort, null effort
        outputs = self.function(S, G, Xi, h)
        lag = ca.dot(lam, outputs[0]) + self._weighted(outputs, weights)
        H = ca.triu(ca.hessian(lag, z)[0])
        self._sparsity["interval_hessian"] = tuple(_read_only(a) for a in H.sparsity().get_triplet())
        return [S, G, Xi, h, lam, weights], [ca.vertcat(*H.nonzeros())]


def _read_only(values: object) -> np.ndarray:
    """An index array that the meshes sharing it cannot change."""
    out = np.array(values)
    out.flags.writeable = False
    return out
