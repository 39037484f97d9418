"""The brackets and determinants *printed* in the paper (Gidoni, Morandotti, Zoppello), as claims.

These are transcribed from equations 218, 218_slide, 218_grow and 218_telescopic so that
gaitopt can print them beside its own computed values. They are never used to build a
model: several of them disagree with the geometry (see ``docs/errata.md``).

Each entry maps the paper's label (``g4``, ...) to a word and a function
``(c_par, c_perp, L) -> (vx, vy, omega)``; ``determinant`` is the printed
``det(g_a | g_b | g_c)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import pi, sqrt
from typing import Any, Callable

import numpy as np

Printed = Callable[[float, float, float], tuple[float, float, float]]
R2 = sqrt(2.0)


@dataclass(frozen=True)
class PrintedBracket:
    label: str  # the paper's name, e.g. "g4"
    word: Any  # gaitopt word (shape names)
    equation: str
    value: Printed


@dataclass(frozen=True)
class PaperTheorem:
    model: str
    shape: Callable[[float], tuple[float, ...]]  # s* as a function of L
    brackets: tuple[PrintedBracket, ...]
    determinant: Callable[[float, float, float], float]
    equation: str


def _stretching() -> PaperTheorem:
    def g4(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            -((cp - cl) ** 2) / (2 * R2 * (cl + cp) ** 2),
            (16 * cl**3 - 8 * cl**2 * cp - 23 * cl * cp**2 - 2 * cp**3) / (2 * R2 * (cl + cp) * (cp + 4 * cl) ** 2),
            3 * (8 * cl**3 + 10 * cl**2 * cp + 9 * cl * cp**2 + cp**3) / (2 * L * (cl + cp) * (cp + 4 * cl) ** 2),
        )

    def g5(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        x, y, w = g4(cl, cp, L)
        return (x, -y, -w)

    def g6(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            0.0,
            -cl * (2 * cp + 3 * cl) / (2 * R2 * L * (cl + cp) * (cp + 4 * cl)),
            3 * cl * (cl - cp) / (2 * L**2 * (cl + cp) * (cp + 4 * cl)),
        )

    def det(cl: float, cp: float, L: float) -> float:
        return 3 * cl**3 * (cp - cl) ** 2 * (31 * cp + 4 * cl) / (4 * L**2 * (cp + cl) ** 3 * (cp + 4 * cl) ** 3)

    return PaperTheorem(
        "stretching",
        lambda L: (pi / 4, L, L),
        (
            PrintedBracket("g4", ("sigma", "gamma_plus"), "218", g4),
            PrintedBracket("g5", ("sigma", "gamma_minus"), "218", g5),
            PrintedBracket("g6", ("gamma_plus", "gamma_minus"), "218", g6),
        ),
        det,
        "218",
    )


def _sliding() -> PaperTheorem:
    def g3(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            0.0,
            R2 * (cp**3 + 19 * cp**2 * cl + 8 * cp * cl**2 - 16 * cl**3) / ((cl + cp) * (cp + 4 * cl) ** 2),
            -6 * cp * (cp**2 + 11 * cp * cl + 4 * cl**2) / (L * (cl + cp) * (cp + 4 * cl) ** 2),
        )

    def g4(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        num_y = 5 * cp**5 + 117 * cp**4 * cl - 466 * cp**3 * cl**2 - 1128 * cp**2 * cl**3 + 32 * cp * cl**4 + 384 * cl**5
        num_w = 24 * cl * (cp**4 + 65 * cp**3 * cl + 110 * cp**2 * cl**2 + 32 * cp * cl**3 - 32 * cl**4)
        return (
            0.0,
            num_y / (R2 * (cl + cp) ** 2 * (cp + 4 * cl) ** 3),
            num_w / (L * (cl + cp) ** 2 * (cp + 4 * cl) ** 3),
        )

    def g5(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        num = 2 * R2 * (cp - cl) * (3 * cp**3 + 23 * cp**2 * cl + 74 * cp * cl**2 + 72 * cl**3)
        return (num / (L * (cl + cp) ** 2 * (cp + 4 * cl) ** 2), 0.0, 0.0)

    def det(cl: float, cp: float, L: float) -> float:
        p = (
            12 * cl**5 * (cp - cl) ** 2 * (3 * cp**3 + 23 * cp**2 * cl + 74 * cp * cl**2 + 72 * cl**3)
            / (L**2 * (cl + cp) ** 5 * (cp + 4 * cl) ** 5)
        )
        k = cp / cl
        q = 5 * k**5 + 145 * k**4 + 458 * k**3 + 752 * k**2 + 160 * k - 256
        return p * q

    return PaperTheorem(
        "sliding",
        lambda L: (pi / 4, -L / 2),
        (
            PrintedBracket("g3", ("sigma", "a"), "218_slide", g3),
            PrintedBracket("g4", ("sigma", ("sigma", "a")), "218_slide", g4),
            PrintedBracket("g5", ("a", ("sigma", "a")), "218_slide", g5),
        ),
        det,
        "218_slide",
    )


def _growing() -> PaperTheorem:
    def g4(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            -cp / (2 * R2 * (cp + cl)),
            -(cp**2) / (R2 * (cl + cp) * (cp + 4 * cl)),
            3 * (cp**2 + 3 * cp * cl + 4 * cl**2) / (2 * L * (cl + cp) * (cp + 4 * cl)),
        )

    def g5(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        x, y, w = g4(cl, cp, L)
        return (x, -y, -w)

    def g6(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            cp * (3 * cp**2 + 15 * cp * cl + 20 * cl**2) / (2 * R2 * (cl + cp) ** 2 * (cp + 4 * cl)),
            0.0,
            -3 * (cp**2 + 3 * cp * cl + 4 * cl**2) / (2 * L**2 * (cl + cp) * (cp + 4 * cl)),
        )

    def det(cl: float, cp: float, L: float) -> float:
        return 3 * cp**3 * (cp**2 + 3 * cp * cl + 4 * cl**2) / (4 * L**2 * (cl + cp) ** 3 * (cp + 4 * cl) ** 2)

    return PaperTheorem(
        "growing",
        lambda L: (pi / 4, L, L),
        (
            PrintedBracket("g4", ("sigma", "b_plus"), "218_grow", g4),
            PrintedBracket("g5", ("sigma", "b_minus"), "218_grow", g5),
            PrintedBracket("g6", ("b_plus", ("sigma", "b_plus")), "218_grow", g6),
        ),
        det,
        "218_grow",
    )


def _telescopic() -> PaperTheorem:
    def g4(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            (cp - cl) ** 2 / (2 * R2 * (cp + cl) ** 2),
            (2 * cp**3 + 23 * cp**2 * cl + 8 * cp * cl**2 - 16 * cl**3) / (R2 * (cl + cp) * (cp + 4 * cl) ** 2),
            -3 * (cp**3 + 9 * cp**2 * cl + 10 * cp * cl**2 + 8 * cl**3) / (4 * L * (cl + cp) * (cp + 4 * cl) ** 2),
        )

    def g5(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            (cp - cl) ** 2 / (2 * R2 * (cp + cl) ** 2),
            (4 * cl - cp) * (2 * cp**2 + cp * cl - 4 * cl) / (R2 * (cl + cp) * (cp + 4 * cl) ** 2),
            -3 * (cp**3 + 5 * cp**2 * cl + 22 * cp * cl**2 + 24 * cl**3) / (4 * L * (cl + cp) * (cp + 4 * cl) ** 2),
        )

    def g6(cl: float, cp: float, L: float) -> tuple[float, float, float]:
        return (
            -(cl**2) / (R2 * L * (cl + cp) * (cp + 4 * cl)),
            -cl * (3 * cp + 2 * cl) / (2 * R2 * (cl + cp) ** 2 * (cp + 4 * cl)),
            3 * cl * (cp - cl) / (8 * L**2 * (cl + cp) * (cp + 4 * cl)),
        )

    def det(cl: float, cp: float, L: float) -> float:
        p = -3 * (cp - cl) / (16 * L * (cl + cp) ** 5 * (cp + 4 * cl) ** 3)
        k = cp / cl
        q = 5 * k**7 + 81 * k**6 - 149 * k**5 - 1149 * k**4 - 972 * k**3 + 1096 * k**2 + 832 * k - 384
        return p * q

    return PaperTheorem(
        "telescopic",
        lambda L: (pi / 4, -L, -L),
        (
            PrintedBracket("g4", ("sigma", "a_plus"), "218_telescopic", g4),
            PrintedBracket("g5", ("sigma", "a_minus"), "218_telescopic", g5),
            PrintedBracket("g6", ("a_plus", "a_minus"), "218_telescopic", g6),
        ),
        det,
        "218_telescopic",
    )


THEOREMS: dict[str, PaperTheorem] = {t.model: t for t in (_stretching(), _sliding(), _growing(), _telescopic())}


def printed_matrix(model: str, c_par: float = 1.0, c_perp: float = 2.0, L: float = 1.0) -> np.ndarray:
    """The printed bracket vectors of ``model`` as the columns of a 3 x 3 matrix."""
    th = THEOREMS[model]
    return np.column_stack([np.array(b.value(c_par, c_perp, L)) for b in th.brackets])
