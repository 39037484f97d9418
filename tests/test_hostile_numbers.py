"""Issue 16, kind 7: the arithmetic parser has limits (length, depth, size, real values), and
every failure in a problem or sweep file is a ProblemFileError naming the key."""

import math

import pytest

from gaitopt import errors
from gaitopt._arithmetic import MAX_DEPTH, MAX_LENGTH, parse_number
from gaitopt.problem_file import load_problem
from gaitopt.sweeps import load_sweep

from hostile import BASE, run_cli, with_table, write

BAD = [
    ('"(-8)**(1/3)"', "has no real value"),
    ('"' + "-" * 1000 + '1"', "too long"),
    ('"' + "+".join(["1"] * 2000) + '"', "too long"),
    ('"' + "+".join(["1"] * (MAX_DEPTH + 5)) + '"', "nested too deeply"),
    ('"' + "-" * (MAX_DEPTH + 5) + '1"', "nested too deeply"),
    ('"' + "1" * 400 + '"', "too long"),
    ('"' + "9" * 160 + '**2"', "overflow"),
    ('"' + "x" * 100_000 + '"', "too long"),
    ('"1 +"', "not a number or arithmetic expression"),
    ('"1\\u0000"', "not a number or arithmetic expression"),
    ('"2**64**2"', "exponent 4096"),
    ('"1e308*10"', "not finite"),
    ('"1/0"', "division by zero"),
    ('"1j"', "uses something other than numbers"),
    ('"__import__(\'os\')"', "uses something other than numbers"),
    ('"nan"', "unknown name 'nan'"),
    ("nan", "not finite"),
    ("inf", "not finite"),
]


@pytest.mark.parametrize("value, message", BAD, ids=[m + str(i) for i, (_, m) in enumerate(BAD)])
def test_bad_numbers_in_a_problem_file_name_the_key(tmp_path, capsys, value, message):
    path = write(tmp_path, with_table(BASE, "gait", f"duration = {value}\n"))
    with pytest.raises(errors.ProblemFileError) as info:
        load_problem(path)
    assert "gait.duration" in str(info.value) and message in str(info.value)
    assert str(path) in str(info.value)
    assert "gait.duration" in run_cli(["plan", path, "--quiet"], capsys, 2)


def test_a_huge_toml_integer_names_its_key(tmp_path):
    # TOML limits integers to 64 bits, but Python's reader does not
    path = write(tmp_path, with_table(BASE, "gait", "max_rate = " + "9" * 400 + "\n"))
    with pytest.raises(errors.ProblemFileError, match="gait.max_rate: the integer 9999"):
        load_problem(path)


@pytest.mark.parametrize(
    "table, line, key",
    [
        ("variables", 'L = "(-1)**0.5"\n', "variables.L"),
        ("axes", 'x = ["(-8)**(1/3)"]\n', "axes.x"),
        ("axes", 'x = { from = "' + "1" * 300 + '", to = 1, num = 2 }\n', "axes.x.from"),
        ("axes", 'y = { from = 0, to = "1/0", num = 2 }\n', "axes.y.to"),
    ],
)
def test_bad_numbers_in_a_sweep_file_name_the_key(tmp_path, table, line, key):
    text = 'model = "purcell"\n[variables]\n[axes]\n'
    path = write(tmp_path, with_table(text, table, line), "s.toml")
    with pytest.raises(errors.ProblemFileError) as info:
        load_sweep(path)
    assert key in str(info.value) and str(path) in str(info.value)


def test_the_limits_leave_ordinary_expressions_alone():
    assert parse_number("-L/2 + 2*pi/4 - e**2", variables={"L": 1.0}) == pytest.approx(-0.5 + math.pi / 2 - math.e**2)
    assert parse_number("+".join(["1"] * (MAX_DEPTH - 1))) == MAX_DEPTH - 1
    assert parse_number("(" * 90 + "1" + ")" * 90) == 1.0
    assert parse_number("9" * 150) == float("9" * 150)  # big, but a float
    assert parse_number(10**300) == 1e300
    assert len("9" * 150) < MAX_LENGTH


def test_pi_and_e_cannot_be_redefined(tmp_path):
    path = write(tmp_path, BASE + '[variables]\npi = 3\n')
    with pytest.raises(errors.ProblemFileError, match="variable name 'pi'"):
        load_problem(path)


@pytest.mark.parametrize("line, message", [
    ("x = 1e308", "target (x, y) = (1e+308, 0) is 5e+307 body lengths away (a body length is 2): at most 100 per cycle"),
    ("y = -250", "target (x, y) = (0, -250) is 125 body lengths away"),
    ("theta = 1e10", "target theta = 1e+10 rad turns more than 100 rad per cycle over 1 cycle(s)"),
])
def test_a_target_beyond_any_gait_is_refused_before_anything_is_built(tmp_path, capsys, line, message):
    # x = 1e308 overflowed into a page of NaN warnings; theta = 1e10 ran IPOPT for 48 s
    path = write(tmp_path, f'model = "stretching"\n[target]\n{line}\n')
    with pytest.raises(errors.ProblemFileError) as info:
        load_problem(path)  # the file is refused as it is read, before a planner exists
    assert message in str(info.value)
    assert message in run_cli(["plan", path, "--quiet"], capsys, 2)


def test_a_sweep_grid_beyond_any_gait_is_refused_when_loaded(tmp_path):
    path = write(tmp_path, 'model = "stretching"\n[axes]\nx = [0.01, 1e308]\n', "s.toml")
    with pytest.raises(errors.ProblemFileError, match="5e\\+307 body lengths away"):
        load_sweep(path)


def test_the_target_limit_grows_with_the_cycles():
    import gaitopt
    from gaitopt import models

    with pytest.raises(errors.InputError, match="at most 100 per cycle over 2 cycle"):
        gaitopt.plan(models.stretching(), (401.0, 0.0, 0.0), cycles=2)
    with pytest.raises(errors.InputError, match="turns more than 100 rad per cycle over 3 cycle"):
        gaitopt.Planner(models.stretching(), cycles=3, intervals=8, starts=1).solve((0.0, 0.0, -301.0))


def test_a_description_with_control_characters_is_refused(tmp_path, capsys):
    # the CLI prints the description: a data file's escape sequences must not reach the terminal
    path = write(tmp_path, 'model = "stretching"\ndescription = "\\u001b[31mRED\\u0007"\n[target]\nx = 0.01\n')
    assert "description must be printable text (newlines and tabs allowed), got the control character '\\x1b'" in run_cli(["plan", path, "--quiet"], capsys, 2)
    # other characters that are not printable ASCII are text: a no-break space, a zero-width joiner
    path = write(tmp_path, 'model = "stretching"\ndescription = "0.5\\u00a0BL \\u200d"\n[target]\nx = 0.01\n')
    assert load_problem(path).description == "0.5\u00a0BL \u200d"


def test_check_names_its_depth_as_on_the_command_line(capsys):
    assert "--depth must be an integer in 2..6, got 0" in run_cli(["check", "stretching", "--depth", "0"], capsys, 2)
    assert "--depth must be an integer in 1..6, got 7" in run_cli(["brackets", "stretching", "--depth", "7"], capsys, 2)


@pytest.mark.parametrize("value", ["\u00b2", "\u2460"])
def test_a_unicode_digit_for_an_integer_parameter_is_an_input_error(capsys, value):
    # str.isdigit() takes a superscript two, int() does not: it was a ValueError traceback
    assert "is not a number or arithmetic expression" in run_cli(["check", "nlink", "--param", f"n={value}"], capsys, 2)
