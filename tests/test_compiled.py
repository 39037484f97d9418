"""Optional compiled C for the per-interval functions: the same gaits, built once, clear errors."""

import numpy as np
import pytest

import gaitopt
from gaitopt import Planner, errors, models


@pytest.mark.slow
@pytest.mark.skipif(not gaitopt._compiled.available(), reason="needs a C compiler")
def test_compiled_planner_gives_the_same_gaits(tmp_path, monkeypatch):
    """Compiled C performs the virtual machine's operations: the same iterates, bit for bit."""
    monkeypatch.setenv("GAITOPT_CACHE", str(tmp_path))
    sw = models.stretching()
    options = dict(starts=1, intervals=20, search="none")  # one start, no screen: the default suite's time
    plain, fast = Planner(sw, **options), Planner(sw, compile=True, **options)
    assert len(list(tmp_path.glob("interval*.so"))) == 4  # equations, Jacobian, gradient, Hessian
    first = None
    for target in [(0.05, 0.0, 0.0), (0.052, 0.004, 0.02)]:  # the second one warm-starts
        a, b = plain.solve(target), fast.solve(target)
        assert b.solver.start == a.solver.start and b.solver.iterations == a.solver.iterations
        assert b.energy == a.energy and b.verification.passed
        np.testing.assert_array_equal(b.node_shapes, a.node_shapes)
        first = first or a
    again = Planner(sw, compile=True, **options)  # loads the cached libraries, compiles nothing
    assert len(list(tmp_path.glob("*.so"))) == 4
    assert again.solve((0.05, 0.0, 0.0)).energy == first.energy


@pytest.mark.skipif(not gaitopt._compiled.available(), reason="needs a C compiler")
def test_concurrent_compiles_of_one_function_build_it_once(tmp_path, monkeypatch):
    """Workers sharing a cache wait for the one compiling a library instead of compiling it too."""
    import threading
    import time

    import casadi as ca

    monkeypatch.setenv("GAITOPT_CACHE", str(tmp_path))
    builds, build = [], gaitopt._compiled._build

    def slow_build(*args):
        builds.append(args[1])
        time.sleep(0.5)  # the other thread asks for the library meanwhile
        build(*args)

    monkeypatch.setattr(gaitopt._compiled, "_build", slow_build)
    x = ca.SX.sym("x", 2)
    f = ca.Function("twice", [x], [2 * x])
    results = [None, None]

    def work(i):
        results[i] = gaitopt._compiled.compile_function(f)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert builds == ["twice"]
    for g in results:
        np.testing.assert_array_equal(np.asarray(g([1.0, -3.0])).ravel(), [2.0, -6.0])


def test_compile_without_a_compiler_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(errors.CompilerError, match="needs a C compiler"):
        Planner(models.stretching(), starts=1, intervals=10, compile=True)


FORWARD = (1.0, 0.0, 0.0)


def test_the_default_compiles_only_the_searches_of_every_loop(monkeypatch):
    """``compile=None``: compiled C for the efficiency and the budgeted displacement, where a C
    compiler is found; never for an energy plan, a rate-bounded displacement or a free duration."""
    sw = models.growing()
    efficiency = dict(objective="efficiency", direction=FORWARD, transverse="zero", intervals=10)
    cases = [
        (efficiency, True),
        (dict(objective="displacement", direction=FORWARD, max_energy=1.0, intervals=10), True),
        (dict(objective="displacement", direction=FORWARD, max_rate=2.0, intervals=10), False),
        (dict(intervals=10), False),
        (dict(objective="time", duration=(0.5, 2.0), max_rate=1.0, intervals=10), False),
    ]
    for options, compiles in cases:
        assert Planner(sw, **options).options.compile is (compiles and gaitopt._compiled.available()), options
    assert Planner(sw, compile=False, **efficiency).options.compile is False  # the caller's choice stands
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CC", raising=False)
    assert Planner(sw, **efficiency).options.compile is False  # no compiler: the virtual machine, no error


@pytest.mark.slow
@pytest.mark.skipif(not gaitopt._compiled.available(), reason="needs a C compiler")
def test_the_compiled_efficiency_search_finds_the_same_gait():
    """The efficiency search compiled by default runs the same IPOPT iterations to the same gait."""
    sw = models.growing()
    options = dict(objective="efficiency", direction=FORWARD, transverse="zero", start="free")
    fast, plain = gaitopt.plan(sw, None, **options), gaitopt.plan(sw, None, compile=False, **options)
    assert [r.iterations for r in fast.solver.runs] == [r.iterations for r in plain.solver.runs]
    assert fast.efficiency() == plain.efficiency() and fast.verification.passed
    np.testing.assert_array_equal(fast.node_shapes, plain.node_shapes)
