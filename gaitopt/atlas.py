"""The cost atlas of a sweep: heat maps of energy per unit distance over the target plane."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

from .errors import InputError
from .sweeps import read_results


ROW_KEYS = {"model": str, "drag_ratio": float, "cycles": int, "x": float, "y": float, "theta": float, "status": str}


def check_rows(rows: Sequence[Any]) -> None:
    """Refuse rows that an atlas cannot place: each an object with the keys of :data:`ROW_KEYS`.

    Parameters
    ----------
    rows
        Rows of a results file.

    Raises
    ------
    InputError
        The first bad row: not an object, a key missing, or a value of the wrong type.
    """
    for k, r in enumerate(rows, 1):
        if not isinstance(r, dict):
            raise InputError(f"row {k} is not an object: {str(r)[:60]}")
        for key, kind in ROW_KEYS.items():
            v = r.get(key)
            ok = isinstance(v, str) if kind is str else (
                not isinstance(v, bool) and isinstance(v, (int, float) if kind is float else int) and np.isfinite(v)
            )
            if not ok:
                raise InputError(f"row {k} has {'no' if key not in r else 'a bad'} {key!r} ({v!r}); not a row of gaitopt sweep")


def figure(rows: Sequence[dict[str, Any]], *, value: str = "energy_per_distance") -> Figure:
    """One panel per (model, drag ratio, cycles, theta): ``value`` over the (x, y) grid of targets.

    Cells whose plan failed are marked with a red cross; the origin (no distance) is left blank.
    """
    if not rows:
        raise InputError("the results file has no rows")
    check_rows(rows)
    keys = sorted({(r["model"], round(r["drag_ratio"], 9), r["cycles"], r["theta"]) for r in rows})
    cols = min(3, len(keys))
    nrows = int(np.ceil(len(keys) / cols))
    fig = Figure(figsize=(4.6 * cols, 4.0 * nrows), layout="constrained")
    finite = [r[value] for r in rows if r.get("status") == "optimal" and r.get(value) is not None]
    vmin, vmax = (min(finite), max(finite)) if finite else (0.0, 1.0)
    for k, (model, ratio, cycles, theta) in enumerate(keys):
        ax = fig.add_subplot(nrows, cols, k + 1)
        sel = [r for r in rows if (r["model"], round(r["drag_ratio"], 9), r["cycles"], r["theta"]) == (model, ratio, cycles, theta)]
        xs = np.array(sorted({r["x"] for r in sel}))
        ys = np.array(sorted({r["y"] for r in sel}))
        grid = np.full((len(ys), len(xs)), np.nan)
        failed = []
        for r in sel:
            i, j = int(np.searchsorted(ys, r["y"])), int(np.searchsorted(xs, r["x"]))
            if r.get("status") == "optimal" and r.get(value) is not None:
                grid[i, j] = r[value]
            elif r.get("status") != "optimal":
                failed.append((r["x"], r["y"]))
        dx = (xs[1] - xs[0]) if len(xs) > 1 else 1.0
        dy = (ys[1] - ys[0]) if len(ys) > 1 else 1.0
        im = ax.imshow(grid, origin="lower", extent=(xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2),
                       vmin=vmin, vmax=vmax, cmap="viridis", aspect="equal")
        if failed:
            fx, fy = zip(*failed)
            ax.plot(fx, fy, "x", color="red", ms=9, mew=2, label="failed / unreachable")
            ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel("target x [length]")
        ax.set_ylabel("target y [length]")
        ax.set_title(f"{model}, C_perp/C_par = {ratio:g}, K = {cycles}, θ = {theta:g} rad", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.8, label=value.replace("_", " "))
    title = "cost atlas: energy per unit distance of the energy-optimal gait to each target"
    fig.suptitle(title if cols > 1 else title.replace(" of the", "\nof the"), fontsize=10)  # one panel is too narrow for one line
    return fig


def save(results: str | Path, path: str | Path) -> Path:
    """Read a sweep's results file and write its atlas to ``path``.

    Parameters
    ----------
    results
        The results file (JSON Lines written by :func:`gaitopt.sweep`).
    path
        The figure to write.

    Raises
    ------
    InputError
        No such file, no rows, or rows that are not a sweep's (the message names the row).
    """
    if not Path(results).exists():
        raise InputError(f"no results file {str(results)!r}")
    rows = read_results(results)
    if not rows:
        raise InputError(f"no results in {str(results)!r}")
    try:
        check_rows(rows)
    except InputError as exc:
        raise InputError(f"{results}: {exc}") from None
    figure(rows).savefig(path, dpi=110)
    return Path(path)
