"""Capture what CasADi prints (IPOPT's and CVODES's messages) in the calling thread only.

CasADi writes its messages to Python's ``sys.stdout`` / ``sys.stderr`` from the thread
that called it. :func:`contextlib.redirect_stdout` swaps those streams for the whole
process: two threads capturing at once (two planners, a threaded dask sweep) would take
each other's text, and the one that leaves last would restore the other's buffer as the
process's stdout for good. :func:`captured` instead puts a router in front of the streams
while any thread captures; the router sends a capturing thread's text to that thread's
buffer and every other thread's text to the original stream.
"""

from __future__ import annotations

import io
import sys
import threading
from contextlib import contextmanager
from typing import Any, Iterator, TextIO

_local = threading.local()  # .buffers: this thread's capture buffers, innermost last
_lock = threading.Lock()
_active = 0  # captures open in all threads
_saved: dict[str, TextIO] = {}  # the streams the routers replaced


class _Router(io.TextIOBase):
    """A text stream that writes to the calling thread's innermost buffer, else to ``stream``."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def _target(self) -> TextIO:
        buffers = getattr(_local, "buffers", None)
        return buffers[-1] if buffers else self.stream

    def write(self, text: str) -> int:  # type: ignore[override]
        return self._target().write(text)

    def flush(self) -> None:
        self._target().flush()

    def __getattr__(self, name: str) -> Any:  # encoding, fileno, isatty, ... of the original stream
        return getattr(self.stream, name)


@contextmanager
def captured() -> Iterator[io.StringIO]:
    """Collect what this thread prints to stdout and stderr (CasADi's messages) in the yielded buffer.

    Other threads print as before. Captures nest; the streams are restored when the last
    one in any thread ends (unless someone else has replaced them meanwhile).
    """
    global _active
    buffer = io.StringIO()
    with _lock:
        if _active == 0:
            for name in ("stdout", "stderr"):
                _saved[name] = getattr(sys, name)
                setattr(sys, name, _Router(_saved[name]))
        _active += 1
    buffers = _local.__dict__.setdefault("buffers", [])
    buffers.append(buffer)
    try:
        yield buffer
    finally:
        buffers.pop()
        with _lock:
            _active -= 1
            if _active == 0:
                for name, stream in _saved.items():
                    if isinstance(getattr(sys, name), _Router):
                        setattr(sys, name, stream)
                _saved.clear()
