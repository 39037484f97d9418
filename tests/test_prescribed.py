"""User-given gaits (gaitopt.simulate_gait): small-loop theory, agreement of the input forms, persistence."""

import numpy as np
import pytest

from gaitopt import Gait, Status, errors, lie, models, se2, simulate_gait, simulate_piecewise, verify
from gaitopt import Fourier


def _ellipse(s0, a, b):
    """``s(t) = s0 + a (cos wt - 1) + b sin wt`` as Fourier coefficients."""
    return Fourier(s0 - a, a[None, :], b[None, :])


def test_ellipse_displacement_matches_the_small_loop_formula_to_order_eps_squared():
    """d_k = pi a^T F_k b (conventions.md), with F_k the k-parts of the brackets [Z_i, Z_j](s0)."""
    sw = models.stretching()
    s0 = sw.reference_shape
    n = sw.n_shape
    F = np.zeros((3, n, n))
    for i in range(n):
        for j in range(n):
            if i != j:
                F[:, i, j] = lie.bracket(sw, (i, j), s0)
    a_unit, b_unit = np.array([1.0, 0.3, 0.0]), np.array([0.0, 0.5, 1.0])
    errors_ = []
    for eps in (0.02, 0.01):
        a, b = eps * a_unit, eps * b_unit
        gait = simulate_gait(sw, _ellipse(s0, a, b), 1.0, intervals=24)
        assert gait.status is Status.PRESCRIBED and gait.verification.passed
        predicted = np.pi * np.einsum("i,kij,j->k", a, F, b)
        errors_.append(np.linalg.norm(se2.log(gait.cycle_displacement) - predicted) / np.linalg.norm(predicted))
    assert errors_[0] < 0.1
    assert errors_[0] / errors_[1] == pytest.approx(2.0, rel=0.15)  # relative error O(eps): d = O(eps^2) + O(eps^3)


def test_square_loop_reproduces_the_bracket_and_an_independent_integration():
    """u = +e_i, +e_j, -e_i, -e_j for time eps each: log(g_end) = eps^2 [Z_i, Z_j](s) + O(eps^3)."""
    sw = models.purcell()
    s0 = sw.reference_shape
    bracket = lie.bracket(sw, (0, 1), s0)
    ratios = []
    for eps in (0.04, 0.02):
        pieces = lie.bracket_loop(sw, (0, 1), eps)
        corners = np.cumsum([s0] + [p[0] * p[1] for p in pieces], axis=0)

        def shapes(t, corners=corners, eps=eps):
            k = min(int(t // eps), 3)
            return corners[k] + (t - k * eps) / eps * (corners[k + 1] - corners[k])

        gait = simulate_gait(sw, shapes, 4 * eps, intervals=8)  # the corners are interval ends: the polynomials are exact
        assert gait.verification.passed
        reference = simulate_piecewise(sw, pieces, shape0=s0).poses[-1]
        np.testing.assert_allclose(gait.cycle_displacement, reference, atol=1e-10)
        ratios.append(np.linalg.norm(se2.log(gait.cycle_displacement) / eps**2 - bracket))
    assert ratios[1] < ratios[0] / 1.6  # converging at order eps
    assert ratios[1] < 0.05 * np.linalg.norm(bracket)


def test_callable_fourier_and_samples_give_the_same_gait():
    sw = models.stretching()
    s0 = sw.reference_shape
    a, b = np.array([0.2, 0.1, 0.0]), np.array([0.0, 0.15, -0.2])
    fourier = _ellipse(s0, a, b)
    T = 2.0
    by_fourier = simulate_gait(sw, fourier, T)
    by_callable = simulate_gait(sw, lambda t: fourier.shapes([t], T)[0], T)
    samples = fourier.shapes(np.linspace(0.0, T, 12), T)  # 11 distinct points: harmonic 1 is interpolated exactly
    by_samples = simulate_gait(sw, samples, T)
    for g in (by_callable, by_samples):
        np.testing.assert_allclose(g.cycle_displacement, by_fourier.cycle_displacement, atol=1e-10)
        assert g.energy == pytest.approx(by_fourier.energy, rel=1e-9)
    # energy by the integrator's quadrature against the verification's independent one; effort exactly
    assert by_fourier.verification.energy == pytest.approx(by_fourier.energy, rel=1e-8)
    t = np.linspace(0.0, T, 20001)
    u = np.gradient(fourier.shapes(t, T), t, axis=0)
    assert by_fourier.effort == pytest.approx(np.trapezoid(np.sum(u**2, axis=1), t), rel=1e-5)


def test_prescribed_gait_repeats_saves_and_verifies(tmp_path):
    sw = models.purcell()
    s0 = sw.reference_shape
    gait = simulate_gait(sw, _ellipse(s0, np.array([0.3, 0.0]), np.array([0.0, 0.3])), 1.0, cycles=3)
    assert gait.verification.passed and gait.verification.loop_closure < 1e-9
    np.testing.assert_allclose(gait.target, se2.power(gait.cycle_displacement, 3), atol=1e-12)
    path = tmp_path / "given.json"
    gait.save(path)
    again = Gait.load(path)
    assert again == gait and again.status is Status.PRESCRIBED
    assert verify(again).passed
    text = gait.summary()
    assert "speed" in text and "efficiency" in text
    assert gait.speed == pytest.approx(np.hypot(*gait.cycle_displacement[:2]) / gait.duration)


def test_free_stroke_from_samples():
    sw = models.purcell()
    t = np.linspace(0.0, 1.0, 21)
    samples = np.column_stack([0.5 * np.sin(np.pi * t), -0.4 * t])  # does not return to its start
    gait = simulate_gait(sw, samples, 1.0, periodic=False)
    assert not gait.periodic and gait.end_shape is None
    assert gait.verification.passed and gait.verification.loop_closure == 0.0
    np.testing.assert_allclose(gait.sample([1.0])[0][0], samples[-1], atol=1e-12)  # the Hermite curve ends at the last sample


@pytest.mark.parametrize(
    "shapes, options, error, words",
    [
        (np.zeros((5, 2)) + np.linspace(0, 1, 5)[:, None], {}, errors.InputError, "not periodic"),
        (np.zeros((5, 2)), {"periodic": False, "cycles": 2}, errors.InputError, "cycles must be 1"),
        (np.zeros((5, 3)), {}, errors.InputError, r"\(m, 2\)"),
        (np.array([[0.0, 0.0], [np.nan, 0.0], [0.0, 0.0]]), {}, errors.InputError, "sampled shapes must be finite numbers: sample 1 has alpha_1 = nan"),
        ("0.1*sin(t)", {}, errors.InputError, "never evaluated"),
        (lambda t: (0.0,), {}, errors.InputError, "2 finite numbers"),
        (lambda t: (0.0, 3.0 * np.sin(2 * np.pi * t)), {}, errors.ShapeBoundsError, "outside the model's bounds"),
        (np.zeros((5, 2)), {"duration": -1.0}, errors.InputError, "duration"),
        (lambda t: (0.3 * np.sin(2 * np.pi * t) ** 9, 0.0), {"intervals": 4}, errors.InputError, "more intervals"),
    ],
)
def test_bad_prescribed_gaits_are_refused(shapes, options, error, words):
    options = dict(options)
    duration = options.pop("duration", 1.0)
    with pytest.raises(error, match=words):
        simulate_gait(models.purcell(), shapes, duration, **options)


# ------------------------------------------------------------------ a hostile user's review (session 8)
@pytest.mark.parametrize(
    "mean, cos, sin, message",
    [
        ([0, 0], [[0.3, 0], [0.1]], [[0, 0.3], [0, 0]], "cos must be a \\(harmonics, shape variables\\) array"),
        ("ab", [[0.3, 0]], [[0, 0.3]], "mean must be a list of numbers"),
        ([0, 0], np.array([[0.3j, 0]]), [[0, 0.3]], "cos must be"),  # numpy would drop the imaginary part
    ],
)
def test_fourier_coefficients_that_are_not_real_arrays_are_refused(mean, cos, sin, message):
    with pytest.raises(errors.InputError, match=message):
        Fourier(mean, cos, sin)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"cycles": 10**6}, "cycles = 1000000 is above the limit"),
        ({"intervals": 10**7}, "intervals = 10000000 is above the limit"),
        ({"rtol": -1.0}, "rtol must be a positive"),
        ({"rtol": 5.0}, "rtol must be in \\(0, 1\\)"),
        ({"atol": "x"}, "atol must be a positive number"),
        ({"verify_tolerance": 0.0}, "verify_tolerance must be a positive"),
    ],
)
def test_sizes_and_tolerances_are_checked_before_simulating(options, message):
    circle = Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]])
    with pytest.raises(errors.InputError, match=message):
        simulate_gait(models.purcell(), circle, 1.0, **options)


def test_ragged_samples_are_an_input_error():
    with pytest.raises(errors.InputError, match="an \\(m, 2\\) array of sampled shapes"):
        simulate_gait(models.purcell(), [[0.0, 0.0], [0.3], [0.0, 0.0]], 1.0)


def test_many_samples_cannot_pass_the_interval_limit():
    # one interval per piece between samples at least: 5000 pieces against the limit of 2000
    t = np.linspace(0.0, 1.0, 5001)
    with pytest.raises(errors.InputError, match="intervals \\(at least one per piece between samples\\) = 5000 is above the limit"):
        simulate_gait(models.purcell(), np.c_[0.3 * np.sin(t), 0.2 * t], 1.0, periodic=False)


def test_a_prescribed_gait_that_fails_its_verification_says_why_and_what_to_tighten():
    circle = Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]])
    g = simulate_gait(models.purcell(), circle, 1.0, verify_tolerance=1e-14, intervals=16)
    assert g.status is Status.PRESCRIBED and not g.verification.passed
    text = g.failure()
    assert "failed its verification: pose error" in text and "tighter rtol and atol" in text
    assert simulate_gait(models.purcell(), circle, 1.0, intervals=16).failure() == ""  # verified: nothing to say


def test_samples_inside_the_bounds_whose_curve_overshoots_are_told_why():
    """Every sample lies inside the bounds, the trigonometric interpolant between them does not."""
    corners = np.array([[2.0, 0.0], [2.0, 0.5], [-2.0, 0.5], [-2.0, 0.0], [2.0, 0.0]])
    with pytest.raises(errors.ShapeBoundsError, match="the samples lie inside, but the trigonometric interpolant through them overshoots"):
        simulate_gait(models.purcell(), corners, 1.0)
    with pytest.raises(errors.ShapeBoundsError) as info:
        simulate_gait(models.purcell(), corners * [1.5, 1.0], 1.0)  # a sample itself outside
    assert "overshoots" not in str(info.value)


def test_a_failed_prescribed_gait_says_so_in_its_summary_and_figure():
    """Its status stays "prescribed"; the summary and the figure printed "verified" anyway."""
    from gaitopt import plot

    circle = Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]])
    failed = simulate_gait(models.purcell(), circle, 1.0, verify_tolerance=1e-14, intervals=16)
    text = failed.summary()
    assert "NOT verified  pose error" in text and "FAILED        the prescribed gait failed its verification" in text
    assert "verification FAILED, pose error" in plot.summary(failed).axes[-1].get_title()
    passed = simulate_gait(models.purcell(), circle, 1.0, intervals=16)
    assert "  verified      pose error" in passed.summary() and "FAILED" not in passed.summary()
    assert ", verified pose error" in plot.summary(passed).axes[-1].get_title()


def test_shapes_where_cvodes_gives_up_are_an_input_error_naming_the_time():
    """Outside the bounds (check_bounds=False) the growing model turns singular: a raw CasADi RuntimeError before."""
    sw = models.growing()
    s0 = np.asarray(sw.reference_shape)

    def through_a_singularity(t):
        return s0 + [0.05 * np.cos(2 * np.pi * t), 4 * np.sin(2 * np.pi * t), 0.05 * np.cos(2 * np.pi * t)]

    with pytest.raises(errors.InputError, match=r"cannot be simulated: CVODES gave up on t in \[.*\].*leave its bounds"):
        simulate_gait(sw, through_a_singularity, 1.0, check_bounds=False)


def test_check_bounds_must_be_a_boolean():
    with pytest.raises(errors.InputError, match="check_bounds must be True or False, got 'no'"):
        simulate_gait(models.purcell(), Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]]), 1.0, check_bounds="no")


def test_no_harmonics_from_plain_lists_and_a_callable_returning_none():
    """`Fourier(mean, [], [])` (TOML's `cos = []`) was refused as shape (1, 0); None read as nan."""
    still = Fourier([0.1, 0.2], [], [])
    assert still.cos.shape == (0, 2) and np.allclose(still.shapes(np.array([0.0, 0.3]), 1.0), [[0.1, 0.2], [0.1, 0.2]])
    with pytest.raises(errors.InputError, match="must return 2 numbers \\(alpha_1, alpha_2\\), got None at t = 0"):
        simulate_gait(models.purcell(), lambda t: None, 1.0)


def test_a_callables_own_error_propagates_with_the_time_it_arose():
    """A bug in the user's s(t) stays a bug of theirs (not an InputError), and says where it happened."""
    table = {0.0: (0.1, 0.2)}
    with pytest.raises(KeyError) as info:
        simulate_gait(models.purcell(), lambda t: table[t], 1.0)
    assert any("raised by the shapes(t) given to gaitopt.simulate_gait, at t = " in note for note in info.value.__notes__)


def test_samples_at_unequal_times_follow_the_gait_they_sample():
    """A measured stroke: samples at unequal times (clustered where the shape moves fast) give the
    gait of the smooth s(t) they sample, to the Hermite curve's O(h^4) accuracy, and the polynomials
    pass through every sample (the pieces' ends are mesh points)."""
    sw = models.purcell()
    s0 = sw.reference_shape
    fourier = _ellipse(s0, np.array([0.3, 0.0]), np.array([0.0, 0.3]))
    smooth = simulate_gait(sw, fourier, 1.0)
    errs = []
    for m in (41, 81):
        u = np.linspace(0.0, 1.0, m)
        times = u - 0.08 * np.sin(2 * np.pi * u)  # increasing, from 0 to 1, unequal steps
        gait = simulate_gait(sw, fourier.shapes(times, 1.0), 1.0, times=times)
        assert gait.status is Status.PRESCRIBED and gait.verification.passed
        assert np.unique(np.round(np.diff(gait.mesh), 12)).size > 1  # the mesh follows the unequal pieces
        shapes_at_samples, _, _ = gait.sample(times)
        np.testing.assert_allclose(shapes_at_samples, fourier.shapes(times, 1.0), atol=1e-12)
        errs.append(np.linalg.norm(gait.cycle_displacement - smooth.cycle_displacement))
    assert errs[0] < 1e-3 * np.linalg.norm(smooth.cycle_displacement)
    assert errs[0] / errs[1] > 8  # fourth order: 16 when the steps halve


def test_equally_spaced_times_are_the_default():
    sw = models.purcell()
    t = np.linspace(0.0, 2.0, 21)
    closed = np.column_stack([0.3 * np.sin(np.pi * t), 0.3 * (1 - np.cos(np.pi * t))])
    free = np.column_stack([0.5 * np.sin(np.pi * t / 2), -0.2 * t])
    for samples, periodic in ((closed, True), (free, False)):
        a = simulate_gait(sw, samples, 2.0, periodic=periodic)
        b = simulate_gait(sw, samples, 2.0, periodic=periodic, times=t)
        np.testing.assert_allclose(b.node_shapes, a.node_shapes, atol=1e-14)
        np.testing.assert_allclose(b.cycle_displacement, a.cycle_displacement, atol=1e-13)


@pytest.mark.parametrize(
    "times, message",
    [
        ([0.0, 0.5, 1.0], "times must be 5 finite numbers, one per sample, got 3"),
        ([0.0, 0.2, 0.2, 0.7, 1.0], r"times must increase: t\[1\] = 0.2, t\[2\] = 0.2"),
        ([0.1, 0.2, 0.5, 0.7, 1.0], "times must run from 0 to the duration 1, got 0.1 to 1"),
        ([0.0, 0.2, 0.5, 0.7, 0.9], "times must run from 0 to the duration 1, got 0 to 0.9"),
        ([0.0, 0.2, float("nan"), 0.7, 1.0], "times must be 5 finite numbers"),
        ("0 0.2 0.5 0.7 1", "times must be"),
    ],
)
def test_bad_sample_times_are_input_errors(times, message):
    samples = [[0.0, 0.0], [0.2, 0.1], [0.1, 0.3], [-0.1, 0.1], [0.0, 0.0]]
    with pytest.raises(errors.InputError, match=message):
        simulate_gait(models.purcell(), samples, 1.0, times=times)


def test_times_only_with_samples():
    fourier = Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]])
    for source in (fourier, lambda t: fourier.shapes([t], 1.0)[0]):
        with pytest.raises(errors.InputError, match="times are the times of sampled shapes"):
            simulate_gait(models.purcell(), source, 1.0, times=[0.0, 1.0])


def test_the_callers_times_are_not_written_to():
    """The last time is snapped to T within 1e-12 T: in a copy, not in the caller's array."""
    times = np.array([0.0, 0.1, 0.4, 0.8, 1.0 - 1e-13])
    before = times.copy()
    simulate_gait(models.purcell(), [[0, 0], [0.2, 0.1], [0.1, 0.3], [-0.1, 0.1], [0, 0]], 1.0, times=times)
    assert np.array_equal(times, before)
