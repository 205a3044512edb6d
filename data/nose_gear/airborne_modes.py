#!/usr/bin/env python3
"""Airborne modes of the example nose gear in the form of the study's Table 7.1.

Reads the equilibrium files (shimmy-analyse equilibrium, schema shimmy.equilibrium) of the
gear in the air with the stroke locked at 5 in, for the reduced model (n_k = 0) and the
"unreduced" one (n_k = 10 fixed-interface modes per flexible body), names what moves in
each damped mode, writes the table as CSV and prints it side by side with the study's.

    airborne_modes.py --reduced out/airborne/nk0/equilibrium.h5 \\
        --unreduced out/airborne/nk10/equilibrium.h5 -o out/airborne_modes.csv \\
        [--check reference/airborne_modes.csv]

What moves, from the mode shape: the axle's translations along x (longitudinal) and y
(lateral), and the twist of the axle against the cylinder about the steering axis times the
tire's radius (yaw, torsional), all in metres at the wheel; the largest names the mode. In
order of frequency, the first lateral one is "lateral bending", the next "lateral bending
(2nd)". Below 1 Hz the rigid-body modes, oscillatory or not: the wheel's spin and the
gear's steering yaw (overdamped by the shimmy damper here).

--check compares the named structural modes of the reduced model with a reference table
(columns mode,frequency_hz,rtol) and exits 1 naming every mode outside its tolerance.
"""
import argparse
import csv
import math
import os
import sys

import h5py
import numpy as np

from gear_common import atomic, fail, small_rotation

STEERING_AXIS = np.array([math.sin(math.radians(17.0)), 0.0, math.cos(math.radians(17.0))])
TIRE_RADIUS = 0.235  # m, the lever of the twist
MAX_HZ = 300.0
TIRE_STATES = ("nose.",)


def read(path):
    if not os.path.isfile(path):
        fail(f"{path}: no such file (run shimmy-analyse equilibrium first)")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("schema", b"") not in (b"shimmy.equilibrium", "shimmy.equilibrium"):
                fail(f"{path}: not a shimmy.equilibrium file")
            names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["state_names"][()]]
            lam = f["eigenvalues"][()]
            vec = f["vectors_real"][()] + 1j * f["vectors_imag"][()]
            state = f["state"][()]
    except OSError as e:
        fail(f"{path}: {e}")
    if lam.ndim != 2 or lam.shape[1] != 2 or vec.shape != (len(names), lam.shape[0]) or state.shape != (len(names),):
        fail(f"{path}: inconsistent shapes (eigenvalues {lam.shape}, vectors {vec.shape}, {len(names)} states)")
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(vec))):
        fail(f"{path}: eigenvalues or vectors are not finite")
    return names, lam[:, 0] + 1j * lam[:, 1], vec, state


def rotation(names, state, vec, body):
    """Small rotation (global axes) of a body in a mode, from its Euler-parameter components."""
    k = names.index(f"{body}.e0")
    return small_rotation(state[k:k + 4], vec[k:k + 4])


def classify(path):
    names, lam, vec, state = read(path)
    for needed in ("axle.r_x", "axle.r_y", "axle.e0", "cylinder.e0", "wheel.e0"):
        if needed not in names:
            fail(f"{path}: no state '{needed}': not the example nose gear")
    rows = []
    for k in np.argsort(np.abs(lam)):
        l = lam[k]
        if l.imag < 0 or abs(l) / (2 * math.pi) > MAX_HZ:
            continue
        hz = abs(l) / (2 * math.pi)
        zeta = -l.real / abs(l) if abs(l) > 0 else 0.0
        v = vec[:, k]
        ux = abs(v[names.index("axle.r_x")])
        roll = np.dot(rotation(names, state, v, "axle"), [1.0, 0.0, 0.0])
        # Lateral: of the axle and of the tire's bottom point (the wheel rolls in bending).
        uy = max(abs(v[names.index("axle.r_y")]), abs(v[names.index("axle.r_y")] - TIRE_RADIUS * roll))
        twist = abs(np.dot(rotation(names, state, v, "axle") - rotation(names, state, v, "cylinder"), STEERING_AXIS))
        spin = abs(np.dot(rotation(names, state, v, "wheel") - rotation(names, state, v, "axle"), [0.0, 1.0, 0.0]))
        yaw = abs(np.dot(rotation(names, state, v, "cylinder"), STEERING_AXIS))
        # The largest state other than the multipliers (which are forces, not motions).
        largest = max((i for i, n in enumerate(names) if ".lambda" not in n and not n.endswith(".mu_euler")),
                      key=lambda i: abs(v[i]))
        # (A real eigenvalue below 1 Hz is a rigid-body mode when the mode turns the wheel or
        # the gear by more than 0.01 rad per unit vector; the rest are the tire's relaxation.)
        if l.imag == 0.0 and (hz >= 1.0 or (names[largest].startswith(TIRE_STATES) and max(spin, yaw) < 1e-2)):
            continue  # non-oscillatory: relaxations of the tire and the structure, not in the table
        if hz < 1.0:
            what = "rigid body wheel" if spin * TIRE_RADIUS > max(ux, uy, yaw * TIRE_RADIUS) else "rigid body yaw"
        else:
            metric = {"longitudinal bending": ux, "lateral bending": uy, "yaw, torsional": twist * TIRE_RADIUS}
            what = max(metric, key=metric.get)
        rows.append([hz, zeta, what])
    # Number repeated kinds in order of frequency: "lateral bending (2nd)".
    seen = {}
    for r in rows:
        n = seen.get(r[2], 0) + 1
        seen[r[2]] = n
        if n > 1 and not r[2].startswith("rigid"):
            r[2] = f"{r[2]} ({n}{'nd' if n == 2 else 'rd' if n == 3 else 'th'})"
    return rows


STUDY = {  # REFERENCE.md section 6, Table 7.1: (unreduced Hz, zeta), (reduced Hz, zeta)
    "rigid body wheel": ((0.01, None), (0.03, None)),
    "rigid body yaw": ((0.02, None), (0.03, None)),
    "longitudinal bending": ((43.0, 0.037), (46.5, 0.034)),
    "lateral bending": ((47.0, 0.038), (47.0, 0.038)),
    "yaw, torsional": ((95.8, 0.10), (95.8, 0.10)),
    "lateral bending (2nd)": ((179.2, 0.059), (178.8, 0.061)),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reduced", required=True, help="equilibrium.h5 of the n_k = 0 model")
    ap.add_argument("--unreduced", required=True, help="equilibrium.h5 of the n_k = 10 model")
    ap.add_argument("-o", "--output", required=True, help="CSV to write")
    ap.add_argument("--check", help="reference CSV (mode,frequency_hz,rtol) for the reduced model")
    a = ap.parse_args()
    tables = {"reduced": classify(a.reduced), "unreduced": classify(a.unreduced)}

    def write(tmp):
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["model", "mode", "frequency_hz", "damping_ratio", "description"])
            for model, rows in tables.items():
                for i, (hz, zeta, what) in enumerate(rows, 1):
                    w.writerow([model, i, f"{hz:.6g}", f"{zeta:.4g}", what])

    atomic(a.output, write)

    print("Airborne modes, stroke locked at 5 in (frequency |lambda|/2pi [Hz], damping ratio)")
    print(f"{'mode':<24} {'n_k = 10':>16} {'n_k = 0':>16}   {'study n_k = 10':>16} {'study n_k = 0':>16}")
    def find(rows, what):
        return next(((hz, z) for hz, z, w in rows if w == what), None)
    def cell(v):
        if v is None:
            return f"{'-':>16}"
        hz, z = v
        return f"{hz:>8.3g} {z:>7.3f}" if z is not None else f"{hz:>8.3g} {'':>7}"
    for what, (su, sr) in STUDY.items():
        print(f"{what:<24} {cell(find(tables['unreduced'], what))} {cell(find(tables['reduced'], what))}   "
              f"{cell(su)} {cell(sr)}")
    print(f"wrote {a.output}")

    if a.check:
        if not os.path.isfile(a.check):
            fail(f"{a.check}: no such file")
        bad = []
        with open(a.check, newline="") as f:
            for line, r in enumerate(csv.DictReader(f), 2):
                try:
                    mode, ref, rtol = r["mode"], float(r["frequency_hz"]), float(r["rtol"])
                except (KeyError, TypeError, ValueError):
                    fail(f"{a.check}:{line}: expected columns mode,frequency_hz,rtol with numbers")
                got = find(tables["reduced"], mode)
                if got is None:
                    bad.append(f"{mode}: not found in the reduced model's modes")
                elif abs(got[0] - ref) > rtol * ref:
                    bad.append(f"{mode}: {got[0]:.4g} Hz, expected {ref:.4g} Hz within {100 * rtol:.0f} %")
                else:
                    print(f"check {mode}: {got[0]:.4g} Hz against {ref:.4g} Hz ({100 * (got[0] / ref - 1):+.1f} %): ok")
        if bad:
            for b in bad:
                print(f"airborne_modes.py: check failed: {b}", file=sys.stderr)
            sys.exit(1)


if __name__ == "__main__":
    main()
