#!/usr/bin/env python3
"""The straightforward vectorised NumPy approach, as a baseline for cabsweep.

For each configuration of a study's grid: assemble M, K, C from the element
table of docs/model.md, solve A(w) H = b for the road input on a dense grid
(default 2000 points over the road band) with one batched numpy.linalg.solve,
and take the highest interior local maximum of w^2 |H_i| q0 for each of the
five outputs. Its peaks are only as good as its grid spacing.

    python3 scripts/numpy_baseline.py studies/design-grid.toml --procs 2 --limit 2000

prints configurations per second (all processes) and, with --peaks-out, writes
the peaks of the first configurations as JSON for a comparison.
"""

import argparse
import itertools
import json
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

REFERENCE = dict(
    m_s=90.0, m_c=1200.0, I_c=1000.0, m_b=9000.0, I_b=18000.0,
    k_s=1.2e4, c_s=7.0e2, k_c1=1.3e5, c_c1=3.0e3, k_c2=1.3e5, c_c2=3.0e3,
    k_d=3.1e6, c_d=3.1e4, k_t=1.2e6, c_t=5.0e3,
    l1=0.25, l2=0.75, l3=0.75, l4=-0.95, l5=1.4, l6=0.55, l7=1.6,
)
OUTPUTS = ["seat", "cab", "cab_pitch", "body", "body_pitch"]


def axis_values(axis):
    if "values" in axis:
        return [float(v) for v in axis["values"]]
    if "linspace" in axis:
        a, b, n = axis["linspace"]
        return list(np.linspace(a, b, int(n)))
    a, b, n = axis["logspace"]
    return list(np.geomspace(a, b, int(n)))


def grid(study, reference=REFERENCE):
    """The study's configurations in grid order (last axis fastest), as parameter dicts
    over `reference`."""
    base = dict(reference)
    base.update(study.get("model", {}).get("params", {}))
    axes = study.get("axis", [])
    for point in itertools.product(*[axis_values(a) for a in axes]):
        p = dict(base)
        for axis, v in zip(axes, point):
            if "set" in axis:
                names = axis["set"] if isinstance(axis["set"], list) else [axis["set"]]
                for name in names:
                    p[name] = v
            else:
                for name, e in axis["scale"].items():
                    p[name] = p[name] * v ** e
        yield p


def assemble(p):
    g = np.array([
        [1, -1, -p["l1"], 0, 0],
        [0, 1, p["l2"], -1, -p["l6"]],
        [0, 1, -p["l3"], -1, -p["l4"]],
        [0, 0, 0, 1, p["l7"]],
        [0, 0, 0, 1, -p["l5"]],
    ], dtype=float)
    k = np.array([p["k_s"], p["k_c1"], p["k_c2"], p["k_d"], p["k_t"]])
    c = np.array([p["c_s"], p["c_c1"], p["c_c2"], p["c_d"], p["c_t"]])
    K = (g.T * k) @ g
    C = (g.T * c) @ g
    M = np.diag([p["m_s"], p["m_c"], p["I_c"], p["m_b"], p["I_b"]])
    return M, K, C, k[4] * g[4], c[4] * g[4]


def road_peaks(p, freqs, q0):
    """(freq, acc) of the highest interior local maximum per output, None if none."""
    M, K, C, bk, bc = assemble(p)
    w = 2 * np.pi * freqs
    A = K[None] - (w ** 2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    b = bk[None, :] + 1j * w[:, None] * bc[None, :]
    H = np.linalg.solve(A, b[..., None])[..., 0]
    acc = (w ** 2)[:, None] * np.abs(H) * q0
    out = []
    for i in range(5):
        a = acc[:, i]
        interior = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]))[0] + 1
        if interior.size == 0:
            out.append(None)
            continue
        k = interior[np.argmax(a[interior])]
        out.append((float(freqs[k]), float(a[k])))
    return out


def work(args):
    configs, freqs, q0 = args
    return [road_peaks(p, freqs, q0) for p in configs]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study")
    ap.add_argument("--points", type=int, default=2000, help="dense grid points over the road band")
    ap.add_argument("--procs", type=int, default=mp.cpu_count(), help="processes (one per core)")
    ap.add_argument("--limit", type=int, default=None, help="evaluate only the first N configurations")
    ap.add_argument("--rounds", type=int, default=1, help="repeat the timed run; the median is reported")
    ap.add_argument("--peaks-out", help="write the peaks of the evaluated configurations as JSON")
    args = ap.parse_args()
    with open(args.study, "rb") as f:
        study = tomllib.load(f)
    road = study.get("road", {})
    lo, hi = road.get("band", [0.1, 10.0])
    q0 = road.get("amplitude", 0.01)
    freqs = np.linspace(lo, hi, args.points)
    configs = list(itertools.islice(grid(study), args.limit))
    n = len(configs)
    chunks = [configs[i::args.procs] for i in range(args.procs)]
    times = []
    with mp.Pool(args.procs) as pool:
        for _ in range(max(args.rounds, 1)):
            start = time.perf_counter()
            results = pool.map(work, [(c, freqs, q0) for c in chunks])
            times.append(time.perf_counter() - start)
    elapsed = sorted(times)[len(times) // 2]
    # Undo the round-robin split: configuration j went to chunk j % procs.
    peaks = [results[j % args.procs][j // args.procs] for j in range(n)]
    rate = n / elapsed
    print(f"numpy baseline: {n} configurations, {args.points} points each, {args.procs} processes, "
          f"median of {len(times)} rounds: {elapsed:.2f} s, {rate:.1f} configurations/s")
    if args.peaks_out:
        with open(args.peaks_out, "w") as f:
            json.dump({"configs_per_s": rate, "peaks": [
                {o: (None if pk is None else {"freq_hz": pk[0], "acc": pk[1]}) for o, pk in zip(OUTPUTS, row)}
                for row in peaks]}, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
