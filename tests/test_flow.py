"""The 3-D Stokes-flow model (regularized Stokeslets): slender-body theory, convergence,
the scallop theorem, mirror symmetry, its own error estimate, and the verify/CLI paths.

References for the rod tests:
* G. K. Batchelor (1970), "Slender-body theory for particles of arbitrary cross-section in
  Stokes flow", J. Fluid Mech. 44, 419-440: a straight cylinder of length l and radius a
  has drag per unit length C_par = 2 pi mu / (ln(2 l / a) - 3/2) along its axis and
  C_perp = 4 pi mu / (ln(2 l / a) - 1/2) across it, up to relative O(1 / ln(l / a)^2).
* J. B. Keller & S. I. Rubinow (1976), "Slender-body theory for slow viscous flow",
  J. Fluid Mech. 75, 705-714: the local operator ln(4 s (l - s) / a^2) (I + t t) + I - 3 t t
  that the blob eps = sqrt(e) a reproduces (gaitopt/flow.py).
* T. Goetz (2000), "Interactions of fibers and flow: asymptotics, theory and numerics",
  PhD thesis, Kaiserslautern: the Legendre polynomials diagonalise the finite-part integral,
  int_{-1}^{1} (P_n(y) - P_n(x)) / |x - y| dy = -2 (1 + 1/2 + ... + 1/n) P_n(x).
"""

import dataclasses
from math import pi

import numpy as np
import pytest

import gaitopt
from gaitopt import models
from gaitopt.cli import main
from gaitopt._collocation import basis
from gaitopt.errors import InputError, UnknownNameError
from gaitopt.flow import BLOB_PER_RADIUS, FlowComparison, StokesModel, batchelor_drag, segment_kernel, stokes_verification

ROD = models.scallop(length=0.5)  # opened flat (sigma = pi/2) it is a straight rod of length 1 along y
FLAT = np.array([[pi / 2]])
STRETCHING = models.stretching()
RADIUS = 0.02  # slenderness 0.01 of the stretching body (length 2)


def rod_drag(slenderness, **options):
    """(C_par, C_perp) per unit length of the straight rod of length 1, mu = 1."""
    K = StokesModel(ROD, slenderness, viscosity=1.0, **options).resistance_matrices(FLAT)[0, 0]
    return K[1, 1], K[0, 0]


def stroke_gait(sw, stroke, intervals=20, degree=3):
    """A one-cycle Gait (duration 1) that follows the closed shape loop ``stroke(t)``.

    Radau nodes include both ends of every interval, so the loop is continuous (a
    reciprocal stroke then retraces its path exactly)."""
    b = basis(degree, "radau")
    t = (np.arange(intervals)[:, None] + b.tau[None, :]) / intervals
    nodes = np.array([[stroke(tt) for tt in row] for row in t])
    return gaitopt.Gait(
        swimmer=sw, target=np.zeros(3), cycles=1, duration=1.0, objective="energy", status="optimal",
        energy=0.0, effort=0.0, intervals=intervals, degree=degree, scheme="radau", node_shapes=nodes,
        node_poses=np.zeros(nodes.shape[:2] + (3,)), mesh=np.linspace(0.0, 1.0, intervals + 1),
    )


S0 = STRETCHING.reference_shape


def ellipse(t):
    return S0 + np.array([0.3 * (np.cos(2 * pi * t) - 1), 0.2 * np.sin(2 * pi * t), 0.1 * np.sin(2 * pi * t)])


def reciprocal(t):
    return S0 + np.sin(2 * pi * t) * np.array([0.3, 0.2, -0.1])


@pytest.fixture(scope="module")
def ellipse_comparison():
    return stokes_verification(stroke_gait(STRETCHING, ellipse), radius=RADIUS)


def test_segment_kernel_is_the_integral_of_point_stokeslets():
    """Closed-form segment integrals against a fine sum of point regularized Stokeslets."""
    eps = 0.05
    a, b = np.array([[0.1, -0.2]]), np.array([[0.7, 0.3]])
    x = np.array([[0.0, 0.0], [0.4, 0.05], [0.9, 0.6]])
    K = segment_kernel(x, a, b, eps)[:, :, 0, :]
    m = 20000
    s = (np.arange(m) + 0.5) / m
    y = a + s[:, None] * (b - a)
    dl = np.linalg.norm(b - a) / m
    for p in range(x.shape[0]):
        r = x[p] - y
        r2 = np.sum(r * r, axis=1)
        den = (r2 + eps**2) ** 1.5
        S = (np.eye(2)[None] * (r2 + 2 * eps**2)[:, None, None] + r[:, :, None] * r[:, None, :]) / den[:, None, None]
        assert np.allclose(K[p], S.sum(axis=0) * dl, rtol=1e-7, atol=1e-9)


def test_rod_drag_matches_slender_body_theory():
    """Batchelor's C_par and C_perp to 2% at slenderness 0.01 (measured: +1.7%, +1.3%)."""
    c_par, c_perp = rod_drag(0.01)
    ref_par, ref_perp = batchelor_drag(0.01)
    assert abs(c_par / ref_par - 1) < 0.02
    assert abs(c_perp / ref_perp - 1) < 0.02
    assert abs((c_perp / c_par) / (ref_perp / ref_par) - 1) < 0.01


def keller_rubinow_drag(slenderness, degree):
    """Keller-Rubinow slender-body theory for a straight cylinder of length 1, solved by
    Galerkin on Legendre force densities of ``degree`` (an independent computation: no
    Stokeslets, no blob). x = 2 s - 1: ln(4 s (1 - s) / a^2) = 2 ln(1/a) + ln(1 - x^2)."""
    theta, w = np.polynomial.legendre.leggauss(400)
    theta, w = (theta + 1) * pi / 2, w * pi / 2
    x, wx = np.cos(theta), w * np.sin(theta)  # x = cos(theta) tames the log at the ends
    P = np.polynomial.legendre.legvander(x, degree)
    log_term = P.T @ (wx[:, None] * np.log(1 - x**2)[:, None] * P)
    n = np.arange(degree + 1)
    harmonic = np.concatenate([[0.0], np.cumsum(1.0 / n[1:])])
    mass = 2 / (2 * n + 1)
    lg = np.log(1 / slenderness)
    rhs = np.zeros(degree + 1)
    rhs[0] = 16 * pi  # int P_0 8 pi mu U dx, mu = U = 1
    par = np.diag((4 * lg - 2 - 4 * harmonic) * mass) + 2 * log_term  # (I + t t) -> 2, (I - 3 t t) -> -2
    perp = np.diag((2 * lg + 1 - 2 * harmonic) * mass) + log_term  # both -> 1
    return np.linalg.solve(par, rhs)[0], np.linalg.solve(perp, rhs)[0]  # total force = length * c_0


def test_batchelor_is_keller_rubinow_with_uniform_force():
    assert np.allclose(keller_rubinow_drag(0.01, 0), batchelor_drag(0.01), rtol=1e-6)


@pytest.mark.parametrize("slenderness, tol", [(0.01, 7e-3), (0.002, 2e-3)])
def test_rod_drag_agrees_with_keller_rubinow_at_the_same_degree(slenderness, tol):
    """Stokeslet line and slender-body integral equation, same force-density space, agree;
    the gap (the blob's O(a / l) difference at the ends) shrinks with the slenderness."""
    for degree in (2, 3):
        ours = np.array(rod_drag(slenderness, degree=degree))
        assert np.allclose(ours, keller_rubinow_drag(slenderness, degree), rtol=tol)


def test_rod_drag_converges_as_points_are_refined():
    """Doubling the points divides the change by ~4 (second order), towards the same SBT value."""
    values = np.array([rod_drag(0.01, points_per_blob=p) for p in (0.5, 1, 2, 4)])
    steps = np.abs(np.diff(values, axis=0))
    assert np.all(steps[1:] < steps[:-1] / 3)
    assert np.all(np.abs(values[-1] / np.array(batchelor_drag(0.01)) - 1) < 0.02)


def test_drag_ratio_tends_to_two_only_logarithmically():
    """C_perp / C_par rises towards RFT's 2 as the rod thins, with SBT's deficit 2 / (ln(2/eps) - 1/2)."""
    eps = np.array([0.05, 0.01, 0.002])
    ratio = np.array([c_perp / c_par for c_par, c_perp in (rod_drag(e) for e in eps)])
    deficit = 2 - ratio
    assert np.all(np.diff(ratio) > 0) and np.all(ratio < 2)
    sbt = 2 / (np.log(2 / eps) - 0.5)
    assert np.allclose(deficit, sbt, rtol=0.08)
    # a 25-fold thinner rod removes only a third of the deficit (a power law would remove most of it)
    assert deficit[-1] > 0.7 * deficit[0] * sbt[-1] / sbt[0] and deficit[-1] > 0.3


def test_resistance_is_symmetric_positive_definite():
    K = StokesModel(STRETCHING, RADIUS).resistance_matrices(np.array([S0, S0 + [0.4, 0.3, -0.2]]))[0]
    for k in K:
        assert np.allclose(k, k.T)
        assert np.linalg.eigvalsh(k).min() > 0


def test_scallop_theorem_for_a_reciprocal_stroke(ellipse_comparison):
    """A stroke that retraces its path gives no net motion, to 1e-6 of a real stroke's."""
    c = stokes_verification(stroke_gait(STRETCHING, reciprocal), radius=RADIUS)
    assert np.linalg.norm(c.stokes_displacement) < 1e-6 * np.linalg.norm(ellipse_comparison.stokes_displacement)
    assert c.stokes_energy > 0


def test_mirror_symmetry():
    """The stroke reflected across the bisector moves the swimmer by (x, -y, -theta)."""
    P, off = STRETCHING.mirror
    c = stokes_verification(stroke_gait(STRETCHING, ellipse), radius=RADIUS)
    m = stokes_verification(stroke_gait(STRETCHING, lambda t: P @ ellipse(t) + off), radius=RADIUS)
    d, dm = np.array(c.stokes_displacement), np.array(m.stokes_displacement)
    assert abs(d[1]) > 1e-3 and abs(d[2]) > 1e-3  # the stroke is not symmetric by itself
    assert np.allclose(dm, d * [1, -1, -1], rtol=1e-9, atol=1e-12)
    assert m.stokes_energy == pytest.approx(c.stokes_energy, rel=1e-9)


@pytest.mark.parametrize("points", [2, pytest.param(4, marks=pytest.mark.slow)])
def test_stated_discretisation_error_bounds_a_finer_run(ellipse_comparison, points):
    """Independent of the discretisation to the stated error (< 1%): more points, 2x the steps."""
    c = ellipse_comparison
    fine = stokes_verification(stroke_gait(STRETCHING, ellipse), radius=RADIUS, points_per_blob=points, steps=4)
    scale = np.array([2.0, 2.0, 1.0])  # translations in body lengths
    diff = np.linalg.norm((np.array(c.stokes_displacement) - fine.stokes_displacement) / scale)
    assert c.displacement_error < 0.01 and c.energy_error < 0.01
    assert diff <= 2 * c.displacement_error * np.linalg.norm(np.array(fine.stokes_displacement) / scale)
    assert abs(c.stokes_energy / fine.stokes_energy - 1) <= 2 * c.energy_error


def test_comparison_fields_and_calibration(ellipse_comparison):
    c = ellipse_comparison
    gait = stroke_gait(STRETCHING, ellipse)
    assert c.blob == pytest.approx(BLOB_PER_RADIUS * RADIUS)
    assert c.slenderness == pytest.approx(0.01)
    # RFT is integrated on the same RK4 nodes; CVODES (verify) agrees (target 0: pose error = displacement)
    assert np.allclose(c.rft_displacement, gaitopt.verify(gait).pose_error, atol=1e-7)
    # RFT rebuilt with the calibrated coefficients: its energy is Stokes's, its gap the calibrated one
    cal = models.stretching(c_par=c.calibrated_c_par, c_perp=c.calibrated_c_par * c.calibrated_drag_ratio)
    v = gaitopt.verify(stroke_gait(cal, ellipse))
    assert v.energy == pytest.approx(c.stokes_energy, rel=1e-5)  # Simpson on 2 RK4 steps vs CVODES
    d = (np.array(v.pose_error) - c.stokes_displacement) / [2, 2, 1]
    assert np.linalg.norm(d) / np.linalg.norm(np.array(c.stokes_displacement) / [2, 2, 1]) == pytest.approx(
        c.calibrated_displacement_gap, rel=1e-4, abs=1e-7)
    assert c.calibration_in_range and c.calibrated_displacement_gap <= c.displacement_gap
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.energy_gap = 0.0  # type: ignore[misc]
    assert set(c.to_dict()) >= {"displacement_gap", "energy_gap", "calibrated_drag_ratio", "displacement_error"}


def test_verify_dispatches_on_flow_and_validates():
    gait = stroke_gait(STRETCHING, ellipse, intervals=8)
    assert isinstance(gaitopt.verify(gait, flow=gaitopt.Flow.STOKES, radius=RADIUS), FlowComparison)
    assert isinstance(gaitopt.verify(gait, flow="rft"), gaitopt.Verification)
    with pytest.raises(UnknownNameError, match="accepted: rft, stokes"):
        gaitopt.verify(gait, flow="lattice-boltzmann")
    with pytest.raises(InputError, match="needs the filament radius"):
        gaitopt.verify(gait, flow="stokes")
    with pytest.raises(InputError, match="only to flow='stokes'"):
        gaitopt.verify(gait, radius=RADIUS)
    for bad in (-1.0, 0.0, float("nan"), 0.5):
        with pytest.raises(InputError, match="radius"):
            gaitopt.verify(gait, flow="stokes", radius=bad)
    # a filament so thin that the quadrature would need gigabytes is refused at once (it hung)
    with pytest.raises(InputError, match=r"too thin .* accepted: 0\.002 <= radius <= 0\.2"):
        gaitopt.verify(gait, flow="stokes", radius=1e-9)


def test_cli_verify_stokes(tmp_path, capsys):
    path = tmp_path / "g.json"
    stroke_gait(STRETCHING, ellipse, intervals=8).save(path)
    assert main(["verify", str(path), "--flow", "stokes", "--radius", "0.02"]) == 0
    out = capsys.readouterr().out
    assert "fidelity gap" in out and "calibrated RFT" in out and "discretisation" in out
    for bad in ("-1", "abc", "1"):
        assert main(["verify", str(path), "--flow", "stokes", "--radius", bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "radius" in err and "Traceback" not in err
