"""Closed-loop runs against the command line: the CSV and the summary, options and errors;
the control loop driven from Python on a plant integrated here."""

import csv
import json
import pathlib

import numpy as np
import pytest

import crane

MODEL, TEST = "overhead", 2
OPTIONS = dict(params={"L": 1.2}, controller={"rho": 30}, seed=3)


@pytest.fixture(scope="module")
def run():
    return crane.simulate(MODEL, test=TEST, **OPTIONS)


# Other laws and the disturbances of the command line: wind on the payload and delayed
# measurements, a constant load, a faulty sensor.
OTHER_RUNS = [
    dict(controller={"law": "shaped", "shaper": "zvd"}, seed=2),
    dict(controller={"law": "lqr"}, wind={"steady": [0.5, 0.2, 0]}, delay=2, seed=4),
    dict(disturbance={"Fx": 1.0}, sensor_fault={"output": "x", "kind": "spike", "start": 1.0, "size": 0.05}),
]


def cli_args(options):
    """The command line's arguments of a run's keyword arguments."""
    args = []
    for k, v in options.items():
        flag = "--" + k.replace("_", "-")
        args += [flag, v if isinstance(v, int) else json.dumps(v)]
    return args


@pytest.mark.parametrize("options", [OPTIONS] + OTHER_RUNS)
def test_simulation_equals_the_command_lines_csv(cli, options, tmp_path):
    run = crane.simulate(MODEL, test=TEST, **options)
    out = tmp_path / "out"
    summary = tmp_path / "summary.json"
    p = cli.run(
        "simulate", "--model", MODEL, "--test", TEST, *cli_args(options),
        "--out", out, "--summary-json", summary, check=False,
    )
    assert p.returncode == (0 if run.ok else 1), p.stderr
    [path] = list(out.glob("*.csv"))
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array([[float(v) for v in r] for r in rows[1:]])
    frame = run.to_pandas()
    assert header == ["t"] + list(frame.columns)
    assert data.shape == (len(run.t), len(header))
    # Every number equal: the CSV prints the shortest decimal that parses back to the double.
    assert np.array_equal(data[:, 0], run.t)
    assert np.array_equal(data[:, 1:], frame.to_numpy())
    nx = crane.model(MODEL).nx
    assert np.array_equal(data[:, 1 : 1 + nx], run.x)
    assert json.loads(summary.read_text()) == run.summary
    assert json.loads(p.stdout) == run.summary
    # The settings the command line prints are the package's.
    assert run.header in p.stderr
    # The replay page is the command line's, byte for byte.
    [page] = list(out.glob("*.html"))
    assert run.replay_html() == page.read_text()


def test_result_arrays(run):
    m = crane.model(MODEL)
    n = len(run.t)
    assert run.x.shape == run.x_hat.shape == run.reference.shape == (n, m.nx)
    assert run.u.shape == (n, m.nu)
    assert np.allclose(np.diff(run.t), 0.01)
    assert set(run.summary) >= {"model", "test", "final_error", "rmse", "settle_time", "diverged"}
    html = run._repr_html_()
    assert "final_error" in html and "<table>" in html and "<iframe" in html
    assert run.trace_name == "rho" and run.rho.shape == (n,) and np.all(run.rho >= 30)
    assert run.ok and run.failure is None


def test_options_change_the_run(run):
    other = crane.simulate(crane.model(MODEL), test=TEST, params={"L": 1.2}, controller={"rho": 30}, seed=4)
    assert not np.array_equal(other.x, run.x)  # another noise seed
    same = crane.simulate(MODEL, test=TEST, **OPTIONS)
    assert np.array_equal(same.x, run.x) and same.summary == run.summary


def test_errors_have_the_command_lines_sentences(cli):
    cases = [
        (dict(test=99), ["--test", "99"]),
        (dict(controller={"bogus": 1}), ["--controller", '{"bogus": 1}']),
        (dict(controller={"rho": -1}), ["--controller", '{"rho": -1}']),
        (dict(params={"L": -1}), ["--params", '{"L": -1}']),
        (dict(disturbance={"nope": 1.0}), ["--disturbance", '{"nope": 1.0}']),
    ]
    for kwargs, args in cases:
        kw = {"test": TEST, **kwargs}
        with pytest.raises(crane.InputError) as e:
            crane.simulate(MODEL, **kw)
        cli_args = ["simulate", "--model", MODEL] + (["--test", TEST] if "test" not in kwargs else []) + args
        p = cli.run(*cli_args, "--out", "/nonexistent-dir-for-errors/x", check=False)
        assert p.returncode == 2, (kwargs, p.stderr)
        assert str(e.value) in p.stderr, (kwargs, str(e.value), p.stderr)
    with pytest.raises(crane.InputError):
        crane.simulate(MODEL, test=0)
    with pytest.raises(crane.InputError):
        crane.simulate("no-such-crane")
    with pytest.raises(crane.InputError):
        crane.simulate(MODEL, test=TEST, study="/nonexistent/study.ron")


def test_tests_and_tune(cli):
    listed = crane.tests(MODEL)
    assert listed[TEST - 1][0] == "test2"
    t = crane.tune("tower")
    assert t["rho_min"] > 0 and "controller:" in t["controller_section"]
    text = cli.run("tune", "--model", "tower").stdout
    assert f"rho_min = {t['rho_min']:.6f}" in text
    assert t["controller_section"] in text and t["bryson_section"] in text


def test_controller_closes_the_loop_on_a_plant_integrated_in_python():
    """The control loop from Python on the overhead crane of test 1 (x 0 -> 1.0 m,
    y 0 -> 0.5 m), with the plant x' = f(x) + g(x) u integrated here by RK4 and exact
    measurements: the crane reaches the setpoint and the swing dies out."""
    m = crane.model(MODEL)
    c = crane.Controller(MODEL, test=1)
    ts = c.ts
    x = np.zeros(m.nx)
    C = m.C

    def xdot(x, u):
        return m.eval(x, u)["xdot"]

    for _ in range(int(round(20.0 / ts))):
        u = c.step(C @ x)
        assert u.shape == (m.nu,) and np.all(np.isfinite(u))
        h = ts / 2
        for _ in range(2):
            k1 = xdot(x, u)
            k2 = xdot(x + h / 2 * k1, u)
            k3 = xdot(x + h / 2 * k2, u)
            k4 = xdot(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    goal = c.x_d
    assert abs(c.t - 20.0) < 1e-9
    assert abs(goal[0] - 1.0) < 1e-12 and abs(goal[2] - 0.5) < 1e-12
    assert np.all(np.abs(x[0::2] - goal[0::2]) < 5e-3), x
    assert np.all(np.abs(x[1::2]) < 1e-2), x
    assert np.allclose(c.x_hat, x, atol=5e-3)
    # A setpoint from Python instead of the test's reference.
    u = c.step(C @ x, setpoint=np.zeros(m.nx))
    assert u[0] < 0  # drives the bridge back towards x = 0
    with pytest.raises(crane.InputError):
        c.step(np.zeros(3))
    with pytest.raises(crane.InputError):
        c.step(np.full(m.ny, np.nan))


def test_compare_is_the_command_lines(cli, tmp_path):
    """Every law on every test: the package's comparison writes the command line's report,
    and its table holds the numbers of that report."""
    key = "double-pendulum"
    ours = tmp_path / "py"
    result = crane.compare(key, out=ours)
    p = cli.run("compare", "--model", key, "--no-sweep", "--out", tmp_path / "cli", check=False)
    assert p.returncode == 0, p.stderr
    text = (tmp_path / "cli" / "compare.md").read_text()
    assert (ours / "compare.md").read_text() == text
    laws = [r["law"] for r in result.tests[0]["runs"]]
    assert laws == list(crane.LAWS)
    for t in result.tests:
        for r in t["runs"]:
            if r.get("error") is None and r["settle_time"] is not None:
                assert f"{r['settle_time']:.2f}" in text
    assert {row["law"] for row in result.table()} == set(crane.LAWS)


def test_retune_is_the_command_lines(cli):
    """``retune`` and ``simulate(retune=True)`` are the command line's ``--retune``: on the
    study's own crane the search keeps the study's weights after one candidate (every
    limited law settles every test with them), and the run equals ``crane simulate`` with the
    weights found as its ``--controller`` (what ``--retune`` lays over the study)."""
    found = crane.retune("double-pendulum")
    assert found["tried"] == 1 and found["failures"] == []
    assert "by_law" not in found["controller"]
    assert found["settled"] == found["runs"] == 5 * len(crane.tests("double-pendulum"))
    header = crane.simulate("double-pendulum", test=1).header
    q = found["controller"]["q"]
    assert "Q = diag(" + ", ".join(f"{v:g}" for v in q.values()) + ")" in header
    assert f"r = {found['controller']['r']:g}," in header
    ours = crane.simulate("double-pendulum", test=2, retune=True)
    weights = json.dumps(found["controller"])
    theirs = cli.json("simulate", "--model", "double-pendulum", "--test", 2, "--controller", weights)
    assert ours.summary == theirs
