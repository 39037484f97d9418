import os
import tempfile

import numpy as np
import pytest
from hypothesis import settings

# Compiled libraries (gaitopt._compiled) of this test session go to a fresh directory, not the
# user's cache; worker processes started by the tests inherit it, and so do pytest-xdist's
# workers (which share it: the cache is safe for concurrent writers), so each library is compiled once.
if "PYTEST_XDIST_WORKER" not in os.environ:
    os.environ["GAITOPT_CACHE"] = tempfile.mkdtemp(prefix="gaitopt-test-cache-")

settings.register_profile("gaitopt", max_examples=20, deadline=None)
settings.load_profile("gaitopt")


@pytest.fixture(scope="session")
def library():
    """One instance of each library model with default parameters (built once)."""
    from gaitopt import models

    return {name: models.create(name) for name in models.available()}


def random_shapes(sw, k, seed=0, margin=0.05):
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(sw.lower), np.asarray(sw.upper)
    span = hi - lo
    return lo + margin * span + rng.random((k, sw.n_shape)) * (1 - 2 * margin) * span


TARGETS = {"x": (0.05, 0.0, 0.0), "y": (0.0, 0.05, 0.0), "rotation": (0.0, 0.0, 0.3), "combined": (0.03, -0.02, 0.15)}


@pytest.fixture(scope="session")
def planners():
    """One planner per (model, cycles), shared by the test modules."""
    cache = {}

    def get(name, cycles=1, **kw):
        key = (name, cycles, tuple(sorted(kw.items())))
        if key not in cache:
            from gaitopt import Planner, models

            cache[key] = Planner(models.create(name), cycles=cycles, **kw)
        return cache[key]

    return get


@pytest.fixture(scope="session")
def gaits(planners):
    cache = {}

    def get(name, target="combined", cycles=1):
        key = (name, target, cycles)
        if key not in cache:
            cache[key] = planners(name, cycles).solve(TARGETS[target])
        return cache[key]

    return get


@pytest.fixture(scope="session")
def saved(tmp_path_factory):
    """A verified gait of the minimal problem (``hostile.BASE``), as a dictionary (its file's content); not to be mutated."""
    from hostile import BASE

    from gaitopt.problem_file import solve_problem

    path = tmp_path_factory.mktemp("gait") / "p.toml"
    path.write_text(BASE)
    gait = solve_problem(path)
    assert gait.succeeded
    return gait.to_dict()
