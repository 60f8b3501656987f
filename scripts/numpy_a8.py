#!/usr/bin/env python3
"""The NumPy script an engineer would write for a driver's day, as a baseline for
cabsweep's day studies (docs/model.md sections 11-13).

For each chunk of configurations of a study's grid: assemble A(f) = K(1 + j eta)
+ j w C - w^2 M from the element table (structural loss factors; no Zener terms),
solve A(f) H = [b_drum b_tire] on 500 log-spaced points over 0.5-80 Hz with one
batched numpy.linalg.solve, form per operation the road transfer with the
wheelbase delay, weight the seat's vertical (Wk) and fore-aft (Wd, h_s times the
cab's pitch) spectra by ISO 2631-1, integrate by the trapezoid rule in ln f, add
the drum's line, and take A(8) = max(A_x(8), A_z(8)) under Directive 2002/44/EC.
It computes A(8) alone: no modes, peaks, strokes, sags or bounds.

    python3 scripts/numpy_a8.py studies/speed-day.toml --procs 2 --limit 2000

prints configurations per second (all processes); --a8-out writes the A(8) of the
evaluated configurations as JSON, for a comparison with cabsweep's.
"""

import argparse
import itertools
import json
import math
import multiprocessing as mp
import os
import sys
import time
import tomllib

# One process per core, each single-threaded (numpy's batched solve is LAPACK per
# matrix; a threaded BLAS would only make the processes contend).
for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402 (after the thread settings)

# The study's grid as the road-peak baseline reads it, over the reference roller
# with the structural loss factors and the seat height added.
from numpy_baseline import REFERENCE as PLAIN, grid  # noqa: E402

REFERENCE = dict(PLAIN, eta_s=0.0, eta_c1=0.0, eta_c2=0.0, eta_d=0.0, eta_t=0.0, h_s=0.8)
ELEMENTS = ["s", "c1", "c2", "d", "t"]
# ISO 8608 classes: G_d(n0) = 16e-6 * 4^i m^3, n0 = 0.1 cycles/m.
CLASSES = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}
N0 = 0.1
# ISO 2631-1 weightings: f1, f2 (band limits), f3, f4, Q4 (a-v transition), and the
# upward step f5, Q5, f6, Q6 (Wk only), Hz.
WK = (0.4, 100.0, 12.5, 12.5, 0.63, (2.37, 0.91, 3.35, 0.91))
WD = (0.4, 100.0, 2.0, 2.0, 0.63, None)


def weighting(f, spec):
    """|W(j 2 pi f)| of ISO 2631-1's analog definition."""
    return np.abs(complex_weighting(f, spec))


def complex_weighting(f, spec):
    """W(j 2 pi f) of ISO 2631-1's analog definition (Annex A)."""
    f1, f2, f3, f4, q4, step = spec
    p = 2j * np.pi * f
    w = lambda x: 2 * np.pi * x  # noqa: E731
    hh = 1 / (1 + math.sqrt(2) * w(f1) / p + (w(f1) / p) ** 2)
    hl = 1 / (1 + math.sqrt(2) * p / w(f2) + (p / w(f2)) ** 2)
    ht = (1 + p / w(f3)) / (1 + p / (q4 * w(f4)) + (p / w(f4)) ** 2)
    h = hh * hl * ht
    if step:
        f5, q5, f6, q6 = step
        h = h * (1 + p / (q5 * w(f5)) + (p / w(f5)) ** 2) / (1 + p / (q6 * w(f6)) + (p / w(f6)) ** 2) * (w(f5) / w(f6)) ** 2
    return h


def rows(p):
    """The element row vectors g_e (seat, mounts, drum isolator, tire) over z_s, z_c, phi_c, z_b, phi_b."""
    return np.array([
        [1, -1, -p["l1"], 0, 0],
        [0, 1, p["l2"], -1, -p["l6"]],
        [0, 1, -p["l3"], -1, -p["l4"]],
        [0, 0, 0, 1, p["l7"]],
        [0, 0, 0, 1, -p["l5"]],
    ], dtype=float)


def solve(configs, w):
    """H of the drum and the tire input: (configs, len(w), 5, 2)."""
    n = len(configs)
    A = np.zeros((n, len(w), 5, 5), dtype=complex)
    b = np.zeros((n, len(w), 5, 2), dtype=complex)
    for k, p in enumerate(configs):
        g = rows(p)
        kap = np.array([[p["k_" + e] * (1 + 1j * p["eta_" + e]) for e in ELEMENTS]]) + 1j * w[:, None] * np.array(
            [[p["c_" + e] for e in ELEMENTS]])
        A[k] = np.einsum("fe,ei,ej->fij", kap, g, g)
        A[k] -= (w ** 2)[:, None, None] * np.diag([p["m_s"], p["m_c"], p["I_c"], p["m_b"], p["I_b"]])[None]
        b[k, :, :, 0] = kap[:, 3, None] * g[3][None]
        b[k, :, :, 1] = kap[:, 4, None] * g[4][None]
    return np.linalg.solve(A, b)


def a8(configs, study, f, wk2, wd2, drum_w):
    """A(8) of each of `configs` under the study's operations."""
    w = 2 * np.pi * f
    lnf = np.log(f)
    H = solve(configs, w)
    drums = {d_tag(d): d for d in study["drum"]}
    z2 = np.zeros(len(configs))
    x2 = np.zeros(len(configs))
    hs = np.array([p["h_s"] for p in configs])
    wheelbase = np.array([p["l5"] + p["l7"] for p in configs])
    for op in study.get("operation", []):
        v = op["speed_kmh"] / 3.6
        gd0 = op["gd0"] if "gd0" in op else CLASSES[op["road"]]
        wav = op.get("waviness", 2.0)
        gq = gd0 * (f / v / N0) ** (-wav) / v
        delay = np.exp(-1j * w[None, :] * (wheelbase[:, None] / v))
        if op.get("direction", "drum_first") == "drum_first":
            hq = H[..., 0] + H[..., 1] * delay[..., None]
        else:
            hq = H[..., 0] * delay[..., None] + H[..., 1]
        s = w ** 4 * gq
        az = np.trapezoid(wk2 * s * np.abs(hq[..., 0]) ** 2 * f, lnf, axis=1)
        ax = np.trapezoid(wd2 * s * np.abs(hs[:, None] * hq[..., 2]) ** 2 * f, lnf, axis=1)
        if "drum" in op:
            d = drums[op["drum"]]
            wd = 2 * np.pi * d["frequency"]
            hd = solve(configs, np.array([wd]))[:, 0, :, 0]
            amp = d["amplitude"] if "amplitude" in d else d["eccentric_moment"] / d["drum_mass"]
            az += (weighting(d["frequency"], WK) * wd ** 2 * np.abs(hd[:, 0]) * amp) ** 2 / 2
            ax += (weighting(d["frequency"], WD) * wd ** 2 * np.abs(hs * hd[:, 2]) * amp) ** 2 / 2
        z2 += az * op["hours"]
        x2 += ax * op["hours"]
    return np.maximum(1.4 * np.sqrt(x2 / 8), np.sqrt(z2 / 8))


def d_tag(d):
    """A drum point's tag, as cabsweep names it: 28hz, 27.5hz."""
    return f"{d['frequency']:g}hz"


def work(args):
    configs, study, points, chunk = args
    f = np.geomspace(0.5, 80.0, points)
    wk2, wd2 = weighting(f, WK) ** 2, weighting(f, WD) ** 2
    out = []
    for i in range(0, len(configs), chunk):
        out.extend(a8(configs[i:i + chunk], study, f, wk2, wd2, None).tolist())
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study")
    ap.add_argument("--points", type=int, default=500, help="log-spaced points over 0.5-80 Hz")
    ap.add_argument("--chunk", type=int, default=32, help="configurations solved in one batch")
    ap.add_argument("--procs", type=int, default=mp.cpu_count(), help="processes (one per core)")
    ap.add_argument("--limit", type=int, default=None, help="evaluate only the first N configurations")
    ap.add_argument("--rounds", type=int, default=1, help="repeat the timed run; the median is reported")
    ap.add_argument("--a8-out", help="write the A(8) of the evaluated configurations as JSON")
    args = ap.parse_args()
    with open(args.study, "rb") as f:
        study = tomllib.load(f)
    if not study.get("operation"):
        sys.exit(f"{args.study}: no [[operation]]: a day study is needed")
    configs = list(itertools.islice(grid(study, REFERENCE), args.limit))
    n = len(configs)
    chunks = [configs[i::args.procs] for i in range(args.procs)]
    times = []
    with mp.Pool(args.procs) as pool:
        for _ in range(max(args.rounds, 1)):
            start = time.perf_counter()
            results = pool.map(work, [(c, study, args.points, args.chunk) for c in chunks])
            times.append(time.perf_counter() - start)
    elapsed = sorted(times)[len(times) // 2]
    # Undo the round-robin split: configuration j went to chunk j % procs.
    values = [results[j % args.procs][j // args.procs] for j in range(n)]
    rate = n / elapsed
    print(f"numpy a8: {n} configurations, {args.points} points each, {args.procs} processes, "
          f"median of {len(times)} rounds: {elapsed:.2f} s, {rate:.1f} configurations/s")
    if args.a8_out:
        with open(args.a8_out, "w") as f:
            json.dump({"configs_per_s": rate, "a8": values}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
