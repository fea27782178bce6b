"""The generated dynamics of two builds of crane on the same random states.

    python3 scripts/casadi/equivalence.py OLD_CRANE NEW_CRANE [--points N] [--model-file F --key K]

Runs `crane eval --cases` of both binaries on N random states (coordinates uniform in their
declared ranges, velocities in [-1, 1), inputs in [-5, 5)) and prints, per quantity, the
largest difference relative to the quantity's largest entry at that point.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare  # noqa: E402
import model as crane_model  # noqa: E402


def flat(v):
    if isinstance(v, list):
        return [y for x in v for y in flat(x)]
    if isinstance(v, dict):
        return [y for k in sorted(v) for y in flat(v[k])]
    return [v]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--points", type=int, default=4096)
    ap.add_argument("--seed", type=int, default=99)
    ap.add_argument("--model-file", default="model/tower_crane.ron")
    ap.add_argument("--key", default="tower")
    a = ap.parse_args()
    model = crane_model.Model(a.model_file)
    rng = compare.SplitMix64(a.seed)
    cases = []
    for _ in range(a.points):
        x = [rng.range(*model.ranges[i // 2]) if i % 2 == 0 else rng.range(-1.0, 1.0)
             for i in range(2 * model.nq)]
        cases.append({"x": x, "u": [rng.range(-5.0, 5.0) for _ in range(model.nu)]})
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(cases, f)
    res = []
    for exe in (a.old, a.new):
        out = subprocess.run([exe, "eval", "--model", a.key, "--cases", f.name],
                             check=True, capture_output=True, text=True).stdout
        res.append(json.loads(out))
    os.unlink(f.name)
    keys = ["xdot", "A", "B", "f", "g", "M", "Cqd", "G", "points"]
    worst = {k: (0.0, -1) for k in keys}
    bitwise = {k: 0 for k in keys}
    for i, (o, n) in enumerate(zip(*res)):
        for k in keys:
            vo, vn = flat(o[k]), flat(n[k])
            scale = max(max(abs(v) for v in vo), 1e-300)
            d = max(abs(x - y) for x, y in zip(vo, vn)) / scale
            bitwise[k] += vo == vn
            if d > worst[k][0]:
                worst[k] = (d, i)
    print("| quantity | max relative difference | at point | points bit-identical |")
    print("|---|---|---|---|")
    for k in keys:
        print("| `%s` | %.2e | %d | %d of %d |" % (k, worst[k][0], worst[k][1], bitwise[k], a.points))


if __name__ == "__main__":
    main()
