"""The ``gaitopt`` command line. It consumes the public API only."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

import numpy as np

from . import lie, models, paper
from .controllability import controllability
from .errors import GaitoptError
from .numbers import parse_number

EPILOG_MODELS = "example:\n  gaitopt models"
EPILOG_BRACKETS = (
    "examples:\n  gaitopt brackets stretching\n  gaitopt brackets sliding --depth 3\n"
    "  gaitopt brackets growing --at pi/3 1 1.2 --param c_perp=1.5"
)
EPILOG_CHECK = "examples:\n  gaitopt check scallop\n  gaitopt check purcell --at 0 0"


def _model_from_args(args: argparse.Namespace) -> models.Swimmer:
    params = {}
    for item in args.param or []:
        key, sep, value = item.partition("=")
        if not sep:
            raise GaitoptError(f"--param takes KEY=VALUE, got {item!r}")
        params[key.strip()] = parse_number(value, name=key.strip())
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
    print(f"brackets of {sw.name} at ({', '.join(f'{n}={v:.6g}' for n, v in zip(sw.shape_names, shape))}),"
          f" C_par={sw.c_par:g}, C_perp={sw.c_perp:g}; group part (vx, vy, omega), body frame, g = e")
    for word, value in lie.brackets(sw, shape, depth=args.depth).items():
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
    report = controllability(sw, at=_shape_from_args(sw, args.at), max_depth=args.depth)
    print(report)
    return 0 if report.gait_controllable else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gaitopt",
        description="Optimal, verified gaits for slender microswimmers.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    raw = argparse.RawDescriptionHelpFormatter

    p = sub.add_parser("models", help="list the models with their shapes, bounds and reference shapes", epilog=EPILOG_MODELS, formatter_class=raw)
    p.set_defaults(func=_cmd_models)

    for name, func, epilog, helptext, default_depth in (
        ("brackets", _cmd_brackets, EPILOG_BRACKETS, "print the Lie bracket table of a model", 3),
        ("check", _cmd_check, EPILOG_CHECK, "controllability report of a model (exit 1 if not gait controllable)", 4),
    ):
        p = sub.add_parser(name, help=helptext, epilog=epilog, formatter_class=raw)
        p.add_argument("model", choices=models.available(), help="model name")
        p.add_argument("--at", nargs="+", metavar="VALUE", help="shape (numbers or expressions like pi/4); default the reference shape")
        p.add_argument("--depth", type=int, default=default_depth, help=f"deepest brackets (default {default_depth})")
        p.add_argument("--param", action="append", metavar="KEY=VALUE", help="model parameter, e.g. c_perp=1.5 (repeatable)")
        p.set_defaults(func=func)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gaitopt`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except GaitoptError as exc:
        print(f"gaitopt: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
