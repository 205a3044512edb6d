#!/usr/bin/python3
"""Run Debian's AUTO-07p on two benchmark problems and print machine-readable results.

Usage:
  run_auto.sh ab B [options]                 (B in 14..18; continuation in D)
  run_auto.sh brusselator N [DSMAX] [options] (n = 2N states; continuation in B)

Options:
  --jac 0|1     Brusselator: finite-difference (0) or analytic (1, default) Jacobian.
                (ab always uses JAC=0 as in the stock demo.)
  --ds X        initial step (default: ab 0.1 as in the demo, brusselator 0.01)
  --dsmax X     maximum step (default: ab 0.05 as in the demo, brusselator 0.05)
  --nmx M       maximum number of points (default: ab 400, brusselator 5000)
  --raw-norm    Brusselator: use AUTO's unweighted arclength norm (THU=1) instead of
                the default THU_i = 1/NDIM (an RMS-type norm, N-independent step count).
  --keep        keep the temporary run directory (its path is printed on stderr)

Output lines (stdout):
  special <TY> <par> [key=value ...]   every detected special point (HB, LP, BP, ...)
  end <TY> <par>                       the terminating point (UZ = user stop, EP, MX)
  steps <n>        continuation steps = |PT| of the last point - 1 (PT 1 is the start)
  seconds <t>      wall time of the AUTO executable run only (compilation excluded)
  ms_per_step <x>  1000 * seconds / steps
  plus informational lines (problem, ndim, jac, ds, dsmax, auto_total_time, exact_hb,
  hb_found, hb_exact, hb_max_abs_err, hb_missed) -- see README.md.
"""
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
AUTO_DIR = os.environ.get("AUTO_DIR", "/usr/lib/auto-07p")
FC = os.environ.get("FC", "gfortran")
# same flags as $AUTO_DIR/cmds/cmds.make (Debian build)
FFLAGS = ["-g", "-O2", "-fPIC", "-std=legacy", "-fopenmp"]

# AUTO-07p point type codes (fort.7 / b-file "TY" column)
TYPES = {1: "BP", 2: "LP", 3: "HB", 4: "RG", -4: "UZ", 5: "LP", 6: "BP", 7: "PD",
         8: "TR", 9: "EP", -9: "MX", 0: "--"}


def die(msg, code=2):
    sys.stderr.write("run_auto: error: %s\n" % msg)
    sys.exit(code)


def check_auto():
    libs = os.path.join(AUTO_DIR, "lib")
    objs = [f for f in os.listdir(libs) if f.endswith(".o")] if os.path.isdir(libs) else []
    if not objs or not os.path.exists(os.path.join(libs, "main.o")):
        die("AUTO-07p not found: no object files in %s (install the Debian package "
            "'auto-07p' or set AUTO_DIR)" % libs)
    if shutil.which(FC) is None:
        die("Fortran compiler '%s' not found (needed to build the AUTO equation file)" % FC)
    return sorted(os.path.join(libs, f) for f in objs)


def build(workdir, name, objs):
    src = os.path.join(HERE, name + ".f90")
    shutil.copy(src, workdir)
    cmds = [[FC] + FFLAGS + ["-c", name + ".f90", "-o", name + ".o"],
            [FC] + FFLAGS + [name + ".o"] + objs + ["-o", name + ".exe"]]
    for c in cmds:
        p = subprocess.run(c, cwd=workdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           universal_newlines=True)
        if p.returncode != 0:
            die("compilation failed:\n  %s\n%s" % (" ".join(c), p.stdout))
    return os.path.join(workdir, name + ".exe")


def run_exe(workdir, exe, constants):
    cfile = os.path.join(workdir, "c.run")
    with open(cfile, "w") as f:
        f.write(constants)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    with open(cfile) as fin:
        t0 = time.perf_counter()
        p = subprocess.run([exe], cwd=workdir, stdin=fin, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, universal_newlines=True, env=env)
        t1 = time.perf_counter()
    with open(os.path.join(workdir, "stdout.txt"), "w") as f:
        f.write(p.stdout)
    if p.returncode != 0 or "Error" in p.stdout:
        die("AUTO run failed (exit code %d):\n%s\n%s" % (p.returncode, p.stdout[-3000:],
                                                         p.stderr[-3000:]))
    return t1 - t0, p.stdout


def parse_b(workdir):
    """Rows of fort.7: (BR, PT, TY, LAB, PAR(ICP1))."""
    path = os.path.join(workdir, "fort.7")
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        for line in f:
            tok = line.split()
            if len(tok) < 5 or tok[0] == "0":
                continue
            try:
                rows.append((int(tok[0]), int(tok[1]), int(tok[2]), int(tok[3]),
                             float(tok[4].replace("D", "E"))))
            except ValueError:
                continue
    return rows


def parse_s_par(workdir):
    """Map label -> PAR array (1-based list) from fort.8."""
    path = os.path.join(workdir, "fort.8")
    out = {}
    if not os.path.exists(path):
        return out
    with open(path) as f:
        lines = f.readlines()
    i = 0
    while i < len(lines):
        h = lines[i].split()
        if len(h) < 12:
            i += 1
            continue
        lab, nrowpr, npar = int(h[3]), int(h[8]), int(h[11])
        block = lines[i + 1:i + 1 + nrowpr]
        nums = " ".join(block).replace("D", "E").split()
        out[lab] = [None] + [float(x) for x in nums[-npar:]]
        i += 1 + nrowpr
    return out


def report(workdir, seconds, stdout, want_period=True):
    rows = parse_b(workdir)
    if not rows:
        die("AUTO produced no branch output (fort.7 empty)")
    pars = parse_s_par(workdir)
    specials = []
    for br, pt, ty, lab, par in rows:
        name = TYPES.get(ty, str(ty))
        if lab == 0 or name in ("EP", "UZ", "MX", "RG"):
            continue
        extra = ""
        if name == "HB" and want_period and lab in pars and len(pars[lab]) > 11:
            T = pars[lab][11]
            if T and T > 0:
                extra = " period=%.8g omega=%.8g" % (T, 2 * math.pi / T)
        print("special %s %.10g%s pt=%d" % (name, par, extra, abs(pt)))
        specials.append((name, par))
    last = rows[-1]
    print("end %s %.10g" % (TYPES.get(last[2], str(last[2])), last[4]))
    steps = abs(last[1]) - 1
    print("steps %d" % steps)
    print("seconds %.4f" % seconds)
    print("ms_per_step %.4f" % (1000.0 * seconds / max(steps, 1)))
    m = re.search(r"Total Time\s+([0-9.Ee+-]+)", stdout)
    if m:
        print("auto_total_time %s" % m.group(1))
    return specials, TYPES.get(last[2], "")


def parse_opts(args):
    opts = {"jac": 1, "ds": None, "dsmax": None, "nmx": None, "raw": False, "keep": False}
    pos = []
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("--jac", "--ds", "--dsmax", "--nmx"):
            if i + 1 >= len(args):
                die("option %s needs a value" % a)
            v = args[i + 1]
            key = a[2:]
            opts[key] = int(v) if key in ("jac", "nmx") else float(v)
            i += 2
        elif a == "--raw-norm":
            opts["raw"] = True
            i += 1
        elif a == "--keep":
            opts["keep"] = True
            i += 1
        elif a in ("-h", "--help"):
            print(__doc__)
            sys.exit(0)
        else:
            pos.append(a)
            i += 1
    return pos, opts


def constants_ab(B, ds, dsmax, nmx):
    with open(os.path.join(HERE, "c.ab.template")) as f:
        c = f.read()
    c = c.replace("@B@", repr(float(B)))
    c = re.sub(r"DS  =\s*[0-9.eE+-]+", "DS  = %r" % ds, c)
    c = re.sub(r"DSMAX=\s*[0-9.eE+-]+", "DSMAX= %r" % dsmax, c)
    c = re.sub(r"NMX=\s*\d+", "NMX= %d" % nmx, c)
    c = re.sub(r"NPR=\s*\d+", "NPR= %d" % nmx, c)
    return c


def constants_bru(ndim, jac, ds, dsmax, nmx, raw):
    """Old-style (positional) AUTO constants file: the keyword format limits a
    dictionary such as THU to ~2000 characters, too short for NDIM=800."""
    L = ["%d 1 0 1" % ndim,                       # NDIM IPS IRS ILP
         "1 1",                                    # NICP ICP(1)=1 (PAR(1)=B)
         "50 4 3 1 1 0 0 0",                       # NTST NCOL IAD ISP ISW IPLT NBC NINT
         "%d 4.0 12.5 0.0 1.0e6" % nmx,            # NMX RL0 RL1 A0 A1
         "%d 10 2 8 5 3 %d" % (nmx, jac),          # NPR MXBF IID ITMX ITNW NWTN JAC
         "1e-7 1e-7 1e-5",                         # EPSL EPSU EPSS
         "%r 1e-4 %r 1" % (ds, dsmax),             # DS DSMIN DSMAX IADS
         "1", "11 0.0"]                            # NTHL; THL(11)=0 (period)
    if raw:
        L.append("0")                              # NTHU=0 -> all weights 1
    else:
        L.append(str(ndim))
        L += ["%d %.17g" % (i, 1.0 / ndim) for i in range(1, ndim + 1)]
    L += ["1", "-1 12.0"]                          # NUZR; stop (negative index) at B=12
    return "\n".join(L) + "\n"


def main():
    if len(sys.argv) < 3:
        sys.stderr.write(__doc__)
        sys.exit(1)
    problem = sys.argv[1]
    pos, opts = parse_opts(sys.argv[2:])
    objs = check_auto()
    workdir = tempfile.mkdtemp(prefix="auto07p_%s_" % problem)
    try:
        if problem == "ab":
            if len(pos) != 1:
                die("usage: run_auto.sh ab B")
            B = float(pos[0])
            ds = opts["ds"] if opts["ds"] is not None else 0.1
            dsmax = opts["dsmax"] if opts["dsmax"] is not None else 0.05
            nmx = opts["nmx"] or 400
            exe = build(workdir, "ab", objs)
            print("problem ab B=%g beta=3 ndim=2 jac=0 ds=%g dsmax=%g" % (B, ds, dsmax))
            secs, out = run_exe(workdir, exe, constants_ab(B, ds, dsmax, nmx))
            _, last = report(workdir, secs, out)
        elif problem in ("brusselator", "bru"):
            if len(pos) not in (1, 2):
                die("usage: run_auto.sh brusselator N [DSMAX]")
            N = int(pos[0])
            if N < 2:
                die("N must be >= 2")
            dsmax = float(pos[1]) if len(pos) == 2 else (opts["dsmax"] or 0.05)
            ds = opts["ds"] if opts["ds"] is not None else min(0.01, dsmax)
            nmx = opts["nmx"] or 5000
            jac = opts["jac"]
            exe = build(workdir, "bru", objs)
            print("problem brusselator N=%d ndim=%d jac=%d ds=%g dsmax=%g norm=%s"
                  % (N, 2 * N, jac, ds, dsmax, "raw" if opts["raw"] else "rms"))
            secs, out = run_exe(workdir, exe,
                                constants_bru(2 * N, jac, ds, dsmax, nmx, opts["raw"]))
            specials, last = report(workdir, secs, out)
            # compare with the exact Hopf values B_k = 1 + A^2 + (du+dv) 4 sin^2(k pi/(2(N+1)))
            A = 2.0
            h2 = (N + 1) ** 2
            exact = []
            k = 1
            while True:
                bk = 1 + A * A + (0.006 + 0.002) * h2 * 4 * math.sin(k * math.pi / (2 * (N + 1))) ** 2
                if bk > 12.0 or k > N:
                    break
                if bk >= 4.5:
                    exact.append((k, bk))
                k += 1
            found = sorted(p for t, p in specials if t == "HB")
            for k, bk in exact:
                print("exact_hb %d %.10g" % (k, bk))
            missed, errs = [], []
            for k, bk in exact:
                d = min((abs(f - bk) for f in found), default=float("inf"))
                if d > 1e-3:
                    missed.append(k)
                else:
                    errs.append(d)
            print("hb_found %d" % len(found))
            print("hb_exact %d" % len(exact))
            print("hb_max_abs_err %.3g" % (max(errs) if errs else float("nan")))
            print("hb_missed %s" % (",".join(map(str, missed)) if missed else "none"))
        else:
            die("unknown problem '%s' (use ab or brusselator)" % problem, 1)
        if last == "MX":
            die("AUTO terminated abnormally (MX: no convergence) -- results above are partial", 3)
    finally:
        if opts["keep"]:
            sys.stderr.write("run_auto: run directory kept: %s\n" % workdir)
        else:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:  # e.g. output piped into `head`
        sys.stdout = open(os.devnull, "w")
        sys.exit(1)
