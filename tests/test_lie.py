"""Lie brackets: reference values, algebraic identities, small loops and the verdicts."""

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from conftest import random_shapes
from gaitopt import Planner, Segment, Swimmer, bracket, brackets, controllability, controllability_scan, errors, lie, models, paper, se2
from gaitopt._simulate import simulate_piecewise

PI4 = math.pi / 4


def test_three_known_values():
    st_ = models.stretching()
    np.testing.assert_allclose(bracket(st_, ("sigma", "gamma_plus"), [PI4, 1, 1]), [-0.0392837, -0.3535534, 1.0], atol=5e-8)
    np.testing.assert_allclose(bracket(models.sliding(), ("sigma", "a"), [PI4, -0.5]), [0, 1.0999438, -3.3333333], atol=5e-8)
    np.testing.assert_allclose(bracket(models.growing(), ("sigma", "b_plus"), [PI4, 1, 1]), [-0.2357023, -0.1571348, 1.1666667], atol=5e-8)
    words = [("sigma", "gamma_plus"), ("sigma", "gamma_minus"), ("gamma_plus", "gamma_minus")]
    det = np.linalg.det(np.column_stack([bracket(st_, w) for w in words]))
    assert det == pytest.approx(0.00848765, abs=5e-9)


@pytest.mark.parametrize("model, label", [("stretching", "g4"), ("sliding", "g3"), ("growing", "g4")])
@pytest.mark.parametrize("ratio", [1.25, 1.5, 2.0])
def test_printed_brackets_known_to_be_right_agree_to_1e9(model, label, ratio):
    th = paper.THEOREMS[model]
    sw = models.create(model, c_perp=ratio)
    b = next(x for x in th.brackets if x.label == label)
    np.testing.assert_allclose(bracket(sw, b.word, th.shape(1.0)), b.value(1.0, ratio, 1.0), atol=1e-9)


@pytest.mark.parametrize("model", ["sliding"])
def test_sliding_theorem_agrees_entirely(model):
    th = paper.THEOREMS[model]
    for ratio in (1.2, 2.0):
        for L in (1.0, 2.0):
            sw = models.create(model, c_perp=ratio, length=L)
            M = np.column_stack([bracket(sw, b.word, th.shape(L)) for b in th.brackets])
            np.testing.assert_allclose(M, paper.printed_matrix(model, 1.0, ratio, L), atol=1e-9)
            assert np.linalg.det(M) == pytest.approx(th.determinant(1.0, ratio, L), rel=1e-9)


@pytest.mark.parametrize("name", ["stretching", "sliding", "growing", "telescopic", "purcell", "nlink"])
def test_antisymmetry_and_jacobi(name, library):
    sw = library[name]
    n = sw.n_shape
    for s in random_shapes(sw, 3, seed=7):
        for i in range(n):
            for j in range(n):
                np.testing.assert_allclose(bracket(sw, (i, j), s), -bracket(sw, (j, i), s), atol=1e-12)
        X, Y, Z = 0, 1 % n, (0, 1 % n)
        jac = bracket(sw, (X, (Y, Z)), s) + bracket(sw, (Y, (Z, X)), s) + bracket(sw, (Z, (X, Y)), s)
        np.testing.assert_allclose(jac, 0, atol=1e-10 * (1 + np.abs(bracket(sw, (X, (Y, Z)), s)).max()))


def _loop_displacement(sw, word, eps, s=None, pose0=(0.0, 0.0, 0.0)):
    tr = simulate_piecewise(sw, lie.bracket_loop(sw, word, eps), shape0=s, pose0=pose0)
    np.testing.assert_allclose(tr.shapes[-1], tr.shapes[0], atol=1e-12)  # F = I: loops close exactly
    return se2.log(se2.compose(se2.inverse(np.asarray(pose0)), tr.poses[-1]))


@pytest.mark.parametrize(
    "name, word",
    [
        ("stretching", ("sigma", "gamma_plus")),
        ("stretching", ("gamma_plus", "gamma_minus")),
        ("sliding", ("sigma", "a")),
        ("sliding", ("sigma", ("sigma", "a"))),
        ("growing", ("sigma", "b_plus")),
        ("growing", ("b_plus", ("sigma", "b_plus"))),
        ("telescopic", ("sigma", "a_plus")),
        ("telescopic", ("a_plus", "a_minus")),
        ("purcell", ("alpha_1", "alpha_2")),
    ],
)
def test_small_loop_converges_to_the_bracket_at_first_order(name, word, library):
    sw = library[name]
    k = lie.depth(lie.normalize_word(sw, word))
    target = bracket(sw, word)
    eps = np.array([0.02, 0.01, 0.005])
    err = np.array([np.linalg.norm(_loop_displacement(sw, word, e) / e**k - target) for e in eps])
    order = np.polyfit(np.log(eps), np.log(err), 1)[0]
    assert err[-1] < 0.05 * (1 + np.linalg.norm(target))
    assert 0.85 < order < 1.3, (err, order)


def test_brackets_do_not_depend_on_the_pose(library):
    # Equivariance: the body-frame displacement of a loop is the same from any start pose.
    sw = library["stretching"]
    word = ("sigma", "gamma_minus")
    d0 = _loop_displacement(sw, word, 0.05)
    for pose in ([1.0, -2.0, 0.7], [-0.3, 0.4, -2.5]):
        np.testing.assert_allclose(_loop_displacement(sw, word, 0.05, pose0=pose), d0, atol=2e-8)  # integrator tolerance
    # and the symbolic bracket has no pose argument at all
    assert lie.bracket_function(sw, [word]).n_in() == 1


@pytest.mark.parametrize("name", ["stretching", "sliding", "growing", "telescopic"])
def test_the_four_models_are_controllable_for_all_drag_ratios(name):
    scan = controllability_scan(name, drag_ratios=np.linspace(1.05, 2.0, 7))
    assert scan.all_gait_controllable
    assert np.all(scan.total_controllable)
    assert np.all(scan.margin > 1)


def test_scallop_is_not_gait_controllable():
    r = controllability(models.scallop())
    assert not r.gait_controllable and not r.total_controllable
    assert r.rank == 0 and r.minimal_depth is None
    assert set(r.missing_directions) == {(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)}
    assert "scallop theorem" in r.explanation


def test_a_symmetric_swimmer_lacks_lateral_motion_and_rotation():
    # Two links that open and stretch together stay mirror symmetric: the mirror symmetry is
    # a conserved quantity, so y and theta can never change. Built through the public API.
    import casadi as ca

    def segs(s, eta):
        e = lambda a: ca.vertcat(ca.cos(a), ca.sin(a))  # noqa: E731
        return [Segment(0, 1, eta * s[1] * e(s[0])), Segment(0, 1, eta * s[1] * e(-s[0]))]

    sw = Swimmer("symmetric", ("sigma", "gamma"), segs, lower=(0.2, 0.5), upper=(2.9, 1.5), reference_shape=(PI4, 1.0))
    r = controllability(sw)
    assert r.rank == 1 and not r.gait_controllable
    missing = np.array(r.missing_directions)
    assert np.allclose(np.abs(missing[:, 0]), 0) and len(missing) == 2
    assert "y-translation" in r.explanation or "rotation" in r.explanation
    # the planner refuses it on the deepest brackets: no advice to check a larger depth, which plan cannot take
    with pytest.raises(errors.UncontrollableError) as info:
        Planner(sw)
    assert "up to depth 6" in str(info.value) and "not shown" not in str(info.value) and "larger depth" not in str(info.value)


@pytest.mark.parametrize(
    "name, depth",
    [("stretching", 2), ("telescopic", 2), ("sliding", 3), ("growing", 3), ("purcell", 3), ("nlink", 2)],
)
def test_minimal_depths(name, depth, library):
    sw = library[name]
    r = controllability(sw)
    assert r.minimal_depth == depth
    if name in ("sliding", "purcell"):
        assert len(r.brackets[2]) == 1  # two shape variables: a single depth-2 bracket
    if name == "growing":
        # the b-controls produce no velocity of their own, so [Z_b+, Z_b-] = 0 and depth 2 has rank 2
        np.testing.assert_allclose(bracket(sw, ("b_plus", "b_minus")), 0, atol=1e-15)
        assert "[b_plus, b_minus] vanishes" in r.explanation
    if name in ("sliding", "purcell"):
        assert "single bracket of depth 2" in r.explanation


def test_hall_basis_sizes():
    # Witt's formula: dimensions of the free Lie algebra's graded pieces
    assert [sum(lie.depth(w) == k for w in lie.hall_basis(2, 5)) for k in range(1, 6)] == [2, 1, 2, 3, 6]
    assert [sum(lie.depth(w) == k for w in lie.hall_basis(3, 4)) for k in range(1, 5)] == [3, 3, 8, 18]


def test_brackets_table_is_labelled_and_reusable(library):
    sw = library["sliding"]
    table = brackets(sw, depth=3)
    assert list(table) == ["sigma", "a", ("sigma", "a"), ("sigma", ("sigma", "a")), (("sigma", "a"), "a")]
    F = lie.bracket_function(sw, list(table))
    np.testing.assert_allclose(np.asarray(F(sw.reference_shape))[:, 2], table[("sigma", "a")])
    np.testing.assert_allclose(table[(("sigma", "a"), "a")], -bracket(sw, ("a", ("sigma", "a"))), atol=1e-12)


@pytest.mark.parametrize(
    "word, match",
    [
        (("sigma", "zeta"), "unknown shape variable 'zeta'"),
        ((0, 5), "shape index 5 is out of range 0..1"),
        (("sigma",), "got \\('sigma',\\) of length 1"),
        (("sigma", "a", "a"), "of length 3"),
        ((0.5, 1), "malformed bracket word 0.5"),
        ((True, 1), "malformed bracket word True"),
        (((((((0, 1), 1), 1), 1), 1), 1), "depth 7 exceeds the limit 6"),
    ],
)
def test_bad_words(word, match, library):
    with pytest.raises(errors.InputError, match=match):
        bracket(library["sliding"], word)


def test_bad_depths(library):
    for d in (0, -1, 7):
        with pytest.raises(errors.InputError, match="depth"):
            brackets(library["sliding"], depth=d)
    with pytest.raises(errors.InputError, match="max_depth"):
        controllability(library["sliding"], max_depth=1)


@given(st.floats(1.01, 2.0))
def test_mirror_relations_of_depth_two_brackets(ratio):
    # At a symmetric shape, reflection forces [Z_s, Z_+] and [Z_s, Z_-] to have equal x
    # and opposite (y, theta), and [Z_+, Z_-] to have x = 0 (docs/conventions.md).
    for name, (p, m) in (("stretching", ("gamma_plus", "gamma_minus")), ("growing", ("b_plus", "b_minus")), ("telescopic", ("a_plus", "a_minus"))):
        sw = models.create(name, c_perp=ratio)
        bp, bm, pm = bracket(sw, ("sigma", p)), bracket(sw, ("sigma", m)), bracket(sw, (p, m))
        np.testing.assert_allclose(bp * [1, -1, -1], bm, atol=1e-12)
        assert abs(pm[0]) < 1e-12


def test_a_depth_limited_verdict_says_it_is_limited():
    """Purcell at the straight shape needs depth 3: at depth 2 it is 'not shown' controllable, not 'not'."""
    from gaitopt import controllability, models

    shallow = controllability(models.purcell(), at=(0.0, 0.0), max_depth=2)
    assert not shallow.gait_controllable and "not shown gait controllable" in shallow.explanation
    assert "larger depth" in shallow.explanation and "(brackets up to depth 2)" in str(shallow)
    assert controllability(models.purcell(), at=(0.0, 0.0)).gait_controllable
    scallop = controllability(models.scallop())
    assert "is not gait controllable" in scallop.explanation and "scallop theorem" in scallop.explanation
