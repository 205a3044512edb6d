#!/usr/bin/python3
"""Pictures of a shimmy branch file (schema shimmy.branch, docs/schema.md).

    shimmy_plot.py OUT.h5 [--state NAME] [--describe]
    shimmy_plot.py --history simulate.csv

writes next to OUT.h5, each as PNG and SVG (a curve file: the curves only; its
equilibrium branch is the one `continue` draws):
  OUT_diagram       bifurcation diagram against the continued parameter: the growth rate
                    of the least stable mode (rightmost Re lambda, 1/s) and its frequency
                    (Hz), or with --state a named state; stable solid, unstable dashed,
                    special points labelled;
  OUT_eigenvalues   eigenvalue traces: Re(lambda) of the rightmost eigenvalues;
  OUT_curves        for Hopf/fold curves: the curves in the plane of their two parameters,
                    one legend entry per kind of curve, with their codimension-two points.
Every axis carries the unit the branch file holds (model.h5 parameters). With --describe,
each figure's title, axis labels and legend entries are printed as JSON (what the tests
check: the labels come from the data, not from pixels).
"""
import argparse
import json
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


def with_unit(name, units, names):
    unit = units[names.index(name)] if units and name in names else ""
    return f"{name} [{unit}]" if unit else name


def describe(fig):
    out = []
    for ax in fig.axes:
        leg = ax.get_legend()
        out.append({"title": ax.get_title(), "xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                    "legend": [t.get_text() for t in leg.get_texts()] if leg else []})
    return out


def save(fig, stem, suffix, written, described):
    fig.tight_layout()
    for ext in ("png", "svg"):
        path = f"{stem}_{suffix}.{ext}" if suffix else f"{stem}.{ext}"
        fig.savefig(path, dpi=120)
        written.append(path)
    described[suffix or "history"] = describe(fig)


def rightmost(er, ei):
    """Per point: the rightmost eigenvalue's real part and |Im|/2pi (NaN where none)."""
    re = np.full(er.shape[0], np.nan)
    hz = np.full(er.shape[0], np.nan)
    for i in range(er.shape[0]):
        ok = np.isfinite(er[i])
        if ok.any():
            j = np.flatnonzero(ok)[np.argmax(er[i][ok])]
            re[i] = er[i, j]
            hz[i] = abs(ei[i, j]) / (2 * np.pi)
    return re, hz


def stability_lines(ax, p, y, stable, first):
    """Stable stretches solid, unstable dashed, each joined to its neighbour."""
    for s, style in ((True, "-"), (False, "--")):
        yy = np.where(stable == s, y, np.nan)
        for i in np.flatnonzero(stable[1:] != stable[:-1]):
            if stable[i + 1] == s:
                yy[i] = y[i]
        ax.plot(p, yy, style, color="k", lw=1.4, label=("stable" if s else "unstable") if first else None)


def history(path, described):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [line for line in f if not line.startswith("#")]
    with open(path) as f:
        verdict = [line[1:].strip() for line in f if line.startswith("#")]
    data = np.array([[float(x) for x in r.split(",")] for r in rows])
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(data[:, 0], data[:, 1], lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(header[1])
    ax.set_title("Time history: " + (verdict[0].split()[0] if verdict else "unclassified"), fontsize=10)
    ax.grid(alpha=0.3)
    written = []
    save(fig, os.path.splitext(path)[0], "", written, described)
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("branch_file", help="branch file (.h5), or with --history a simulate.csv")
    ap.add_argument("--history", action="store_true", help="plot a time history CSV (t, signal)")
    ap.add_argument("--state", default=None, help="plot this state (name or index) on the diagram")
    ap.add_argument("--describe", action="store_true", help="print each figure's labels as JSON")
    args = ap.parse_args()
    described = {}
    if args.history:
        written = history(args.branch_file, described)
    else:
        written = branch_pictures(args, described)
    if args.describe:
        print(json.dumps(described, indent=1))
    for w in written:
        print(f"wrote {w}")


def branch_pictures(args, described):
    stem = os.path.splitext(args.branch_file)[0]
    written = []
    with h5py.File(args.branch_file, "r") as f:
        if f.attrs.get("schema", b"") not in (b"shimmy.branch", "shimmy.branch"):
            sys.exit(f"shimmy_plot: {args.branch_file} is not a shimmy.branch file")
        state_names = strings(f["state_names"]) if "state_names" in f else []
        units = strings(f["parameter_units"]) if "parameter_units" in f else []
        branches = f["branches"]
        order = attr_strings(branches.attrs["order"])
        eq = [n for n in order if attr_strings(branches[n].attrs["kind"])[0] == "equilibrium"]
        curves = [n for n in order if n not in eq]
        state = None
        if args.state is not None:
            if args.state in state_names:
                state = state_names.index(args.state)
            elif args.state.isdigit():
                state = int(args.state)
            else:
                sys.exit(f"shimmy_plot: --state {args.state}: not a state name of {args.branch_file}"
                         + (f" (e.g. {', '.join(state_names[:4])})" if state_names else ""))
        # A curve file's equilibrium branch is the one `continue` draws: its pictures are
        # not repeated here.
        if eq and not curves:
            equilibrium_pictures(branches, eq, state, state_names, units, stem, written, described)
        if curves:
            curve_picture(branches, curves, units, stem, written, described)
    return written


def equilibrium_pictures(branches, eq, state, state_names, units, stem, written, described):
    if state is None:
        fig_d, (ax_d, ax_f) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    else:
        fig_d, ax_d = plt.subplots(figsize=(7, 4.5))
        ax_f = None
    fig_e, ax_e = plt.subplots(figsize=(7, 4.5))
    traces = 0
    free = None
    for name in eq:
        g = branches[name]
        names = strings(g["parameter_names"])
        free = attr_strings(g.attrs["free_parameters"])[0]
        k = names.index(free)
        p = g["p"][:, k]
        stable = g["stable"][()].astype(bool)
        have_eig = "eigenvalues_real" in g
        er = g["eigenvalues_real"][()] if have_eig else None
        ei = g["eigenvalues_imag"][()] if have_eig else None
        if state is None and have_eig:
            y, hz = rightmost(er, ei)
            stability_lines(ax_d, p, y, stable, name == eq[0])
            ax_f.plot(p, hz, color="tab:blue", lw=1.2)
        elif state is not None:
            y = g["u"][:, state]
            stability_lines(ax_d, p, y, stable, name == eq[0])
        if have_eig:
            n = min(er.shape[1], 12)
            traces = max(traces, n)
            for j in range(n):
                ax_e.plot(p, er[:, j], lw=1.0)
        sp = g["special"]
        labels = strings(sp["label"])
        located = sp["located"][()] if "located" in sp else np.ones(len(labels), dtype=np.uint8)
        bracket = sp["bracket"][()] if "bracket" in sp else None
        for i, lab in enumerate(labels):
            x = sp["p"][i, k]
            if not located[i]:
                # Known only by its bracket: the interval, not a point.
                if bracket is not None:
                    ax_e.axvspan(bracket[i, 0], bracket[i, 1], color="tab:orange", alpha=0.25)
                    ax_e.annotate(lab + "?", (bracket[i, 0], 0), textcoords="offset points", xytext=(2, 4), fontsize=8)
                continue
            yv = 0.0 if state is None else sp["u"][i, state]
            if state is None and lab != "HB":
                # Folds and branch points: a real eigenvalue at zero, on the same axis.
                yv = 0.0
            ax_d.plot([x], [yv], "o", color="tab:red" if lab == "HB" else "tab:blue", ms=5)
            ax_d.annotate(lab, (x, yv), textcoords="offset points", xytext=(4, 4), fontsize=8)
            ax_e.axvline(x, color="0.7", lw=0.8)
            ax_e.annotate(lab, (x, 0), textcoords="offset points", xytext=(2, 4), fontsize=8)
    xlabel = with_unit(free, units, strings(branches[eq[0]]["parameter_names"]))
    if state is None:
        ax_d.axhline(0.0, color="0.5", lw=0.8)
        ax_d.set_ylabel("rightmost Re(lambda) [1/s]")
        ax_d.set_title(f"Stability along the branch in {free}: unstable above zero")
        ax_f.set_xlabel(xlabel)
        ax_f.set_ylabel("its frequency [Hz]")
        ax_f.grid(alpha=0.3)
    else:
        ax_d.set_xlabel(xlabel)
        label = state_names[state] if state < len(state_names) else f"state {state}"
        ax_d.set_ylabel(label)
        ax_d.set_title(f"Bifurcation diagram: {label} against {free}")
    ax_d.legend(loc="best", fontsize=8)
    ax_d.grid(alpha=0.3)
    ax_e.axhline(0.0, color="k", lw=0.8)
    ax_e.set_xlabel(xlabel)
    ax_e.set_ylabel("Re(lambda) [1/s]")
    ax_e.set_title(f"Eigenvalue traces: the {traces} rightmost" if traces else "Eigenvalue traces: none stored")
    ax_e.grid(alpha=0.3)
    save(fig_d, stem, "diagram", written, described)
    save(fig_e, stem, "eigenvalues", written, described)


def curve_picture(branches, curves, units, stem, written, described):
    fig, ax = plt.subplots(figsize=(7, 4.5))
    kinds = {"hopf_curve": ("Hopf curve", "tab:red"), "fold_curve": ("fold curve", "tab:blue")}
    seen = set()
    free = None
    names = None
    for name in curves:
        g = branches[name]
        names = strings(g["parameter_names"])
        free = attr_strings(g.attrs["free_parameters"])
        kind = attr_strings(g.attrs["kind"])[0]
        label, color = kinds.get(kind, (kind, "k"))
        k1, k2 = names.index(free[0]), names.index(free[1])
        ax.plot(g["p"][:, k1], g["p"][:, k2], lw=1.6, color=color, label=None if label in seen else label)
        seen.add(label)
        sp = g["special"]
        for lab, pp in zip(strings(sp["label"]), sp["p"][()]):
            ax.plot([pp[k1]], [pp[k2]], "s", color="k", ms=5)
            ax.annotate(lab, (pp[k1], pp[k2]), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel(with_unit(free[0], units, names))
    ax.set_ylabel(with_unit(free[1], units, names))
    what = " and ".join(sorted({kinds.get(attr_strings(branches[n].attrs["kind"])[0], ("curve",))[0] + "s"
                                for n in curves}))
    ax.set_title(f"{what[0].upper() + what[1:]} in ({free[0]}, {free[1]})")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, stem, "curves", written, described)


if __name__ == "__main__":
    main()
