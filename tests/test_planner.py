"""The gait planner: periodicity, verified accuracy, bounds, scalings, symmetry, failures, persistence."""

import math

import numpy as np
import pytest

import gaitopt
from gaitopt import Gait, Planner, Status, errors, models, plan, verify

TWO_LINK = ["stretching", "sliding", "growing", "telescopic"]
from conftest import TARGETS


def _check_gait(g, name):
    sw = g.swimmer
    assert g.status is Status.OPTIMAL and g.succeeded
    v = g.verification
    assert v.passed and v.pose_error_norm < 1e-6 and v.loop_closure < 1e-6
    # exact periodicity at the nodes and through the dense sampling
    s0 = np.asarray(sw.reference_shape)
    shapes, controls, poses = g.sample([0.0, g.duration, g.cycles * g.duration])
    np.testing.assert_allclose(shapes[0], s0, atol=1e-9)
    np.testing.assert_allclose(shapes[1], s0, atol=1e-9)
    np.testing.assert_allclose(shapes[2], s0, atol=1e-9)
    np.testing.assert_allclose(poses[0], 0, atol=1e-12)
    np.testing.assert_allclose(poses[2], g.target, atol=1e-7)
    # bounds along the dense trajectory, not only at the nodes
    t = np.linspace(0, g.cycles * g.duration, 20 * g.intervals * g.cycles + 1)
    s, u, _ = g.sample(t)
    assert np.all(s >= sw.lower - 1e-9) and np.all(s <= sw.upper + 1e-9)
    rates = np.array([np.inf if r is None else r for r in sw.max_rate])
    assert np.all(np.abs(u) <= rates + 1e-6)
    # energy recomputed by the independent integration
    assert v.energy == pytest.approx(g.energy, rel=1e-4)


@pytest.mark.parametrize("name", ["stretching", "sliding", "growing", pytest.param("telescopic", marks=pytest.mark.slow), "purcell"])
def test_combined_target_one_cycle(name, gaits):
    _check_gait(gaits(name, "combined", 1), name)


@pytest.mark.parametrize("name", TWO_LINK + ["purcell"])
def test_combined_target_four_cycles(name, gaits):
    g = gaits(name, "combined", 4)
    _check_gait(g, name)
    # K repetitions of the cycle displacement land on the target: a screw motion
    gc = g.cycle_displacement
    np.testing.assert_allclose(gaitopt.se2.power(gc, 4), g.target, atol=1e-8)
    np.testing.assert_allclose(gc, gaitopt.se2.power(g.target, 0.25), atol=1e-8)


@pytest.mark.slow
# the lateral and the pure rotation targets, one cycle, for the whole suite's time (15 min): the
# forward targets of stretching, growing and Purcell are planned by problems/*_forward.toml
# (test_problem_file.py), every model's combined target in one and four cycles (a screw motion) above
@pytest.mark.parametrize("target, cycles", [("y", 1), ("rotation", 1)])
@pytest.mark.parametrize("name", TWO_LINK + ["purcell"])
def test_every_target_every_model(name, target, cycles, gaits):
    _check_gait(gaits(name, target, cycles), name)


def test_stretching_forward_gait(gaits):
    g = gaits("stretching", "x", 1)
    _check_gait(g, "stretching")
    assert g.solver.converged >= 1 and g.solver.starts >= 1
    assert len(g.solver.start_objectives) == g.solver.converged
    assert min(g.solver.start_objectives) == pytest.approx(g.energy, rel=1e-9)


def test_energy_scales_as_one_over_duration():
    # Without rate bounds the path is only reparametrised: E(T) = E(1) / T.
    # (each duration is seeded with the T = 1 gait, so all three reach the same local optimum)
    sw = models.stretching()
    g1 = plan(sw, TARGETS["combined"], starts=2)
    e = {T: plan(sw, TARGETS["combined"], duration=T, initial_guess=g1, starts=1).energy for T in (0.5, 2.0)}
    e[1.0] = g1.energy
    assert e[0.5] == pytest.approx(2 * e[1.0], rel=1e-6)
    assert e[2.0] == pytest.approx(e[1.0] / 2, rel=1e-6)


@pytest.mark.slow  # the default suite's time: test_optimality.py checks the mirror and inverse targets' energies
@pytest.mark.parametrize("name", ["stretching", "telescopic"])
def test_mirror_targets_give_mirrored_gaits(name, planners):
    P = planners(name, 1, starts=1)
    target = np.array([0.03, 0.02, 0.12])
    a = P.solve(target)
    b = planners(name, 1, starts=1, refine=2).solve(target * [1, -1, -1])  # a fresh planner: no warm start
    assert b.energy == pytest.approx(a.energy, rel=1e-6)
    Pm, c = a.swimmer.mirror
    t = np.linspace(0, a.duration, 101)
    np.testing.assert_allclose(b.sample(t)[0], a.sample(t)[0] @ Pm.T + c, atol=1e-5)
    np.testing.assert_allclose(b.sample(t)[2], a.sample(t)[2] * [1, -1, -1], atol=1e-6)


def test_energy_converges_with_the_mesh():
    sw = models.purcell()
    target = (0.02, 0.0, 0.0)  # a smooth, bound-free gait
    # coarse meshes are inaccurate by design here, so they are not held to the verification tolerance
    P = {N: Planner(sw, intervals=N, starts=1, refine=0, verify_tolerance=1.0) for N in (5, 10, 20, 80)}
    g80 = P[80].solve(target)
    energies = {}
    for N in (5, 10, 20):
        energies[N] = P[N].solve(target, initial_guess=g80).energy
    err = np.array([abs(energies[N] - g80.energy) for N in (5, 10, 20)])
    order = np.polyfit(np.log([5, 10, 20]), np.log(err), 1)[0]
    assert np.all(np.diff(err) < 0)
    assert order < -3.0, f"observed order {-order:.2f}"  # Legendre d = 3: high order, reported in benchmarks


def test_growing_regularisation_is_reported(gaits):
    g = gaits("growing", "combined", 1)
    assert g.regularization == "effort_term" and g.regularization_weight > 0
    assert Planner(models.growing(), starts=1, intervals=4).problem.max_rate[1:].tolist() == [2.0, 2.0]  # the default growth-rate bound
    with pytest.raises(errors.InputError, match="singular along b_plus, b_minus"):
        Planner(models.growing(), null_effort=0, max_rate=(None, None, None))
    P = Planner(models.growing(), null_effort=0)  # rate bounds alone are enough
    assert P.problem.regularization.value == "rate_bound"


def test_scallop_is_refused_before_building():
    with pytest.raises(errors.UncontrollableError, match="x-translation, y-translation, rotation") as fixed:
        Planner(models.scallop())
    assert "at s0 = (0.785398,)" in str(fixed.value)
    # a free start is checked at the reference shape, and the message says so (not "s0")
    with pytest.raises(errors.UncontrollableError, match=r"at its reference shape \(0.785398,\) \(the start is free") as free:
        Planner(models.scallop(), objective="efficiency", direction=(1, 0, 0))
    assert "s0" not in str(free.value)


_TIGHT = dict(lower=(math.pi / 4 - 0.02, 0.98, 0.98), upper=(math.pi / 4 + 0.02, 1.02, 1.02))


@pytest.mark.slow  # the screen solves every loop, once and repeated (the target is beyond one stroke), to its limit
def test_unreachable_target_is_not_converged_after_the_screen():
    g = plan(models.stretching(), (0.5, 0.0, 0.0), starts=1, refine=0, solver_options={"max_iter": 60}, throw=False, **_TIGHT)
    assert g.status is Status.NOT_CONVERGED and not g.succeeded  # the screen found nothing either


def test_unreachable_target_fails_with_planning_error():
    sw, tight = models.stretching(), _TIGHT
    with pytest.raises(errors.PlanningError, match="did not converge") as info:  # one start, for the time
        plan(sw, (0.5, 0.0, 0.0), starts=1, refine=0, search="none", solver_options={"max_iter": 60}, **tight)
    assert "constraint violation" in str(info.value) and "Hint" in str(info.value)


def test_initial_guess_from_a_gait_and_warm_start(planners, gaits):
    g = gaits("stretching", "combined", 1)
    P = planners("stretching", 1)
    again = P.solve(TARGETS["combined"], initial_guess=g, starts=1)
    assert again.solver.start == "given gait"
    assert again.energy == pytest.approx(g.energy, rel=1e-7)
    near = P.solve((0.031, -0.02, 0.15), starts=1)
    assert near.solver.start == "warm start" and near.solver.iterations < g.solver.iterations


def _row_of_targets(P):
    """Solve a row of targets across x = 0, where the optimal loop changes family."""
    return [P.solve((x, -0.04, 0.0)) for x in np.linspace(-0.04, 0.04, 12)]


@pytest.mark.slow  # 5-8 s; the default suite's 5-minute budget (session 11)
def test_a_warm_start_that_lost_its_branch_gives_way_to_a_loop(monkeypatch):
    """Without the secant predictor, capped warm starts across x = 0 fall back on a fresh loop."""
    monkeypatch.setattr(gaitopt.planner, "_SECANT_MIN_COS", 2.0)  # no step is ever collinear enough
    fallbacks = 0
    for g in _row_of_targets(Planner(models.stretching(), starts=1)):
        assert g.status is Status.OPTIMAL and g.verification.passed
        labels, iters = g.solver.start_labels, g.solver.iterations_per_start
        if labels[0] == "warm start":
            assert iters[0] <= 50
            if len(labels) > 1:
                fallbacks += 1
                assert g.solver.start != "warm start" and g.solver.converged == 1
    assert fallbacks >= 1


def test_objective_decade_brings_small_objectives_to_order_one():
    from gaitopt.planner import objective_decade

    assert [objective_decade(f) for f in (0.036, 0.3, 1.77, 10.5, 4e-4, -0.036, 0.0, float("nan"))] == [1, 1, 0, 0, 3, 1, 0, 0]
    for f in np.geomspace(1e-6, 0.3, 25):
        assert 0.3 <= 10 ** objective_decade(f) * f < 3.2


def test_scaled_warm_starts_find_the_cold_optimum():
    """Growing energies are ~0.03: warm starts scale the objective; the optimum must not move."""
    sw = models.growing()
    target = np.array([0.1, 0.0, 0.0])
    P = Planner(sw, starts=1)
    first = P.solve(target)
    assert first.solver.start != "warm start"
    warm = P.solve(target * 1.05)
    assert warm.solver.start == "warm start" and 1 in P._stage.warm_solvers
    cold = plan(sw, target * 1.05, starts=1, initial_guess=warm)  # a cold solve from the same gait
    assert warm.verification.passed and cold.verification.passed
    objective = [g.solver.start_objectives[0] for g in (warm, cold)]  # energy plus the small effort term
    assert objective[0] <= objective[1] * (1 + 1e-9)
    assert warm.energy == pytest.approx(cold.energy, rel=1e-6)  # the split between the two is flat to ~1e-7


@pytest.mark.slow  # the default suite's time; warm starts stay in it (test_initial_guess_from_a_gait_and_warm_start)
def test_secant_predictor_follows_a_row_of_targets(monkeypatch):
    """Extrapolating the last two solutions along a row: fewer iterations, the same gaits."""
    with_secant = _row_of_targets(Planner(models.stretching(), starts=1))
    monkeypatch.setattr(gaitopt.planner, "_SECANT_MIN_COS", 2.0)
    without = _row_of_targets(Planner(models.stretching(), starts=1))
    assert all(g.status is Status.OPTIMAL and g.verification.passed for g in with_secant)
    assert all(g.solver.start_labels == ["warm start"] for g in with_secant[1:])  # no fallback needed
    total = [sum(sum(g.solver.iterations_per_start) for g in run) for run in (with_secant, without)]
    assert total[0] < 0.9 * total[1]  # measured: 186 against 255
    for a, b in zip(with_secant, without):
        assert a.energy == pytest.approx(b.energy, rel=1e-6)


@pytest.mark.slow  # the default suite's time: the sliding swimmer's efficiency (test_problem_forms.py) refines by default
def test_refinement_is_local_to_the_kinks(tmp_path):
    """Sliding forward rides its slide-rate bound: the mesh is refined around the kink only."""
    sw = models.sliding()
    coarse = plan(sw, (0.05 * sw.length_scale, 0.0, 0.0), starts=1, refine=0, throw=False)
    assert coarse.status is Status.VERIFICATION_FAILED
    defects = gaitopt.verification.interval_defects(coarse)
    assert defects.sum() == pytest.approx(coarse.verification.pose_error_norm, rel=0.5)  # local errors add up
    g = plan(sw, (0.05 * sw.length_scale, 0.0, 0.0), starts=1)
    _check_gait(g, "sliding")
    assert g.solver.refined_from == 40 and 40 < g.intervals < 80
    widths = np.diff(g.mesh)
    worst = np.argmax(defects)
    assert widths.min() < 1 / 80 and widths.max() == pytest.approx(1 / 40)
    k = np.searchsorted(g.mesh, (worst + 0.5) / 40) - 1
    assert widths[k] == pytest.approx(widths.min())  # the smallest intervals sit where the coarse error was
    path = tmp_path / "refined.json"
    g.save(path)
    again = Gait.load(path)
    assert again == g
    np.testing.assert_array_equal(again.mesh, g.mesh)
    assert verify(again).pose_error == g.verification.pose_error


def test_an_integrator_failure_while_refining_is_a_failed_verification(monkeypatch):
    """CVODES giving up on the failed gait's intervals ends the refinement; the gait keeps its failed status."""
    from gaitopt import planner as planner_module

    def give_up(gait):
        raise RuntimeError("CVODES: the corrector convergence test failed repeatedly")

    monkeypatch.setattr(planner_module, "interval_defects", give_up)
    sw = models.sliding()
    target = (0.05 * sw.length_scale, 0.0, 0.0)  # fails verification on 40 intervals (see above)
    g = plan(sw, target, starts=1, throw=False)
    assert g.status is Status.VERIFICATION_FAILED and g.intervals == 40
    with pytest.raises(errors.PlanningError, match="verification"):
        plan(sw, target, starts=1)


def test_refined_mesh_and_mesh_validation():
    from gaitopt.planner import refined_mesh

    mesh = np.linspace(0, 1, 11)
    defects = np.full(10, 1e-12)
    defects[3] = 1e-5
    fine = refined_mesh(mesh, defects, 1e-6)
    assert fine[0] == 0 and fine[-1] == 1 and np.all(np.diff(fine) > 0)
    new = np.setdiff1d(fine, mesh)
    inside = new[(new > 0.3) & (new < 0.4)]
    assert inside.size >= 3  # several levels inside the bad interval
    np.testing.assert_allclose(np.setdiff1d(new, inside), [0.25, 0.45])  # its neighbours halved once, nothing else
    assert refined_mesh(mesh, np.full(10, 1.0), 1e-6).size == 21  # at most doubled
    for bad in [(0.0, 0.5), (0.0, 0.6, 0.4, 1.0), (0.1, 1.0), "fine"]:
        with pytest.raises(errors.InputError, match="mesh must"):
            Planner(models.stretching(), mesh=bad)


def test_free_start_is_no_worse():
    sw = models.purcell()
    fixed = plan(sw, (0.02, 0, 0), starts=2)
    free = plan(sw, (0.02, 0, 0), starts=2, start="free")
    assert free.energy <= fixed.energy * (1 + 1e-6)
    assert free.verification.passed
    s = free.sample([0.0, free.duration])[0]
    np.testing.assert_allclose(s[0], s[1], atol=1e-9)


def test_minimum_time_with_rate_bounds():
    sw = models.purcell()
    g = plan(sw, (0.02, 0, 0), objective="time", duration=(0.1, 5.0), max_rate=2.0, starts=2)
    assert g.verification.passed and 0.1 <= g.duration < 5.0
    u = g.sample(np.linspace(0, g.duration, 801))[1]
    assert np.abs(u).max() == pytest.approx(2.0, rel=1e-3)  # bang-bang at the rate bound


def test_progress_reports_each_iteration():
    seen = []
    g = plan(models.purcell(), (0.02, 0, 0), starts=1, progress=lambda k, f, viol: seen.append((k, f, viol)))
    assert len(seen) >= g.solver.iterations and seen[0][0] == 0
    assert all(np.isfinite(f) and viol >= 0 for _, f, viol in seen)


@pytest.mark.parametrize("forked", [True, False], ids=["processes", "threads"])
@pytest.mark.parametrize(
    "options",
    [dict(), dict(objective="efficiency", direction=(1.0, 0.0, 0.0), transverse="zero", refine=0, start="reference")],
    ids=["screen", "efficiency-loops"],
)
def test_threads_give_the_same_runs_and_gait(options, forked, monkeypatch):
    """Each thread (or forked process, on Linux) has its own IPOPT instance: every run, and so the answer, is the one of a serial search."""
    from gaitopt import _parallel

    if forked and not _parallel.can_fork():
        pytest.skip("no fork here: the runs overlap in threads")
    monkeypatch.setattr(_parallel, "can_fork", lambda: forked)
    target = None if options else (0.02, 0.0, 0.0)
    serial, threaded = (plan(models.purcell(), target, intervals=12, threads=n, throw=False, **options) for n in (1, 2))
    assert serial.optimality.candidates > 2 and serial.succeeded
    assert [(r.label, r.iterations, r.objective) for r in threaded.solver.runs] == [(r.label, r.iterations, r.objective) for r in serial.solver.runs]
    np.testing.assert_array_equal(threaded.node_shapes, serial.node_shapes)
    assert threaded.optimality == serial.optimality


def _threaded_stage_and_starts(count):
    from gaitopt import _guesses as guesses

    planner = Planner(models.purcell(), threads=2)
    stage, pb = planner._base, planner.problem
    g_c = np.array([0.02, 0.0, 0.0])
    loops = guesses.ranked_loops(pb, pb.nominal_start, g_c, count)
    return stage, [(lp.label, stage.guess_from_loop(lp, pb.nominal_start)) for lp in loops], stage.transcription.parameters(g_c)


def test_a_threaded_run_stops_when_asked():
    """The runs of other threads never see SIGINT: the iteration callback stops them instead."""
    stage, starts, p = _threaded_stage_and_starts(1)
    solver, _ = stage.thread_solvers[0]
    stage._stop.set()
    stopped = stage.run(solver, *starts[0], p, in_thread=True)
    stage._stop.clear()
    finished = stage.run(solver, *starts[0], p, in_thread=True)
    assert stopped.status == "User_Requested_Stop" and stopped.iterations <= 1 and finished.converged


def test_a_run_that_raises_in_a_thread_stops_the_others(monkeypatch):
    from gaitopt import _parallel, planner as planner_module

    monkeypatch.setattr(_parallel, "can_fork", lambda: False)  # the threads' path (where there is no fork)
    stage, starts, p = _threaded_stage_and_starts(4)
    original, finished = planner_module._Stage.run, []

    def run(self, solver, label, x0, p, lam_x=0, lam_g=0, in_thread=False):
        if label == starts[0][0]:
            raise ValueError("a broken start")
        attempt = original(self, solver, label, x0, p, lam_x, lam_g, in_thread)
        finished.append(attempt.status)
        return attempt

    monkeypatch.setattr(planner_module._Stage, "run", run)
    with pytest.raises(ValueError, match="a broken start"):
        stage.run_all(starts, p)
    assert len(finished) < len(starts) and all(status == "User_Requested_Stop" for status in finished)


def _forked_stage_and_starts(count):
    from gaitopt import _parallel

    if not _parallel.can_fork():
        pytest.skip("no fork here: the runs overlap in threads")
    return _threaded_stage_and_starts(count)


@pytest.mark.parametrize("failure", ["raises", "dies"])
def test_a_run_that_fails_in_a_forked_process_fails_here_and_leaves_no_child(monkeypatch, failure):
    """A run that raises in a child raises the same here; a child that dies is a BrokenProcessPool, not a hang."""
    import multiprocessing
    import os
    from concurrent.futures.process import BrokenProcessPool

    from gaitopt import planner as planner_module

    stage, starts, p = _forked_stage_and_starts(4)
    original, parent = planner_module._Stage.run, os.getpid()

    def run(self, solver, label, x0, p, lam_x=0, lam_g=0, in_thread=False):
        if label == starts[1][0] and os.getpid() != parent:  # in a child only
            if failure == "dies":
                os._exit(3)
            raise ValueError("a broken start")
        return original(self, solver, label, x0, p, lam_x, lam_g, in_thread)

    monkeypatch.setattr(planner_module._Stage, "run", run)
    with pytest.raises(BrokenProcessPool if failure == "dies" else ValueError, match=None if failure == "dies" else "a broken start"):
        stage.run_all(starts, p)
    assert multiprocessing.active_children() == []
    assert all(a.converged for a in stage.run_all(starts[2:], p))  # the stage runs again


def test_ctrl_c_during_forked_runs_stops_the_children_at_once():
    """The children ignore SIGINT; the parent's KeyboardInterrupt terminates them instead of waiting for their runs."""
    import multiprocessing
    import os
    import signal
    import threading
    import time

    from gaitopt import _parallel

    if not _parallel.can_fork():
        pytest.skip("no fork here: the runs overlap in threads")
    threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        _parallel.forked_runs(lambda label, x0: time.sleep(30), [("a", np.zeros(1)), ("b", np.zeros(1))], 2)
    assert time.perf_counter() - t0 < 10 and multiprocessing.active_children() == []


def test_no_fork_while_another_thread_solves():
    """A child would inherit IPOPT's MUMPS lock as a solve in another thread holds it: then the runs overlap in threads."""
    import multiprocessing

    from gaitopt import _parallel

    stage, starts, p = _forked_stage_and_starts(2)
    with _parallel.solving():  # what a solve in another thread marks
        assert _parallel.forked_runs(lambda label, x0: 1, starts, 2) is None
        threaded = stage.run_all(starts, p)
    forked = stage.run_all(starts, p)
    assert [(a.iterations, a.objective) for a in threaded] == [(a.iterations, a.objective) for a in forked]
    assert all(a.converged for a in forked) and multiprocessing.active_children() == []


def test_no_fork_in_a_daemonic_process():
    """A daemonic process (e.g. a dask worker) may not have children: its runs overlap in threads."""
    import multiprocessing

    from gaitopt import _parallel

    if not _parallel.can_fork():
        pytest.skip("no fork here")
    ctx = multiprocessing.get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=lambda: out.put(_parallel.can_fork()), daemon=True)
    child.start()
    assert out.get(timeout=30) is False
    child.join(30)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(objective="speed"), "unknown objective 'speed'; accepted: energy, effort, time"),
        (dict(cycles=0), "cycles must be an integer >= 1"),
        (dict(duration=-1.0), "duration must be a positive"),
        (dict(duration=(2.0, 1.0)), "T_min < T_max"),
        (dict(objective="time"), "needs a free duration"),
        (dict(objective="time", duration=(0.5, 2.0)), "rate bound on every shape variable; unbounded: alpha_1, alpha_2"),
        (dict(start=(0.1, 9.0)), "alpha_2 = 9 is outside the planning bounds"),
        (dict(start="anywhere"), r"start must be None \(or 'reference'\), 'free' or a shape"),
        (dict(intervals=0), "intervals must be an integer >= 1"),
        (dict(scheme="gauss"), "unknown scheme 'gauss'"),
        (dict(max_rate=-1), "max_rate must be a positive"),
        (dict(lower=(0.0, 0.0), upper=(0.0, 1.0)), "lower < upper"),
        (dict(compile="yes"), "compile must be True, False or None"),
        (dict(threads=0), "threads must be an integer >= 1"),
        (dict(threads=2, progress=True), r"progress reports one IPOPT run at a time: pass threads=1 \(got threads=2\)"),
        (dict(compile=True, objective="time", duration=(0.5, 2.0), max_rate=1.0), "compile=True needs a fixed duration"),
    ],
)
def test_invalid_arguments_are_rejected_before_building(kwargs, match):
    with pytest.raises(errors.InputError, match=match):
        Planner(models.purcell(), **kwargs)


def test_start_outside_bounds_is_a_value_error():
    with pytest.raises(ValueError) as info:
        Planner(models.purcell(), start=(0.1, 9.0))
    assert isinstance(info.value, errors.ShapeBoundsError)


@pytest.mark.parametrize("target", [(1.0, 2.0), (0.1, math.nan, 0.0), "forward", (0.1, 0.0, 2 * math.pi)])
def test_invalid_targets(target, planners):
    with pytest.raises(errors.InputError):
        planners("purcell", 1).solve(target)




@pytest.mark.parametrize("given", [pytest.param(False, marks=pytest.mark.slow), True], ids=["screened", "given-gait"])
def test_a_refined_re_solve_falls_back_on_loops_only_when_no_second_search_follows(monkeypatch, given):
    """After the global screen, a failed re-solve on a refined mesh leaves the rest to the search
    with repeated strokes (no fresh loop on the fine mesh). A solve from a given gait with one
    start runs no screen, so no second search can follow: its re-solve keeps the loop fallback."""
    sw = models.purcell()
    target = (0.02, 0.0, 0.0)
    seen = []
    original = Planner._attempts

    def spy(self, *args, **kwargs):
        seen.append((kwargs.get("refining") and not kwargs.get("strokes"), kwargs.get("fall_back")))
        return original(self, *args, **kwargs)

    guess = plan(sw, target, intervals=12) if given else None
    monkeypatch.setattr(Planner, "_attempts", spy)
    # a tolerance no gait meets: every solve fails verification and is refined once
    plan(sw, target, intervals=12, refine=1, verify_tolerance=1e-15, throw=False, initial_guess=guess, starts=1)
    refined = [fall_back for refining, fall_back in seen if refining]  # in the first search (the second's keep it)
    assert refined and all(fall_back is given for fall_back in refined)
