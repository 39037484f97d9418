"""Issue 16, kinds 15, 16 and 11: API gaps give InputErrors or explicit failures; a pure
rotation by a multiple of 2 pi is planned, not refused; a garbage iterate is a failed status."""

import math

import numpy as np
import pytest

from gaitopt import errors, models, plan, se2
from gaitopt.gait import Gait
from gaitopt.planner import Planner
from gaitopt.problem import cycle_displacement, validate_target
from gaitopt.verification import verify


@pytest.fixture(scope="module")
def gait():
    return plan(models.purcell(), (0.02, 0.0, 0.0), intervals=12, starts=1)


def test_an_uncontrollable_model_unchecked_is_a_planning_error():
    with pytest.raises(errors.PlanningError, match="no initial loop") as info:
        plan(models.scallop(), (0.01, 0.0, 0.0), check_controllability=False, throw=False, intervals=8)
    assert "gaitopt.controllability" in str(info.value)


@pytest.mark.parametrize("progress", ["yes", 1, 0.5, [print]])
def test_progress_must_be_a_bool_or_a_callable(progress):
    with pytest.raises(errors.InputError, match="progress must be True, False or a callable"):
        Planner(models.purcell(), intervals=8, progress=progress)


@pytest.mark.parametrize(
    "target",
    [np.array([0.01 + 1e-3j, 0, 0]), np.array([0.01, 0, 0], dtype=complex), [0.01 + 0j, 0, 0], (1, 2), "abc", [[0.01, 0, 0]] * 2,
     [math.nan, 0, 0], [math.inf, 0, 0]],
)
def test_targets_that_are_not_three_real_numbers(target):
    with pytest.raises(errors.InputError, match="target must be 3"):
        validate_target(target)


@pytest.mark.parametrize("t, message", [(np.zeros((2, 2)), "a 1-d sequence"), ("a", "must be numbers"), ([-1.0], "must lie in"), ([{}], "must be numbers"),
                                        ([math.nan], "must lie in"), ([None], "must lie in")])
def test_sample_checks_its_times(gait, t, message):
    with pytest.raises(errors.InputError, match=message):
        gait.sample(t)


@pytest.mark.parametrize("turns", [1, 50])
def test_a_pure_rotation_by_multiples_of_two_pi_has_a_cycle_displacement(turns):
    target = np.array([0.0, 0.0, 2 * math.pi * turns])
    for cycles in (1, 3, 40):
        g_c = cycle_displacement(target, cycles)
        np.testing.assert_allclose(g_c, [0.0, 0.0, 2 * math.pi * turns / cycles], atol=1e-15)
        np.testing.assert_allclose(se2.power(g_c, cycles), target, atol=1e-12)  # K cycles reach the target


def test_a_turn_while_translating_is_still_refused_and_says_so():
    with pytest.raises(errors.InputError, match="while translating"):
        cycle_displacement(np.array([0.1, 0.0, 2 * math.pi]), 1)


def test_one_full_turn_is_planned_and_verified():
    g = plan(models.purcell(), (0.0, 0.0, 2 * math.pi), cycles=40, intervals=16, starts=1, solver_options={"max_iter": 100})
    assert g.succeeded and g.verification.pose_error_norm < 1e-6
    np.testing.assert_allclose(g.cycle_displacement, [0, 0, 2 * math.pi / 40], atol=1e-7)


@pytest.mark.parametrize("scale", [1e9, 1e300])
def test_a_garbage_iterate_is_a_failed_verification(gait, scale):
    data = gait.to_dict()
    data["node_shapes"] = (np.asarray(data["node_shapes"]) * scale).tolist()
    g = Gait.from_dict(data)
    v = verify(g)
    assert not v.passed and math.isnan(v.pose_error_norm) and "integration failed" in v.integrator


def test_bounds_wider_than_the_models_are_refused_on_the_api_as_in_files():
    # the model is valid within its bounds only, and verification checks them: a gait planned
    # beyond them would fail it after every refinement
    with pytest.raises(errors.InputError, match="lower of sigma = -1e\\+09 is outside the model's bounds"):
        Planner(models.stretching(), lower=(-1e9, -1e9, -1e9), upper=(1e9, 1e9, 1e9))
    sw = models.purcell()
    with pytest.raises(errors.InputError, match="upper of alpha_1 = .* is outside the model's bounds"):
        Planner(sw, upper=sw.upper + 0.3)


@pytest.mark.parametrize("line", ["[gait.lower]\nsigma = -1e300\n", "[gait.upper]\nsigma = 1e300\n", "[gait.upper]\ngamma_plus = 10\n"])
def test_file_bounds_outside_the_model_are_refused(tmp_path, capsys, line):
    from hostile import run_cli, write
    from gaitopt.problem_file import load_problem

    path = write(tmp_path, 'model = "stretching"\n[target]\nx = 0.05\n' + line)
    with pytest.raises(errors.ProblemFileError, match="is outside the model's bounds"):
        load_problem(path)
    assert "outside the model's bounds" in run_cli(["plan", path, "--quiet"], capsys, 2)


@pytest.mark.parametrize(
    "option, value", [("intervals", 10**6), ("cycles", 10**6), ("starts", 1000), ("refine", 100), ("threads", 1000)]
)
def test_the_documented_size_limits_hold_for_the_api(option, value):
    with pytest.raises(errors.InputError, match=rf"{option} = {value} is above the limit \d+ \(gaitopt.limits\)"):
        Planner(models.stretching(), **{option: value})


# ------------------------------------------------------------------ a hostile user's review (session 8)
@pytest.mark.parametrize(
    "build, message",
    [
        (lambda sw: Planner(sw, objective="displacement", max_rate=2.0, direction=np.array([1 + 1j, 0, 0])), "direction must be 3 finite weights on \\(x, y, theta\\) or None, got"),
        (lambda sw: Planner(sw, objective="displacement", max_rate=2.0, direction=["1", "0", "0"]), "direction must be 3 finite weights on \\(x, y, theta\\) or None, got"),
        (lambda sw: Planner(sw, objective="displacement", max_rate=2.0, direction=[True, False, False]), "direction must be 3 finite weights on \\(x, y, theta\\) or None, got"),
        (lambda sw: Planner(sw, objective="displacement", max_rate=2.0, direction=[1.0, True, 0]), "direction must be 3 finite weights on \\(x, y, theta\\) or None, got"),  # upcast by numpy
        (lambda sw: Planner(sw, start=["0.1", "0"]), "start must be 2 numbers"),
        (lambda sw: Planner(sw, objective="displacement", direction=(1, 0, 0), max_energy=True), "max_energy must be a positive number"),
        (lambda sw: Planner(sw, objective="displacement", direction=(1, 0, 0), max_energy="2"), "max_energy must be a positive number"),
        (lambda sw: Planner(sw, duration="1"), "duration must be a positive number"),
        (lambda sw: Planner(sw, duration=True), "duration must be a positive number"),
    ],
)
def test_numbers_numpy_would_convert_silently_are_refused(build, message):
    # complex (the imaginary part dropped with a warning), strings and booleans (float() takes them)
    with pytest.raises(errors.InputError, match=message):
        build(models.purcell())


def test_real_numbers_of_any_type_are_accepted():
    from decimal import Decimal
    from fractions import Fraction

    pb = Planner(models.purcell(), objective="displacement", max_rate=2.0, direction=[Fraction(1), Decimal(0), np.float32(0)]).problem
    np.testing.assert_array_equal(pb.direction, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(validate_target(np.array([0.5, 0, 0], dtype=object)), [0.5, 0.0, 0.0])


def test_a_target_the_objective_does_not_take_is_refused_before_the_nlp_is_built(monkeypatch):
    from gaitopt import planner

    def no_build(*args, **kwargs):
        raise RuntimeError("the NLP was built")

    monkeypatch.setattr(planner._Stage, "__init__", no_build)
    with pytest.raises(errors.InputError, match="takes no target"):
        plan(models.nlink(), (0.1, 0.0, 0.0), objective="efficiency")
    with pytest.raises(errors.InputError, match="needs a target pose"):
        plan(models.nlink(), None, objective="energy")
