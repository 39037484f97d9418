"""Shape-space fields: the CCF is the depth-2 bracket, its area integral estimates loops at the
order theory says, frame changes conjugate displacements, and the minimum-perturbation frame
removes a pure gauge."""

import numpy as np
import pytest

import gaitopt
from gaitopt import models, se2
from gaitopt import shapespace as ss
from gaitopt.errors import InputError, UnknownNameError
from gaitopt.lie import bracket_loop
from gaitopt import simulate_piecewise


@pytest.fixture(scope="module")
def purcell():
    return models.purcell()


@pytest.fixture(scope="module")
def purcell_gait(purcell):
    return gaitopt.plan(purcell, (0.02, 0.0, 0.0), starts=1)


@pytest.fixture(scope="module")
def sliding():
    return models.sliding()


def circle(center, eps, m=240, turns=1, clockwise=False):
    t = np.linspace(0, 2 * np.pi * turns, m * turns, endpoint=False)
    sgn = -1 if clockwise else 1
    return np.asarray(center) + eps * np.column_stack([np.cos(t), sgn * np.sin(t)])


def test_ccf_is_the_depth_two_bracket_at_grid_nodes(purcell, sliding):
    for sw in (purcell, sliding):
        sp = gaitopt.shape_space(sw, grid=7)
        for i, j in ((0, 0), (3, 4), (6, 2)):
            expect = gaitopt.bracket(sw, sw.shape_names, sp.shapes[i, j])
            np.testing.assert_allclose(sp.ccf[i, j], expect, rtol=1e-12, atol=1e-14)
        assert sp.connection.shape == (7, 7, 3, 2) and sp.metric.shape == (7, 7, 2, 2)
        np.testing.assert_allclose(sp.connection[3, 4], sw.connection(sp.shapes[3, 4]), rtol=1e-12)


def test_slice_of_a_three_shape_model():
    sw = models.stretching()
    sp = gaitopt.shape_space(sw, grid=5, fixed={"gamma_minus": 1.2})
    assert sp.variables == ("sigma", "gamma_plus") and sp.free == (0, 1)
    assert np.all(sp.shapes[..., 2] == 1.2)
    np.testing.assert_allclose(sp.ccf[2, 3], gaitopt.bracket(sw, ("sigma", "gamma_plus"), sp.shapes[2, 3]), rtol=1e-12)


@pytest.mark.parametrize("frame", ["model", "link1", "link3"])
def test_ccf_is_the_finite_difference_curvature_of_the_connection(purcell, frame):
    """dA' + [A'_1, A'_2] by finite differences -> F' = Ad_{beta^-1} F at second order (checks A' and F')."""
    errors = []
    for n in (11, 21):
        sp = gaitopt.shape_space(purcell, grid=n, frame=frame, ranges=((-1, 1), (-1, 1)))
        fd = ss.curvature_fd(sp.axes, sp.connection)
        errors.append(np.abs(fd - sp.ccf).max())
    assert errors[1] < 0.02 * np.abs(sp.ccf).max()
    assert 3.0 < errors[0] / errors[1] < 5.5  # O(h^2)


def test_small_square_loop_displacement_is_the_ccf(sliding):
    """The sign convention: u = +e_i, +e_j, -e_i, -e_j gives eps^2 F and is counter-clockwise."""
    sp = gaitopt.shape_space(sliding, grid=5)
    s0 = np.array([1.0, -0.5])
    F = sp.ccf_at(s0)[0]
    eps = 1e-3
    tr = simulate_piecewise(sliding, bracket_loop(sliding, ("sigma", "a"), eps), shape0=s0)
    np.testing.assert_allclose(se2.log(tr.poses[-1]) / eps**2, F, rtol=5e-3, atol=5e-3 * np.abs(F).max())
    square = s0 + eps * np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
    np.testing.assert_allclose(sp.area_integral(square) / eps**2, F, rtol=5e-3, atol=5e-3 * np.abs(F).max())


@pytest.mark.parametrize("frame", ["model", "minimum_perturbation"])
def test_ccf_estimate_converges_at_first_relative_order(purcell, frame):
    sp = gaitopt.shape_space(purcell, grid=31, frame=frame)
    s0 = (0.5, -0.3)
    rel = [sp.estimate(circle(s0, eps)).relative_error for eps in (0.16, 0.08, 0.04)]
    assert rel[2] < 0.05
    for a, b in zip(rel, rel[1:]):
        assert 1.6 < a / b < 2.4  # error / displacement = O(eps)


def test_estimate_direction_multiplicity_and_figure_eight(sliding):
    sp = gaitopt.shape_space(sliding, grid=9)
    c = (1.2, -0.5)
    once = sp.area_integral(circle(c, 0.2))
    np.testing.assert_allclose(sp.area_integral(circle(c, 0.2, clockwise=True)), -once, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(sp.area_integral(circle(c, 0.2, turns=2)), 2 * once, rtol=1e-10, atol=1e-14)
    # figure eight: left lobe counter-clockwise, right lobe clockwise
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    eight = np.column_stack([c[0] + 0.3 * np.sin(t), c[1] + 0.15 * np.sin(2 * t)])
    lobe = lambda sgn: eight[(np.sign(eight[:, 0] - c[0]) == sgn) | np.isclose(eight[:, 0], c[0])]  # noqa: E731
    left, right = lobe(-1.0), lobe(1.0)
    np.testing.assert_allclose(sp.area_integral(eight), sp.area_integral(left) + sp.area_integral(right), rtol=1e-8, atol=1e-12)
    assert np.sign(sp.area_integral(left)[2]) == -np.sign(sp.area_integral(right)[2])


def test_frame_change_conjugates_the_true_displacement(purcell):
    """Integrate g' with A' = Ad_{beta^-1} A + beta^-1 dbeta directly: equals beta(s0)^-1 g beta(s0)."""
    sp_model = gaitopt.shape_space(purcell, grid=5)
    sp_link = gaitopt.shape_space(purcell, grid=5, frame="link1")
    P = circle((0.3, -0.2), 0.5, m=400)
    g_model = sp_model.estimate(P).true
    fn = ss._link_offset_function(purcell, 0)
    Q = np.vstack([P, P[:1]])
    g = np.zeros(3)
    for a, b in zip(Q[:-1], Q[1:]):  # midpoint exponential steps along each edge
        for k in range(4):
            s = a + (k + 0.5) / 4 * (b - a)
            beta, dbeta = (np.asarray(x) for x in fn(s))
            Ap = ss.change_frame(purcell.connection(s), beta.reshape(3), dbeta)
            g = se2.compose(g, se2.exp(Ap @ ((b - a) / 4)))
    direct = g
    conj = sp_link.conjugate(g_model, P[0])
    np.testing.assert_allclose(direct, conj, atol=2e-5 * np.abs(conj).max())
    assert np.abs(conj - g_model).max() > 10 * np.abs(direct - conj).max()  # the frames do differ


@pytest.mark.parametrize("frame", ["link1", "minimum_perturbation"])
def test_frame_change_preserves_small_loop_estimates_up_to_conjugation(sliding, frame):
    model = gaitopt.shape_space(sliding, grid=31)
    other = gaitopt.shape_space(sliding, grid=31, frame=frame)
    s0 = (1.3, -0.45)
    diffs = []
    for eps in (0.08, 0.04):
        P = circle(s0, eps)
        a, b = model.estimate(P), other.estimate(P)
        np.testing.assert_allclose(b.true, other.conjugate(a.true, P[0]), rtol=1e-12, atol=1e-15)
        beta0 = other.offset_at(P[0])[0]
        diffs.append(np.linalg.norm(b.estimate - ss.ad_inverse(beta0, a.estimate)) / np.linalg.norm(b.estimate))
    assert diffs[1] < 0.1 and 1.6 < diffs[0] / diffs[1] < 2.4


def test_minimum_perturbation_removes_a_pure_gauge():
    """A = beta0^{-1} d beta0 is a frame change of the zero connection: the optimum undoes it."""
    errors = []
    for n in (17, 33):
        s1, s2 = np.linspace(-1, 1, n), np.linspace(-0.5, 1.5, n)
        X, Y = np.meshgrid(s1, s2, indexing="ij")
        q = np.stack([0.3 * np.sin(X) * Y + 0.2 * X, 0.2 * np.cos(Y) + 0.1 * X**2], axis=-1)
        psi = 0.5 * np.sin(X + 0.5 * Y)
        dq = np.stack([np.stack([0.3 * np.cos(X) * Y + 0.2, 0.2 * X], -1), np.stack([0.3 * np.sin(X), -0.2 * np.sin(Y)], -1)], -1)
        dpsi = np.stack([0.5 * np.cos(X + 0.5 * Y), 0.25 * np.cos(X + 0.5 * Y)], -1)
        beta0 = np.concatenate([q, psi[..., None]], -1)
        A = ss.change_frame(np.zeros((n, n, 3, 2)), beta0, np.concatenate([dq, dpsi[..., None, :]], -2))
        beta = ss.minimum_perturbation_offset((s1, s2), A)
        dbeta = np.stack([np.gradient(beta, s1, axis=0, edge_order=2), np.gradient(beta, s2, axis=1, edge_order=2)], -1)
        errors.append(np.abs(ss.change_frame(A, beta, dbeta)).max() / np.abs(A).max())
    assert errors[1] < 5e-3, errors
    assert errors[0] / errors[1] > 3.0, errors  # discretisation error, O(h^2)


def test_gait_estimate_uses_its_own_displacement(purcell, purcell_gait):
    gait = purcell_gait
    for frame in ("model", "minimum_perturbation"):
        sp = gaitopt.shape_space(purcell, grid=25, frame=frame)
        est = sp.estimate(gait)
        np.testing.assert_allclose(est.true, sp.conjugate(gait.cycle_displacement, gait.start_shape), atol=1e-14)
        assert est.off_slice == 0.0 and est.relative_error < 0.5
    link = gaitopt.shape_space(purcell, grid=5, frame="link1")
    poses = link.frame_poses(gait.shapes, gait.poses)
    for k in (0, 7, 30):  # the link frame's origin is the first link's midpoint, its x-axis along the link
        ends = purcell.body_points(gait.shapes[k], gait.poses[k])[0]
        np.testing.assert_allclose(poses[k, :2], ends.mean(axis=0), atol=1e-12)
        d = ends[0] - ends[1]  # link 1 is drawn from its front joint backwards; the frame points forward
        np.testing.assert_allclose([np.cos(poses[k, 2]), np.sin(poses[k, 2])], d / np.linalg.norm(d), atol=1e-12)


def test_bad_input_is_named(purcell):
    with pytest.raises(UnknownNameError, match="accepted: model, minimum_perturbation, link1"):
        gaitopt.shape_space(purcell, frame="body")
    with pytest.raises(InputError, match="grid must be"):
        gaitopt.shape_space(purcell, grid=3)
    with pytest.raises(InputError, match="fix 1 of them"):
        gaitopt.shape_space(models.stretching())
    with pytest.raises(InputError, match="outside its bounds"):
        gaitopt.shape_space(models.stretching(), fixed={"gamma_plus": 9})
    with pytest.raises(UnknownNameError):
        gaitopt.shape_space(models.stretching(), fixed={"gamma": 1})
    sp = gaitopt.shape_space(purcell, grid=5, ranges=((-1, 1), (-1, 1)))
    with pytest.raises(InputError, match="leaves the grid"):
        sp.estimate(circle((0.9, 0), 0.3))
    with pytest.raises(InputError, match="m >= 3"):
        sp.estimate([[0, 0], [0.1, 0]])


def test_cli_shape_space(purcell_gait, tmp_path, capsys):
    from gaitopt.cli import main

    gait_file = tmp_path / "g.json"
    purcell_gait.save(gait_file)
    out = tmp_path / "ccf.png"
    assert main(["shape-space", "purcell", "--frame", "minimum_perturbation", "--grid", "9", "--gait", str(gait_file),
                 "--dpi", "40", "--plot", str(out)]) == 0
    assert out.stat().st_size > 5_000
    assert "CCF estimate" in capsys.readouterr().out
    assert main(["shape-space", "purcell", "--frame", "link1", "--figure", "trajectory", "--gait", str(gait_file),
                 "--dpi", "40", "--plot", str(tmp_path / "t.png")]) == 0
    for fig in ("connection", "metric"):
        assert main(["shape-space", "sliding", "--figure", fig, "--grid", "7", "--dpi", "40", "--plot", str(tmp_path / f"{fig}.png")]) == 0
    assert main(["shape-space", "purcell", "--frame", "body", "--plot", str(out)]) == 2
    assert "accepted: model, minimum_perturbation, link1" in capsys.readouterr().err
    assert main(["shape-space", "stretching", "--plot", str(out)]) == 2
    assert "--fixed NAME=VALUE" in capsys.readouterr().err
    assert main(["shape-space", "sliding", "--gait", str(gait_file), "--plot", str(out)]) == 2


def test_an_open_stroke_has_no_ccf_estimate_but_is_drawn(tmp_path, capsys):
    # a hostile user's review (session 8): the area integral needs a closed loop
    from gaitopt.cli import main

    sw = models.purcell()
    open_stroke = gaitopt.simulate_gait(sw, [[0.0, 0.0], [0.3, 0.1], [0.4, 0.4]], 1.0, periodic=False)
    closed = gaitopt.simulate_gait(sw, gaitopt.Fourier([0.0, 0.0], [[0.3, 0.0]], [[0.0, 0.3]]), 1.0)
    returning = gaitopt.simulate_gait(sw, [[0.0, 0.0], [0.3, 0.1], [0.1, 0.3], [0.0, 0.0]], 1.0, periodic=False)
    assert not ss.is_closed(open_stroke) and ss.is_closed(closed) and ss.is_closed(returning)  # where it ends counts
    space = gaitopt.shape_space(sw, grid=11)
    with pytest.raises(InputError, match="the CCF estimate is for closed loops"):
        space.estimate(open_stroke)
    path = tmp_path / "open.json"
    open_stroke.save(path)
    assert main(["shape-space", "purcell", "--grid", "11", "--gait", str(path), "--plot", str(tmp_path / "open.png")]) == 0
    assert "no CCF estimate" in capsys.readouterr().out and (tmp_path / "open.png").stat().st_size > 5000
