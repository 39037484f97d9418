"""The problem forms of issue 13: fastest and most efficient gaits, free strokes.

Optimality is checked against independent feasible points: every energy-optimal gait of
the same direction is a feasible gait of the efficiency problem (and, under the same rate
bound, of the displacement problem), so the optimum must be at least as good.
"""

import json

import numpy as np
import pytest
from test_transcription import assert_derivatives_match

from gaitopt import Fourier, Gait, Planner, Status, errors, models, plan, se2, simulate_gait
from gaitopt.problem import EndCondition, make_problem
from gaitopt._transcription import Transcription

FORWARD = (1.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "name, options",
    [
        ("purcell", {"objective": "efficiency", "direction": FORWARD, "transverse": "zero"}),
        ("growing", {"objective": "efficiency", "direction": (0.0, 0.0, 1.0)}),  # regularised lifted energy
        ("stretching", {"objective": "displacement", "direction": None, "max_rate": 2.0}),  # |(x, y)|
        ("stretching", {"objective": "displacement", "direction": (1.0, 0.5, 0.0), "max_energy": 1.0, "transverse": "zero"}),
        ("purcell", {"objective": "displacement", "direction": FORWARD, "max_rate": 2.0, "periodic": False, "start": "free"}),
        ("sliding", {"periodic": False, "end": (0.7, -0.4)}),  # energy to a target, fixed end shape
    ],
    ids=["efficiency", "efficiency-growing", "distance", "budget", "free-stroke", "end-shape"],
)
def test_derivatives_of_the_new_forms_match_automatic_differentiation(name, options):
    tr = Transcription(make_problem(models.create(name), **options), 6, 3, "legendre")
    rng = np.random.default_rng(2)
    x = rng.uniform(-1, 1, tr.layout.n_x)
    if tr.layout.energy_index is not None:
        x[tr.layout.energy_index] = 0.7  # the lifted energy is positive
    assert_derivatives_match(tr, x, tr.parameters(np.array([0.02, -0.01, 0.05])), rng.normal(size=tr.lbg.size))


# ------------------------------------------------------------------ validation, in one pass
@pytest.mark.parametrize(
    "options, words",
    [
        ({"objective": "efficiency", "periodic": False}, "periodic gaits only"),
        ({"objective": "displacement", "direction": (0, 0, 0), "max_rate": 1.0}, "all zero"),
        ({"objective": "displacement", "direction": (1, 0)}, "3 finite weights"),
        ({"objective": "displacement", "max_rate": 1.0, "direction": np.ones((2, 3))}, r"3 finite weights on \(x, y, theta\) or None, got \[\[1.0, 1.0, 1.0\], \[1.0, 1.0, 1.0\]\] \(shape \(2, 3\)\)"),
        ({"objective": "displacement", "max_rate": 1.0, "direction": (np.float64(np.nan), 0, 0)}, r"or None, got \[nan, 0.0, 0.0\]$"),
        ({"objective": "displacement", "max_rate": 1.0, "direction": "x"}, "direction must be 3 finite weights on .* got 'x'"),
        ({"objective": "displacement"}, "keeps the displacement finite"),
        ({"periodic": False, "cycles": 2}, "cycles must be 1"),
        ({"objective": "energy", "direction": FORWARD}, "takes a target"),
        ({"objective": "energy", "max_energy": 1.0}, "displacement objective only"),
        ({"objective": "displacement", "max_rate": 1.0, "duration": (0.5, 2.0)}, "fixed duration"),
        ({"objective": "displacement", "max_rate": 1.0, "transverse": "pinned"}, "transverse must be"),
        ({"end": "free"}, "free strokes"),
        ({"end": (1.0, np.float64(1.0))}, r"got end=\[1.0, 1.0\]$"),  # numbers as a user wrote them, not np.float64(1.0)
        ({"periodic": False, "end": "middle"}, "'free', 'start' or a shape"),
        ({"periodic": "no"}, "True or False"),
        ({"objective": "displacement", "max_energy": -1.0}, "max_energy"),
        # session 21's hostile user: 1e-300 was "met" at energy 4.8e-11; below ~1e-8 the gait is wrong (see gaitopt.limits)
        ({"objective": "displacement", "max_energy": 1e-300}, r"max_energy = 1e-300 is below 1e-06, the smallest budget the solver holds to 1%"),
        # IPOPT takes bounds from 1e19 up for no bound: the budget or rate bound would silently keep nothing finite
        ({"objective": "displacement", "max_energy": 1e308}, r"max_energy = 1e\+308 is at or above 1e\+19, which IPOPT takes for no bound"),
        ({"objective": "displacement", "max_rate": 1e19}, r"max_rate = 1e\+19 is at or above 1e\+19"),
        ({"objective": "displacement", "max_rate": (1.0, 2e19)}, r"max_rate of alpha_2 = 2e\+19 is at or above"),
        ({"objective": "displacement", "max_rate": 1.0, "direction": (1, 1, 1), "transverse": "zero"}, "weights all three"),
        ({"objective": "displacement", "max_rate": 1.0, "null_effort": 0.1}, "for the energy and efficiency objectives, not 'displacement'"),
        ({"objective": "effort", "null_effort": 0.1}, "for the energy and efficiency objectives, not 'effort'"),
    ],
)
def test_wrong_combinations_get_one_clear_error(options, words):
    with pytest.raises(errors.InputError, match=words):
        make_problem(models.purcell(), **options)


def test_end_shape_outside_the_bounds_is_refused():
    with pytest.raises(errors.ShapeBoundsError, match="end"):
        make_problem(models.purcell(), periodic=False, end=(0.0, 9.0))


def test_target_free_objectives_refuse_a_target_and_the_others_need_one():
    sw = models.purcell()
    with pytest.raises(errors.InputError, match="takes no target"):
        plan(sw, (0.01, 0.0, 0.0), objective="displacement", max_rate=2.0)
    with pytest.raises(errors.InputError, match="needs a target"):
        Planner(sw, intervals=4).solve()


def test_free_stroke_settings():
    pb = make_problem(models.purcell(), periodic=False, end="start")
    assert pb.end is EndCondition.START and not pb.periodic
    pb = make_problem(models.purcell(), periodic=False)
    assert pb.end is EndCondition.FREE and pb.end_shape is None
    pb = make_problem(models.purcell(), objective="displacement", direction=(0, 1, 0), transverse="zero", max_rate=1.0)
    assert pb.pinned_components == (0, 2) and not pb.needs_target


# ------------------------------------------------------------------ optimality
@pytest.fixture(scope="module")
def purcell_efficiency():
    """From the reference shape (the efficiency's default start is free)."""
    return plan(models.purcell(), None, objective="efficiency", direction=FORWARD, transverse="zero", start="reference")


def test_the_efficiencys_default_start_is_free():
    """From a fixed start the efficiency generally has no maximiser: its default start is free;
    ``start="reference"`` fixes the reference shape, and every other objective starts there."""
    sw = models.purcell()
    assert make_problem(sw, objective="efficiency", direction=FORWARD).free_start
    fixed = make_problem(sw, objective="efficiency", direction=FORWARD, start="reference")
    assert not fixed.free_start and np.array_equal(fixed.start, sw.reference_shape)
    for options in ({}, {"objective": "displacement", "direction": FORWARD, "max_rate": 1.0}):
        pb = make_problem(sw, **options)
        assert not pb.free_start and np.array_equal(pb.start, sw.reference_shape)


def test_efficiency_optimum_beats_every_energy_optimal_gait(purcell_efficiency):
    best = purcell_efficiency
    assert best.status is Status.OPTIMAL and best.verification.passed
    assert best.cycle_displacement[0] > 0
    np.testing.assert_allclose(best.cycle_displacement[1:], 0.0, atol=1e-8)  # transverse="zero"
    eta = best.efficiency()
    assert eta == pytest.approx(best.cycle_displacement[0] / np.sqrt(best.energy * best.duration), rel=1e-12)
    planner = Planner(models.purcell(), starts=2)
    for distance in (0.02, 0.15, 0.25):
        gait = planner.solve((distance, 0.0, 0.0))
        assert gait.efficiency(FORWARD) <= eta * (1 + 1e-6), distance


@pytest.mark.slow
def test_farthest_gait_within_the_efficiency_optimums_energy_is_that_optimum(purcell_efficiency):
    """Two formulations, one answer: where eta* is the largest d / sqrt(E T) among gaits with
    E <= E*, each of them has d <= eta* sqrt(E* T) = d*, and the efficiency answer itself has E = E*;
    so the farthest gait within the budget E* reaches d* and no farther (Purcell's efficiency has no
    regularisation term). From the fixed start gaits of more strokes and more energy do better
    (benchmarks/efficiency_strokes.py), so this checks the two searches within E* only."""
    best = purcell_efficiency
    budget = best.energy_per_cycle
    farthest = plan(models.purcell(), None, objective="displacement", direction=FORWARD, transverse="zero", max_energy=budget)
    assert farthest.status is Status.OPTIMAL and farthest.energy_per_cycle <= budget * (1 + 1e-8)
    assert farthest.cycle_displacement[0] == pytest.approx(best.cycle_displacement[0], rel=1e-6)


# stretching from the (default) free start: its fixed-start plan takes twice as long (20 s against
# 9 s compiled, benchmarks/problem_forms.py) and refines the same way; the sliding case plans from the reference shape
@pytest.mark.slow  # the default suite's time (sliding 13 s): test_efficiency_optimum_beats_every_energy_optimal_gait plans Purcell's
@pytest.mark.parametrize("name, start", [("sliding", "reference"), ("stretching", None)])
def test_most_efficient_gait_with_pinned_transverse_verifies_on_the_default_mesh(name, start):
    """These optima ride the shape bounds and fail verification on the default 40 intervals;
    refining around the failed gait's own defects (each time) and re-solving from it verifies.
    Every energy-optimal gait from the reference shape is a feasible gait of either start's problem."""
    best = plan(models.create(name), None, objective="efficiency", direction=FORWARD, transverse="zero", start=start)
    assert best.status is Status.OPTIMAL and best.verification.passed
    assert best.intervals > 40 and best.solver.runs[best.solver.chosen].label.startswith("refined mesh")
    d = best.cycle_displacement[0]
    np.testing.assert_allclose(best.cycle_displacement[1:], 0.0, atol=1e-8)
    # energy-optimal gaits to the same direction are feasible gaits of the efficiency problem
    planner = Planner(models.create(name))
    gait = planner.solve((0.5 * d, 0.0, 0.0))  # farther ones: test_efficiency_optimum_beats_every_energy_optimal_gait, benchmarks
    assert gait.efficiency(FORWARD) <= best.efficiency() * (1 + 1e-6)
    assert best.optimality.quantity == "efficiency" and best.optimality.energies[0] == pytest.approx(-best.solver.runs[best.solver.chosen].objective)


@pytest.mark.slow
def test_the_efficiency_along_a_direction_is_bounded_by_the_best_loop_in_any_direction_and_reaches_towards_it():
    """Stretching: its most efficient loop that does not turn (``direction=None``, ``transverse="zero"``,
    free start) moves sideways, by ``v`` at efficiency ``eta*``, and keeps its orientation within the
    cycle (so no phase of it moves forward). Every forward gait with the transverse motion pinned is a
    feasible gait of that problem, so its optimum bounds the forward answer and every energy-optimal
    forward gait. Conversely, a loop C that turns by the angle ``phi`` mapping ``v`` onto
    +x, then the loop m times, then C backwards, moves by ``C v^m C^-1 = (m |v|, 0, 0)`` (conjugation:
    C's own translation cancels), at efficiency ``m |v| / (2 L_C + m L)`` at constant power (``L =
    sqrt(E T)`` of each piece), which tends to ``eta*`` and passes the forward answer: the forward
    efficiency has no maximiser, its supremum is ``eta*``, and the planner's forward answer is a local
    optimum of few strokes. The composite is simulated independently (a prescribed gait)."""
    sw = models.create("stretching")
    best = plan(sw, None, objective="efficiency", direction=None, transverse="zero")
    v, eta = best.cycle_displacement, best.efficiency()
    assert best.status is Status.OPTIMAL and abs(v[2]) < 1e-8 and abs(v[1]) > 10 * abs(v[0])  # sideways
    assert np.max(np.abs(best.node_poses[..., 2])) < 1e-6  # at every phase: a free start elsewhere on it moves sideways too
    forward = plan(sw, None, objective="efficiency", direction=FORWARD, transverse="zero")
    assert forward.status is Status.OPTIMAL and forward.efficiency(FORWARD) < eta
    energy_optimal = plan(sw, (0.5 * forward.cycle_displacement[0], 0.0, 0.0))
    assert energy_optimal.efficiency(FORWARD) < eta

    s_star = best.node_shapes[0, 0]
    phi = -float(np.arctan2(v[1], v[0]))
    turn = plan(sw, (0.05, 0.02, phi), start=tuple(s_star))  # a turn that also translates: conjugation cancels it
    L_turn, L_loop = np.sqrt(turn.energy_per_cycle * turn.duration), np.sqrt(best.energy_per_cycle * best.duration)

    def moved(m):  # the group law: C, then the loop m times, then C^-1
        return se2.compose(se2.compose(turn.cycle_displacement, np.array([m * v[0], m * v[1], 0.0])), se2.inverse(turn.cycle_displacement))

    def efficiency(m):
        return moved(m)[0] / (2 * L_turn + m * L_loop)

    m = 2
    pieces = [(turn, False)] + [(best, False)] * m + [(turn, True)]
    edges = np.concatenate([[0.0], np.cumsum([L_turn if g is turn else L_loop for g, _ in pieces])])
    edges /= edges[-1]  # T = 1, each piece's time in proportion to its length: constant power

    def shape(t):
        k = min(int(np.searchsorted(edges, t, side="right")) - 1, len(pieces) - 1)
        gait, backwards = pieces[k]
        u = np.clip((t - edges[k]) / (edges[k + 1] - edges[k]), 0.0, 1.0)
        return gait.sample((1.0 - u if backwards else u) * gait.duration)[0].reshape(-1)

    # the turn's polynomials overshoot sigma's bound by ~1e-5 between nodes: simulated anyway
    composite = simulate_gait(sw, shape, 1.0, intervals=400, shape_tolerance=1e-2, check_bounds=False)
    np.testing.assert_allclose(moved(m), [m * np.hypot(v[0], v[1]), 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(composite.cycle_displacement, moved(m), atol=1e-4)
    assert composite.efficiency(FORWARD) == pytest.approx(efficiency(m), rel=2e-3)
    assert efficiency(16) > forward.efficiency(FORWARD) and efficiency(64) > efficiency(16)
    assert efficiency(10**6) == pytest.approx(eta, rel=1e-4)


@pytest.mark.slow
def test_the_growth_search_reaches_past_every_candidate_loops_optimum():
    """The 4-link swimmer's most efficient forward gait from its reference shape: every candidate
    loop's optimum (solved on half the mesh, the distinct ones then on the full mesh; the best,
    0.0744, is the default search's answer) is beaten by more than 5% once
    search="growth" solves the best of them again with d >= 1.5 d* and frees it (0.0791, a larger
    loop, verified; stretching's free start: 0.1228 -> 0.1330, benchmarks/results/problem_forms.md).
    The verified efficiency is the gait's own d / sqrt(E T)."""
    grown = plan(models.nlink(), None, objective="efficiency", direction=FORWARD, transverse="zero", start="reference", search="growth")
    assert grown.status is Status.OPTIMAL and grown.verification.passed and grown.optimality.search == "growth"
    first_mesh = [r for r in grown.solver.runs if r.intervals == 40 and r.converged]
    assert min(first_mesh, key=lambda r: r.objective).label.startswith("grown")
    loops = [r for r in first_mesh if not r.label.startswith("grown")]
    best_loop = max(-r.objective for r in loops)
    assert grown.optimality.candidates >= 6 and len(loops) >= 2 and all(r.label.endswith("(half mesh)") for r in loops)
    assert grown.efficiency(FORWARD) > 1.05 * best_loop
    d, v = grown.cycle_displacement[0], grown.verification
    assert grown.efficiency(FORWARD) == pytest.approx(d / np.sqrt(v.energy * grown.duration), rel=1e-3)


def test_a_grown_gait_verified_on_no_mesh_leaves_the_answer_to_the_searchs_best(monkeypatch):
    """Purcell's most efficient forward gait from its reference shape, with every grown gait's
    verification failed (forced): which optimum the growth step reaches, and whether it verifies,
    depends on the machine's rounding (0.0591, failing on 40 and 94 intervals, on one machine;
    0.0495, verified on 91, on another). The grown gait fails on the base mesh and, re-solved with
    one barrier on the refined mesh (with refine=1), fails again. The answer is then the search's
    best, the same verified gait as search="screen" gives, with the same other optima; the
    evidence adds the grown one and says it was verified on no mesh (also after a save). So it
    is when the grown gait cannot be refined (CVODES gives up)."""
    from dataclasses import replace

    from gaitopt import planner as planner_module

    candidate = planner_module._Stage.candidate

    def grown_fails(stage, a, g_star):
        c = candidate(stage, a, g_star)
        if not (a.grown and a.converged):
            return c
        return replace(c, verification=replace(c.verification, passed=False), status=Status.VERIFICATION_FAILED)

    monkeypatch.setattr(planner_module._Stage, "candidate", grown_fails)
    kw = dict(objective="efficiency", direction=FORWARD, transverse="zero", start="reference", refine=1)
    grown = plan(models.purcell(), None, search="growth", **kw)
    screened = plan(models.purcell(), None, search="screen", **kw)
    assert screened.solver.refined_from is None and grown.solver.refined_from is None
    assert grown.status is Status.OPTIMAL and grown.verification.passed
    assert grown.efficiency(FORWARD) == pytest.approx(screened.efficiency(FORWARD), rel=1e-9)
    answer = grown.solver.runs[grown.solver.chosen]
    assert answer.objective == pytest.approx(screened.solver.runs[screened.solver.chosen].objective, rel=1e-9)
    extra = grown.solver.runs[len(screened.solver.runs):]  # the grown gait's runs: on the base mesh, then one re-solve
    assert len(extra) == 2 and extra[0].label.startswith("grown") and extra[0].intervals == 40
    assert extra[1].label == "refined mesh, multipliers carried over, grown gait" and extra[1].intervals > 40 and extra[1].converged
    assert -extra[0].objective > grown.efficiency(FORWARD)  # the grown gait was the best, until it failed
    ev = grown.optimality
    assert ev.unverified and not screened.optimality.unverified
    assert ev.energies[0] == pytest.approx(-answer.objective) and ev.energies[1] == pytest.approx(-extra[0].objective)
    assert ev.energies[:1] + ev.energies[2:] == pytest.approx(screened.optimality.energies)
    assert ev.local_optima == screened.optimality.local_optima + 1
    assert f"the growth step's {ev.energies[1]:.4g} was verified on no mesh" in ev.summary()
    assert Gait.from_dict(json.loads(json.dumps(grown.to_dict()))).optimality == ev

    def no_defects(gait):
        raise RuntimeError("CVODES gave up")

    monkeypatch.setattr("gaitopt.planner.interval_defects", no_defects)
    stuck = plan(models.purcell(), None, search="growth", **kw)
    assert stuck.status is Status.OPTIMAL and stuck.efficiency(FORWARD) == pytest.approx(screened.efficiency(FORWARD), rel=1e-9)
    assert stuck.optimality.unverified and all(r.intervals <= 40 for r in stuck.solver.runs)


def test_every_loop_is_solved_on_half_the_mesh_and_each_distinct_optimum_on_the_full_mesh(monkeypatch):
    """The efficiency's search: the loops on N/2 = 20 intervals; each distinct optimum there (0.1%)
    within 10% of the best re-solved on N = 40 from its gait, into the same optimum (within the half
    mesh's discretisation error, here < 3%); the answer the best of them; the optima further below
    reported as half-mesh values (here within 5%, so that some are skipped whatever the rounding:
    sliding's free start has optima 1.3-1.4% and 9.8-10.5% below the best). A mesh below 24 intervals is not halved."""
    from gaitopt import _guesses as guesses, _search

    monkeypatch.setattr(_search, "REFINE_WITHIN", 0.05)

    planner = Planner(models.sliding(), objective="efficiency", direction=FORWARD, transverse="zero")
    pb, full = planner.problem, planner._base
    half = planner._half_stage()
    assert half.discretisation.intervals == 20 and half.problem is pb
    loops = guesses.objective_loops(pb, pb.nominal_start, _search.ALL_LOOPS)
    on_half = [a for a in half.run_all([(lp.label, half.guess_from_loop(lp, pb.nominal_start)) for lp in loops], half.transcription.parameters(np.zeros(3))) if a.converged]
    optima = _search.distinct(sorted(on_half, key=lambda a: a.objective), key=lambda a: a.objective)
    runs, skipped = _search.every_loop(half, full, loops, np.zeros(3))
    near = [a for a in optima if a.objective <= optima[0].objective * (1 - _search.REFINE_WITHIN)]  # efficiencies > 0: f < 0
    assert len(loops) >= 4 and 1 <= len(optima) < len(loops) and len(runs) == len(near) and skipped
    for coarse, fine in zip(near, runs):
        assert fine.converged and fine.label == f"{coarse.label} (half mesh)"
        assert fine.objective == pytest.approx(coarse.objective, rel=0.03)
    assert [f.objective for f in skipped] == [a.objective for a in optima[len(near):]]
    gait = planner.solve()
    assert gait.status is Status.OPTIMAL and gait.optimality.candidates == len(loops)
    ev = gait.optimality
    assert ev.coarse == len(skipped) and ev.energies[-ev.coarse:] == tuple(-f.objective for f in skipped)
    assert "on half the mesh only" in ev.summary()
    assert gait.optimality.energies[0] == pytest.approx(-min(r.objective for r in runs), rel=5e-3)  # the best, refined (N = 40 -> 65)
    small = Planner(models.sliding(), objective="efficiency", direction=FORWARD, transverse="zero", intervals=16)
    assert small._half_stage() is None
    assert not any(r.label.endswith("(half mesh)") for r in small.solve(throw=False).solver.runs)


@pytest.mark.slow
def test_every_loop_runs_on_the_full_mesh_when_no_half_mesh_optimum_converges_there(monkeypatch):
    """The fallback of the search of every loop: its re-solves all fail (forced), so every loop runs on the full mesh."""
    from dataclasses import replace

    from gaitopt import planner as planner_module

    run = planner_module._Stage.run

    def failing_re_solves(self, solver, label, *args, **kwargs):
        attempt = run(self, solver, label, *args, **kwargs)
        return replace(attempt, status="Maximum_Iterations_Exceeded") if label.endswith("(half mesh)") else attempt

    monkeypatch.setattr(planner_module._Stage, "run", failing_re_solves)
    gait = plan(models.purcell(), None, objective="efficiency", direction=FORWARD, transverse="zero")
    labels = [r.label for r in gait.solver.runs]
    re_solves = [lb for lb in labels if lb.endswith("(half mesh)")]
    assert re_solves and len(labels) - len(re_solves) >= gait.optimality.candidates
    assert gait.status is Status.OPTIMAL and not gait.solver.runs[gait.solver.chosen].label.endswith("(half mesh)")


@pytest.mark.slow  # two plans of sliding's most efficient gait, 2-6 s each
def test_a_refinement_from_carried_multipliers_agrees_with_a_cold_re_solve(monkeypatch):
    """Sliding's most efficient forward gait fails verification on 40 intervals: its re-solve on
    the refined mesh starts from the coarse mesh's multipliers, converges there and verifies, at
    the efficiency of the cold re-solve (the carried multipliers withheld) to 0.2%."""
    from gaitopt._transcription import Transcription

    kw = dict(objective="efficiency", direction=FORWARD, transverse="zero", start="reference")
    carried = plan(models.sliding(), None, **kw)
    chosen = carried.solver.runs[carried.solver.chosen]
    assert chosen.label == "refined mesh, multipliers carried over" and chosen.intervals > 40 and carried.verification.passed
    monkeypatch.setattr(Transcription, "refined_multipliers", lambda self, coarse, lam_x, lam_g: None)
    cold = plan(models.sliding(), None, **kw)
    assert cold.solver.runs[cold.solver.chosen].label == "refined mesh" and cold.verification.passed
    assert carried.efficiency(FORWARD) == pytest.approx(cold.efficiency(FORWARD), rel=2e-3)


@pytest.mark.slow
def test_a_failed_refinement_of_a_maximised_objective_is_not_replaced_by_a_fresh_loop(monkeypatch):
    """The efficiency's best run fails verification (a tolerance no gait meets) and its re-solves on
    the refined mesh fail (forced): the plan is not converged, with no fresh loop on the refined
    mesh, whose optimum would be another one (measured: a worse one, 0.0905 for 0.1547)."""
    from dataclasses import replace

    from gaitopt import planner as planner_module

    run = planner_module._Stage.run

    def failing_refinements(self, solver, label, *args, **kwargs):
        attempt = run(self, solver, label, *args, **kwargs)
        return replace(attempt, status="Maximum_Iterations_Exceeded") if label.startswith("refined mesh") else attempt

    monkeypatch.setattr(planner_module._Stage, "run", failing_refinements)
    gait = plan(models.purcell(), None, objective="efficiency", direction=FORWARD, transverse="zero", verify_tolerance=1e-15, refine=1, throw=False)
    refined = [r for r in gait.solver.runs if r.intervals != 40]
    assert gait.status is Status.NOT_CONVERGED and refined
    assert all(r.label.startswith("refined mesh") for r in refined)


def test_the_growth_search_is_for_the_efficiency_along_a_direction():
    """It grows the displacement d = w . g_c: refused, before anything is built, where there is no such d to grow."""
    sw = models.purcell()
    for options, words in (
        ({}, "got objective='energy'"),
        ({"objective": "efficiency"}, "got objective='efficiency', direction=None"),
        ({"objective": "displacement", "direction": FORWARD, "max_rate": 1.0}, "got objective='displacement'"),
    ):
        with pytest.raises(errors.InputError, match=f"search='growth' grows the best optimum of objective='efficiency' along its direction; {words}"):
            Planner(sw, search="growth", **options)


@pytest.mark.parametrize("name", ["stretching", "purcell"])
def test_efficiency_starts_move_forward_a_backward_loop_by_its_reversal(name):
    """A loop run backwards moves by exactly g^-1; the efficiency starts with it instead of the backward loop."""
    from gaitopt import _guesses as guesses, se2

    pb = make_problem(models.create(name), objective="efficiency", direction=FORWARD, transverse="zero")
    s0 = pb.nominal_start
    candidates = [lp.scaled(r) for lp in guesses.candidate_loops(pb, s0, np.array(FORWARD)) for r in (0.45, 0.225)]
    kinds = {lp.label.split("(")[0] for lp in candidates}
    assert kinds >= ({"circle", "eight"} if name == "purcell" else {"circle", "ellipse"})
    for loop in candidates:
        g, g_back = guesses.displacement(pb, s0, loop), guesses.displacement(pb, s0, loop.reversed())
        np.testing.assert_allclose(se2.compose(g, g_back), 0.0, atol=1e-12)
    kept = guesses.objective_loops(pb, s0, 1000)
    assert kept and min(float(guesses.displacement(pb, s0, lp)[0]) for lp in kept) > 0
    backward = [lp for lp in candidates if guesses.displacement(pb, s0, lp)[0] < 0]
    assert backward  # there were backward loops to replace
    for loop in backward:
        reversal = loop.reversed()
        if guesses.displacement(pb, s0, reversal)[0] > 0:
            assert len(guesses._without_repeated_starts(pb, s0, kept + [reversal])) == len(kept), loop.label  # it, or its mirror image, is a start


def test_the_efficiencys_loops_at_half_size_are_named_apart_from_the_full_size_ones():
    """The efficiency tries every loop at two radii: every start has its own label, the smaller one's ending in ', half size'."""
    from gaitopt import _guesses as guesses

    pb = make_problem(models.stretching(), objective="efficiency", direction=FORWARD, transverse="zero")
    kept = guesses.objective_loops(pb, pb.nominal_start, 1000)
    labels = [lp.label for lp in kept]
    assert len(set(labels)) == len(labels)
    half = [lp for lp in kept if lp.label.endswith(", half size")]
    full = [lp for lp in kept if not lp.label.endswith(", half size")]
    assert half and full and {lp.radius for lp in half} == {0.5 * max(lp.radius for lp in full)}
    displacement = make_problem(models.stretching(), objective="displacement", direction=FORWARD, max_rate=2.0)
    assert not any(", half size" in lp.label for lp in guesses.objective_loops(displacement, pb.nominal_start, 1000))  # one radius


def test_mirror_images_of_loops_are_dropped_only_where_the_objective_is_symmetric():
    """A loop's mirror image ends in the mirrored gait: a repeated start only if the mirror keeps the objective."""
    from gaitopt import _guesses as guesses

    sw = models.stretching()
    forward = make_problem(sw, objective="efficiency", direction=FORWARD, transverse="zero")
    sideways = make_problem(sw, objective="efficiency", direction=(0.0, 1.0, 0.0), transverse="zero")
    s0 = forward.nominal_start
    (mirror,) = [m for m in guesses.symmetries(forward) if np.allclose(m.D, (1, -1, -1))]
    kept = guesses.objective_loops(forward, s0, 1000)
    vectors = [np.concatenate([lp.a.ravel(), lp.b.ravel()]) * lp.radius for lp in kept]
    for i, lp in enumerate(kept):
        image = np.concatenate([(lp.a @ mirror.P.T).ravel(), (lp.b @ mirror.P.T).ravel()]) * lp.radius
        assert not any(np.allclose(image, v, atol=1e-9) for v in vectors[:i])
    # y changes sign under this mirror: for a sideways swim the images are other starts
    assert len(guesses.objective_loops(sideways, s0, 1000)) > len(kept)
    # a free stroke's end shape must be its own image too
    free = dict(objective="displacement", direction=FORWARD, max_rate=2.0, periodic=False)
    symmetric_end = make_problem(sw, end=(1.0, 0.8, 0.8), **free)
    skewed_end = make_problem(sw, end=(1.0, 0.7, 0.9), **free)
    assert len(guesses.objective_loops(skewed_end, s0, 1000)) > len(guesses.objective_loops(symmetric_end, s0, 1000))


@pytest.mark.parametrize("name", ["stretching", "purcell", "nlink"])
def test_reversed_loops_are_dropped_only_where_the_distance_in_any_direction_is_maximised(name):
    """A loop run backwards moves by g^-1: for |(x, y)| with the shape back at its start, the same distance (a repeated start)."""
    from gaitopt import _guesses as guesses

    sw = models.create(name)
    anywhere = make_problem(sw, objective="efficiency", transverse="zero")
    s0 = anywhere.nominal_start
    assert guesses.reversal_keeps_the_objective(anywhere)
    kept = guesses.objective_loops(anywhere, s0, 1000)
    assert kept
    for i, loop in enumerate(kept):
        g, g_back = guesses.displacement(anywhere, s0, loop), guesses.displacement(anywhere, s0, loop.reversed())
        np.testing.assert_allclose(np.hypot(g_back[0], g_back[1]), np.hypot(g[0], g[1]), rtol=1e-9)
        reversal = loop.reversed().vector()
        assert not any(np.allclose(reversal, k.vector(), rtol=0, atol=1e-9) for k in kept[:i] + kept[i + 1:]), loop.label
        assert len(guesses._without_repeated_starts(anywhere, s0, kept + [loop.reversed()])) == len(kept)
    # a forward swim, a free stroke's free end: the reversal is another start
    forward = make_problem(sw, objective="efficiency", direction=FORWARD, transverse="zero")
    open_end = make_problem(sw, objective="displacement", max_rate=2.0, periodic=False, end="free")
    assert not guesses.reversal_keeps_the_objective(forward) and not guesses.reversal_keeps_the_objective(open_end)
    loop = kept[0]
    assert len(guesses._without_repeated_starts(forward, s0, [loop, loop.reversed()])) == 2
    assert len(guesses._without_repeated_starts(open_end, s0, [loop, loop.reversed()])) == 2


def test_evidence_of_a_maximised_objective_and_its_old_files(tmp_path):
    gait = plan(models.stretching(), None, objective="displacement", direction=FORWARD, max_rate=2.0, intervals=12, starts=2)
    evidence = gait.optimality
    assert evidence.quantity == "displacement" and evidence.energies[0] == pytest.approx(gait.cycle_displacement[0], rel=1e-9)
    assert list(evidence.energies[1:]) == sorted(evidence.energies[1:], reverse=True)
    assert "local optim" in evidence.summary() and "displacement" in evidence.summary()
    # files written before evidence said what it holds stored the negated values as energies
    data = gait.to_dict()
    data["optimality"] = {k: v for k, v in data["optimality"].items() if k != "quantity"}
    data["optimality"]["energies"] = [-v for v in evidence.energies]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(data))
    assert Gait.load(path).optimality == evidence


@pytest.mark.slow
def test_efficiency_does_not_depend_on_the_duration_and_the_free_start_is_no_worse(purcell_efficiency):
    """A gait run twice as slowly has the same efficiency (E T is unchanged), so the two problems
    have the same optima; with the start free (GSP's problem: the loop anywhere, one stroke) the
    search reaches the same one at T = 1 and 2 (measured: equal to 1e-12); and it is at least
    as efficient as the fixed-start one, whose problem it relaxes. (From the fixed start the
    efficiency has no maximiser in general, repeated strokes sharing the transit from the start:
    its answer at T = 1 was 0.0571, four strokes, and is 0.0486, one stroke, since a change of the
    derivatives' rounding in session 16.)"""
    free = {T: plan(models.purcell(), None, objective="efficiency", direction=FORWARD, transverse="zero", start="free", duration=T) for T in (1.0, 2.0)}
    assert free[2.0].efficiency() == pytest.approx(free[1.0].efficiency(), rel=1e-6)
    assert free[2.0].energy_per_cycle == pytest.approx(free[1.0].energy_per_cycle / 2, rel=1e-6)
    assert free[1.0].efficiency() >= purcell_efficiency.efficiency() * (1 - 1e-9)


@pytest.fixture(scope="module")
def fastest_pure_turn():
    """The fastest turn of the stretching swimmer in place (x = y = 0) under a rate bound, and its planner settings."""
    options = {"max_rate": 2.0, "intervals": 24}
    best = plan(models.stretching(), None, objective="displacement", direction=(0.0, 0.0, 1.0), transverse="zero", starts=2, **options)
    return best, options


def test_displacement_optimum_under_a_rate_bound_moves_farthest(fastest_pure_turn):
    """Every energy-optimal gait under the same rate bound is a feasible point of the displacement problem."""
    best, options = fastest_pure_turn
    assert best.status is Status.OPTIMAL and best.verification.passed
    theta = best.cycle_displacement[2]
    np.testing.assert_allclose(best.cycle_displacement[:2], 0.0, atol=1e-8)
    _, u, _ = best.sample(np.linspace(0.0, best.duration, 801))
    assert np.max(np.abs(u)) <= options["max_rate"] * (1 + 1e-6)
    planner = Planner(models.stretching(), starts=1, **options)
    for fraction in (0.9, 0.98):
        gait = planner.solve((0.0, 0.0, fraction * theta))
        _, u, _ = gait.sample(np.linspace(0.0, gait.duration, 801))
        assert np.max(np.abs(u)) <= options["max_rate"] * (1 + 1e-6)
        assert gait.cycle_displacement[2] <= theta * (1 + 1e-6)
    # near the fastest turn the cheapest gait must ride the rate bound too
    assert np.max(np.abs(u)) == pytest.approx(options["max_rate"], rel=1e-4)
    # turning freely (x, y free) can only turn more
    free = plan(models.stretching(), None, objective="displacement", direction=(0.0, 0.0, 1.0), starts=2, **options)
    assert free.cycle_displacement[2] >= theta * (1 - 1e-8)


@pytest.mark.slow
def test_no_gait_under_the_rate_bound_turns_farther(fastest_pure_turn):
    best, options = fastest_pure_turn
    planner = Planner(models.stretching(), starts=2, refine=0, **options)
    gait = planner.solve((0.0, 0.0, 1.03 * best.cycle_displacement[2]), throw=False)
    # no verified gait: IPOPT does not converge, or (the global search finds a collocation solution
    # that leans on the mesh's discretisation error) its re-integration misses the target
    assert gait.status in (Status.NOT_CONVERGED, Status.VERIFICATION_FAILED)
    assert not gait.succeeded


def test_the_farthest_gait_within_a_small_rate_bound_moves_as_the_square_of_the_bound():
    """Small loops move at second order in their size (the depth-2 brackets): within ``|u| <= r``
    over a fixed ``T`` the farthest gait's ``d / r^2`` tends to a limit as ``r -> 0``. Unscaled,
    IPOPT's absolute tolerances let the barrier hold so small an objective off its bounds
    (``d / r^2`` 0.0067 at ``r = 1e-3``, 7e-6 at ``1e-4``, each reported optimal); it is scaled to
    order one (``gaitopt.planner.SCALED_DECADE``)."""
    ratios = []
    for r in (1e-3, 1e-4):
        gait = plan(models.stretching(), None, objective="displacement", direction=FORWARD, max_rate=r, starts=2)
        assert gait.status is Status.OPTIMAL and gait.verification.passed
        _, u, _ = gait.sample(np.linspace(0.0, gait.duration, 401))
        assert np.max(np.abs(u)) == pytest.approx(r, rel=1e-5)  # it rides the bound
        ratios.append(gait.cycle_displacement[0] / r**2)
    assert ratios[0] > 0.0095
    assert ratios[1] == pytest.approx(ratios[0], rel=2e-3)


@pytest.mark.parametrize("name", ["stretching", "sliding"])
def test_the_farthest_gait_from_a_free_start_within_a_small_rate_bound_moves_as_the_square_of_the_bound(name):
    """As from a fixed start (above), with the start shape free too: unscaled, stretching's ``d / r^2``
    was 0.064 at ``r = 1e-2`` and 0.028 at ``1e-3``, against 0.1055 at both scaled. Sliding's loops
    move at third order at its reference shape, at second elsewhere: scaled by the reference shape's
    loops alone, its plan within ``1e-3`` did not converge (``_guesses.free_start_score``)."""
    ratios = []
    for r in (1e-2, 1e-3):
        gait = plan(models.create(name), None, objective="displacement", direction=FORWARD, max_rate=r, start="free")
        assert gait.status is Status.OPTIMAL and gait.verification.passed
        ratios.append(gait.cycle_displacement[0] / r**2)
    assert ratios[0] > 0.1
    assert ratios[1] == pytest.approx(ratios[0], rel=1e-2)


def test_the_farthest_open_stroke_within_a_small_rate_bound_moves_as_the_bound():
    """An open free stroke moves at first order in its size (``g ~ exp(A(s0) delta)``): its farthest
    swim within ``|u| <= r`` moves ``d / r`` -> a limit. Unscaled, ``r = 1e-5`` fell 3.6e-4 short of
    it; the objective is scaled by the straight start's displacement."""
    sw = models.purcell(link_lengths=(1.0, 2.0, 1.0))
    ratios = []
    for r in (1e-3, 1e-5):
        planner = Planner(sw, objective="displacement", direction=FORWARD, duration=2.0, max_rate=r, periodic=False, start="free", end="free", starts=2)
        # scaled by the straight start's d ~ 0.67 r (its loops', ~r^2, would scale it 1e5 times too much at r = 1e-5)
        assert planner._base.objective_scaling == pytest.approx(10.0 ** round(-np.log10(0.67 * r)))
        gait = planner.solve()
        assert gait.status is Status.OPTIMAL and gait.verification.passed
        ratios.append(gait.cycle_displacement[0] / r)
    assert ratios[1] == pytest.approx(ratios[0], rel=5e-5)


def test_a_rate_bound_within_which_no_loop_moves_as_far_as_the_solver_resolves_is_refused():
    """Below ``limits.MIN_LOOP_DISPLACEMENT`` per cycle the displacement is lost in IPOPT's
    tolerance on the dynamics: refused before anything is built, naming the bound. An open
    free stroke moves at first order (its straight start), so its loops do not bound it."""
    with pytest.raises(errors.InputError, match=r"max_rate = \[1e-05, 1e-05, 1e-05\].* moves 3\.4\d*e-13 per cycle along the direction, below 1e-12"):
        Planner(models.stretching(), objective="displacement", direction=FORWARD, max_rate=1e-5)
    with pytest.raises(errors.InputError, match="below 1e-12"):  # at its reference shape sliding's loops move at third order
        Planner(models.sliding(), objective="displacement", direction=FORWARD, max_rate=1e-4)
    # not refused: an open stroke; a free start (its loops may lie where they move at second order);
    # the efficiency, which does not scale with the loop's size; an energy budget, which has its own floor
    Planner(models.stretching(), objective="displacement", direction=FORWARD, max_rate=1e-5, periodic=False, end="free")
    Planner(models.sliding(), objective="displacement", direction=FORWARD, max_rate=1e-4, start="free")
    Planner(models.stretching(), objective="efficiency", direction=FORWARD, max_rate=1e-5, start="reference")
    Planner(models.stretching(), objective="displacement", direction=FORWARD, max_energy=1e-6)


@pytest.mark.slow
def test_energy_budget_is_active_at_the_optimum():
    budget = 0.5
    gait = plan(models.purcell(), None, objective="displacement", direction=FORWARD, transverse="zero", max_energy=budget)
    assert gait.verification.passed
    assert gait.energy == pytest.approx(budget, rel=1e-6)
    # a larger budget moves farther
    more = plan(models.purcell(), None, objective="displacement", direction=FORWARD, transverse="zero", max_energy=2 * budget)
    assert more.cycle_displacement[0] > gait.cycle_displacement[0]


@pytest.mark.slow  # about 30 s: the budgeted plan refines twice, to 160 intervals
def test_a_large_energy_budget_moves_at_least_as_far_as_the_most_efficient_gait():
    """Sliding within 6 E*, E* the energy of its most efficient forward gait (fixed start): that
    gait is a feasible gait of the budgeted problem, so the farthest one moves at least as far,
    within the budget, and verifies (its re-solves on refined meshes creep: measured, 569 IPOPT
    iterations on 160 intervals, past the limit of 300 that had made this plan fail)."""
    kw = dict(direction=FORWARD, transverse="zero", start="reference")
    best = plan(models.sliding(), None, objective="efficiency", **kw)
    budget = 6 * best.energy_per_cycle
    farthest = plan(models.sliding(), None, objective="displacement", max_energy=budget, refine=4, **kw)
    assert farthest.status is Status.OPTIMAL and farthest.verification.passed
    assert farthest.energy_per_cycle <= budget * (1 + 1e-6)
    assert farthest.cycle_displacement[0] >= best.cycle_displacement[0] * (1 - 1e-6)


# ------------------------------------------------------------------ free strokes
def test_free_stroke_ending_at_its_start_reproduces_the_periodic_gait():
    sw, target = models.stretching(), (0.05, 0.0, 0.0)
    periodic = plan(sw, target, intervals=24, starts=2)
    stroke = plan(sw, target, intervals=24, starts=2, periodic=False, end="start")
    assert not stroke.periodic and stroke.verification.passed
    assert stroke.energy == pytest.approx(periodic.energy, rel=1e-7)
    np.testing.assert_allclose(stroke.node_shapes, periodic.node_shapes, atol=1e-5)
    # releasing the end shape can only lower the energy; the verification then checks no closure
    free = plan(sw, target, intervals=24, starts=2, periodic=False, end="free")
    assert free.energy <= periodic.energy * (1 + 1e-8)
    assert free.end_shape is None and free.verification.loop_closure == 0.0 and free.verification.passed
    assert "free stroke" in free.summary()


def test_free_stroke_to_a_given_end_shape():
    sw = models.stretching()
    end = np.array([np.pi / 4 + 0.2, 1.1, 0.9])
    gait = plan(sw, (0.05, 0.0, 0.0), intervals=24, starts=2, periodic=False, end=end)
    assert gait.verification.passed
    np.testing.assert_allclose(gait.sample([gait.duration])[0][0], end, atol=1e-8)
    np.testing.assert_allclose(gait.end_shape, end)
    from gaitopt import Gait

    again = Gait.from_dict(gait.to_dict())
    assert not again.periodic and again == gait


# ------------------------------------------------------------------ problem files and the CLI
PURCELL = 'model = "purcell"\n'


@pytest.mark.parametrize(
    "text, words",
    [
        (PURCELL + '[target]\nx = 0.1\n[gait]\nobjective = "displacement"\nmax_rate = 2.0\n', "takes no \\[target\\]"),
        (PURCELL + '[target]\n[gait]\nobjective = "displacement"\nmax_rate = 2.0\n', "takes no \\[target\\]"),  # an empty one too
        ('model = "scallop"\nexpect = "uncontrollable"\n[gait]\nobjective = "efficiency"\nperiodic = false\n', "periodic gaits only"),  # at load too
        (PURCELL + '[gait]\nobjective = "efficiency"\nperiodic = false\n', "periodic gaits only"),
        # the remedy in the file's own syntax too, not only the API's (session 21's hostile user)
        (PURCELL + '[gait]\nobjective = "efficiency"\nperiodic = false\n', "in a problem file's \\[gait\\]: periodic = true"),
        (PURCELL + '[gait]\nobjective = "displacement"\n', "in a problem file's \\[gait\\]: max_rate = ... or max_energy = ..."),
        (PURCELL + '[gait]\nobjective = "displacement"\nmax_rate = 1.0\ndirection = { x = 0 }\n', "all zero"),
        (PURCELL + '[gait]\nobjective = "displacement"\nmax_rate = 1.0\ndirection = { z = 1 }\n', "unknown key 'z' in gait.direction"),
        (PURCELL + '[target]\nx = 0.1\n[gait]\nperiodic = false\ncycles = 2\n', "cycles must be 1"),
        (PURCELL + '[gait]\nobjective = "displacement"\n', "keeps the displacement finite"),
        (PURCELL + '[target]\nx = 0.1\n[gait]\nperiodic = false\nend = "middle"\n', "gait.end must be"),
        (PURCELL + '[target]\nx = 0.1\n[gait]\nperiodic = "no"\n', "gait.periodic must be true or false"),
        (PURCELL + '[prescribed]\nduration = 1.0\n', "either samples"),
        (PURCELL + '[prescribed]\nduration = 1.0\nmean = [0, 0]\ncos = [[0.1, 0]]\n', "missing: sin"),
        (PURCELL + '[target]\nx = 0.1\n[prescribed]\nduration = 1.0\nsamples = [[0, 0], [0.1, 0], [0, 0]]\n', "remove \\[target\\]"),
        (PURCELL + '[prescribed]\nduration = 1.0\nsamples = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]\n', "\\(m, 2\\)"),
        # a hostile user's review (session 8): ragged lists, a misspelt objective without a target, tolerances
        (PURCELL + '[prescribed]\nduration = 1.0\nsamples = [[0, 0], [0.3], [0, 0]]\n', "\\(m, 2\\) array of sampled shapes"),
        (PURCELL + '[prescribed]\nduration = 1.0\nmean = [0, 0]\ncos = [[0.3, 0.0], [0.1]]\nsin = [[0, 0.3], [0, 0]]\n', "cos must be"),
        (PURCELL + '[gait]\nobjective = "efficency"\n', "\\[gait\\]: unknown objective 'efficency'; accepted: energy, effort"),
        (PURCELL + '[gait]\nobjectve = "efficiency"\n', "unknown key 'objectve' in \\[gait\\]"),
        (PURCELL + '[target]\nx = 0.1\n[discretisation]\nsearch = "growth"\n', "\\[discretisation\\]: search='growth' grows the best optimum of objective='efficiency'"),
        (PURCELL + '[gait]\nobjective = "efficiency"\n[discretisation]\nsearch = "grow"\n', "\\[discretisation\\]: unknown search 'grow'; accepted: screen, symmetric, none, growth"),
        (PURCELL + '[gait]\nobjective = "efficiency"\n[discretisation]\nsearch = 1\n', "unknown search 1"),
        (PURCELL + '[prescribed]\nduration = 1.0\nrtol = 2.0\nsamples = [[0, 0], [0.1, 0], [0, 0]]\n', "\\[prescribed\\]: rtol must be in \\(0, 1\\)"),
        (PURCELL + '[prescribed]\nduration = 1.0\ncycles = 0\nsamples = [[0, 0], [0.1, 0], [0, 0]]\n', "\\[prescribed\\]: cycles must be an integer >= 1"),
        (PURCELL + '[prescribed]\nduration = 1.0\ncycles = 2\nperiodic = false\nsamples = [[0, 0], [0.1, 0], [0.2, 0]]\n', "\\[prescribed\\]: a free stroke \\(periodic=False\\) is one horizon: cycles must be 1"),
        (PURCELL + '[prescribed]\nduration = 1.0\ntimes = [0, 1]\nmean = [0, 0]\ncos = [[0.1, 0]]\nsin = [[0, 0.1]]\n', "prescribed.times are the times of prescribed.samples"),
        (PURCELL + '[prescribed]\nduration = 1.0\ntimes = 1.0\nsamples = [[0, 0], [0.1, 0], [0, 0]]\n', "prescribed.times must be a list of numbers"),
        (PURCELL + '[prescribed]\nduration = 1.0\ntimes = [0, 0.7, 0.5]\nsamples = [[0, 0], [0.1, 0], [0, 0]]\n', "\\[prescribed\\]: times must run from 0 to the duration 1, got 0 to 0.5"),
        (PURCELL + '[prescribed]\nduration = 1.0\ntimes = [0, 0.7, 0.5, 1]\nsamples = [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0]]\n', "\\[prescribed\\]: times must increase: t\\[1\\] = 0.7, t\\[2\\] = 0.5"),
    ],
)
def test_problem_files_refuse_wrong_combinations_naming_the_file(tmp_path, text, words):
    from gaitopt import load_problem

    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(errors.ProblemFileError, match=words) as info:
        load_problem(path)
    assert str(path) in str(info.value)


def test_a_problem_file_whose_rate_bound_no_loop_resolves_is_refused_naming_the_file(tmp_path):
    """Found by the planner before it builds anything, not by the file's reader: the message still names the file."""
    from gaitopt import load_problem, solve_problem

    path = tmp_path / "tiny.toml"
    path.write_text('model = "stretching"\n[gait]\nobjective = "displacement"\ndirection = { x = 1 }\nmax_rate = 1e-6\n')
    problem = load_problem(path)
    with pytest.raises(errors.InputError, match="below 1e-12") as info:
        solve_problem(problem)
    assert str(info.value).startswith(f"{path}: objective='displacement'")


def test_a_prescribed_file_whose_gait_leaves_the_bounds_names_the_file(tmp_path):
    from gaitopt import solve_problem

    path = tmp_path / "wide.toml"  # found only by sampling the gait: at solve time, still naming the file
    path.write_text(PURCELL + '[prescribed]\nduration = 1.0\nmean = [0.0, 0.0]\ncos = [[3.0, 0.0]]\nsin = [[0.0, 0.3]]\n')
    with pytest.raises(errors.ShapeBoundsError, match="outside the model's bounds") as info:
        solve_problem(path)
    assert str(info.value).startswith(str(path))


def test_prescribed_problem_file_through_the_cli(tmp_path, capsys):
    from gaitopt import load_problem, solve_problem
    from gaitopt.cli import main

    path = tmp_path / "given.toml"
    path.write_text(
        PURCELL + '[prescribed]\nduration = 2.0\ncycles = 2\nmean = [0.0, 0.0]\ncos = [["pi/10", 0.0]]\nsin = [[0.0, "pi/10"]]\n'
    )
    gait = solve_problem(load_problem(path))
    assert gait.status is Status.PRESCRIBED and gait.cycles == 2 and gait.verification.passed
    tight = tmp_path / "tight.toml"  # the integrators' tolerances are keys of [prescribed] too
    tight.write_text(path.read_text().replace("cycles = 2\n", "cycles = 2\nrtol = 1e-12\natol = 1e-13\n"))
    v = solve_problem(load_problem(tight)).verification
    assert (v.rtol, v.atol) == (1e-12, 1e-13) and v.passed
    out = tmp_path / "given.json"
    assert main(["plan", str(path), "--quiet", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "prescribed" in text and "speed" in text and "efficiency" in text
    assert main(["verify", str(out)]) == 0


def test_a_prescribed_file_takes_sample_times(tmp_path):
    """Samples of a measured stroke at unequal times: the file's gait is simulate_gait's with those times."""
    from gaitopt import load_problem, simulate_gait, solve_problem

    path = tmp_path / "measured.toml"
    path.write_text(PURCELL + '[prescribed]\nduration = 1.0\ntimes = [0, 0.1, 0.4, 0.8, 1]\nsamples = [[0, 0], [0.2, 0.1], [0.1, 0.3], [-0.1, 0.1], [0, 0]]\n')
    problem = load_problem(path)
    assert problem.prescribed["times"] == [0.0, 0.1, 0.4, 0.8, 1.0]
    gait = solve_problem(problem)
    direct = simulate_gait(models.purcell(), [[0, 0], [0.2, 0.1], [0.1, 0.3], [-0.1, 0.1], [0, 0]], 1.0, times=[0, 0.1, 0.4, 0.8, 1])
    assert gait.status is Status.PRESCRIBED and gait.verification.passed
    np.testing.assert_allclose(gait.cycle_displacement, direct.cycle_displacement, atol=1e-14)
    np.testing.assert_allclose(gait.sample(np.array([0.1, 0.4, 0.8]))[0], [[0.2, 0.1], [0.1, 0.3], [-0.1, 0.1]], atol=1e-12)


def test_displacement_problem_file_through_the_cli(tmp_path, capsys):
    from gaitopt.cli import main

    path = tmp_path / "turn.toml"
    path.write_text(
        'model = "stretching"\n[gait]\nobjective = "displacement"\ndirection = { theta = 1.0 }\ntransverse = "zero"\nmax_rate = 2.0\n'
        "[discretisation]\nintervals = 16\nstarts = 1\n"
    )
    assert main(["plan", str(path), "--quiet"]) == 0
    assert "per cycle     displacement" in capsys.readouterr().out


def test_the_cli_chooses_the_global_search_and_refuses_one_that_does_not_apply(tmp_path, capsys):
    from gaitopt.cli import main

    path = tmp_path / "near.toml"
    path.write_text('model = "purcell"\n[target]\nx = 0.02\n[discretisation]\nintervals = 16\nstarts = 1\n')
    out = tmp_path / "near.json"
    assert main(["plan", str(path), "--quiet", "--search", "none", "--json", str(out)]) == 0
    assert Gait.load(out).optimality.search == "none"
    assert main(["plan", str(path), "--quiet", "--search", "growth"]) == 2
    assert "search='growth' grows the best optimum of objective='efficiency'" in capsys.readouterr().err
    given = tmp_path / "given.toml"
    given.write_text(PURCELL + '[prescribed]\nduration = 1.0\nmean = [0, 0]\ncos = [[0.1, 0]]\nsin = [[0, 0.1]]\n')
    assert main(["plan", str(given), "--quiet", "--search", "screen"]) == 2
    assert "--search is for planned gaits" in capsys.readouterr().err
    assert main(["plan", str(given), "--quiet", "--threads", "2"]) == 2  # it ran IPOPT in no thread, silently (session 21)
    assert f"--threads is for planned gaits; {given} simulates a [prescribed] gait" in capsys.readouterr().err


def test_problem_files_choose_the_global_search(tmp_path):
    """``search`` in [discretisation] reaches the planner as the API's keyword does."""
    from gaitopt.problem_file import load_problem

    path = tmp_path / "grow.toml"
    path.write_text(PURCELL + '[gait]\nobjective = "efficiency"\ndirection = { x = 1 }\ntransverse = "zero"\n[discretisation]\nsearch = "growth"\n')
    options = dict(load_problem(path).planner_options)
    assert options["search"] == "growth"
    assert Planner(models.purcell(), **{k: v for k, v in options.items()}).options.search.value == "growth"


def test_gait_files_check_the_problem_form_keys():
    from gaitopt import Gait

    gait = plan(models.stretching(), (0.05, 0.0, 0.0), intervals=12, starts=1, periodic=False, end="free", refine=0, throw=False)
    data = gait.to_dict()
    assert Gait.from_dict(data).end_shape is None and not Gait.from_dict(data).periodic
    with pytest.raises(errors.InputError, match="periodic"):
        Gait.from_dict({**data, "periodic": "yes"})
    with pytest.raises(errors.InputError, match="direction"):
        Gait.from_dict({**data, "direction": [1.0, 0.0]})
    with pytest.raises(errors.InputError, match="direction must not be all zero"):
        Gait.from_dict({**data, "direction": [0.0, 0.0, 0.0]})


def test_direction_weights_are_normalised_so_the_efficiency_does_not_scale_with_them(purcell_efficiency):
    g = purcell_efficiency
    assert g.efficiency((10.0, 0.0, 0.0)) == pytest.approx(g.efficiency((1.0, 0.0, 0.0)), rel=1e-12)
    d = g.cycle_displacement
    assert g.efficiency((1.0, 1.0, 0.0)) == pytest.approx((d[0] + d[1]) / np.sqrt(2) / np.sqrt(g.energy_per_cycle * g.duration))
    np.testing.assert_allclose(make_problem(models.purcell(), objective="efficiency", direction=(10.0, 0.0, 0.0)).direction, FORWARD)
    with pytest.raises(errors.InputError, match="direction must not be all zero"):
        g.efficiency((0.0, 0.0, 0.0))
    # session 21's hostile user: a string raised a bare ValueError, a mapping a TypeError, a wrong length blamed zeros
    for bad, words in (("x", "got 'x'"), ({"x": 1}, "got {'x': 1}"), ((1, 0), r"got \[1, 0\] \(shape \(2,\)\)")):
        with pytest.raises(errors.InputError, match=f"direction must be 3 finite weights on \\(x, y, theta\\) or None, {words}"):
            g.efficiency(bad)
    assert g.efficiency(np.array([[1.0, 0.0, 0.0]])) == g.efficiency((1.0, 0.0, 0.0))  # a row of 3 is flattened, as a target


def test_the_summary_quotes_a_maximised_objective_of_each_start_with_its_own_sign(purcell_efficiency):
    """The solver line listed the NLP's objectives, minus the efficiencies (session 21's hostile user)."""
    from dataclasses import replace

    from gaitopt.gait import SolverReport, StartReport

    runs = tuple(StartReport(f"loop {k}", 40, "Solve_Succeeded", 30, -v, 0.0, True) for k, v in enumerate((0.0642, 0.0535)))
    g = replace(purcell_efficiency, solver=SolverReport(runs, 0, 0.1, 1.0))
    assert "; efficiency values of converged starts 0.0535 .. 0.0642; N = 40" in g.summary()


@pytest.mark.parametrize(
    "name, source",
    [
        ("purcell", np.array([[0.1, 0.2]] * 3)),  # the swimmer does not move
        ("growing", Fourier([np.pi / 4, 1.0, 1.0], [[0.0, 0.3, 0.0]], [[0.0, 0.0, 0.3]])),  # b only: no dissipation, no motion
    ],
    ids=["motionless", "null-directions-only"],
)
def test_a_gait_that_dissipates_nothing_verifies_and_has_no_efficiency(name, source):
    """Its energy and displacement are noise (1e-25, 1e-13): the energy check is relative to what
    the integrator resolves, and a displacement within the tolerance has efficiency 0 (it read 0.35)."""
    g = simulate_gait(models.create(name), source, 1.0)
    assert g.energy_per_cycle < 1e-20 and np.abs(g.cycle_displacement).max() < 1e-10
    assert g.verification.passed and g.status is Status.PRESCRIBED
    assert g.efficiency() == 0.0 and g.efficiency(FORWARD) == 0.0


def test_the_api_takes_start_reference_as_problem_files_do():
    sw = models.purcell()
    np.testing.assert_array_equal(make_problem(sw, start="reference").start, make_problem(sw).start)
    np.testing.assert_array_equal(make_problem(sw, start=np.array([0.1, 0.2])).start, [0.1, 0.2])  # an array is no string


@pytest.mark.parametrize("scale", [1e-200, 1e200])
def test_extreme_direction_weights_normalise_without_overflow(scale):
    pb = make_problem(models.purcell(), objective="displacement", max_rate=1.0, direction=(scale, 0.0, scale))
    np.testing.assert_allclose(pb.direction, [2**-0.5, 0.0, 2**-0.5])


@pytest.mark.parametrize("parameters", [{}, {"link_lengths": (1e-5,) * 3, "c_par": 1e-3, "c_perp": 2e-3}], ids=["unit", "micro-scale"])
def test_the_energy_check_stays_relative_for_a_moving_gait_at_any_scale(parameters):
    """The floor that lets a motionless gait pass scales with the model: a 0.2% wrong energy fails
    for a swimmer of 10 um links too (an absolute floor let any factor pass there)."""
    from dataclasses import replace

    from gaitopt import verify

    g = simulate_gait(models.purcell(**parameters), Fourier([0.0, 0.0], [[0.5, 0.0]], [[0.0, 0.5]]), 1.0)
    assert g.verification.passed
    assert not verify(replace(g, energy=1.002 * g.energy)).passed
    assert verify(replace(g, energy=1.0005 * g.energy)).passed


def test_a_tiny_gait_keeps_its_efficiency_whatever_the_accepted_tolerance():
    """The zero threshold is the measured pose error, not the accepted tolerance: a loop of
    amplitude 1e-3 moves ~1e-7 per cycle, far below verify_tolerance=1e-3 but far above its error."""
    g = simulate_gait(models.purcell(), Fourier([0.0, 0.0], [[1e-3, 0.0]], [[0.0, 1e-3]]), 1.0, verify_tolerance=1e-3)
    d = float(np.hypot(*g.cycle_displacement[:2]))
    assert 1e-9 < d < 1e-3
    assert g.efficiency() == pytest.approx(d / np.sqrt(g.energy_per_cycle * g.duration), rel=1e-12)


def test_prescribed_files_take_the_tolerances_and_bound_check_their_messages_advise(tmp_path):
    """The messages advised a larger shape_tolerance, check_bounds=False and verify_tolerance, which [prescribed] lacked."""
    from gaitopt import load_problem, solve_problem

    base = PURCELL + '[prescribed]\nduration = 1.0\nmean = [0.0, 0.0]\ncos = [[3.0, 0.0]]\nsin = [[0.0, 0.3]]\n'
    path = tmp_path / "wide.toml"
    path.write_text(base + "check_bounds = false\nshape_tolerance = 1e-5\nverify_tolerance = 1e-5\n")
    kw = load_problem(path).prescribed
    assert (kw["check_bounds"], kw["shape_tolerance"], kw["verify_tolerance"]) == (False, 1e-5, 1e-5)
    gait = solve_problem(path)  # outside the bounds: simulated, and its verification fails there
    assert gait.status is Status.PRESCRIBED and not gait.verification.passed and "leave the model's bounds" in gait.failure()
    path.write_text(PURCELL + '[prescribed]\nduration = 1.0\nmean = [0.0, 0.0]\ncos = [[0.3, 0.0]]\nsin = [[0.0, 0.3]]\n'
                    'verify_tolerance = 1e-14\n')
    assert not solve_problem(path).verification.passed  # the file's tolerance reaches the verification
    for line, words in (("check_bounds = \"no\"\n", "prescribed.check_bounds must be true or false"),
                        ("shape_tolerance = -1\n", "shape_tolerance must be a positive"),
                        ("verify_tolerance = 0\n", "verify_tolerance must be a positive")):
        path.write_text(base + line)
        with pytest.raises(errors.ProblemFileError, match=words):
            load_problem(path)


def test_an_open_free_stroke_of_the_scallop_swims_as_its_path_independent_displacement_says():
    """The scallop theorem forbids net motion to closed paths only: with one shape variable the
    displacement of an open stroke depends on its end shapes alone (x = int A ds is exact), so the
    straight stroke between the plan's end shapes must reach the same pose."""
    sw = models.scallop()
    gait = plan(sw, (0.01, 0.0, 0.0), periodic=False, end="free")
    assert gait.status is Status.OPTIMAL and gait.verification.passed
    s0, s1 = (float(v) for v in gait.sample(np.array([0.0, gait.duration]))[0][:, 0])
    straight = simulate_gait(sw, lambda t: [s0 + (s1 - s0) * t], 1.0, periodic=False)
    np.testing.assert_allclose(straight.target, gait.target, atol=1e-8)
    assert gait.optimality.summary().startswith("no global search (0 ranked loops) and the straight stroke: 1 local minimum")
    assert gait.optimality.straight == 1
    from gaitopt import plot

    fig = plot.summary(gait)
    assert "free stroke, target" in fig.get_suptitle()
    assert "stroke end" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    farthest = plan(sw, None, objective="displacement", direction=FORWARD, periodic=False, end="free", max_rate=1.0)
    assert farthest.status is Status.OPTIMAL and farthest.cycle_displacement[0] > 0.1
    for closed in ("start", list(sw.reference_shape)):  # back to its start shape: a closed path, brackets needed
        with pytest.raises(errors.UncontrollableError, match="not gait controllable"):
            plan(sw, (0.01, 0.0, 0.0), periodic=False, end=closed)


@pytest.mark.slow
def test_the_straight_stroke_is_one_start_of_an_open_stroke_not_after_a_warm_start_nor_instead_of_a_search():
    from gaitopt._guesses import STRAIGHT_LABEL

    planner = Planner(models.purcell(), periodic=False, end="free", starts=2)
    first = planner.solve((0.05, 0.0, 0.0))
    assert first.succeeded and first.solver.runs[0].label.startswith(STRAIGHT_LABEL) and first.optimality.straight == 1
    again = planner.solve((0.055, 0.0, 0.0))  # the next row of a sweep: the warm start alone
    labels = [r.label for r in again.solver.runs]
    assert again.succeeded and labels[0] == "warm start" and not any(lb.startswith(STRAIGHT_LABEL) for lb in labels)
    budget = plan(models.purcell(), None, objective="displacement", direction=FORWARD, max_energy=1.0, periodic=False, end="free", starts=1)
    # the budgeted displacement's every-loop search runs whatever starts (on half the mesh, its
    # distinct optima then on the full mesh), the straight stroke besides
    assert budget.optimality.candidates == 8 and budget.optimality.straight == 1
    labels = [r.label for r in budget.solver.runs]
    assert labels[0].startswith(STRAIGHT_LABEL) and len(labels) >= 2 and all(lb.endswith("(half mesh)") for lb in labels[1:])
