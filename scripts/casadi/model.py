"""Reads a crane model file (model/*.ron) and builds its dynamics in CasADi SX.

Only what the dynamics need is read: the parameters' names and defaults, the coordinates,
the inputs (which coordinate each drives), and the inertia, Coriolis, gravity and
dissipation entries (or, where the file says `Derive` / `FromPotential`, the Christoffel
Coriolis terms and the gradient of `potential`). The entries are expression strings of
crane's model language: `^` is the power (right-associative, tighter than unary minus, as
Python's `**`), `pi` a constant, `sin cos tan sqrt exp ln abs` the functions. Geometry-declared
models (`energy:`) are refused: compare an explicitly written model.

The state is interleaved as crane's is: x = [q1, q1', q2, q2', ...].
"""

import math
import re

import casadi as ca


class ModelError(Exception):
    pass


def _strip_comments(text):
    out = []
    for line in text.splitlines():
        # A `//` outside a string starts a comment.
        in_str = False
        cut = len(line)
        i = 0
        while i < len(line):
            c = line[i]
            if c == '"':
                in_str = not in_str
            elif not in_str and line.startswith("//", i):
                cut = i
                break
            i += 1
        out.append(line[:cut])
    return "\n".join(out)


def _block(text, key, open_ch):
    """The text between the brackets that follow `key:` (`open_ch` is `[`, `{` or `(`)."""
    m = re.search(r"\b%s\s*:\s*" % re.escape(key), text)
    if not m:
        return None
    i = m.end()
    # Skip a constructor name, e.g. `Explicit(`.
    rest = text[i:]
    name = re.match(r"([A-Za-z_]\w*)\s*", rest)
    ctor = None
    if name and rest[name.end():name.end() + 1] in "({[":
        ctor = name.group(1)
        i += name.end()
    elif name:
        return name.group(1), None  # a bare variant such as `Derive`
    close = {"(": ")", "[": "]", "{": "}"}
    depth = 0
    in_str = False
    start = i
    for j in range(i, len(text)):
        c = text[j]
        if c == '"':
            in_str = not in_str
        elif not in_str and c in "([{":
            depth += 1
        elif not in_str and c in ")]}":
            depth -= 1
            if depth == 0:
                inner = text[start + 1:j]
                if ctor is not None and inner.strip().startswith(open_ch) and open_ch != "(":
                    # Explicit({...}): the map inside the constructor.
                    return ctor, inner.strip()[1:-1]
                return ctor, inner
    raise ModelError("unbalanced brackets after `%s:`" % key)


def _map_entries(inner):
    return dict(re.findall(r'"([^"]+)"\s*:\s*"([^"]*)"', inner))


def _records(inner):
    """The `( ... )` records of a list."""
    recs, depth, start, in_str = [], 0, None, False
    for j, c in enumerate(inner):
        if c == '"':
            in_str = not in_str
        elif not in_str and c == "(":
            if depth == 0:
                start = j
            depth += 1
        elif not in_str and c == ")":
            depth -= 1
            if depth == 0:
                recs.append(inner[start + 1:j])
    return recs


def _field(rec, name):
    m = re.search(r"\b%s\s*:\s*(\"[^\"]*\"|[^,)\s]+)" % name, rec)
    if not m:
        return None
    v = m.group(1)
    return v[1:-1] if v.startswith('"') else v


class Model:
    """The parsed model file."""

    def __init__(self, path):
        text = _strip_comments(open(path).read())
        if re.search(r"\benergy\s*:", text):
            raise ModelError("%s: geometry-declared models (`energy:`) are not supported" % path)
        self.path = path
        self.params = [(_field(r, "name"), float(_field(r, "default")))
                       for r in _records(_block(text, "parameters", "[")[1])]
        coords = _records(_block(text, "coordinates", "[")[1])
        self.coords = [_field(r, "name") for r in coords]
        self.ranges = []
        for r in coords:
            m = re.search(r"\brange\s*:\s*\(\s*([^,]+),\s*([^)]+)\)", r)
            self.ranges.append((float(m.group(1)), float(m.group(2))) if m else (-1.0, 1.0))
        self.inputs = [(_field(r, "name"), _field(r, "drives"))
                       for r in _records(_block(text, "inputs", "[")[1])]
        self.inertia = _map_entries(_block(text, "inertia", "{")[1])
        cor = _block(text, "coriolis", "{")
        self.coriolis = None if cor is None or cor[1] is None else _map_entries(cor[1])
        grav = _block(text, "gravity", "{")
        self.gravity = None if grav is None or grav[1] is None else _map_entries(grav[1])
        pot = re.search(r'\bpotential\s*:\s*"([^"]*)"', text)
        self.potential = pot.group(1) if pot else None
        dis = _block(text, "dissipation", "{")
        self.dissipation = {} if dis is None or dis[1] is None else _map_entries(dis[1])
        if not self.coords or not self.inputs or not self.inertia:
            raise ModelError("%s: no coordinates, inputs or inertia found" % path)

    @property
    def nq(self):
        return len(self.coords)

    @property
    def nu(self):
        return len(self.inputs)


_FUNCS = {"sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "sqrt": ca.sqrt,
          "exp": ca.exp, "ln": ca.log, "abs": ca.fabs}


def _expr(s, env):
    py = s.replace("^", "**")
    if re.search(r"[^\w\s+\-*/().,]", py.replace("**", "")):
        raise ModelError("unexpected character in %r" % s)
    return eval(py, {"__builtins__": {}}, env)  # the names are the model's only


def _index(key, prefix, n):
    """`m12` -> (0, 1), `G3` -> 2, `c21` -> (1, 0); single digits as in the model files."""
    digits = key[len(prefix):]
    return tuple(int(d) - 1 for d in digits) if len(digits) > 1 else int(digits) - 1


def dynamics(model, symbolic_params=True):
    """`(p, x, u, xdot_variants)`: SX symbols and, per way of solving with M, the SX `x'`.

    The parameters are an input `p` (in the file's order), as crane's generated functions
    take them; with `symbolic_params=False` they are the defaults, folded in. Variants:
    `solve` (CasADi's symbolic `solve(M, r)`), `inv` (`inv(M) r`), `ldl` (an unrolled
    LDL' solve written out here, the algorithm crane's generator uses).
    """
    nq, nu = model.nq, model.nu
    x = ca.SX.sym("x", 2 * nq)
    u = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", len(model.params))
    q = [x[2 * i] for i in range(nq)]
    qd = [x[2 * i + 1] for i in range(nq)]
    env = {"pi": math.pi, **_FUNCS}
    env.update({n: (p[i] if symbolic_params else v) for i, (n, v) in enumerate(model.params)})
    env.update({c: q[i] for i, c in enumerate(model.coords)})
    env.update({"d" + c: qd[i] for i, c in enumerate(model.coords)})

    M = ca.SX.zeros(nq, nq)
    for k, s in model.inertia.items():
        i, j = _index(k, "m", nq)
        M[i, j] = _expr(s, env)
        M[j, i] = M[i, j]
    qv = ca.vertcat(*q)
    qdv = ca.vertcat(*qd)
    if model.coriolis is None:
        # Christoffel: C q' = M' q' - 1/2 d(q' M q')/dq.
        mdot = ca.jtimes(M, qv, qdv)
        cqd = ca.mtimes(mdot, qdv) - 0.5 * ca.gradient(ca.mtimes([qdv.T, M, qdv]), qv)
    else:
        C = ca.SX.zeros(nq, nq)
        for k, s in model.coriolis.items():
            i, j = _index(k, "c", nq)
            C[i, j] = _expr(s, env)
        cqd = ca.mtimes(C, qdv)
    G = ca.SX.zeros(nq, 1)
    if model.gravity is None:
        if model.potential is not None:
            G = ca.gradient(_expr(model.potential, env), qv)
    else:
        for k, s in model.gravity.items():
            G[_index(k, "G", nq)] = _expr(s, env)
    D = ca.SX.zeros(nq, 1)
    for c, s in model.dissipation.items():
        D[model.coords.index(c)] = _expr(s, env)
    S = ca.SX.zeros(nq, nu)
    for j, (_, drives) in enumerate(model.inputs):
        S[model.coords.index(drives), j] = 1
    r = ca.mtimes(S, u) - cqd - G - D

    def interleave(qdd):
        return ca.vertcat(*[e for i in range(nq) for e in (qd[i], qdd[i])])

    variants = {
        "solve": interleave(ca.solve(M, r)),
        "inv": interleave(ca.mtimes(ca.inv(M), r)),
        "ldl": interleave(ldl_solve(M, r)),
    }
    return p, x, u, variants, (M, r, interleave)


def tangent_linearization(x, u, M, r, interleave):
    """`x'`, `A`, `B` the way crane's generator forms them: one LDL' factorization, `q'' =
    M^-1 r`, every column of the lower half of `A` as `M^-1 (dr/dx_k - dM/dx_k q'')`, and
    `B = M^-1 S` (with `S = dr/du`)."""
    nq = M.shape[0]
    fac = ldl_factor(M)
    qdd = ldl_solve(M, r, fac)
    held = ca.SX.sym("qdd", nq)
    # d(r - M a)/dx with `a` held fixed, then a = q''.
    J = ca.substitute(ca.jacobian(r - ca.mtimes(M, held), x), held, qdd)
    lower_a = ca.horzcat(*[ldl_solve(M, J[:, k], fac) for k in range(x.shape[0])])
    Sd = ca.jacobian(r, u)
    lower_b = ca.horzcat(*[ldl_solve(M, Sd[:, k], fac) for k in range(u.shape[0])])
    A = ca.SX.zeros(2 * nq, 2 * nq)
    B = ca.SX.zeros(2 * nq, u.shape[0])
    for i in range(nq):
        A[2 * i, 2 * i + 1] = 1
        A[2 * i + 1, :] = lower_a[i, :]
        B[2 * i + 1, :] = lower_b[i, :]
    return interleave(qdd), A, B


def ldl_factor(M):
    """`M = L D L'`: the strictly lower `L` and `1 / D` (no square roots, no pivoting)."""
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    d = [None] * n
    for j in range(n):
        dj = M[j, j]
        for k in range(j):
            dj = dj - L[j][k] * L[j][k] * d[k]
        d[j] = dj
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k] * d[k]
            L[i][j] = s / dj
    # 1 / D_j once, so that every solve only multiplies.
    return L, [1 / dj for dj in d]


def ldl_solve(M, r, fac=None):
    """`M^-1 r` by the unrolled LDL' factorization of `M`."""
    n = M.shape[0]
    L, inv_d = fac if fac is not None else ldl_factor(M)
    z = []
    for i in range(n):
        s = r[i]
        for j in range(i):
            s = s - L[i][j] * z[j]
        z.append(s)
    xs = [z[i] * inv_d[i] for i in range(n)]
    for i in reversed(range(n)):
        for j in range(i + 1, n):
            xs[i] = xs[i] - L[j][i] * xs[j]
    return ca.vertcat(*xs)
