"""Speed of numeric model and bracket evaluations after the first (symbolic) build.

Targets: one connection(s) of a two-link model well under 1 ms (issue: models);
all brackets up to depth 3 at one shape under 5 ms (issue: Lie brackets).

Run:  python benchmarks/model_speed.py
"""

from __future__ import annotations

import time

import numpy as np

from gaitopt import brackets, lie, models


def per_call(f, repeat: int = 2000) -> float:
    f()
    t = time.perf_counter()
    for _ in range(repeat):
        f()
    return (time.perf_counter() - t) / repeat


def main() -> None:
    print(f"{'model':<12s} {'build [ms]':>10s} {'connection(s) [us]':>19s} {'metric(s) [us]':>15s} "
          f"{'brackets d<=3 [us]':>19s} {'(raw Function) [us]':>20s} {'target ratio':>12s}")
    for name in ("stretching", "sliding", "growing", "telescopic", "purcell"):
        t = time.perf_counter()
        sw = models.create(name)
        build = time.perf_counter() - t
        s = np.array(sw.reference_shape)
        conn = per_call(lambda: sw.connection(s))
        met = per_call(lambda: sw.metric(s))
        br = per_call(lambda: brackets(sw, s, depth=3), 500)
        F = lie.bracket_function(sw, lie.hall_basis(sw.n_shape, 3))
        raw = per_call(lambda: F(s), 2000)
        print(f"{name:<12s} {build * 1e3:10.1f} {conn * 1e6:19.1f} {met * 1e6:15.1f} {br * 1e6:19.1f} {raw * 1e6:20.1f} "
              f"{'%.0fx / %.0fx' % (1e-3 / conn, 5e-3 / br):>12s}")
    print("\ntarget ratio = (1 ms / connection time) / (5 ms / bracket-table time): > 1 meets the target")


if __name__ == "__main__":
    main()
