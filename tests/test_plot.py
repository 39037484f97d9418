"""Figures render headless (Agg), are non-blank, and are labelled."""

import numpy as np
import pytest
from matplotlib.image import imread

from gaitopt import models, plan, plot


@pytest.fixture(scope="module")
def gaits():
    return {
        2: plan(models.purcell(), (0.02, 0.01, 0.05), cycles=2, starts=1),
        3: plan(models.stretching(), (0.03, 0.0, 0.1), starts=1),
        4: plan(models.nlink(5), (0.02, 0.0, 0.0), starts=1),
    }


def not_blank(path):
    img = imread(str(path))
    return path.stat().st_size > 2000 and float(np.std(img)) > 0.01


@pytest.mark.parametrize("n", [2, 3, 4])
def test_every_figure_renders(n, gaits, tmp_path):
    g = gaits[n]
    for name, fig in (("traj", plot.trajectory(g)), ("loop", plot.shape_loop(g)), ("ts", plot.time_series(g)),
                      ("disp", plot.cycle_displacements(g)), ("summary", plot.summary(g))):
        path = tmp_path / f"{name}.png"
        fig.savefig(path, dpi=60)
        assert not_blank(path), name


def test_labels_units_and_title(gaits):
    g = gaits[2]
    fig = plot.trajectory(g)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x [length]" and ax.get_ylabel() == "y [length]"
    assert ax.get_aspect() == 1.0
    assert "purcell" in ax.get_title() and "target" in ax.get_title()
    loop = plot.shape_loop(g).axes[0]
    assert "[rad]" in loop.get_xlabel()


def test_power_is_the_metric_quadratic_form(gaits):
    g = gaits[3]
    s, u, _ = g.sample([0.3])
    assert plot.power(g.swimmer, s, u)[0] == pytest.approx(u[0] @ g.swimmer.metric(s[0]) @ u[0])


def test_animation(gaits, tmp_path):
    path = plot.animate(gaits[2], tmp_path / "a.gif", frames=12)
    assert path.stat().st_size > 10_000
