"""Forward simulation of a swimmer for given shape controls, with CasADi's CVODES.

The state is ``(s, x, y, theta)`` and the energy is a quadrature::

    s_dot = u,   g_dot = g A(s) u   (lab frame: (R(theta) (vx, vy), omega)),   E_dot = u^T M(s) u.

This module is independent of the planner's collocation equations, so it can check them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import casadi as ca
import numpy as np

from . import se2
from .body import Swimmer, check_positive
from .errors import InputError

INTEGRATOR = "cvodes"
# The kinematic ODE g' = g A(s) u is not stiff: Adams steps with fixed-point corrector
# iterations need no Jacobians and are ~3x cheaper than BDF/Newton at the same accuracy.
INTEGRATOR_OPTIONS = {"linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"}
INTEGRATOR_LABEL = "cvodes (CasADi, Adams)"
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12


def check_tolerance(name: str, value: Any) -> float:
    """An integrator tolerance (``rtol``, ``atol``) as a float in (0, 1), or :class:`InputError`.

    Parameters
    ----------
    name
        How the value is named in the error message.
    value
        The value to check.
    """
    v = check_positive(name, value)
    if v >= 1:
        raise InputError(f"{name} must be in (0, 1), got {value!r}")
    return v


def integrator(name: str, dae: dict[str, Any], t0: float, tf: Any, rtol: float, atol: float) -> ca.Function:
    """The CVODES integrator of every simulation in gaitopt (Adams, functional iteration).

    Parameters
    ----------
    name
        CasADi name of the function.
    dae
        CasADi DAE dictionary (``x``, ``p``, ``t``, ``ode``, ``quad``).
    t0, tf
        Initial time, and the output time or times.
    rtol, atol
        Relative and absolute tolerances, each in (0, 1) (:func:`check_tolerance`).
    """
    rtol, atol = check_tolerance("rtol", rtol), check_tolerance("atol", atol)  # CVODES' own errors name neither
    return ca.integrator(name, INTEGRATOR, dae, t0, tf, {"abstol": atol, "reltol": rtol, **INTEGRATOR_OPTIONS})


def rhs(swimmer: Swimmer, state: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX]:
    """ODE right-hand side and power for state ``(s, x, y, theta)`` and shape rate ``u``."""
    n = swimmer.n_shape
    s = state[:n]
    A = ca.substitute(swimmer.connection_expression, swimmer.shape_symbol, s)
    M = ca.substitute(swimmer.metric_expression, swimmer.shape_symbol, s)
    pose_rate = se2.body_to_lab(state[n + 2], ca.mtimes(A, u))
    return ca.vertcat(u, pose_rate), ca.mtimes([u.T, M, u])


@dataclass(frozen=True)
class Trajectory:
    """A simulated motion, sampled at ``len(times)`` instants.

    Attributes
    ----------
    times
        The instants ``t``.
    shapes
        Shapes ``s(t)`` (len x n).
    poses
        Lab-frame poses ``g(t) = (x, y, theta)`` (len x 3).
    energy
        Dissipated energy ``E(t) = int_0^t u^T M(s) u dt`` (len,).
    """

    times: np.ndarray
    shapes: np.ndarray
    poses: np.ndarray
    energy: np.ndarray


def _initial_state(swimmer: Swimmer, shape0: Any, pose0: Any) -> np.ndarray:
    s0 = swimmer.reference_shape if shape0 is None else swimmer.validate_shape(shape0, check_bounds=False, name="shape0")
    g0 = np.asarray(pose0, dtype=float).reshape(-1)
    if g0.shape != (3,) or not np.all(np.isfinite(g0)):
        raise InputError(f"pose0 must be 3 finite numbers, got {pose0!r}")
    return np.concatenate([s0, g0])


def _piece_integrator(swimmer: Swimmer, rtol: float, atol: float) -> ca.Function:
    def build() -> ca.Function:
        n = swimmer.n_shape
        x = ca.SX.sym("x", n + 3)
        u = ca.SX.sym("u", n)
        dur = ca.SX.sym("duration")
        f, power = rhs(swimmer, x, u)
        dae = {"x": x, "p": ca.vertcat(u, dur), "ode": dur * f, "quad": dur * power}
        return integrator("piece", dae, 0.0, 1.0, rtol, atol)

    return swimmer.cached(("piece_integrator", rtol, atol), build)


def simulate_piecewise(
    swimmer: Swimmer,
    pieces: Sequence[tuple[float, Sequence[float]]],
    *,
    shape0: Any = None,
    pose0: Sequence[float] = (0.0, 0.0, 0.0),
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Trajectory:
    """Simulate piecewise-constant shape rates: ``pieces = [(duration, u), ...]``.

    Returns the states at the start and at the end of every piece.

    Parameters
    ----------
    swimmer
        The model.
    pieces
        ``(duration, u)`` pairs: constant shape rate ``u`` (n entries) for ``duration >= 0``.
    shape0
        Initial shape ``s(0)``; the reference shape when ``None`` (bounds not checked).
    pose0
        Initial pose ``g(0) = (x, y, theta)``.
    rtol, atol
        Relative and absolute tolerances of CVODES.
    """
    F = _piece_integrator(swimmer, rtol, atol)
    x = _initial_state(swimmer, shape0, pose0)
    times, states, energy = [0.0], [x], [0.0]
    for dur, u in pieces:
        u = np.asarray(u, dtype=float).reshape(-1)
        if u.shape != (swimmer.n_shape,) or not np.isfinite(dur) or dur < 0:
            raise InputError(f"a piece is (duration >= 0, u with {swimmer.n_shape} entries), got ({dur!r}, {u!r})")
        out = F(x0=x, p=np.concatenate([u, [dur]]))
        x = np.asarray(out["xf"]).reshape(-1)
        times.append(times[-1] + float(dur))
        states.append(x)
        energy.append(energy[-1] + float(out["qf"]))
    X = np.array(states)
    n = swimmer.n_shape
    return Trajectory(np.array(times), X[:, :n], X[:, n:], np.array(energy))


def simulate(
    swimmer: Swimmer,
    control: Callable[[ca.SX], Any],
    times: Sequence[float],
    *,
    shape0: Any = None,
    pose0: Sequence[float] = (0.0, 0.0, 0.0),
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Trajectory:
    """Simulate shape rates ``u = control(t)`` given as a symbolic function of time.

    ``control`` receives a CasADi SX time symbol and returns the n-vector ``u(t)``
    (e.g. ``lambda t: ca.vertcat(0.1 * ca.cos(t), 0.1 * ca.sin(t), 0)``). The states are
    reported at ``times`` (increasing, starting at the initial time).

    Parameters
    ----------
    swimmer
        The model.
    control
        ``u(t)``: a function of a CasADi SX time symbol returning n SX entries.
    times
        Output instants, at least two, increasing; the first is the initial time.
    shape0, pose0, rtol, atol
        Initial shape and pose, and tolerances, as in :func:`simulate_piecewise`.
    """
    grid = np.asarray(times, dtype=float).reshape(-1)
    if grid.size < 2 or np.any(np.diff(grid) <= 0) or not np.all(np.isfinite(grid)):
        raise InputError("times must be at least two increasing finite numbers")
    n = swimmer.n_shape
    x = ca.SX.sym("x", n + 3)
    t = ca.SX.sym("t")
    u = ca.vertcat(control(t))
    if u.shape != (n, 1):
        raise InputError(f"control(t) must return {n} entries, got shape {u.shape}")
    f, power = rhs(swimmer, x, u)
    dae = {"x": x, "t": t, "ode": f, "quad": power}
    F = integrator("sim", dae, float(grid[0]), grid[1:], rtol, atol)
    x0 = _initial_state(swimmer, shape0, pose0)
    out = F(x0=x0)
    X = np.vstack([x0, np.asarray(out["xf"]).T])
    q = np.concatenate([[0.0], np.asarray(out["qf"]).reshape(-1)])
    return Trajectory(grid.copy(), X[:, :n], X[:, n:], q)
