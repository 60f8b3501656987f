#!/usr/bin/env python3
"""Reference values of the scaled exponential integral G(z) = e^z E1(z), principal
branch, by mpmath at 40 digits: the independent check of solver-core's `expint`.

Writes crates/solver-core/src/expint_reference.txt, one point a line:
`re(z) im(z) re(G) im(G)`. Run: python3 scripts/expint_reference.py
"""
import math
import pathlib

import mpmath

mpmath.mp.dps = 40

OUT = pathlib.Path(__file__).resolve().parent.parent / "crates/solver-core/src/expint_reference.txt"


def points():
    # Moduli from 1e-3 to 1e4 and arguments over the whole plane but the cut, with the
    # wedges next to the cut (arguments within 1e-3 and 0.05 of pi) that the series
    # and the continued fraction share.
    moduli = [1e-3, 0.05, 0.3, 1.0, 2.0, 4.9, 5.1, 8.0, 15.0, 25.0, 39.0, 41.0, 80.0, 300.0, 5e3]
    args = [0.0, 0.3, 0.8, 1.3, 1.5707963, 1.9, 2.3, 2.6, 2.9, 3.04, 3.0916, 3.1406]
    for r in moduli:
        for a in args:
            for s in (1, -1) if a else (1,):
                yield r * math.cos(s * a), r * math.sin(s * a)


def main():
    lines = []
    for x, y in points():
        z = mpmath.mpc(x, y)
        g = mpmath.exp(z) * mpmath.e1(z)
        lines.append(f"{x!r} {y!r} {mpmath.nstr(g.real, 20)} {mpmath.nstr(g.imag, 20)}")
    OUT.write_text("\n".join(lines) + "\n")
    print(f"{len(lines)} points written to {OUT}")


if __name__ == "__main__":
    main()
