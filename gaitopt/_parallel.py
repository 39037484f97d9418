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
have children, e.g. dask's workers), and while no other thread of this process is in a gaitopt
solve (:func:`solving`): a child inherits every lock as it was at the fork, and IPOPT's lock
around MUMPS, held by a solve in another thread, would never be released in it. Elsewhere, or
then, the planner's runs overlap in threads (:meth:`gaitopt.planner._Stage.run_all`). The children ignore SIGINT: Ctrl-C reaches the
parent, which stops them (SIGTERM) and raises ``KeyboardInterrupt``; a run that raises in a child
raises in the parent, and a child that dies is a ``BrokenProcessPool``.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing
import signal
import sys
import threading
import warnings
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterator, Sequence

import numpy as np

# The jobs of the forked runs, by token: a child finds its run function here (inherited at the
# fork), so that no closure or solver is pickled; a token per call keeps concurrent calls apart.
_JOBS: dict[int, tuple[Callable[[str, np.ndarray], Any], Sequence[tuple[str, np.ndarray]]]] = {}
_TOKENS = itertools.count()
_SOLVES = 0  # gaitopt's IPOPT solves running in this process (solving); no fork starts while one runs
_FORK_LOCK = threading.Lock()  # held while children are forked, and to count the solves


@contextlib.contextmanager
def solving() -> Iterator[None]:
    """Mark one IPOPT solve of this process: while it runs, :func:`forked_runs` does not fork."""
    global _SOLVES
    with _FORK_LOCK:
        _SOLVES += 1
    try:
        yield
    finally:
        with _FORK_LOCK:
            _SOLVES -= 1


def can_fork() -> bool:
    """Whether :func:`forked_runs` may be used here: Linux, in a process allowed children (not daemonic)."""
    return sys.platform.startswith("linux") and not multiprocessing.current_process().daemon


def _child_init() -> None:
    """A forked child's start: Ctrl-C is the parent's to handle, and the fork lock, held by the
    parent's forking thread when it was copied, is a new one here."""
    global _FORK_LOCK, _SOLVES
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _FORK_LOCK, _SOLVES = threading.Lock(), 0


def _run_job(token: int, index: int) -> Any:
    run, starts = _JOBS[token]
    label, x0 = starts[index]
    return run(label, x0)


def forked_runs(run: Callable[[str, np.ndarray], Any], starts: Sequence[tuple[str, np.ndarray]], workers: int) -> list[Any] | None:
    """``[run(label, x0) for label, x0 in starts]``, computed by ``workers`` forked processes;
    ``None``, with nothing run, while another thread of this process is in a solve (:func:`solving`).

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
    list or None
        The attempts, in the order of ``starts``; ``None`` when it did not fork.
    """
    token = next(_TOKENS)
    _JOBS[token] = (run, starts)
    pool = None
    try:
        with _FORK_LOCK, warnings.catch_warnings():  # Python >= 3.12 warns of fork with threads: see solving
            if _SOLVES:
                return None
            warnings.filterwarnings("ignore", message=".*fork.*", category=DeprecationWarning)
            pool = ProcessPoolExecutor(min(workers, len(starts)), mp_context=multiprocessing.get_context("fork"), initializer=_child_init)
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
