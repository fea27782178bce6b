"""Models: the list, the descriptions, eval and linearize against the command line and an
independent geometry, batches, and the refusal of bad input."""

import json
import math

import numpy as np
import pytest

import crane


def test_models_are_the_command_lines(cli):
    listed = cli.run("models").stdout
    keys = crane.models()
    assert "tower" in keys and "overhead" in keys
    for k in keys:
        assert k in listed
    m = crane.model("tower")
    assert m.states[:2] == ["phi", "dphi"] or len(m.states) == 2 * m.nq
    assert len(m.states) == m.nx == 2 * m.nq
    assert len(m.outputs) == m.ny
    assert [p.name for p in m.parameters]
    for p in m.parameters:
        lo, hi = p.bounds
        assert lo <= p.default <= hi
        assert p.unit is not None and p.admissible


def test_unknown_model_is_an_input_error(cli):
    with pytest.raises(crane.InputError) as e:
        crane.model("no-such-crane")
    p = cli.run("eval", "--model", "no-such-crane", "--x", "[0]", "--u", "[0]", check=False)
    assert p.returncode == 2
    assert str(e.value) in p.stderr
    assert isinstance(e.value, ValueError)


def _state(m, rng):
    x = np.zeros(m.nx)
    for i, c in enumerate(m.coordinates):
        lo, hi = c.range
        x[2 * i] = rng.uniform(0.5 * lo, 0.5 * hi)
        x[2 * i + 1] = rng.uniform(-0.5, 0.5)
    return x


@pytest.mark.parametrize("key", ["tower", "overhead", "boom"])
def test_eval_equals_the_command_lines_json_bit_for_bit(cli, key):
    m = crane.model(key)
    rng = np.random.default_rng(3)
    # Six decimals: the command line reads its JSON arguments with serde_json's fast float
    # parser, which can miss a 17-digit decimal by one unit in the last place; a short
    # decimal it reads exactly, so both sides evaluate at the same doubles.
    x = np.round(_state(m, rng), 6)
    u = np.round(rng.uniform(-1, 1, m.nu), 6)
    params = {m.parameters[0].name: m.parameters[0].default * 1.25}
    ours = m.eval(x, u, params=params)
    theirs = cli.json(
        "eval", "--model", key, "--x", json.dumps(x.tolist()), "--u", json.dumps(u.tolist()),
        "--params", json.dumps(params),
    )
    assert np.array(theirs["x"]).tobytes() == x.tobytes()
    assert np.array(theirs["u"]).tobytes() == u.tobytes()
    for k in ("M", "Cqd", "G", "f", "g", "xdot", "A", "B"):
        a = np.array(theirs[k], dtype=float)
        assert ours[k].shape == a.shape, k
        # Bit for bit: the same doubles, not merely close ones.
        assert ours[k].tobytes() == a.tobytes(), k
    assert set(ours["points"]) == set(theirs["points"])
    for name, p in theirs["points"].items():
        assert ours["points"][name].tobytes() == np.array(p, dtype=float).tobytes()


def test_batch_equals_pointwise_and_linearize_equals_eval():
    m = crane.model("tower")
    rng = np.random.default_rng(5)
    X = np.array([_state(m, rng) for _ in range(7)])
    U = rng.uniform(-2, 2, (7, m.nu))
    batch = m.eval(X, U)
    A, B = m.linearize(X, U)
    assert batch["A"].shape == (7, m.nx, m.nx) and batch["points"]["payload"].shape == (7, 3)
    for k in range(7):
        one = m.eval(X[k], U[k])
        for name in ("M", "xdot", "A", "B", "g"):
            assert np.array_equal(batch[name][k], one[name])
        assert np.array_equal(A[k], one["A"]) and np.array_equal(B[k], one["B"])
    # One input for every state of the batch.
    shared = m.eval(X, U[0])
    assert np.array_equal(shared["xdot"][3], m.eval(X[3], U[0])["xdot"])


def test_linearization_matches_finite_differences():
    m = crane.model("overhead")
    rng = np.random.default_rng(9)
    x = _state(m, rng)
    u = rng.uniform(-1, 1, m.nu)
    A, B = m.linearize(x, u)
    h = 1e-6
    for j in range(m.nx):
        e = np.zeros(m.nx)
        e[j] = h
        fd = (m.eval(x + e, u)["xdot"] - m.eval(x - e, u)["xdot"]) / (2 * h)
        assert np.allclose(A[:, j], fd, rtol=1e-6, atol=1e-6)
    for j in range(m.nu):
        e = np.zeros(m.nu)
        e[j] = h
        fd = (m.eval(x, u + e)["xdot"] - m.eval(x, u - e)["xdot"]) / (2 * h)
        assert np.allclose(B[:, j], fd, rtol=1e-6, atol=1e-6)


def _payload(p, q):
    """Independent geometry of the overhead crane: the payload hangs from the trolley at
    (x, y, 0) on a rope of length L, swung by theta1 in the x-z plane and theta2 out of it;
    in the plane (theta2 = 0) it sits at trolley + L (sin theta1, 0, -cos theta1)."""
    x, y, t1, t2 = q
    L = p["L"]
    return np.array([x + L * math.sin(t1) * math.cos(t2), y + L * math.sin(t2), -L * math.cos(t1) * math.cos(t2)])


def test_named_points_against_an_independent_geometry():
    m = crane.model("overhead")
    p = {pp.name: pp.default for pp in m.parameters}
    p["L"] = 1.7
    rng = np.random.default_rng(11)
    for _ in range(20):
        x = _state(m, rng)
        out = m.eval(x, np.zeros(m.nu), params={"L": 1.7})
        q = x[0::2]
        assert np.allclose(out["points"]["trolley"], [q[0], q[1], 0.0], atol=1e-14)
        assert np.allclose(out["points"]["payload"], _payload(p, q), atol=1e-13)
    # In the plane: trolley + L (sin, -cos).
    x = np.zeros(m.nx)
    x[0], x[2], x[4] = 0.4, -0.2, 0.3
    pay = m.eval(x, np.zeros(m.nu), params={"L": 1.7})["points"]["payload"]
    assert np.allclose(pay, [0.4 + 1.7 * math.sin(0.3), -0.2, -1.7 * math.cos(0.3)], atol=1e-14)


def test_kinetic_energy_of_the_mass_matrix_against_the_geometry():
    """1/2 q'M q' equals the bodies' kinetic energy from the independent geometry (payload
    velocity by central differences along q')."""
    m = crane.model("overhead")
    p = {pp.name: pp.default for pp in m.parameters}
    rng = np.random.default_rng(13)
    for _ in range(10):
        x = _state(m, rng)
        q, qd = x[0::2], x[1::2]
        M = m.eval(x, np.zeros(m.nu))["M"]
        h = 1e-6
        v = (_payload(p, q + h * qd) - _payload(p, q - h * qd)) / (2 * h)
        T = 0.5 * p["Mx"] * qd[0] ** 2 + 0.5 * p["My"] * qd[1] ** 2 + 0.5 * p["m"] * v @ v
        assert abs(0.5 * qd @ M @ qd - T) < 1e-8 * max(1.0, T)


def test_statespace():
    control = pytest.importorskip("control")
    m = crane.model("tower")
    x = np.zeros(m.nx)
    u = np.zeros(m.nu)
    sys = m.to_statespace(x, u)
    A, B = m.linearize(x, u)
    assert isinstance(sys, control.StateSpace)
    assert np.array_equal(sys.A, A) and np.array_equal(sys.B, B)
    assert np.array_equal(sys.C, m.C) and sys.noutputs == m.ny


@pytest.mark.parametrize(
    "x, why",
    [
        (np.zeros(3), "must have 8 entries"),
        (np.zeros((2, 5)), "entries per row"),
        (np.zeros((2, 2, 8)), "vector of 8 entries or an (n, 8) array"),
        (np.full(8, np.nan), "must be finite"),
        (np.array([0, 0, 0, 0, 0, 0, 0, np.inf]), "must be finite"),
        (np.zeros(8, dtype=complex), "real numbers"),
        (np.array(["a"] * 8), "real numbers"),
        (np.zeros(8, dtype=bool), "real numbers"),
    ],
)
def test_bad_arrays_are_refused(x, why):
    m = crane.model("tower")
    with pytest.raises(crane.InputError, match=None) as e:
        m.eval(x, np.zeros(m.nu))
    assert why in str(e.value)
    with pytest.raises(crane.InputError):
        m.linearize(x, np.zeros(m.nu))


def test_bad_parameters_have_the_command_lines_sentences(cli):
    m = crane.model("tower")
    with pytest.raises(crane.InputError) as e:
        m.eval(np.zeros(8), np.zeros(2), params={"L": -1.0})
    p = cli.run("eval", "--model", "tower", "--x", "[0,0,0,0,0,0,0,0]", "--u", "[0,0]",
                "--params", '{"L": -1}', check=False)
    assert p.returncode == 2 and str(e.value) in p.stderr
    with pytest.raises(crane.InputError) as e:
        m.eval(np.zeros(8), np.zeros(2), params={"nope": 1.0})
    assert "nope" in str(e.value)
    with pytest.raises(crane.InputError):
        m.eval(np.zeros(8), np.zeros(2), params={"L": "long"})
    with pytest.raises(crane.InputError):
        m.eval(np.zeros(8), np.zeros(2), params={"L": float("nan")})


def test_integer_arrays_are_taken_as_real():
    m = crane.model("tower")
    a = m.eval(np.zeros(8, dtype=np.int64), [0, 0])
    b = m.eval(np.zeros(8), np.zeros(2))
    assert np.array_equal(a["xdot"], b["xdot"])
