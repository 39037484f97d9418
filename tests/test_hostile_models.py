"""Issue 16, kind 12: extreme model parameters are refused with their name, or reported as a
non-physical model, never a LinAlgError or OverflowError."""

import re

import numpy as np
import pytest

import gaitopt
from gaitopt import errors, models
from gaitopt.problem_file import load_problem
from gaitopt.sweeps import load_sweep

from hostile import run_cli, write

STRETCHING = 'model = "stretching"\n[parameters]\n{line}\n[target]\nx = 0.01\n[discretisation]\nintervals = 12\nstarts = 1\n'


@pytest.mark.parametrize(
    "line, message",
    [
        ("length = 1e200", "parameters.length = 1e+200 is outside [1e-06, 1e+06]"),
        ("length = 1e-200", "parameters.length = 1e-200 is outside [1e-06, 1e+06]"),
        ("c_perp = 1e300", "parameters.c_perp = 1e+300 is outside"),
        ("c_par = 1e-300", "parameters.c_par = 1e-300 is outside"),
        ("c_par = 1e-5\nc_perp = 1e5", "the drag ratio c_perp / c_par = 1e+10 is outside [0.001, 1000]"),
        ("c_perp = -1", "parameters.c_perp = -1 is outside"),
    ],
)
def test_extreme_parameters_in_a_problem_file(tmp_path, capsys, line, message):
    path = write(tmp_path, STRETCHING.format(line=line))
    with pytest.raises(errors.ProblemFileError) as info:
        load_problem(path)
    assert message in str(info.value)
    assert message in run_cli(["plan", path, "--quiet"], capsys, 2)


def test_extreme_parameters_on_the_command_line(capsys):
    assert "--param.length = 1e+200 is outside" in run_cli(["brackets", "stretching", "--param", "length=1e200"], capsys, 2)


@pytest.mark.parametrize("ratio, shown", [("1e6", "1e+06"), ("-1.0", "-1"), ("0.0", "0")])
def test_extreme_drag_ratio_axis_in_a_sweep(tmp_path, ratio, shown):
    """The message names the axis value written, not the c_perp made of it."""
    path = write(tmp_path, f'model = "stretching"\n[axes]\nx = [0.01]\ndrag_ratio = [2.0, {ratio}]\n', "s.toml")
    with pytest.raises(errors.ProblemFileError, match=f"axes.drag_ratio = {re.escape(shown)} is outside") as info:
        load_sweep(path)
    assert "c_perp" not in str(info.value)


@pytest.mark.parametrize("kwargs, shown", [(dict(length=1e200), "length=1e+200"), (dict(c_perp=1e300), "c_perp=1e+300")])
def test_an_overflowing_model_on_the_api_is_a_model_error(kwargs, shown):
    """The error names the value that overflowed, not the segments' bounds."""
    with pytest.raises(errors.ModelError, match="overflows") as info:
        models.stretching(**kwargs)
    assert shown in str(info.value) and "hi > lo" not in str(info.value)


@pytest.mark.parametrize("name, kwargs, message", [
    ("stretching", dict(c_perp=1e300), "parameters.c_perp = 1e+300 is outside [1e-06, 1e+06]"),
    ("stretching", dict(c_perp=np.float32(1e-30)), "parameters.c_perp = 1e-30 is outside"),
    ("purcell", dict(link_lengths=np.array([1e300, 1.0, 1.0])), "parameters.link_lengths = 1e+300 is outside"),
])
def test_models_create_checks_the_scales_as_a_problem_file_does(name, kwargs, message):
    with pytest.raises(errors.InputError) as info:
        models.create(name, **kwargs)
    assert message in str(info.value)


def test_a_saved_gait_of_any_drag_ratio_loads_again(tmp_path):
    # models.create, which Gait.load rebuilds the model with, takes the ratios the factories take
    # (files refuse c_perp / c_par beyond 1000; the API's models.stretching(c_perp=5000) does not)
    sw = models.stretching(c_perp=5000.0)
    gait = gaitopt.simulate_gait(sw, np.array([[0.8, 1.0, 1.0], [0.9, 1.1, 1.0], [0.8, 1.2, 1.1], [0.8, 1.0, 1.0]]), 1.0)
    gait.save(tmp_path / "g.json")
    again = gaitopt.Gait.load(tmp_path / "g.json")
    assert again.swimmer.parameters["c_perp"] == 5000.0
    assert again.energy == gait.energy


@pytest.mark.parametrize("n", [17, 1000])
def test_the_link_limit_holds_on_the_api_before_anything_is_built(n):
    # n = 1000 used to build its SX chain for minutes
    with pytest.raises(errors.InputError, match=f"n \\(number of links\\) = {n} is above the limit 16"):
        models.nlink(n=n)


@pytest.mark.parametrize("kwargs, message", [
    (dict(link_lengths=1.0), "link_lengths must be 3 positive link lengths, got 1.0"),
    (dict(link_lengths="abc"), "link_lengths must be 3 positive link lengths, got 'abc'"),
    (dict(link_lengths=[1, 2]), "link_lengths must be 3 positive link lengths, got [1, 2]"),
    (dict(reference_shape=0.3), "reference_shape must be 2 joint angles (rad), got 0.3"),
    (dict(reference_shape="ab"), "reference_shape must be 2 joint angles (rad), got 'ab'"),
])
def test_a_number_where_a_list_is_expected_is_an_input_error(kwargs, message):
    with pytest.raises(errors.InputError) as info:
        models.create("purcell", **kwargs)
    assert message in str(info.value)


@pytest.mark.parametrize("line, message", [
    ("link_lengths = 1.0", "link_lengths must be 3 positive link lengths, got 1.0"),
    ("reference_shape = 0.3", "reference_shape must be 2 joint angles (rad), got 0.3"),
    ("c_par = [1]", "c_par must be a positive number, got (1.0,)"),
])
def test_a_number_where_a_list_is_expected_in_a_problem_file(tmp_path, capsys, line, message):
    model = "stretching" if line.startswith("c_par") else "purcell"
    path = write(tmp_path, f'model = "{model}"\n[parameters]\n{line}\n[target]\nx = 0.01\n')
    assert message in run_cli(["plan", path, "--quiet"], capsys, 2)


def test_a_number_for_a_list_on_the_command_line(capsys):
    assert "link_lengths must be 3 positive link lengths, got 1.0" in run_cli(["brackets", "purcell", "--param", "link_lengths=1"], capsys, 2)
    # a list for a drag coefficient beside drag_ratio (which multiplies it) was a TypeError traceback
    assert "--param.c_par must be a positive number, got (1.0, 2.0)" in run_cli(
        ["brackets", "purcell", "--param", "c_par=1,2", "--param", "drag_ratio=2"], capsys, 2
    )


def test_a_list_parameter_on_the_command_line(capsys):
    from gaitopt.cli import main

    tables = []
    for lengths in ("1,1,1", "1,2,1"):
        assert main(["brackets", "purcell", "--param", f"link_lengths={lengths}"]) == 0
        tables.append(capsys.readouterr().out)
    assert main(["brackets", "purcell"]) == 0
    assert capsys.readouterr().out == tables[0]  # all 1: the default model
    assert tables[1] != tables[0]  # a longer central link changes the brackets
    assert "link_lengths must be 3 positive link lengths, got (1.0, 2.0)" in run_cli(["brackets", "purcell", "--param", "link_lengths=1,2"], capsys, 2)
