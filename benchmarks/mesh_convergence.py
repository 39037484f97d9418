"""Convergence of the optimal energy with the mesh (issue: the gait planner).

Purcell's swimmer, a smooth bound-free gait (target (0.02, 0, 0), one cycle): the energy at
N = 5, 10, 20, 40 intervals (Legendre, d = 3) against N = 160, each solve seeded with the
N = 160 gait so that all meshes find the same local optimum. Prints the errors and the
observed order (the log-log slope).

Run:  python benchmarks/mesh_convergence.py
"""

from __future__ import annotations

import numpy as np

import gaitopt
from gaitopt import models


def main() -> None:
    sw = models.purcell()
    target = (0.02, 0.0, 0.0)
    for scheme in ("legendre", "radau"):
        ref = gaitopt.Planner(sw, intervals=160, starts=1, refine=0, scheme=scheme).solve(target)
        Ns = [5, 10, 20, 40]
        errs = []
        print(f"{scheme}, d = 3: reference energy (N = 160) {ref.energy:.12f}")
        print(f"  {'N':>4s} {'energy':>16s} {'|E - E_160|':>12s} {'verified pose error':>20s}")
        for N in Ns:
            g = gaitopt.Planner(sw, intervals=N, starts=1, refine=0, scheme=scheme, verify_tolerance=1.0).solve(target, initial_guess=ref)
            errs.append(abs(g.energy - ref.energy))
            print(f"  {N:4d} {g.energy:16.12f} {errs[-1]:12.3e} {g.verification.pose_error_norm:20.3e}")
        order = -np.polyfit(np.log(Ns), np.log(errs), 1)[0]
        print(f"  observed order of the energy: {order:.2f}\n")


if __name__ == "__main__":
    main()
