"""Print the paper's brackets (eqs. 218, 218_slide, 218_grow, 218_telescopic): computed vs printed.

Run:  python benchmarks/paper_brackets.py [--c-perp 2.0] [--length 1.0]
"""

from __future__ import annotations

import argparse

import numpy as np

from gaitopt import bracket, lie, models, paper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--c-par", type=float, default=1.0)
    ap.add_argument("--c-perp", type=float, default=2.0)
    ap.add_argument("--length", type=float, default=1.0)
    args = ap.parse_args()
    cl, cp, L = args.c_par, args.c_perp, args.length
    print(f"C_par = {cl:g}, C_perp = {cp:g}, L = {L:g}; group parts (vx, vy, omega), body frame, g = e\n")
    for name, th in paper.THEOREMS.items():
        extra = {"max_length": 2 * L} if name == "growing" else {}
        sw = models.create(name, c_par=cl, c_perp=cp, length=L, **extra)
        s = th.shape(L)
        print(f"{name} (eq. {th.equation}) at s* = ({', '.join(f'{v:.6g}' for v in s)})")
        cols = []
        for b in th.brackets:
            c = bracket(sw, b.word, s)
            p = np.array(b.value(cl, cp, L))
            cols.append(c)
            ok = "agrees" if np.allclose(c, p, atol=1e-9, rtol=1e-9) else "DISAGREES"
            label = lie.word_label(sw, lie.normalize_word(sw, b.word))
            print(f"  {b.label} = {label:<28s} computed ({', '.join(f'{x:+.7f}' for x in c)})")
            print(f"  {'':<33s} printed  ({', '.join(f'{x:+.7f}' for x in p)})  {ok}")
        dc = float(np.linalg.det(np.column_stack(cols)))
        dp = th.determinant(cl, cp, L)
        dpv = float(np.linalg.det(paper.printed_matrix(name, cl, cp, L)))
        ok = "agrees" if abs(dc - dp) <= 1e-9 * max(1.0, abs(dc)) else "DISAGREES"
        print(f"  det: computed {dc:.9g}; printed formula {dp:.9g} ({ok}); det of printed vectors {dpv:.9g}\n")


if __name__ == "__main__":
    main()
