"""Declarative planning problems in TOML (``problems/*.toml``).

A problem file is data. Numbers may be written as strings of whitelisted arithmetic
(``"pi/4"``, ``"-L/2"``) over ``pi``, ``e`` and the names of the ``[variables]`` table;
nothing is evaluated as Python. Every key is checked; an unknown key is an error that
names it and lists the accepted ones. Layout::

    model = "sliding"                 # a gaitopt.models name
    description = "..."               # optional, free text
    expect = "success"                # or "uncontrollable": a problem meant to fail

    [variables]                       # optional names for use in expressions
    L = 1.0

    [parameters]                      # model parameters (c_par, c_perp, length, ...)
    length = "L"

    [target]                          # pose relative to the start pose (not for the
    x = "0.05*L"                      # displacement and efficiency objectives)
    y = 0.0
    theta = 0.0

    [gait]
    cycles = 1
    duration = 1.0                    # or [T_min, T_max] for a free duration
    objective = "energy"              # energy | effort | time | displacement | efficiency
    start = "reference"               # reference | free | a table of shape values
    max_rate = 4.0                    # a number, or a table per shape variable
    null_effort = 1e-3                # optional (see gaitopt.Planner)
    direction = { x = 1.0 }           # displacement/efficiency: weights on x, y, theta (absent: |(x, y)|)
    transverse = "zero"               # free | zero (pin the components outside direction)
    max_energy = 2.0                  # displacement: energy budget per cycle
    periodic = false                  # a free stroke ...
    end = "free"                      # ... ending free | start | a table of shape values

    [gait.lower]                      # optional bounds per shape variable
    sigma = "pi/6"

    [discretisation]
    intervals = 40
    degree = 3
    scheme = "legendre"               # legendre | radau
    starts = 4
    refine = 3

    [solver]                          # IPOPT options from a whitelist (gaitopt.ipopt_options.FILE_OPTIONS)
    max_iter = 500

A user-given gait (:func:`gaitopt.simulate_gait`) replaces ``[target]`` and ``[gait]`` by::

    [prescribed]
    duration = 1.0
    cycles = 1                        # optional
    periodic = true                   # optional
    mean = [0.0, 0.0]                 # Fourier coefficients: mean shape, and per harmonic k = 1, 2, ...
    cos = [[0.3, 0.0]]                #   the coefficients of cos(k w t) and sin(k w t), w = 2 pi / T
    sin = [[0.0, 0.3]]
    # or: samples = [[...], ...]      # shapes at t_j = j T / (m - 1), j = 0 .. m - 1
"""

from __future__ import annotations

import tomllib
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from . import models
from .body import Swimmer, check_positive
from .errors import InputError, ProblemFileError
from .gait import Gait
from .ipopt_options import check_solver_options
from .limits import MAX_FILE_BYTES, MAX_LINKS, check_limit, check_model_scales, check_target_reach, read_limited
from .options import DEFAULT_SHAPE_TOLERANCE, DEFAULT_TOLERANCE, Discretisation, SolverOptions
from ._arithmetic import CONSTANTS, parse_number
from ._simulate import DEFAULT_ATOL, DEFAULT_RTOL
from .planner import Planner, check_search
from .problem import TARGET_FREE_OBJECTIVES, check_objective, cycle_displacement, make_problem

EXPECT = ("success", "uncontrollable")


@dataclass(frozen=True)
class Key:
    """One key of a problem or sweep file: the validator's key lists and ``docs/problem-files.md`` come from these.

    ``default`` ``None`` takes the default of the planning option of the same name
    (:func:`~gaitopt.problem.make_problem`, :class:`~gaitopt.options.Discretisation`, :class:`~gaitopt.options.SolverOptions`).
    """

    name: str
    type: str
    text: str
    default: str | None = "-"
    example: str = ""


NUMBER = "number or expression"
TOP = (
    Key("model", "string", "a library model: " + ", ".join(models.available()), "required", 'model = "stretching"'),
    Key("description", "string", "free text, printed by `gaitopt plan`", '""', 'description = "swim forward"'),
    Key("expect", "string", "`success`, or `uncontrollable` for a problem meant to fail: a record of intent, which the test suite checks the shipped files against (`gaitopt plan` does not read it)", '"success"', 'expect = "uncontrollable"'),
    Key("variables", "table", "names for use in expressions, each a number or an expression of earlier ones", "{}", "[variables]\nL = 1.0"),
    Key("parameters", "table", "model parameters (see below); `drag_ratio` = C_perp / C_par is accepted for `c_perp`", "model's", "[parameters]\nlength = \"L\""),
    Key("target", "table", "pose (x, y, theta) to reach, relative to the start pose (none for the displacement and efficiency objectives)", "required", "[target]\nx = \"0.05*L\""),
    Key("gait", "table", "planning options (below)", "{}", "[gait]\ncycles = 2"),
    Key("discretisation", "table", "collocation options (below)", "{}", "[discretisation]\nintervals = 40"),
    Key("solver", "table", "IPOPT options from a whitelist (below)", "{}", "[solver]\nmax_iter = 500"),
    Key("prescribed", "table", "a user-given gait to simulate (gaitopt.simulate_gait), instead of [target], [gait] and [solver] (below)", "-", "[prescribed]\nduration = 1.0"),
)
TARGET = (
    Key("x", NUMBER, "target position along the body x-axis of the start pose", "0", "x = 0.05"),
    Key("y", NUMBER, "target position across it", "0", "y = 0.0"),
    Key("theta", NUMBER, "target turn (radians)", "0", 'theta = "pi/8"'),
)
GAIT = (
    Key("cycles", "integer", "number K of repetitions of the gait", None, "cycles = 4"),
    Key("duration", f"{NUMBER}, or [T_min, T_max]", "cycle duration T, or a range the optimiser chooses from", None, "duration = [0.5, 2.0]"),
    Key("objective", "string", "`energy`, `effort`, `time` (to the target), `displacement` or `efficiency` (no target)", None, 'objective = "effort"'),
    Key("start", "string or table", "`reference`, `free`, or a table of shape values (variables left out: the reference shape's)", '"reference"; "free" for objective = "efficiency"', 'start = { sigma = "pi/4" }'),
    Key("lower", "table", "lower shape bounds (inside the model's), per shape variable", "model's", 'lower = { sigma = "pi/6" }'),
    Key("upper", "table", "upper shape bounds (inside the model's), per shape variable", "model's", 'upper = { sigma = "pi/2" }'),
    Key("max_rate", f"{NUMBER} or table", "bound on each shape rate |u_i|", "model's", "max_rate = 4.0"),
    Key("null_effort", NUMBER, "effort weight along null directions of the metric (see gaitopt.Planner)", None, "null_effort = 1e-3"),
    Key("direction", "table", "weights on x, y, theta of the displacement to maximise (displacement, efficiency), normalised to unit length; absent: the distance |(x, y)|", None, "direction = { x = 1.0 }"),
    Key("transverse", "string", "`free`, or `zero` to pin the displacement's components outside `direction`", None, 'transverse = "zero"'),
    Key("max_energy", NUMBER, "energy budget per cycle (displacement)", None, "max_energy = 2.0"),
    Key("periodic", "boolean", "`false` for a free stroke: the shape need not return to its start (cycles = 1)", None, "periodic = false"),
    Key("end", "string or table", "end shape of a free stroke: `free`, `start` or a table of shape values (variables left out: the reference shape's)", '"free"', 'end = "start"'),
)
PRESCRIBED = (
    Key("duration", NUMBER, "cycle duration T", "required", "duration = 1.0"),
    Key("cycles", "integer", "number K of repetitions (1 for a free stroke)", "1", "cycles = 3"),
    Key("periodic", "boolean", "whether s(T) = s(0) (checked)", "true", "periodic = false"),
    Key("mean", "list", "Fourier coefficients: the mean shape", "-", "mean = [0.0, 0.0]"),
    Key("cos", "list of lists", "coefficients of cos(k w t), w = 2 pi / T, k = 1, 2, ... (one shape each)", "-", "cos = [[0.3, 0.0]]"),
    Key("sin", "list of lists", "coefficients of sin(k w t)", "-", "sin = [[0.0, 0.3]]"),
    Key("samples", "list of lists", "instead of mean, cos, sin: shapes at t_j = j T / (m - 1), j = 0 .. m - 1 (or at `times`)", "-", "samples = [[0, 0], [0.3, 0], [0, 0]]"),
    Key("times", "list", "with samples: their times, 0 = t_0 < t_1 < ... < t_(m-1) = T (unequal ones: a piecewise-cubic Hermite curve)", "equally spaced", "times = [0.0, 0.3, 1.0]"),
    Key("rtol", NUMBER, "relative tolerance of the simulation and its verification (CVODES), in (0, 1)", f"{DEFAULT_RTOL:g}", "rtol = 1e-12"),
    Key("atol", NUMBER, "absolute tolerance of the simulation and its verification (CVODES), in (0, 1)", f"{DEFAULT_ATOL:g}", "atol = 1e-13"),
    Key("shape_tolerance", NUMBER, "largest accepted distance between the gait's polynomials and s(t)", f"{DEFAULT_SHAPE_TOLERANCE:g}", "shape_tolerance = 1e-5"),
    Key("verify_tolerance", NUMBER, "tolerance of the verification's pose and loop-closure errors", f"{DEFAULT_TOLERANCE:g}", "verify_tolerance = 1e-5"),
    Key("check_bounds", "boolean", "refuse shapes outside the model's bounds (false: simulate them; the verification then fails)", "true", "check_bounds = false"),
)
DISCRETISATION = (
    Key("intervals", "integer", "collocation intervals N per cycle", None, "intervals = 60"),
    Key("degree", "integer", "collocation degree d (1..9)", None, "degree = 4"),
    Key("scheme", "string", "`legendre` or `radau`", None, 'scheme = "radau"'),
    Key("starts", "integer", "the most starts solved on the full mesh: with the default global search, the coarse screen's minima within 10% of its best (so often fewer); the summary's IPOPT iterations exclude the screen's", None, "starts = 2"),
    Key("refine", "integer", "mesh refinements of a gait that fails verification", None, "refine = 0"),
    Key("search", "string", "the global search: `screen`, `symmetric` (adds the target's symmetric counterparts), `none` (the best-ranked loops only), or `growth` (`objective = \"efficiency\"` with a `direction`: the best optimum grown to 1.5 times its displacement and freed); see gaitopt.SolverOptions", '"screen"', 'search = "growth"'),
    Key("compile", "boolean", "evaluate the NLP as compiled C (needs a C compiler); absent: compiled for the searches of every candidate loop (`objective = \"efficiency\"`, the displacement within `max_energy`) where a C compiler is found", "absent", "compile = true"),
)
TOP_KEYS = tuple(k.name for k in TOP)
GAIT_KEYS = tuple(k.name for k in GAIT)
DISCRETISATION_KEYS = tuple(k.name for k in DISCRETISATION)
TARGET_KEYS = tuple(k.name for k in TARGET)
PRESCRIBED_KEYS = tuple(k.name for k in PRESCRIBED)
INTEGER_PARAMETERS = ("n", "frame_link")  # model parameters that are counts or indices, not numbers


@dataclass(frozen=True)
class ProblemFile:
    """A validated planning problem read from a file (see :func:`load_problem`).

    Attributes
    ----------
    path
        The file it was read from (names it in error messages).
    model
        Library model name.
    parameters
        Model parameters (``gaitopt.models.create(model, **parameters)``).
    target
        Target pose ``g* = (x, y, theta)`` after all cycles; ``None`` for the displacement
        and efficiency objectives and for a prescribed gait.
    planner_options
        Keyword arguments of :class:`~gaitopt.Planner` from ``[gait]``,
        ``[discretisation]`` and ``[solver]``.
    description
        Free text of the file.
    expect
        ``"success"``, or ``"uncontrollable"`` for a problem meant to be refused.
    swimmer
        The model built from ``model`` and ``parameters``.
    prescribed
        For a ``[prescribed]`` gait, the keywords of :func:`gaitopt.simulate_gait` (else ``None``).
    """

    path: str
    model: str
    parameters: Mapping[str, Any]
    target: tuple[float, float, float] | None  # None: a target-free objective, or a prescribed gait
    planner_options: Mapping[str, Any]
    description: str = ""
    expect: str = "success"
    swimmer: Swimmer = field(default=None, repr=False, compare=False)  # type: ignore[assignment]
    prescribed: Mapping[str, Any] | None = None

    def planner(self, **overrides: Any) -> Planner:
        """Build the :class:`~gaitopt.Planner` of this problem.

        Parameters
        ----------
        **overrides
            Planner options that replace the file's.
        """
        if self.prescribed is not None:
            raise InputError(f"{self.path}: a [prescribed] gait is simulated, not planned (use gaitopt.solve_problem)")
        try:
            return Planner(self.swimmer, **{**dict(self.planner_options), **overrides})
        except InputError as exc:  # found only by the planner (e.g. a rate bound within which no loop moves): name the file
            raise type(exc)(str(exc) if str(exc).startswith(str(self.path)) else f"{self.path}: {exc}") from None


def file_error(path: str, message: str) -> ProblemFileError:
    """The error of problem or sweep file ``path``: ``"<path>: <message>"``."""
    return ProblemFileError(f"{path}: {message}")



def _check_keys(path: str, table: Mapping[str, Any], accepted: tuple[str, ...], where: str) -> None:
    for key in table:
        if key not in accepted:
            raise file_error(path, f"unknown key {key!r} in {where}; accepted: {', '.join(accepted)}")


def _table(path: str, data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise file_error(path, f"[{key}] must be a table, got {value!r}")
    return value


def number_in_file(path: str, value: Any, where: str, variables: Mapping[str, float]) -> float:
    """The number (or whitelisted expression, :func:`gaitopt._arithmetic.parse_number`) at key ``where`` of file ``path``.

    Parameters
    ----------
    path
        The file, named in messages.
    value
        The value read.
    where
        Its key (``"gait.duration"``), named in messages.
    variables
        The file's ``[variables]``.

    Raises
    ------
    ProblemFileError
        The value is not a finite real number; the message names the file and the key.
    """
    try:
        return parse_number(value, name=where, variables=variables)
    except InputError as exc:
        raise file_error(path, str(exc)) from None


def _integer(path: str, value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise file_error(path, f"{where} must be an integer, got {value!r}")
    return value


def _check_limits(path: str, values: Mapping[str, Any], table: str) -> None:
    for key, value in values.items():
        try:
            check_limit(key, value, f"{table}.{key}")
        except InputError as exc:
            raise file_error(path, str(exc)) from None


def _per_shape(path: str, value: Any, where: str, sw: Swimmer, variables: Mapping[str, float], default: Any) -> list[Any]:
    if not isinstance(value, dict):
        raise file_error(path, f"{where} must be a table of shape variables ({', '.join(sw.shape_names)}), got {value!r}")
    _check_keys(path, value, sw.shape_names, where)
    out = list(default)
    for name, v in value.items():
        out[sw.shape_names.index(name)] = number_in_file(path, v, f"{where}.{name}", variables)
    return out


def load_problem(path: str | Path) -> ProblemFile:
    """Read and validate a problem file, and build its swimmer.

    Parameters
    ----------
    path
        The TOML problem file.

    Raises
    ------
    ProblemFileError
        The file cannot be read, is not TOML, or has an unknown key, a missing key or a
        bad value (the message names the key and what is accepted).
    """
    return parse_problem(read_toml(path, "problem"), str(path))


def read_toml(path: str | Path, kind: str) -> dict[str, Any]:
    """The TOML document at ``path``, or a :class:`ProblemFileError` saying why not.

    Parameters
    ----------
    path
        The file (at most :data:`gaitopt.limits.MAX_FILE_BYTES`, UTF-8).
    kind
        What it is, for messages (``"problem"``, ``"sweep"``).
    """
    try:
        text = read_limited(path, MAX_FILE_BYTES, kind).decode("utf-8-sig")  # a leading byte-order mark (Windows editors) is not TOML
        return tomllib.loads(text)
    except OSError as exc:
        raise ProblemFileError(f"cannot read {kind} file {str(path)!r}: {exc.strerror or exc}") from None
    except InputError as exc:  # too large
        raise ProblemFileError(str(exc)) from None
    except UnicodeDecodeError as exc:
        raise file_error(str(path), f"not UTF-8 text (byte {exc.start}); TOML files are UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise file_error(str(path), f"not valid TOML: {exc}") from None
    except RecursionError:
        raise file_error(str(path), "not valid TOML: nested too deeply") from None


def resolve_drag_ratio(parameters: Mapping[str, Any], where: str = "parameters") -> dict[str, Any]:
    """Model parameters with ``drag_ratio = C_perp / C_par`` turned into ``c_perp`` (``c_par`` default 1).

    ``drag_ratio`` is the name of the sweep axis; ``c_perp`` with ``c_par`` say the same.
    Both may be given only if they agree.

    Parameters
    ----------
    parameters
        Model parameters, possibly with ``drag_ratio``.
    where
        How messages name the table.

    Raises
    ------
    InputError
        ``drag_ratio`` is not a positive number, or disagrees with ``c_perp / c_par``.
    """
    out = dict(parameters)
    if "drag_ratio" not in out:
        return out
    ratio = out.pop("drag_ratio")
    if isinstance(ratio, bool) or not isinstance(ratio, (int, float)) or not 0 < ratio < float("inf"):
        raise InputError(f"{where}.drag_ratio must be a positive number (C_perp / C_par), got {ratio!r}")
    c_par = out.get("c_par", 1.0)
    for key in ("c_par", "c_perp"):
        if key in out and (isinstance(out[key], bool) or not isinstance(out[key], (int, float))):
            raise InputError(f"{where}.{key} must be a positive number, got {out[key]!r}")
    if "c_perp" in out:
        if not abs(out["c_perp"] - ratio * c_par) <= 1e-12 * abs(ratio * c_par):
            raise InputError(
                f"{where}.drag_ratio = {ratio:g} disagrees with c_perp / c_par = {out['c_perp']:g} / {c_par:g}; give one of the two"
            )
    else:
        out["c_perp"] = ratio * c_par
    return out


def file_variables(path: str, data: Mapping[str, Any]) -> dict[str, float]:
    """The ``[variables]`` table of a problem or sweep file, each value a number (in order).

    Parameters
    ----------
    path
        The file, named in messages.
    data
        The parsed document.

    Raises
    ------
    ProblemFileError
        ``[variables]`` is not a table, a name is not an identifier (or is ``pi`` or ``e``),
        or a value is not a number.
    """
    variables: dict[str, float] = {}
    for name, v in _table(path, data, "variables").items():
        if not name.isidentifier() or name in CONSTANTS:
            raise file_error(path, f"variable name {name!r} is not an identifier other than {', '.join(CONSTANTS)}")
        variables[name] = number_in_file(path, v, f"variables.{name}", variables)
    return variables


def parse_problem(data: Mapping[str, Any], p: str) -> ProblemFile:
    """Validate a parsed problem document (``p`` names it in error messages)."""
    _check_keys(p, data, TOP_KEYS, "the file")
    if "model" not in data:
        raise file_error(p, f"missing key 'model'; one of: {', '.join(models.available())}")
    model = data["model"]
    if model not in models.available():
        raise file_error(p, f"unknown model {model!r}; available: {', '.join(models.available())}")
    expect = data.get("expect", "success")
    if expect not in EXPECT:
        raise file_error(p, f"expect must be one of {', '.join(EXPECT)}, got {expect!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise file_error(p, "description must be a string")
    control = next((c for c in description if unicodedata.category(c) == "Cc" and c not in "\n\t"), None)
    if control is not None:  # the CLI prints it: a file's escape sequences must not reach the terminal
        raise file_error(p, f"description must be printable text (newlines and tabs allowed), got the control character {control!r}")

    variables = file_variables(p, data)

    params_in = _table(p, data, "parameters")
    params: dict[str, Any] = {}
    for key, v in params_in.items():
        if isinstance(v, list):
            if len(v) > MAX_LINKS:
                raise file_error(p, f"parameters.{key} has {len(v)} entries; at most {MAX_LINKS} (gaitopt.limits)")
            params[key] = tuple(number_in_file(p, x, f"parameters.{key}", variables) for x in v)
        elif key in INTEGER_PARAMETERS:  # a count: the file's own value in the message, not a number made of it
            if isinstance(v, bool) or not isinstance(v, int):
                raise file_error(p, f"parameters.{key} must be an integer, written without quotes or a decimal point (e.g. {key} = 4), got {v!r}")
            params[key] = v
        else:
            params[key] = number_in_file(p, v, f"parameters.{key}", variables)
    _check_limits(p, {k: v for k, v in params.items() if k == "n"}, "parameters")
    try:
        params = resolve_drag_ratio(params)
        check_model_scales(params)
    except InputError as exc:
        raise file_error(p, str(exc)) from None
    try:
        sw = models.create(model, **params)
    except InputError as exc:
        raise file_error(p, f"[parameters]: {exc}") from None

    if "prescribed" in data:
        return _prescribed_problem(p, data, model, params, sw, variables, description, expect)
    gait_t = _table(p, data, "gait")
    _check_keys(p, gait_t, GAIT_KEYS, "[gait]")  # before the target: a misspelt objective is not a missing target
    if "objective" in gait_t:
        try:
            check_objective(gait_t["objective"])
        except InputError as exc:
            raise file_error(p, f"[gait]: {exc}") from None
    target_free = gait_t.get("objective") in TARGET_FREE_OBJECTIVES
    target_t = _table(p, data, "target")
    _check_keys(p, target_t, TARGET_KEYS, "[target]")
    target: tuple[float, ...] | None = None
    if target_free:
        if "target" in data:  # even an empty table: the user meant one
            raise file_error(p, f"objective {gait_t['objective']!r} maximises a displacement and takes no [target]; remove it")
    elif not target_t:
        raise file_error(p, "missing [target] with x, y, theta")
    else:
        target = tuple(number_in_file(p, target_t.get(k, 0.0), f"target.{k}", variables) for k in TARGET_KEYS)

    opts: dict[str, Any] = {}
    if "cycles" in gait_t:
        opts["cycles"] = _integer(p, gait_t["cycles"], "gait.cycles")
        _check_limits(p, {"cycles": opts["cycles"]}, "gait")
    if "duration" in gait_t:
        d = gait_t["duration"]
        opts["duration"] = (
            tuple(number_in_file(p, x, "gait.duration", variables) for x in d) if isinstance(d, list) else number_in_file(p, d, "gait.duration", variables)
        )
    if "objective" in gait_t:
        opts["objective"] = gait_t["objective"]
    if "start" in gait_t:
        st = gait_t["start"]
        if st == "reference":
            opts["start"] = "reference"  # also for the efficiency, whose default start is free
        elif st == "free":
            opts["start"] = "free"
        elif isinstance(st, dict):
            opts["start"] = tuple(_per_shape(p, st, "gait.start", sw, variables, sw.reference_shape))
        else:
            raise file_error(p, f"gait.start must be 'reference', 'free' or a table of shape values, got {st!r}")
    for key, default in (("lower", sw.lower), ("upper", sw.upper)):
        if key in gait_t:
            opts[key] = tuple(_per_shape(p, gait_t[key], f"gait.{key}", sw, variables, default))  # within the model's: make_problem below
    if "max_rate" in gait_t:
        mr = gait_t["max_rate"]
        if isinstance(mr, dict):
            opts["max_rate"] = tuple(_per_shape(p, mr, "gait.max_rate", sw, variables, sw.max_rate))
        else:
            opts["max_rate"] = number_in_file(p, mr, "gait.max_rate", variables)
    if "null_effort" in gait_t:
        opts["null_effort"] = number_in_file(p, gait_t["null_effort"], "gait.null_effort", variables)
    if "direction" in gait_t:
        dt = gait_t["direction"]
        if not isinstance(dt, dict):
            raise file_error(p, f"gait.direction must be a table of weights on x, y, theta, got {dt!r}")
        _check_keys(p, dt, TARGET_KEYS, "gait.direction")
        opts["direction"] = tuple(number_in_file(p, dt.get(k, 0.0), f"gait.direction.{k}", variables) for k in TARGET_KEYS)
    if "transverse" in gait_t:
        opts["transverse"] = gait_t["transverse"]
    if "max_energy" in gait_t:
        opts["max_energy"] = number_in_file(p, gait_t["max_energy"], "gait.max_energy", variables)
    if "periodic" in gait_t:
        if not isinstance(gait_t["periodic"], bool):
            raise file_error(p, f"gait.periodic must be true or false, got {gait_t['periodic']!r}")
        opts["periodic"] = gait_t["periodic"]
    if "end" in gait_t:
        en = gait_t["end"]
        if isinstance(en, dict):
            opts["end"] = tuple(_per_shape(p, en, "gait.end", sw, variables, sw.reference_shape))
        elif en in ("free", "start"):
            opts["end"] = en
        else:
            raise file_error(p, f"gait.end must be 'free', 'start' or a table of shape values, got {en!r}")

    disc = _table(p, data, "discretisation")
    _check_keys(p, disc, DISCRETISATION_KEYS, "[discretisation]")
    for key in ("intervals", "degree", "starts", "refine"):
        if key in disc:
            opts[key] = _integer(p, disc[key], f"discretisation.{key}")
            _check_limits(p, {key: opts[key]}, "discretisation")
    if "scheme" in disc:
        opts["scheme"] = disc["scheme"]
    if "search" in disc:
        opts["search"] = disc["search"]
    if "compile" in disc:
        if not isinstance(disc["compile"], bool):
            raise file_error(p, f"discretisation.compile must be true or false, got {disc['compile']!r}")
        opts["compile"] = disc["compile"]
    try:  # checked here, so that the message names the file
        Discretisation(**{k: opts[k] for k in ("intervals", "degree", "scheme") if k in opts})
        searched = SolverOptions(**{k: opts[k] for k in ("starts", "refine", "search") if k in opts}).search
    except InputError as exc:
        raise file_error(p, f"[discretisation]: {exc}") from None

    solver = _table(p, data, "solver")
    try:
        checked = check_solver_options(solver, from_file=True, where="solver")
    except InputError as exc:
        raise file_error(p, str(exc)) from None
    if checked:
        opts["solver_options"] = checked

    # surface bad planning options now, with the file named, before anything is built (in a file
    # meant to fail as uncontrollable too: a form error is the file's, not the model's)
    try:
        problem = make_problem(sw, **{k: v for k, v in opts.items() if k in GAIT_KEYS})
    except InputError as exc:
        raise file_error(p, f"[gait]: {exc}") from None
    try:
        check_search(problem, searched)
    except InputError as exc:
        raise file_error(p, f"[discretisation]: {exc}") from None
    if target is not None:
        try:  # a turn by a multiple of 2 pi while translating has no cycle displacement
            check_target_reach(target, problem.swimmer.length_scale, problem.cycles)
            cycle_displacement(np.asarray(target, float), problem.cycles)
        except InputError as exc:
            raise file_error(p, f"[target]: {exc}") from None
    return ProblemFile(
        path=p,
        model=model,
        parameters=MappingProxyType(params),
        target=target,  # type: ignore[arg-type]
        planner_options=MappingProxyType(opts),
        description=description,
        expect=expect,
        swimmer=sw,
    )


def _prescribed_problem(
    p: str, data: Mapping[str, Any], model: str, params: dict[str, Any], sw: Swimmer, variables: Mapping[str, float], description: str, expect: str
) -> ProblemFile:
    """A problem file's ``[prescribed]`` gait: the keywords of :func:`gaitopt.simulate_gait`, checked."""
    from ._simulate import check_tolerance
    from .prescribed import Fourier, check_cycles, validate_shapes

    for key in ("target", "gait", "solver"):
        if key in data:
            raise file_error(p, f"a [prescribed] gait is simulated, not planned: remove [{key}]")
    table = _table(p, data, "prescribed")
    _check_keys(p, table, PRESCRIBED_KEYS, "[prescribed]")
    if "duration" not in table:
        raise file_error(p, "missing prescribed.duration (the cycle duration T)")
    kw: dict[str, Any] = {"duration": number_in_file(p, table["duration"], "prescribed.duration", variables)}
    if "cycles" in table:
        kw["cycles"] = _integer(p, table["cycles"], "prescribed.cycles")
    for key in ("rtol", "atol", "shape_tolerance", "verify_tolerance"):
        if key in table:
            kw[key] = number_in_file(p, table[key], f"prescribed.{key}", variables)
    for key in ("periodic", "check_bounds"):
        if key in table:
            if not isinstance(table[key], bool):
                raise file_error(p, f"prescribed.{key} must be true or false, got {table[key]!r}")
            kw[key] = table[key]
    try:  # simulate_gait's own checks, at load
        check_cycles(kw.get("cycles", 1), kw.get("periodic", True))
        for key in ("rtol", "atol"):
            if key in kw:
                check_tolerance(key, kw[key])
        for key in ("shape_tolerance", "verify_tolerance"):
            if key in kw:
                check_positive(key, kw[key])
    except InputError as exc:
        raise file_error(p, f"[prescribed]: {exc}") from None
    if ("samples" in table) == any(k in table for k in ("mean", "cos", "sin")):
        raise file_error(p, "[prescribed] needs either samples = [[...], ...] or Fourier coefficients mean, cos, sin")

    def rows(key: str) -> list[list[float]]:
        value = table[key]
        if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
            raise file_error(p, f"prescribed.{key} must be a list of shapes (lists of {sw.n_shape} numbers), got {value!r}")
        return [[number_in_file(p, x, f"prescribed.{key}", variables) for x in r] for r in value]

    if "times" in table:
        if "samples" not in table:
            raise file_error(p, "prescribed.times are the times of prescribed.samples: give samples = [[...], ...] with them")
        if not isinstance(table["times"], list):
            raise file_error(p, f"prescribed.times must be a list of numbers, one per sample, got {table['times']!r}")
        kw["times"] = [number_in_file(p, x, "prescribed.times", variables) for x in table["times"]]
    if "samples" in table:
        shapes: Any = rows("samples")  # a list of lists, checked by validate_shapes below (ragged ones too)
    else:
        missing = [k for k in ("mean", "cos", "sin") if k not in table]
        if missing:
            raise file_error(p, f"[prescribed] Fourier coefficients need mean, cos and sin; missing: {', '.join(missing)}")
        if not isinstance(table["mean"], list):
            raise file_error(p, f"prescribed.mean must be a list of {sw.n_shape} numbers, got {table['mean']!r}")
        mean = [number_in_file(p, x, "prescribed.mean", variables) for x in table["mean"]]
        cos, sin = rows("cos"), rows("sin")  # outside the try: their errors name the file already
        try:
            shapes = Fourier(mean, cos, sin)
        except InputError as exc:
            raise file_error(p, f"[prescribed]: {exc}") from None
    try:
        validate_shapes(sw, shapes, kw["duration"], kw.get("periodic", True), kw.get("times"))
    except InputError as exc:
        raise file_error(p, f"[prescribed]: {exc}") from None
    kw["shapes"] = shapes
    disc = _table(p, data, "discretisation")
    _check_keys(p, disc, ("intervals", "degree"), "[discretisation] of a prescribed gait")
    for key in ("intervals", "degree"):
        if key in disc:
            kw[key] = _integer(p, disc[key], f"discretisation.{key}")
            _check_limits(p, {key: kw[key]}, "discretisation")
    return ProblemFile(
        path=p, model=model, parameters=MappingProxyType(params), target=None, planner_options=MappingProxyType({}),
        description=description, expect=expect, swimmer=sw, prescribed=MappingProxyType(kw),
    )


def solve_problem(problem: ProblemFile | str | Path, *, throw: bool = True, **overrides: Any) -> Gait:
    """Plan the gait of a problem (or of a problem file's path); simulate a ``[prescribed]`` one.

    Parameters
    ----------
    problem
        A :class:`ProblemFile`, or the path of a problem file.
    throw
        Raise :class:`PlanningError` on failure; with ``False`` return the failed gait.
    **overrides
        Planner options that replace the file's (none for a prescribed gait).

    Raises
    ------
    UncontrollableError
        The model cannot steer with a closed shape path (the scallop problem is meant to end here).
    PlanningError
        IPOPT failed or verification failed (unless ``throw=False``).
    """
    pb = problem if isinstance(problem, ProblemFile) else load_problem(problem)
    if pb.prescribed is not None:
        from .prescribed import simulate_gait

        if overrides:
            raise InputError(f"a prescribed gait takes no planner options, got {', '.join(overrides)}")
        try:
            return simulate_gait(pb.swimmer, **pb.prescribed)
        except InputError as exc:  # found only by simulating (bounds, the shape tolerance): name the file
            raise type(exc)(f"{pb.path}: {exc}") from None
    return pb.planner(**overrides).solve(None if pb.target is None else np.asarray(pb.target), throw=throw)
