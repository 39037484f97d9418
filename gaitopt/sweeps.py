"""Sweeps: plan many gaits over a grid of targets, drag ratios, lengths and cycle counts.

A sweep file (TOML) is a problem file whose ``[axes]`` table lists values to sweep::

    model = "stretching"
    [parameters]                 # fixed model parameters
    length = 1.0
    [axes]                       # each axis: a list, or {from, to, num}
    x = { from = -0.04, to = 0.04, num = 3 }
    y = [0.0, 0.03]
    theta = [0.0]
    drag_ratio = [1.5, 2.0]      # C_perp / C_par
    cycles = [1, 4]
    [gait]                       # fixed planning options, as in a problem file
    duration = 1.0
    [discretisation]
    starts = 1
    chunk = 8                    # neighbouring targets solved in sequence by one worker
    compile = "auto"             # compiled C where a compiler exists (gaitopt._compiled)

Tasks sharing everything but the target form a *group*; a worker builds one
:class:`~gaitopt.Planner` per group and keeps it. Each group's targets are cut, in a
snake order over the grid, into chunks that a worker solves in sequence, each warm-started
from the previous one; every chunk starts from a :meth:`Planner.reset`, so the results do
not depend on which worker ran what: serial, process-pool and Dask runs agree.

Results are JSON Lines, one row per task, appended and flushed as soon as the task's chunk
reports back, a whole chunk at a time; ``resume=True`` skips tasks already in the file, so
an interrupted sweep reruns only unfinished chunks and gives the results of an
uninterrupted one. A failed task is a row with its error; it does not stop the sweep.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import Executor, Future, InvalidStateError, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

import numpy as np

from .body import check_integer
from .errors import GaitoptError, InputError, ResultsFileError
from .limits import MAX_AXIS_VALUES, MAX_CYCLES, MAX_TASKS, check_drag_ratio, check_model_scales, check_target_reach
from .problem import TARGET_FREE_OBJECTIVES, cycle_displacement
from .problem_file import TOP, Key, file_error, file_variables, number_in_file

DEFAULT_CHUNK = 8
_AXIS = "list, or {from, to, num}"
_AXES_KEY = Key("axes", "table", "values to sweep (below); every combination is a task", "required", "[axes]\nx = [0.01, 0.02]")
SWEEP_TOP = tuple(
    k for top in TOP if top.name not in ("expect", "target", "prescribed")  # a sweep plans: no given gait
    for k in ((top, _AXES_KEY) if top.name == "parameters" else (top,))
)
AXES = (
    Key("x", _AXIS, "target x values", "[0]", "x = { from = -0.04, to = 0.04, num = 5 }"),
    Key("y", _AXIS, "target y values", "[0]", "y = [0.0, 0.03]"),
    Key("theta", _AXIS, "target turns (radians)", "[0]", 'theta = [0.0, "pi/8"]'),
    Key("drag_ratio", _AXIS, "C_perp / C_par (c_perp = drag_ratio * c_par)", "-", "drag_ratio = [1.5, 2.0]"),
    Key("cycles", _AXIS, "cycle counts K (integers)", "-", "cycles = [1, 4]"),
)
SWEEP_DISCRETISATION = (
    Key("chunk", "integer", "neighbouring targets one worker solves in sequence, warm-started", str(DEFAULT_CHUNK), "chunk = 5"),
    Key("compile", 'boolean or "auto"', "compiled C where a compiler exists", '"auto"', "compile = false"),
)
TARGET_AXES = tuple(k.name for k in AXES[:3])
OTHER_AXES = tuple(k.name for k in AXES[3:])
TOP_KEYS = tuple(k.name for k in SWEEP_TOP)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (see :func:`load_sweep`).

    Attributes
    ----------
    path
        The sweep file (names it in error messages).
    model
        Library model name.
    parameters
        Fixed model parameters.
    axes
        Values of each axis: ``x``, ``y``, ``theta`` and optionally ``drag_ratio``, ``cycles``.
    planner_options
        Fixed :class:`~gaitopt.Planner` options.
    chunk
        Neighbouring targets one worker solves in sequence, warm-started.
    description
        Free text of the file.
    """

    path: str
    model: str
    parameters: Mapping[str, Any]
    axes: Mapping[str, tuple[float, ...]]
    planner_options: Mapping[str, Any]
    chunk: int = DEFAULT_CHUNK
    description: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "parameters": dict(self.parameters),
            "axes": {k: list(v) for k, v in self.axes.items()},
            "planner_options": dict(self.planner_options),
            "chunk": self.chunk,
        }

    @property
    def n_tasks(self) -> int:
        return int(np.prod([len(v) for v in self.axes.values()]))


def _axis_values(path: str, name: str, value: Any, variables: Mapping[str, float]) -> tuple[float, ...]:
    if isinstance(value, dict):
        keys = set(value)
        if keys != {"from", "to", "num"}:
            raise file_error(path, f"axis {name!r} as a table needs exactly the keys from, to, num; got {', '.join(sorted(keys))}")
        lo = number_in_file(path, value["from"], f"axes.{name}.from", variables)
        hi = number_in_file(path, value["to"], f"axes.{name}.to", variables)
        try:
            num = check_integer(f"axes.{name}.num", value["num"], 1, MAX_AXIS_VALUES)
        except InputError as exc:
            raise file_error(path, f"{exc} (gaitopt.limits)") from None
        return tuple(float(v) for v in np.linspace(lo, hi, num))
    if not isinstance(value, list):
        raise file_error(path, f"axis {name!r} must be a list of values or a table {{from, to, num}}, got {value!r}")
    if not value:
        raise file_error(path, f"axis {name!r} is empty: give at least one value")
    if len(value) > MAX_AXIS_VALUES:
        raise file_error(path, f"axis {name!r} has {len(value)} values; at most {MAX_AXIS_VALUES} (gaitopt.limits)")
    return tuple(number_in_file(path, v, f"axes.{name}", variables) for v in value)


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file; every key and axis is checked before any task runs.

    Parameters
    ----------
    path
        The TOML sweep file.

    Raises
    ------
    ProblemFileError
        An unknown key or axis, an empty grid, a non-numeric value, or a planning option
        that a problem file would reject (the message names the key).
    """
    from . import models
    from .planner import check_planner, split_options
    from .problem_file import parse_problem, read_toml

    p = str(path)
    data = read_toml(path, "sweep")
    for key in data:
        if key == "prescribed":
            raise file_error(p, "a sweep plans gaits over its [axes]: a [prescribed] gait cannot be swept (gaitopt plan simulates one)")
        if key not in TOP_KEYS:
            raise file_error(p, f"unknown key {key!r} in the file; accepted: {', '.join(TOP_KEYS)}")
    model = data.get("model")
    if model not in models.available():
        raise file_error(p, f"unknown or missing model {model!r}; available: {', '.join(models.available())}")
    import inspect

    numeric_params = [k for k in inspect.signature(getattr(models, model)).parameters if k not in ("c_par", "c_perp", "n", "frame_link", "name")]
    accepted_axes = TARGET_AXES + OTHER_AXES + tuple(k for k in numeric_params if "range" not in k and k not in ("link_lengths", "reference_shape"))
    variables = file_variables(p, data)
    axes_in = data.get("axes")
    if not isinstance(axes_in, dict) or not axes_in:
        raise file_error(p, f"missing [axes]; accepted axes: {', '.join(accepted_axes)}")
    axes: dict[str, tuple[float, ...]] = {}
    for name, value in axes_in.items():
        if name not in accepted_axes:
            raise file_error(p, f"unknown axis {name!r}; accepted: {', '.join(accepted_axes)}")
        axes[name] = _axis_values(p, name, value, variables)
        repeated = sorted({v for v in axes[name] if axes[name].count(v) > 1})
        if repeated:  # each of its tasks would be planned twice
            raise file_error(p, f"axis {name!r} repeats {', '.join(f'{v:g}' for v in repeated)}; give each value once")
    for name in TARGET_AXES:
        axes.setdefault(name, (0.0,))
    n_tasks = int(np.prod([len(v) for v in axes.values()], dtype=float))
    if n_tasks > MAX_TASKS:
        raise file_error(p, f"the axes make {n_tasks} tasks; at most {MAX_TASKS} (gaitopt.limits): split the sweep")
    if "cycles" in axes:
        if any(c != int(c) or not 1 <= c <= MAX_CYCLES for c in axes["cycles"]):
            raise file_error(p, f"axes.cycles must be integers in 1..{MAX_CYCLES}, got {', '.join(f'{c:g}' for c in axes['cycles'])}")
        if "cycles" in (data.get("gait") or {}):
            raise file_error(p, "cycles is both an axis and a [gait] option; keep one")
    for table in ("discretisation", "gait", "parameters", "solver"):
        if not isinstance(data.get(table, {}), dict):
            raise file_error(p, f"[{table}] must be a table, got {data[table]!r}")
    disc = dict(data.get("discretisation") or {})
    chunk = disc.pop("chunk", DEFAULT_CHUNK)
    try:
        chunk = check_integer("discretisation.chunk", chunk, 1)
    except InputError as exc:
        raise file_error(p, str(exc)) from None
    compile_ = disc.pop("compile", "auto")  # sweeps solve each planner many times: compile where possible
    if compile_ not in (True, False, "auto"):
        raise file_error(p, f"discretisation.compile must be true, false or \"auto\", got {compile_!r}")
    objective = (data.get("gait") or {}).get("objective")
    if objective in TARGET_FREE_OBJECTIVES:
        raise file_error(
            p, f"a sweep plans to the targets of its [axes]: objective {objective!r} takes no target, so it cannot be swept "
            "(gaitopt plan solves one such problem file)"
        )
    # Everything else is a problem file: validate it as one (target fixed to the first grid point).
    problem_doc = {k: v for k, v in data.items() if k not in ("axes",)}
    problem_doc["discretisation"] = disc
    problem_doc["target"] = {"x": axes["x"][0], "y": axes["y"][0], "theta": axes["theta"][0]}
    if "cycles" in axes:  # the fewest cycles of the axis: the strictest target limit (each group's checks below)
        problem_doc["gait"] = {**(data.get("gait") or {}), "cycles": int(min(axes["cycles"]))}
    if "drag_ratio" in axes and {"drag_ratio", "c_perp"} & set(data.get("parameters") or {}):
        raise file_error(p, "drag_ratio is an axis: it sets c_perp = drag_ratio * c_par, so [parameters] may give c_par but not c_perp or drag_ratio")
    pb = parse_problem(problem_doc, p)
    params = dict(pb.parameters)
    for name in axes:
        if name in numeric_params:
            params.pop(name, None)
    spec = SweepSpec(p, model, params, axes, {**pb.planner_options, "compile": compile_}, chunk, str(data.get("description", "")))
    # "auto" is decided where a task runs (run_chunk); left to the planner's default here
    compile_check = {True: True, False: False}.get(compile_, None)
    for v in axes.get("drag_ratio", ()):  # checked as the axis the user wrote, not as the c_perp made of it
        try:
            check_drag_ratio(v, "axes.drag_ratio")
        except InputError as exc:
            raise file_error(p, str(exc)) from None
    controllable: set[str] = set()  # the model parameters whose verdict was checked (it does not depend on the cycles)
    for group in _groups(spec):  # every group's model must build (e.g. lengths inside the bounds)
        params = _model_parameters(spec, group)
        try:
            check_model_scales(params, "axes")
            sw = models.create(model, **params)
        except GaitoptError as exc:
            raise file_error(p, f"axes give an invalid model {dict(group)}: {exc}") from None
        # and its planner must take it (e.g. cycles > 1 with free strokes, an uncontrollable
        # model, its farthest target): refused here, not as an error record in every task
        cycles = int(dict(group).get("cycles", spec.planner_options.get("cycles", 1)))
        key = json.dumps(params, sort_keys=True, default=list)
        options = {**spec.planner_options, "cycles": cycles, "compile": compile_check}
        if key in controllable:
            options["check_controllability"] = False
        try:
            check_planner(*split_options(sw, options))
            far = [max(spec.axes[name], key=abs) for name in TARGET_AXES]  # the grid's farthest point, in each coordinate
            check_target_reach(far, sw.length_scale, cycles)
        except GaitoptError as exc:
            where = f" (axes {dict(group)})" if group else ""
            raise file_error(p, f"{exc}{where}") from None
        controllable.add(key)
    for cycles in sorted({int(dict(g).get("cycles", spec.planner_options.get("cycles", 1))) for g in _groups(spec)}):
        for point in itertools.product(*(spec.axes[name] for name in TARGET_AXES)):
            try:  # a turn by a non-zero multiple of 2 pi while translating: no cycle reaches it
                cycle_displacement(np.asarray(point, float), cycles)
            except InputError as exc:
                raise file_error(p, f"the grid point (x, y, theta) = {point} with {cycles} cycle(s): {exc}") from None
    return spec


# ----------------------------------------------------------------------------- tasks
def _groups(spec: SweepSpec) -> list[tuple[tuple[str, float], ...]]:
    names = [n for n in spec.axes if n not in TARGET_AXES]
    return [tuple(zip(names, vals)) for vals in itertools.product(*(spec.axes[n] for n in names))]


def _model_parameters(spec: SweepSpec, group: Sequence[tuple[str, float]]) -> dict[str, Any]:
    params = dict(spec.parameters)
    for name, v in group:
        if name == "drag_ratio":
            params["c_perp"] = v * float(params.get("c_par", 1.0))
        elif name != "cycles":
            params[name] = v
    return params


def _task_id(model: str, params: Mapping[str, Any], cycles: int, target: Sequence[float], options: Mapping[str, Any]) -> str:
    options = {k: v for k, v in options.items() if k != "compile"}  # compiling changes no result
    key = json.dumps([model, params, cycles, [round(float(t), 12) for t in target], options], sort_keys=True, default=list)
    return hashlib.sha1(key.encode()).hexdigest()[:16]


def _snake(xs: Sequence[float], ys: Sequence[float], ts: Sequence[float]) -> Iterator[tuple[float, float, float]]:
    """Grid points in boustrophedon order, so that consecutive targets are neighbours."""
    k = 0
    for it, t in enumerate(ts):
        rows = ys if it % 2 == 0 else ys[::-1]
        for y in rows:
            cols = xs if k % 2 == 0 else xs[::-1]
            k += 1
            for x in cols:
                yield (x, y, t)


def tasks(spec: SweepSpec) -> list[dict[str, Any]]:
    """Every task of the sweep, grouped and in chunk order; each has an ``id`` and a ``chunk`` index."""
    out = []
    chunk_index = 0
    for group in _groups(spec):
        params = _model_parameters(spec, group)
        cycles = int(dict(group).get("cycles", spec.planner_options.get("cycles", 1)))
        opts = {k: v for k, v in spec.planner_options.items() if k != "cycles"}
        targets = list(_snake(spec.axes["x"], spec.axes["y"], spec.axes["theta"]))
        for start in range(0, len(targets), spec.chunk):
            for target in targets[start : start + spec.chunk]:
                out.append(dict(
                    id=_task_id(spec.model, params, cycles, target, opts), chunk=chunk_index, model=spec.model,
                    parameters=params, drag_ratio=float(params.get("c_perp", 2.0)) / float(params.get("c_par", 1.0)),
                    cycles=cycles, x=target[0], y=target[1], theta=target[2],
                ))
            chunk_index += 1
    return out


# ----------------------------------------------------------------------------- workers
# One Planner per group, reused across chunks. Thread-local: an nlpsol instance must never be
# called from two threads at once (a Dask worker may run several tasks in threads).
_LOCAL = threading.local()


def _planners() -> dict[str, Any]:
    if not hasattr(_LOCAL, "planners"):
        _LOCAL.planners = {}
    return _LOCAL.planners


def run_chunk(model: str, params: Mapping[str, Any], cycles: int, options: Mapping[str, Any], chunk: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Solve one chunk of targets of one group, in order, warm-starting each from the last."""
    from . import _compiled as compiled, models
    from .planner import Planner

    key = json.dumps([model, params, cycles, options], sort_keys=True, default=list)
    rows = []
    cache = _planners()
    planner, error = cache.get(key), None
    if planner is None:
        try:
            opts = dict(options)
            if opts.get("compile") == "auto":  # decided where the task runs; a free duration cannot compile
                opts["compile"] = compiled.available() and not isinstance(opts.get("duration"), (list, tuple))
            planner = cache[key] = Planner(models.create(model, **params), cycles=cycles, **opts)
        except GaitoptError as exc:
            error = f"{type(exc).__name__}: {exc}"
    if planner is not None:
        planner.reset()
    for task in chunk:
        row = dict(task)
        row.pop("chunk", None)
        t = time.perf_counter()
        if planner is None:
            row.update(status="error", error=error)
        else:
            try:
                gait = planner.solve((task["x"], task["y"], task["theta"]), throw=False)
                v = gait.verification
                dist = float(np.hypot(task["x"], task["y"])) or abs(task["theta"])
                row.update(
                    status=gait.status.value, energy=gait.energy, energy_per_distance=(gait.energy / dist) if dist else None,
                    pose_error=v.pose_error_norm, loop_closure=v.loop_closure, iterations=gait.solver.iterations,
                    starts=gait.solver.starts, total_iterations=gait.solver.total_iterations,
                    intervals=gait.intervals, solve_time=gait.solver.solve_time, build_time=planner.build_time, error=None,
                )
            except GaitoptError as exc:
                row.update(status="error", error=f"{type(exc).__name__}: {exc}")
        row.update(wall_time=time.perf_counter() - t, worker=os.getpid())
        rows.append(row)
    return rows


# ----------------------------------------------------------------------------- driver
@dataclass(frozen=True)
class SweepResult:
    """What :func:`sweep` did: the results file, its rows, and counts.

    Attributes
    ----------
    path
        The results file (JSON Lines).
    rows
        The rows this run wrote (tasks skipped on resume are not among them).
    n_tasks
        Tasks of the sweep.
    skipped
        Tasks already in the file (resume), not run again.
    failed
        Rows of this run whose status is not ``"optimal"``.
    elapsed
        Wall time of the run, in seconds.
    """

    path: Path
    rows: tuple[dict[str, Any], ...] = field(repr=False)
    n_tasks: int
    skipped: int  # already in the file (resume)
    failed: int
    elapsed: float


MAX_RESULT_LINE = 1_000_000  # bytes of one results row


def read_results(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a results file (a last line cut short by an interruption, or NUL bytes, are ignored).

    Parameters
    ----------
    path
        The results file (JSON Lines); a missing file has no rows.

    Raises
    ------
    ResultsFileError
        A complete line that is not a result row (a UTF-8 JSON object with an ``id``), or a
        line longer than :data:`MAX_RESULT_LINE` bytes; the message names the line.
    """
    rows: list[dict[str, Any]] = []
    p = Path(path)
    if not p.exists():
        return rows
    try:
        fh = p.open("rb")
    except OSError as exc:
        raise ResultsFileError(f"cannot read results file {str(p)!r}: {exc.strerror or exc}") from None
    with fh:
        number = 0
        while True:
            try:
                line = fh.readline(MAX_RESULT_LINE + 1)
            except OSError as exc:  # e.g. a directory
                raise ResultsFileError(f"cannot read results file {str(p)!r}: {exc.strerror or exc}") from None
            if not line:
                break
            number += 1
            if len(line) > MAX_RESULT_LINE:
                raise ResultsFileError(f"{p}: line {number} is longer than {MAX_RESULT_LINE} bytes; not a results file")
            complete = line.endswith(b"\n")
            text = line.strip(b"\0 \t\r\n")
            if not text:
                continue
            try:
                row = json.loads(text.decode("utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
                if not complete:
                    break  # the last line, cut short by an interruption
                raise ResultsFileError(
                    f"{p}: line {number} is not one JSON object (a results file of gaitopt sweep has one per line, "
                    "in UTF-8; a gait file is one object over many lines)"
                ) from None
            if not isinstance(row, dict) or not isinstance(row.get("id"), str):
                raise ResultsFileError(f"{p}: line {number} is not a result row (a JSON object with an 'id')")
            rows.append(row)
    return rows


def _repair_tail(fh: Any) -> None:
    """Cut what a crash left at the end of a results file: an incomplete last line, NUL bytes, blank lines.

    Only the end is touched, and only after :func:`read_results` accepted the file, so the
    rows before stay as they are and appended rows start on a line of their own.
    """
    fh.seek(0, os.SEEK_END)
    end = fh.tell()
    while end > 0:
        start = end
        while start > 0:  # the start of the last line (a final newline belongs to it)
            step = min(65536, start)
            fh.seek(start - step)
            block = fh.read(step)
            k = block.rfind(b"\n", 0, len(block) - (1 if start == end else 0))
            if k >= 0:
                start = start - step + k + 1
                break
            start -= step
        fh.seek(start)
        line = fh.read(end - start)
        text = line.strip(b"\0 \t\r\n")
        if text and line.endswith(b"\n"):
            break  # a whole line: read_results has checked it is a row
        if text:
            try:
                whole_row = isinstance(json.loads(text.decode("utf-8")), dict)
            except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
                whole_row = False
            if whole_row:
                fh.write(b"\n")  # a row that only lacks its newline
                break
        fh.truncate(start)
        end = start
    fh.flush()


def _open_locked(out: Path) -> Any:
    """``out`` opened for appending, with an exclusive lock: one sweep writes a results file at a time."""
    try:
        fh = out.open("a+b")
    except OSError as exc:
        raise ResultsFileError(f"cannot write results file {str(out)!r}: {exc.strerror or exc}") from None
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return fh
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise ResultsFileError(f"results file {str(out)!r} is being written by another sweep; wait for it or choose another --out") from None
    return fh


PARENT_POLL = 0.5  # seconds between a worker's checks that its parent lives


def _worker_init(parent: int) -> None:
    """Worker initializer: leave Ctrl-C to the sweep, and end as soon as the sweep is gone (even killed).

    On Ctrl-C the sweep (which gets SIGINT too) stops its workers itself, recording nothing
    of their unfinished chunks.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="gaitopt-parent-watch", daemon=True).start()


def _stop_workers(pool: Executor) -> Any:
    """End the processes of a pool this sweep owns at once (an interrupt must not wait for their chunks).

    The pool's manager thread then finds its workers gone and, on Python 3.11, fails to mark
    the futures that were just cancelled (``InvalidStateError``) and prints a traceback from
    its thread; those errors of the pool's threads are dropped until the caller restores the
    returned previous ``threading.excepthook`` (after the pool has shut down).
    """
    previous = threading.excepthook

    def quiet(args: threading.ExceptHookArgs) -> None:
        if not issubclass(args.exc_type, (InvalidStateError, BrokenProcessPool)):
            previous(args)

    threading.excepthook = quiet
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    return previous


def _executor(executor: Any, workers: int | None) -> tuple[Executor | None, bool]:
    if executor is None:
        n = (os.cpu_count() or 1) if workers is None else workers
        if n <= 1:
            return None, False
        ctx = multiprocessing.get_context("spawn")
        return ProcessPoolExecutor(n, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)), True
    if hasattr(executor, "get_executor") and hasattr(executor, "scheduler_info"):  # a dask.distributed Client
        return executor.get_executor(), False
    if isinstance(executor, Executor):
        return executor, False
    raise GaitoptError(f"executor must be a concurrent.futures.Executor or a dask.distributed Client, got {type(executor).__name__}")


def sweep(
    spec: SweepSpec | str | Path,
    *,
    out: str | Path,
    executor: Any = None,
    workers: int | None = None,
    resume: bool = True,
    progress: bool = True,
    callback: Callable[[dict[str, Any]], None] | None = None,
    symmetric: bool = True,
) -> SweepResult:
    """Run a sweep, appending one JSON line per finished task to ``out``.

    Parameters
    ----------
    spec
        A :class:`SweepSpec` or the path of a sweep file.
    out
        Results file (JSON Lines).
    executor
        ``None`` for a local process pool of ``workers`` processes (default: all cores;
        ``workers=1`` runs in this process), a ``concurrent.futures.Executor``, or a
        ``dask.distributed.Client`` (``pip install "gaitopt[distributed]"``).
    workers
        Processes of the local pool when ``executor`` is ``None``, at least 1 (default: all cores).
    resume
        Skip tasks whose id is already in ``out``.
    progress
        Show a tqdm progress bar with tasks done, failures and ETA.
    callback
        Called with each row right after it is written (raising in it stops the sweep;
        everything written so far stays).
    symmetric
        After the grid, run :func:`symmetry_pass`: cells related by symmetry are re-solved
        until they agree, and the rows in ``out`` are replaced by the cheapest results. Its
        fresh solves search globally even where the sweep's options say ``search="none"``
        (they use ``"screen"`` then); ``symmetric=False`` keeps every cell as the grid left it.
    """
    spec = spec if isinstance(spec, SweepSpec) else load_sweep(spec)
    if executor is None and workers is not None:
        workers = check_integer("workers", workers, 1)  # 0 or -1 would silently mean serial
    out = Path(out)
    all_tasks = tasks(spec)
    fh = _open_locked(out)
    try:
        existing = read_results(out)  # first: refuse (and leave alone) a file that is not a results file
        if resume:
            foreign = sorted({str(r.get("model")) for r in existing} - {spec.model})
            if foreign:  # appending would mix two sweeps in one file (their atlas could not tell them apart)
                raise ResultsFileError(
                    f"{out} holds results of another model ({', '.join(foreign)}), not {spec.model!r}: give another results "
                    "file, or overwrite this one (gaitopt sweep --restart; resume=False in the API)"
                )
            _repair_tail(fh)
            done = {r["id"] for r in existing}
        else:
            fh.truncate(0)
            done = set()
        result = _run(spec, out, fh, all_tasks, done, executor, workers, progress, callback)
    finally:
        fh.close()
    if not symmetric:
        return result
    t0 = time.perf_counter()
    symmetry_pass(spec, out)  # rewrites the file (atomically) once the grid has released it
    final = {r.get("id"): r for r in read_results(out)}
    rows = tuple(final.get(r.get("id"), r) for r in result.rows)
    failed = sum(r["status"] != "optimal" for r in rows)
    return replace(result, rows=rows, failed=failed, elapsed=result.elapsed + time.perf_counter() - t0)


def _run(
    spec: SweepSpec, out: Path, fh: Any, all_tasks: list[dict[str, Any]], done: set[str], executor: Any,
    workers: int | None, progress: bool, callback: Callable[[dict[str, Any]], None] | None,
) -> SweepResult:
    todo = [t for t in all_tasks if t["id"] not in done]
    chunks: dict[int, list[dict[str, Any]]] = {}
    for t in todo:
        chunks.setdefault(t["chunk"], []).append(t)
    opts = {k: v for k, v in spec.planner_options.items() if k != "cycles"}
    t0 = time.perf_counter()
    written: list[dict[str, Any]] = []
    failed = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(all_tasks), initial=len(all_tasks) - len(todo), unit="plan", desc="sweep")
    pool, owned = _executor(executor, workers)
    excepthook = None  # set while an interrupted pool shuts down (_stop_workers)
    try:
        def record(rows: list[dict[str, Any]]) -> None:
            # One write per chunk: the file never holds part of a chunk, so a resumed sweep
            # reruns whole chunks, with the same warm-start chains and the same results.
            nonlocal failed
            fh.write("".join(json.dumps(row) + "\n" for row in rows).encode())
            fh.flush()
            for row in rows:
                written.append(row)
                failed += row["status"] != "optimal"
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(failed=failed)
                if callback is not None:
                    callback(row)

        def args(c: list[dict[str, Any]]) -> tuple[Any, ...]:
            return (spec.model, c[0]["parameters"], c[0]["cycles"], opts, c)

        if pool is None:
            for c in chunks.values():
                record(run_chunk(*args(c)))
        else:
            futures: list[Future] = [pool.submit(run_chunk, *args(c)) for c in chunks.values()]
            try:
                for f in as_completed(futures):
                    record(f.result())
            except BaseException:
                for f in futures:
                    f.cancel()
                if owned:
                    excepthook = _stop_workers(pool)
                raise
    finally:
        if bar is not None:
            bar.close()
        if owned and pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        if excepthook is not None:
            threading.excepthook = excepthook
    return SweepResult(out, tuple(written), len(all_tasks), len(all_tasks) - len(todo), failed, time.perf_counter() - t0)


# ----------------------------------------------------------------------------- symmetry pass
SYMMETRY_RTOL = 1e-3  # counterpart cells whose energies differ by more are re-solved


def symmetry_pass(spec: SweepSpec, out: str | Path) -> dict[str, int]:
    """Make cells related by symmetry agree: re-solve where they do not, keep the cheapest.

    After the grid, the cells of each group are joined into orbits by the symmetries of
    the problem (:func:`gaitopt._guesses.symmetries`: mirror images ``D g``) and by time
    reversal (``g^-1``), all of which have the same optimal energy. In every orbit whose
    energies differ by more than :data:`SYMMETRY_RTOL` (or where some cell failed), the
    cheapest cell's target is solved afresh by the planner's global search (``"screen"``
    where the sweep's options say ``search="none"``: the pass looks for the cheapest gait), its gait is
    mapped onto every other cell of the orbit (:func:`gaitopt._search.mirrored_gait`,
    :func:`gaitopt._search.reversed_gait`) and each is re-solved from it; then, in waves,
    the grid neighbours of every improved cell are re-solved warm-started from its gait.
    A cell keeps the cheapest verified result. The rows in ``out`` are replaced in place.

    Parameters
    ----------
    spec
        The sweep whose results are in ``out``.
    out
        The results file (JSON Lines) of :func:`sweep`.

    Returns
    -------
    dict
        Counts: ``orbits`` checked, ``disagreeing`` before the pass, ``improved`` cells,
        ``solves`` run, and orbits still ``disagreeing_after`` it (beyond 1%).
    """
    from . import _compiled as compiled, models
    from ._search import counterparts
    from .planner import Planner

    out = Path(out)
    rows = read_results(out)
    by_id = {r.get("id"): r for r in rows}
    counts = {"orbits": 0, "disagreeing": 0, "improved": 0, "solves": 0, "disagreeing_after": 0}
    opts = {k: v for k, v in spec.planner_options.items() if k != "cycles"}
    if opts.get("compile") == "auto":
        opts["compile"] = compiled.available() and not isinstance(opts.get("duration"), (list, tuple))
    if opts.get("search") == "none":
        opts["search"] = "screen"  # the pass looks for the cheapest gait: its fresh solves search globally
    for task_group in _task_groups(spec):
        cells = [by_id[t["id"]] for t in task_group if t["id"] in by_id]
        if not cells:
            continue
        first = cells[0]
        try:
            planner = Planner(models.create(spec.model, **first["parameters"]), cycles=first["cycles"], **opts)
        except GaitoptError:
            continue
        ok = lambda r: r.get("status") == "optimal" and r.get("energy") is not None  # noqa: E731
        energy = lambda r: r["energy"] if ok(r) else np.inf  # noqa: E731
        index = {_cell_key(r): r for r in cells}

        def orbit_of(r: dict[str, Any]) -> dict[tuple, tuple[dict[str, Any], Callable[[Any], Any] | None]]:
            """r and its counterpart cells, each with the map of r's gait onto its own."""
            orbit: dict[tuple, tuple[dict[str, Any], Callable[[Any], Any] | None]] = {_cell_key(r): (r, None)}
            for _label, g2, to_gait in counterparts(planner.problem, _target(r)):
                other = index.get(_cell_key(r, g2))
                if other is not None and _cell_key(other) not in orbit:
                    orbit[_cell_key(other)] = (other, to_gait)
            return orbit

        gaits: dict[tuple, Any] = {}

        def try_from(row: dict[str, Any], guess: Any) -> bool:
            planner.reset()
            counts["solves"] += 1
            gait = planner.solve(_target(row), initial_guess=guess, starts=1, throw=False)
            if gait.succeeded and gait.energy < energy(row) * (1 - 1e-9):
                row.update(_pass_fields(row, gait))
                gaits[_cell_key(row)] = gait
                counts["improved"] += 1
                return True
            return False

        seeds = []
        done: set[tuple] = set()
        for r in cells:
            key = _cell_key(r)
            if key in done:
                continue
            orbit = orbit_of(r)
            done.update(orbit)
            if len(orbit) < 2:
                continue
            counts["orbits"] += 1
            members = [m for m, _ in orbit.values()]
            best = min(energy(m) for m in members)
            if np.isfinite(best) and max(energy(m) for m in members) <= best * (1 + SYMMETRY_RTOL):
                continue
            counts["disagreeing"] += 1
            # the cheapest cell, solved afresh (the global search), seeds the whole orbit
            ref_key = min(orbit, key=lambda k: energy(orbit[k][0]))
            ref_row, ref_map = orbit[ref_key]
            planner.reset()
            counts["solves"] += 1
            fresh = planner.solve(_target(ref_row), throw=False)
            if not fresh.succeeded:
                continue
            if fresh.energy < energy(ref_row) * (1 - 1e-9):
                ref_row.update(_pass_fields(ref_row, fresh))
                counts["improved"] += 1
                seeds.append(ref_row)
            gaits[ref_key] = fresh
            # a gait of the reference cell's target, mapped back onto r's, and on to every member
            base = fresh if ref_map is None else ref_map(fresh)  # each map is its own inverse
            for k2, (other, to_gait) in orbit.items():
                if k2 != ref_key and try_from(other, base if to_gait is None else to_gait(base)):
                    seeds.append(other)
        # waves: the neighbours of improved cells, warm-started from their gaits
        xs, ys, ts = (sorted({c[a] for c in cells}) for a in ("x", "y", "theta"))
        budget = counts["solves"] + len(cells)  # waves re-solve each cell about once at most
        while seeds and counts["solves"] < budget:
            nxt = []
            for r in seeds:
                for nb in _neighbours(r, xs, ys, ts, index):
                    if counts["solves"] < budget and try_from(nb, gaits[_cell_key(r)]):
                        nxt.append(nb)
            seeds = nxt
        # the agreement left after the pass
        seen: set[tuple] = set()
        for r in cells:
            if _cell_key(r) in seen:
                continue
            members = [m for m, _ in orbit_of(r).values()]
            seen.update(_cell_key(m) for m in members)
            e = [energy(m) for m in members]
            if len(members) > 1 and (not np.isfinite(min(e)) or max(e) > min(e) * 1.01):
                counts["disagreeing_after"] += 1
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text("".join(json.dumps(r) + "\n" for r in rows))
    os.replace(tmp, out)
    return counts


def _task_groups(spec: SweepSpec) -> list[list[dict[str, Any]]]:
    groups: dict[str, list[dict[str, Any]]] = {}
    for t in tasks(spec):
        groups.setdefault(json.dumps([t["parameters"], t["cycles"]], sort_keys=True, default=list), []).append(t)
    return list(groups.values())


def _target(row: Mapping[str, Any]) -> np.ndarray:
    return np.array([row["x"], row["y"], row["theta"]], dtype=float)


def _cell_key(row: Mapping[str, Any], target: Sequence[float] | None = None) -> tuple[float, float, float]:
    g = _target(row) if target is None else target
    return tuple(round(float(v), 9) + 0.0 for v in g)  # type: ignore[return-value]


def _neighbours(row: Mapping[str, Any], xs: Sequence[float], ys: Sequence[float], ts: Sequence[float], index: Mapping[tuple, dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for axis, values in (("x", xs), ("y", ys), ("theta", ts)):
        k = values.index(row[axis])
        for j in (k - 1, k + 1):
            if 0 <= j < len(values):
                g = dict(row, **{axis: values[j]})
                nb = index.get(_cell_key(g))
                if nb is not None:
                    out.append(nb)
    return out


def _pass_fields(row: Mapping[str, Any], gait: Any) -> dict[str, Any]:
    v = gait.verification
    dist = float(np.hypot(row["x"], row["y"])) or abs(row["theta"])
    return dict(
        status=gait.status.value, energy=gait.energy, energy_per_distance=(gait.energy / dist) if dist else None,
        pose_error=v.pose_error_norm, loop_closure=v.loop_closure, iterations=gait.solver.iterations, error=None,
        symmetry_pass=True,
    )
