"""Shape-space figures of a :class:`~gaitopt.shapespace.ShapeSpace` (matplotlib, headless).

* :func:`connection_fields`: the local connection's rows as vector fields, one panel per
  group direction x, y, theta (``xi_k = A_k . u``: the arrow points along the shape
  velocity that moves the body fastest in direction k);
* :func:`ccf_maps`: the constraint curvature function ``F = [Z_i, Z_j]`` as height maps
  (diverging colour map centred on zero), with a gait's loop, its direction and its start;
  the integral of ``F`` over the enclosed area estimates the loop's displacement;
* :func:`frame_trajectory`: a gait's lab motion followed by the frame's origin;
* :func:`metric_ellipses`: the dissipation metric ``M(s)`` as ellipses whose extent along a
  direction ``d`` is ``sqrt(d^T M d)``, the square root of the power of unit shape rate ``d``.

For a model with more than two shape variables the figures show a slice (``fixed=`` in
:func:`gaitopt.shape_space`) and a gait's projection on it. All are re-exported by
:mod:`gaitopt.plot`; the CLI draws them with ``gaitopt shape-space``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .gait import Gait
from .body import shape_unit
from .plot import check_drawable, draw_loop, pose_label
from .shapespace import ShapeFigure, ShapeSpace, is_closed

DIRECTIONS = ("x", "y", "θ")
_LOOP_SAMPLES = 400
_ARROWS_PER_AXIS = 15
_ELLIPSES_PER_AXIS = 9


def _light(name: str) -> Any:
    """The lighter 60 % of a sequential colour map, so arrows and ellipses stay visible on it."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps[name](np.linspace(0.0, 0.6, 256)))


def _label(name: str) -> str:
    return f"{name} [{shape_unit(name)}]"


def _group_unit(k: int) -> str:
    return "rad" if k == 2 else "length"


def _context(space: ShapeSpace) -> str:
    sw = space.swimmer
    fixed = "".join(f", {n} = {v:.4g}" for n, v in space.fixed.items())
    return f"{sw.name}{fixed}; {space.frame} frame; C_perp/C_par = {sw.c_perp / sw.c_par:g}"


def _overlay(ax: Any, space: ShapeSpace, gait: Gait | None, color: Any = "k") -> None:
    if gait is None:
        return
    check_drawable(gait)
    pts, off = space.project(gait, _LOOP_SAMPLES)
    label = "gait loop" if off == 0.0 else f"gait projected (up to {off:.2g} off the slice)"
    draw_loop(ax, pts, color=color, label=label, lw=1.6)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.8)


def _axes(fig: Figure, count: int) -> list[Any]:
    return list(np.atleast_1d(fig.subplots(1, count, sharex=True, sharey=True)))


def _finish(ax: Any, space: ShapeSpace) -> None:
    ax.set_xlabel(_label(space.variables[0]))
    ax.set_xlim(space.axes[0][0], space.axes[0][-1])
    ax.set_ylim(space.axes[1][0], space.axes[1][-1])


def connection_fields(space: ShapeSpace, gait: Gait | None = None) -> Figure:
    """The rows of the local connection ``A'(s)`` as vector fields, one panel per direction x, y, theta.

    Parameters
    ----------
    space
        The shape space (connection in its frame).
    gait
        A gait whose loop (or projection) is drawn on top.
    """
    fig = Figure(figsize=(13, 4.4), layout="constrained")
    axes = _axes(fig, 3)
    n1, n2 = len(space.axes[0]), len(space.axes[1])
    si = np.unique(np.linspace(0, n1 - 1, min(n1, _ARROWS_PER_AXIS)).round().astype(int))
    sj = np.unique(np.linspace(0, n2 - 1, min(n2, _ARROWS_PER_AXIS)).round().astype(int))
    X, Y = np.meshgrid(space.axes[0][si], space.axes[1][sj], indexing="ij")
    u_i, u_j = (shape_unit(v) for v in space.variables)
    for k, ax in enumerate(axes):
        A = space.connection[:, :, k, :]
        mag = np.hypot(A[..., 0], A[..., 1])
        mesh = ax.pcolormesh(space.axes[0], space.axes[1], mag.T, cmap=_light("Greys"), shading="gouraud")
        sub = A[np.ix_(si, sj)]
        ax.quiver(X, Y, sub[..., 0], sub[..., 1], color="tab:blue", angles="xy", pivot="mid", width=0.004)
        unit = _group_unit(k)
        units = f"{unit}/{u_i}" if u_i == u_j else f"{unit}/{u_i}, {unit}/{u_j}"
        fig.colorbar(mesh, ax=ax, shrink=0.85).set_label(f"|A_{DIRECTIONS[k]}| [{units}]", fontsize=8)
        ax.set_title(f"ξ_{DIRECTIONS[k]} = A_{DIRECTIONS[k]}(s) · u", fontsize=10)
        _overlay(ax, space, gait)
        _finish(ax, space)
    axes[0].set_ylabel(_label(space.variables[1]))
    fig.suptitle(f"local connection, rows as vector fields over shape space ({_context(space)})", fontsize=10)
    return fig


def ccf_maps(space: ShapeSpace, gait: Gait | None = None) -> Figure:
    """Height maps of the CCF ``F' = [Z_i, Z_j]`` (x, y, theta) with a gait's loop on top.

    With a gait that returns to its start shape, each panel's title compares the CCF
    estimate of the loop's displacement (:meth:`ShapeSpace.estimate`) with the true one, in
    this frame.

    Parameters
    ----------
    space
        The shape space (CCF in its frame).
    gait
        A gait whose loop (or its projection on the slice) is drawn, with direction
        arrows and its start marked.
    """
    from matplotlib.colors import TwoSlopeNorm

    fig = Figure(figsize=(13, 4.4), layout="constrained")
    axes = _axes(fig, 3)
    est = space.estimate(gait) if gait is not None and is_closed(gait) else None  # an open stroke encloses no area
    u_i, u_j = (shape_unit(v) for v in space.variables)
    area = f"{u_i}²" if u_i == u_j else f"{u_i}·{u_j}"
    for k, ax in enumerate(axes):
        F = space.ccf[..., k]
        top = float(np.abs(F).max()) or 1.0
        mesh = ax.pcolormesh(space.axes[0], space.axes[1], F.T, cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -top, top), shading="gouraud")
        fig.colorbar(mesh, ax=ax, shrink=0.85).set_label(f"F_{DIRECTIONS[k]} [{_group_unit(k)} / {area}]", fontsize=8)
        title = f"CCF, {DIRECTIONS[k]} component"
        if est is not None:
            title += f"\nestimate {est.estimate[k]:+.3g}, true {est.true[k]:+.3g} {_group_unit(k)}"
        ax.set_title(title, fontsize=9)
        _overlay(ax, space, gait)
        _finish(ax, space)
    axes[0].set_ylabel(_label(space.variables[1]))
    fig.suptitle(f"constraint curvature [Z_{space.variables[0]}, Z_{space.variables[1]}] ({_context(space)})", fontsize=10)
    return fig


def metric_ellipses(space: ShapeSpace, gait: Gait | None = None) -> Figure:
    """The dissipation metric: at each of 9 x 9 shapes an ellipse of extent ``sqrt(d^T M(s) d)`` along ``d``.

    All ellipses share one scale, so a larger ellipse means a costlier shape change; the
    background is ``sqrt(det M)``.

    Parameters
    ----------
    space
        The shape space.
    gait
        A gait whose loop (or projection) is drawn on top.
    """
    from matplotlib.patches import Ellipse

    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax = fig.add_subplot()
    M = space.metric
    det = np.sqrt(np.clip(np.linalg.det(M), 0.0, None))
    mesh = ax.pcolormesh(space.axes[0], space.axes[1], det.T, cmap=_light("Greens"), shading="gouraud")
    u_i, u_j = (shape_unit(v) for v in space.variables)
    fig.colorbar(mesh, ax=ax, shrink=0.85).set_label(f"sqrt(det M) [C∥ ℓ³ / ({u_i}·{u_j})]", fontsize=8)
    n1, n2 = len(space.axes[0]), len(space.axes[1])
    si = np.unique(np.linspace(0, n1 - 1, min(n1, _ELLIPSES_PER_AXIS)).round().astype(int))
    sj = np.unique(np.linspace(0, n2 - 1, min(n2, _ELLIPSES_PER_AXIS)).round().astype(int))
    sub = M[np.ix_(si, sj)]
    h = (np.ptp(space.axes[0]) / max(len(si) - 1, 1), np.ptp(space.axes[1]) / max(len(sj) - 1, 1))
    ext = np.sqrt(np.clip(sub[..., [0, 1], [0, 1]], 0.0, None))  # extents along the axes, sqrt(M_ii)
    scale = 0.45 * min(h[0] / max(ext[..., 0].max(), 1e-300), h[1] / max(ext[..., 1].max(), 1e-300))
    for a, i in enumerate(si):
        for b, j in enumerate(sj):
            w, V = np.linalg.eigh(sub[a, b])
            r = np.sqrt(np.clip(w, 0.0, None)) * scale
            # ellipse {sqrt(M) v : |v| = 1}: semi-axes sqrt(eig) along the eigenvectors
            ang = np.degrees(np.arctan2(V[1, 1], V[0, 1]))
            ax.add_patch(Ellipse((space.axes[0][i], space.axes[1][j]), 2 * r[1], 2 * r[0], angle=ang,
                                 fc="tab:green", ec="k", lw=0.6, alpha=0.8))
    _overlay(ax, space, gait)
    _finish(ax, space)
    ax.set_ylabel(_label(space.variables[1]))
    ax.set_title(f"dissipation metric M(s): ellipse extent along d = sqrt(d·M d), one scale\n({_context(space)})", fontsize=9)
    return fig


def frame_trajectory(space: ShapeSpace, gait: Gait) -> Figure:
    """A gait's motion in the lab as followed by this frame's origin and by the model frame's.

    The frame's lab pose is ``g(t) beta(s(t))`` (:meth:`ShapeSpace.frame_poses`); its
    heading is drawn at a few instants.

    Parameters
    ----------
    space
        The shape space whose frame is followed.
    gait
        The gait.
    """
    from .plot import draw_trajectory

    t = np.linspace(0.0, gait.cycles * gait.duration, _LOOP_SAMPLES * gait.cycles + 1)
    check_drawable(gait)
    s, _, g = gait.sample(t)
    h = space.frame_poses(s, g)
    fig = Figure(figsize=(6.8, 5.4), layout="constrained")
    ax = fig.add_subplot()
    draw_trajectory(ax, gait.swimmer, s, g, bodies=6, target=gait.target, target_label=pose_label(gait), times=t)
    ax.plot(h[:, 0], h[:, 1], color="k", lw=2.4, zorder=6, label=f"origin of the {space.frame} frame")
    idx = np.linspace(0, len(h) - 1, 6).round().astype(int)
    scale = 0.08 * gait.swimmer.length_scale
    ax.quiver(h[idx, 0], h[idx, 1], scale * np.cos(h[idx, 2]), scale * np.sin(h[idx, 2]), color="k",
              angles="xy", scale_units="xy", scale=1.0, width=0.005, zorder=7)
    ax.legend(fontsize=8, loc="best")
    frames = "the model frame's origin" + ("" if space.frame == "model" else f" and the {space.frame} frame's (black)")
    ax.set_title(f"{gait.swimmer.name}: {frames}; arrows: the {space.frame} frame's x-axis", fontsize=9)
    return fig


def shape_figure(space: ShapeSpace, figure: ShapeFigure | str = ShapeFigure.CCF, gait: Gait | None = None) -> Figure:
    """One of the shape-space figures by name (used by the CLI).

    Parameters
    ----------
    space
        The shape space.
    figure
        ``"connection"``, ``"ccf"``, ``"metric"`` or ``"trajectory"`` (:class:`ShapeFigure`).
    gait
        A gait drawn on top (optional; needed by ``"trajectory"``).
    """
    from .errors import InputError, UnknownNameError

    try:
        kind = ShapeFigure(figure)
    except ValueError:
        raise UnknownNameError(f"unknown shape-space figure {figure!r}; accepted: {', '.join(f.value for f in ShapeFigure)}") from None
    if kind is ShapeFigure.TRAJECTORY:
        if gait is None:
            raise InputError("the trajectory figure needs a gait (--gait GAIT.json)")
        return frame_trajectory(space, gait)
    draw = {ShapeFigure.CONNECTION: connection_fields, ShapeFigure.CCF: ccf_maps, ShapeFigure.METRIC: metric_ellipses}[kind]
    return draw(space, gait)
