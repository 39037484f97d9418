"""Initial loops from the bracket analysis: small-loop displacement, ranking, bounds."""

import numpy as np
import pytest

from gaitopt import _guesses as guesses
from gaitopt import bracket, make_problem, models, se2


@pytest.mark.parametrize("name", ["stretching", "purcell"])
def test_small_circle_moves_by_its_area_times_the_bracket(name):
    """A circle of radius r in the (i, j) plane encloses pi r^2 counterclockwise: g = pi r^2 [Z_i, Z_j] + O(r^3)."""
    sw = models.create(name)
    pb = make_problem(sw)
    s0 = pb.nominal_start
    a, b = np.zeros((2, sw.n_shape)), np.zeros((2, sw.n_shape))
    a[0, 0], b[0, 1] = 1.0, 1.0
    B = bracket(sw, (sw.shape_names[0], sw.shape_names[1]), s0)
    errors = []
    for r in (0.02, 0.01):
        g = guesses.displacement(pb, s0, guesses.Loop("circle", a, b, r))
        errors.append(np.linalg.norm(se2.log(g) / (np.pi * r**2) - B))
    assert errors[1] < 0.6 * errors[0]  # first order in r
    assert errors[1] < 0.05 * np.linalg.norm(B)


@pytest.mark.parametrize("name", ["stretching", "sliding", "growing", "telescopic", "purcell"])
@pytest.mark.parametrize("target", [(0.01, 0.0, 0.0), (0.0, 0.01, 0.0), (0.0, 0.0, 0.05)])
def test_loops_are_ranked_by_how_well_they_point_at_the_target_and_stay_in_bounds(name, target):
    sw = models.create(name)
    pb = make_problem(sw)
    s0 = pb.nominal_start
    g_c = np.asarray(target) / sw.pose_scale
    want = se2.log(g_c) * sw.pose_scale
    loops = guesses.ranked_loops(pb, s0, g_c, 3)
    assert 1 <= len(loops) <= 3

    def cosine(loop):  # at a common small radius, as the ranking measures it
        d = se2.log(guesses.displacement(pb, s0, loop.scaled(0.2))) * sw.pose_scale
        size = np.linalg.norm(d)
        return -np.inf if size < 1e-14 else d @ want / (size * np.linalg.norm(want))  # loops that do not move are not ranked

    scores = [cosine(loop) for loop in loops]
    assert scores == sorted(scores, reverse=True)
    assert scores[0] >= max(cosine(c) for c in guesses.candidate_loops(pb, s0, want / np.linalg.norm(want))) - 1e-12
    phi = np.linspace(0, 2 * np.pi, 200)
    for loop in loops:
        shapes = loop.shape(s0, phi)
        assert np.all(shapes >= pb.lower - 1e-12) and np.all(shapes <= pb.upper + 1e-12)


def test_a_repeated_loop_is_the_same_stroke_run_m_times_and_moves_by_its_mth_power():
    """m strokes per cycle: s(phi + 2 pi / m) = s(phi), rate m times the stroke's, displacement g^m (group power)."""
    sw = models.stretching()
    pb = make_problem(sw)
    s0 = pb.nominal_start
    a, b = np.zeros((2, 3)), np.zeros((2, 3))
    a[0, 1], b[0, 2] = 0.2, 0.2
    stroke = guesses.Loop("circle", a, b, 1.0)
    twice = stroke.repeated(2, 1.0)
    phi = np.linspace(0.0, np.pi, 50)
    np.testing.assert_allclose(twice.shape(s0, phi), stroke.shape(s0, 2 * phi), atol=1e-15)
    np.testing.assert_allclose(twice.shape(s0, phi + np.pi), twice.shape(s0, phi), atol=1e-14)
    np.testing.assert_allclose(twice.rate(phi), 2 * stroke.rate(2 * phi), atol=1e-14)
    g1 = guesses.displacement(pb, s0, stroke)
    np.testing.assert_allclose(guesses.displacement(pb, s0, twice), se2.compose(g1, g1), atol=2e-4)  # 48 steps per stroke against 96
    assert twice.reversed().folds == twice.mirrored(guesses.symmetries(pb)[0]).folds == 2
    assert not np.allclose(twice.vector(), stroke.vector())  # not taken for a repeat of the single stroke


def test_repeated_strokes_come_only_when_asked_each_a_fraction_of_the_way():
    sw = models.stretching()
    pb = make_problem(sw)
    s0 = pb.nominal_start
    g_c = np.array([0.8, 0.0, 0.0])
    single = guesses.ranked_loops(pb, s0, g_c, 1000)
    both = guesses.ranked_loops(pb, s0, g_c, 1000, strokes=True)
    assert all(loop.folds == 1 for loop in single)
    assert [(lp.label, lp.radius) for lp in both[: len(single)]] == [(lp.label, lp.radius) for lp in single]
    repeated = both[len(single):]
    assert len(repeated) == len(single) and all(2 <= loop.folds <= guesses.MAX_STROKES for loop in repeated)
    phi = np.linspace(0, 2 * np.pi, 400)
    for loop, base in zip(repeated, single):  # the same loop, m strokes each at most the single one's size, inside the bounds
        assert loop.label == f"{base.label}, {loop.folds} strokes" and loop.radius <= base.radius + 1e-12
        shapes = loop.shape(s0, phi)
        assert np.all(shapes >= pb.lower - 1e-12) and np.all(shapes <= pb.upper + 1e-12)


def test_the_symmetric_closure_keeps_the_strokes_of_a_repeated_loop():
    sw = models.stretching()
    pb = make_problem(sw)
    s0 = pb.nominal_start
    far = guesses.ranked_loops(pb, s0, np.array([0.8, 0.0, 0.0]), 1000, strokes=True)
    closed = guesses.symmetric_closure(pb, far)
    for loop in closed:
        if "strokes" in loop.label:
            assert loop.folds > 1, loop.label  # its mirror and reversed images are repeated too
    assert sum(loop.folds > 1 for loop in closed) > sum(loop.folds > 1 for loop in far)


def test_open_strokes_start_an_open_free_stroke_inside_the_bounds():
    """The straight stroke: to an end shape, towards a target (first order, pose-scaled least squares),
    or along the direction up to 90% of the way to the nearest bound; none for a closed path."""
    from gaitopt import _guesses as G
    from gaitopt.planner import split_options

    sw = models.purcell()
    s0 = np.asarray(sw.reference_shape, float)

    def problem(**kw):
        return split_options(sw, kw)[0]

    assert G.open_strokes(problem(), s0, np.array([0.05, 0.0, 0.0])) == []  # periodic
    assert G.open_strokes(problem(periodic=False, end="start"), s0, np.array([0.05, 0.0, 0.0])) == []
    assert G.open_strokes(problem(periodic=False, end=list(s0)), s0, np.array([0.05, 0.0, 0.0])) == []  # zero length
    (to_end,) = G.open_strokes(problem(periodic=False, end=[0.5, -0.5]), s0, np.array([0.05, 0.0, 0.0]))
    np.testing.assert_allclose(to_end.shape(s0, np.array([2 * np.pi]))[0], [0.5, -0.5])
    small = np.array([0.0, 0.0, 1e-4])  # a small turn: the first-order step reaches it (to its second order)
    (towards,) = G.open_strokes(problem(periodic=False, end="free"), s0, small)
    assert np.allclose(G.displacement(problem(periodic=False, end="free"), s0, towards), small, atol=1e-7)
    pb = problem(periodic=False, end="free", objective="displacement", direction=(0.0, 0.0, 1.0), max_rate=1.0)
    (along,) = G.open_strokes(pb, s0, None)
    end = along.shape(s0, np.array([2 * np.pi]))[0]
    assert np.all((pb.lower < end) & (end < pb.upper))
    hit = s0 + (end - s0) / 0.9  # 90% of the way to the nearest bound along the line: 100% touches it
    assert np.all((pb.lower - 1e-12 <= hit) & (hit <= pb.upper + 1e-12))
    assert np.min(np.minimum(hit - pb.lower, pb.upper - hit)) < 1e-12
    assert G.displacement(pb, s0, along)[2] > 0  # it turns the way the direction asks
