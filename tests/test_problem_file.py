"""Problem files: every key validated, whitelisted arithmetic, the shipped problems."""

import math
from pathlib import Path

import numpy as np
import pytest

from gaitopt import Status, errors
from gaitopt._arithmetic import parse_number
from gaitopt.problem_file import load_problem, solve_problem

PROBLEMS = sorted((Path(__file__).resolve().parents[1] / "problems").glob("*.toml"))


def write(tmp_path, text, name="p.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


BASE = 'model = "sliding"\n[variables]\nL = 2.0\n[parameters]\nlength = "L"\n[target]\nx = "0.05*L"\n'


def test_shipped_problems_cover_every_model():
    models_used = {load_problem(p).model for p in PROBLEMS}
    assert {"stretching", "sliding", "growing", "telescopic", "purcell", "nlink", "scallop"} <= models_used
    assert any(load_problem(p).expect == "uncontrollable" for p in PROBLEMS)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_shipped_problems_load_and_behave_as_declared(path):
    pb = load_problem(path)
    if pb.expect == "uncontrollable":
        with pytest.raises(errors.UncontrollableError):
            solve_problem(pb)
        assert "MEANT TO FAIL" in path.read_text()
        return
    if pb.prescribed is not None:  # simulated, not planned: no planner options, and its own status
        g = solve_problem(pb)
        assert g.status is Status.PRESCRIBED and g.verification.passed and g.verification.pose_error_norm < 1e-6
    else:
        g = solve_problem(pb, starts=1)
        assert g.succeeded and g.verification.pose_error_norm < 1e-6
    # the whole dense trajectory keeps the shape bounds, its end too (a free stroke's end is no node)
    shapes = g.sample(np.linspace(0.0, g.cycles * g.duration, 2001))[0]
    lower = np.asarray(pb.planner_options.get("lower", pb.swimmer.lower), float)
    upper = np.asarray(pb.planner_options.get("upper", pb.swimmer.upper), float)
    assert np.all(shapes >= lower - 1e-8) and np.all(shapes <= upper + 1e-8), (shapes.min(axis=0), shapes.max(axis=0))
    if pb.target is not None:  # the displacement and efficiency objectives take none
        np.testing.assert_allclose(g.target, pb.target)


def test_arithmetic_and_variables(tmp_path):
    pb = load_problem(write(tmp_path, BASE + '[gait]\nstart = { sigma = "pi/4", a = "-L/2" }\nduration = "2*pi/pi"\n'))
    assert pb.swimmer.parameters["length"] == 2.0
    assert pb.target == (0.1, 0.0, 0.0)
    assert pb.planner_options["start"] == (math.pi / 4, -1.0)
    assert pb.planner_options["duration"] == 2.0


@pytest.mark.parametrize(
    "extra, match",
    [
        ("colour = 1\n", "unknown key 'colour' in the file; accepted: model, description"),
        ("[gait]\nspeed = 2\n", "unknown key 'speed' in \\[gait\\]; accepted: cycles, duration"),
        ("[discretisation]\nmesh = 2\n", "unknown key 'mesh' in \\[discretisation\\]; accepted: intervals"),
        ("[discretisation]\ncompile = 1\n", "discretisation.compile must be true or false"),
        ("[gait]\nstart = { sigma = 1.0, b = 2 }\n", "unknown key 'b' in gait.start; accepted: sigma, a"),
        ("[gait]\ncycles = 1.5\n", "gait.cycles must be an integer"),
        ("[gait]\nobjective = \"speed\"\n", "unknown objective 'speed'"),
        ("[gait]\nduration = \"fast\"\n", "unknown name 'fast'"),
        ("[gait]\nduration = [true, 2]\n", "expected a number"),
        ("[gait]\nstart = { a = 0.5 }\n", "a = 0.5 is outside the planning bounds"),
        ("[solver]\nmax_iter = [1]\n", "solver.max_iter must be an integer"),
    ],
)
def test_bad_keys_and_values_are_named(tmp_path, extra, match):
    text = BASE.replace('[variables]', extra + '[variables]') if not extra.startswith("[") else BASE + extra
    with pytest.raises(errors.ProblemFileError, match=match):
        load_problem(write(tmp_path, text))


def test_target_keys_and_model_are_checked(tmp_path):
    with pytest.raises(errors.ProblemFileError, match="unknown key 'z' in \\[target\\]; accepted: x, y, theta"):
        load_problem(write(tmp_path, 'model = "sliding"\n[target]\nz = 1\n'))
    with pytest.raises(errors.ProblemFileError, match="unknown model 'eel'"):
        load_problem(write(tmp_path, 'model = "eel"\n[target]\nx = 1\n'))
    with pytest.raises(errors.ProblemFileError, match="missing key 'model'"):
        load_problem(write(tmp_path, '[target]\nx = 1\n'))
    with pytest.raises(errors.ProblemFileError, match="not valid TOML"):
        load_problem(write(tmp_path, 'model = \n'))
    with pytest.raises(errors.ProblemFileError, match="parameters.*no parameter 'colour'"):
        load_problem(write(tmp_path, 'model = "sliding"\n[parameters]\ncolour = 1\n[target]\nx = 1\n'))


@pytest.mark.parametrize(
    "text",
    ["__import__('os').system('echo hacked')", "().__class__", "open('x')", "[1, 2]", "L if 1 else 2", "lambda: 1", "9**999"],
)
def test_expressions_are_never_evaluated_as_python(text):
    with pytest.raises(errors.InputError):
        parse_number(text, name="x", variables={"L": 1.0})


def test_parse_number_whitelist():
    assert parse_number("pi/4") == pytest.approx(math.pi / 4)
    assert parse_number("-L/2", variables={"L": 3.0}) == -1.5
    assert parse_number("2**3 - 1e-1") == pytest.approx(7.9)
    assert parse_number(5) == 5.0
    with pytest.raises(errors.InputError, match="division by zero"):
        parse_number("1/0")
    with pytest.raises(errors.InputError, match="unknown name 'M'"):
        parse_number("M/2", variables={"L": 1.0})
