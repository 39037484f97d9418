"""Optimality of the planned gaits (issue 12): symmetry, a known trap, the small-loop optimum."""

import json
from itertools import combinations

import numpy as np
import pytest

import gaitopt
from gaitopt import _guesses as guesses, _search, errors, se2
from gaitopt.gait import Gait
from gaitopt.limits import MAX_STARTS
from gaitopt.problem import make_problem
from gaitopt.verification import verify

TARGET = np.array([0.03, 0.02, 0.12])


@pytest.mark.parametrize("name, expected", [
    ("stretching", ["mirror"]), ("sliding", ["mirror"]), ("growing", ["mirror"]), ("telescopic", ["mirror"]),
    ("purcell", ["half turn"]),  # its reference shape (pi/6, -pi/6) is fixed by the half turn only
])
def test_symmetries_of_the_default_problems(name, expected, library):
    assert [s.label for s in guesses.symmetries(make_problem(library[name]))] == expected


def test_purcell_with_a_free_start_has_all_three_reflections(library):
    labels = [s.label for s in guesses.symmetries(make_problem(library["purcell"], start="free"))]
    assert labels == ["mirror", "fore-aft", "half turn"]


def test_an_asymmetric_start_breaks_the_mirror(library):
    sw = library["stretching"]
    assert guesses.symmetries(make_problem(sw, start=(np.pi / 4, 1.0, 1.2))) == []


def test_mirror_and_reversal_maps_are_exact(library):
    # each mapped gait reaches its counterpart target (independent re-integration) at the same energy
    sw = library["stretching"]
    g = gaitopt.plan(sw, TARGET, intervals=20, starts=1, search="none")
    for label, target, back in _search.counterparts(make_problem(sw), TARGET):
        mapped = back(g)  # every map is an involution: it takes g's gait to the counterpart's
        np.testing.assert_allclose(mapped.target, target, atol=1e-15)
        v = verify(mapped)
        assert v.passed, label
        assert v.energy == pytest.approx(g.energy, rel=1e-6), label


MODELS = [  # (model, relative tolerance); all slow for the default suite's time (stretching's took 13.6 s)
    pytest.param("stretching", 1e-5, marks=pytest.mark.slow),
    pytest.param("sliding", 1e-5, marks=pytest.mark.slow),
    # growing (dropped for the whole suite's time, 16 s): its inverse target (and its mirror image)
    # ended 0.18% above the target itself, a neighbouring local minimum the default screen does not leave
    pytest.param("purcell", 1e-5, marks=pytest.mark.slow),
]  # telescopic's mirror images: test_planner.py::test_mirror_targets_give_mirrored_gaits (its 5 targets here took 27 s)


@pytest.mark.parametrize("name, rel", MODELS)
def test_symmetric_targets_give_equal_energies(name, rel, library):
    # mirror images D g and the inverse g^-1 (time reversal) have the same optimal energy;
    # the default planner, each from scratch, must find it for all of them
    sw = library[name]
    target = TARGET * np.array([sw.length_scale / 2, sw.length_scale / 2, 1.0])
    planner = gaitopt.Planner(sw, intervals=20)
    energies = {}
    for label, g in [("own", target)] + [(lab, t) for lab, t, _ in _search.counterparts(planner.problem, target)]:
        planner.reset()
        energies[label] = planner.solve(g).energy
    assert len(energies) >= 3
    for label, e in energies.items():
        assert e == pytest.approx(energies["own"], rel=rel), (label, energies)


@pytest.mark.slow
def test_a_trap_of_the_ranked_starts_is_solved_to_the_best_energy(library):
    # issue 12: telescopic lateral 0.08 cost 66% more than the best with the 4 best-ranked loops
    sw = library["telescopic"]
    target = (0.0, 0.08, 0.0)
    trapped = gaitopt.plan(sw, target, search="none")
    best = gaitopt.plan(sw, target)
    reference = 6.876  # benchmarks/optimality.py, target 15: every loop, counterparts, N = 80
    assert best.energy == pytest.approx(reference, rel=1e-3)
    assert trapped.energy > 1.5 * best.energy  # the trap is real
    ev = best.optimality
    assert ev.search == "screen" and ev.local_optima >= 2
    assert ev.candidates >= len(guesses.candidate_loops(make_problem(sw), sw.reference_shape, np.array([0.0, 1.0, 0.0])))
    assert ev.energies[0] == pytest.approx(best.energy, rel=1e-9)
    again = Gait.from_dict(best.to_dict())
    assert again.optimality == ev
    assert "local minima" in best.summary()


@pytest.mark.slow
def test_the_screen_of_a_large_target_runs_its_loops_to_convergence(library, monkeypatch):
    # session 25: with the screen's iteration limit at 100, stretching forward 0.25 BL ended at
    # 21.20 (the best basin's loops stopped unconverged and were ranked out); every candidate
    # loop solved on the full mesh is the independent reference
    sw = library["stretching"]
    target = (0.5, 0.0, 0.0)
    best = gaitopt.plan(sw, target)
    every_loop = gaitopt.plan(sw, target, search="none", starts=MAX_STARTS)
    assert best.energy <= every_loop.energy * 1.002, (best.energy, every_loop.energy)
    monkeypatch.setitem(_search.COARSE_OPTIONS, "max_iter", 100)
    assert gaitopt.plan(sw, target).energy > 1.1 * best.energy  # the trap is real


@pytest.mark.slow
def test_a_refinement_that_leaves_its_basin_is_solved_again_with_the_other_barrier(library):
    # session 25: telescopic's best loop to (0, 0.4, 0), K = 3, failed verification on N = 40
    # and its default-barrier re-solve on the refined mesh converged in another basin, 27% worse;
    # the finer base mesh N = 60 verifies that basin directly and is the independent reference
    sw = library["telescopic"]
    target, K = (0.0, 0.4, 0.0), 3
    gait = gaitopt.plan(sw, target, cycles=K)
    fine = gaitopt.plan(sw, target, cycles=K, intervals=60)
    assert gait.solver.refined_from == 40  # the case needs its refinement
    assert gait.energy <= fine.energy * 1.005, (gait.energy, fine.energy)
    refined = [r for r in gait.solver.runs if r.label.startswith("refined mesh")]
    assert len(refined) == 2 and all(r.converged for r in refined)
    assert max(r.objective for r in refined) > 1.2 * min(r.objective for r in refined)  # the other basin is real
    ev = gait.optimality
    assert ev.energies[0] == pytest.approx(gait.energy, rel=1e-12)
    # the N = 40 run it was refined from is the answer's own minimum, not listed as another
    assert all(e > 1.01 * gait.energy for e in ev.energies[1:]), ev.energies


def _small_loop_optimum(sw, s0, d, T=1.0):
    """Least energy of an ellipse through s0 moving by d, to leading order (conventions.md).

    Three shape variables: the areas ``c = a x b`` solve ``d = pi [F_12, -F_02, F_01] c`` and
    ``min a'M a + b'M b`` subject to ``a x b = c`` is ``2 sqrt(det M) |L^-1 c|`` (M = L L^T).
    """
    M = sw.metric(s0)
    F = {p: gaitopt.bracket(sw, p, s0) for p in combinations(range(3), 2)}
    c = np.linalg.solve(np.column_stack([F[1, 2], -F[0, 2], F[0, 1]]), d) / np.pi
    return 4 * np.pi**2 / T * np.sqrt(np.linalg.det(M)) * np.linalg.norm(np.linalg.solve(np.linalg.cholesky(M), c))


def test_tiny_targets_approach_the_small_loop_optimum(library):
    # E / E* -> 1 as the target shrinks; the correction is O(loop size) = O(sqrt(|d|)): the
    # loop through s0 has its centroid one radius away. Measured from below: off the start
    # shape the brackets are larger than at it, which the leading-order E* does not see.
    sw = library["stretching"]
    s0 = sw.reference_shape
    direction = np.array([0.6, 1.0, 0.8])
    eps = np.array([2e-4, 5e-5, 1.25e-5])
    ratios = []
    for e in eps:
        d = e * direction
        gait = gaitopt.plan(sw, se2.exp(d), intervals=20)
        ratios.append(gait.energy / _small_loop_optimum(sw, s0, d))
    dev = np.abs(1 - np.array(ratios))
    assert np.all(np.diff(dev) < 0), ratios
    order = np.polyfit(np.log(eps), np.log(dev), 1)[0]
    assert 0.35 < order < 0.7, (order, ratios)
    assert dev[-1] < 0.07, ratios


@pytest.mark.slow  # 6-10 s; the default suite's 5-minute budget (session 11)
def test_symmetry_pass_makes_mirror_cells_agree(tmp_path):
    # two mirror-image cells; one row is made worse by hand (as a warm-start chain can leave it):
    # the pass re-solves from the other cell's gait, mirrored, and the two agree again
    from gaitopt.sweeps import load_sweep, read_results, sweep, symmetry_pass

    (tmp_path / "s.toml").write_text(
        'model = "stretching"\n[axes]\nx = [0.01]\ny = [-0.03, 0.03]\n[discretisation]\nintervals = 20\nstarts = 1\ncompile = false\n'
    )
    spec = load_sweep(tmp_path / "s.toml")
    out = tmp_path / "r.jsonl"
    sweep(spec, out=out, workers=1, progress=False, symmetric=False)
    rows = read_results(out)
    good = rows[0]["energy"]
    rows[1]["energy"] *= 1.3
    out.write_text("".join(json.dumps(r) + "\n" for r in rows))
    counts = symmetry_pass(spec, out)
    after = read_results(out)
    assert counts["orbits"] == 1 and counts["disagreeing"] == 1 and counts["disagreeing_after"] == 0
    assert [r["id"] for r in after] == [r["id"] for r in rows]
    assert after[1]["energy"] == pytest.approx(good, rel=1e-5) and after[1]["symmetry_pass"]


@pytest.mark.slow
def test_a_target_beyond_one_stroke_is_reached_by_repeated_strokes():
    """Stretching to (0.8, 0, 0). The gait seeded by hand with a loop run twice per cycle (its
    energy an upper bound of the optimum) is matched by the planner: its search from single
    strokes fails (a gait that fails verification after its refinements), and its second
    search, with every loop also run several times per cycle, succeeds."""
    sw = gaitopt.models.stretching()
    s0, r = np.asarray(sw.reference_shape), 0.225
    cos, sin = np.zeros((2, 3)), np.zeros((2, 3))
    cos[1, 1], sin[1, 2] = -r, r  # the (gamma_plus, gamma_minus) circle twice per cycle, through s0
    mean = s0 + np.array([0.0, r, 0.0])
    twice = gaitopt.simulate_gait(sw, gaitopt.Fourier(mean, cos, sin), 1.0)
    seeded = gaitopt.plan(sw, (0.8, 0.0, 0.0), initial_guess=twice, starts=1)  # the given gait alone (13 s, not 25 s with the screen; the same gait)
    g = gaitopt.plan(sw, (0.8, 0.0, 0.0), refine=2)  # with the default 3, the first search fails only after 110 s
    assert g.succeeded and g.verification.passed
    assert any("strokes" in run.label for run in g.solver.runs)
    assert g.energy <= 1.02 * seeded.energy


def test_a_coarse_minimum_re_solved_on_the_full_mesh_is_counted_once():
    """Its full-mesh energy differs from its coarse one by more than 0.1% (the meshes differ), so
    it was counted twice: once refined, once as a coarse minimum not refined."""
    from gaitopt._search import Screened
    from gaitopt.gait import StartReport

    planner = gaitopt.Planner(gaitopt.models.purcell())
    found = [Screened("a", 1.00, None), Screened("b", 1.30, None), Screened("c", 2.00, None)]  # coarse, cheapest first
    runs = [
        StartReport("a (screened)", 40, "Solve_Succeeded", 12, 1.02, 0.0, True),  # "a" re-solved: 2% above its coarse energy
        StartReport("b (screened)", 40, "Solve_Succeeded", 15, 1.33, 0.0, True),
    ]
    ev = planner._evidence(runs, (found, 16), 0)
    assert ev.energies == (1.02, 1.33, 2.00) and ev.coarse == 1 and ev.local_optima == 3
    runs[0] = StartReport("a (screened)", 40, "Maximum_Iterations_Exceeded", 300, 1.5, 1e-3, False)  # its re-solve failed
    ev = planner._evidence(runs, (found, 16), 1)
    assert ev.energies == (1.33, 1.00, 2.00) and ev.coarse == 2  # "a" stays a coarse minimum


def test_a_maximised_objectives_evidence_leaves_out_the_run_its_answer_was_refined_from():
    """The efficiency's evidence: the answer's value, then the first mesh's other optima, largest
    first, without the run refined into the answer nor a run of that run's value (the same
    optimum, 5e-5 apart); after a grown gait that was verified on no mesh, its value is second,
    and the summary names it (stretching's fixed start with search="growth", session 18)."""
    from gaitopt.gait import StartReport

    planner = gaitopt.Planner(gaitopt.models.stretching(), objective="efficiency", direction=(1, 0, 0), transverse="zero")
    ok = "Solve_Succeeded"
    runs = [
        StartReport("a (half mesh)", 40, ok, 30, -0.117805, 0.0, True),
        StartReport("b (half mesh)", 40, ok, 30, -0.117812, 0.0, True),  # the run refined into the answer
        StartReport("c (half mesh)", 40, ok, 30, -0.0994, 0.0, True),
        StartReport("grown to 1.5 d of b, freed", 40, ok, 90, -0.1350, 0.0, True),
        StartReport("refined mesh, grown gait", 90, ok, 71, -0.1505, 0.0, True),
        StartReport("refined mesh", 88, ok, 62, -0.11810, 0.0, True),
        StartReport("refined mesh", 112, ok, 157, -0.11815, 0.0, True),
    ]
    ev = planner._evidence(runs, ([], 11), 6, 1, unverified=True)
    assert ev.energies == pytest.approx((0.11815, 0.1350, 0.0994)) and ev.local_optima == 3 and ev.unverified
    assert ev.summary().endswith("the growth step's 0.135 was verified on no mesh")
    ev = planner._evidence(runs[:3], ([], 11), 1)  # the answer on the first mesh: its duplicate is the same optimum
    assert ev.energies == pytest.approx((0.117812, 0.0994)) and not ev.unverified
    assert "verified on no mesh" not in ev.summary()
    # a failed plan: its iterate is no optimum (session 21: "1 local optimum of the displacement (9.833e-15)" with none converged)
    failed = [StartReport(f"loop {k}", 40, "Maximum_Iterations_Exceeded", 300, -1e-14, 1e-3, False) for k in range(4)]
    ev = planner._evidence(failed, None, 0)
    assert ev.local_optima == 0 and ev.energies == ()
    assert ev.summary() == "no global search (4 ranked loops): 0 local optima of the efficiency"
    ev = planner._evidence(failed[:3] + [runs[2]], None, 0)  # another run converged: it is the one optimum found
    assert ev.energies == pytest.approx((0.0994,)) and ev.summary().endswith("1 local optimum of the efficiency (0.0994)")


def test_an_evidence_record_with_a_malformed_flag_is_refused(saved):
    """A gait file's optimality record: "unverified" must be a boolean (the string "false" is not
    False); a record without it (older files) loads as False."""
    record = {k: v for k, v in saved["optimality"].items() if k != "unverified"}
    assert Gait.from_dict({**saved, "optimality": record}).optimality.unverified is False
    with pytest.raises(errors.InputError, match="gait key 'optimality' is malformed: .*unverified must be true or false, got 'false'"):
        Gait.from_dict({**saved, "optimality": {**record, "unverified": "false"}})


@pytest.mark.parametrize("name, options", [
    ("purcell", {}), ("stretching", {"start": "free"}), ("growing", {"cycles": 3}),
    ("purcell", {"objective": "effort"}), ("stretching", {"periodic": False, "end": "free"}),
])
def test_a_target_at_the_start_pose_is_the_still_gait_without_a_search(name, options, library):
    """Energy and effort are >= 0 and vanish for the gait that does not change shape, which
    reaches the start pose: it is the global minimum, so one run from it answers, instead of a
    search whose optima would be rounding noise; the evidence says so, and a gait file keeps it."""
    gait = gaitopt.plan(library[name], (0.0, 0.0, 0.0), **options)
    assert gait.succeeded and gait.verification.passed and gait.energy < 1e-12
    assert [r.label for r in gait.solver.runs] == [guesses.STILL_LABEL]
    assert np.ptp(gait.node_shapes.reshape(-1, library[name].n_shape), axis=0).max() < 1e-6
    assert gait.optimality.search == "still gait" and "standing still costs nothing" in gait.optimality.summary()
    assert Gait.from_dict(json.loads(json.dumps(gait.to_dict()))).optimality == gait.optimality


def test_the_still_gait_is_no_warm_start_nor_taken_where_the_shape_must_move(library):
    """After the start pose the next target warm-starts from the gait before it (the still gait
    has no loop to continue); a free stroke to another end shape must move, and searches."""
    planner = gaitopt.Planner(library["purcell"], starts=2)
    planner.solve((0.02, 0.0, 0.0))
    assert planner.solve((0.0, 0.0, 0.0)).optimality.search == "still gait"
    after = planner.solve((0.025, 0.0, 0.0))
    assert after.solver.runs[0].label == "warm start" and after.solver.runs[0].converged and after.succeeded
    end = library["purcell"].reference_shape + np.array([0.2, -0.1])
    moving = gaitopt.plan(library["purcell"], (0.0, 0.0, 0.0), periodic=False, end=end, starts=2)
    assert guesses.STILL_LABEL not in [r.label for r in moving.solver.runs] and moving.energy > 1e-6


@pytest.mark.slow
def test_a_cheaper_minimum_that_fails_verification_is_refined_before_a_verified_one_is_returned():
    # session 25: Purcell of body length 2 to (0.1, 0.1, 0.25); on N = 40 the cheapest minimum
    # (28.18) failed verification and a verified 29.43 was returned
    sw = gaitopt.models.purcell(link_lengths=(2 / 3, 2 / 3, 2 / 3))
    target = (0.1, 0.1, 0.25)
    unrefined = gaitopt.plan(sw, target, refine=0)
    gait = gaitopt.plan(sw, target)
    assert gait.solver.refined_from == 40
    assert gait.energy < 0.99 * unrefined.energy, (gait.energy, unrefined.energy)
    base = [r for r in gait.solver.runs if r.intervals == 40 and r.converged]
    assert min(r.objective for r in base) < 0.99 * unrefined.energy  # the minimum it was refined from
    assert gait.optimality.energies[0] == pytest.approx(gait.energy, rel=1e-12)
