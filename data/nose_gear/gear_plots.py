#!/usr/bin/env python3
"""The example nose gear's stability results as tables and pictures (make -C data/nose_gear map).

    gear_plots.py branch OUT/branch/continue.h5 OUT/model.h5
        static tire yaw [deg] and lateral offset of the contact point [mm] against V along
        the branch at Fz = 20 kN: branch_static_tire.csv and .png beside the branch file
    gear_plots.py slices OUT/map/slices OUT/map/slices.csv
        the Hopf points of the one-parameter slices in V (one folder Fz<N> per load)
    gear_plots.py simulations OUT/map/simulations OUT/map/simulations.csv
        the time simulations' verdicts (one folder V<v>_Fz<N> each)
    gear_plots.py map OUT/map OUT/map/stability_map.png
        the stability map: Hopf curves in (V, Fz), the slices' Hopf points on them, the
        simulations overlaid, the unstable (shimmy) domain shaded; prints the number of
        simulations that disagree with the map and where

    gear_plots.py check OUT/map 20000:5.8,75:0.15
        exits 1 unless the slice at 20 kN has located supercritical Hopf points within 15 %
        of 5.8 and 75 m/s and every simulation agrees with the map

    gear_plots.py compare A_special_points.csv B_special_points.csv
        exits 1 unless both runs located the same Hopf points (to 1e-6 in V)

Every file read is checked (present, schema, shapes, finite); an error names the file and
exits 1, and no output is left half-written (each is written beside and renamed).
"""
import csv
import glob
import math
import os
import re
import sys

import numpy as np

from gear_common import atomic, fail, new_file_mode, open_h5, rotation_matrix, strings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def written(path, write):
    atomic(path, write)
    print(f"wrote {path}")


def write_csv(path, header, rows):
    def w(tmp):
        with open(tmp, "w", newline="") as f:
            out = csv.writer(f)
            out.writerow(header)
            out.writerows(rows)
    written(path, w)


CONTACT = np.array([0.0, -0.02, -0.235])  # model.toml: marker 'contact' on the axle


def branch(branch_h5, model_h5):
    with open_h5(model_h5) as m:
        if "state_names" not in m:
            fail(f"{model_h5}: no 'state_names': not a model.h5")
        names = strings(m["state_names"])
    with open_h5(branch_h5) as f:
        g = f.get("branches/equilibria")
        if g is None:
            fail(f"{branch_h5}: no branches/equilibria")
        u, p = g["u"][()], g["p"][()]
        pn = strings(g["parameter_names"])
        sp = g["special/p"][()] if "special/p" in g else np.zeros((0, len(pn)))
        labels = strings(g["special/label"]) if "special/label" in g else []
    if u.shape[1] != len(names) or p.shape[0] != u.shape[0] or not np.all(np.isfinite(u)):
        fail(f"{branch_h5}: states of shape {u.shape} do not fit {model_h5} ({len(names)} states)")
    need = ["axle.r_y", "axle.e0"]
    for n in need:
        if n not in names:
            fail(f"{model_h5}: no state '{n}': not the example nose gear")
    iy, ie = names.index("axle.r_y"), names.index("axle.e0")
    v = p[:, pn.index("V")]
    yaw, offset = [], []
    for row in u:
        r = rotation_matrix(row[ie:ie + 4])
        yaw.append(math.degrees(math.atan2(r[1, 0], r[0, 0])))
        offset.append(1e3 * (row[iy] + (r @ CONTACT)[1]))
    base = os.path.splitext(branch_h5)[0]
    write_csv(base + "_static_tire.csv", ["V_m_s", "tire_yaw_deg", "lateral_offset_mm"],
              [[f"{a:.6g}", f"{b:.6g}", f"{c:.6g}"] for a, b, c in zip(v, yaw, offset)])
    fig, ax = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
    ax[0].plot(v, yaw, "o-", ms=3)
    ax[0].set_ylabel("static tire yaw [deg]")
    ax[1].plot(v, offset, "o-", ms=3, color="tab:green")
    ax[1].set_ylabel("lateral offset of the contact [mm]")
    ax[1].set_xlabel("forward speed V [m/s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.ticklabel_format(axis="y", useOffset=False)
        lo, hi = a.get_ylim()
        if hi - lo < 1e-6 * max(abs(lo), abs(hi), 1e-12):  # constant along V: show it as such
            mid = 0.5 * (lo + hi)
            a.set_ylim(mid - 0.5 * abs(mid) - 1e-9, mid + 0.5 * abs(mid) + 1e-9)
        for k, lab in enumerate(labels):
            if lab == "HB":
                a.axvline(sp[k, pn.index("V")], color="tab:red", lw=1, ls="--")
    ax[0].set_title("Static tire yaw and offset (asymmetric piston), Fz = 20 kN; dashed: Hopf points", fontsize=10)
    fig.tight_layout()
    written(base + "_static_tire.png", lambda tmp: fig.savefig(tmp, dpi=110, format="png"))


def read_special_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def slices(folder, out):
    rows = []
    dirs = sorted(glob.glob(os.path.join(folder, "Fz*")), key=lambda d: float(re.sub(r"^Fz", "", os.path.basename(d))))
    if not dirs:
        fail(f"{folder}: no Fz<N> slice folders")
    for d in dirs:
        path = os.path.join(d, "continue_special_points.csv")
        if not os.path.isfile(path):
            fail(f"{path}: no such file (the slice did not finish)")
        for r in read_special_csv(path):
            if r.get("label") != "HB":
                continue
            rows.append([r["Fz"], r["V"], r["located"], r["l1"], r["criticality"], r["frequency_hz"],
                         r["bracket_lo"], r["bracket_hi"]])
    write_csv(out, ["Fz_N", "V_m_s", "located", "l1", "criticality", "frequency_hz", "bracket_lo", "bracket_hi"], rows)


def simulations(folder, out):
    rows = []
    for d in sorted(glob.glob(os.path.join(folder, "V*_Fz*"))):
        m = re.match(r"V([0-9.eE+-]+)_Fz([0-9.eE+-]+)$", os.path.basename(d))
        if not m:
            continue
        path = os.path.join(d, "simulate.h5")
        with open_h5(path) as f:
            try:
                beh = f.attrs["behaviour"]
                beh = beh.decode() if isinstance(beh, bytes) else str(beh)
                growth, amp, hz = (float(f.attrs[k]) for k in ("growth", "amplitude", "frequency_hz"))
            except KeyError as e:
                fail(f"{path}: no attribute {e}: not a shimmy.simulation file")
        rows.append([m.group(1), m.group(2), beh, f"{growth:.4g}", f"{amp:.4g}", f"{hz:.4g}"])
    if not rows:
        fail(f"{folder}: no V<v>_Fz<N> simulation folders")
    write_csv(out, ["V_m_s", "Fz_N", "behaviour", "growth", "amplitude", "frequency_hz"], rows)


def hopf_curves(path):
    curves = []
    with open_h5(path) as f:
        if "branches" not in f:
            fail(f"{path}: no 'branches' group: not a shimmy branch file")
        for name, g in f["branches"].items():
            if not name.startswith("hopf"):
                continue
            pn = strings(g["parameter_names"])
            p = g["p"][()]
            if p.ndim != 2 or p.shape[1] != len(pn) or not np.all(np.isfinite(p)):
                fail(f"{path}: branches/{name}/p has shape {p.shape} or non-finite entries")
            curves.append((p[:, pn.index("V")], p[:, pn.index("Fz")]))
    if not curves:
        fail(f"{path}: no Hopf curve")
    return curves


def crossings(curves, fz):
    """The speeds at which the Hopf curves cross the load fz (linear between their points)."""
    vs = []
    for cv, cf in curves:
        for k in range(len(cf) - 1):
            lo, hi = sorted((cf[k], cf[k + 1]))
            if lo <= fz <= hi and hi > lo:
                t = (fz - cf[k]) / (cf[k + 1] - cf[k])
                vs.append(cv[k] + t * (cv[k + 1] - cv[k]))
    return vs


def inside(curves, v, fz):
    """Unstable when V lies between the boundary's left and right branches at this load."""
    vs = crossings(curves, fz)
    if len(vs) < 2:
        return None
    return min(vs) < v < max(vs)


def slices_against_curves(curves, located):
    """Each slice's Hopf point against the nearest curve point located at the same load
    (hopf-curve --at-second): [(V, Fz, |dV| in m/s or None when no curve point is there)]."""
    out = []
    for r in located:
        fz, v = float(r["Fz_N"]), float(r["V_m_s"])
        cands = [abs(v - cv[k]) for cv, cf in curves for k in range(len(cf)) if abs(cf[k] - fz) <= 1e-9 * fz]
        out.append((v, fz, min(cands) if cands else None))
    return out


def stability_map(folder, out):
    curves = hopf_curves(os.path.join(folder, "hopf-curve.h5"))
    sl = read_special_csv(os.path.join(folder, "slices.csv"))
    sims = read_special_csv(os.path.join(folder, "simulations.csv"))
    fig, ax = plt.subplots(figsize=(11, 6))
    # Shading: the unstable domain between the boundary's branches, load by load.
    allf = np.concatenate([c[1] for c in curves])
    grid = np.linspace(allf.min(), allf.max(), 200)
    left, right, fz_ok = [], [], []
    for fz in grid:
        vs = crossings(curves, fz)
        if len(vs) >= 2:
            left.append(min(vs))
            right.append(max(vs))
            fz_ok.append(fz / 1e3)
    ax.fill_betweenx(fz_ok, left, right, color="tab:red", alpha=0.15, lw=0, label="unstable: shimmy (map)")
    for k, (cv, cf) in enumerate(curves):
        ax.plot(cv, cf / 1e3, color="tab:red", lw=1.8, label="Hopf boundary (two-parameter continuation)" if k == 0 else None)
    located = [r for r in sl if r["located"] == "1"]
    ax.plot([float(r["V_m_s"]) for r in located], [float(r["Fz_N"]) / 1e3 for r in located], "kD", ms=5, mfc="none",
            label=f"Hopf points of {len(set(r['Fz_N'] for r in sl))} slices in V")
    against = slices_against_curves(curves, located)
    worst = max([d for _, _, d in against if d is not None], default=0.0)
    off = [(v, f) for v, f, d in against if d is None]
    marks = {"decaying": ("o", "tab:blue"), "growing": ("^", "tab:red"), "limit cycle": ("s", "tab:orange"),
             "marginal": ("x", "tab:gray")}
    disagree = []
    for kind, (mk, col) in marks.items():
        pts = [r for r in sims if r["behaviour"] == kind]
        if pts:
            ax.plot([float(r["V_m_s"]) for r in pts], [float(r["Fz_N"]) / 1e3 for r in pts], mk, color=col, ms=7,
                    label=f"simulation: {kind} ({len(pts)})")
    for r in sims:
        v, fz = float(r["V_m_s"]), float(r["Fz_N"])
        pred = inside(curves, v, fz)
        if pred is None or r["behaviour"] == "marginal":
            continue
        unstable = r["behaviour"] in ("growing", "limit cycle")
        if unstable != pred:
            disagree.append((v, fz, r["behaviour"]))
            ax.plot(v, fz / 1e3, "o", ms=14, mfc="none", mec="k")
    ax.set_xlabel("forward speed V [m/s]")
    ax.set_ylabel("vertical load Fz [kN]")
    ax.set_title("Nose-gear shimmy stability map (d_damper = 0.03): unstable inside the boundary", fontsize=11)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.9)
    fig.tight_layout()
    written(out, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    print(f"slices: {len(located)} located Hopf points, farthest {worst:.3g} m/s in V from the curves' own points "
          f"at their loads" + (f"; {len(off)} with no curve point at their load" if off else ""))
    print(f"simulations: {len(sims)}, {len(disagree)} disagree with the map"
          + "".join(f"\n  V = {v:g} m/s, Fz = {fz:g} N: {b}" for v, fz, b in disagree))


def check(folder, spec):
    """`Fz:V1,V2:rtol`: the slice at load Fz has located supercritical Hopf points near each
    V_k (within rtol), every slice Hopf point lies on a curve point at its load within 1e-6
    of V, and no simulation disagrees with the map."""
    try:
        fz, vs, rtol = spec.split(":")
        fz, rtol, vs = float(fz), float(rtol), [float(x) for x in vs.split(",")]
    except ValueError:
        fail(f"check {spec}: expected FZ:V1,V2,...:RTOL")
    rows = [r for r in read_special_csv(os.path.join(folder, "slices.csv")) if float(r["Fz_N"]) == fz]
    bad = []
    for v in vs:
        near = [r for r in rows if r["located"] == "1" and abs(float(r["V_m_s"]) - v) <= rtol * v]
        if not near:
            bad.append(f"no located Hopf point within {100 * rtol:g} % of V = {v:g} m/s at Fz = {fz:g} N "
                       f"(found: {', '.join(r['V_m_s'] for r in rows) or 'none'})")
        elif near[0]["criticality"] != "supercritical":
            bad.append(f"the Hopf point at V = {near[0]['V_m_s']} m/s is {near[0]['criticality']}")
        else:
            print(f"check: Hopf point at V = {float(near[0]['V_m_s']):.4g} m/s (study {v:g}), l1 = {near[0]['l1']}: ok")
    curves = hopf_curves(os.path.join(folder, "hopf-curve.h5"))
    # The slices' Hopf points lie on the curves to the location tolerance.
    located = [r for r in read_special_csv(os.path.join(folder, "slices.csv")) if r["located"] == "1"]
    against = slices_against_curves(curves, located)
    for v, f, d in against:
        if d is None:
            bad.append(f"the slice's Hopf point at V = {v:g} m/s, Fz = {f:g} N has no curve point at its load "
                       f"(hopf-curve --at-second)")
        elif d > 1e-6 * v:
            bad.append(f"the slice's Hopf point at V = {v:.10g} m/s, Fz = {f:g} N is {d:.3g} m/s off the curve "
                       f"(more than 1e-6 of V)")
    if all(d is not None and d <= 1e-6 * v for v, _, d in against):
        print(f"check: {len(against)} slice Hopf points on the curves within "
              f"{max([d for _, _, d in against], default=0.0):.2g} m/s: ok")
    for r in read_special_csv(os.path.join(folder, "simulations.csv")):
        v, f = float(r["V_m_s"]), float(r["Fz_N"])
        pred = inside(curves, v, f)
        if pred is None or r["behaviour"] == "marginal":
            continue
        if (r["behaviour"] in ("growing", "limit cycle")) != pred:
            bad.append(f"simulation at V = {v:g} m/s, Fz = {f:g} N is {r['behaviour']}, the map says "
                       f"{'unstable' if pred else 'stable'}")
    # The results are readable as any file created here is: written through a temporary
    # file, they must not keep its owner-only mode.
    for name in ("stability_map.png", "slices.csv", "simulations.csv"):
        mode = os.stat(os.path.join(folder, name)).st_mode & 0o777
        if mode != new_file_mode():
            bad.append(f"{os.path.join(folder, name)} has mode {mode:o}, expected {new_file_mode():o} (0666 less the umask)")
    for b in bad:
        print(f"gear_plots.py: check failed: {b}", file=sys.stderr)
    if bad:
        sys.exit(1)


def compare(a_csv, b_csv):
    """The Hopf points of two runs of one branch (dense and sparse eigenvalues) agree."""
    runs = []
    for path in (a_csv, b_csv):
        if not os.path.isfile(path):
            fail(f"{path}: no such file")
        runs.append(sorted(float(r["V"]) for r in read_special_csv(path) if r["label"] == "HB" and r["located"] == "1"))
    if len(runs[0]) != len(runs[1]) or not runs[0]:
        fail(f"{a_csv} has {len(runs[0])} located Hopf points, {b_csv} {len(runs[1])}")
    for x, y in zip(*runs):
        if abs(x - y) > 1e-6 * abs(x):
            fail(f"Hopf point at V = {x:.10g} in {a_csv} but {y:.10g} in {b_csv}")
    print(f"compare: {len(runs[0])} Hopf points agree to 1e-6: " + ", ".join(f"{x:.8g}" for x in runs[0]))


def main():
    if len(sys.argv) < 2:
        fail("usage: gear_plots.py branch|slices|simulations|map ...")
    cmd, args = sys.argv[1], sys.argv[2:]
    table = {"branch": (branch, 2), "slices": (slices, 2), "simulations": (simulations, 2), "map": (stability_map, 2),
             "check": (check, 2), "compare": (compare, 2)}
    if cmd not in table or len(args) != table[cmd][1]:
        fail(f"usage: see the header of {sys.argv[0]}")
    table[cmd][0](*args)


if __name__ == "__main__":
    main()
