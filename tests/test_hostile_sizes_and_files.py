"""Issue 16, kinds 8 and 13: documented size limits, checked before anything is built, and
malformed files (not UTF-8, nested too deeply, wrong types, endless) as clear errors."""

import json

import pytest

from gaitopt import errors, limits
from gaitopt.atlas import save as save_atlas
from gaitopt.gait import Gait
from gaitopt.problem_file import load_problem
from gaitopt.sweeps import load_sweep, read_results

from hostile import BASE, run_cli, with_table, write

SWEEP = 'model = "purcell"\n[axes]\nx = [0.01, 0.02]\n'


@pytest.mark.parametrize(
    "table, line, message",
    [
        ("gait", "cycles = 1000000\n", "gait.cycles = 1000000 is above the limit 1000"),
        ("discretisation", "intervals = 1000000\n", "discretisation.intervals = 1000000 is above the limit 2000"),
        ("discretisation", "starts = 100000\n", "discretisation.starts = 100000 is above the limit 64"),
        ("discretisation", "refine = 50\n", "discretisation.refine = 50 is above the limit 4"),
        ("discretisation", "degree = 40\n", "discretisation.degree = 40 is above the limit 9"),
        ("gait", "duration = 1e-9\n", "duration = 1e-09 is outside"),  # 1e300 took 43 s of IPOPT, then printed noise
        ("gait", "duration = [1e-300, 1.0]\n", "duration T_min = 1e-300 is outside"),
    ],
)
def test_problem_sizes_are_limited(tmp_path, capsys, table, line, message):
    path = write(tmp_path, with_table(BASE, table, line))
    with pytest.raises(errors.ProblemFileError, match=message):
        load_problem(path)
    assert message in run_cli(["plan", path, "--quiet"], capsys, 2)


def test_an_nlink_of_200_links_is_refused(tmp_path):
    path = write(tmp_path, 'model = "nlink"\n[parameters]\nn = 200\n[target]\nx = 0.01\n')
    with pytest.raises(errors.ProblemFileError, match="parameters.n = 200 is above the limit 16"):
        load_problem(path)
    path = write(tmp_path, 'model = "nlink"\n[parameters]\nlink_lengths = [' + ", ".join(["1"] * 200) + ']\n[target]\nx = 0.01\n')
    with pytest.raises(errors.ProblemFileError, match="parameters.link_lengths has 200 entries; at most 16"):
        load_problem(path)


@pytest.mark.parametrize(
    "axes, message",
    [
        ("x = { from = 0, to = 1, num = 100000000 }\n", "axes.x.num must be an integer in 1..10000"),
        ("x = [" + ", ".join(["0.01"] * 20000) + "]\n", "axis 'x' has 20000 values; at most 10000"),
        ("x = { from = 0.01, to = 0.02, num = 1000 }\ny = { from = 0, to = 0.01, num = 1000 }\n", "the axes make 1000000 tasks; at most 100000"),
        ("x = [0.01]\ncycles = [5000]\n", "axes.cycles must be integers in 1..1000, got 5000"),
        ("x = [0.01, 0.02, 0.01]\n", "axis 'x' repeats 0.01; give each value once"),  # its tasks ran twice
    ],
)
def test_sweep_sizes_are_limited(tmp_path, capsys, axes, message):
    path = write(tmp_path, 'model = "purcell"\n[axes]\n' + axes, "s.toml")
    with pytest.raises(errors.ProblemFileError, match=message):
        load_sweep(path)
    out = tmp_path / "r.jsonl"
    assert message in run_cli(["sweep", path, "--out", out, "--workers", "1", "--quiet"], capsys, 2)
    assert not out.exists()


def test_endless_and_huge_files_are_refused_at_once(tmp_path, capsys):
    huge = tmp_path / "huge.toml"
    huge.write_text(BASE + "#" * (limits.MAX_FILE_BYTES + 10) + "\n")
    for path in ("/dev/zero", huge):
        with pytest.raises(errors.ProblemFileError, match=f"larger than {limits.MAX_FILE_BYTES} bytes"):
            load_problem(path)
        with pytest.raises(errors.ProblemFileError, match="larger than"):
            load_sweep(path)
    with pytest.raises(errors.InputError, match="gait file '/dev/zero' is larger than"):
        Gait.load("/dev/zero")
    with pytest.raises(errors.ResultsFileError, match="line 1 is longer than"):
        read_results("/dev/zero")
    assert "larger than" in run_cli(["plan", "/dev/zero", "--quiet"], capsys, 2)
    assert "larger than" in run_cli(["verify", "/dev/zero"], capsys, 2)
    assert "longer than" in run_cli(["atlas", "/dev/zero", "--plot", tmp_path / "a.png"], capsys, 2)


@pytest.mark.parametrize("kind", ["problem", "sweep"])
def test_files_that_are_not_utf8(tmp_path, capsys, kind):
    text = (BASE if kind == "problem" else SWEEP).encode() + b'description = "caf\xe9"\n'
    path = tmp_path / "x.toml"
    path.write_bytes(text.replace(b"[target]", b'description = "caf\xe9"\n[target]') if kind == "problem" else
                     b'model = "purcell"\ndescription = "caf\xe9"\n[axes]\nx = [0.01]\n')
    loader = load_problem if kind == "problem" else load_sweep
    with pytest.raises(errors.ProblemFileError, match="not UTF-8 text"):
        loader(path)
    cmd = ["plan", path, "--quiet"] if kind == "problem" else ["sweep", path, "--out", tmp_path / "r.jsonl", "--quiet"]
    assert "not UTF-8" in run_cli(cmd, capsys, 2)


@pytest.mark.parametrize("kind", ["problem", "sweep"])
def test_a_byte_order_mark_is_not_part_of_the_file(tmp_path, kind):
    """Windows editors start UTF-8 files with a byte-order mark: the same file without it, not a TOML error."""
    text = BASE if kind == "problem" else SWEEP
    plain, marked = tmp_path / "plain.toml", tmp_path / "marked.toml"
    plain.write_text(text, encoding="utf-8")
    marked.write_text(text, encoding="utf-8-sig")
    assert marked.read_bytes().startswith(b"\xef\xbb\xbf")
    loader = load_problem if kind == "problem" else load_sweep
    a, b = loader(plain), loader(marked)
    assert (a.model, a.parameters, a.planner_options) == (b.model, b.parameters, b.planner_options)
    assert (a.target == b.target) if kind == "problem" else (a.axes == b.axes)


@pytest.mark.parametrize("value", ['"4"', "4.0", "true"])
def test_a_count_written_as_text_or_a_decimal_is_refused_as_written(tmp_path, value):
    path = write(tmp_path, f'model = "nlink"\n[parameters]\nn = {value}\n[target]\nx = 0.01\n')
    with pytest.raises(errors.ProblemFileError, match="parameters.n must be an integer, written without quotes") as info:
        load_problem(path)
    assert {'"4"': "'4'", "4.0": "4.0", "true": "True"}[value] in str(info.value)


def test_results_file_not_utf8_or_not_rows(tmp_path, capsys):
    r = tmp_path / "r.jsonl"
    r.write_bytes(b'{"id": "a\xff"}\n')
    with pytest.raises(errors.ResultsFileError, match="line 1 is not one JSON object"):
        read_results(r)
    for content, message in (("[1, 2]\n", "line 1 is not a result row"), ('{"x": 1}\n', "line 1 is not a result row"),
                             ('{"id": "a"}\nnot json\n{"id": "b"}\n', "line 2 is not one JSON object")):
        r.write_text(content)
        with pytest.raises(errors.ResultsFileError, match=message):
            read_results(r)
        assert message in run_cli(["atlas", r, "--plot", tmp_path / "a.png"], capsys, 2)
    assert not (tmp_path / "a.png").exists()


@pytest.mark.parametrize(
    "row, message",
    [
        ({"id": "a"}, "row 1 has no 'model'"),
        ({"id": "a", "model": "purcell", "drag_ratio": "2", "cycles": 1, "x": 0, "y": 0, "theta": 0, "status": "optimal"}, "a bad 'drag_ratio'"),
        ({"id": "a", "model": "purcell", "drag_ratio": 2, "cycles": 1.5, "x": 0, "y": 0, "theta": 0, "status": "optimal"}, "a bad 'cycles'"),
    ],
)
def test_atlas_rows_lacking_keys(tmp_path, capsys, row, message):
    r = tmp_path / "r.jsonl"
    r.write_text(json.dumps(row) + "\n")
    with pytest.raises(errors.InputError, match=message):
        save_atlas(r, tmp_path / "a.png")
    assert message in run_cli(["atlas", r, "--plot", tmp_path / "a.png"], capsys, 2)
    assert not (tmp_path / "a.png").exists()


def test_atlas_of_a_missing_or_empty_file(tmp_path, capsys):
    assert "no results file" in run_cli(["atlas", tmp_path / "none.jsonl", "--plot", tmp_path / "a.png"], capsys, 2)
    (tmp_path / "e.jsonl").write_text("")
    assert "no results in" in run_cli(["atlas", tmp_path / "e.jsonl", "--plot", tmp_path / "a.png"], capsys, 2)


@pytest.mark.parametrize(
    "text, message",
    [
        (BASE + "[variables]\nL = [" * 5000 + "1" + "]" * 5000 + "\n", "not valid TOML"),
        (BASE.replace("[target]", "variables = 5\n[target]"), "[variables] must be a table, got 5"),
        (BASE.replace("[target]", "parameters = [1]\n[target]"), "[parameters] must be a table"),
        (BASE.replace("[target]", "[parameters]\nlength = [[1, 2]]\n[target]"), "parameters.length"),
        (BASE.replace("[target]", "model = 5\n[target]") .replace('model = "purcell"\n', ""), "unknown model 5"),
        (BASE.replace("[target]", "description = 5\n[target]"), "description must be a string"),
        (BASE.replace("x = 0.02", "x = [0.02]"), "target.x"),
        (BASE.replace("[target]\nx = 0.02\n", "target = 1\n"), "[target] must be a table"),
    ],
)
def test_malformed_problem_files(tmp_path, capsys, text, message):
    path = write(tmp_path, text)
    with pytest.raises(errors.ProblemFileError) as info:
        load_problem(path)
    assert message in str(info.value)
    run_cli(["plan", path, "--quiet"], capsys, 2)


@pytest.mark.parametrize(
    "text, message",
    [
        ('model = "purcell"\naxes = 5\n', "missing [axes]"),
        ('model = "purcell"\nvariables = 5\n[axes]\nx = [0.01]\n', "[variables] must be a table"),
        ('model = "purcell"\n[axes]\nx = 0.01\n', "axis 'x' must be a list"),
        ('model = "purcell"\n[axes]\nx = [[0.01]]\n', "axes.x"),
        ('model = "purcell"\ndiscretisation = 3\n[axes]\nx = [0.01]\n', "[discretisation] must be a table"),
        ('model = "purcell"\ngait = 3\n[axes]\nx = [0.01]\n', "[gait] must be a table"),
    ],
)
def test_malformed_sweep_files(tmp_path, capsys, text, message):
    path = write(tmp_path, text, "s.toml")
    with pytest.raises(errors.ProblemFileError) as info:
        load_sweep(path)
    assert message in str(info.value)
    run_cli(["sweep", path, "--out", tmp_path / "r.jsonl", "--quiet"], capsys, 2)


def test_a_sweep_does_not_append_to_another_models_results(tmp_path, capsys):
    """The rows of two models in one file were indistinguishable in its atlas."""
    other = tmp_path / "other.jsonl"
    other.write_text(json.dumps({"id": "t1", "model": "stretching", "x": 0.01}) + "\n")
    path = write(tmp_path, 'model = "purcell"\n[axes]\nx = [0.01]\n', "s.toml")
    assert "holds results of another model (stretching), not 'purcell'" in run_cli(["sweep", path, "--out", other, "--quiet"], capsys, 2)
    assert len(other.read_text().splitlines()) == 1  # left alone
