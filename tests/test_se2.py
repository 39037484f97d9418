import casadi as ca
import numpy as np
from hypothesis import given, strategies as st

from gaitopt import se2

vec = st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-3, 3)).map(np.array)


@given(vec)
def test_exp_log_are_inverse(v):
    np.testing.assert_allclose(se2.log(se2.exp(v)), v, atol=1e-10)


@given(vec, vec, vec)
def test_composition_is_associative_with_inverse(a, b, c):
    lhs = se2.compose(se2.compose(a, b), c)
    rhs = se2.compose(a, se2.compose(b, c))
    np.testing.assert_allclose(lhs, rhs, atol=1e-12)
    np.testing.assert_allclose(se2.compose(a, se2.inverse(a)), 0, atol=1e-12)


@given(vec, st.integers(1, 6))
def test_power_k_times_gives_the_pose(g, k):
    step = se2.power(g, 1.0 / k)
    acc = np.zeros(3)
    for _ in range(k):
        acc = se2.compose(acc, step)
    np.testing.assert_allclose(acc, g, atol=1e-10)


def test_small_angle_branch_is_smooth():
    for w in (0.0, 1e-9, 1e-7, 2e-6):
        v = np.array([0.3, -0.2, w])
        np.testing.assert_allclose(se2.log(se2.exp(v)), v, atol=1e-14)


def test_casadi_and_numpy_agree():
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [se2.exp(x), se2.log(x), se2.compose(x, se2.exp(x)), se2.bracket(x, 2 * x[::-1])])
    for v in ([0.1, 0.2, 0.3], [0.5, -0.1, 0.0]):
        v = np.array(v)
        outs = [np.asarray(o).ravel() for o in f(v)]
        np.testing.assert_allclose(outs[0], se2.exp(v), atol=1e-14)
        np.testing.assert_allclose(outs[1], se2.log(v), atol=1e-14)
        np.testing.assert_allclose(outs[2], se2.compose(v, se2.exp(v)), atol=1e-14)
        np.testing.assert_allclose(outs[3], se2.bracket(v, 2 * v[::-1]), atol=1e-14)


def test_bracket_is_the_matrix_commutator():
    def hat(v):
        return np.array([[0, -v[2], v[0]], [v[2], 0, v[1]], [0, 0, 0]])
    a, b = np.array([0.3, -1.2, 0.7]), np.array([2.0, 0.4, -0.5])
    C = hat(a) @ hat(b) - hat(b) @ hat(a)
    np.testing.assert_allclose(hat(se2.bracket(a, b)), C, atol=1e-14)
