#!/usr/bin/python3
"""Pictures of a shimmy branch file (schema shimmy.branch, docs/schema.md).

    shimmy_plot.py OUT.h5 [--state K]

writes next to OUT.h5:
  OUT_diagram.png      bifurcation diagram: |u| (or state K) against the continued
                       parameter, stable solid, unstable dashed, special points labelled;
  OUT_eigenvalues.png  eigenvalue traces: Re(lambda) of the rightmost eigenvalues against
                       the parameter, with the special points;
  OUT_curves.png       for Hopf/fold curves: the curves in the plane of their two
                       parameters, with their codimension-two points.
"""
import argparse
import os
import sys

try:
    import h5py
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover - a message for a missing package
    sys.exit(f"shimmy_plot: {e}; install python3-h5py, python3-matplotlib and python3-numpy")


def strings(ds):
    return [s.decode() if isinstance(s, bytes) else str(s) for s in ds[()]]


def attr_strings(a):
    if isinstance(a, (bytes, str)):
        a = [a]
    return [s.decode() if isinstance(s, bytes) else str(s) for s in a]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("branch_file", help="branch file (.h5), or with --history a simulate.csv")
    ap.add_argument("--history", action="store_true", help="plot a time history CSV (t, signal)")
    ap.add_argument("--state", type=int, default=None, help="plot this state component instead of |u|")
    args = ap.parse_args()
    stem = os.path.splitext(args.branch_file)[0]
    if args.history:
        with open(args.branch_file) as f:
            header = f.readline().strip().split(",")
            rows = [l for l in f if not l.startswith("#")]
        with open(args.branch_file) as f:
            verdict = [l[1:].strip() for l in f if l.startswith("#")]
        data = np.array([[float(x) for x in r.split(",")] for r in rows])
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(data[:, 0], data[:, 1], lw=0.8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(header[1])
        ax.set_title("Time history" + (f": {verdict[0]}" if verdict else ""))
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(f"{stem}.png", dpi=120)
        print(f"wrote {stem}.png")
        return
    with h5py.File(args.branch_file, "r") as f:
        if f.attrs.get("schema", b"") not in (b"shimmy.branch", "shimmy.branch"):
            sys.exit(f"shimmy_plot: {args.branch_file} is not a shimmy.branch file")
        branches = f["branches"]
        order = attr_strings(branches.attrs["order"])
        written = []
        eq = [n for n in order if branches[n].attrs["kind"] in (b"equilibrium", "equilibrium")]
        curves = [n for n in order if n not in eq]
        if eq:
            fig_d, ax_d = plt.subplots(figsize=(7, 4.5))
            fig_e, ax_e = plt.subplots(figsize=(7, 4.5))
            for name in eq:
                g = branches[name]
                names = strings(g["parameter_names"])
                free = attr_strings(g.attrs["free_parameters"])[0]
                k = names.index(free)
                p = g["p"][:, k]
                u = g["u"][()]
                y = u[:, args.state] if args.state is not None else np.linalg.norm(u, axis=1)
                stable = g["stable"][()].astype(bool)
                # Draw stable and unstable stretches separately.
                for s, style in ((True, "-"), (False, "--")):
                    yy = np.where(stable == s, y, np.nan)
                    # Join each stretch to its neighbour so the line has no gaps.
                    change = np.flatnonzero(stable[1:] != stable[:-1])
                    for i in change:
                        if stable[i + 1] == s:
                            yy[i] = y[i]
                    ax_d.plot(p, yy, style, color="k", lw=1.4,
                              label=("stable" if s else "unstable") if name == eq[0] else None)
                if "eigenvalues_real" in g:
                    er = g["eigenvalues_real"][()]
                    for j in range(min(er.shape[1], 12)):
                        ax_e.plot(p, er[:, j], lw=1.0)
                sp = g["special"]
                labels = strings(sp["label"])
                if labels:
                    spp = sp["p"][:, k]
                    spu = sp["u"][()]
                    spy = spu[:, args.state] if args.state is not None else np.linalg.norm(spu, axis=1)
                    located = sp["located"][()] if "located" in sp else np.ones(len(labels), dtype=np.uint8)
                    bracket = sp["bracket"][()] if "bracket" in sp else None
                    for i, (lab, x, yv) in enumerate(zip(labels, spp, spy)):
                        if not located[i]:
                            # Known only by its bracket: draw the interval, not a point.
                            if bracket is not None:
                                ax_e.axvspan(bracket[i, 0], bracket[i, 1], color="tab:orange", alpha=0.25)
                                ax_e.annotate(lab + "?", (bracket[i, 0], 0), textcoords="offset points",
                                              xytext=(2, 4), fontsize=8)
                            continue
                        ax_d.plot([x], [yv], "o", color="tab:red" if lab == "HB" else "tab:blue", ms=5)
                        ax_d.annotate(lab, (x, yv), textcoords="offset points", xytext=(4, 4), fontsize=8)
                        ax_e.axvline(x, color="0.7", lw=0.8)
                        ax_e.annotate(lab, (x, 0), textcoords="offset points", xytext=(2, 4), fontsize=8)
            ax_d.set_xlabel(free)
            ax_d.set_ylabel(f"u[{args.state}]" if args.state is not None else "|u|")
            ax_d.set_title("Bifurcation diagram")
            ax_d.legend(loc="best", fontsize=8)
            ax_d.grid(alpha=0.3)
            ax_e.axhline(0.0, color="k", lw=0.8)
            ax_e.set_xlabel(free)
            ax_e.set_ylabel("Re(lambda)")
            ax_e.set_title("Eigenvalue traces (rightmost 12)")
            ax_e.grid(alpha=0.3)
            for fig, suffix in ((fig_d, "diagram"), (fig_e, "eigenvalues")):
                fig.tight_layout()
                path = f"{stem}_{suffix}.png"
                fig.savefig(path, dpi=120)
                written.append(path)
        if curves:
            fig, ax = plt.subplots(figsize=(7, 4.5))
            for name in curves:
                g = branches[name]
                names = strings(g["parameter_names"])
                free = attr_strings(g.attrs["free_parameters"])
                k1, k2 = names.index(free[0]), names.index(free[1])
                ax.plot(g["p"][:, k1], g["p"][:, k2], lw=1.4, label=name)
                sp = g["special"]
                for lab, pp in zip(strings(sp["label"]), sp["p"][()]):
                    ax.plot([pp[k1]], [pp[k2]], "s", color="k", ms=5)
                    ax.annotate(lab, (pp[k1], pp[k2]), textcoords="offset points", xytext=(4, 4), fontsize=8)
            ax.set_xlabel(free[0])
            ax.set_ylabel(free[1])
            ax.set_title("Two-parameter curves")
            ax.legend(loc="best", fontsize=8)
            ax.grid(alpha=0.3)
            fig.tight_layout()
            path = f"{stem}_curves.png"
            fig.savefig(path, dpi=120)
            written.append(path)
    for w in written:
        print(f"wrote {w}")


if __name__ == "__main__":
    main()
