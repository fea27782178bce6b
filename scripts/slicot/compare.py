"""crane's cold Riccati solve against SLICOT's SB02MD on the same equations (BENCHMARKS.md).

Called by compare.sh. Reads the instants that `control_loop export` wrote (Q, then A and S of
every sampling instant of tower test 1), checks SB02MD's solutions (the C harness, calling
slycot's Fortran directly) against crane's (`control_loop cold`), with the residual of each
computed here in numpy, then times both the same way (rounds of CALLS solves, alternating)
and SLICOT once more through slycot's Python function, as a notebook user would call it.
"""

import argparse
import json
import subprocess
import timeit

import numpy as np

N = 8


def load_instants(path):
    raw = np.fromfile(path, dtype="<f8")
    n = int(raw[0])
    q = raw[1 : 1 + N * N].reshape(N, N, order="F")
    rest = raw[1 + N * N :].reshape(n, 2, N * N)
    a = rest[:, 0, :].reshape(n, N, N).transpose(0, 2, 1)
    s = rest[:, 1, :].reshape(n, N, N).transpose(0, 2, 1)
    return q, a, s


def residual(a, s, q, x):
    f = a.T @ x + x @ a + q - x @ s @ x
    return np.linalg.norm(f) / max(np.linalg.norm(q), np.linalg.norm(a.T @ x + x @ a), 1e-300)


def timing(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.split()
    return float(out[1]), float(out[3])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--driver", required=True)
    ap.add_argument("--harness", required=True)
    ap.add_argument("--lib", required=True)
    ap.add_argument("--pylib", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--calls", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=21)
    ap.add_argument("--alternations", type=int, default=3)
    ap.add_argument("--json")
    args = ap.parse_args()

    inst = f"{args.work}/instants.bin"
    subprocess.run([args.driver, "export", inst], check=True)
    q, a, s = load_instants(inst)
    n = len(a)
    order = [(37 * k) % n for k in range(n)]

    # Solutions: SLICOT's (X only) and crane's (residual, abscissa, P per solve).
    subprocess.run(
        [args.harness, args.pylib, args.lib, inst, "check", str(n), f"{args.work}/slicot.bin"],
        check=True,
    )
    xs = np.fromfile(f"{args.work}/slicot.bin", dtype="<f8").reshape(n, N, N).transpose(0, 2, 1)
    subprocess.run([args.driver, "cold", str(n), f"{args.work}/crane.bin"], check=True)
    crane = np.fromfile(f"{args.work}/crane.bin", dtype="<f8").reshape(n, 2 + N * N)
    xc = crane[:, 2:].reshape(n, N, N).transpose(0, 2, 1)
    diff = max(np.linalg.norm(xc[k] - xs[k]) / np.linalg.norm(xs[k]) for k in range(n))
    res_c = [residual(a[i], s[i], q, xc[k]) for k, i in enumerate(order)]
    res_s = [residual(a[i], s[i], q, xs[k]) for k, i in enumerate(order)]
    stable = all(
        np.linalg.eigvals(a[i] - s[i] @ xc[k]).real.max() < 0 for k, i in enumerate(order)
    )

    # SLICOT as a Python user calls it (slycot's wrapper: argument checks, copies, workspace).
    import slycot

    k = [0]

    def py_call():
        i = order[k[0] % n]
        k[0] += 1
        slycot.sb02md(N, a[i].copy(), s[i].copy(), q.copy(), "C")

    def py_timing():
        per = sorted(
            timeit.timeit(py_call, number=args.calls) / args.calls * 1e9
            for _ in range(args.rounds)
        )
        return per[len(per) // 2], per[0]

    # Timings, the three alternating, each the median and the smallest of its rounds.
    rows = []
    for _ in range(args.alternations):
        c = timing([args.driver, "time-cold", str(args.calls), str(args.rounds)])
        f = timing(
            [args.harness, args.pylib, args.lib, inst, "time", str(args.calls), str(args.rounds)]
        )
        rows.append((c, f, py_timing()))

    print(f"{n} cold solves along tower test 1 (8 x 8, S indefinite)")
    print(f"crane against SB02MD: largest ||X_crane - X_slicot||_F / ||X_slicot||_F = {diff:.1e}")
    print(
        f"relative residuals (numpy): crane largest {max(res_c):.1e} median {np.median(res_c):.1e};"
        f" SB02MD largest {max(res_s):.1e} median {np.median(res_s):.1e}"
    )
    print(f"every crane solution stabilizing (eig(A - S X) in numpy): {stable}")
    print()
    print("| ns per solve (median / smallest round) | crane `solve_care`, cold | SB02MD (Fortran, direct) | ratio | SB02MD through slycot (Python) | ratio |")
    print("|---|---|---|---|---|---|")
    for j, (c, f, py) in enumerate(rows):
        print(
            f"| alternation {j + 1} | {c[0]:.0f} / {c[1]:.0f} | {f[0]:.0f} / {f[1]:.0f} |"
            f" {c[0] / f[0]:.2f} / {c[1] / f[1]:.2f} | {py[0]:.0f} / {py[1]:.0f} |"
            f" {c[0] / py[0]:.2f} / {c[1] / py[1]:.2f} |"
        )
    if args.json:
        with open(args.json, "w") as fo:
            json.dump(
                {
                    "instants": n,
                    "max_relative_difference": diff,
                    "crane_max_residual": max(res_c),
                    "slicot_max_residual": max(res_s),
                    "crane_stabilizing": bool(stable),
                    "rounds": [
                        {"crane_ns": c, "slicot_ns": f, "slycot_python_ns": py}
                        for c, f, py in rows
                    ],
                },
                fo,
                indent=1,
            )


if __name__ == "__main__":
    main()
