"""Issue 16, kinds 5 and 6: a saved gait is checked by one schema check with one clear error,
and `gaitopt verify` checks the stored energy too."""

import json
import math
import os

import numpy as np
import pytest

from gaitopt import errors, models
from gaitopt.gait import Gait
from gaitopt.verification import verify

from hostile import run_cli


def dump(tmp_path, data, name="g.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return path


def changed(data, key, value):
    out = json.loads(json.dumps(data))
    if value is DELETE:
        del out[key]
    else:
        out[key] = value
    return out


DELETE = object()
REQUIRED = ["format", "model", "parameters", "target", "cycles", "duration", "objective", "status", "energy", "effort",
            "intervals", "degree", "scheme", "node_shapes", "node_poses"]


@pytest.mark.parametrize("key", REQUIRED)
def test_a_missing_key_is_named(saved, tmp_path, capsys, key):
    path = dump(tmp_path, changed(saved, key, DELETE))
    with pytest.raises(errors.InputError, match=key if key != "format" else "not a gaitopt gait file"):
        Gait.load(path)
    run_cli(["verify", path], capsys, 2)


def _ragged(d):
    ns = d["node_shapes"]
    ns[0] = ns[0][:-1]
    return ns


BAD_VALUES = [
    ("cycles", 0, "'cycles' must be an integer in 1..1000"),
    ("cycles", 1.5, "'cycles' must be an integer"),
    ("cycles", "1", "'cycles' must be an integer"),
    ("cycles", 10**6, "'cycles' must be an integer in 1..1000"),
    ("duration", 0, "'duration' must be a positive number"),
    ("duration", -1.0, "'duration' must be a positive number"),
    ("duration", math.nan, "'duration' must be a positive number"),
    ("duration", "1", "'duration' must be a positive number"),
    ("energy", math.nan, "'energy' must be a non-negative number"),
    ("energy", -1.0, "'energy' must be a non-negative number"),
    ("target", [0.02, 0.0], "'target' must have shape (3,)"),
    ("target", [0.02, 0.0, "x"], "'target' must be a regular array"),
    ("status", "great", "'status' must be one of optimal, not_converged"),
    ("objective", "speed", "'objective' must be one of energy, effort, time"),
    ("scheme", "chebyshev", "'scheme' must be one of legendre, radau"),
    ("model", "eel", "'model' must be one of"),
    ("model", "nlink", "'parameters' does not build model 'nlink'"),
    ("parameters", {"c_perp": -1.0}, "'parameters' does not build model 'purcell'"),
    ("parameters", {"colour": 1}, "'parameters' does not build model 'purcell'"),
    ("parameters", [1], "'parameters' must be an object"),
    ("intervals", 13, "'node_shapes' must have shape (13, 4, 2)"),
    ("degree", 2, "'node_shapes' must have shape (12, 3, 2)"),
    ("degree", 12, "'degree' must be an integer in 1..9"),
    ("node_shapes", "ragged", "'node_shapes' must be a regular array"),
    ("node_shapes", "nan", "'node_shapes' holds a value that is not finite"),
    ("node_poses", [[1]], "'node_poses' must have shape (12, 4, 3)"),
    ("mesh", "decreasing", "'mesh' must increase from 0 to 1"),
    ("mesh", "nan", "'mesh' holds a value that is not finite"),
    ("mesh", [0.0, 1.0], "'mesh' must have shape (13,)"),
    ("solver", [1], "'solver' must be an object (as Gait.save writes it) or null, got [1]"),
    ("solver", {"runs": 3}, "'solver' is malformed"),
    ("regularization", "lots", "'regularization' must be one of none"),
    ("regularization_weight", -1.0, "'regularization_weight' must be a non-negative number"),
    ("stats", {}, "unknown gait key 'stats'"),
    ("verification", {"passed": "yes", "colour": 1}, "'verification' must be an object with keys among"),
    ("verification", {"pose_error": 1}, "'verification' is malformed"),
    ("extra", 1, "unknown gait key 'extra'"),
    # session 11's review: the verification record's fields were barely checked ("passed": "no" counted as passed)
    ("verification", ("tolerance", "x"), "'verification' is malformed: verification field 'tolerance' must be a positive number, got 'x'"),
    ("verification", ("passed", "no"), "'verification' is malformed: passed must be true or false, got 'no'"),
    ("verification", ("rtol", -1), "'verification' is malformed: verification field 'rtol' must be a positive number, got -1"),
    ("verification", ("pose_error", [1]), "'verification' is malformed: pose_error must be 3 numbers, got [1]"),
    ("verification", ("loop_closure", -1.0), "verification field 'loop_closure' must be a non-negative number (or NaN), got -1.0"),
    # a record that says it passed must meet its own tolerances (a NaN error fails its check)
    ("verification", ("loop_closure", 0.5), "'verification' is malformed: passed is true, but loop_closure 0.5 > "),
    ("verification", ("energy_error", math.nan), "'verification' is malformed: passed is true, but energy_error nan > "),
    ("duration", 1e-300, "gait key 'duration' = 1e-300 is outside [1e-06, 1e+06]"),
    # session 21's hostile user: an edited index of the run that gave the gait raised a bare IndexError in `gaitopt show`
    ("solver", ("chosen", 99), "gait key 'solver.chosen' must be an integer in 0..0 (an index into its 1 runs), got 99"),
    ("solver", ("chosen", -1), "'solver.chosen' must be an integer in 0..0"),
    ("solver", ("chosen", 0.5), "'solver.chosen' must be an integer in 0..0"),
    ("solver", ("chosen", "0"), "'solver.chosen' must be an integer in 0..0 (an index into its 1 runs), got '0'"),
    ("solver", ("chosen", True), "'solver.chosen' must be an integer in 0..0"),
    ("solver", ("runs", []), "gait key 'solver.runs' must list the IPOPT runs, got none"),
    ("solver", ("refined_from", 2.5), "'solver.refined_from' must be a number of intervals (a positive integer) or null, got 2.5"),
    ("solver", ("run", ("objective", "x")), "gait key 'solver.runs' has objective = 'x'; it must be a number"),
    ("solver", ("run", ("iterations", 1.5)), "gait key 'solver.runs' has iterations = 1.5; it must be an integer"),
    ("solver", ("run", ("converged", "yes")), "gait key 'solver.runs' has converged = 'yes'; it must be true or false"),
    ("verification", ("rtol", 5.0), "'verification' is malformed: verification field 'rtol' must be in (0, 1), got 5.0"),
]


@pytest.mark.parametrize("key, value, message", BAD_VALUES, ids=[f"{k}-{i}" for i, (k, _, _) in enumerate(BAD_VALUES)])
def test_a_bad_value_is_named(saved, tmp_path, capsys, key, value, message):
    data = json.loads(json.dumps(saved))
    if value == "ragged":
        value = _ragged(data)
    elif value == "nan" and key == "node_shapes":
        value = data[key]
        value[3][1][0] = math.nan
    elif value == "nan":
        value = [0.0, math.nan] + data[key][2:]
    elif value == "decreasing":
        value = data[key][::-1]
    elif key == "solver" and isinstance(value, tuple) and value[0] == "run":  # a field of its first run
        value = {**data[key], "runs": [{**data[key]["runs"][0], value[1][0]: value[1][1]}, *data[key]["runs"][1:]]}
    elif key in ("verification", "solver") and isinstance(value, tuple):
        value = {**data[key], value[0]: value[1]}
    path = dump(tmp_path, changed(data, key, value))
    with pytest.raises(errors.InputError) as info:
        Gait.load(path)
    assert message in str(info.value) and str(path) in str(info.value)
    assert message in run_cli(["verify", path], capsys, 2)


@pytest.mark.parametrize(
    "content, message",
    [
        (b"[1, 2]", "a gait file holds a JSON object, got list"),
        (b"3", "a gait file holds a JSON object, got int"),
        (b"null", "a gait file holds a JSON object, got NoneType"),
        (b'{"format": "gaitopt.gait/1", "model"', "is not valid JSON"),
        (b"", "is not valid JSON"),
        (b"\xff\xfe{}", "is not UTF-8 text"),
        (b"[" * 100_000 + b"]" * 100_000, "is not valid JSON"),
    ],
)
def test_a_file_that_is_not_a_gait(tmp_path, capsys, content, message):
    path = tmp_path / "g.json"
    path.write_bytes(content)
    with pytest.raises(errors.InputError, match=message):
        Gait.load(path)
    assert message in run_cli(["verify", path], capsys, 2)


def test_unreadable_paths(tmp_path, capsys):
    for path, message in ((tmp_path / "missing.json", "cannot read gait file"), (tmp_path, "cannot read gait file")):
        with pytest.raises(errors.InputError, match=message):
            Gait.load(path)
        assert message in run_cli(["verify", path], capsys, 2)


@pytest.mark.parametrize("path", [2, None, 1.5, "", b"g.json", "a\0b.json"])
def test_a_gait_path_that_is_not_a_path_is_refused_without_side_effects(saved, path):
    # an integer was taken by open() for a file descriptor and closed: Gait.load(2) closed stderr
    gait = Gait.from_dict(saved)
    for call in (lambda: Gait.load(path), lambda: gait.save(path)):
        with pytest.raises(errors.InputError, match="the gait file must be a path"):
            call()
    os.fstat(2)  # still open


def test_a_gait_that_cannot_be_written_names_the_file(saved, tmp_path):
    gait = Gait.from_dict(saved)
    for path in (tmp_path / "missing" / "g.json", tmp_path):
        with pytest.raises(errors.InputError, match=f"cannot write gait file '{path}'"):
            gait.save(path)


def test_top_level_not_a_mapping_in_from_dict():
    with pytest.raises(errors.InputError, match="got list"):
        Gait.from_dict([1])


def test_a_gait_loaded_with_another_model_is_refused(saved, tmp_path):
    path = dump(tmp_path, saved)
    with pytest.raises(errors.InputError, match="planned for 'purcell'"):
        Gait.load(path, swimmer=models.purcell(c_perp=1.5))
    with pytest.raises(errors.InputError, match="not for the given swimmer 'nlink'"):
        Gait.load(path, swimmer=models.nlink(3))
    with pytest.raises(errors.InputError, match="swimmer must be a gaitopt Swimmer"):
        Gait.load(path, swimmer="purcell")
    g = Gait.load(path, swimmer=models.purcell())  # the same model is fine
    assert g == Gait.load(path)


def test_the_round_trip_is_exact(saved, tmp_path):
    g = Gait.from_dict(saved)
    assert g.to_dict() == saved


def test_a_format_1_file_is_still_read_and_checked(saved):
    old = {k: v for k, v in saved.items() if k not in ("solver", "regularization", "regularization_weight")}
    old.update(format="gaitopt.gait/1", iterations=18, build_time=0.1, solve_time=0.1, stats={})
    assert Gait.from_dict(old).energy == saved["energy"]
    with pytest.raises(errors.InputError, match="'stats' must be an object"):
        Gait.from_dict({**old, "stats": [1]})


@pytest.mark.parametrize("energy", [0.1, 2.0, 0.0])
def test_verify_fails_a_wrong_stored_energy(saved, tmp_path, capsys, energy):
    path = dump(tmp_path, changed(saved, "energy", energy))
    v = verify(Gait.load(path))
    assert not v.passed and v.energy_error > 1e-3
    assert v.pose_error_norm < 1e-6  # only the energy is wrong
    assert main_out(["verify", path], capsys, 1).count("FAILED") == 1


def test_the_true_energy_passes(saved, tmp_path, capsys):
    v = verify(Gait.from_dict(saved))
    assert v.passed and v.energy_error < 1e-6
    assert "PASSED" in main_out(["verify", dump(tmp_path, saved)], capsys, 0)


def main_out(argv, capsys, code):
    from gaitopt.cli import main

    assert main([str(a) for a in argv]) == code
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return captured.out


@pytest.mark.parametrize(
    "kwargs, named",
    [
        ({"rtol": -1}, "rtol must be a positive finite number"),
        ({"rtol": 5.0}, "rtol must be in \\(0, 1\\)"),  # as simulate_gait's, before CVODES sees it
        ({"atol": 0}, "atol must be a positive finite number"),
        ({"atol": True}, "atol must be a positive number, got True"),
        ({"tolerance": math.nan}, "tolerance must be a positive finite number"),
        ({"energy_tolerance": "x"}, "energy_tolerance must be a positive number, got 'x'"),
    ],
)
def test_verify_checks_its_arguments(saved, kwargs, named):
    with pytest.raises(errors.InputError, match=named):
        verify(Gait.from_dict(saved), **kwargs)
    with pytest.raises(errors.InputError, match="verify needs a Gait, got dict"):
        verify(saved)


def test_cli_verify_tolerance_must_be_positive(saved, tmp_path, capsys):
    assert "tolerance" in run_cli(["verify", dump(tmp_path, saved), "--tolerance", "-1"], capsys, 2)


def test_a_garbage_iterate_fails_verification_without_an_exception(saved):
    data = json.loads(json.dumps(saved))
    data["node_shapes"] = (np.asarray(data["node_shapes"]) * 1e9).tolist()
    v = verify(Gait.from_dict(data))
    assert not v.passed


def test_show_refuses_a_gait_far_beyond_its_bounds_before_drawing(saved, tmp_path, capsys):
    """A hand-edited shape of 1e200 loaded (a garbage iterate is a gait too) and crashed matplotlib in `gaitopt show`."""
    data = json.loads(json.dumps(saved))
    data["node_shapes"][3][1][0] = 1e200
    path = dump(tmp_path, data)
    message = run_cli(["show", path, "--plot", tmp_path / "g.png"], capsys, 2)
    assert "cannot draw the gait: the gait's alpha_1 ranges over" in message and "1e+200], more than 10 spans beyond" in message
    assert not (tmp_path / "g.png").exists()
    far = Gait.load(path)
    assert not verify(far).passed  # it still loads and fails its verification
    from gaitopt import plot

    for figure in (plot.time_series, plot.trajectory, plot.shape_loop):  # every figure of a gait refuses it alike
        with pytest.raises(errors.InputError, match="cannot draw the gait"):
            figure(far)


def test_an_unsorted_mesh_is_named_by_its_first_step_back(saved, tmp_path):
    data = json.loads(json.dumps(saved))
    data["mesh"][3], data["mesh"][4] = data["mesh"][4], data["mesh"][3]
    with pytest.raises(errors.InputError, match=r"'mesh' must increase from 0 to 1 \(13 values\); mesh\[3\] = 0.3333333333333333 is followed by 0.25$"):
        Gait.load(dump(tmp_path, data))


def test_show_verifies_the_gait_afresh(saved, tmp_path, capsys):
    """`gaitopt show` printed "verified" from the file's own record, also for a gait whose stored energy was edited."""
    data = json.loads(json.dumps(saved))
    assert data["verification"]["passed"]
    edited = dump(tmp_path, changed(data, "energy", 2 * data["energy"]), "edited.json")
    out = main_out(["show", edited, "--plot", tmp_path / "edited.png"], capsys, 0)
    assert "NOT verified" in out and "energy rel. diff 5.0e-01" in out
    out = main_out(["show", dump(tmp_path, data), "--plot", tmp_path / "g.png"], capsys, 0)
    assert "\n  verified " in out


@pytest.mark.parametrize(
    "edits, message",
    [
        ({"objective": "efficiency", "periodic": False}, "'periodic' is false, but objective 'efficiency' is for periodic gaits only"),
        ({"periodic": False, "cycles": 2}, "'periodic' is false, but 'cycles' is 2: a free stroke is one horizon"),
    ],
)
def test_keys_that_no_problem_combines_are_refused(saved, tmp_path, edits, message):
    """An efficiency "free stroke" loaded as one (session 21's hostile user); make_problem refuses both."""
    with pytest.raises(errors.InputError, match=message):
        Gait.load(dump(tmp_path, {**json.loads(json.dumps(saved)), **edits}))


@pytest.mark.parametrize("key, value", [("optimality", "x"), ("solver", 5), ("optimality", [1, 2])])
def test_a_record_that_is_not_an_object_says_what_is_accepted(saved, key, value):
    with pytest.raises(errors.InputError, match=f"gait key '{key}' must be an object \\(as Gait.save writes it\\) or null"):
        Gait.from_dict(changed(saved, key, value))


def test_a_target_beyond_any_gait_is_refused_as_in_a_problem_file(saved):
    # verify overflowed on it (pose error inf, numpy's warnings)
    with pytest.raises(errors.InputError, match="gait key 'target': target \\(x, y\\) = \\(1e\\+308, 0\\)"):
        Gait.from_dict(changed(saved, "target", [1e308, 0.0, 0.0]))


def test_a_target_of_the_wrong_size_says_what_it_holds(saved):
    with pytest.raises(errors.InputError, match=r"gait key 'target' must have shape \(3,\) \(x, y, theta\), got \(1,\)"):
        Gait.from_dict(changed(saved, "target", [0.05]))
