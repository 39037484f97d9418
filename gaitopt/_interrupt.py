"""Ctrl-C that stops a solve: CasADi swallows ``KeyboardInterrupt`` inside IPOPT and CVODES.

When SIGINT arrives while IPOPT (or CVODES) runs, CasADi turns the ``KeyboardInterrupt``
raised by Python's handler into a failed solve ("NonIpopt_Exception_Thrown") and carries
on: a planner would try its next start and report a false "not converged". :func:`call`
runs a CasADi function so that an interrupt during it is raised again afterwards, as a
``KeyboardInterrupt``: the work stops, and nothing is recorded for the interrupted solve.

It works by replacing Python's default SIGINT handler (in the main thread only, and only
if it is still the default) with one that behaves the same and also sets a flag.

CasADi also swallows a ``KeyboardInterrupt`` raised while it converts a NumPy argument
(SWIG's ``DM_from_array``), and then carries on as if nothing had happened. Within
:func:`sticky` (a CLI command, which ends on any Ctrl-C) the next :func:`call` raises it:
measured, ``gaitopt sweep`` interrupted within 0.15 s of writing a chunk finished with exit
code 0 in 1 of 40 tries (one swallowed after the command's last solve lets it finish, its
results complete). Elsewhere each :func:`call` starts afresh, so that an interrupt
already raised in a notebook is not raised again by its next plan.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Any, Callable, Iterator

_INTERRUPTED = threading.Event()
_STICKY = False  # within sticky(): a flag set before a call() is an interrupt still to raise


def _handler(signum: int, frame: Any) -> None:
    _INTERRUPTED.set()
    raise KeyboardInterrupt


def interrupted() -> bool:
    """Whether SIGINT arrived (the handler's flag, cleared when :func:`call` starts a solve).

    Outside :func:`call`, a CasADi function evaluated when Ctrl-C arrives turns the
    ``KeyboardInterrupt`` into a ``RuntimeError``; the CLI asks this to tell it apart.
    """
    return _INTERRUPTED.is_set()


def install() -> None:
    """Put the flag-setting SIGINT handler in place of Python's default one (main thread only)."""
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _handler)


@contextlib.contextmanager
def sticky() -> Iterator[None]:
    """Within the block (a CLI command), an interrupt that CasADi swallowed outside a solve is
    raised by the next :func:`call`; the flag is cleared on entry (an earlier, handled one)."""
    global _STICKY
    saved, _STICKY = _STICKY, True
    _INTERRUPTED.clear()
    try:
        yield
    finally:
        _STICKY = saved


def call(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``, raising ``KeyboardInterrupt`` afterwards if SIGINT arrived during it.

    Parameters
    ----------
    fn
        A CasADi function (an ``nlpsol`` or integrator), or any callable.
    args, kwargs
        Its arguments.

    Raises
    ------
    KeyboardInterrupt
        Ctrl-C (SIGINT) arrived while ``fn`` ran, even if CasADi swallowed it; within
        :func:`sticky`, also when it arrived before and CasADi swallowed it then (``fn``
        is not run).
    """
    install()
    if _STICKY and _INTERRUPTED.is_set():  # swallowed outside a solve (e.g. while CasADi converted an argument)
        _INTERRUPTED.clear()
        raise KeyboardInterrupt
    _INTERRUPTED.clear()
    try:
        out = fn(*args, **kwargs)
    except Exception:
        if _INTERRUPTED.is_set():  # e.g. CVODES failing because of the interrupt
            _INTERRUPTED.clear()
            raise KeyboardInterrupt from None
        raise
    if _INTERRUPTED.is_set():
        _INTERRUPTED.clear()
        raise KeyboardInterrupt
    return out


class _DropCasadiInterruptWarnings:
    """A stderr that drops CasADi's "KeyboardInterruptException" warning lines (written in pieces)."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream
        self._held: str | None = None

    def write(self, text: str) -> int:
        if self._held is None and not text.startswith("CasADi - "):
            return self._stream.write(text)
        self._held = (self._held or "") + text
        if "\n" in text:
            line, self._held = self._held, None
            if "KeyboardInterruptException" not in line:
                self._stream.write(line)
        return len(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def quiet_interrupt_warnings() -> Iterator[None]:
    """Within the block, CasADi's warning about a swallowed interrupt is not printed (the CLI says it once)."""
    saved = sys.stderr
    sys.stderr = _DropCasadiInterruptWarnings(saved)  # type: ignore[assignment]
    try:
        yield
    finally:
        sys.stderr = saved
