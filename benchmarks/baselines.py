"""gaitopt against the baselines a user would try, measured side by side in one run.

1. The paper's constructive method: concatenated constant-rate square loops (eqs. 2.10-2.11)
   whose amplitudes come from the bracket directions (first order), then corrected by Newton
   on the simulated pose, for the same target and total duration.
2. A user without gaitopt: single shooting with scipy.optimize (SLSQP) on a Fourier-series
   gait (3 harmonics), over a hand-written numpy RFT model (in this file) integrated with
   solve_ivp, as GeometricSystemPlotter's Fourier-series gait optimiser does. It gets the
   same start shape and bounds (and rate bounds), and as initial guess the best bracket loop.
3. Scaling: gaitopt's solve time as the mesh grows (N = 20 .. 320) and as the N-link swimmer
   grows (3 .. 10 links); log-log slopes. One start without the global search (search='none'), so
   each row times one NLP.

Run:  python -m pip install ".[bench]" && python benchmarks/baselines.py
Writes benchmarks/results/baselines.md and baselines.json.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

import gaitopt
from gaitopt import _guesses as guesses
from gaitopt import lie, models, se2
from gaitopt.problem import cycle_displacement, make_problem
from gaitopt._simulate import simulate_piecewise

OUT = Path(__file__).resolve().parent / "results"


# ----------------------------------------------------------------------------- the user's numpy model
# A hand-written numpy RFT model of the two-link swimmers: what a user without gaitopt writes.
# Each link is a straight segment p(eta) = c0(s) + eta c1(s) on [lo(s), hi(s)], with dp/ds written
# out by hand. It shares no code with gaitopt's CasADi model (which check_numpy_model compares it to).
GX = np.array([-1.0, 1.0]) / np.sqrt(3.0)  # 2-point Gauss-Legendre, exact for straight segments


def _e(a: float) -> np.ndarray:
    return np.array([np.cos(a), np.sin(a)])


def _de(a: float) -> np.ndarray:
    return np.array([-np.sin(a), np.cos(a)])


def numpy_segments(model: str, s: np.ndarray, L: float = 1.0) -> list[tuple[float, float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """(lo, hi, c0, c1, dc0/ds, dc1/ds) of each straight segment."""
    n = len(s)
    Z = np.zeros((2, n))
    out = []
    if model == "stretching":
        sg, gp, gm = s
        d1p = Z.copy(); d1p[:, 0] = gp * _de(sg); d1p[:, 1] = _e(sg)
        d1m = Z.copy(); d1m[:, 0] = -gm * _de(-sg); d1m[:, 2] = _e(-sg)
        out += [(0.0, 1.0, np.zeros(2), gp * _e(sg), Z, d1p), (0.0, 1.0, np.zeros(2), gm * _e(-sg), Z, d1m)]
    elif model == "sliding":
        sg, a = s
        d0p = Z.copy(); d0p[:, 0] = -a * _de(sg); d0p[:, 1] = -_e(sg)
        d1p = Z.copy(); d1p[:, 0] = _de(sg)
        d0m = Z.copy(); d0m[:, 0] = -(L + a) * _de(-sg); d0m[:, 1] = _e(-sg)
        d1m = Z.copy(); d1m[:, 0] = -_de(-sg)
        out += [(a, 0.0, -a * _e(sg), _e(sg), d0p, d1p), (-L - a, 0.0, (L + a) * _e(-sg), _e(-sg), d0m, d1m)]
    elif model == "growing":
        sg, bp, bm = s
        d1p = Z.copy(); d1p[:, 0] = _de(sg)
        d1m = Z.copy(); d1m[:, 0] = -_de(-sg)
        out += [(0.0, bp, np.zeros(2), _e(sg), Z, d1p), (0.0, bm, np.zeros(2), _e(-sg), Z, d1m)]
    elif model == "telescopic":
        sg, ap, am = s
        for sign, a, k in ((1, ap, 1), (-1, am, 2)):
            d1 = Z.copy(); d1[:, 0] = sign * _de(sign * sg)
            d0 = Z.copy(); d0[:, 0] = sign * (L - a) * _de(sign * sg); d0[:, k] = -_e(sign * sg)
            out += [(0.0, L, np.zeros(2), _e(sign * sg), Z, d1), (a, 0.0, (L - a) * _e(sign * sg), _e(sign * sg), d0, d1)]
    else:
        raise ValueError(model)
    return out


def numpy_connection_and_metric(model: str, s: np.ndarray, c_par: float = 1.0, c_perp: float = 2.0, L: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Local connection A (3 x n) and dissipation metric M (n x n) by RFT."""
    n = len(s)
    R, V, W = np.zeros((3, 3)), np.zeros((3, n)), np.zeros((n, n))
    for lo, hi, c0, c1, d0, d1 in numpy_segments(model, np.asarray(s, float), L):
        speed = np.linalg.norm(c1)
        t = c1 / speed
        nn = np.array([-t[1], t[0]])
        K = c_par * np.outer(t, t) + c_perp * np.outer(nn, nn)
        for x in GX:
            eta = lo + (hi - lo) * (x + 1) / 2
            p = c0 + eta * c1
            Bxi = np.array([[1.0, 0.0, -p[1]], [0.0, 1.0, p[0]]])
            Bu = d0 + eta * d1
            dl = (hi - lo) / 2 * speed
            R += dl * Bxi.T @ K @ Bxi
            V += dl * Bxi.T @ K @ Bu
            W += dl * Bu.T @ K @ Bu
    A = -np.linalg.solve(R, V)
    return A, W + V.T @ A

# Small targets, which square loops reach inside the bounds, and larger ones, which they cannot.
CASES = [("stretching", (0.01, 0.0, 0.0)), ("stretching", (0.05, 0.0, 0.0)), ("stretching", (0.03, -0.02, 0.15)),
         ("sliding", (0.005, 0.0, 0.0)), ("growing", (0.01, 0.0, 0.0)), ("telescopic", (0.006, -0.004, 0.03))]
T = 1.0




# ----------------------------------------------------------------------------- 1. loops
def loop_construction(sw: gaitopt.Swimmer, target: np.ndarray) -> dict:
    """Concatenated bracket loops, amplitudes from the brackets, corrected by Newton."""
    words = [w for w in lie.hall_basis(sw.n_shape, 3) if lie.depth(w) >= 2]
    B = np.column_stack([lie.bracket(sw, w) for w in words])
    chosen, cols = [], []
    for k, w in enumerate(words):  # greedy: the first words whose brackets span se(2)
        if np.linalg.matrix_rank(np.column_stack(cols + [B[:, k]]), tol=1e-9) > len(cols):
            chosen.append(w)
            cols.append(B[:, k])
        if len(chosen) == 3:
            break
    Bc = np.column_stack(cols)
    depth = np.array([lie.depth(w) for w in chosen])
    goal = se2.log(target)

    def pieces(c: np.ndarray) -> list:
        # c_w is the signed bracket coefficient: loop size eps = |c|^(1/depth), so that the
        # displacement is c_w [w] + ..., linear in c to first order (a well-posed Newton problem)
        out = []
        for w, ck, k in zip(chosen, c, depth):
            if abs(ck) < 1e-14:
                continue
            word = w if ck > 0 else (w[1], w[0])  # the reversed loop generates -[w]
            out += lie.bracket_loop(sw, word, abs(ck) ** (1.0 / k))
        return out

    def displacement(a: np.ndarray) -> np.ndarray:
        return se2.log(simulate_piecewise(sw, pieces(a), rtol=1e-10, atol=1e-12).poses[-1])

    a = np.linalg.solve(Bc, goal)  # first order: sum_w c_w [w] = log g*
    def residual(a: np.ndarray) -> np.ndarray | None:
        try:
            return displacement(a) - goal
        except RuntimeError:  # the integrator fails where the loop leaves the physical shapes
            return None

    r = residual(a)
    for _ in range(40):  # damped Newton on the simulated pose (finite-difference Jacobian)
        if r is None or np.linalg.norm(r) < 1e-11:
            break
        h = 1e-4 * max(np.abs(a).max(), 1e-6)
        J = np.column_stack([(displacement(a + h * e) - displacement(a - h * e)) / (2 * h) for e in np.eye(3)])
        step, lam = np.linalg.solve(J, r), 1.0
        while lam > 1e-4:
            trial = residual(a - lam * step)
            if trial is not None and np.linalg.norm(trial) < np.linalg.norm(r):
                a, r = a - lam * step, trial
                break
            lam /= 2
        else:
            break
    ps = pieces(a)
    D = sum(d for d, _ in ps)
    scaled = [(d * T / D, u * D / T) for d, u in ps]  # constant-rate phases filling the duration T
    tr = simulate_piecewise(sw, scaled, rtol=1e-10, atol=1e-12)
    inside = bool(np.all(tr.shapes >= sw.lower - 1e-9) and np.all(tr.shapes <= sw.upper + 1e-9))
    return dict(energy=float(tr.energy[-1]), pose_error=float(np.linalg.norm(tr.poses[-1] - target)), in_bounds=inside,
                corrected=bool(r is not None and np.linalg.norm(r) < 1e-9),
                words=[lie.word_label(sw, w) for w in chosen], amplitudes=a.tolist())


# ----------------------------------------------------------------------------- 2. scipy
def scipy_fourier(sw: gaitopt.Swimmer, target: np.ndarray, harmonics: int = 3) -> dict:
    name, n = sw.name, sw.n_shape
    L = float(sw.parameters.get("length", 1.0))
    s0 = np.array(sw.reference_shape)
    rates = np.array([np.inf if r is None else r for r in sw.max_rate])
    w = 2 * np.pi / T
    H = np.arange(1, harmonics + 1)

    def shape(c: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        a, b = c[: n * harmonics].reshape(n, harmonics), c[n * harmonics :].reshape(n, harmonics)
        s = s0 + a @ (np.cos(H * w * t) - 1) + b @ np.sin(H * w * t)
        u = a @ (-H * w * np.sin(H * w * t)) + b @ (H * w * np.cos(H * w * t))
        return s, u

    cache: dict[bytes, np.ndarray] = {}

    def integrate(c: np.ndarray) -> np.ndarray:
        key = c.tobytes()
        if key not in cache:
            def rhs(t: float, z: np.ndarray) -> np.ndarray:
                s, u = shape(c, t)
                A, M = numpy_connection_and_metric(name, s, sw.c_par, sw.c_perp, L)
                xi = A @ u
                ct, st = np.cos(z[2]), np.sin(z[2])
                return np.array([ct * xi[0] - st * xi[1], st * xi[0] + ct * xi[1], xi[2], u @ M @ u])
            cache[key] = solve_ivp(rhs, (0.0, T), np.zeros(4), rtol=1e-8, atol=1e-10).y[:, -1]
        return cache[key]

    tt = np.linspace(0, T, 41)

    def inequalities(c: np.ndarray) -> np.ndarray:
        S, U = zip(*(shape(c, t) for t in tt))
        S, U = np.array(S), np.array(U)
        out = [(S - sw.lower).ravel(), (sw.upper - S).ravel()]
        for k in np.flatnonzero(np.isfinite(rates)):
            out += [rates[k] - U[:, k], rates[k] + U[:, k]]
        return np.concatenate(out)

    # initial guess: gaitopt's best bracket loop (a 2-harmonic Fourier loop), zero third harmonic
    pb = make_problem(sw)
    loop = guesses.ranked_loops(pb, s0, cycle_displacement(target, 1), 1)[0]
    c0 = np.zeros(2 * n * harmonics)
    for k in (1, 2):
        c0[k - 1 : n * harmonics : harmonics] = loop.radius * loop.a[k - 1]
        c0[n * harmonics + k - 1 :: harmonics] = loop.radius * loop.b[k - 1]
    t = time.perf_counter()
    res = minimize(lambda c: integrate(c)[3], c0, method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda c: integrate(c)[:3] - target}, {"type": "ineq", "fun": inequalities}],
                   options={"maxiter": 200, "ftol": 1e-10})
    wall = time.perf_counter() - t
    z = integrate(res.x)
    return dict(energy=float(z[3]), pose_error=float(np.linalg.norm(z[:3] - target)), success=bool(res.success),
                message=str(res.message), iterations=int(res.nit), evaluations=len(cache), time=wall)


def check_numpy_model() -> float:
    """Largest difference between the numpy and CasADi connections (the baseline's model is right)."""
    worst = 0.0
    rng = np.random.default_rng(0)
    for name in ("stretching", "sliding", "growing", "telescopic"):
        sw = models.create(name)
        for _ in range(5):
            s = sw.lower + (sw.upper - sw.lower) * (0.1 + 0.8 * rng.random(sw.n_shape))
            A, M = numpy_connection_and_metric(name, s)
            worst = max(worst, np.abs(A - sw.connection(s)).max(), np.abs(M - sw.metric(s)).max())
    return float(worst)


# ----------------------------------------------------------------------------- 3. scaling
def scaling() -> dict:
    sw = models.stretching()
    mesh = []
    for N in (20, 40, 80, 160, 320):
        P = gaitopt.Planner(sw, intervals=N, starts=1, refine=0, search="none")  # one NLP per mesh, no global search
        t = time.perf_counter()
        g = P.solve((0.05, 0.0, 0.0), throw=False)
        mesh.append(dict(N=N, time=time.perf_counter() - t, iterations=g.solver.iterations, status=g.status.value, build=P.build_time))
    links = []
    for n in range(3, 11):
        sw = models.nlink(n)
        P = gaitopt.Planner(sw, starts=1, refine=0, search="none")
        t = time.perf_counter()
        g = P.solve((0.02 * sw.length_scale, 0.0, 0.0), throw=False)
        links.append(dict(links=n, time=time.perf_counter() - t, iterations=g.solver.iterations, status=g.status.value, build=P.build_time))

    def slope(xs: list, ys: list) -> float:
        return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])

    return dict(mesh=mesh, links=links,
                mesh_slope=slope([r["N"] for r in mesh], [r["time"] for r in mesh]),
                mesh_slope_per_iteration=slope([r["N"] for r in mesh], [r["time"] / r["iterations"] for r in mesh]),
                links_slope=slope([r["links"] for r in links], [r["time"] for r in links]),
                links_slope_per_iteration=slope([r["links"] for r in links], [r["time"] / r["iterations"] for r in links]))


def main() -> None:
    t0 = time.perf_counter()
    model_check = check_numpy_model()
    rows = []
    for name, target in CASES:
        sw = models.create(name)
        target = np.array(target)
        t = time.perf_counter()
        g1 = gaitopt.plan(sw, target, starts=1, search="none")  # one start, as scipy has
        t1 = time.perf_counter() - t
        t = time.perf_counter()
        g4 = gaitopt.plan(sw, target)
        t4 = time.perf_counter() - t
        if g4.regularization == "effort_term":
            # the energy alone, under the rate bounds scipy also has: a like-for-like comparison
            g4 = gaitopt.plan(sw, target, null_effort=0.0, initial_guess=g4)
        loops = loop_construction(sw, target)
        sp = scipy_fourier(sw, target)
        rows.append(dict(model=name, target=target.tolist(), gaitopt_energy=g4.energy, gaitopt_error=g4.verification.pose_error_norm,
                         gaitopt_status=g4.status.value, gaitopt_time_1=t1, gaitopt_energy_1=g1.energy, gaitopt_time_4=t4,
                         loops=loops, scipy=sp))
    sc = scaling()
    total = time.perf_counter() - t0
    OUT.mkdir(exist_ok=True)
    (OUT / "baselines.json").write_text(json.dumps(dict(rows=rows, scaling=sc, numpy_model_difference=model_check), indent=1))

    L = ["# gaitopt against the baselines", "",
         "Written by `python benchmarks/baselines.py` in one run "
         f"({total:.0f} s on this 2-core machine). Duration T = 1, one cycle, C_perp/C_par = 2.",
         f"The numpy RFT model used by the scipy baseline agrees with gaitopt's to {model_check:.1e}.", "",
         "## Energy and accuracy", "",
         "gaitopt's energy is its default planner's (4 starts and the global search); for the growing model, whose default adds a small effort term on the",
         "non-dissipating growth rates, it is re-solved with `null_effort=0` (energy alone, rate bounds as scipy has).", "",
         "| model | target | gaitopt energy (default planner) | pose error | loops energy | loops error | loops in bounds | scipy energy | scipy error | scipy ok |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lp, sp = r["loops"], r["scipy"]
        L.append(f"| {r['model']} | {tuple(r['target'])} | {r['gaitopt_energy']:.4g} | {r['gaitopt_error']:.1e} | {lp['energy']:.4g} | "
                 f"{lp['pose_error']:.1e} | {lp['in_bounds']} | {sp['energy']:.4g} | {sp['pose_error']:.1e} | {sp['success']} |")
    L += ["", "## Ratios (measured in this run)", "",
          "| model | target | loops energy / gaitopt | scipy energy / gaitopt | scipy time / gaitopt time (1 start, search='none') | scipy time / gaitopt time (default planner) |",
          "|---|---|---|---|---|---|"]
    for r in rows:
        sp = r["scipy"]
        L.append(f"| {r['model']} | {tuple(r['target'])} | {r['loops']['energy'] / r['gaitopt_energy']:.2f} | "
                 f"{sp['energy'] / r['gaitopt_energy']:.3f} | {sp['time'] / r['gaitopt_time_1']:.1f} | {sp['time'] / r['gaitopt_time_4']:.1f} |")
    L += ["", "Acceptance: gaitopt reaches the target to 1e-6: "
          f"{all(r['gaitopt_error'] < 1e-6 for r in rows)}; at least 20x faster than scipy (single start): "
          f"{all(r['scipy']['time'] / r['gaitopt_time_1'] >= 20 for r in rows)}; energy no higher than scipy's: "
          f"{all(r['gaitopt_energy'] <= r['scipy']['energy'] * (1 + 1e-6) for r in rows)}; lower than the loops' for every target: "
          f"{all(r['gaitopt_energy'] < r['loops']['energy'] for r in rows)}.", "",
          "## Where gaitopt or a baseline falls short, and why", ""]
    short = []
    for r in rows:
        sp, lp = r["scipy"], r["loops"]
        if r["gaitopt_error"] >= 1e-6:
            short.append(f"- {r['model']} {tuple(r['target'])}: gaitopt's verified pose error {r['gaitopt_error']:.1e} misses 1e-6.")
        if sp["time"] / r["gaitopt_time_1"] < 20:
            short.append(f"- {r['model']} {tuple(r['target'])}: only {sp['time'] / r['gaitopt_time_1']:.1f}x faster than scipy "
                         f"(scipy took {sp['time']:.1f} s, {sp['evaluations']} integrations).")
        if r["gaitopt_energy"] > sp["energy"] * (1 + 1e-6):
            short.append(f"- {r['model']} {tuple(r['target'])}: scipy found a cheaper gait ({sp['energy']:.4g} vs {r['gaitopt_energy']:.4g}); "
                         "both are local optima under the same constraints, and gaitopt's bracket-loop starts did not reach scipy's basin.")
        if not lp["corrected"] or not lp["in_bounds"]:
            short.append(f"- loops, {r['model']} {tuple(r['target'])}: the square-loop construction "
                         f"{'did not reach the target (error ' + format(lp['pose_error'], '.1e') + ')' if not lp['corrected'] else 'reached the target'}"
                         + (" and leaves the shape bounds: square loops large enough for this target exceed the box"
                            if not lp["in_bounds"] else ": the damped Newton correction stalled")
                         + ", so its energy is not a like-for-like comparison.")
    L += short or ["- Nowhere in this run."]
    L += ["", "## Scaling", "",
          "| N (stretching) | solve [s] | iterations | status |", "|---|---|---|---|"]
    L += [f"| {m['N']} | {m['time']:.3f} | {m['iterations']} | {m['status']} |" for m in sc["mesh"]]
    L += ["", f"log-log slope of solve time against N: {sc['mesh_slope']:.2f} ({sc['mesh_slope_per_iteration']:.2f} per IPOPT iteration)", "",
          "| links (N-link) | solve [s] | iterations | status |", "|---|---|---|---|"]
    L += [f"| {m['links']} | {m['time']:.3f} | {m['iterations']} | {m['status']} |" for m in sc["links"]]
    L += ["", f"log-log slope of solve time against the number of links: {sc['links_slope']:.2f} "
          f"({sc['links_slope_per_iteration']:.2f} per IPOPT iteration)"]
    (OUT / "baselines.md").write_text("\n".join(L) + "\n")
    print("\n".join(L))


if __name__ == "__main__":
    main()
