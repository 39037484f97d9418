"""Section 5 reproductions: behaviours, bracket predictions, and the figures."""

import numpy as np
import pytest

from gaitopt import experiments


@pytest.fixture(scope="module")
def runs():
    return {e.name: e for e in experiments.run_all()}


@pytest.mark.parametrize(
    "name, behaviour",
    [
        ("stretching_conc_loops_printed", "quasi-periodic"),  # errata S1
        ("stretching_conc_loops_text", "drifting"),
        ("stretching_rot_loop_u1_u2", "quasi-periodic"),
        ("stretching_rot_loop_u2_u3", "quasi-periodic"),  # errata S2
        ("sliding_loopk_printed", "quasi-periodic"),  # errata S3
        ("sliding_rot_loop", "quasi-periodic"),
        ("growing_conc_loops_caption", "quasi-periodic"),  # errata S4
        ("growing_conc_loops_text", "drifting"),
        ("growing_rot_loop", "quasi-periodic"),
    ],
)
def test_behaviours(runs, name, behaviour):
    e = runs[name]
    assert e.behaviour == behaviour
    assert e.predicted_behaviour == behaviour
    # the bracket prediction points where the simulation goes (leading order in the loop size)
    d, p = e.cycle_displacement, e.predicted_displacement
    assert d @ p / (np.linalg.norm(d) * np.linalg.norm(p)) > 0.95


def test_drift_is_horizontal_as_the_text_says(runs):
    for name in ("stretching_conc_loops_text", "growing_conc_loops_text"):
        d = runs[name].cycle_displacement
        assert d[0] < 0 and abs(d[1]) < 0.01 * abs(d[0]) and abs(d[2]) < 1e-9


def test_commutator_loop_translates_along_x_with_a_higher_order_rotation(runs):
    e = runs["sliding_loopk_commutator"]
    d, p = e.cycle_displacement, e.predicted_displacement
    assert d[0] == pytest.approx(p[0], rel=0.02)  # [Z_a, [Z_sigma, Z_a]] is x-only
    assert abs(d[1]) < 0.1 * d[0] and abs(d[2]) < 0.2 * d[0]
    assert e.behaviour == "quasi-periodic" and e.orbit_radius > 5  # drift-like: a huge orbit
    assert e.predicted_behaviour == "drifting"


def test_iterates_lie_on_the_predicted_circle(runs):
    e = runs["stretching_rot_loop_u1_u2"]
    ends = e.ends[:, :2]
    gc = e.cycle_displacement
    # centre of the circle through the iterates of a rotation by theta_c about a fixed point
    th = gc[2]
    centre = np.linalg.solve(np.eye(2) - np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]), gc[:2])
    r = np.linalg.norm(ends - centre, axis=1)
    np.testing.assert_allclose(r, e.orbit_radius, rtol=1e-6)


def test_figures_are_written(runs, tmp_path):
    paths = experiments.write_all(tmp_path, list(runs.values()))
    assert len(paths) == len(runs) + 1
    assert all(p.stat().st_size > 2000 for p in paths)
    assert "stretching_conc_loops_printed" in (tmp_path / "experiments.md").read_text()
