"""IPOPT options: the whitelist a problem file may set, and the check of any options given.

A problem or sweep file is data, so its ``[solver]`` table may set only the options in
:data:`FILE_OPTIONS`: numbers with checked ranges and strings from fixed sets. Nothing
that names a file or a library (``output_file``, ``option_file_name``, ``hsllib``, ...)
is accepted. The Python API (``Planner(solver_options=...)``) may pass any IPOPT option;
what such an option does (writing a file, loading a library) is the caller's
responsibility. Options of either kind are checked by :func:`check_solver_options`
before any NLP is built: a whitelisted option against its range, any other one by
IPOPT itself on a one-variable problem, and the linear solver by solving that problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from ._capture import captured
from .errors import InputError

# linear solvers a CasADi wheel ships; the HSL ones (ma27, ma57, ma77, ma86, ma97) and
# pardiso need a separately installed library
SHIPPED_LINEAR_SOLVERS = ("mumps",)


@dataclass(frozen=True)
class _Option:
    """One whitelisted option: an integer or real number in ``[lo, hi]``, or one of ``choices``."""

    kind: str  # "int" | "real" | "choice"
    lo: float = -math.inf
    hi: float = math.inf
    choices: tuple[str, ...] = ()
    open_lo: bool = False  # lo itself excluded

    def describe(self) -> str:
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        what = "an integer" if self.kind == "int" else "a number"
        return f"{what} in {'(' if self.open_lo else '['}{self.lo:g}, {self.hi:g}]"


_TOL = _Option("real", 0.0, 1e20, open_lo=True)
FILE_OPTIONS: Mapping[str, _Option] = {
    "max_iter": _Option("int", 0, 100_000),
    "max_cpu_time": _Option("real", 0.0, 1e6, open_lo=True),
    "max_wall_time": _Option("real", 0.0, 1e6, open_lo=True),
    "tol": _TOL,
    "acceptable_tol": _TOL,
    "constr_viol_tol": _TOL,
    "acceptable_constr_viol_tol": _TOL,
    "dual_inf_tol": _TOL,
    "acceptable_dual_inf_tol": _TOL,
    "compl_inf_tol": _TOL,
    "acceptable_compl_inf_tol": _TOL,
    "acceptable_obj_change_tol": _Option("real", 0.0, 1e20),
    "acceptable_iter": _Option("int", 0, 100_000),
    "mu_strategy": _Option("choice", choices=("monotone", "adaptive")),
    "mu_oracle": _Option("choice", choices=("probing", "loqo", "quality-function")),
    "mu_init": _Option("real", 0.0, 1e3, open_lo=True),
    "bound_push": _Option("real", 0.0, 0.5, open_lo=True),
    "bound_frac": _Option("real", 0.0, 0.5, open_lo=True),
    "obj_scaling_factor": _Option("real", 1e-20, 1e20),
    "nlp_scaling_method": _Option("choice", choices=("none", "gradient-based")),
    "hessian_approximation": _Option("choice", choices=("exact", "limited-memory")),
    "limited_memory_max_history": _Option("int", 0, 1000),
    "max_soc": _Option("int", 0, 1000),
    "expect_infeasible_problem": _Option("choice", choices=("yes", "no")),
    "fixed_variable_treatment": _Option("choice", choices=("make_parameter", "make_constraint", "relax_bounds")),
    "print_level": _Option("int", 0, 12),
    "linear_solver": _Option("choice", choices=SHIPPED_LINEAR_SOLVERS),
}


def _check_listed(name: str, value: Any, spec: _Option, where: str) -> Any:
    if spec.kind == "choice":
        if name == "linear_solver" and value not in spec.choices and isinstance(value, str):
            raise InputError(
                f"{where}.linear_solver = {value!r} is not shipped with gaitopt's CasADi (HSL and Pardiso solvers need "
                f"their own library); accepted: {', '.join(spec.choices)}"
            )
        if not isinstance(value, str) or value not in spec.choices:
            raise InputError(f"{where}.{name} must be {spec.describe()}, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{where}.{name} must be {spec.describe()}, got {value!r}")
    if spec.kind == "int" and not isinstance(value, int):
        raise InputError(f"{where}.{name} must be {spec.describe()}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < spec.lo or v > spec.hi or (spec.open_lo and v == spec.lo):
        raise InputError(f"{where}.{name} must be {spec.describe()}, got {value!r}")
    return int(value) if spec.kind == "int" else v


def check_solver_options(options: Any, *, from_file: bool = False, where: str = "solver_options") -> dict[str, Any]:
    """Validated copy of IPOPT options, checked before any NLP is built.

    Parameters
    ----------
    options
        A mapping of IPOPT option names to values, or ``None`` (no options).
    from_file
        The options come from a problem or sweep file: only :data:`FILE_OPTIONS` are
        accepted. Otherwise (the Python API) any IPOPT option is accepted and checked by
        IPOPT itself; what it does is the caller's responsibility.
    where
        How messages name the options (``"solver"`` for a file's ``[solver]`` table).

    Raises
    ------
    InputError
        An option that is not accepted, of the wrong type or out of range, or a linear
        solver that is not available; the message names the option and what is accepted.
    """
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InputError(f"{where} must be a mapping of IPOPT options, got {options!r}")
    out: dict[str, Any] = {}
    others: dict[str, Any] = {}
    for name, value in options.items():
        if not isinstance(name, str):
            raise InputError(f"{where}: option names are strings, got {name!r}")
        if name in FILE_OPTIONS and (from_file or name != "linear_solver"):
            out[name] = _check_listed(name, value, FILE_OPTIONS[name], where)
        elif from_file:
            raise InputError(
                f"{where}.{name} is not an option a problem file may set (problem files accept only numeric and "
                f"choice options, nothing naming a file or library); accepted: {', '.join(FILE_OPTIONS)}"
            )
        elif isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise InputError(f"{where}.{name} must be a number or a string, got {value!r}")
        else:
            others[name] = value
    if others:
        _probe(others, where)
    solver = others.get("linear_solver")
    if solver is not None and solver not in SHIPPED_LINEAR_SOLVERS:
        _probe_linear_solver(others, where)
    return {**out, **others}


def _quiet_ipopt(fn: Any) -> tuple[Any, RuntimeError | None, str]:
    """``fn()`` with IPOPT's printing captured (CasADi routes it to Python's ``sys.stdout``).

    Returns its result (``None`` if it raised), the RuntimeError it raised, and the text printed.
    """
    result, error = None, None
    with captured() as buffer:
        try:
            result = fn()
        except RuntimeError as exc:
            error = exc
    return result, error, buffer.getvalue()


def _tiny_solver(options: Mapping[str, Any]) -> Any:
    import casadi as ca

    x = ca.SX.sym("x")
    opts = {"print_level": 0, "sb": "yes", **options}
    return ca.nlpsol("probe", "ipopt", {"x": x, "f": (x - 1) ** 2}, {"ipopt": opts, "print_time": False, "error_on_fail": False})


def _probe(options: Mapping[str, Any], where: str) -> None:
    """Let IPOPT check options it knows (name, type, range) on a one-variable problem."""
    for name, value in options.items():
        _, exc, printed = _quiet_ipopt(lambda: _tiny_solver({name: value}))
        if exc is not None:
            text = str(exc)
            if "No such IPOPT option" in text:
                raise InputError(f"{where}.{name}: no such IPOPT option") from None
            detail = next((ln.strip() for ln in printed.splitlines() if "<" in ln), "")
            kind = "wrong type" if "type mismatch" in text else "not a valid setting"
            raise InputError(f"{where}.{name} = {value!r}: {kind} for IPOPT{': ' + detail if detail else ''}") from None


_LINEAR_SOLVERS_OK: dict[str, bool] = {}


def _probe_linear_solver(options: Mapping[str, Any], where: str) -> None:
    """Solve the one-variable problem with the chosen linear solver (and e.g. its ``hsllib``)."""
    solver = options["linear_solver"]
    key = repr(sorted(options.items()))
    if key not in _LINEAR_SOLVERS_OK:
        def run() -> bool:
            s = _tiny_solver(options)
            s(x0=0)
            return s.stats().get("return_status") == "Solve_Succeeded"

        _LINEAR_SOLVERS_OK[key] = bool(_quiet_ipopt(run)[0])
    if not _LINEAR_SOLVERS_OK[key]:
        raise InputError(
            f"{where}.linear_solver = {solver!r} cannot be loaded (HSL and Pardiso solvers need their own library, "
            f"see IPOPT's hsllib option); shipped: {', '.join(SHIPPED_LINEAR_SOLVERS)}"
        )
