"""Documented size limits of gaitopt's inputs, checked before anything is built.

A problem, sweep or gait file is read from anyone; these limits keep one such file from
hanging the machine or exhausting its memory (issue 16). They are far above what any
shipped problem needs (``docs/problem-files-safety.md`` lists them).
"""

from __future__ import annotations

import math
import numbers
import os
from pathlib import Path
from typing import Any

import numpy as np

from .body import check_positive
from .errors import InputError

MAX_FILE_BYTES = 1_000_000  # a problem or sweep file (TOML)
MAX_GAIT_FILE_BYTES = 64_000_000  # a saved gait (JSON)
MAX_CYCLES = 1000  # gait cycles K (verification integrates every cycle)
MAX_INTERVALS = 2000  # collocation intervals N of one cycle
MAX_DEGREE = 9  # collocation degree d
MAX_STARTS = 64  # initial loops of one solve
MAX_THREADS = 64  # IPOPT runs of one solve at once
MAX_REFINE = 4  # mesh refinements (each may triple N: gaitopt.planner.refined_mesh)
MAX_LINKS = 16  # links of an N-link swimmer
MAX_AXIS_VALUES = 10_000  # values of one sweep axis
MAX_TASKS = 100_000  # tasks of one sweep
MAX_SHAPE_GRID = 501  # grid points per axis of a shape-space picture (time and memory grow with its square)
MAX_DPI = 1200  # resolution of a CLI figure: a few inches at this resolution are already tens of megapixels

# Model parameters that are lengths or drag coefficients lie in [MIN_SCALE, MAX_SCALE], and
# C_perp / C_par in [1 / MAX_DRAG_RATIO, MAX_DRAG_RATIO]: far outside, the resistance
# matrix overflows or loses every digit (e.g. length = 1e200).
MIN_SCALE, MAX_SCALE = 1e-6, 1e6
MAX_DRAG_RATIO = 1e3
# A cycle duration T lies in [MIN_DURATION, MAX_DURATION] (model time units): the energy
# scales like 1 / T, and far outside (T = 1e300) the NLP's numbers leave double precision.
MIN_DURATION, MAX_DURATION = 1e-6, 1e6
# A target lies within MAX_TARGET_PER_CYCLE body lengths (Swimmer.length_scale) and turns by at
# most MAX_TURN_PER_CYCLE rad per cycle, far beyond any gait of a library model (a few tenths of a
# body length, under a radian): far outside, the NLP's numbers overflow (x = 1e308: NaN in every
# row, a page of IPOPT warnings) or IPOPT runs to its iteration limit (theta = 1e10: 48 s).
MAX_TARGET_PER_CYCLE = 100.0
MAX_TURN_PER_CYCLE = 100.0
SCALE_PARAMETERS = ("c_par", "c_perp", "length", "min_length", "max_length", "link_lengths")
# An energy budget (max_energy) is at least MIN_ENERGY_BUDGET (model energy units): IPOPT holds the
# energy row to 1e-10 (absolute), so a smaller budget is not met to 1%. Measured (session 21,
# stretching, forward, d / E -> 0.01326 for small loops): 99.8% of a budget of 1e-6 used, 94% of
# 1e-8, and at 1e-9 an "optimal" gait of energy 1e-14 moving backwards.
MIN_ENERGY_BUDGET = 1e-6
# A displacement objective on a closed shape path from a fixed start (periodic, or a free stroke back to its start)
# has a candidate loop that moves at least MIN_LOOP_DISPLACEMENT per cycle (model length units)
# within its bounds (the rate bound, the shape bounds, the duration): IPOPT holds the dynamics to
# 1e-10 (absolute), and a smaller displacement is lost in it, even with the objective scaled to
# order one (gaitopt.planner.SCALED_DECADE). Measured (session 28, stretching forward within
# max_rate = r, whose best loop scores 3.4e-3 r^2): r = 1e-4 (score 3.4e-11) moved d / r^2 =
# 0.009822 against 0.009831 at r = 1e-3; r = 1e-5 (3.4e-13) 0.009975, y and theta 1e-4 d off zero;
# r = 1e-6 an "optimal" gait moving backwards. Sliding, whose loops move at third order
# (score 4e-12 at r = 1e-3), moved d / r^3 = 0.09169 there against 0.09175 at r = 3e-3.
MIN_LOOP_DISPLACEMENT = 1e-12
# IPOPT takes a bound at or above its nlp_upper_bound_inf (1e19, gaitopt leaves it so) for no
# bound at all: a rate bound or an energy budget that large would silently bound nothing, and
# a displacement objective kept finite by it alone would run to its iteration limit (measured:
# stretching forward within max_energy = 1e308, 19 s to a failure whose hint blamed max_iter).
IPOPT_INFINITY = 1e19

LIMITS = {
    "cycles": MAX_CYCLES,
    "intervals": MAX_INTERVALS,
    "degree": MAX_DEGREE,
    "starts": MAX_STARTS,
    "threads": MAX_THREADS,
    "refine": MAX_REFINE,
    "n": MAX_LINKS,
}


def check_limit(name: str, value: Any, where: str | None = None) -> None:
    """Refuse an integer option above its documented limit (:data:`LIMITS`).

    Parameters
    ----------
    name
        The option (a key of :data:`LIMITS`).
    value
        Its value; anything but an integer is left to the option's own check.
    where
        How the message names the option (default ``name``).

    Raises
    ------
    InputError
        ``value`` is larger than the limit; the message names the option and the limit.
    """
    limit = LIMITS[name]
    if isinstance(value, int) and not isinstance(value, bool) and value > limit:
        raise InputError(f"{where or name} = {value} is above the limit {limit} (gaitopt.limits)")


def check_target_reach(target: Any, length_scale: float, cycles: int) -> None:
    """Refuse a target beyond :data:`MAX_TARGET_PER_CYCLE` body lengths or :data:`MAX_TURN_PER_CYCLE` rad per cycle.

    Parameters
    ----------
    target
        The pose ``(x, y, theta)`` (3 finite numbers).
    length_scale
        The swimmer's body length (:attr:`gaitopt.Swimmer.length_scale`).
    cycles
        The number of cycles K that reach it.

    Raises
    ------
    InputError
        The target is farther or turns more; the message names the value and the limit.
    """
    x, y, theta = (float(v) for v in target)
    lengths = math.hypot(x, y) / length_scale
    if lengths > MAX_TARGET_PER_CYCLE * cycles:
        raise InputError(
            f"target (x, y) = ({x:g}, {y:g}) is {lengths:g} body lengths away (a body length is {length_scale:g}): "
            f"at most {MAX_TARGET_PER_CYCLE:g} per cycle over {cycles} cycle(s) (gaitopt.limits)"
        )
    if abs(theta) > MAX_TURN_PER_CYCLE * cycles:
        raise InputError(f"target theta = {theta:g} rad turns more than {MAX_TURN_PER_CYCLE:g} rad per cycle over {cycles} cycle(s) (gaitopt.limits)")


def check_duration(name: str, value: Any) -> float:
    """A cycle duration as a float in ``[MIN_DURATION, MAX_DURATION]``, or :class:`InputError`.

    Parameters
    ----------
    name
        How the message names the duration.
    value
        The duration (a positive finite number).

    Raises
    ------
    InputError
        Not a positive finite number, or outside the range; the message names it.
    """
    T = check_positive(name, value)
    if not MIN_DURATION <= T <= MAX_DURATION:
        raise InputError(f"{name} = {T:g} is outside [{MIN_DURATION:g}, {MAX_DURATION:g}] (gaitopt.limits)")
    return T


def file_path(path: Any, kind: str) -> Path:
    """``path`` as a :class:`~pathlib.Path`: a ``str`` or ``os.PathLike`` only.

    An integer would be taken by :func:`open` for a file descriptor (and closed after use:
    ``Gait.load(2)`` closed the process's stderr).

    Parameters
    ----------
    path
        The file's path.
    kind
        What the file is, for the message (``"problem"``, ``"gait"``, ...).

    Raises
    ------
    InputError
        ``path`` is neither a ``str`` nor ``os.PathLike``, is empty, or holds a NUL character.
    """
    if isinstance(path, os.PathLike):
        path = os.fspath(path)
    if not isinstance(path, str) or not path or "\0" in path:
        raise InputError(f"the {kind} file must be a path (a non-empty str or os.PathLike, without NUL), got {path!r}")
    return Path(path)


def read_limited(path: Any, limit: int, kind: str) -> bytes:
    """The bytes of file ``path``, refusing one larger than ``limit`` (also an endless one like /dev/zero).

    Parameters
    ----------
    path
        The file.
    limit
        Largest accepted size in bytes.
    kind
        What the file is, for the message (``"problem"``, ``"gait"``, ...).

    Raises
    ------
    OSError
        The file cannot be read.
    InputError
        ``path`` is not a path (:func:`file_path`), or the file holds more than ``limit`` bytes.
    """
    with open(file_path(path, kind), "rb") as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise InputError(f"{kind} file {str(path)!r} is larger than {limit} bytes (gaitopt.limits)")
    return data


def check_solver_bound(name: str, value: Any) -> float:
    """A positive bound (a rate bound, an energy budget) as a float below :data:`IPOPT_INFINITY`, or :class:`InputError`.

    Parameters
    ----------
    name
        How the message names the bound.
    value
        The bound (a positive finite number).

    Raises
    ------
    InputError
        Not a positive finite number, or so large that IPOPT would take it for no bound.
    """
    v = check_positive(name, value)
    if v >= IPOPT_INFINITY:
        raise InputError(
            f"{name} = {v:g} is at or above {IPOPT_INFINITY:g}, which IPOPT takes for no bound (gaitopt.limits); "
            "leave it out for no bound, or give a smaller one"
        )
    return v


def check_energy_budget(value: Any) -> float:
    """An energy budget per cycle (``max_energy``) as a float in ``[MIN_ENERGY_BUDGET, IPOPT_INFINITY)``, or :class:`InputError`.

    Parameters
    ----------
    value
        The budget (a positive finite number).

    Raises
    ------
    InputError
        Not a positive finite number, below the floor, or at IPOPT's infinity; the message names the value and the limit.
    """
    budget = check_solver_bound("max_energy", value)
    if budget < MIN_ENERGY_BUDGET:
        raise InputError(
            f"max_energy = {budget:g} is below {MIN_ENERGY_BUDGET:g}, the smallest budget the solver holds to 1% "
            "(gaitopt.limits); a smaller one needs the model in other units"
        )
    return budget


def _real(value: Any) -> bool:
    """Whether ``value`` is a real number (numpy's too), not a bool."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_model_scales(parameters: Any, where: str = "parameters", ratio: bool = True) -> None:
    """Refuse lengths and drag coefficients outside the documented range, and extreme drag ratios.

    Parameters
    ----------
    parameters
        Model parameters (a mapping; only :data:`SCALE_PARAMETERS` are checked, numbers or
        sequences of numbers).
    where
        How the message names the table.
    ratio
        Whether the drag ratio is checked too (files and the CLI; not the API's
        :func:`gaitopt.models.create`, whose factories take any ratio).

    Raises
    ------
    InputError
        A value outside ``[MIN_SCALE, MAX_SCALE]`` or a ratio ``c_perp / c_par`` outside
        ``[1 / MAX_DRAG_RATIO, MAX_DRAG_RATIO]``; the message names the parameter.
    """
    for key in SCALE_PARAMETERS:
        if key not in parameters:
            continue
        values = parameters[key]
        try:
            flat = np.ravel(np.asarray(values, dtype=object))  # a number, a sequence or an array
        except ValueError:  # ragged: the model's own check
            continue
        for v in flat:
            if _real(v) and not MIN_SCALE <= float(v) <= MAX_SCALE:
                raise InputError(f"{where}.{key} = {float(v):g} is outside [{MIN_SCALE:g}, {MAX_SCALE:g}] (gaitopt.limits)")
    if not ratio:
        return
    c_par, c_perp = parameters.get("c_par", 1.0), parameters.get("c_perp", 2.0)
    if not (_real(c_par) and _real(c_perp)):  # the model's own check
        return
    c_par, c_perp = float(c_par), float(c_perp)
    if c_par > 0 and c_perp > 0:
        check_drag_ratio(c_perp / c_par, f"{where}: the drag ratio c_perp / c_par")


def check_drag_ratio(ratio: float, name: str) -> None:
    """Refuse a drag ratio ``C_perp / C_par`` outside ``[1 / MAX_DRAG_RATIO, MAX_DRAG_RATIO]``.

    Parameters
    ----------
    ratio
        The ratio (a finite number).
    name
        How the message names it.

    Raises
    ------
    InputError
        The ratio is outside the range (zero and negative ones too); the message names it.
    """
    if not 1 / MAX_DRAG_RATIO <= ratio <= MAX_DRAG_RATIO:
        raise InputError(f"{name} = {ratio:g} is outside [{1 / MAX_DRAG_RATIO:g}, {MAX_DRAG_RATIO:g}] (gaitopt.limits)")
