"""Figures of a :class:`~gaitopt.Gait` (matplotlib only; consumes results, never the NLP).

Every function takes a Gait and returns a matplotlib ``Figure`` (built without pyplot,
so it works headless); :func:`save_summary` and :func:`animate` write files. Lengths are
in units of the model's lengths (body lengths for the default models), angles in rad.
Units (:data:`UNITS_NOTE`): a length unit ``ℓ`` (the model's), a time unit ``τ`` and the
tangential drag coefficient ``C∥`` (``C_par``), so power is in ``C∥ ℓ³/τ²`` and energy in
``C∥ ℓ³/τ``. Shape-space figures (connection, CCF, metric) are in :mod:`gaitopt.plot_shape`,
comparisons of several gaits in :mod:`gaitopt.plot_compare`; both are re-exported here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

from .body import Swimmer, shape_unit
from .errors import InputError
from .gait import Gait, far_beyond_bounds

_DENSE = 400  # samples per cycle
TIME_LABEL = "time t [τ]"
POWER_UNIT = "C∥ ℓ³/τ²"
ENERGY_UNIT = "C∥ ℓ³/τ"
UNITS_NOTE = "units: length ℓ (the model's), time τ, drag C∥ = C_par; power in C∥ ℓ³/τ², energy in C∥ ℓ³/τ"
_STYLES = ("-", "--", ":", "-.")  # mirror variables (gamma+/gamma-, b+/b-) stay visible when equal
_SNAPSHOTS = ((0.15, 0.35, 0.85), (0.85, 0.35, 0.15))  # colour of the first and last body snapshot


def _power_axis_limits(ax: Any, values: np.ndarray) -> None:
    """From 0 to above the largest value, so a constant power is not hidden on the axes frame."""
    top = float(np.max(values)) if len(values) else 0.0
    ax.set_ylim(0.0, 1.15 * top if top > 0 else 1.0)


def turning_number(points: np.ndarray) -> int:
    """How many times a closed curve's tangent turns around (2 for a loop traversed twice, 0 for a figure eight).

    Parameters
    ----------
    points
        Vertices (m, 2) of the closed curve (the last vertex may repeat the first).
    """
    P = np.asarray(points, float)
    d = np.diff(np.vstack([P, P[:1]]), axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-14 * (1 + np.abs(P).max())]
    if len(d) < 3:
        return 0
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.diff(np.concatenate([ang, ang[:1]]))
    turn = (turn + np.pi) % (2 * np.pi) - np.pi
    return int(np.round(turn.sum() / (2 * np.pi)))


def draw_loop(ax: Any, points: np.ndarray, *, arrows: int = 4, color: Any = None, label: str | None = None,
              cmap: str = "viridis", lw: float = 1.8, colorbar: bool = False) -> int:
    """A closed shape loop: coloured by phase ``t/T`` (or one ``color``), ``arrows`` direction arrows, start marked.

    A loop traversed several times per cycle (turning number ``|k| >= 2``) is labelled so.

    Parameters
    ----------
    ax
        Matplotlib 2-D axes.
    points
        The loop's points (m, 2), in time order over one cycle.
    arrows
        Number of direction arrows, spread evenly in time.
    color
        A single colour for the line; ``None`` colours it by phase with ``cmap``.
    label
        Legend label of the line.
    cmap
        Colour map of the phase when ``color`` is ``None``.
    lw
        Line width.
    colorbar
        Add a colour bar of the phase ``t/T`` (when coloured by phase).

    Returns
    -------
    int
        The loop's turning number.
    """
    from matplotlib.collections import LineCollection

    P = np.asarray(points, float)
    segs = np.stack([P[:-1], P[1:]], axis=1)
    if color is None:
        lc = LineCollection(segs, cmap=cmap, linewidths=lw, label=label)
        lc.set_array(np.linspace(0.0, 1.0, len(segs)))
    else:
        lc = LineCollection(segs, colors=[color], linewidths=lw, label=label)
    ax.add_collection(lc)
    ax.autoscale_view()
    if colorbar and color is None:
        ax.figure.colorbar(lc, ax=ax, shrink=0.7, pad=0.01).set_label("phase t/T", fontsize=8)
    m = len(P) - 1
    for k in range(arrows):
        i = int((k + 0.5) * m / max(arrows, 1))
        j = min(i + max(1, m // 100), m)
        c = color if color is not None else lc.cmap(lc.norm(i / max(m - 1, 1)))
        ax.annotate("", xy=P[j], xytext=P[i], arrowprops=dict(arrowstyle="-|>", color=c, lw=lw, mutation_scale=14))
    ax.plot(*P[0], "o", color="tab:green", ms=7, mec="k", zorder=5, label="start s(0)" if label is None else None)
    k = turning_number(P)
    if abs(k) >= 2:
        ax.annotate(f"loop traversed {abs(k)} times per cycle", P[0], textcoords="offset points", xytext=(6, -12),
                    fontsize=8, color="k")
    return k


def _title(gait: Gait) -> str:
    x, y, th = gait.target
    what = "target" if gait.has_target else "reaching"  # a target-free or prescribed gait had none
    kind = "" if gait.periodic else "free stroke, "
    return f"{gait.swimmer.name}: {kind}{what} (x, y, θ) = ({x:.3g}, {y:.3g}, {th:.3g} rad), K = {gait.cycles}"


def _marks_label(gait: Gait) -> str:
    """The legend entry of the poses marked after each cycle (a free stroke has one: its end)."""
    return "cycle ends" if gait.periodic else "stroke end"


def pose_label(gait: Gait) -> str:
    """The legend entry of the pose a gait's plot marks: ``"target"``, or ``"reached"`` for a
    gait planned to no target (target-free objectives, prescribed gaits).

    Parameters
    ----------
    gait
        The gait plotted.
    """
    return "target" if gait.has_target else "reached"


def check_drawable(gait: Gait) -> None:
    """Refuse a gait whose shapes no axis can hold: matplotlib fails on limits near 1e200.

    Parameters
    ----------
    gait
        The gait to draw.

    Raises
    ------
    InputError
        A shape variable far beyond the model's bounds (:func:`gaitopt.gait.far_beyond_bounds`).
    """
    why = far_beyond_bounds(gait)
    if why:
        raise InputError(f"cannot draw the gait: {why}")


def _dense(gait: Gait) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Times, shapes, controls and poses on the figures' fine grid (every drawn gait passes here: checked)."""
    check_drawable(gait)
    t = np.linspace(0.0, gait.cycles * gait.duration, _DENSE * gait.cycles + 1)
    s, u, g = gait.sample(t)
    return t, s, u, g


def power(swimmer: Swimmer, shapes: np.ndarray, controls: np.ndarray) -> np.ndarray:
    """Dissipated power ``P = u^T M(s) u`` along a trajectory.

    Parameters
    ----------
    swimmer
        The model, for ``M(s)``.
    shapes, controls
        Shapes ``s`` and shape rates ``u`` at the same instants, one per row (m x n).
    """
    M = np.asarray(swimmer.metric_function.map(shapes.shape[0])(shapes.T))  # n x (n m)
    M = M.T.reshape(shapes.shape[0], swimmer.n_shape, swimmer.n_shape)
    return np.einsum("ti,tij,tj->t", controls, M, controls)


def draw_trajectory(
    ax: Any,
    swimmer: Swimmer,
    shapes: np.ndarray,
    poses: np.ndarray,
    *,
    bodies: int = 6,
    marks: np.ndarray | None = None,
    target: Sequence[float] | None = None,
    target_label: str = "target",
    marks_label: str = "cycle ends",
    times: np.ndarray | None = None,
) -> None:
    """The origin's path in the plane, the body at ``bodies`` instants, start/target poses and ``marks``.

    Parameters
    ----------
    ax
        The matplotlib Axes to draw on.
    swimmer
        The model, to draw its body.
    shapes, poses
        Shapes ``s`` (m x n) and poses ``g = (x, y, theta)`` (m x 3) along the motion.
    bodies
        How many instants to draw the body at (0: none).
    marks
        Poses to mark with squares (e.g. after each cycle), or ``None``.
    target
        The target pose, drawn as an arrow, or ``None``.
    target_label
        Its legend entry (``"reached"`` for a gait planned to no target).
    marks_label
        Legend label of ``marks``.
    times
        One time per pose: a colour bar then keys the body snapshots to their times.
    """
    from matplotlib.colors import LinearSegmentedColormap

    ax.plot(poses[:, 0], poses[:, 1], color="0.3", lw=1.2, label="body origin")
    idx = np.linspace(0, len(poses) - 1, max(bodies, 2)).round().astype(int) if bodies > 0 else []
    snap = LinearSegmentedColormap.from_list("snapshots", _SNAPSHOTS)
    cmap = np.linspace(0.0, 1.0, len(idx))
    for c, k in zip(cmap, idx):
        for line in swimmer.body_points(shapes[k], poses[k], samples=2, check_bounds=False):
            ax.plot(line[:, 0], line[:, 1], color=snap(c), lw=2.2, alpha=0.85, solid_capstyle="round")
    if times is not None and len(idx):
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import BoundaryNorm

        t_snap = np.asarray(times)[idx]
        edges = np.concatenate([[t_snap[0] - 0.5], (t_snap[1:] + t_snap[:-1]) / 2, [t_snap[-1] + 0.5]])
        sm = ScalarMappable(norm=BoundaryNorm(edges, len(idx)), cmap=LinearSegmentedColormap.from_list("snap", [snap(c) for c in cmap], len(idx)))
        cb = ax.figure.colorbar(sm, ax=ax, ticks=t_snap, shrink=0.6, pad=0.01)
        cb.ax.set_yticklabels([f"{t:.3g}" for t in t_snap])
        cb.set_label("body drawn at time t [τ]", fontsize=8)
    span = max(np.ptp(poses[:, 0]), np.ptp(poses[:, 1]), (0.05 * swimmer.length_scale) if bodies > 0 else 1e-12)
    arrow = 0.15 * span

    def pose_arrow(g: Sequence[float], color: str, label: str) -> None:
        ax.annotate("", xy=(g[0] + arrow * np.cos(g[2]), g[1] + arrow * np.sin(g[2])), xytext=(g[0], g[1]),
                    arrowprops=dict(arrowstyle="->", color=color, lw=2))
        ax.plot([g[0]], [g[1]], "o", color=color, label=label)

    pose_arrow(poses[0], "tab:green", "start")
    if target is not None:
        pose_arrow(target, "tab:red", target_label)
    if marks is not None and len(marks):
        ax.plot(marks[:, 0], marks[:, 1], "s", color="tab:orange", ms=5, label=marks_label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [length]")
    ax.set_ylabel("y [length]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)


def trajectory(gait: Gait, *, bodies: int = 6) -> Figure:
    """The trajectory in the (x, y) plane with the body drawn at a few instants.

    Parameters
    ----------
    gait
        The gait to draw.
    bodies
        How many instants to draw the body at (0: none).
    """
    fig = Figure(figsize=(6.4, 5.2), layout="constrained")
    ax = fig.add_subplot()
    _, s, _, g = _dense(gait)
    ends = gait.sample(np.arange(1, gait.cycles + 1) * gait.duration)[2]
    draw_trajectory(ax, gait.swimmer, s, g, bodies=bodies, marks=ends, marks_label=_marks_label(gait), target=gait.target,
                    target_label=pose_label(gait), times=_dense(gait)[0])
    ax.set_title(_title(gait), fontsize=10)
    return fig


def shape_loop(gait: Gait) -> Figure:
    """The gait in shape space: the closed loop (2 variables), a 3-D view (3), pairwise projections (more).

    Parameters
    ----------
    gait
        The gait to draw.
    """
    sw = gait.swimmer
    _, s, _, _ = _dense(gait)
    s = s[: _DENSE + 1]  # one cycle
    n = sw.n_shape
    names = [f"{nm} [{shape_unit(nm)}]" for nm in sw.shape_names]
    if n == 1:
        fig = Figure(figsize=(6, 3), layout="constrained")
        ax = fig.add_subplot()
        ax.plot(np.linspace(0, 1, len(s)), s[:, 0])
        ax.set_xlabel("t / T")
        ax.set_ylabel(names[0])
    elif n == 2:
        fig = Figure(figsize=(5.5, 5), layout="constrained")
        ax = fig.add_subplot()
        draw_loop(ax, s, colorbar=True)
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    elif n == 3:
        fig = Figure(figsize=(6, 5.5), layout="constrained")
        ax = fig.add_subplot(projection="3d")
        ax.plot(s[:, 0], s[:, 1], s[:, 2], lw=1.5)
        ax.scatter(*s[0], color="tab:green", label="s(0) = s(T)")
        at = ((np.arange(4) + 0.5) * _DENSE / 4).astype(int)
        d = s[at + 2] - s[at]
        ax.quiver(*s[at].T, *d.T, length=4.0, normalize=False, color="tab:blue", arrow_length_ratio=0.6)
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.set_zlabel(names[2])
        ax.legend(fontsize=8)
    else:
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        cols = min(3, len(pairs))
        rows = int(np.ceil(len(pairs) / cols))
        fig = Figure(figsize=(4 * cols, 3.6 * rows), layout="constrained")
        for k, (i, j) in enumerate(pairs):
            ax = fig.add_subplot(rows, cols, k + 1)
            draw_loop(ax, s[:, [i, j]], lw=1.2)
            ax.set_xlabel(names[i])
            ax.set_ylabel(names[j])
            ax.grid(alpha=0.3)
    fig.suptitle(f"gait in shape space; {_title(gait)}", fontsize=10)
    return fig


def time_series(gait: Gait) -> Figure:
    """Shape, controls, pose and dissipated power against time.

    Parameters
    ----------
    gait
        The gait to draw.
    """
    sw = gait.swimmer
    t, s, u, g = _dense(gait)
    fig = Figure(figsize=(8, 8), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    for k, nm in enumerate(sw.shape_names):
        axes[0].plot(t, s[:, k], ls=_STYLES[k % len(_STYLES)], label=f"{nm} [{shape_unit(nm)}]")
        axes[1].plot(t, u[:, k], ls=_STYLES[k % len(_STYLES)], label=f"{nm} [{shape_unit(nm)}/τ]")
    for ax, lab, series in ((axes[2], "x [length]", g[:, 0]), (axes[2], "y [length]", g[:, 1])):
        ax.plot(t, series, label=lab)
    ax2 = axes[2].twinx()
    ax2.plot(t, g[:, 2], color="tab:purple", ls="--", label="θ [rad]")
    ax2.set_ylabel("θ [rad]")
    p = power(sw, s, u)
    axes[3].plot(t, p, color="tab:red")
    _power_axis_limits(axes[3], p)
    axes[0].set_ylabel("shape s")
    axes[1].set_ylabel("control u = ds/dt")
    axes[2].set_ylabel("position [length]")
    axes[3].set_ylabel(f"power u·M(s)u\n[{POWER_UNIT}]")
    axes[3].set_xlabel(TIME_LABEL)
    for ax in axes[:3]:
        ax.legend(fontsize=8, loc="upper right")
    ax2.legend(fontsize=8, loc="lower right")
    for ax in axes:
        ax.grid(alpha=0.3)
        for c in range(1, gait.cycles):
            ax.axvline(c * gait.duration, color="0.7", lw=0.8, ls=":")
    fig.suptitle(_title(gait), fontsize=10)
    fig.supxlabel(UNITS_NOTE, fontsize=7, color="0.35")
    return fig


def draw_displacements(ax: Any, ends: np.ndarray, prediction: np.ndarray | None = None, label: str = "after each cycle") -> None:
    """Positions after each cycle, and optionally a prediction of them.

    Parameters
    ----------
    ax
        The matplotlib Axes to draw on.
    ends
        Poses after each cycle, (K + 1) x 3 including the start.
    prediction
        Predicted poses (e.g. from the brackets), same layout, or ``None``.
    label
        Legend label of ``ends``.
    """
    ax.plot(ends[:, 0], ends[:, 1], "-o", ms=4, label=label)
    for k, e in enumerate(ends):
        ax.annotate(str(k), (e[0], e[1]), textcoords="offset points", xytext=(4, 4), fontsize=7)
    if prediction is not None:
        ax.plot(prediction[:, 0], prediction[:, 1], "x--", color="tab:gray", label="bracket prediction")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [length]")
    ax.set_ylabel("y [length]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def cycle_displacements(gait: Gait) -> Figure:
    """The displacement after each cycle, for iterated loops.

    Parameters
    ----------
    gait
        The gait to draw.
    """
    fig = Figure(figsize=(5.5, 5), layout="constrained")
    ax = fig.add_subplot()
    ends = gait.sample(np.arange(0, gait.cycles + 1) * gait.duration)[2]
    draw_displacements(ax, ends)
    ax.set_title(f"(x, y) after each cycle; {_title(gait)}", fontsize=9)
    return fig


def summary(gait: Gait) -> Figure:
    """One figure: trajectory, shape and power against time, energy and verification.

    Parameters
    ----------
    gait
        The gait to draw.

    Raises
    ------
    InputError
        A shape variable far beyond the model's bounds (:func:`gaitopt.gait.far_beyond_bounds`).
    """
    sw = gait.swimmer
    t, s, u, g = _dense(gait)
    fig = Figure(figsize=(11.5, 7.5), layout="constrained")
    groups = {}  # unit -> shape indices: angles and lengths on separate axes
    for k, nm in enumerate(sw.shape_names):
        groups.setdefault(shape_unit(nm), []).append(k)
    grid = fig.add_gridspec(len(groups) + 1, 2)
    ax = fig.add_subplot(grid[:, 0])
    ends = gait.sample(np.arange(1, gait.cycles + 1) * gait.duration)[2]
    draw_trajectory(ax, sw, s, g, marks=ends, marks_label=_marks_label(gait), target=gait.target, target_label=pose_label(gait), times=t)
    ax.set_title("trajectory (body drawn at 6 instants)", fontsize=9)
    first = None
    for row, (unit, idx) in enumerate(groups.items()):
        ax1 = fig.add_subplot(grid[row, 1], sharex=first)
        first = first or ax1
        for k in idx:
            ax1.plot(t, s[:, k], ls=_STYLES[k % len(_STYLES)], lw=1.6, label=sw.shape_names[k])
        ax1.set_ylabel(f"shape [{unit}]")
        ax1.legend(fontsize=8, loc="upper right")
        ax1.grid(alpha=0.3)
    ax2 = fig.add_subplot(grid[len(groups), 1], sharex=first)
    p = power(sw, s, u)
    ax2.plot(t, p, color="tab:red")
    _power_axis_limits(ax2, p)
    ax2.set_xlabel(TIME_LABEL)
    ax2.set_ylabel(f"dissipated power u·M(s)u\n[{POWER_UNIT}]")
    ax2.grid(alpha=0.3)
    v = gait.verification
    info = f"energy {gait.energy:.4g} {ENERGY_UNIT}" + (f", {'verified' if v.passed else 'verification FAILED,'} pose error {v.pose_error_norm:.1e}" if v is not None else "")
    ax2.set_title(info, fontsize=9)
    fig.suptitle(_title(gait), fontsize=11)
    fig.supxlabel(UNITS_NOTE, fontsize=7, color="0.35")
    return fig


def save_summary(gait: Gait, path: str | Path, *, dpi: int = 110) -> Path:
    """Write :func:`summary` to ``path`` (PNG, PDF, SVG by extension).

    Parameters
    ----------
    gait
        The gait to draw.
    path
        The file to write.
    dpi
        Resolution of raster formats.
    """
    path = Path(path)
    summary(gait).savefig(path, dpi=dpi)
    return path


_MOVIE_SUFFIXES = (".gif", ".mp4")
_FRAMES_PER_CYCLE = 50  # default frames of an animation: per cycle, up to _MAX_FRAMES in all
_MAX_FRAMES = 200


def _body_frames(swimmer: Swimmer, shapes: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Lab-frame end points of every segment at every frame, ``(frames, segments, 2, 2)``, in one pass."""
    return np.array([swimmer.body_points(s, g, 2, check_bounds=False) for s, g in zip(shapes, poses)])


def _render_frames(gait: Gait, frames: int, dpi: int) -> list[np.ndarray]:
    """RGB images (``H x W x 3``, uint8) of the swimmer at ``frames`` instants over the K cycles.

    The axes, labels, grid and the faint whole path are drawn once; each frame restores that
    background and draws only the moving artists (the path so far, the body, the clock).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    sw = gait.swimmer
    t_all, _, _, g_all = _dense(gait)
    times = np.linspace(0.0, gait.cycles * gait.duration, frames)
    s, _, g = gait.sample(times)
    bodies = _body_frames(sw, s, g)
    fig = Figure(figsize=(5, 4.5), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    pts = bodies.reshape(-1, 2)
    pad = 0.1 * max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1]))
    ax.set_xlim(pts[:, 0].min() - pad, pts[:, 0].max() + pad)
    ax.set_ylim(pts[:, 1].min() - pad, pts[:, 1].max() + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [length]")
    ax.set_ylabel("y [length]")
    ax.set_title(_title(gait), fontsize=8)
    ax.grid(alpha=0.3)
    ax.plot(g_all[:, 0], g_all[:, 1], color="0.85", lw=1)  # the whole path, faint, in the background
    (path_line,) = ax.plot([], [], color="0.35", lw=1.2, animated=True)
    segs = [ax.plot([], [], lw=3, color="tab:blue", solid_capstyle="round", animated=True)[0] for _ in sw.segment_names]
    clock = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=8, va="top", animated=True)
    canvas.draw()  # lay out once, then freeze the layout: every frame has the same background
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)
    upto = np.searchsorted(t_all, times, side="right")
    images = []
    for k in range(frames):
        canvas.restore_region(background)
        path_line.set_data(g_all[: upto[k], 0], g_all[: upto[k], 1])
        for line, ends in zip(segs, bodies[k]):
            line.set_data(ends[:, 0], ends[:, 1])
        clock.set_text(f"t = {times[k]:.2f}")
        for artist in (path_line, *segs, clock):
            ax.draw_artist(artist)
        images.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return images


def _write_gif(images: Sequence[np.ndarray], path: Path, fps: int) -> None:
    """Frames to a looping GIF with one shared palette (Pillow stores only what changes between frames)."""
    from PIL import Image

    rgb = [Image.fromarray(im) for im in images]
    sample = np.concatenate([images[0], images[len(images) // 2], images[-1]], axis=0)
    palette = Image.fromarray(sample).quantize(colors=64, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    frames = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in rgb]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=round(1000 / fps), loop=0, optimize=False)


def _write_mp4(images: Sequence[np.ndarray], path: Path, fps: int) -> None:
    """Frames to H.264 by piping raw RGB to ffmpeg (the binary matplotlib's FFMpegWriter would use; checked by the caller)."""
    import subprocess

    from matplotlib.animation import FFMpegWriter

    h, w = images[0].shape[:2]
    cmd = [FFMpegWriter.bin_path(), "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
           "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-vcodec", "h264", "-pix_fmt", "yuv420p", str(path)]
    done = subprocess.run(cmd, input=np.stack(images).tobytes(), capture_output=True)
    if done.returncode != 0:
        raise OSError(f"ffmpeg failed writing {path}: {done.stderr.decode(errors='replace').strip()[-300:]}")


def animate(gait: Gait, path: str | Path, *, frames: int | None = None, fps: int = 20, dpi: int = 80) -> Path:
    """An animation of the swimmer moving over its K cycles: a looping GIF, or ``.mp4`` (needs ffmpeg).

    Parameters
    ----------
    gait
        The gait to animate.
    path
        Output file; the suffix chooses the format: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg).
    frames
        Number of frames over the whole ``K T`` (at least 2); ``None``: 50 per cycle, at most 200.
    fps
        Frames per second of the animation.
    dpi
        Resolution; the figure is 5 x 4.5 inches (400 x 360 pixels at the default 80).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        An unknown suffix, ``frames < 2``, a non-positive ``fps`` or ``dpi``, or ``.mp4`` without ffmpeg
        (:func:`check_animation_path`); a shape variable far beyond the model's bounds.
    """
    check_drawable(gait)
    path = check_animation_path(path)
    if frames is None:
        frames = min(_FRAMES_PER_CYCLE * gait.cycles, _MAX_FRAMES)
    for name, value, lo in (("frames", frames, 2), ("fps", fps, 1), ("dpi", dpi, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
            raise InputError(f"{name} must be an integer >= {lo}, got {value!r}")
    images = _render_frames(gait, int(frames), int(dpi))
    (_write_mp4 if path.suffix.lower() == ".mp4" else _write_gif)(images, path, int(fps))
    return path


def check_animation_path(path: str | Path) -> Path:
    """Check that :func:`animate` can write ``path`` (before anything is planned or drawn).

    Parameters
    ----------
    path
        Output file of the animation.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    InputError
        The suffix is neither ``.gif`` nor ``.mp4``, or it is ``.mp4`` and ffmpeg is not on PATH.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in _MOVIE_SUFFIXES:
        raise InputError(f"animation file must end in {' or '.join(_MOVIE_SUFFIXES)}, got {str(path)!r}")
    if suffix == ".mp4":
        from matplotlib.animation import FFMpegWriter

        if not FFMpegWriter.isAvailable():
            raise InputError(f"writing {str(path)!r} (.mp4) needs ffmpeg on PATH; write a .gif instead")
    return path


# Shape-space and comparison figures live in their own modules (which import this one);
# they are re-exported here lazily, so that importing either module first works.
_REEXPORTS = {
    "plot_shape": ("ShapeFigure", "ccf_maps", "connection_fields", "frame_trajectory", "metric_ellipses", "shape_figure"),
    "plot_compare": ("compare", "race"),
}


def __getattr__(name: str) -> Any:
    for module, names in _REEXPORTS.items():
        if name in names:
            from importlib import import_module

            return getattr(import_module(f"{__package__}.{module}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
