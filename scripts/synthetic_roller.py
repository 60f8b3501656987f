#!/usr/bin/env python3
"""Writes the SYNTHETIC measured files of studies/fit-your-roller.toml: what a cab
engineer's logger and test rig would give for a roller that differs from the
reference one, computed here with NumPy from the model of docs/model.md (an
implementation of its own, scripts/numpy_a8.py's), not by cabsweep.

The "true" roller is the reference with a softer seat spring (k_s x 0.9), a more
damped seat (c_s x 1.2), a stiffer front cab mount (k_c1 x 1.35), a softer rear one
(k_c2 x 0.8) and a heavier cab (m_c x 1.1). The files:

- measured/compaction.csv: 10 minutes of the seat pad's vertical and fore-aft
  acceleration at 200 Hz while compacting (class D road, 4 km/h, drum first, the
  drum at 28 Hz and 1.9 mm): the road's random profile by random phases at the
  record's own frequencies, through the model, plus the drum's line;
- measured/seat-over-cab.csv: the seat's transmissibility over the cab floor under
  the drum, 2-60 Hz, with 2 % multiplicative noise;
- measured/modes.csv: the natural frequencies, damping ratios and dominant
  coordinates of the five modes, with 1 % noise;
- measured/reference-values.json: the record's weighted rms and VDV by NumPy's
  FFT (docs/model.md section 15.1) and its Welch spectrum by scipy.signal.welch,
  which a test compares with cabsweep's own to 1e-9.

    python3 scripts/synthetic_roller.py studies/measured

(needs numpy and scipy: pip install -r scripts/requirements.txt).
"""

import json
import math
import os
import sys

import numpy as np
from scipy.signal import welch

sys.path.insert(0, os.path.dirname(__file__))
from numpy_a8 import CLASSES, N0, REFERENCE, WD, WK, complex_weighting, solve  # noqa: E402

TRUE = dict(
    REFERENCE,
    k_s=REFERENCE["k_s"] * 0.9,
    c_s=REFERENCE["c_s"] * 1.2,
    k_c1=REFERENCE["k_c1"] * 1.35,
    k_c2=REFERENCE["k_c2"] * 0.8,
    m_c=REFERENCE["m_c"] * 1.1,
)
FS = 200.0
SECONDS = 600.0
SPEED = 4.0 / 3.6
DRUM = (28.0, 1.9e-3)
RESOLUTION = 0.05
SEED = 20261225


def record():
    """The compaction record: seat_z and seat_x."""
    n = int(FS * SECONDS)
    f = np.arange(1, n // 2) * FS / n
    w = 2 * np.pi * f
    H = solve([TRUE], w)[0]
    delay = np.exp(-1j * w * (TRUE["l5"] + TRUE["l7"]) / SPEED)
    hq = H[:, :, 0] + H[:, :, 1] * delay[:, None]
    gq = CLASSES["D"] * (f / SPEED / N0) ** -2.0 / SPEED
    rng = np.random.default_rng(SEED)
    phase = np.exp(2j * np.pi * rng.random(len(f)))
    # x_n = sum_l a_l cos(2 pi f_l t_n + phi_l), a_l = sqrt(2 S(f_l) df) |H|: half
    # of each at bin l and its mirror, X_l = N a_l e^{j phi} / 2.
    df = FS / n
    amp = np.sqrt(2 * gq * df) * w ** 2
    out = {}
    wd = 2 * np.pi * DRUM[0]
    hd = solve([TRUE], np.array([wd]))[0, 0, :, 0]
    t = np.arange(n) / FS
    for name, coord, scale in (("seat_z", 0, 1.0), ("seat_x", 2, TRUE["h_s"])):
        spec = np.zeros(n // 2 + 1, dtype=complex)
        spec[1 : n // 2] = n * amp * scale * hq[:, coord] * phase / 2
        x = np.fft.irfft(spec, n)
        line = scale * wd ** 2 * hd[coord] * DRUM[1]
        x = x + np.real(line * np.exp(1j * wd * t))
        out[name] = x
    return t, out


def measured_levels(x):
    """a_w and VDV of a record by NumPy's FFT, and its Welch PSD by scipy."""
    n = len(x)
    spec = np.fft.fft(x - x.mean())
    k = np.arange(n)
    f = k * FS / n
    band = (k >= 1) & (k < (n + 1) // 2) & (f >= 0.5) & (f <= 80.0)
    levels = {}
    for name, spec_w in (("Wk", WK), ("Wd", WD)):
        wc = complex_weighting(f[band], spec_w)
        aw = math.sqrt(2 * np.sum(np.abs(wc) ** 2 * np.abs(spec[band]) ** 2)) / n
        weighted = np.zeros(n, dtype=complex)
        weighted[band] = spec[band] * wc
        mirror = (n - k[band]) % n
        weighted[mirror] = spec[mirror] * np.conj(wc)
        a = np.real(np.fft.ifft(weighted))
        vdv = (np.sum(a ** 4) / FS) ** 0.25
        levels[name] = (aw, vdv)
    return levels


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "studies/measured"
    os.makedirs(out, exist_ok=True)
    t, rec = record()
    with open(os.path.join(out, "compaction.csv"), "w") as fh:
        fh.write("t,seat_z,seat_x\n")
        for i in range(len(t)):
            fh.write(f"{t[i]:.3f},{rec['seat_z'][i]:.6e},{rec['seat_x'][i]:.6e}\n")
    # The reference values, of the file as written (its rounding included).
    data = np.loadtxt(os.path.join(out, "compaction.csv"), delimiter=",", skiprows=1)
    seg = 1
    while FS / seg > RESOLUTION:
        seg *= 2
    ref = {"fs": FS, "segment": seg, "channels": {}}
    for j, (name, weighting) in enumerate((("seat_z", "Wk"), ("seat_x", "Wd")), start=1):
        x = data[:, j]
        aw, vdv = measured_levels(x)[weighting]
        fw, pw = welch(x, FS, window="hann", nperseg=seg, noverlap=seg // 2, detrend="constant", scaling="density")
        pick = [1, 10, 100, 560, 1000, 1434, 2000]
        ref["channels"][name] = {
            "aw": aw,
            "vdv": vdv,
            "welch": {str(k): [fw[k], pw[k]] for k in pick},
        }
    with open(os.path.join(out, "reference-values.json"), "w") as fh:
        json.dump(ref, fh, indent=2)

    # The transmissibility of the seat over the cab floor under the drum.
    rng = np.random.default_rng(SEED + 1)
    f = np.geomspace(2.0, 60.0, 200)
    H = solve([TRUE], 2 * np.pi * f)[0, :, :, 0]
    mag = np.abs(H[:, 0] / H[:, 1]) * np.exp(0.02 * rng.standard_normal(len(f)))
    with open(os.path.join(out, "seat-over-cab.csv"), "w") as fh:
        fh.write("f,magnitude\n")
        for fi, m in zip(f, mag):
            fh.write(f"{fi:.6f},{m:.6e}\n")

    # The modes: the eigenvalues of the first-order form.
    from numpy_baseline import assemble

    M, K, C, _, _ = assemble(TRUE)
    Minv = np.linalg.inv(M)
    S = np.block([[np.zeros((5, 5)), np.eye(5)], [-Minv @ K, -Minv @ C]])
    lam, vec = np.linalg.eig(S)
    names = ["seat", "cab", "cab_pitch", "body", "body_pitch"]
    modes = []
    for i in np.argsort(np.abs(lam)):
        if lam[i].imag <= 0:
            continue
        v = vec[:5, i]
        energy = np.diag(M) * np.abs(v) ** 2
        modes.append((names[int(np.argmax(energy))], abs(lam[i]) / (2 * np.pi), -lam[i].real / abs(lam[i])))
    with open(os.path.join(out, "modes.csv"), "w") as fh:
        fh.write("dominant,natural_hz,zeta\n")
        for d, fn, z in modes:
            fh.write(f"{d},{fn * (1 + 0.01 * rng.standard_normal()):.5f},{z * (1 + 0.01 * rng.standard_normal()):.5f}\n")
    print(f"wrote {out}: {len(t)} samples, {len(f)} transmissibility points, {len(modes)} modes")


if __name__ == "__main__":
    main()
