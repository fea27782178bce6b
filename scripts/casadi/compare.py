"""crane's generated dynamics against CasADi's generated C, side by side.

Reads the model file, builds the same dynamics in CasADi SX (`x' = [q'; M^-1 (S u - C q' - G
- d)]`, `A = dx'/dx`, `B = dx'/du`, the parameters an input as in crane's functions),
generates C for every variant (how `M^-1` is formed, CasADi's `cse` on or off), compiles each
with `gcc -O3 -march=native` (no fast-math) into `harness.c`, checks its outputs against
`crane eval` on the bench's points (relative 1e-12 of each quantity's largest entry), times
it, and prints a table next to crane's criterion estimates of the same run.

Run through `compare.sh`, which builds crane, runs the bench and calls this with the paths.
"""

import argparse
import json
import os
import re
import statistics
import struct
import subprocess
import sys

import casadi as ca
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import model as crane_model  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
MASK = (1 << 64) - 1


class SplitMix64:
    """crane_math::random::SplitMix64, bit for bit."""

    def __init__(self, seed):
        self.state = seed

    def next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)

    def uniform(self):
        return (self.next_u64() >> 11) / float(1 << 53)

    def range(self, lo, hi):
        return lo + (hi - lo) * self.uniform()


def bench_points(model, n=64, seed=2024):
    """The points of `benches/dynamics.rs`: `random_state` (coordinates uniform in their
    declared ranges, velocities in [-1, 1)) then u uniform in [-5, 5)."""
    rng = SplitMix64(seed)
    pts = []
    for _ in range(n):
        x = []
        for i in range(2 * model.nq):
            lo, hi = model.ranges[i // 2] if i % 2 == 0 else (-1.0, 1.0)
            x.append(rng.range(lo, hi))
        u = [rng.range(-5.0, 5.0) for _ in range(model.nu)]
        pts.append((x, u))
    return pts


def crane_eval(crane, key, pts, work):
    cases = os.path.join(work, "cases.json")
    with open(cases, "w") as f:
        json.dump([{"x": x, "u": u} for x, u in pts], f)
    out = subprocess.run([crane, "eval", "--model", key, "--cases", cases],
                         check=True, capture_output=True, text=True).stdout
    res = json.loads(out)
    # serde_json's default float parsing may be one ulp off the shortest representation it
    # is given, so the echo is compared to a few ulps, not bit for bit.
    for (x, u), r in zip(pts, res):
        if any(abs(a - b) > 4e-16 * max(abs(b), 1e-300) for a, b in zip(r["x"] + r["u"], x + u)):
            raise SystemExit("crane eval echoed other points than the ones generated here")
    return res


def functions(model, symbolic_params):
    """Every variant: name -> (linearize, xdot) CasADi Functions of (p, x, u)."""
    p, x, u, variants, (M, r, interleave) = crane_model.dynamics(model, symbolic_params)
    out = {}
    for cse in (False, True):
        opts = {"cse": cse}
        tag = "cse" if cse else "plain"
        for how, xdot in variants.items():
            lin = ca.Function("lin", [p, x, u], [xdot, ca.jacobian(xdot, x), ca.jacobian(xdot, u)], opts)
            xd = ca.Function("xd", [p, x, u], [xdot], opts)
            out["%s/%s" % (how, tag)] = (lin, xd)
        xdot, A, B = crane_model.tangent_linearization(x, u, M, r, interleave)
        lin = ca.Function("lin", [p, x, u], [xdot, A, B], opts)
        xd = ca.Function("xd", [p, x, u], [xdot], opts)
        out["ldl-tangent/%s" % tag] = (lin, xd)
    return out


def generate(fn, name, work):
    """Writes `fn` as `work/name.c` and `name.h`."""
    cg = ca.CodeGenerator("%s.c" % name, {"with_header": True})
    cg.add(fn)
    cg.generate(work + os.sep)


def build(fn, name, work, npar, nx, nu, npts, cflags, suffix=""):
    """Compiles the generated `name.c` with the harness; the executable's path."""
    cname = "%s.c" % name
    exe = os.path.join(work, name + suffix)
    obj = exe + ".o"
    subprocess.run(["gcc", *cflags, "-c", os.path.join(work, cname), "-o", obj], check=True)
    subprocess.run(["gcc", *cflags, "-DFN=%s" % fn.name(), '-DFN_HEADER="%s.h"' % name,
                    "-DNPAR=%d" % npar, "-DNSTATE=%d" % nx, "-DNIN=%d" % nu,
                    "-DNPOINTS=%d" % npts, "-I", work, os.path.join(HERE, "harness.c"),
                    obj, "-o", exe, "-lm"], check=True)
    return exe


def check(exe, fn, points_bin, work, expected, npts):
    """Largest relative difference to crane over the points: per output and point,
    max |casadi - crane| / max(max |crane|, tiny)."""
    out = os.path.join(work, "out.bin")
    subprocess.run([exe, points_bin, "check", out], check=True)
    data = np.fromfile(out)
    k = 0
    worst = 0.0
    for pt in range(npts):
        for i in range(fn.n_out()):
            sp = fn.sparsity_out(i)
            vals = data[k:k + sp.nnz()]
            k += sp.nnz()
            dense = np.array(ca.DM(sp, vals).full())
            ref = np.array(expected[pt][i], dtype=float).reshape(dense.shape)
            scale = max(np.abs(ref).max(), 1e-300)
            worst = max(worst, np.abs(dense - ref).max() / scale)
    if k != data.size:
        raise SystemExit("unexpected output size from %s" % exe)
    return worst


def time_exe(exe, points_bin, calls, rounds):
    out = subprocess.run([exe, points_bin, "time", str(calls), str(rounds)],
                         check=True, capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1])


def instructions(cmd):
    """Instructions executed by `cmd` under callgrind."""
    r = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", *cmd],
                       capture_output=True, text=True)
    m = re.search(r"Collected\s*:\s*(\d+)", r.stderr)
    if r.returncode != 0 or not m:
        raise SystemExit("callgrind failed on %s:\n%s" % (cmd, r.stderr[-2000:]))
    return int(m.group(1))


def per_call(cmd_for, n):
    """Instructions per call: (count(n) - count(0)) / n."""
    return (instructions(cmd_for(n)) - instructions(cmd_for(0))) / n


def criterion(dir_, group, function):
    """The median of criterion's last run of `group/function` (criterion writes the function
    id with `/` as `_`)."""
    path = os.path.join(dir_, group, function.replace("/", "_"), "new", "estimates.json")
    try:
        with open(path) as f:
            return json.load(f)["median"]["point_estimate"]
    except FileNotFoundError:
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model-file", default="model/tower_crane.ron")
    ap.add_argument("--key", default="tower")
    ap.add_argument("--crane", default="target/release/crane")
    ap.add_argument("--criterion", default="target/criterion")
    ap.add_argument("--work", default="target/casadi")
    ap.add_argument("--calls", type=int, default=200000)
    ap.add_argument("--rounds", type=int, default=21)
    ap.add_argument("--driver", help="crane's `examples/dynamics_loop` executable: crane timed "
                    "by the same loop as CasADi's code, alternately with CasADi's best")
    ap.add_argument("--callgrind", action="store_true",
                    help="also count instructions per call with callgrind (needs --driver)")
    ap.add_argument("--constant-params", action="store_true",
                    help="also build CasADi with the parameters folded in as constants "
                         "(a different function from crane's, shown for information)")
    ap.add_argument("--json", help="write the results here as JSON")
    a = ap.parse_args()

    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    model = crane_model.Model(a.model_file)
    pts = bench_points(model)
    npts, nx, nu, npar = len(pts), 2 * model.nq, model.nu, len(model.params)
    pvals = [v for _, v in model.params]
    points_bin = os.path.join(work, "points.bin")
    with open(points_bin, "wb") as f:
        for x, u in pts:
            f.write(struct.pack("<%dd" % (npar + nx + nu), *pvals, *x, *u))
    ev = crane_eval(a.crane, a.key, pts, work)
    expect_lin = [(r["xdot"], r["A"], r["B"]) for r in ev]
    expect_xd = [(r["xdot"],) for r in ev]

    cflags = ["-O3", "-march=native", "-fno-fast-math"]
    sets = [("", True)] + ([("const-params/", False)] if a.constant_params else [])
    rows = []
    for prefix, symbolic in sets:
        for name, (lin, xd) in functions(model, symbolic).items():
            for what, fn, expect in (("linearize", lin, expect_lin), ("xdot", xd, expect_xd)):
                tag = re.sub(r"\W", "_", prefix + name + "_" + what)
                generate(fn, tag, work)
                exe = build(fn, tag, work, npar, nx, nu, npts, cflags)
                err = check(exe, fn, points_bin, work, expect, npts)
                if err > 1e-12:
                    raise SystemExit("%s%s %s differs from crane eval: %.3g" % (prefix, name, what, err))
                med, best = time_exe(exe, points_bin, a.calls, a.rounds)
                ins = None
                if a.callgrind:
                    # valgrind does not decode AVX-512: counted on an AVX2 + FMA build.
                    cexe = build(fn, tag, work, npar, nx, nu, npts, cflags + ["-mno-avx512f"], "_avx2")
                    ins = per_call(lambda n: [cexe, points_bin, "count", str(n)], 20000)
                rows.append(dict(variant=prefix + name, what=what, ns=med, ns_min=best, exe=exe,
                                 instructions=ins, rel_err=err, ops=fn.n_instructions()))
                print("  %-28s %-9s %7.1f ns (min %6.1f)%s  max rel. diff %.1e" % (
                    prefix + name, what, med, best,
                    "  %6.0f instr" % ins if ins else "", err), file=sys.stderr)

    crane_ns = {w: criterion(a.criterion, "dynamics", "generated/" + w) for w in ("linearize", "xdot")}
    crane_ins = {}
    if a.callgrind:
        for w in ("linearize", "xdot"):
            crane_ins[w] = per_call(lambda n: [a.driver, w, str(n)], 20000)
    same = {}
    if a.driver:
        # The same timing loop for both, alternating, three times. On a machine shared with
        # other work the smallest round is the steadiest figure (the medians follow the load).
        for w in ("linearize", "xdot"):
            best = min((r for r in rows if r["what"] == w
                        and not r["variant"].startswith("const-params/")), key=lambda r: r["ns_min"])
            cr, cc = [], []
            for _ in range(3):
                out = subprocess.run([a.driver, w, str(a.calls), str(a.rounds)], check=True,
                                     capture_output=True, text=True).stdout.split()
                cr.append((float(out[0]), float(out[1])))
                cc.append(time_exe(best["exe"], points_bin, a.calls, a.rounds))
            same[w] = (min(c[0] for c in cr), min(c[1] for c in cr),
                       min(c[0] for c in cc), min(c[1] for c in cc), best["variant"])

    print()
    print("| | crane (criterion median) | CasADi best by its smallest round (median, min, variant) | ratio of medians | crane instr. | CasADi instr. (same variant) | ratio |")
    print("|---|---|---|---|---|---|---|")
    summary = {}
    for w in ("linearize", "xdot"):
        cand = [r for r in rows if r["what"] == w and not r["variant"].startswith("const-params/")]
        best = min(cand, key=lambda r: r["ns_min"])
        c = crane_ns[w]
        ratio = c / best["ns"] if c else float("nan")
        ci = crane_ins.get(w)
        bi = best["instructions"]
        print("| `%s` | %s | %.1f ns, min %.1f (%s) | %s | %s | %s | %s |" % (
            w, "%.1f ns" % c if c else "n/a (run the bench)", best["ns"], best["ns_min"], best["variant"],
            "%.2f" % ratio if c else "n/a",
            "%.0f" % ci if ci else "", "%.0f" % bi if bi else "",
            "%.2f" % (ci / bi) if ci and bi else ""))
        summary[w] = dict(crane_ns=c, casadi=best, ratio=ratio, crane_instructions=ci)
    print()
    print("Every CasADi variant (ns/call median of %d rounds of %d calls; `ops`: CasADi's "
          "instruction count of the function):" % (a.rounds, a.calls))
    print()
    print("| variant | function | ns/call | min | instructions/call | ops | max rel. diff to crane |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %s | %.1f | %.1f | %s | %d | %.1e |" % (
            r["variant"], r["what"], r["ns"], r["ns_min"],
            "%.0f" % r["instructions"] if r["instructions"] else "", r["ops"], r["rel_err"]))
    if same:
        print()
        print("Timed by the same loop (%d rounds of %d calls, three alternating runs; the "
              "smallest median and the smallest round):" % (a.rounds, a.calls))
        print()
        print("| | crane median | CasADi best median (variant) | ratio | crane min | CasADi min | ratio |")
        print("|---|---|---|---|---|---|---|")
        for w, (c, cm, k, km, v) in same.items():
            print("| `%s` | %.1f ns | %.1f ns (%s) | %.2f | %.1f ns | %.1f ns | %.2f |" % (
                w, c, k, v, c / k, cm, km, cm / km))
            summary[w]["same_loop"] = dict(crane_ns=c, casadi_ns=k, crane_min=cm, casadi_min=km,
                                           variant=v, ratio=c / k, ratio_min=cm / km)
    for r in rows:
        r.pop("exe")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dict(rows=rows, summary=summary), f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
