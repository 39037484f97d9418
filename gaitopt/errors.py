"""Exceptions raised by gaitopt.

Every exception derives from :class:`GaitoptError` and from the built-in exception a
caller would naturally catch (``ValueError`` for bad input, ``RuntimeError`` for a
failed computation), so both ``except GaitoptError`` and ``except ValueError`` work.
"""

from __future__ import annotations

from typing import Any


class GaitoptError(Exception):
    """Base class of every gaitopt exception."""


class InputError(GaitoptError, ValueError):
    """An argument has the wrong type, size or value."""


class ShapeBoundsError(InputError):
    """A shape lies outside the model's box bounds."""


class UnknownNameError(InputError, KeyError):
    """A model, shape variable or option name is not known."""

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0]) if self.args else ""


class ModelError(GaitoptError, ValueError):
    """A swimmer definition is not physical or not supported (e.g. a curved segment)."""


class UncontrollableError(GaitoptError, RuntimeError):
    """The swimmer cannot generate every SE(2) direction with periodic gaits."""


class PlanningError(GaitoptError, RuntimeError):
    """IPOPT did not find a gait, or the gait failed its verification.

    ``gait`` is the failed :class:`~gaitopt.Gait` (its status and ``failure()`` say why),
    or None where planning stopped before there was one; ``throw=False`` returns it instead.
    """

    def __init__(self, message: str, gait: Any = None) -> None:
        """
        Parameters
        ----------
        message
            Why, with the numbers and what to try (``gait.failure()`` where there is a gait).
        gait
            The failed gait, or None.
        """
        super().__init__(message)
        self.gait = gait

    def __reduce__(self) -> tuple[Any, ...]:
        # Pickled without its gait (a Gait holds read-only mappings, which do not pickle): a
        # worker's error reaches a process pool's caller as this error, not as a TypeError.
        return (type(self), (str(self),))


class ProblemFileError(InputError):
    """A problem or sweep file is malformed."""


class ResultsFileError(InputError):
    """A sweep's results file is unreadable, malformed, or being written by another sweep."""


class CompilerError(GaitoptError, RuntimeError):
    """``compile=True`` was asked for, but no C compiler is available or compiling failed."""


__all__ = [
    "GaitoptError",
    "InputError",
    "ShapeBoundsError",
    "UnknownNameError",
    "ModelError",
    "UncontrollableError",
    "PlanningError",
    "ProblemFileError",
    "ResultsFileError",
    "CompilerError",
]
