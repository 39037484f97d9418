"""What a new user reads when something is off: the CLI and the errors name what they can act on.

Found by a first-hour review (session 9): each message below once named a Python keyword the
CLI has no flag for, a start shape the user never gave, or left out the number that failed.
"""

import json
import math

import numpy as np
import pytest

import gaitopt
from gaitopt import errors, models
from gaitopt.cli import main
from gaitopt.gait import Gait, Status

from hostile import BASE, write


def cli(argv, capsys, code):
    """Run the CLI in-process; assert the exit code and no traceback; return (stdout, stderr)."""
    assert main([str(a) for a in argv]) == code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return captured.out, captured.err


def test_verify_names_the_bounds_the_shapes_leave(saved, tmp_path, capsys):
    data = json.loads(json.dumps(saved))
    data["parameters"]["joint_limit"] = 0.6  # narrower than the gait's joint angles (up to 0.84), wider than s*
    path = tmp_path / "narrow.json"
    path.write_text(json.dumps(data))
    out, _ = cli(["verify", path], capsys, 1)
    assert "bounds           the shapes leave the model's bounds by up to" in out and "FAILED" in out


def test_verify_names_its_own_flags_for_the_stokes_radius(saved, tmp_path, capsys):
    path = tmp_path / "g.json"
    path.write_text(json.dumps(saved))
    assert main(["verify", str(path), "--flow", "stokes"]) == 2
    assert "--flow stokes needs --radius R" in capsys.readouterr().err
    assert main(["verify", str(path), "--radius", "0.01"]) == 2
    assert "--radius applies only to --flow stokes" in capsys.readouterr().err


def test_a_failed_plan_names_the_start_asked_for_not_its_iterate(saved):
    # a failed plan's iterate need not keep its fixed start: the line names the start asked for
    import dataclasses

    from gaitopt.cli import _start_line

    gait = Gait.from_dict(saved)
    shapes = np.array(gait.node_shapes)
    shapes[0, 0] += 0.01  # an iterate that left s0
    moved = dataclasses.replace(gait, node_shapes=shapes)
    s_star = ", ".join(f"{n}={v:.6g}" for n, v in zip(gait.swimmer.shape_names, gait.swimmer.reference_shape))
    assert _start_line(moved, None).startswith(f"  start shape   reference shape s* ({s_star});")
    given = (0.4, -0.5)
    assert _start_line(moved, given) == "  start shape   given (alpha_1=0.4, alpha_2=-0.5)"
    assert _start_line(moved, "free").startswith(f"  start shape   free (optimised: alpha_1={shapes[0, 0, 0]:.6g}")
    # the efficiency from a fixed start says why the free start may answer better; not from a free one
    efficient = dataclasses.replace(moved, objective="efficiency")
    why = "from a fixed start the efficiency can grow with repeated strokes (no maximiser in general)"
    assert _start_line(efficient, "reference").endswith(why) and _start_line(efficient, given).endswith(why)
    assert why not in _start_line(efficient, "free") and why not in _start_line(moved, None)
    # the efficiency's default start is free (gaitopt.problem.default_start)
    assert _start_line(efficient, None).startswith("  start shape   free (optimised: ")


def test_a_planning_error_carries_its_gait_and_an_iteration_limit_is_named():
    sw = models.purcell()
    with pytest.raises(errors.PlanningError) as info:
        gaitopt.plan(sw, (0.02, 0.0, 0.0), intervals=12, starts=1, refine=0, search="none", solver_options={"max_iter": 3})
    gait = info.value.gait
    assert isinstance(gait, Gait) and gait.status is Status.NOT_CONVERGED
    text = str(info.value)
    assert text == gait.failure()
    assert "(1 start; best: Maximum_Iterations_Exceeded" in text and "raise max_iter" in text
    assert "is returned" not in text  # nothing is returned when it raises


def test_a_target_turn_of_many_radians_is_called_radians_when_it_fails():
    sw = models.purcell()
    g = gaitopt.plan(sw, (0.0, 0.0, 45.0), intervals=12, starts=1, refine=0, search="none", solver_options={"max_iter": 3}, throw=False)
    assert g.status is Status.NOT_CONVERGED
    assert f"theta is in radians (45 rad is {45 / (2 * math.pi):.3g} turns)" in g.failure()


def test_a_target_free_gait_is_titled_by_the_pose_it_reaches():
    sw = models.purcell()
    prescribed = gaitopt.simulate_gait(sw, gaitopt.Fourier(sw.reference_shape, [[0.2, 0.0]], [[0.0, 0.2]]), 1.0, intervals=16)
    assert prescribed.title().startswith("gait of purcell reaching (x, y, theta) = (")
    assert prescribed.summary().splitlines()[0] == prescribed.title()


@pytest.mark.parametrize(
    "lines, message",
    [("degree = 0", "[discretisation]: degree must be an integer >= 1, got 0"), ('scheme = "gauss"', "[discretisation]: unknown scheme 'gauss'")],
)
def test_discretisation_errors_name_the_file(tmp_path, capsys, lines, message):
    path = write(tmp_path, BASE.replace("[discretisation]\n", f"[discretisation]\n{lines}\n"))
    _, err = cli(["plan", path], capsys, 2)
    assert f"{path}: {message}" in err


def test_a_sweep_refuses_a_prescribed_gait_by_name(tmp_path, capsys):
    path = write(tmp_path, 'model = "purcell"\n[axes]\nx = [0.01]\n[prescribed]\nduration = 1.0\n', "s.toml")
    _, err = cli(["sweep", path, "--out", tmp_path / "s.jsonl"], capsys, 2)
    assert "a [prescribed] gait cannot be swept" in err


@pytest.mark.parametrize("objective", ["displacement", "efficiency"])
def test_a_sweep_refuses_a_target_free_objective_by_name(tmp_path, capsys, objective):
    """It said the file had a [target] to remove, which it did not have."""
    text = f'model = "purcell"\n[axes]\ndrag_ratio = [1.5, 2.0]\n[gait]\nobjective = "{objective}"\nmax_rate = 2.0\ndirection = {{ x = 1.0 }}\n'
    path = write(tmp_path, text, "s.toml")
    _, err = cli(["sweep", path, "--out", tmp_path / "s.jsonl"], capsys, 2)
    assert f"objective '{objective}' takes no target, so it cannot be swept" in err and "remove it" not in err


def test_cli_messages_checked_before_printing(capsys):
    assert main(["brackets", "purcell", "--depth", "0"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "--depth must be an integer in 1..6, got 0" in captured.err
    assert main(["shape-space", "scallop", "--plot", "s.png"]) == 2
    assert "has one shape variable (sigma), so it has no shape-space figure" in capsys.readouterr().err


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"gaitopt {gaitopt.__version__}"


def test_a_gait_of_a_swimmer_of_ones_own_loads_with_that_swimmer(tmp_path):
    import casadi as ca

    def segments(s, eta):
        e = lambda a: ca.vertcat(ca.cos(a), ca.sin(a))  # noqa: E731
        return [gaitopt.Segment(0, 1, eta * e(s[0])), gaitopt.Segment(0, s[1], eta * e(-s[0]))]

    sw = gaitopt.Swimmer("mine", ("sigma", "b"), segments, lower=(0.2, 0.2), upper=(2.9, 2.0), reference_shape=(0.8, 1.0))
    g = gaitopt.simulate_gait(sw, gaitopt.Fourier(sw.reference_shape, [[0.2, 0.0]], [[0.0, 0.2]]), 1.0, intervals=16)
    path = tmp_path / "mine.json"
    g.save(path)
    back = Gait.load(path, swimmer=sw)
    np.testing.assert_array_equal(back.node_shapes, g.node_shapes)
    with pytest.raises(errors.InputError, match=r"Gait.load\(path, swimmer=...\)"):
        Gait.load(path)


def test_the_planner_states_the_defaults_of_its_options():
    from gaitopt.options import Discretisation, SolverOptions

    doc = gaitopt.Planner.__doc__
    d, o = Discretisation(), SolverOptions()
    for text in (f"``intervals`` N (default {d.intervals})", f"``degree`` d (default {d.degree})", f'``"{d.scheme}"``, the default',
                 f"``starts`` (default {o.starts})", f"``check_controllability`` (default {o.check_controllability})",
                 f"``verify_tolerance`` (default {o.verify_tolerance:g})", f"``refine`` (default {o.refine})"):
        assert text in " ".join(doc.split()), text


def test_a_sweep_refuses_zero_workers_before_anything_runs(tmp_path, capsys):
    path = write(tmp_path, 'model = "purcell"\n[axes]\nx = [0.01]\n[discretisation]\nintervals = 12\n', "s.toml")
    out = tmp_path / "s.jsonl"
    _, err = cli(["sweep", path, "--out", out, "--workers", "0"], capsys, 2)
    assert "--workers must be an integer >= 1, got 0" in err and not out.exists()


def test_a_planning_error_survives_a_process_pool(tmp_path):
    import pickle

    g = gaitopt.plan(models.purcell(), (0.02, 0.0, 0.0), intervals=12, starts=1, refine=0, search="none", solver_options={"max_iter": 3}, throw=False)
    err = errors.PlanningError(g.failure(), gait=g)
    back = pickle.loads(pickle.dumps(err))  # as a worker's exception reaches the caller
    assert isinstance(back, errors.PlanningError) and str(back) == str(err) and back.gait is None


@pytest.mark.parametrize(
    "call",
    [
        lambda sw: gaitopt.plan(sw, (0.1, 0.0, 0.0), start=(45.0, -45.0)),
        lambda sw: gaitopt.plan(sw, (0.1, 0.0, 0.0), lower=(-100.0, -100.0)),
        lambda sw: gaitopt.simulate_gait(sw, lambda t: (60.0 * np.sin(2 * np.pi * t), 0.0), 1.0),
        lambda sw: sw.connection((30.0, 0.0)),
    ],
    ids=["start", "lower", "prescribed", "model"],
)
def test_a_shape_angle_given_in_degrees_is_named_as_such(call):
    sw = models.create("purcell")
    with pytest.raises(errors.InputError, match="if that is in degrees: angles are in radians, and .* degrees is") as info:
        call(sw)
    assert "which is inside" in str(info.value)


def test_a_shape_out_of_bounds_in_radians_too_gets_no_degrees_hint():
    sw = models.create("purcell")
    with pytest.raises(errors.ShapeBoundsError) as info:
        gaitopt.plan(sw, (0.1, 0.0, 0.0), start=(4.0, 0.0))  # 4 rad is outside, and 4 degrees is not the slip
    assert "degrees" not in str(info.value)


def test_verify_uses_the_tolerances_the_gait_was_verified_with(tmp_path, capsys):
    """A prescribed gait simulated with tight tolerances (1000 cycles need them) passed, then
    failed `gaitopt verify`, which integrated with the defaults; now the file's own are the default."""
    sw = models.purcell()
    gait = gaitopt.simulate_gait(sw, gaitopt.Fourier([0.0, 0.0], [[0.5, 0.0]], [[0.0, 0.5]]), 1.0, rtol=1e-12, atol=1e-14)
    path = tmp_path / "tight.json"
    gait.save(path)
    out, _ = cli(["verify", path], capsys, 0)
    assert "rtol=1e-12, atol=1e-14" in out and "PASSED at tolerance 1e-06" in out
    out, _ = cli(["verify", path, "--rtol", "1e-9", "--atol", "1e-11", "--tolerance", "1e-5"], capsys, 0)
    assert "rtol=1e-09, atol=1e-11" in out and "PASSED at tolerance 1e-05" in out
    _, err = cli(["verify", path, "--flow", "stokes", "--radius", "0.02", "--atol", "1e-9"], capsys, 2)
    assert "--atol applies only to --flow rft" in err
    loose = gaitopt.simulate_gait(sw, gaitopt.Fourier([0.0, 0.0], [[0.5, 0.0]], [[0.0, 0.5]]), 1.0, verify_tolerance=0.1)
    loose.save(path)
    out, _ = cli(["verify", path], capsys, 0)
    assert "PASSED at tolerance 1e-06" in out  # the file's looser acceptance does not loosen the check


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: models.purcell(joint_limit=120.0), r"joint_limit must lie in \(0, pi\] rad .* 120 degrees is 2\.0944"),
        (lambda: models.nlink(joint_limit=3.5), r"joint_limit must lie in \(0, pi\] rad"),
        (lambda: models.stretching(sigma_range=(15.0, 165.0)), r"sigma_range = .* must lie in \(0, pi\) rad, got 15 .* 15 degrees is 0\.261799"),
        (lambda: models.telescopic(sigma_range=(-3.0, 10.0)), r"must lie in \(0, pi\) rad, got -3 \(beyond, the links lie on or cross"),
    ],
)
def test_model_angles_beyond_their_geometry_are_refused_with_a_degrees_hint(make, words):
    """joint_limit = 120 planned a Purcell swimmer with joints of +-120 rad; sigma_range [-3, 10] let links cross."""
    with pytest.raises(errors.InputError, match=words):
        make()


def test_a_target_turning_by_two_pi_while_translating_is_refused_by_the_file_at_once(tmp_path, capsys):
    """It was refused at solve time, without the file's name, in numpy reprs."""
    path = write(tmp_path, 'model = "purcell"\n[target]\nx = 0.01\ntheta = "2*pi"\n[gait]\ncycles = 2\n', "p.toml")
    with pytest.raises(errors.ProblemFileError, match=r"p.toml: \[target\]: target \(0.01, 0.0, 6.28318\d*\) turns by a non-zero multiple"):
        gaitopt.load_problem(path)
    _, err = cli(["plan", path, "--quiet"], capsys, 2)
    assert "np.float64" not in err and "multiple of 2 pi" in err
    with pytest.raises(errors.InputError, match=r"target \(0.01, 0.0, 6.28318\d*\) turns .* no repeated cycle reaches it"):
        gaitopt.plan(models.purcell(), (0.01, 0.0, 2 * math.pi), cycles=2)
    with pytest.raises(errors.InputError, match="initial loops aim along its logarithm"):  # one cycle: it was a ValueError from se2.log
        gaitopt.plan(models.purcell(), (0.01, 0.0, 2 * math.pi))


def test_plots_of_a_gait_planned_to_no_target_do_not_call_its_pose_a_target():
    from gaitopt import plot

    g = gaitopt.simulate_gait(models.purcell(), gaitopt.Fourier([0.0, 0.0], [[0.5, 0.0]], [[0.0, 0.5]]), 1.0)
    assert not g.has_target
    fig = plot.trajectory(g)
    ax = fig.axes[0]
    assert "reaching (x, y, θ)" in ax.get_title() and "target" not in ax.get_title()
    assert "reached" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert "reaching" in plot.summary(g).get_suptitle()


def test_a_free_end_is_reported_as_not_checked(tmp_path, capsys):
    """A free stroke with a free end printed 'end-shape error 0.00e+00' for a check that never ran."""
    g = gaitopt.plan(models.stretching(), (0.05, 0.0, 0.0), intervals=12, starts=1, periodic=False, end="free", refine=0, throw=False)
    assert "end shape free (not checked)" in g.summary() and "end-shape error" not in g.summary()
    path = tmp_path / "free.json"
    g.save(path)
    out, _ = cli(["verify", path], capsys, 0)
    assert "end shape        free (not checked)" in out
    fixed = gaitopt.plan(models.stretching(), (0.05, 0.0, 0.0), intervals=12, starts=1, periodic=False, end="start", refine=0, throw=False)
    assert "end-shape error" in fixed.summary()


def test_a_target_free_plan_that_fails_gets_a_hint_without_a_target():
    g = gaitopt.plan(models.purcell(), None, objective="displacement", max_rate=2.0, direction=(1, 0, 0),
                     solver_options={"max_iter": 3}, throw=False, starts=1)
    assert g.status is Status.NOT_CONVERGED
    assert "target" not in g.failure() and "raise max_iter" in g.failure() and "max_energy" in g.failure()


def test_a_length_out_of_bounds_gets_no_degrees_hint():
    """gamma_plus is a length: 60 is not '60 degrees'."""
    with pytest.raises(errors.ShapeBoundsError) as info:
        gaitopt.plan(models.stretching(), (0.05, 0.0, 0.0), start=(0.8, 60.0, 1.0))
    assert "gamma_plus = 60" in str(info.value) and "degrees" not in str(info.value)
    with pytest.raises(errors.InputError) as info:  # 180 degrees is pi, which sigma may not reach
        models.stretching(sigma_range=(15.0, 180.0))
    assert "15 degrees is 0.261799" in str(info.value)
    with pytest.raises(errors.InputError) as info:
        models.stretching(sigma_range=(0.2, 180.0))
    assert "degrees" not in str(info.value)
