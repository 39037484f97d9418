"""The cost atlas of a sweep: heat maps of energy per unit distance over the target plane."""

from __future__ import annotations

import json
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


def _panel_key(row: dict[str, Any]) -> tuple[Any, ...]:
    """What one panel holds fixed: model, drag ratio, cycles, theta and the model parameters (a sweep may have them as axes)."""
    parameters = json.dumps(row.get("parameters") or {}, sort_keys=True)
    return (row["model"], round(row["drag_ratio"], 9), row["cycles"], row["theta"], parameters)


def _edges(values: np.ndarray, single: float) -> np.ndarray:
    """Cell edges around sorted grid values: halfway between neighbours, half a gap beyond the ends;
    a single value gets a cell of width ``single``."""
    if len(values) == 1:
        return np.array([values[0] - single / 2, values[0] + single / 2])
    mid = (values[1:] + values[:-1]) / 2
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _varying_parameters(keys: Sequence[tuple[Any, ...]]) -> set[str]:
    """The model parameters that differ between panels (named in their titles)."""
    tables = [json.loads(k[4]) for k in keys]
    names = {name for t in tables for name in t}
    return {n for n in names if len({json.dumps(t.get(n)) for t in tables}) > 1}


def figure(rows: Sequence[dict[str, Any]], *, value: str = "energy_per_distance") -> Figure:
    """One panel per (model, drag ratio, cycles, theta, model parameters): ``value`` over the (x, y) grid of targets.

    Cells are drawn at their targets (an uneven grid keeps its spacing). Cells whose plan
    failed are marked with a red cross. A pure turn (x = y = 0) has an energy per radian,
    not per length: it is left blank, unless every target is one (a sweep of turns, whose
    colour bar then says so).

    Parameters
    ----------
    rows
        Rows of a results file (:func:`gaitopt.sweep`).
    value
        The row key to draw.
    """
    if not rows:
        raise InputError("the results file has no rows")
    check_rows(rows)
    turns_only = all(r["x"] == 0 and r["y"] == 0 for r in rows)
    per = "per radian (pure turns)" if turns_only else "per unit distance"

    def drawn(r: dict[str, Any]) -> bool:
        return r.get("status") == "optimal" and r.get(value) is not None and (turns_only or r["x"] != 0 or r["y"] != 0)

    keys = sorted({_panel_key(r) for r in rows})
    varying = _varying_parameters(keys)
    cols = min(3, len(keys))
    nrows = int(np.ceil(len(keys) / cols))
    fig = Figure(figsize=(4.6 * cols, 4.0 * nrows), layout="constrained")
    finite = [r[value] for r in rows if drawn(r)]
    vmin, vmax = (min(finite), max(finite)) if finite else (0.0, 1.0)
    for k, key in enumerate(keys):
        model, ratio, cycles, theta, parameters = key
        ax = fig.add_subplot(nrows, cols, k + 1)
        sel = [r for r in rows if _panel_key(r) == key]
        xs = np.array(sorted({r["x"] for r in sel}))
        ys = np.array(sorted({r["y"] for r in sel}))
        grid = np.full((len(ys), len(xs)), np.nan)
        failed = []
        for r in sel:
            i, j = int(np.searchsorted(ys, r["y"])), int(np.searchsorted(xs, r["x"]))
            if drawn(r):
                grid[i, j] = r[value]  # one row per cell: the panel key holds everything else fixed
            elif r.get("status") != "optimal":
                failed.append((r["x"], r["y"]))
        steps = [float(np.min(np.diff(v))) for v in (xs, ys) if len(v) > 1]
        single = min(steps) if steps else max(float(np.max(np.abs(np.concatenate([xs, ys])))), 1e-3)
        im = ax.pcolormesh(_edges(xs, single), _edges(ys, single), grid, vmin=vmin, vmax=vmax, cmap="viridis")
        if len(xs) > 1 and len(ys) > 1:  # a row or a column of cells would be a sliver at equal scales
            ax.set_aspect("equal")
        if failed:
            fx, fy = zip(*failed)
            ax.plot(fx, fy, "x", color="red", ms=9, mew=2, label="failed / unreachable")
            ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel("target x [length]")
        ax.set_ylabel("target y [length]")
        extra = "".join(f", {n} = {json.loads(parameters).get(n)}" for n in sorted(varying))
        ax.set_title(f"{model}, C_perp/C_par = {ratio:g}, K = {cycles}, θ = {theta:g} rad{extra}", fontsize=9)
        fig.colorbar(im, ax=ax, shrink=0.8, label=f"{value.replace('_', ' ')}" if value != "energy_per_distance" else f"energy {per}")
    title = f"cost atlas: energy {per} of the energy-optimal gait to each target"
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
