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
                    one legend entry per kind of curve, with their codimension-two points,
                    and the stable and unstable sides shaded (from the equilibrium branch's
                    stability and the curve points' eigenvalue counts; left blank, with the
                    reason in the title, when a curve stopped inside the plane).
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


def requested_range(f, key):
    """A range option ("lo:hi") of the run that wrote the file (its `options` attribute)."""
    try:
        import tomllib
        text = f.attrs["options"]
        options = tomllib.loads(text.decode() if isinstance(text, bytes) else str(text))
        lo, hi = (float(v) for v in str(options[key]).split(":"))
        return (lo, hi) if lo < hi else None
    except Exception:  # an older file, or no such option: the curves' own extent
        return None


def point(text):
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y (two numbers), found '{text}'")
    return x, y


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("branch_file", help="branch file (.h5), or with --history a simulate.csv")
    ap.add_argument("--history", action="store_true", help="plot a time history CSV (t, signal)")
    ap.add_argument("--state", default=None, help="plot this state (name or index) on the diagram")
    ap.add_argument("--describe", action="store_true", help="print each figure's labels as JSON")
    ap.add_argument("--stable-at", action="append", default=[], metavar="X,Y", type=point,
                    help="print the shaded side of a curve file's plane at (X, Y): stable, unstable or unknown")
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
            curve_picture(branches, curves, units, stem, written, described, eq, args.stable_at,
                          requested_range(f, "second_range"))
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


def boundary_segments(branches, eq_name, curves, k1, k2, unit=""):
    """The curves' segments that bound the stable region. Where a curve holds eigenvalue
    counts, a segment bounds it when its points have no other eigenvalue in the right
    half-plane (`unstable` = 0 at both ends): crossing it turns 0 unstable eigenvalues into
    2 or back, while crossing any other part leaves at least one unstable on both sides.
    Without counts, a whole curve bounds it when the equilibrium branch changes stability
    at the curve's starting point (a pair crossing into a stable or out of a once-unstable
    equilibrium) and not when another pair is already unstable there. Returns (segments as
    (x_a, y_a, x_b, y_b) rows, note) or (None, why the sides cannot be told)."""
    eq = branches[eq_name]
    eq_p, stable = eq["p"][()], eq["stable"][()].astype(bool)
    sp = eq["special"]
    hb = [(int(i), pp) for i, pp, lab in zip(sp["index"][()], sp["p"][()], strings(sp["label"])) if lab == "HB"]
    rows, assumed, seen = [], False, set()
    y0 = eq_p[0, k2]
    span = max(np.ptp(eq_p[:, k1]), abs(y0), 1e-300)
    for name in curves:
        g = branches[name]
        reason = attr_strings(g.attrs.get("stop_reason", b"parameter bound"))[0]
        p = g["p"][()]
        unstable = g["unstable"][()] if "unstable" in g else np.full(len(p), -1)
        # A curve that comes back to the start line at another Hopf point of the branch is
        # the same curve as the one started there: cut it there, and draw such a connection
        # once (the two Hopf points, the same half-plane), so that no crossing counts twice.
        end = len(p)
        for i in range(1, len(p) - 1):
            a, b = p[i, k2] - y0, p[i + 1, k2] - y0
            if a * b > 0 or a == b:
                continue
            x = p[i, k1] + (p[i + 1, k1] - p[i, k1]) * a / (a - b)
            # within the crossing segment: its chord misses the curve by O(step^2)
            tol = 0.5 * abs(p[i + 1, k1] - p[i, k1]) + 1e-4 * span
            other = [j for j, pp in hb if abs(pp[k1] - x) < tol and abs(pp[k1] - p[0, k1]) > 1e-4 * span]
            if other:
                end = i + 2
                p = p[:end].copy()
                p[-1, k1], p[-1, k2] = hb_x(hb, other[0], k1), y0
                unstable = unstable[:end]
                key = (frozenset((round(p[0, k1] / span, 4), round(p[-1, k1] / span, 4))), p[1, k2] > y0)
                if key in seen:
                    p = p[:1]
                seen.add(key)
                break
        if end == len(g["p"]) and reason != "parameter bound":
            return None, f"{name} stopped inside the plane ({reason})"
        if len(p) < 2:
            continue
        if (unstable >= 0).all():
            bounds = (unstable[:-1] == 0) & (unstable[1:] == 0)
        else:
            near = [i for i, pp in hb if np.allclose(pp[[k1, k2]], p[0, [k1, k2]], rtol=1e-6, atol=0)]
            if not near or near[0] + 1 >= len(stable):
                return None, f"{name} does not start at a Hopf point of {eq_name}"
            i = near[0]
            bounds = np.full(len(p) - 1, stable[i] != stable[i + 1])
            assumed = True
        for i in np.flatnonzero(bounds):
            rows.append((p[i, k1], p[i, k2], p[i + 1, k1], p[i + 1, k2]))
    note = (f"sides from the stability of {eq_name} at {attr_strings(g['parameter_names'][()])[k2]} = "
            f"{eq_p[0, k2]:g}" + (f" {unit}" if unit else "") + ("; each curve bounds them as it does there" if assumed else ""))
    return np.array(rows, dtype=float).reshape(-1, 4), note


def hb_x(hb, index, k1):
    return next(pp[k1] for j, pp in hb if j == index)


def crossings(seg, along_x, line, lo, hi):
    """How many segments cross the line x = line (along_x False: y = line) strictly above lo
    and at or below hi, with half-open rules so that a polyline's shared vertex counts once."""
    a, b = (seg[:, 0], seg[:, 2]) if not along_x else (seg[:, 1], seg[:, 3])
    c, d = (seg[:, 1], seg[:, 3]) if not along_x else (seg[:, 0], seg[:, 2])
    hit = (a <= line) != (b <= line)
    t = np.where(hit, (line - a) / np.where(hit, b - a, 1.0), 0.0)
    at = c + t * (d - c)
    lo, hi = min(lo, hi), max(lo, hi)
    return int(np.count_nonzero(hit & (at > lo) & (at <= hi)))


def stable_sides(branches, eq_name, curves, k1, k2, unit=""):
    """A function (x, y) -> True (stable), False (unstable) or None (unknown), from the
    stability of the file's equilibrium branch at the second parameter's start value and
    the parity of boundary crossings on the way from its nearest point; or (None, why)."""
    seg, note = boundary_segments(branches, eq_name, curves, k1, k2, unit)
    if seg is None:
        return None, note
    eq = branches[eq_name]
    px, y0 = eq["p"][:, k1], eq["p"][0, k2]
    stable = eq["stable"][()].astype(bool)
    lo, hi = px.min(), px.max()

    def at(x, y):
        if not lo <= x <= hi:
            return None
        i = int(np.argmin(np.abs(px - x)))
        n = crossings(seg, True, y0, px[i], x) + crossings(seg, False, x, y0, y)
        return bool(stable[i]) != (n % 2 == 1)

    return at, note


def shade_sides(ax, side, x_range, y_range):
    """Stable side green, unstable red, on a grid over the plane (unknown left blank)."""
    xs = np.linspace(*x_range, 240)
    ys = np.linspace(*y_range, 160)
    grid = np.full((ys.size, xs.size), np.nan)
    for j, x in enumerate(xs):
        for i, y in enumerate(ys):
            s = side(x, y)
            if s is not None:
                grid[i, j] = 1.0 if s else 0.0
    cmap = matplotlib.colors.ListedColormap(["#f4b6b6", "#b9e4b9"])
    ax.pcolormesh(xs, ys, grid, cmap=cmap, vmin=0, vmax=1, shading="auto", alpha=0.6, rasterized=True)
    from matplotlib.patches import Patch
    return [Patch(color="#b9e4b9", label="stable side"), Patch(color="#f4b6b6", label="unstable side")]


def curve_picture(branches, curves, units, stem, written, described, eq=None, probes=(), second_range=None):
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
    title = f"{what[0].upper() + what[1:]} in ({free[0]}, {free[1]})"
    k1, k2 = names.index(free[0]), names.index(free[1])
    side, why = (None, "no equilibrium branch in the file") if not eq else stable_sides(
        branches, eq[0], curves, k1, k2, units[k2] if units and len(units) == len(names) else "")
    patches = []
    if side is not None:
        fig.text(0.01, 0.01, why, fontsize=7, color="0.35")
        px = branches[eq[0]]["p"][:, k1]
        ys = np.concatenate([branches[n]["p"][:, k2] for n in curves] + [branches[eq[0]]["p"][:1, k2]])
        y_range = second_range or (ys.min(), ys.max())
        ax.set_xlim(px.min(), px.max())
        ax.set_ylim(*y_range)
        patches = shade_sides(ax, side, (px.min(), px.max()), y_range)
    else:
        title += f"\n(sides not shaded: {why})"
    for x, y in probes:
        s = None if side is None else side(x, y)
        print(f"{free[0]}={x:g} {free[1]}={y:g}: " + ("unknown" if s is None else "stable" if s else "unstable"))
    ax.set_title(title, fontsize=10 if "\n" in title else None)
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + patches, loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    save(fig, stem, "curves", written, described)


if __name__ == "__main__":
    main()
