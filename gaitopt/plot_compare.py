"""Several gaits side by side: one overlaid figure (:func:`compare`) and a race (:func:`race`).

The gaits may belong to different models, drag ratios or targets; they are compared in
the lab frame, each in its own model's body frame, over real time (units as in
:mod:`gaitopt.plot`). Both are re-exported by :mod:`gaitopt.plot`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

from .errors import InputError
from .gait import Gait
from .plot import ENERGY_UNIT, POWER_UNIT, TIME_LABEL, UNITS_NOTE, check_drawable, power

_DENSE = 300  # samples per cycle
_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive")


def _check(gaits: Sequence[Gait], labels: Sequence[str] | None) -> list[str]:
    gaits = list(gaits)
    if len(gaits) < 2 or not all(isinstance(g, Gait) for g in gaits):
        raise InputError(f"compare at least two Gait objects, got {[type(g).__name__ for g in gaits]}")
    if len(gaits) > len(_COLORS):
        raise InputError(f"at most {len(_COLORS)} gaits fit in one figure, got {len(gaits)}")
    if labels is None:
        return [f"{g.swimmer.name}, C_perp/C_par = {g.swimmer.c_perp / g.swimmer.c_par:g}" for g in gaits]
    labels = [str(v) for v in labels]
    if len(labels) != len(gaits):
        raise InputError(f"labels must have one entry per gait ({len(gaits)}), got {len(labels)}")
    return labels


def _sampled(gait: Gait, per_cycle: int = _DENSE) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    t = np.linspace(0.0, gait.cycles * gait.duration, per_cycle * gait.cycles + 1)
    check_drawable(gait)
    s, u, g = gait.sample(t)
    return t, s, u, g


def compare(gaits: Sequence[Gait], labels: Sequence[str] | None = None) -> Figure:
    """Two or more gaits overlaid: paths of the body origin, power against time, energies.

    Parameters
    ----------
    gaits
        The gaits (2 to 8), e.g. one target planned for different models or drag ratios.
    labels
        Legend labels, one per gait; default model name and drag ratio.
    """
    labels = _check(gaits, labels)
    fig = Figure(figsize=(12, 5.2), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1.2, 1))
    ax = fig.add_subplot(grid[:, 0])
    ax_p = fig.add_subplot(grid[0, 1])
    ax_e = fig.add_subplot(grid[1, 1])
    top = 0.0
    for k, (gait, lab, col) in enumerate(zip(gaits, labels, _COLORS)):
        t, s, u, g = _sampled(gait)
        ax.plot(g[:, 0], g[:, 1], color=col, lw=1.6, label=lab)
        for idx, alpha in ((0, 0.35), (-1, 0.9)):
            for line in gait.swimmer.body_points(s[idx], g[idx], samples=2, check_bounds=False):
                ax.plot(line[:, 0], line[:, 1], color=col, lw=2.2, alpha=alpha, solid_capstyle="round")
        ax.plot(*gait.target[:2], "x", color=col, ms=9, mew=2)
        p = power(gait.swimmer, s, u)
        top = max(top, float(p.max()))
        ax_p.plot(t, p, color=col, ls=("-", "--", ":", "-.")[k % 4], lw=1.5, label=lab)
        ax_e.barh(k, gait.energy, color=col)
        ax_e.annotate(f" {gait.energy:.3g} ({gait.cycles} × T = {gait.duration:g} τ)", (gait.energy, k), va="center", fontsize=8)
    ax.plot([], [], "x", color="0.3", label="targets (x, y)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [length]")
    ax.set_ylabel("y [length]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title("paths of the body origin (bodies at start, faint, and end)", fontsize=9)
    ax_p.set_ylim(0.0, 1.15 * top if top > 0 else 1.0)
    ax_p.set_xlabel(TIME_LABEL)
    ax_p.set_ylabel(f"power [{POWER_UNIT}]")
    ax_p.grid(alpha=0.3)
    ax_e.set_yticks(range(len(labels)), labels, fontsize=8)
    ax_e.invert_yaxis()
    ax_e.set_xlabel(f"energy [{ENERGY_UNIT}]")
    ax_e.set_xlim(0.0, 1.45 * max(g.energy for g in gaits))
    ax_e.grid(alpha=0.3, axis="x")
    same = all(np.allclose(g.target, gaits[0].target) for g in gaits)
    tgt = f"target (x, y, θ) = ({', '.join(f'{c:.3g}' for c in gaits[0].target)})" if same else "different targets"
    fig.suptitle(f"{len(gaits)} gaits compared, {tgt}", fontsize=11)
    fig.supxlabel(UNITS_NOTE, fontsize=7, color="0.35")
    return fig


def race(gaits: Sequence[Gait], path: str | Path, labels: Sequence[str] | None = None, *, frames: int = 60,
         fps: int = 15, dpi: int = 72) -> Path:
    """An animation racing two or more gaits side by side (one panel each, common time and axes).

    Each panel shows its swimmer and the path of its origin so far; a gait that has finished
    its K cycles stays at its end pose. GIF (pillow) or, for ``.mp4``, ffmpeg when present.

    Parameters
    ----------
    gaits
        The gaits (2 to 8).
    path
        Output file (``.gif`` or ``.mp4``).
    labels
        Lane labels, one per gait; default model name and drag ratio.
    frames
        Number of frames (at least 2).
    fps
        Frames per second.
    dpi
        Resolution of the frames.
    """
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    labels = _check(gaits, labels)
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 2:
        raise InputError(f"frames must be an integer >= 2, got {frames!r}")
    for name, value in (("fps", fps), ("dpi", dpi)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InputError(f"{name} must be a positive integer, got {value!r}")
    path = Path(path)
    if path.suffix.lower() == ".mp4" and not FFMpegWriter.isAvailable():
        raise InputError("writing .mp4 needs ffmpeg on PATH; write a .gif instead")
    end = max(g.cycles * g.duration for g in gaits)
    times = np.linspace(0.0, end, int(frames))
    tracks = []
    for gait in gaits:
        check_drawable(gait)
        total = gait.cycles * gait.duration
        s, _, g = gait.sample(np.minimum(times, total))
        bodies = [gait.swimmer.body_points(si, gi, 2, check_bounds=False) for si, gi in zip(s, g)]
        tracks.append((g, bodies))
    # one panel per gait, side by side, with common x and y ranges so that progress compares
    pts = np.vstack([np.vstack(b) for _, bodies in tracks for b in bodies])
    span = max(np.ptp(pts[:, 0]), np.ptp(pts[:, 1]), 1e-9)
    pad = 0.05 * span
    xr = (pts[:, 0].min() - pad, pts[:, 0].max() + pad)
    yr = (pts[:, 1].min() - pad, pts[:, 1].max() + pad)
    panel = 3.2
    height = float(np.clip(panel * (yr[1] - yr[0]) / (xr[1] - xr[0]), 2.0, 6.0))
    fig = Figure(figsize=(panel * len(gaits), height + 1.1), layout="constrained")
    FigureCanvasAgg(fig)
    axes = np.atleast_1d(fig.subplots(1, len(gaits), sharex=True, sharey=True))
    artists = []
    for ax, gait, (g, bodies), lab, col in zip(axes, gaits, tracks, labels, _COLORS):
        ax.set_xlim(*xr)
        ax.set_ylim(*yr)
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(lab, fontsize=9)
        ax.set_xlabel("x [length]")
        ax.grid(alpha=0.3)
        ax.axvline(g[0, 0], color="0.6", lw=0.8, ls=":")
        ax.plot(*gait.target[:2], "x", color="tab:red", ms=8, mew=2)
        (trail,) = ax.plot([], [], color="0.3", lw=1.2)
        segs = [ax.plot([], [], lw=3, color=col, solid_capstyle="round")[0] for _ in bodies[0]]
        artists.append((trail, segs))
    axes[0].set_ylabel("y [length]")
    clock = fig.suptitle("", fontsize=10)

    def update(k: int) -> list[Any]:
        out: list[Any] = [clock]
        for (g, bodies), (trail, segs) in zip(tracks, artists):
            trail.set_data(g[: k + 1, 0], g[: k + 1, 1])
            for line, p in zip(segs, bodies[k]):
                line.set_data(p[:, 0], p[:, 1])
            out += [trail, *segs]
        clock.set_text(f"t = {times[k]:.2f} τ   (grey: path of the body origin; dotted: start; x: target)")
        return out

    anim = FuncAnimation(fig, update, frames=int(frames), blit=False)
    writer = FFMpegWriter(fps=int(fps)) if path.suffix.lower() == ".mp4" else PillowWriter(fps=int(fps))
    anim.save(str(path), writer=writer, dpi=int(dpi))
    return path
