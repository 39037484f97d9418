"""IPOPT iteration callbacks of the planner (``nlpsol``'s ``iteration_callback``).

:class:`Progress` reports every iteration (``progress=``); :class:`StopWhen` stops a run at
its next iteration once an event is set: the runs of a threaded search, which SIGINT does
not reach (:meth:`gaitopt.planner._Stage.run_all`).
"""

from __future__ import annotations

import threading
from typing import Any, Sequence

import casadi as ca
import numpy as np

from .options import ProgressCallback


class IterationCallback(ca.Callback):
    """An IPOPT iteration callback (``nlpsol``'s ``iteration_callback``): :meth:`eval` returns 1 to stop IPOPT."""

    def __init__(self, name: str, nx: int, ng: int, np_: int) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        self.construct(name, {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        size = {"f": 1, "x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng, "p": self.np_, "lam_p": self.np_}[name]
        return ca.Sparsity.dense(size, 1)


class Progress(IterationCallback):
    """Reports (iteration, objective, constraint violation) of every IPOPT iteration."""

    def __init__(self, nx: int, ng: int, np_: int, lbg: np.ndarray, ubg: np.ndarray, report: ProgressCallback) -> None:
        self.lbg, self.ubg, self.report = lbg, ubg, report
        self.iteration = 0
        super().__init__("progress", nx, ng, np_)

    def eval(self, arg: Sequence[Any]) -> list[Any]:
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        viol = float(np.max(np.maximum(self.lbg - g, 0) + np.maximum(g - self.ubg, 0), initial=0.0))
        self.report(self.iteration, float(arg[ca.nlpsol_out().index("f")]), viol)
        self.iteration += 1
        return [0]


class StopWhen(IterationCallback):
    """Stops IPOPT at its next iteration once ``event`` is set (a run in a thread, which SIGINT does not reach)."""

    def __init__(self, nx: int, ng: int, np_: int, event: threading.Event) -> None:
        self.event = event
        super().__init__("stop_when", nx, ng, np_)

    def eval(self, arg: Sequence[Any]) -> list[Any]:
        return [1 if self.event.is_set() else 0]


def print_progress(iteration: int, objective: float, violation: float) -> None:
    """Default progress reporter: one line per IPOPT iteration."""
    print(f"  iter {iteration:4d}  objective {objective:.6e}  infeasibility {violation:.2e}", flush=True)
