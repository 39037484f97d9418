"""Sweeps: identical results serially, on a process pool and on Dask; interruption and resume; validation."""

import json
import os
from concurrent.futures import ProcessPoolExecutor
import multiprocessing

import numpy as np
import pytest

from gaitopt import errors
from gaitopt.cli import main
from gaitopt.sweeps import load_sweep, read_results, sweep

SPEC = """
model = "purcell"
[axes]
x = [0.01, 0.02]
y = [-0.005, 0.005]
drag_ratio = [1.5, 2.0]
[gait]
cycles = 1
[discretisation]
intervals = 30
starts = 1
chunk = 3
"""


@pytest.fixture()
def spec_file(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SPEC)
    return path


def by_id(rows):
    return {r["id"]: r for r in rows}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    d = tmp_path_factory.mktemp("serial")
    (d / "s.toml").write_text(SPEC)
    return sweep(d / "s.toml", out=d / "serial.jsonl", workers=1, progress=False)


def _same(a, b):
    a, b = by_id(a), by_id(b)
    assert a.keys() == b.keys() and len(a) == 8
    for k in a:
        assert a[k]["status"] == b[k]["status"]
        assert a[k]["energy"] == pytest.approx(b[k]["energy"], abs=1e-8, rel=1e-8)


def test_serial_sweep(serial):
    assert serial.n_tasks == 8 and serial.failed == 0 and len(serial.rows) == 8
    assert {r["worker"] for r in serial.rows} == {os.getpid()}  # workers=1 runs in this process
    rows = read_results(serial.path)
    assert all(r["status"] == "optimal" and r["pose_error"] < 1e-6 for r in rows)
    assert all(r["starts"] >= 1 and r["total_iterations"] >= r["iterations"] > 0 for r in rows)
    assert {r["drag_ratio"] for r in rows} == {1.5, 2.0}
    assert {(r["x"], r["y"]) for r in rows} == {(x, y) for x in (0.01, 0.02) for y in (-0.005, 0.005)}


@pytest.mark.slow  # 6-10 s; the default suite's 5-minute budget (session 11)
def test_process_pool_gives_the_same_results(serial, spec_file, tmp_path):
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        res = sweep(spec_file, out=tmp_path / "pool.jsonl", executor=pool, progress=False)
    _same(serial.rows, read_results(res.path))
    assert os.getpid() not in {r["worker"] for r in res.rows}  # every task ran in a pool process


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_results(serial, spec_file, tmp_path):
    distributed = pytest.importorskip("distributed")  # installed by the test extra
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            res = sweep(spec_file, out=tmp_path / "dask.jsonl", executor=client, progress=False)
    _same(serial.rows, read_results(res.path))


@pytest.mark.slow  # 5-8 s; the default suite's 5-minute budget (session 11)
def test_interrupted_sweep_keeps_finished_tasks_and_resumes(serial, spec_file, tmp_path):
    out = tmp_path / "partial.jsonl"
    seen = []

    def stop_after_five(row):
        seen.append(row["id"])
        if len(seen) == 5:
            raise KeyboardInterrupt  # the user presses Ctrl-C

    with pytest.raises(KeyboardInterrupt):
        sweep(spec_file, out=out, workers=1, progress=False, callback=stop_after_five)
    kept = [r["id"] for r in read_results(out)]
    # every finished task is in the file, by whole chunks: a drag ratio's 4 cells are chunks of 3 and 1, so 3 + 1 + 3
    assert kept[:5] == seen and len(kept) == 7
    ran = []
    res = sweep(spec_file, out=out, workers=1, progress=False, callback=lambda r: ran.append(r["id"]))
    assert res.skipped == 7 and len(ran) == 1 and not set(ran) & set(kept)  # nothing redone
    _same(serial.rows, read_results(out))  # whole chunks rerun: the warm-start chains, and results, are unchanged


@pytest.mark.slow  # the default suite's time: test_hostile_processes.py resumes after a partial last line
def test_truncated_last_line_is_ignored(serial, spec_file, tmp_path):
    out = tmp_path / "cut.jsonl"
    rows = read_results(serial.path)
    out.write_text("".join(json.dumps(r) + "\n" for r in rows[:4]) + '{"id": "abc", "sta')
    res = sweep(spec_file, out=out, workers=1, progress=False)
    assert res.skipped == 4 and len(res.rows) == 4


@pytest.mark.slow
def test_a_failing_task_is_recorded_and_does_not_stop_the_sweep(tmp_path):
    path = tmp_path / "s.toml"
    # the unreachable task first, then one that succeeds after it (each failing task costs a whole search)
    spec = SPEC.replace("x = [0.01, 0.02]", "x = [3.0, 0.01]").replace("y = [-0.005, 0.005]", "y = [0.005]").replace("drag_ratio = [1.5, 2.0]", "drag_ratio = [1.5]")
    path.write_text(spec.replace("starts = 1", "starts = 1\nrefine = 0") + "[solver]\nmax_iter = 40\n")
    res = sweep(path, out=tmp_path / "f.jsonl", workers=1, progress=False)
    rows = read_results(res.path)
    assert len(rows) == 2 and res.failed == 1
    assert [r["status"] for r in rows if r["x"] == 0.01] == ["optimal"]
    assert {r["status"] for r in rows if r["x"] == 3.0} <= {"not_converged", "verification_failed", "error"}


@pytest.mark.parametrize(
    "change, match",
    [
        (("drag_ratio = [1.5, 2.0]", "colour = [1, 2]"), "unknown axis 'colour'; accepted: x, y, theta, drag_ratio, cycles"),
        (("x = [0.01, 0.02]", "x = []"), "axis 'x' is empty"),
        (("x = [0.01, 0.02]", 'x = ["far"]'), "unknown name 'far'"),
        (("x = [0.01, 0.02]", "x = { from = 0, to = 1 }"), "needs exactly the keys from, to, num"),
        (("[gait]", "[gait]\nspeed = 1"), "unknown key 'speed' in \\[gait\\]"),
        (("model = \"purcell\"", "model = \"purcell\"\nextra = 1"), "unknown key 'extra' in the file"),
        (("chunk = 3", "chunk = 3\ncompile = \"yes\""), 'discretisation.compile must be true, false or "auto"'),
    ],
)
def test_bad_sweep_files_are_rejected_before_any_task(tmp_path, change, match):
    path = tmp_path / "bad.toml"
    path.write_text(SPEC.replace(*change))
    with pytest.raises(errors.ProblemFileError, match=match):
        load_sweep(path)


@pytest.mark.parametrize("text, match", [
    ('model = "stretching"\n[axes]\nx = [0.01]\ncycles = [1, 2]\n[gait]\nperiodic = false\n',
     r"cycles must be 1, got 2 \(axes \{'cycles': 2.0\}\)"),
    ('model = "scallop"\n[axes]\nx = [0.01]\n', "scallop is not gait controllable"),
    ('model = "stretching"\n[axes]\nx = [0.01]\n[gait]\nduration = [0.5, 2.0]\n[discretisation]\ncompile = true\n', "compile=True needs a fixed duration"),
    ('model = "stretching"\n[axes]\nx = [0.01]\ntheta = [0.0, 6.283185307179586]\n', r"the grid point \(x, y, theta\) = \(0.01, 0.0, 6.28\d*\) with 1 cycle"),
])
def test_a_combination_the_planner_refuses_is_refused_when_the_sweep_is_loaded(tmp_path, text, match):
    # each was an error record in every task of its group, and the sweep exited 0
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(errors.ProblemFileError, match=match):
        load_sweep(path)


def test_a_cycles_axis_sets_the_target_limit_of_its_groups(tmp_path):
    # 150 rad is more than 100 per cycle over 1 cycle, not over 2: the file's other checks ran with 1
    path = tmp_path / "s.toml"
    path.write_text('model = "purcell"\n[axes]\ntheta = [150.0]\ncycles = [2]\n')
    assert load_sweep(path).axes["cycles"] == (2.0,)
    path.write_text('model = "purcell"\n[axes]\ntheta = [150.0]\ncycles = [1, 2]\n')
    with pytest.raises(errors.ProblemFileError, match="turns more than 100 rad per cycle over 1 cycle"):
        load_sweep(path)


def test_cli_sweep_and_atlas(serial, spec_file, tmp_path, capsys):
    out = tmp_path / "cli.jsonl"
    out.write_text(serial.path.read_text())
    assert main(["sweep", str(spec_file), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert "8 already in" in capsys.readouterr().out  # resumed: nothing to do
    png = tmp_path / "atlas.png"
    assert main(["atlas", str(out), "--plot", str(png)]) == 0
    assert png.stat().st_size > 5000
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2


@pytest.mark.parametrize("panels", [1, 2])
def test_the_atlas_title_fits_its_figure(panels):
    from gaitopt import atlas

    rows = [
        {"model": "purcell", "drag_ratio": 2.0 + k, "cycles": 1, "theta": 0.0, "x": x, "y": y, "status": "optimal", "energy_per_distance": 1.0 + x}
        for k in range(panels) for x in (0.01, 0.02) for y in (0.0, 0.01)
    ]
    fig = atlas.figure(rows)
    fig.draw_without_rendering()
    box = fig._suptitle.get_window_extent()  # matplotlib keeps the suptitle there
    assert box.x0 >= 0 and box.x1 <= fig.bbox.width


def _atlas_row(x, y, value, theta=0.0, parameters=None, status="optimal"):
    return {"model": "sliding", "drag_ratio": 2.0, "cycles": 1, "theta": theta, "x": x, "y": y, "status": status,
            "energy_per_distance": value, "parameters": parameters or {"length": 1.0}}


def test_the_atlas_gives_each_parameter_set_its_panel_and_keeps_uneven_spacing():
    """A length axis was drawn over itself (the last row won), and uneven targets were drawn evenly."""
    from gaitopt import atlas

    rows = [_atlas_row(x, 0.0, 10 * L + x, parameters={"length": L}) for L in (1.0, 2.0) for x in (0.02, 0.03)]
    fig = atlas.figure(rows)
    panels = [ax for ax in fig.axes if ax.get_title().startswith("sliding")]
    assert [ax.get_title().endswith(f"length = {L}") for ax, L in zip(panels, (1.0, 2.0))] == [True, True]
    for ax, L in zip(panels, (1.0, 2.0)):
        np.testing.assert_allclose(ax.collections[0].get_array().compressed(), [10 * L + 0.02, 10 * L + 0.03])

    uneven = [_atlas_row(x, y, 1.0 + x + y) for x in (0.01, 0.02, 0.05) for y in (0.0, 0.01, 0.04)]
    mesh = atlas.figure(uneven).axes[0].collections[0]
    edges = mesh.get_coordinates()  # (rows + 1, cols + 1, 2) cell corners
    # each cell spans halfway to its neighbours, so the targets lie inside their own cells
    for xs, lo, hi in ((np.array([0.01, 0.02, 0.05]), edges[0, :-1, 0], edges[0, 1:, 0]), (np.array([0.0, 0.01, 0.04]), edges[:-1, 0, 1], edges[1:, 0, 1])):
        assert np.all((lo < xs) & (xs < hi))
    np.testing.assert_allclose(edges[0, :, 0], [0.005, 0.015, 0.035, 0.065])  # halfway between 0.01, 0.02, 0.05


def test_the_atlas_leaves_pure_turns_blank_beside_translations():
    """Energy per radian and per length shared one colour scale; a sweep of turns alone keeps them."""
    from gaitopt import atlas

    mixed = [_atlas_row(x, 0.0, v, theta=0.1) for x, v in ((0.0, 3.0), (0.02, 15.0), (0.04, 11.5))]
    fig = atlas.figure(mixed)
    values = fig.axes[0].collections[0].get_array()
    assert np.ma.is_masked(values[0, 0]) or np.isnan(values[0, 0])  # the pure turn, blank
    assert list(np.ma.filled(values, np.nan).ravel()[1:]) == [15.0, 11.5] and "per unit distance" in fig.get_suptitle()
    turns = [_atlas_row(0.0, 0.0, v, theta=t) for t, v in ((0.1, 3.0), (0.2, 2.5))]
    fig = atlas.figure(turns)
    assert "per radian" in fig.get_suptitle()
    assert [float(ax.collections[0].get_array().compressed()[0]) for ax in fig.axes if ax.get_title().startswith("sliding")] == [3.0, 2.5]


def test_the_atlas_scales_pure_turns_apart_orders_panels_by_number_and_refuses_conflicting_rows():
    from gaitopt import atlas

    mixed = [_atlas_row(x, 0.0, v, theta=0.1) for x, v in ((0.0, 3.0), (0.02, 15.0), (0.04, 11.5))]
    mesh = atlas.figure(mixed).axes[0].collections[0]
    assert mesh.get_clim() == (11.5, 15.0)  # the turn's 3.0 (per radian) does not set the scale
    # a panel of pure turns beside one of translations: its own scale, labelled per radian
    rows = [_atlas_row(x, 0.0, v) for x, v in ((0.02, 15.0), (0.04, 11.5))] + [_atlas_row(0.0, 0.0, 2.0, theta=0.2)]
    fig = atlas.figure(rows)
    panels = [ax for ax in fig.axes if ax.get_title().startswith("sliding")]
    (lo1, hi1), (lo2, hi2) = (ax.collections[0].get_clim() for ax in panels)
    assert (lo1, hi1) == (11.5, 15.0) and lo2 <= 2.0 <= hi2 < 11.5  # matplotlib widens a one-value range
    assert "energy per radian (pure turns)" in [ax.get_ylabel() for ax in fig.axes]  # its colour bar
    # panels in numeric order of a parameter axis (as text, 10 came before 2)
    rows = [_atlas_row(0.02, 0.0, L, parameters={"length": L}) for L in (10.0, 2.0, 1.0)]
    titles = [ax.get_title() for ax in atlas.figure(rows).axes if ax.get_title().startswith("sliding")]
    assert [t.rsplit("= ", 1)[1] for t in titles] == ["1.0", "2.0", "10.0"]
    with pytest.raises(errors.InputError, match=r"two rows for the target \(0.02, 0, 0\) of sliding differ"):
        atlas.figure([_atlas_row(0.02, 0.0, 1.0), _atlas_row(0.02, 0.0, 2.0)])
    assert atlas.figure([_atlas_row(0.02, 0.0, 1.0), _atlas_row(0.02, 0.0, 1.0)])  # a repeated task: the same value


def test_a_one_value_atlas_axis_takes_the_other_axis_step_and_a_single_cell_its_own_size():
    """A single y value drew a sliver one length unit wide beside targets 0.01 apart."""
    from gaitopt import atlas

    row_of_x = [_atlas_row(x, 0.0, 1.0 + x) for x in (0.01, 0.02, 0.03)]
    edges = atlas.figure(row_of_x).axes[0].collections[0].get_coordinates()
    np.testing.assert_allclose(edges[:, 0, 1], [-0.005, 0.005])  # y: the x step, centred on y = 0
    one = atlas.figure([_atlas_row(0.04, 0.0, 2.0)]).axes[0].collections[0].get_coordinates()
    np.testing.assert_allclose(one[0, :, 0], [0.02, 0.06])  # a single cell: as wide as its distance from the origin
    np.testing.assert_allclose(one[:, 0, 1], [-0.02, 0.02])
