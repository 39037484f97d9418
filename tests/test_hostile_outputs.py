"""Issue 16, kind 9: outputs are checked before any solve, a closed pipe is quiet, and no
output may overwrite the command's input file."""

import subprocess
import sys
from pathlib import Path

import pytest

import gaitopt.problem_file
from gaitopt import sweeps

from hostile import BASE, run_cli, write

ROOT = Path(__file__).resolve().parents[1]
SWEEP = 'model = "purcell"\n[axes]\nx = [0.01, 0.02]\n[discretisation]\nintervals = 12\nstarts = 1\ncompile = false\n'


@pytest.fixture()
def no_solve(monkeypatch):
    """Fail loudly if a command starts planning."""

    def refuse(*args, **kwargs):
        raise AssertionError("planning started before the outputs were checked")

    monkeypatch.setattr(gaitopt.problem_file.ProblemFile, "planner", refuse)
    monkeypatch.setattr(sweeps, "sweep", refuse)


@pytest.mark.parametrize(
    "option, value, message",
    [
        ("--json", "missing/g.json", "the directory"),
        ("--json", ".", "is a directory"),
        ("--plot", "x.xyz", "cannot write a .xyz; accepted: "),
        ("--plot", "x", "cannot write a file without extension"),
        ("--plot", "missing/x.png", "does not exist"),
        ("--animate", "x.txt", "animation file must end in .gif or .mp4"),
        ("--json", "p.toml", "is the input file"),
    ],
)
def test_plan_checks_outputs_before_solving(tmp_path, capsys, monkeypatch, no_solve, option, value, message):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, BASE)
    before = sorted(p.name for p in tmp_path.iterdir())
    err = run_cli(["plan", "p.toml", "--quiet", option, value], capsys, 2)
    assert option in err and message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert (tmp_path / "p.toml").read_text() == BASE


def test_two_outputs_to_one_file(tmp_path, capsys, no_solve):
    path = write(tmp_path, BASE)
    out = tmp_path / "a.png"
    assert "both write" in run_cli(["plan", path, "--quiet", "--json", out, "--plot", out], capsys, 2)


@pytest.mark.parametrize(
    "out, message",
    [(".", "is a directory"), ("s.toml", "is the input file"), ("missing/r.jsonl", "does not exist")],
)
def test_sweep_checks_its_results_file_first(tmp_path, capsys, monkeypatch, no_solve, out, message):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, SWEEP, "s.toml")
    err = run_cli(["sweep", "s.toml", "--out", out, "--workers", "1", "--quiet"], capsys, 2)
    assert "--out" in err and message in err
    assert (tmp_path / "s.toml").read_text() == SWEEP


def test_atlas_checks_its_figure_first(tmp_path, capsys):
    results = tmp_path / "r.jsonl"
    results.write_text("")
    assert "cannot write a .jsonl" in run_cli(["atlas", results, "--plot", results], capsys, 2)
    (tmp_path / "d.png").mkdir()
    assert "is a directory" in run_cli(["atlas", results, "--plot", tmp_path / "d.png"], capsys, 2)


def _closed_stdout(args, cwd):
    proc = subprocess.Popen([sys.executable, "-m", "gaitopt", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=cwd)
    proc.stdout.close()  # the reader is gone before the first line (like `| head -0`)
    err = proc.stderr.read().decode()
    return proc.wait(), err


def test_a_closed_pipe_is_quiet_and_loses_no_file(tmp_path):
    path = write(tmp_path, BASE)
    out = tmp_path / "g.json"
    code, err = _closed_stdout(["plan", path, "--quiet", "--json", out], ROOT)
    assert "Traceback" not in err and "BrokenPipe" not in err and err == ""
    assert code == 1 and out.exists() and out.stat().st_size > 1000


def test_a_closed_pipe_on_a_listing_is_quiet():
    code, err = _closed_stdout(["models"], ROOT)
    assert code == 1 and err == ""


def test_sweep_restart_leaves_a_file_that_is_not_a_results_file_alone(tmp_path, capsys):
    spec = write(tmp_path, SWEEP, "s.toml")
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\n")
    err = run_cli(["sweep", spec, "--out", notes, "--restart", "--workers", 1, "--quiet"], capsys, 2)
    assert "line 1 is not one JSON object" in err
    assert notes.read_text() == "my notes\n"


@pytest.fixture()
def no_shape_space(monkeypatch):
    """Fail loudly if the shape-space grid starts being computed."""
    import gaitopt.shapespace

    def refuse(*args, **kwargs):
        raise AssertionError("the grid was computed before the arguments were checked")

    monkeypatch.setattr(gaitopt.shapespace, "shape_space", refuse)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--plot", "/nonexistent/x.png"], "the directory '/nonexistent' does not exist"),
        (["--plot", "{tmp}/out.txt"], "cannot write a .txt"),
        (["--plot", "{tmp}/out"], "cannot write a file without extension"),  # matplotlib wrote out.png and said 'wrote out'
        (["--plot", "{tmp}/a.png", "--dpi", "0"], "--dpi must be an integer in 1..1200, got 0"),
        (["--plot", "{tmp}/a.png", "--grid", "100000"], "--grid must be an integer in 5..501 (points per axis), got 100000"),
        (["--plot", "{tmp}/a.png", "--figure", "trajectory"], "--figure trajectory draws a gait: give --gait"),
    ],
)
def test_shape_space_checks_its_arguments_before_the_grid(tmp_path, capsys, no_shape_space, extra, message):
    argv = ["shape-space", "purcell"] + [a.format(tmp=tmp_path) for a in extra]
    assert message in run_cli(argv, capsys, 2)


def test_experiments_refuse_a_file_as_their_directory_before_running(tmp_path, capsys, monkeypatch):
    from gaitopt import experiments

    monkeypatch.setattr(experiments, "run_all", lambda: (_ for _ in ()).throw(AssertionError("the experiments ran")))
    path = write(tmp_path, "not a directory", "g.json")
    assert "is a file; give a directory" in run_cli(["experiments", "--out", path], capsys, 2)
    assert "is a file, so no directory can be made under it" in run_cli(["experiments", "--out", path / "sub"], capsys, 2)


def test_shape_space_refuses_a_variable_fixed_twice(tmp_path, capsys, no_shape_space):
    argv = ["shape-space", "stretching", "--fixed", "gamma_minus=1", "--fixed", "gamma_minus=1.2", "--plot", tmp_path / "a.png"]
    assert "--fixed gamma_minus is given twice (1 and 1.2)" in run_cli(argv, capsys, 2)  # the last one silently won


def test_shape_space_hints_at_degrees_for_a_fixed_angle_only(tmp_path, capsys):
    """sigma = 90 is an angle given in degrees (its radian value lies inside the bounds); gamma_minus is a length."""
    angle = run_cli(["shape-space", "stretching", "--fixed", "sigma=90", "--plot", tmp_path / "a.png"], capsys, 2)
    assert "fixed sigma = 90 is outside its bounds" in angle and "90 degrees is 1.5708, which is inside" in angle
    length = run_cli(["shape-space", "stretching", "--fixed", "gamma_minus=90", "--plot", tmp_path / "a.png"], capsys, 2)
    assert "fixed gamma_minus = 90 is outside its bounds [0.5, 1.5]" in length and "degrees" not in length
