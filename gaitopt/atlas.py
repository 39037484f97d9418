"""The cost atlas of a sweep: heat maps of energy per unit distance over the target plane (per radian for pure turns)."""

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
    parameters = json.dumps(row.get("parameters") or {}, sort_keys=True, default=list)  # default: numpy values from the API
    return (row["model"], round(row["drag_ratio"], 9), row["cycles"], row["theta"], parameters)


def _panel_order(key: tuple[Any, ...]) -> tuple[Any, ...]:
    """Panels in numeric order of their parameters (as JSON text, 10 would come before 2)."""

    def number_first(value: Any) -> tuple[int, Any]:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return (0, float(value))
        return (1, json.dumps(value, sort_keys=True))

    parameters = json.loads(key[4])
    return (*key[:4], tuple((name, number_first(parameters[name])) for name in sorted(parameters)))


def _edges(values: np.ndarray, single: float) -> np.ndarray:
    """Cell edges around sorted grid values: halfway between neighbours, half a gap beyond the ends;
    a single value gets a cell of width ``single``."""
    if len(values) == 1:
        return np.array([values[0] - single / 2, values[0] + single / 2])
    mid = (values[1:] + values[:-1]) / 2
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _varying_parameters(keys: Sequence[tuple[Any, ...]]) -> list[str]:
    """The model parameters that differ between panels, named in their titles (not c_perp, which the
    drag ratio in the title gives)."""
    tables = [json.loads(k[4]) for k in keys]
    names = {name for t in tables for name in t} - {"c_perp"}
    return sorted(n for n in names if len({json.dumps(t.get(n), sort_keys=True) for t in tables}) > 1)


def _is_turn(row: dict[str, Any]) -> bool:
    return row["x"] == 0 and row["y"] == 0


def figure(rows: Sequence[dict[str, Any]], *, value: str = "energy_per_distance") -> Figure:
    """One panel per (model, drag ratio, cycles, theta, model parameters): ``value`` over the (x, y) grid of targets.

    Cells are drawn at their targets (an uneven grid keeps its spacing). Cells whose plan
    failed are marked with a red cross. For the energy per distance, a pure turn (x = y = 0)
    has an energy per radian, not per length: it is left blank in a panel of translations, and
    a panel of pure turns alone gets its own colour scale, labelled per radian.

    Parameters
    ----------
    rows
        Rows of a results file (:func:`gaitopt.sweep`).
    value
        The row key to draw.

    Returns
    -------
    Figure
        The atlas (matplotlib), one panel per key above.

    Raises
    ------
    InputError
        No rows, rows that are not a sweep's, or two rows for one cell with different values
        (results of two different sweeps appended to one file).
    """
    if not rows:
        raise InputError("the results file has no rows")
    check_rows(rows)
    per_distance = value == "energy_per_distance"
    grouped: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in rows:  # one pass: the key of every row is computed once
        grouped.setdefault(_panel_key(r), []).append(r)
    keys = sorted(grouped, key=_panel_order)
    panels = {key: grouped[key] for key in keys}
    turn_panels = {key for key, sel in panels.items() if per_distance and all(_is_turn(r) for r in sel)}

    def drawn(r: dict[str, Any], turns: bool) -> bool:
        """A cell with a value on this panel's scale."""
        return r.get("status") == "optimal" and r.get(value) is not None and (not per_distance or turns or not _is_turn(r))

    def scale(sel: Sequence[dict[str, Any]], turns: bool) -> tuple[float, float]:
        finite = [r[value] for r in sel if drawn(r, turns)]
        return (min(finite), max(finite)) if finite else (0.0, 1.0)

    shared = scale([r for key in keys if key not in turn_panels for r in panels[key]], False)
    varying = _varying_parameters(keys)
    cols = min(3, len(keys))
    nrows = int(np.ceil(len(keys) / cols))
    fig = Figure(figsize=(4.6 * cols, 4.0 * nrows), layout="constrained")
    for k, key in enumerate(keys):
        model, ratio, cycles, theta, parameters = key
        sel, turns = panels[key], key in turn_panels
        ax = fig.add_subplot(nrows, cols, k + 1)
        xs = np.array(sorted({r["x"] for r in sel}))
        ys = np.array(sorted({r["y"] for r in sel}))
        grid = np.full((len(ys), len(xs)), np.nan)
        failed = []
        for r in sel:
            i, j = int(np.searchsorted(ys, r["y"])), int(np.searchsorted(xs, r["x"]))
            if drawn(r, turns):
                if np.isfinite(grid[i, j]) and grid[i, j] != r[value]:
                    raise InputError(
                        f"two rows for the target ({r['x']:g}, {r['y']:g}, {theta:g}) of {model} differ ({grid[i, j]:g} and "
                        f"{r[value]:g}): the file holds the results of different sweeps; draw them from separate files"
                    )
                grid[i, j] = r[value]
            elif r.get("status") != "optimal":
                failed.append((r["x"], r["y"]))
        steps = [float(np.min(np.diff(v))) for v in (xs, ys) if len(v) > 1]
        # a one-value axis takes the other's step; a single cell, a size of its own (1e-3 at the origin)
        single = min(steps) if steps else max(float(np.max(np.abs(np.concatenate([xs, ys])))), 1e-3)
        vmin, vmax = scale(sel, True) if turns else shared
        im = ax.pcolormesh(_edges(xs, single), _edges(ys, single), grid, vmin=vmin, vmax=vmax, cmap="viridis")
        if len(xs) > 1 and len(ys) > 1:  # a row or a column of cells would be a sliver at equal scales
            ax.set_aspect("equal")
        if failed:
            fx, fy = zip(*failed)
            ax.plot(fx, fy, "x", color="red", ms=9, mew=2, label="failed / unreachable")
            ax.legend(fontsize=7, loc="upper right")
        ax.set_xlabel("target x [length]")
        ax.set_ylabel("target y [length]")
        table = json.loads(parameters)
        extra = "".join(f", {n} = {table[n] if n in table else 'not recorded'}" for n in varying)
        ax.set_title(f"{model}, C_perp/C_par = {ratio:g}, K = {cycles}, θ = {theta:g} rad{extra}", fontsize=9)
        label = value.replace("_", " ") if not per_distance else "energy per radian (pure turns)" if turns else "energy per unit distance"
        fig.colorbar(im, ax=ax, shrink=0.8, label=label)
    if not per_distance:
        title = f"cost atlas: {value.replace('_', ' ')} of the energy-optimal gait to each target"
    elif len(turn_panels) == len(keys):
        title = "cost atlas: energy per radian of the energy-optimal gait to each pure turn"
    else:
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
