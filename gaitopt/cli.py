"""The ``gaitopt`` command line. It consumes the public API only."""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
from dataclasses import replace
from pathlib import Path
from typing import Any, Sequence, TextIO

import numpy as np

from . import __version__, _interrupt as interrupt, lie, models, paper
from .body import check_integer
from .controllability import controllability
from .errors import GaitoptError, InputError, PlanningError, UncontrollableError
from .flow import Flow, FlowComparison
from .gait import Gait, rounding_noise_to_zero
from .limits import MAX_DPI, MAX_SHAPE_GRID, check_limit, check_model_scales
from .options import DEFAULT_ENERGY_TOLERANCE, DEFAULT_TOLERANCE, Search
from .problem import TARGET_FREE_OBJECTIVES, default_start
from .verification import DEFAULT_ATOL, DEFAULT_RTOL, verify
from ._arithmetic import parse_number

EPILOG_MODELS = "example:\n  gaitopt models"
EPILOG_BRACKETS = (
    "examples:\n  gaitopt brackets stretching\n  gaitopt brackets sliding --depth 3\n"
    "  gaitopt brackets growing --at pi/3 1 1.2 --param c_perp=1.5"
)
EPILOG_CHECK = "examples:\n  gaitopt check scallop\n  gaitopt check purcell --at 0 0"
EPILOG_PLAN = (
    "examples:\n  gaitopt plan problems/stretching_forward.toml --plot forward.png --animate forward.gif\n"
    "  gaitopt plan problems/sliding_lateral.toml --json lateral.json --quiet\n"
    "  gaitopt plan problems/purcell_most_efficient.toml      (also fastest, free-stroke and [prescribed] gaits)\n"
    "exit code 0 when the gait is found and verified, 1 when planning fails, 2 for bad input"
)
EPILOG_SHOW = (
    "examples:\n  gaitopt show lateral.json --plot lateral.png\n  gaitopt show lateral.json --animate lateral.gif\n"
    "the summary's verification is done afresh (as gaitopt verify, over every cycle), not read from the file"
)
EPILOG_VERIFY = (
    "examples:\n  gaitopt verify lateral.json\n  gaitopt verify lateral.json --flow stokes --radius 0.02\n"
    "exit code 0 when the gait passes (always for --flow stokes, a comparison), 1 when it does not, 2 for bad input"
)
EPILOG_EXPERIMENTS = (
    "examples:\n  gaitopt experiments --out docs/figures\n"
    "without --out, the figures go into a new folder gaitopt-experiments-XXXXXXXX in the current directory"
)
EPILOG_SWEEP = (
    "examples:\n  gaitopt sweep problems/sweeps/stretching_atlas.toml --out atlas.jsonl --workers 2\n"
    "  gaitopt sweep problems/sweeps/stretching_atlas.toml --out atlas.jsonl --scheduler tcp://127.0.0.1:8786\n"
    "an interrupted sweep resumes where it stopped (pass --restart to start over)"
)
SCHEDULER_TIMEOUT = "10s"  # how long --scheduler waits for the scheduler to answer
EPILOG_ATLAS = "example:\n  gaitopt atlas atlas.jsonl --plot atlas.png"
EPILOG_SHAPE = (
    "examples:\n  gaitopt shape-space purcell --frame minimum_perturbation --plot ccf.png\n"
    "  gaitopt shape-space sliding --figure connection --plot connection.png\n"
    "  gaitopt shape-space stretching --fixed gamma_minus=1 --gait forward.json --plot slice.png\n"
    "frames: model, minimum_perturbation, link1 .. linkK (the model's segments)"
)


def _key_values(items: Sequence[str] | None, option: str) -> dict[str, Any]:
    """``{KEY: number}`` from repeated ``option KEY=VALUE`` arguments; ``KEY=V1,V2,...`` gives a tuple (``link_lengths=1,2,1``)."""
    from .problem_file import INTEGER_PARAMETERS

    out = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise GaitoptError(f"{option} takes KEY=VALUE, got {item!r}")
        key = key.strip()
        if key in out:  # the last one would silently win
            first = ",".join(f"{v:g}" for v in out[key]) if isinstance(out[key], tuple) else f"{out[key]:g}"
            raise InputError(f"{option} {key} is given twice ({first} and {value.strip()}); give it once")
        if "," in value:  # a list, e.g. link_lengths=1,2,1
            out[key] = tuple(parse_number(v, name=f"{key} entry") for v in value.split(","))
        elif key in INTEGER_PARAMETERS and value.strip().isascii() and value.strip().isdigit():  # n=6 links, not 6.0 (isdigit alone takes '²')
            out[key] = int(value)
        else:
            out[key] = parse_number(value, name=key)
    return out


def _figure_types() -> tuple[str, ...]:
    from matplotlib.backend_bases import FigureCanvasBase

    return tuple(sorted(FigureCanvasBase.get_supported_filetypes()))


def check_outputs(outputs: Sequence[tuple[str, str | None, tuple[str, ...] | None]], inputs: Sequence[str] = ()) -> None:
    """Refuse, before any work, an output that cannot be written or would overwrite an input.

    Parameters
    ----------
    outputs
        ``(option, path, accepted file types)`` for each output; ``path`` ``None`` when not
        asked for, accepted types ``None`` for any.
    inputs
        Files read by the command, which no output may replace.

    Raises
    ------
    InputError
        The message names the option and the path: an unsupported file type, a directory,
        a missing or read-only directory, an input file, or two outputs to one file.
    """
    seen: dict[Path, str] = {}
    for option, path, types in outputs:
        if path is None:
            continue
        p = Path(path)
        suffix = p.suffix.lower().lstrip(".")
        if types is not None and suffix not in types:
            raise InputError(f"{option} {path!r}: cannot write a {'.' + suffix if suffix else 'file without extension'}; accepted: "
                             f"{', '.join('.' + t for t in types)}")
        if p.is_dir():
            raise InputError(f"{option} {path!r} is a directory; give a file name")
        parent = p.parent
        if not parent.is_dir():
            raise InputError(f"{option} {path!r}: the directory {str(parent)!r} does not exist")
        if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
            raise InputError(f"{option} {path!r}: not writable")
        for src in inputs:
            if p.resolve() == Path(src).resolve() or (p.exists() and Path(src).exists() and os.path.samefile(p, src)):
                raise InputError(f"{option} {path!r} is the input file {src!r}; refusing to overwrite it")
        key = p.resolve()
        if key in seen:
            raise InputError(f"{option} and {seen[key]} both write {path!r}")
        seen[key] = option
    for option, path, _ in outputs:
        if option == "--animate" and path is not None:
            from .plot import check_animation_path

            try:
                check_animation_path(path)  # .gif or .mp4 (with ffmpeg)
            except InputError as exc:
                raise InputError(f"--animate: {exc}") from None


def _model_from_args(args: argparse.Namespace) -> models.Swimmer:
    from .problem_file import resolve_drag_ratio

    params = resolve_drag_ratio(_key_values(args.param, "--param"), "--param")
    check_model_scales(params, "--param")
    return models.create(args.model, **params)


def _shape_from_args(sw: models.Swimmer, at: Sequence[str] | None) -> np.ndarray | None:
    if at is None:
        return None
    return sw.validate_shape([parse_number(v, name="--at") for v in at], name="--at")


def _cmd_models(args: argparse.Namespace) -> int:
    for name in models.available():
        sw = models.create(name)
        print(f"{name}")
        print(f"  shape:     ({', '.join(sw.shape_names)})")
        print(f"  reference: ({', '.join(f'{v:.6g}' for v in sw.reference_shape)})")
        bounds = ", ".join(f"{n} in [{lo:.4g}, {hi:.4g}]" for n, lo, hi in zip(sw.shape_names, sw.lower, sw.upper))
        print(f"  bounds:    {bounds}")
        print(f"  drag:      C_par = {sw.c_par:g}, C_perp = {sw.c_perp:g}")
    return 0


def _cmd_brackets(args: argparse.Namespace) -> int:
    sw = _model_from_args(args)
    s = _shape_from_args(sw, args.at)
    shape = sw.reference_shape if s is None else s
    check_integer("--depth", args.depth, 1, lie.MAX_DEPTH)  # named as on the command line
    table = lie.brackets(sw, shape, depth=args.depth)
    print(f"brackets of {sw.name} at ({', '.join(f'{n}={v:.6g}' for n, v in zip(sw.shape_names, shape))}),"
          f" C_par={sw.c_par:g}, C_perp={sw.c_perp:g}; group part (vx, vy, omega), body frame, g = e")
    for word, value in table.items():
        label = lie.word_label(sw, lie.normalize_word(sw, word))
        print(f"  {label:<44s} ({', '.join(f'{c:+.7f}' for c in value)})")
    th = paper.THEOREMS.get(sw.name)
    if th is not None and s is None:
        L = float(sw.parameters.get("length", 1.0))
        print(f"\nthe paper's printed brackets (eq. {th.equation}) at s* = reference shape:")
        computed = []
        for b in th.brackets:
            v = lie.bracket(sw, b.word, shape)
            computed.append(v)
            pv = np.array(b.value(sw.c_par, sw.c_perp, L))
            flag = "agrees" if np.allclose(v, pv, atol=1e-9, rtol=1e-9) else "DISAGREES (docs/errata.md)"
            label = lie.word_label(sw, lie.normalize_word(sw, b.word))
            print(f"  {b.label} = {label}")
            print(f"     computed ({', '.join(f'{c:+.7f}' for c in v)})")
            print(f"     printed  ({', '.join(f'{c:+.7f}' for c in pv)})  {flag}")
        det_c = float(np.linalg.det(np.column_stack(computed)))
        det_p = th.determinant(sw.c_par, sw.c_perp, L)
        flag = "agrees" if abs(det_c - det_p) <= 1e-9 * max(1.0, abs(det_c)) else "DISAGREES (docs/errata.md)"
        print(f"  det: computed {det_c:.10g}, printed formula {det_p:.10g}  {flag}")
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    sw = _model_from_args(args)
    check_integer("--depth", args.depth, 2, lie.MAX_DEPTH)  # named as on the command line (the API's max_depth)
    report = controllability(sw, at=_shape_from_args(sw, args.at), max_depth=args.depth)
    # the explanation is one paragraph: wrapped, so that no line of a log is longer than 100 characters
    print("\n".join(textwrap.fill(line, 100) if len(line) > 100 else line for line in str(report).splitlines()))
    return 0 if report.gait_controllable else 1


def _figure_outputs(args: argparse.Namespace) -> list[tuple[str, str | None, tuple[str, ...] | None]]:
    """The ``--plot`` and ``--animate`` outputs of a command, for :func:`check_outputs`."""
    return [("--plot", args.plot, _figure_types() if args.plot else None), ("--animate", args.animate, None)]  # --animate: plot.check_animation_path


def _write_figures(gait: Gait, plot_path: str | None, animation_path: str | None) -> list[str]:
    """Write the summary figure and the animation asked for; the paths written."""
    written = []
    if plot_path or animation_path:
        from . import plot

        if plot_path:
            plot.save_summary(gait, plot_path)
            written.append(plot_path)
        if animation_path:
            plot.animate(gait, animation_path)
            written.append(animation_path)
    return written


def _cmd_show(args: argparse.Namespace) -> int:
    if not (args.plot or args.animate):
        raise InputError("gaitopt show writes a figure: give --plot PNG, --animate GIF, or both")
    check_outputs(_figure_outputs(args), inputs=[args.gait])
    from .plot import check_drawable

    gait = Gait.load(args.gait)
    check_drawable(gait)  # before integrating a garbage iterate
    # the file's numbers are data: its summary reports a fresh verification, not the stored record
    gait = replace(gait, verification=verify(gait, **_recheck_tolerances(gait)))
    written = _write_figures(gait, args.plot, args.animate)
    print(gait.summary())
    for path in written:
        print(f"  wrote {path}")
    return 0


def _cmd_plan(args: argparse.Namespace) -> int:
    from .gait import Status
    from .problem_file import load_problem, solve_problem

    problem = load_problem(args.file)
    check_limit("threads", check_integer("--threads", args.threads, 1), where="--threads")
    if problem.prescribed is not None:
        for flag, given in (("--search", args.search is not None), ("--threads", args.threads != 1)):
            if given:
                raise InputError(f"{flag} is for planned gaits; {problem.path} simulates a [prescribed] gait")
    check_outputs([("--json", args.json, None), *_figure_outputs(args)], inputs=[args.file])
    live = not args.quiet and problem.prescribed is None and args.threads == 1  # a prescribed gait runs no IPOPT; threads report no progress
    if not args.quiet:
        verb = "simulating" if problem.prescribed is not None else "planning"
        print(f"{verb} {problem.path}: {problem.description or problem.model}", flush=True)
    objective = problem.planner_options.get("objective", "energy")
    progress = _StartProgress(sys.stderr, objective if objective in TARGET_FREE_OBJECTIVES else None) if live else None
    interrupted = False
    try:
        overrides: dict[str, Any] = {} if progress is None else {"progress": progress}
        if args.threads != 1:
            overrides["threads"] = args.threads
        if args.search is not None:
            overrides["search"] = args.search
        gait = solve_problem(problem, throw=False, **overrides)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        if progress is not None:
            progress.close(interrupted=interrupted)
    written = []  # files first: a closed stdout must not lose them
    if args.json:
        gait.save(args.json)
        written.append(args.json)
    written += _write_figures(gait, args.plot, args.animate)
    print(gait.summary())
    if problem.prescribed is None:
        print(_start_line(gait, problem.planner_options.get("start")))
    for path in written:
        print(f"  wrote {path}")
    if gait.status is Status.PRESCRIBED:
        if not gait.verification.passed:
            print(f"gaitopt: {gait.failure()}", file=sys.stderr)
            return 1
        return 0
    if not gait.succeeded:
        print(f"gaitopt: planning failed: {gait.failure()}", file=sys.stderr)
        return 1
    return 0


def _start_line(gait: Gait, start: Any) -> str:
    """The summary line naming the start shape ``s0 = s(0) = s(T)``: the one asked for (``start``,
    the problem's; None: :func:`gaitopt.problem.default_start`), or for ``"free"`` the one the optimiser chose.

    A fixed start is printed as asked, not read off the gait: a failed plan's iterate need not keep it.
    For the efficiency it adds why the free start may answer better (see :mod:`gaitopt.problem`).
    """
    sw = gait.swimmer
    if start is None:
        start = default_start(gait.objective)
    if isinstance(start, str) and start == "reference":
        start = sw.reference_shape
    # from a fixed start, more strokes share the transit from it: the efficiency has no maximiser in general
    why = "; from a fixed start the efficiency can grow with repeated strokes (no maximiser in general)" if gait.objective == "efficiency" else ""

    def named(shape: Any) -> str:
        return ", ".join(f"{n}={v:.6g}" for n, v in zip(sw.shape_names, np.asarray(shape, float)))

    if isinstance(start, str) and start == "free":
        return f"  start shape   free (optimised: {named(gait.start_shape)})"
    if start is None or np.allclose(np.asarray(start, float), sw.reference_shape, rtol=0.0, atol=1e-9):
        return f'  start shape   reference shape s* ({named(sw.reference_shape)}); [gait] start = "free" lets the optimiser choose it{why}'
    return f"  start shape   given ({named(start)}){why}"


class _StartProgress:
    """IPOPT progress of ``gaitopt plan``, one line per start (IPOPT restarts its count at each).

    On a terminal the line of the running start is redrawn in place (carriage return) at
    every iteration; into a pipe or a file (like tqdm, by ``isatty``) only the finished
    line of each start is written, so a log gets one short line per start. ``maximised``: the
    objective's name, for the displacement and efficiency, whose value is printed with its own
    sign (IPOPT minimises minus it).
    """

    def __init__(self, stream: TextIO, maximised: str | None = None) -> None:
        self.stream = stream
        self.name, self.sign = (maximised, -1.0) if maximised else ("objective", 1.0)
        self.live = bool(getattr(stream, "isatty", lambda: False)())
        self.started = 0
        self.last: tuple[int, float, float] | None = None
        self.width = 0

    def __call__(self, iteration: int, objective: float, violation: float) -> None:
        if iteration == 0 and self.last is not None:
            self._finish(*self.last)
        self.last = (iteration, objective, violation)
        if self.live:
            self._write(f"  start {self.started + 1}: IPOPT iteration {iteration:4d}  {self.name} {self.sign * objective:.6e}  "
                        f"infeasibility {violation:.2e}", end="")

    def _write(self, line: str, end: str) -> None:
        if self.live:
            line, self.width = "\r" + line.ljust(self.width), len(line)
        print(line, end=end, file=self.stream, flush=True)

    def _finish(self, iteration: int, objective: float, violation: float, interrupted: bool = False) -> None:
        what = f"interrupted after {iteration} IPOPT iterations" if interrupted else f"{iteration} IPOPT iterations"
        self._write(f"  start {self.started + 1}: {what}, {self.name} {self.sign * objective:.6e}, infeasibility {violation:.2e}", end="\n")
        self.started, self.last, self.width = self.started + 1, None, 0

    def close(self, interrupted: bool = False) -> None:
        """End the line of the last start (``interrupted``: Ctrl-C stopped it before it finished)."""
        if self.last is not None:
            self._finish(*self.last, interrupted=interrupted)


def _recheck_tolerances(gait: Gait, rtol: float | None = None, atol: float | None = None, tolerance: float | None = None) -> dict[str, float]:
    """The RFT re-verification's tolerances of a loaded gait: those given, else its record's.

    By default the integrator tolerances the gait was verified with when it was made (its
    record), so a prescribed gait simulated with tighter ones is integrated as it was; the
    accepted errors are the record's only where they are stricter than the defaults (an
    edited or loosely verified file does not loosen the check).
    """
    saved = gait.verification
    return {
        "rtol": rtol if rtol is not None else saved.rtol if saved is not None else DEFAULT_RTOL,
        "atol": atol if atol is not None else saved.atol if saved is not None else DEFAULT_ATOL,
        "tolerance": tolerance if tolerance is not None else min(saved.tolerance, DEFAULT_TOLERANCE) if saved is not None else DEFAULT_TOLERANCE,
        "energy_tolerance": min(saved.energy_tolerance, DEFAULT_ENERGY_TOLERANCE) if saved is not None else DEFAULT_ENERGY_TOLERANCE,
    }


def _cmd_verify(args: argparse.Namespace) -> int:
    radius = None if args.radius is None else parse_number(args.radius, name="--radius")
    if (args.flow == "stokes") != (radius is not None):  # verify() would name its keywords, not these flags
        raise InputError("--flow stokes needs --radius R (the filament radius, in model length units)" if radius is None
                         else "--radius applies only to --flow stokes")
    gait = Gait.load(args.gait)
    chosen: dict[str, float] = {}
    if args.flow == "stokes":  # the Stokes comparison has its own discretisation and no pass/fail tolerance
        given = [f"--{k}" for k in ("rtol", "atol", "tolerance") if getattr(args, k) is not None]
        if given:
            raise InputError(f"{', '.join(given)} applies only to --flow rft (the Stokes comparison reports its own discretisation errors)")
    else:
        chosen = _recheck_tolerances(gait, args.rtol, args.atol, args.tolerance)
    v = verify(gait, flow=args.flow, radius=radius, **chosen)
    print(f"{gait.title()}, {gait.cycles} cycle(s)")
    if isinstance(v, FlowComparison):
        print(v.summary())
        return 0
    print(f"  pose error       {v.pose_error_norm:.3e}  (dx, dy, dtheta) = ({', '.join(f'{c:.2e}' for c in v.pose_error)})")
    closure, value = gait.closure(v, digits=3)
    print(f"  {closure:<16} {value}")
    print(f"  energy           {v.energy:.8g} (stored {gait.energy:.8g}, relative difference {v.energy_error:.1e})")
    print(f"  collocation      {v.collocation_error:.3e} (integrated vs. collocation cycle displacement)")
    if v.bounds_note():
        print(f"  bounds           {v.bounds_note()}")
    print(f"  integrator       {v.integrator}")
    print(f"  {'PASSED' if v.passed else 'FAILED'} at tolerance {v.tolerance:g} (energy: relative {v.energy_tolerance:g})")
    return 0 if v.passed else 1


def _cmd_experiments(args: argparse.Namespace) -> int:
    from . import experiments

    if args.out is not None:  # a directory, checked before the experiments run
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise InputError(f"--out {args.out!r} is a file; give a directory (it is created if missing)")
        existing = out if out.is_dir() else next((parent for parent in out.parents if parent.exists()), Path("."))
        if not existing.is_dir():
            raise InputError(f"--out {args.out!r}: {str(existing)!r} is a file, so no directory can be made under it")
        if not os.access(existing, os.W_OK):
            raise InputError(f"--out {args.out!r}: the directory {str(existing)!r} is not writable")
    exps = experiments.run_all()
    print(experiments.brief(exps))
    paths = experiments.write_all(args.out, exps)  # args.out None: a new folder
    for path in paths:
        print(f"wrote {path}")
    print(f"{len(paths)} files in {paths[-1].parent.resolve()}")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweeps import load_sweep, sweep

    spec = load_sweep(args.file)
    check_outputs([("--out", args.out, None)], inputs=[args.file])
    if args.workers is not None:
        check_integer("--workers", args.workers, 1)
    executor = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise GaitoptError('--scheduler needs dask.distributed: python -m pip install "gaitopt[distributed]"') from None
        try:
            executor = Client(args.scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as exc:
            raise GaitoptError(f"--scheduler {args.scheduler!r}: cannot connect ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'no answer'})") from None
    result = sweep(spec, out=args.out, executor=executor, workers=args.workers, resume=not args.restart,
                   progress=not args.quiet and sys.stderr.isatty())  # a bar on a terminal only
    print(f"{result.n_tasks} tasks: {len(result.rows)} run now, {result.skipped} already in {result.path}, "
          f"{result.failed} failed; {result.elapsed:.1f} s")
    return 0


def _cmd_atlas(args: argparse.Namespace) -> int:
    from . import atlas

    check_outputs([("--plot", args.plot, _figure_types())], inputs=[args.results])
    path = atlas.save(args.results, args.plot)
    print(f"wrote {path}")
    return 0


def _cmd_shape_space(args: argparse.Namespace) -> int:
    from .plot_shape import shape_figure
    from .shapespace import MIN_GRID, ShapeFigure, check_grid, is_closed, shape_space

    check_outputs([("--plot", args.plot, _figure_types())], inputs=[args.gait] if args.gait else [])
    check_integer("--dpi", args.dpi, 1, MAX_DPI)
    try:
        check_grid(args.grid)
    except InputError:
        raise InputError(f"--grid must be an integer in {MIN_GRID}..{MAX_SHAPE_GRID} (points per axis), got {args.grid}") from None
    if args.figure == ShapeFigure.TRAJECTORY.value and not args.gait:  # before the grid is computed
        raise InputError("--figure trajectory draws a gait: give --gait GAIT.json")
    gait = None
    if args.gait:
        from .gait import Gait

        gait = Gait.load(args.gait)
        if gait.swimmer.name != args.model:
            raise GaitoptError(f"--gait {args.gait!r} is a gait of model {gait.swimmer.name!r}, not {args.model!r}")
        if args.param:
            raise GaitoptError("--param cannot be combined with --gait (the gait file fixes the model's parameters)")
        sw = gait.swimmer
    else:
        sw = _model_from_args(args)
    space = shape_space(sw, grid=args.grid, frame=args.frame, fixed=_key_values(args.fixed, "--fixed"))
    print(f"shape space of {sw.name}: ({', '.join(space.variables)}) on a {args.grid} x {args.grid} grid, "
          f"{space.frame} frame{''.join(f', {k} = {v:g}' for k, v in space.fixed.items())}")
    for k, d in enumerate(("x", "y", "theta")):
        print(f"  max |A_{d}| {np.abs(space.connection[:, :, k]).max():.4g}   max |CCF_{d}| {np.abs(space.ccf[..., k]).max():.4g}")
    if gait is not None and not is_closed(gait):
        print("  gait: a free stroke that does not return to its start shape (no CCF estimate: it is for closed loops)")
    elif gait is not None:
        est = space.estimate(gait)
        print(f"  gait loop: CCF estimate ({', '.join(f'{c:+.4g}' for c in rounding_noise_to_zero(est.estimate))}), "
              f"true ({', '.join(f'{c:+.4g}' for c in rounding_noise_to_zero(est.true))}), relative error {est.relative_error:.2g}"
              + (f" (projection, up to {est.off_slice:.2g} off the slice)" if est.off_slice else ""))
    shape_figure(space, args.figure, gait).savefig(args.plot, dpi=args.dpi)
    print(f"  wrote {args.plot}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gaitopt",
        description="Optimal, verified gaits for slender microswimmers.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"gaitopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    raw = argparse.RawDescriptionHelpFormatter

    p = sub.add_parser("models", help="list the models with their shapes, bounds and reference shapes", epilog=EPILOG_MODELS, formatter_class=raw)
    p.set_defaults(func=_cmd_models)

    for name, func, epilog, helptext, default_depth, min_depth in (
        ("brackets", _cmd_brackets, EPILOG_BRACKETS, "print the Lie bracket table of a model", 3, 1),
        ("check", _cmd_check, EPILOG_CHECK, "controllability report of a model (exit 1 if not gait controllable)", 4, 2),
    ):
        p = sub.add_parser(name, help=helptext, epilog=epilog, formatter_class=raw)
        p.add_argument("model", choices=models.available(), help="model name")
        p.add_argument("--at", nargs="+", metavar="VALUE", help="shape (numbers or expressions like pi/4); default the reference shape")
        p.add_argument("--depth", type=int, default=default_depth, help=f"deepest brackets, {min_depth}..{lie.MAX_DEPTH} (default {default_depth})")
        p.add_argument("--param", action="append", metavar="KEY=VALUE", help="model parameter, e.g. drag_ratio=1.5, c_perp=1.5 or link_lengths=1,2,1 (repeatable)")
        p.set_defaults(func=func)

    p = sub.add_parser("plan", help="plan a gait from a problem file", epilog=EPILOG_PLAN, formatter_class=raw)
    p.add_argument("file", help="problem file (TOML), e.g. problems/stretching_forward.toml")
    p.add_argument("--plot", metavar="PNG", help="write a summary figure")
    p.add_argument("--animate", metavar="GIF", help="write an animation (.gif, or .mp4 with ffmpeg)")
    p.add_argument("--json", metavar="OUT", help="save the gait as JSON (for gaitopt verify)")
    p.add_argument("--quiet", action="store_true", help="no live IPOPT progress line")
    p.add_argument("--threads", type=int, default=1, metavar="N",
                   help="run up to N of the search's IPOPT starts at once (default 1; N > 1 shows no progress line)")
    p.add_argument("--search", choices=[s.value for s in Search],
                   help="the global search, instead of the file's (default: its [discretisation] search, else screen); "
                        "growth is for objective = \"efficiency\" with a direction")
    p.set_defaults(func=_cmd_plan)

    p = sub.add_parser("show", help="draw a saved gait: its summary figure and/or an animation", epilog=EPILOG_SHOW, formatter_class=raw)
    p.add_argument("gait", help="gait JSON written by gaitopt plan --json or Gait.save")
    p.add_argument("--plot", metavar="PNG", help="write the summary figure (as gaitopt plan --plot)")
    p.add_argument("--animate", metavar="GIF", help="write an animation (.gif, or .mp4 with ffmpeg)")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser("verify", help="re-integrate a saved gait and report its errors", epilog=EPILOG_VERIFY, formatter_class=raw)
    p.add_argument("gait", help="gait JSON written by gaitopt plan --json or Gait.save")
    p.add_argument("--tolerance", type=float,
                   help=f"largest accepted error (default {DEFAULT_TOLERANCE:g}, or the gait file's own where stricter)")
    p.add_argument("--rtol", type=float, help=f"relative tolerance of the CVODES integration (default: the gait file's own, else {DEFAULT_RTOL:g})")
    p.add_argument("--atol", type=float, help=f"absolute tolerance of the CVODES integration (default: the gait file's own, else {DEFAULT_ATOL:g})")
    p.add_argument("--flow", choices=[f.value for f in Flow], default=Flow.RFT.value,
                   help="rft: re-integrate the planner's model (default); stokes: re-simulate in 3-D Stokes flow and compare")
    p.add_argument("--radius", metavar="R", help="filament radius for --flow stokes (model length units)")
    p.set_defaults(func=_cmd_verify)

    p = sub.add_parser("experiments", help="run the paper's Section 5 experiments and write their figures", epilog=EPILOG_EXPERIMENTS, formatter_class=raw)
    p.add_argument("--out", metavar="DIR", help="output folder, created if missing (default: a new gaitopt-experiments-XXXXXXXX folder here)")
    p.set_defaults(func=_cmd_experiments)

    p = sub.add_parser("sweep", help="plan gaits over a grid of targets and parameters", epilog=EPILOG_SWEEP, formatter_class=raw)
    p.add_argument("file", help="sweep file (TOML), e.g. problems/sweeps/stretching_atlas.toml")
    p.add_argument("--out", required=True, metavar="RESULTS", help="results file (JSON Lines), appended to")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all cores; 1 = serial)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler address")
    p.add_argument("--restart", action="store_true", help="discard RESULTS and run every task")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("atlas", help="heat maps of a sweep's energy per unit distance", epilog=EPILOG_ATLAS, formatter_class=raw)
    p.add_argument("results", help="results file written by gaitopt sweep")
    p.add_argument("--plot", required=True, metavar="PNG", help="output figure")
    p.set_defaults(func=_cmd_atlas)

    from .shapespace import ShapeFigure

    p = sub.add_parser("shape-space", help="connection, constraint curvature (CCF) or metric over a 2-D shape space",
                       epilog=EPILOG_SHAPE, formatter_class=raw)
    p.add_argument("model", choices=models.available(), help="model name")
    p.add_argument("--plot", required=True, metavar="PNG", help="output figure")
    p.add_argument("--figure", choices=[f.value for f in ShapeFigure], default=ShapeFigure.CCF.value,
                   help="which figure (default ccf)")
    p.add_argument("--frame", default="model", help="body frame: model, minimum_perturbation or linkK (default model)")
    p.add_argument("--fixed", action="append", metavar="NAME=VALUE", help="fix a shape variable (models with more than 2; repeatable)")
    p.add_argument("--gait", metavar="GAIT.json", help="draw this gait's loop and compare its CCF estimate with its displacement")
    p.add_argument("--grid", type=int, default=31, help="grid points per axis (default 31)")
    p.add_argument("--dpi", type=int, default=120, help="resolution of the figure (default 120)")
    p.add_argument("--param", action="append", metavar="KEY=VALUE", help="model parameter, e.g. c_perp=1.5 or link_lengths=1,2,1 (repeatable)")
    p.set_defaults(func=_cmd_shape_space)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gaitopt`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    interrupt.install()  # SIGINT sets a flag too, so that an interrupt CasADi converted is still one
    try:
        with interrupt.sticky(), interrupt.quiet_interrupt_warnings():  # or swallowed
            try:
                return int(args.func(args))
            except Exception:
                if interrupt.interrupted():  # Ctrl-C inside a CasADi function outside a solve: a RuntimeError
                    raise KeyboardInterrupt from None
                raise
    except KeyboardInterrupt:  # Ctrl-C: the work stopped, nothing false was recorded
        print("gaitopt: interrupted", file=sys.stderr)
        return 130
    except UncontrollableError as exc:
        print(f"gaitopt: cannot plan: {exc}", file=sys.stderr)
        return 1
    except PlanningError as exc:
        print(f"gaitopt: planning failed: {exc}", file=sys.stderr)
        return 1
    except GaitoptError as exc:
        print(f"gaitopt: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `gaitopt brackets nlink | head`: the reader left; say nothing more
        _silence_stdout()
        return 1


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that flushing it at exit raises nothing (Python's advice)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    finally:
        os.close(devnull)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
