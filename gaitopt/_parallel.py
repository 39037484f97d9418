"""Independent IPOPT runs at once in forked processes (Linux), for ``threads > 1``.

The IPOPT shipped with CasADi makes MUMPS factorisations take turns between the threads of
one process, and they are most of an iteration's time on the efficiency's compiled meshes
(function evaluations were 13% of it on stretching's 20 intervals): measured by hand, 8 of its
loops took 2.11 and 1.70 s one after the other and 1.97 and 1.78 s in two threads. A forked
child has its own copy of the built solvers (copy-on-write, nothing is rebuilt or pickled but
the starts' indices and the attempts), so the runs overlap whole: 11 of telescopic's loops on
20 intervals took 5.09 and 6.04 s one after the other and 2.74 and 2.95 s in two forked
processes, every run the same to the bit.

Forking is used where it is safe and cheap: on Linux, outside daemonic processes (which may not
have children, e.g. dask's workers); elsewhere the planner's runs overlap in threads
(:meth:`gaitopt.planner._Stage.run_all`). The children ignore SIGINT: Ctrl-C reaches the
parent, which stops them (SIGTERM) and raises ``KeyboardInterrupt``; a run that raises in a child
raises in the parent, and a child that dies is a ``BrokenProcessPool``.
"""

from __future__ import annotations

import itertools
import multiprocessing
import signal
import sys
import warnings
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Sequence

import numpy as np

# The jobs of the forked runs, by token: a child finds its run function here (inherited at the
# fork), so that no closure or solver is pickled; a token per call keeps concurrent calls apart.
_JOBS: dict[int, tuple[Callable[[str, np.ndarray], Any], Sequence[tuple[str, np.ndarray]]]] = {}
_TOKENS = itertools.count()


def can_fork() -> bool:
    """Whether :func:`forked_runs` may be used here: Linux, in a process allowed children (not daemonic)."""
    return sys.platform.startswith("linux") and not multiprocessing.current_process().daemon


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle


def _run_job(token: int, index: int) -> Any:
    run, starts = _JOBS[token]
    label, x0 = starts[index]
    return run(label, x0)


def forked_runs(run: Callable[[str, np.ndarray], Any], starts: Sequence[tuple[str, np.ndarray]], workers: int) -> list[Any]:
    """``[run(label, x0) for label, x0 in starts]``, computed by ``workers`` forked processes.

    Parameters
    ----------
    run
        One IPOPT run from a start, returning a picklable attempt; it runs in a child, so it
        must not rely on changing the parent's state.
    starts
        ``(label, x0)`` of each run.
    workers
        How many children (at most ``len(starts)`` are forked).

    Returns
    -------
    list
        The attempts, in the order of ``starts``.
    """
    token = next(_TOKENS)
    _JOBS[token] = (run, starts)
    pool = None
    try:
        with warnings.catch_warnings():  # Python >= 3.12 warns of fork in a process with threads; the children only run IPOPT
            warnings.filterwarnings("ignore", message=".*fork.*", category=DeprecationWarning)
            pool = ProcessPoolExecutor(min(workers, len(starts)), mp_context=multiprocessing.get_context("fork"), initializer=_ignore_sigint)
            futures = [pool.submit(_run_job, token, i) for i in range(len(starts))]  # the first submit forks every child
        return [f.result() for f in futures]
    except BaseException:  # Ctrl-C, a run that raised, a child that died: stop the others now
        if pool is not None:
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
        raise
    finally:
        del _JOBS[token]
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
