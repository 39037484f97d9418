"""Optimality evidence of a planned gait: what the global search found (issue 12).

IPOPT returns local minima. The planner's global search (:mod:`gaitopt._search`) solves
every candidate loop cheaply on a coarse mesh and refines the best few (for the efficiency
objective: every distinct forward loop on half the mesh, its distinct optima within 10% of the best on the full mesh; for the displacement, every loop within
an energy budget and its best-ranked loops under a rate bound alone); the evidence records how many distinct
local optima it met and their energies (or maximised values), so a user can see how
contested the answer was, and, where the symmetric counterparts of the target were
solved, whether they agreed.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any, Mapping


class Search(str, Enum):
    """The planner's global search (``Planner(search=...)``)."""

    SCREEN = "screen"  # every candidate loop on a coarse mesh, the best few refined (default); the efficiency, the displacement within max_energy: every loop on half the mesh, each distinct optimum within 10% of the best on the full mesh
    SYMMETRIC = "symmetric"  # the screen, plus the symmetric counterparts of the target, mapped back (as SCREEN without a target)
    NONE = "none"  # the ``starts`` best-ranked loops on the full mesh only
    GROWTH = "growth"  # the efficiency with a direction: SCREEN's search, then its best optimum grown (d >= 1.5 d*) and freed


STILL_SEARCH = "still gait"  # OptimalityEvidence.search of a target at the start pose: no search (the still gait is the global minimum)


def _flag(data: Mapping[str, Any], key: str) -> bool:
    """``data[key]`` (default False), which must be a boolean (``"false"`` is not)."""
    value = data.get(key, False)
    if not isinstance(value, bool):
        raise ValueError(f"{key} must be true or false, got {value!r}")
    return value


@dataclass(frozen=True)
class OptimalityEvidence:
    """What the global search found for one gait.

    Attributes
    ----------
    search
        The search that ran (:class:`Search` value), ``"warm start"``, or ``"still gait"`` for a
        target at the start pose (energy, effort), whose still gait is the global minimum.
    candidates
        Candidate loops tried (on the coarse mesh for the screen of a target; on half the mesh
        for the target-free objectives: every distinct forward loop for the efficiency, every
        loop for the displacement within ``max_energy``, the best-ranked ones under a rate
        bound alone).
    local_optima
        Distinct local optima found (values differing by more than 0.1%).
    energies
        Their energies (over all K cycles), cheapest first: the refined ones on the full mesh,
        then those of the coarse screen not refined (marked by ``coarse``). For a maximised
        objective (``quantity`` ``"displacement"`` or ``"efficiency"``), its values per cycle
        instead: the returned gait's first, then the other optima of the first mesh, largest
        first, then those of half the mesh that were not re-solved (marked by ``coarse``). These are the NLP's objective values: where the null effort is regularised, the
        efficiency's includes that term (:mod:`gaitopt.problem`), below ``Gait.efficiency()``.
    coarse
        How many of ``energies`` (the last ones) are coarse-mesh (for a maximised objective,
        half-mesh) values only.
    symmetric_agree
        Whether the symmetric counterparts of the target (mirror images, the inverse),
        solved by the same search and mapped back, reached the same energy within 0.1%;
        ``None`` where none were solved.
    counterparts
        Labels of the counterparts solved (e.g. ``"mirror"``, ``"reversal"``).
    straight
        Straight-stroke starts among the runs (an open free stroke's, :func:`gaitopt._guesses.open_strokes`).
    quantity
        What ``energies`` holds: ``"energy"`` (the objective of a target), or the maximised
        ``"displacement"`` or ``"efficiency"``.
    unverified
        For a maximised objective with ``search="growth"``: whether the second of ``energies``,
        the growth step's value on the first mesh, was verified on no mesh (it failed
        verification, or did not converge when refined, or could not be refined), so that the
        answer is the one of ``search="screen"``.
    """

    search: str
    candidates: int
    local_optima: int
    energies: tuple[float, ...]
    coarse: int = 0
    symmetric_agree: bool | None = None
    counterparts: tuple[str, ...] = ()
    quantity: str = "energy"
    straight: int = 0
    unverified: bool = False

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (see :meth:`from_dict`)."""
        return {
            "search": self.search,
            "candidates": self.candidates,
            "local_optima": self.local_optima,
            "energies": list(self.energies),
            "coarse": self.coarse,
            "symmetric_agree": self.symmetric_agree,
            "counterparts": list(self.counterparts),
            "quantity": self.quantity,
            "straight": self.straight,
            "unverified": self.unverified,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "OptimalityEvidence":
        """Rebuild from :meth:`to_dict` output.

        Parameters
        ----------
        data
            The dictionary written by :meth:`to_dict`.
        """
        return cls(
            search=str(data["search"]),
            candidates=int(data["candidates"]),
            local_optima=int(data["local_optima"]),
            energies=tuple(float(e) for e in data["energies"]),
            coarse=int(data.get("coarse", 0)),
            symmetric_agree=None if data.get("symmetric_agree") is None else bool(data["symmetric_agree"]),
            counterparts=tuple(str(c) for c in data.get("counterparts", ())),
            quantity=str(data.get("quantity", "energy")),
            straight=int(data.get("straight", 0)),
            unverified=_flag(data, "unverified"),
        )

    def summary(self) -> str:
        """One line for people, e.g. ``screen of 17 loops: 2 local minima (0.8487, 1.067); symmetric counterparts not solved``."""
        if self.search == STILL_SEARCH:
            return "no search: the target is the start pose, where standing still costs nothing (the global minimum)"
        if self.search == Search.NONE.value:
            head = f"no global search ({self.candidates} ranked loops)"
        else:
            head = f"{self.search} of {self.candidates or 'no'} loops"
        if self.straight:
            head += " and the straight stroke"
        energies = ", ".join(f"{e:.4g}" for e in self.energies[:4]) + (", ..." if len(self.energies) > 4 else "")
        listed = f" ({energies})" if self.energies else ""
        if self.quantity != "energy":  # a maximised objective: no target, so no counterparts
            line = f"{head}: {self.local_optima} local optim{'um' if self.local_optima == 1 else 'a'} of the {self.quantity}{listed}"
            if self.unverified and len(self.energies) > 1:
                line += f"; the growth step's {self.energies[1]:.4g} was verified on no mesh"
            if self.coarse:
                line += f"; the last {self.coarse} on half the mesh only"
            return line
        line = f"{head}: {self.local_optima} local minim{'um' if self.local_optima == 1 else 'a'}{listed}"
        if self.symmetric_agree is not None:
            line += f"; counterparts {', '.join(self.counterparts)} {'agree' if self.symmetric_agree else 'DISAGREE'}"
        else:
            line += "; symmetric counterparts not solved"
        return line
