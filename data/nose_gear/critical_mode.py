#!/usr/bin/env python3
"""The critical mode at each Hopf point as a ParaView animation of the deformed flexible parts.

    critical_mode.py BRANCH_H5 MODEL_H5 PARTS_DIR OUT_DIR [--frames 16] [--scale 0.02]

For each Hopf point of the branch file (shimmy-analyse continue), the eigenvector q at
lambda = i omega gives every flexible body's motion over one period,
    x(t) = x0 + Re[(dr + dtheta x (R (X + Phi eta)) + R Phi deta) e^(i omega t)],
with the body's rigid motion (dr, dtheta from its Euler parameters) and its modal motion
(deta) on the part's mesh and mode shapes (PARTS_DIR/<part>.modes.vtkhdf, written by
shimmy-reduce). The amplitude is scaled so that the largest displacement is `--scale`
metres. Written per Hopf point: OUT_DIR/hopf_<k>.pvd (open it in ParaView and press play)
over binary VTU files hopf_<k>/<body>_<frame>.vtu, and hopf_<k>_motions.txt naming the
dominant motions (the largest rigid and modal components of the mode).
"""
import argparse
import math
import os

import h5py
import numpy as np

from gear_common import atomic, fail, rotation_matrix, small_rotation, strings


def write_vtu(path, points, conn, offsets, types):
    """Unstructured grid, raw appended binary (Float32 points, Int32 cells)."""
    pts = np.ascontiguousarray(points, dtype="<f4")
    blocks = [pts.tobytes(), np.ascontiguousarray(conn, "<i4").tobytes(), np.ascontiguousarray(offsets, "<i4").tobytes(),
              np.ascontiguousarray(types, "u1").tobytes()]
    offs, pos = [], 0
    for b in blocks:
        offs.append(pos)
        pos += 4 + len(b)
    header = (f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
              f'header_type="UInt32">\n<UnstructuredGrid><Piece NumberOfPoints="{len(pts)}" '
              f'NumberOfCells="{len(types)}">\n'
              f'<Points><DataArray type="Float32" NumberOfComponents="3" format="appended" offset="{offs[0]}"/></Points>\n'
              f'<Cells><DataArray type="Int32" Name="connectivity" format="appended" offset="{offs[1]}"/>\n'
              f'<DataArray type="Int32" Name="offsets" format="appended" offset="{offs[2]}"/>\n'
              f'<DataArray type="UInt8" Name="types" format="appended" offset="{offs[3]}"/></Cells>\n'
              f'</Piece></UnstructuredGrid>\n<AppendedData encoding="raw">\n_')
    with open(path, "wb") as f:
        f.write(header.encode())
        for b in blocks:
            f.write(np.uint32(len(b)).tobytes())
            f.write(b)
        f.write(b"\n</AppendedData>\n</VTKFile>\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("branch")
    ap.add_argument("model")
    ap.add_argument("parts")
    ap.add_argument("out")
    ap.add_argument("--frames", type=int, default=16)
    ap.add_argument("--scale", type=float, default=0.02)
    a = ap.parse_args()
    if not (2 <= a.frames <= 1000) or not (0 < a.scale < 1):
        fail("--frames must be 2 to 1000 and --scale in (0, 1) m")
    for p in (a.branch, a.model):
        if not os.path.isfile(p):
            fail(f"{p}: no such file")
    if not os.path.isdir(a.out):
        fail(f"{a.out}: the output directory does not exist")
    with h5py.File(a.model, "r") as m:
        names = strings(m["state_names"])
        bodies = sorted(m["flexible"].keys()) if "flexible" in m else []
    with h5py.File(a.branch, "r") as f:
        g = f.get("branches/equilibria/special")
        if g is None:
            fail(f"{a.branch}: no special points")
        labels, u, q = strings(g["label"]), g["u"][()], g["mode_real"][()] + 1j * g["mode_imag"][()]
        omega = g["omega"][()]
    if u.shape[1:] != (len(names),) or q.shape != u.shape:
        fail(f"{a.branch}: special points of {u.shape[1:]} states do not fit {a.model} ({len(names)})")
    meshes = {}
    for b in bodies:
        path = os.path.join(a.parts, f"{b}.modes.vtkhdf")
        if not os.path.isfile(path):
            fail(f"{path}: no such file (shimmy-reduce writes it beside the mode set)")
        with h5py.File(path, "r") as v:
            h = v["VTKHDF"]
            modes = sorted(k for k in h["PointData"].keys() if k.startswith("mode_"))
            neta = sum(1 for n in names if n.startswith(f"{b}.eta") and not n.startswith(f"{b}.eta_dot"))
            if len(modes) != neta:
                fail(f"{path}: {len(modes)} mode shapes, but body '{b}' has {neta} modal coordinates")
            meshes[b] = (h["Points"][()], np.stack([h["PointData"][k][()] for k in modes], axis=2),
                         h["Connectivity"][()], h["Offsets"][()][1:], h["Types"][()])
    hopf = [k for k, lab in enumerate(labels) if lab == "HB"]
    if not hopf:
        fail(f"{a.branch}: no Hopf point")
    for n, k in enumerate(hopf, 1):
        uk, qk = u[k], q[k]
        # Shapes of every body, in metres, before scaling.
        shapes, base, deform = {}, {}, {}
        for b, (X, phi, *_cells) in meshes.items():
            i = names.index(f"{b}.r_x")
            r, e = uk[i:i + 3], uk[i + 3:i + 7]
            dr, de = qk[i:i + 3], qk[i + 3:i + 7]
            ie = names.index(f"{b}.eta1")
            eta, deta = uk[ie:ie + phi.shape[2]], qk[ie:ie + phi.shape[2]]
            R = rotation_matrix(e)
            local = X + phi @ eta
            dth = small_rotation(e, de)
            x0 = r + local @ R.T
            elastic = (phi @ deta) @ R.T
            shapes[b] = dr + np.cross(dth, local @ R.T) + elastic
            base[b] = x0
            deform[b] = np.abs(elastic).max()
        big = max(np.abs(s).max() for s in shapes.values())
        if not big > 0:
            fail(f"{a.branch}: the mode of Hopf point {n} does not move the flexible parts")
        amp = a.scale / big
        folder = os.path.join(a.out, f"hopf_{n}")
        os.makedirs(folder, exist_ok=True)
        entries = []
        for f_ in range(a.frames):
            phase = 2 * math.pi * f_ / a.frames
            t = phase / omega[k]
            for b, (X, phi, conn, offs, types) in meshes.items():
                x = base[b] + amp * np.real(shapes[b] * np.exp(1j * phase))
                name = f"{b}_{f_:03d}.vtu"
                write_vtu(os.path.join(folder, name), x, conn, offs, types)
                entries.append(f'<DataSet timestep="{t:.6g}" part="{bodies.index(b)}" file="hopf_{n}/{name}"/>')
        pvd = os.path.join(a.out, f"hopf_{n}.pvd")
        def write_pvd(tmp):
            with open(tmp, "w") as f:
                f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n<Collection>\n')
                f.write("\n".join(entries) + "\n</Collection>\n</VTKFile>\n")

        atomic(pvd, write_pvd)
        # The dominant motions: the largest rigid (per body, translation in m and rotation
        # times 0.235 m) and modal components of the mode.
        comps = []
        for b in sorted(set(n_.split(".")[0] for n_ in names if n_.endswith(".r_x"))):
            i = names.index(f"{b}.r_x")
            e, de = uk[i + 3:i + 7], qk[i + 3:i + 7]
            dth = small_rotation(e, de)
            for c, ax in enumerate("xyz"):
                comps.append((abs(qk[i + c]), f"{b} translation along {ax}"))
                comps.append((abs(dth[c]) * 0.235, f"{b} rotation about {ax}"))
        comps.sort(reverse=True)
        with open(os.path.join(a.out, f"hopf_{n}_motions.txt"), "w") as f:
            f.write(f"Hopf point {n}: {omega[k] / (2 * math.pi):.4g} Hz; largest motions (m at the wheel):\n")
            for mag, what in comps[:6]:
                f.write(f"  {what}: {mag / comps[0][0]:.3f}\n")
            f.write("elastic deformation (largest nodal displacement, relative to the largest motion above):\n")
            for b in sorted(deform, key=deform.get, reverse=True):
                f.write(f"  {b}: {deform[b] / comps[0][0]:.3f}\n")
        print(f"wrote {pvd} ({a.frames} frames over one period of {omega[k] / (2 * math.pi):.4g} Hz) and "
              f"hopf_{n}_motions.txt: {comps[0][1]}, {comps[1][1]}")


if __name__ == "__main__":
    main()
