"""Independent verification of a gait: re-integrate its dense controls with CVODES.

The shape rate ``u(t)`` is the derivative of the gait's shape polynomials. Starting from
``s(0)`` and ``g = e``, the state ``(s, g)`` and the energy are integrated over all K
cycles with an adaptive integrator (CVODES, Adams, tight tolerances), which shares nothing with the
collocation equations but the model's connection and metric. Reported: the pose error
against the target, the loop closure ``|s(KT) - s(0)|`` (for a free stroke, the distance
from the shape it must end at, 0 for a free end), the recomputed energy, and
the distance from the collocation's own cycle displacement, and how far the shape
polynomials leave the model's shape bounds.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from . import _interrupt as interrupt
from ._capture import captured
from .body import Swimmer, check_positive
from ._collocation import basis
from .errors import InputError
from .flow import Flow, FlowComparison, parse_flow, stokes_verification
from .gait import Gait, Verification
from .options import DEFAULT_ENERGY_TOLERANCE, DEFAULT_TOLERANCE
from ._simulate import DEFAULT_ATOL, DEFAULT_RTOL, INTEGRATOR_LABEL, check_tolerance, integrator, rhs


_BOUND_SAMPLES = 33  # points per interval, its ends included, at which the shapes are checked against the bounds


def _interval_integrator(sw: Swimmer, degree: int, scheme: str, rtol: float, atol: float, at: tuple[float, ...] = (1.0,)) -> ca.Function:
    """Integrator over one interval in local time x in [0, 1]; parameters = the shape node values.

    The state is reported at the local times ``at`` (the interval's end by default).
    """

    def build() -> ca.Function:
        n = sw.n_shape
        b = basis(degree, scheme)
        x = ca.SX.sym("x")
        state = ca.SX.sym("state", n + 3)
        nodes = ca.SX.sym("nodes", n, degree + 1)
        dl = b.symbolic_derivatives(x)
        v = sum(nodes[:, r] * dl[r] for r in range(degree + 1))  # ds/dx, a polynomial in x
        f, power = rhs(sw, state, v)
        dae = {"x": state, "t": x, "p": ca.vec(nodes), "ode": f, "quad": power}
        return integrator("verify", dae, 0.0, list(at) if len(at) > 1 else at[0], rtol, atol)

    return sw.cached(("verify", degree, scheme, rtol, atol, at), build)


def verify(
    gait: Gait,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    tolerance: float = DEFAULT_TOLERANCE,
    energy_tolerance: float = DEFAULT_ENERGY_TOLERANCE,
    flow: Flow | str = Flow.RFT,
    radius: float | None = None,
) -> Verification | FlowComparison:
    """Re-integrate ``gait`` independently of the optimiser and report its errors.

    An integration that fails (a garbage iterate, e.g. shapes far outside the bounds)
    gives a failed Verification with non-finite errors, not an exception.

    Parameters
    ----------
    gait
        Any Gait, also one loaded from a file.
    rtol, atol
        Tolerances of the CVODES integrator (``flow="rft"``).
    tolerance
        Largest accepted pose error, loop closure and collocation disagreement (``flow="rft"``).
    energy_tolerance
        Largest accepted relative difference between the stored and the recomputed energy (``flow="rft"``).
    flow
        ``"rft"`` (default): re-integrate the planner's own RFT model, returns a
        :class:`Verification`. ``"stokes"``: re-simulate the gait in 3-D Stokes flow with
        regularized Stokeslets and compare with RFT, returns a
        :class:`~gaitopt.flow.FlowComparison` (:func:`gaitopt.flow.stokes_verification`).
    radius
        Filament radius for ``flow="stokes"`` (required there, rejected otherwise).

    Raises
    ------
    InputError
        ``gait`` is not a Gait, ``rtol`` or ``atol`` is not in (0, 1), a tolerance is not a positive finite number, or ``radius``
        is missing for (or given without) ``flow="stokes"``.
    """
    if not isinstance(gait, Gait):
        raise InputError(f"verify needs a Gait, got {type(gait).__name__}")
    rtol, atol = check_tolerance("rtol", rtol), check_tolerance("atol", atol)
    tolerance, energy_tolerance = check_positive("tolerance", tolerance), check_positive("energy_tolerance", energy_tolerance)
    kind = parse_flow(flow)
    if kind is Flow.STOKES:
        if radius is None:
            raise InputError("flow='stokes' needs the filament radius: pass radius=... (model length units)")
        return stokes_verification(gait, radius=radius)
    if radius is not None:
        raise InputError(f"radius={radius!r} applies only to flow='stokes', not to flow={kind.value!r}")
    return verify_polynomials(
        gait.swimmer, gait.node_shapes, gait.node_poses, gait.mesh, gait.degree, gait.scheme, gait.duration, gait.cycles,
        gait.target, gait.energy, rtol=rtol, atol=atol, tolerance=tolerance, energy_tolerance=energy_tolerance,
        periodic=gait.periodic, end_shape=gait.end_shape,
    )


ENERGY_RESOLUTION = 1e-12  # energies this far below the model's scale (energy_resolution) are rounding noise


def cvodes_complaint(exc: RuntimeError) -> str:
    """The last line of the error CasADi raises when CVODES gives up (at most 200 characters).

    Parameters
    ----------
    exc
        The error.
    """
    lines = str(exc).strip().splitlines()
    return lines[-1][:200] if lines else "RuntimeError"


def energy_resolution(swimmer: Swimmer, duration: float, cycles: int) -> float:
    """The energy below which two energies of ``cycles`` cycles are taken as equal: :data:`ENERGY_RESOLUTION`
    times ``K lambda_max(M(s*)) |upper - lower|^2 / T``, the dissipation of sweeping every shape variable
    across its whole range in one cycle at the model's largest dissipation (it scales with the drag
    coefficients and the size of the model, as every energy does).

    Parameters
    ----------
    swimmer
        The model (its metric at the reference shape ``s*`` and its bounds).
    duration, cycles
        Cycle duration T and number of cycles K.
    """
    M = swimmer.metric(swimmer.reference_shape)
    span = np.asarray(swimmer.upper) - np.asarray(swimmer.lower)
    return ENERGY_RESOLUTION * cycles * float(np.linalg.eigvalsh(0.5 * (M + M.T)).max()) * float(span @ span) / duration


def verify_polynomials(
    swimmer: Swimmer,
    node_shapes: np.ndarray,
    node_poses: np.ndarray,
    mesh: np.ndarray,
    degree: int,
    scheme: str,
    duration: float,
    cycles: int,
    target: np.ndarray,
    energy: float,
    *,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    tolerance: float = DEFAULT_TOLERANCE,
    energy_tolerance: float = DEFAULT_ENERGY_TOLERANCE,
    periodic: bool = True,
    end_shape: np.ndarray | None = None,
) -> Verification:
    """:func:`verify` of a gait given by its collocation polynomials (the planner's candidates).

    Parameters
    ----------
    swimmer
        The model.
    node_shapes, node_poses
        Node values of one cycle, ``(N, d+1, n)`` and ``(N, d+1, 3)``.
    mesh
        The N + 1 interval boundaries in normalised time.
    degree, scheme
        The collocation polynomials' degree and points.
    duration, cycles
        Cycle duration T and number of cycles K.
    target
        The target pose after K cycles.
    energy
        The collocation energy over K cycles, compared with the recomputed one.
    rtol, atol
        Tolerances of the CVODES integrator.
    tolerance
        Largest accepted pose error, loop closure and collocation disagreement.
    energy_tolerance
        Largest accepted relative difference between ``energy`` and the recomputed one.
    periodic, end_shape
        A free stroke (``periodic=False``) is checked against ``end_shape`` instead of its
        start shape (``None``: a free end, nothing to check).
    """
    sw = swimmer
    N = node_shapes.shape[0]
    F = _interval_integrator(sw, degree, scheme, rtol, atol).mapaccum(N)
    P = np.stack([node_shapes[k].T.ravel(order="F") for k in range(N)], axis=1)  # vec(nodes) per interval
    state = np.concatenate([node_shapes[0, 0], np.zeros(3)])
    integrated_energy = 0.0
    first_cycle_end = None
    h_T = np.diff(mesh) * duration  # interval durations
    label = f"{INTEGRATOR_LABEL}, rtol={rtol:g}, atol={atol:g}"
    try:
        with captured():  # CasADi prints the integrator's complaints; the result reports them
            for c in range(cycles):
                out = interrupt.call(F, x0=state, p=P)  # Ctrl-C is a KeyboardInterrupt, not a failed integration
                xf = np.asarray(out["xf"])
                state = xf[:, -1]
                integrated_energy += float(np.sum(np.asarray(out["qf"]).ravel() / h_T))  # int (ds/dx)^T M (ds/dx) dx / (h T) per interval
                if c == 0:
                    first_cycle_end = state[sw.n_shape :].copy()
    except RuntimeError as exc:  # CVODES gave up (issue 16: a garbage iterate is a failed verification)
        nan = float("nan")
        return Verification(
            pose_error=(nan, nan, nan), pose_error_norm=nan, loop_closure=nan, energy=nan, energy_error=nan,
            collocation_error=nan, integrator=f"{label}; integration failed: {cvodes_complaint(exc)}",
            rtol=float(rtol), atol=float(atol), tolerance=float(tolerance), passed=False, energy_tolerance=float(energy_tolerance),
        )
    n = sw.n_shape
    err = state[n:] - target
    end = node_shapes[0, 0] if periodic else end_shape
    closure = 0.0 if end is None else float(np.linalg.norm(state[:n] - end))
    collocation_end = node_poses[-1].T @ basis(degree, scheme).D  # g(T) of the collocation polynomials
    coll = float(np.linalg.norm(first_cycle_end - collocation_end))
    # relative to the energy, or, where the gait dissipates (nearly) nothing, to the model's energy scale
    e_err = abs(integrated_energy - energy) / max(abs(energy), energy_resolution(sw, duration, cycles) / energy_tolerance, 1e-300)
    # the shape polynomials against the model's bounds, not through the NLP's bound rows (a
    # free stroke's end was once left unbounded)
    dense = np.einsum("mj,kjn->kmn", basis(degree, scheme).values(np.linspace(0.0, 1.0, _BOUND_SAMPLES)), node_shapes)
    outside = float(max(np.max(np.asarray(sw.lower) - dense, initial=0.0), np.max(dense - np.asarray(sw.upper), initial=0.0)))
    record = Verification(
        pose_error=tuple(float(e) for e in err),
        pose_error_norm=float(np.linalg.norm(err)),
        loop_closure=closure,
        energy=float(integrated_energy),
        energy_error=float(e_err),
        collocation_error=coll,
        integrator=label,
        rtol=float(rtol),
        atol=float(atol),
        tolerance=float(tolerance),
        passed=False,
        energy_tolerance=float(energy_tolerance),
        bound_violation=outside,
    )
    return replace(record, passed=not record.exceeded())


def interval_defects(gait: Gait, *, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL) -> np.ndarray:
    """Local error of each interval of one cycle (length N), for mesh refinement.

    Each interval is integrated from its own collocation start state ``(s, g)``, and the
    result is compared with the collocation state at its end (the next interval's start;
    ``(s0, g_c)`` for the last one, ``(s(T), g_c)`` for a free stroke): the error made in
    that interval alone.

    Parameters
    ----------
    gait
        The gait.
    rtol, atol
        Tolerances of the CVODES integrator.
    """
    N = gait.intervals
    F = _interval_integrator(gait.swimmer, gait.degree, gait.scheme, rtol, atol).map(N)
    P = np.stack([gait.node_shapes[k].T.ravel(order="F") for k in range(N)], axis=1)
    starts = np.hstack([gait.node_shapes[:, 0, :], gait.node_poses[:, 0, :]]).T  # (n + 3, N)
    s_end = gait.node_shapes[0, 0] if gait.periodic else gait.node_shapes[-1].T @ basis(gait.degree, gait.scheme).D
    ends = np.hstack([starts[:, 1:], np.concatenate([s_end, gait.cycle_displacement])[:, None]])
    xf = np.asarray(interrupt.call(F, x0=starts, p=P)["xf"])
    return np.linalg.norm(xf - ends, axis=0)
