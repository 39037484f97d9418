"""The hand-assembled derivatives of the NLP agree with CasADi's automatic differentiation."""

import casadi as ca
import numpy as np
import pytest

from gaitopt import models
from gaitopt.problem import make_problem
from gaitopt._transcription import Transcription

CASES = [
    ("stretching", {}),
    ("stretching", {"start": "free"}),
    ("growing", {}),  # null-effort regularisation and rate bounds
    ("purcell", {"objective": "effort", "start": "free"}),
    ("sliding", {"mesh": (0.0, 0.1, 0.15, 0.4, 0.7, 0.9, 1.0)}),  # unequal intervals, rate bounds
    ("purcell", {"objective": "efficiency", "direction": (1.0, 0.0, 0.0)}),  # the lifted energy
]


def _scale(a):
    return 1e-10 * max(1.0, np.abs(a).max())


@pytest.mark.parametrize("name, options", CASES, ids=lambda v: v if isinstance(v, str) else ",".join(v) or "uniform")
def test_gradient_jacobian_and_hessian_match_automatic_differentiation(name, options):
    sw = models.create(name)
    options = dict(options)
    mesh = options.pop("mesh", None)
    tr = Transcription(make_problem(sw, **options), 6, 3, "legendre", mesh=mesh)
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, tr.layout.n_x)
    assert_derivatives_match(tr, x, tr.parameters(np.array([0.02, -0.01, 0.05])), rng.normal(size=tr.lbg.size))


def assert_derivatives_match(tr, x, p, lam_g):
    """The transcription's gradient, Jacobian and Hessian functions against CasADi's AD at (x, p, lam_g)."""
    w, pp, f, g = tr.nlp["x"], tr.nlp["p"], tr.nlp["f"], tr.nlp["g"]
    lam = ca.MX.sym("lam", tr.lbg.size)
    auto = ca.Function("auto", [w, pp, lam], [ca.gradient(f, w), ca.jacobian(g, w), ca.triu(ca.hessian(f + ca.dot(lam, g), w)[0])])
    grad_ref, jac_ref, hess_ref = (np.asarray(ca.densify(v)) for v in auto(x, p, lam_g))
    gradient = tr.gradient_function()
    assert gradient.sparsity_out(1).is_dense()  # IPOPT reads the nonzeros as the dense gradient
    f_val, grad = gradient(x, p)
    assert float(f_val) == pytest.approx(float(ca.Function("f", [w, pp], [f])(x, p)), rel=1e-12)
    np.testing.assert_allclose(np.asarray(grad).ravel(), grad_ref.ravel(), atol=_scale(grad_ref))
    g_val, jac = tr.jacobian_function()(x, p)
    np.testing.assert_allclose(np.asarray(g_val).ravel(), np.asarray(ca.Function("g", [w, pp], [g])(x, p)).ravel(), atol=1e-12)
    np.testing.assert_allclose(np.asarray(ca.densify(jac)), jac_ref, atol=_scale(jac_ref))
    hess = tr.hessian_function()(x, p, 1.0, lam_g)
    np.testing.assert_allclose(np.asarray(ca.densify(hess)), hess_ref, atol=_scale(hess_ref))


def test_solved_poses_satisfy_the_pose_rows_of_a_refined_mesh(gaits):
    """A gait resampled on a refined mesh keeps its shapes exactly; ``pack(shapes, None, ...)``
    solves the pose rows there, where the coarse gait's interpolated poses leave residuals."""
    gait = gaits("stretching")
    coarse = np.asarray(gait.mesh)
    fine = np.sort(np.concatenate([coarse, [0.5 * (coarse[3] + coarse[4]), 0.3 * coarse[9] + 0.7 * coarse[10]]]))
    tr = Transcription(make_problem(gait.swimmer), fine.size - 1, gait.degree, gait.scheme, mesh=fine)
    tau = tr.node_times()
    shapes, _, poses = gait.sample(tau.ravel() * gait.duration)
    shapes = shapes.reshape(*tau.shape, -1)
    p = tr.parameters(gait.cycle_displacement)
    equalities = np.flatnonzero(tr.lbg == tr.ubg)
    target_rows, other_rows = equalities[-3:], equalities[:-3]

    def rows(x):
        return np.asarray(tr.jacobian_function()(x, p)[0]).ravel()

    interpolated = rows(tr.pack(shapes, poses.reshape(*tau.shape, 3), gait.duration, gait.start_shape))
    solved = rows(tr.pack(shapes, None, gait.duration, gait.start_shape))
    assert np.max(np.abs(solved[other_rows])) < 1e-12  # every collocation, continuity and start row
    assert np.max(np.abs(interpolated[other_rows])) > 1e3 * max(np.max(np.abs(solved[other_rows])), 1e-15)
    # the solved poses reach the gait's own pose to within its verified accuracy
    assert np.max(np.abs(solved[target_rows])) < 10 * gait.verification.tolerance


def test_efficiency_objective_is_finite_where_ipopt_relaxes_the_energy_floor():
    """IPOPT relaxes the bound ``e >= 1e-10`` by about 1e-8: at ``e`` just below 0 the NLP's
    objective and gradient stay finite (``1/sqrt(e T)`` would be NaN), and at a real energy
    it is ``-d / sqrt(e T)`` itself."""
    sw = models.create("purcell")
    tr = Transcription(make_problem(sw, objective="efficiency", direction=(1.0, 0.0, 0.0)), 6, 3, "legendre")
    w, p = tr.nlp["x"], tr.nlp["p"]
    f = ca.Function("f", [w, p], [tr.nlp["f"], ca.gradient(tr.nlp["f"], w)])
    x = np.random.default_rng(2).uniform(-1, 1, tr.layout.n_x)
    params = tr.parameters(np.zeros(3))
    _, _, T, _ = tr.unpack(x)
    d = float(np.asarray(tr.final_pose(x)).ravel()[0])
    gradient, hessian = tr.gradient_function(), tr.hessian_function()  # what IPOPT evaluates
    lam_g = np.random.default_rng(3).normal(size=tr.lbg.size)
    for e in (-1e-8, 0.0, 1e-12):
        x[tr.layout.energy_index] = e
        value, grad = (np.asarray(v, float) for v in f(x, params))
        assert np.isfinite(value).all() and np.isfinite(grad).all(), e
        assert all(np.isfinite(np.asarray(v, float)).all() for v in gradient(x, params)), e
        assert np.isfinite(np.asarray(ca.densify(hessian(x, params, 1.0, lam_g)), float)).all(), e
    x[tr.layout.energy_index] = 2.5
    value, _ = f(x, params)
    assert float(value) == pytest.approx(-d / np.sqrt(2.5 * T), rel=1e-12)


def test_one_problems_meshes_share_its_interval_kernels_with_the_same_derivatives():
    """A planner's stages (base, half, refined meshes) share one ``IntervalKernels``: a
    transcription on another mesh built from them has the derivatives of one built afresh,
    and they match automatic differentiation; kernels of another problem or of other
    polynomials are refused."""
    from gaitopt import Planner
    from gaitopt._interval import IntervalKernels
    from gaitopt.errors import InputError

    planner = Planner(models.stretching(), objective="efficiency", direction=(1.0, 0.0, 0.0), transverse="zero", compile=False)
    half = planner._half_stage()
    assert half.transcription.kernels is planner.transcription.kernels
    pb = planner.problem
    kernels = planner.transcription.kernels
    mesh = np.array([0.0, 0.1, 0.3, 0.35, 0.6, 1.0])
    shared = Transcription(pb, 5, 3, "legendre", mesh=mesh, kernels=kernels)
    fresh = Transcription(pb, 5, 3, "legendre", mesh=mesh)
    rng = np.random.default_rng(4)
    x, p, lam = rng.uniform(-1, 1, shared.layout.n_x), shared.parameters(np.zeros(3)), rng.normal(size=shared.lbg.size)
    for a, b in ((shared.gradient_function(), fresh.gradient_function()), (shared.jacobian_function(), fresh.jacobian_function())):
        for u, v in zip(a(x, p), b(x, p)):
            np.testing.assert_array_equal(np.asarray(ca.densify(u)), np.asarray(ca.densify(v)))
    np.testing.assert_array_equal(
        np.asarray(ca.densify(shared.hessian_function()(x, p, 1.0, lam))), np.asarray(ca.densify(fresh.hessian_function()(x, p, 1.0, lam)))
    )
    assert_derivatives_match(shared, x, p, lam)
    other = make_problem(models.stretching(), objective="efficiency", direction=(1.0, 0.0, 0.0))
    with pytest.raises(InputError, match="another problem"):
        Transcription(other, 5, 3, "legendre", kernels=kernels)
    with pytest.raises(InputError, match="degree 3"):
        Transcription(pb, 5, 4, "legendre", kernels=kernels)
    assert IntervalKernels(pb, 3, "legendre").matches(pb, 3, "legendre")


def _stationarity(tr, x, p, lam_x, lam_g):
    """``max |grad f + J^T lam_g + lam_x|`` of ``tr``'s NLP at ``x``, by CasADi's AD."""
    w, pp = tr.nlp["x"], tr.nlp["p"]
    grad, jac = ca.Function("kkt", [w, pp], [ca.gradient(tr.nlp["f"], w), ca.jacobian(tr.nlp["g"], w)])(x, p)
    return float(np.abs(np.asarray(grad).ravel() + np.asarray(ca.densify(jac)).T @ lam_g + lam_x).max())


@pytest.mark.parametrize("name", ["purcell", "stretching", "growing"])  # growing: rate bounds and the null effort
def test_multipliers_carried_to_a_refined_mesh_nearly_satisfy_its_stationarity(name):
    """A KKT point of the efficiency's NLP on 12 intervals, resampled on a refined mesh with its
    multipliers carried over (``refined_multipliers``): on the same mesh they are its own
    (stationary to rounding); with one interval halved, or every one, the Lagrangian's
    gradient is far smaller than the objective's alone (the multipliers of no start)."""
    from gaitopt import Planner

    planner = Planner(models.create(name), objective="efficiency", direction=(1.0, 0.0, 0.0), transverse="zero", intervals=12, refine=0, compile=False)
    gait = planner.solve(throw=False)
    stage = planner._base
    coarse, p = stage.transcription, stage.transcription.parameters(np.zeros(3))
    a = stage.run(stage.solver, "from its gait", stage.guess_from_gait(gait), p)
    assert a.converged
    old = coarse.mesh
    for fine, ratio in ((old, 1e-10), (np.sort(np.append(old, (old[3] + old[4]) / 2)), 0.1), (np.sort(np.concatenate([old, (old[:-1] + old[1:]) / 2])), 0.5)):
        tr = Transcription(planner.problem, fine.size - 1, 3, "legendre", mesh=fine)
        lam_x, lam_g = tr.refined_multipliers(coarse, a.lam_x, a.lam_g)
        sketch = stage.sketch(a)
        tau = tr.node_times()
        shapes, _, _ = sketch.sample(tau.ravel() * sketch.duration)
        x = tr.pack(shapes.reshape(*tau.shape, -1), None, sketch.duration, sketch.start_shape)
        x[tr.layout.energy_index] = a.x[coarse.layout.energy_index]
        carried, none = _stationarity(tr, x, p, lam_x, lam_g), _stationarity(tr, x, p, 0 * lam_x, 0 * lam_g)
        assert carried <= ratio * none, (fine.size - 1, carried, none)


def test_multipliers_carry_over_only_to_a_refinement_of_the_same_problem():
    """An interval that straddles an old mesh point, or another problem, carries nothing over."""
    pb = make_problem(models.create("purcell"), objective="efficiency", direction=(1.0, 0.0, 0.0))
    coarse = Transcription(pb, 4, 3, "legendre")
    lam_x, lam_g = np.ones(coarse.layout.n_x), np.ones(coarse.lbg.size)
    straddling = Transcription(pb, 4, 3, "legendre", mesh=np.array([0.0, 0.2, 0.6, 0.8, 1.0]))
    assert straddling.refined_multipliers(coarse, lam_x, lam_g) is None
    other = Transcription(make_problem(models.create("purcell"), objective="efficiency", direction=(1.0, 0.0, 0.0)), 8, 3, "legendre")
    assert other.refined_multipliers(coarse, lam_x, lam_g) is None
    halved = Transcription(pb, 8, 3, "legendre")
    carried_x, carried_g = halved.refined_multipliers(coarse, lam_x, lam_g)
    assert carried_x.shape == (halved.layout.n_x,) and carried_g.shape == (halved.lbg.size,)
