"""Independent verification: agreement with the collocation, detection of wrong data, local errors."""

import dataclasses

import numpy as np
import pytest

from gaitopt import Status, verify
from gaitopt.verification import interval_defects, verify_polynomials


def test_verification_of_a_planned_gait_is_reproducible(gaits):
    g = gaits("stretching", "combined", 1)
    v = verify(g)
    assert v == g.verification and v.passed
    w = verify_polynomials(
        g.swimmer, g.node_shapes, g.node_poses, g.mesh, g.degree, g.scheme, g.duration, g.cycles, g.target, g.energy
    )
    assert w == v


def test_a_wrong_target_fails_by_exactly_its_offset(gaits):
    g = gaits("stretching", "combined", 1)
    offset = np.array([1e-3, -2e-3, 0.0])
    wrong = dataclasses.replace(g, target=g.target + offset)
    v = verify(wrong)
    assert not v.passed
    np.testing.assert_allclose(v.pose_error, np.asarray(g.verification.pose_error) - offset, atol=1e-9)


def test_energy_is_recomputed_independently(gaits):
    g = gaits("purcell", "combined", 1)
    assert g.status is Status.OPTIMAL
    assert g.verification.energy == pytest.approx(g.energy, rel=1e-6)
    doubled = verify(dataclasses.replace(g, energy=2 * g.energy))
    assert doubled.energy_error == pytest.approx(0.5, rel=1e-5)


def test_interval_defects_of_a_converged_gait_are_tiny_and_local(gaits):
    g = gaits("stretching", "combined", 1)
    d = interval_defects(g)
    assert d.shape == (g.intervals,)
    assert np.all(d >= 0) and d.sum() < 1e-6


def test_verification_checks_the_shapes_against_the_model_bounds():
    # independent of the NLP's bound rows (a free stroke's end was once left unbounded)
    import gaitopt

    sw = gaitopt.models.purcell()
    wide = gaitopt.simulate_gait(sw, gaitopt.Fourier([0.0, 0.0], [[2.5, 0.0]], [[0.0, 0.3]]), 1.0, check_bounds=False, intervals=16)
    v = wide.verification
    assert v.bound_violation == pytest.approx(2.5 - sw.upper[0], rel=1e-6) and not v.passed
    assert "outside the bounds" in wide.failure() and "check_bounds=False" in wide.failure()
    inside = gaitopt.simulate_gait(sw, gaitopt.Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]]), 1.0, intervals=16)
    assert inside.verification.bound_violation == 0.0 and inside.verification.passed


def test_every_integrator_refuses_tolerances_cvodes_cannot_use():
    """The one integrator builder checks rtol and atol (simulate, simulate_piecewise and verify build theirs with it)."""
    from gaitopt import models
    import casadi as ca

    from gaitopt._simulate import simulate
    from gaitopt.errors import InputError

    sw = models.purcell()
    for bad, message in ((5.0, "rtol must be in \\(0, 1\\)"), (-1.0, "rtol must be a positive finite number")):
        with pytest.raises(InputError, match=message):
            simulate(sw, lambda t: ca.vertcat(0.1 * t, 0.0 * t), [0.0, 1.0], rtol=bad)
