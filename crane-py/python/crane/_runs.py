"""Closed-loop runs: `simulate`, `compare`, `montecarlo`, `tune`, and the control loop
`Controller` driven from Python."""

from __future__ import annotations

import html
import json
import math
import os
from typing import Any, Dict, Iterable, List, Optional, Sequence, Union

import numpy as np

from . import _crane
from ._arrays import from_pair, run_options, vector
from ._crane import ComputationError, InputError
from ._model import Model, key_of, model

ModelLike = Union[str, Model]

_RUN_OPTIONS = """
    Run options (the command line's, as keyword arguments): ``study`` (a study file's path),
    ``default_study`` (bool), ``controller`` and ``filter`` (dicts of any field of the study's
    section, e.g. ``{"rho": 30}``, ``{"law": "lqr"}``, ``{"theta": 0}``), ``params`` (model
    and plant parameters), ``plant_params`` (the plant only: a mismatch), ``disturbance``
    (a constant load by input name), ``sensor_fault`` (e.g. ``{"output": "eta", "kind":
    "stuck", "start": 2.0}``), ``wind`` (wind on a named point, e.g. ``{"steady": [0.5, 0,
    0]}``), ``delay`` (measurements delivered this many sampling periods late), ``seed`` (of
    the measurement noise).
"""


def _positive_int(name: str, v: Any, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise InputError(f"--{name} must be an integer >= {lo}, got {v!r}.")
    return int(v)


class SimulationResult:
    """One closed-loop run, as ``crane simulate`` records it.

    Arrays: ``t`` (``n``), ``x``, ``x_hat``, ``reference`` (``n x nx``: the plant state, the
    filter's estimate, the setpoint), ``u`` (``n x nu``), and ``trace`` with its name
    ``trace_name``: the law's value of every step (the H-infinity laws' attenuation level
    ``rho``, also as ``rho``; ``None`` for a law without one). ``summary`` is the command
    line's summary JSON as a dict; ``failure`` the sentence saying why the run diverged or
    never settled (``None`` for a converged run, where the command line exits 0); ``header``
    the settings behind the run, as the command line prints them.
    """

    def __init__(self, model_key: str, test: int, raw: Dict[str, Any], states, inputs, opts=None):
        self.model: str = model_key
        self.test: int = test
        self.test_name: str = raw["test"]
        self.t: np.ndarray = from_pair(raw["t"])
        self.x: np.ndarray = from_pair(raw["x"])
        self.x_hat: np.ndarray = from_pair(raw["x_hat"])
        self.reference: np.ndarray = from_pair(raw["reference"])
        self.u: np.ndarray = from_pair(raw["u"])
        self.trace_name: Optional[str] = raw["trace_name"]
        self.trace: Optional[np.ndarray] = None if raw["trace"] is None else from_pair(raw["trace"])
        self.header: str = raw["header"]
        self._opts = opts
        self.summary: Dict[str, Any] = json.loads(raw["summary"])
        self.failure: Optional[str] = raw["failure"]
        self.states: List[str] = list(states)
        self.inputs: List[str] = list(inputs)

    @property
    def rho(self) -> Optional[np.ndarray]:
        """The attenuation level of every step (the H-infinity laws), else ``None``."""
        return self.trace if self.trace_name == "rho" else None

    def replay_html(self) -> str:
        """The command line's replay page of this run (``results/<model>/<test>.html``): the
        crane moving, its payload's path, the setpoint and the time plots; self-contained."""
        import tempfile

        if self._opts is None:
            raise InputError("this run has no options to replay it with.")
        with tempfile.TemporaryDirectory() as d:
            o = dict(self._opts)
            o["out"] = d
            raw = _crane._simulate(self.model, self.test, o)
            page = os.path.join(d, raw["test"] + ".html")
            if not os.path.isfile(page):
                raise ComputationError(f"model `{self.model}` has no named points to replay.")
            with open(page, encoding="utf-8") as f:
                return f.read()

    @property
    def ok(self) -> bool:
        """The run converged (the command line exits 0)."""
        return self.failure is None

    @property
    def error(self) -> np.ndarray:
        """``x - reference``."""
        return self.x - self.reference

    def to_pandas(self):
        """The run as a ``pandas.DataFrame`` indexed by ``t``, with the columns of the
        command line's CSV (``x_*``, ``x_hat_*``, ``x_d_*``, ``u_*``, ``e_*``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("SimulationResult.to_pandas needs pandas: pip install pandas.") from None
        cols: Dict[str, np.ndarray] = {}
        for prefix, a in (("x", self.x), ("x_hat", self.x_hat), ("x_d", self.reference)):
            for i, s in enumerate(self.states):
                cols[f"{prefix}_{s}"] = a[:, i]
        for j, s in enumerate(self.inputs):
            cols[f"u_{s}"] = self.u[:, j]
        for i, s in enumerate(self.states):
            cols[f"e_{s}"] = self.error[:, i]
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t"))

    def _repr_html_(self) -> str:
        # Jupyter shows the replay page in a sandboxed frame (its script runs there), with
        # the summary below it.
        table = summary_html(f"{self.model} test {self.test} ({self.test_name})", self.summary, self.failure)
        try:
            page = self.replay_html()
        except (InputError, ComputationError):
            return table
        frame = (
            "<iframe sandbox='allow-scripts' style='width:100%;height:640px;border:0' srcdoc=\""
            + html.escape(page, quote=True) + "\"></iframe>"
        )
        return frame + table

    def __repr__(self) -> str:
        verdict = "converged" if self.ok else "failed"
        return f"<crane.SimulationResult {self.model} test {self.test}: {len(self.t)} samples, {verdict}>"


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return ", ".join(_cell(e) for e in v)
    return html.escape(str(v))


def summary_html(title: str, summary: Dict[str, Any], failure: Optional[str] = None) -> str:
    """A compact HTML table of a summary dict."""
    rows = "".join(
        f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>{_cell(v)}</td></tr>"
        for k, v in summary.items()
    )
    note = f"<p>{html.escape(failure)}</p>" if failure else ""
    return f"<div><b>{html.escape(title)}</b><table>{rows}</table>{note}</div>"


def tests(m: ModelLike, **options: Any) -> List[tuple]:
    """The study's tests: ``[(name, description)]``, test ``k`` being element ``k - 1``."""
    return [tuple(t) for t in _crane._tests(key_of(m), run_options(**options))]


def simulate(
    m: ModelLike,
    test: int = 1,
    study: Optional[str] = None,
    controller: Optional[Dict[str, Any]] = None,
    filter: Optional[Dict[str, Any]] = None,
    params: Optional[Dict[str, float]] = None,
    plant_params: Optional[Dict[str, float]] = None,
    disturbance: Optional[Dict[str, float]] = None,
    seed: int = 1,
    *,
    default_study: bool = False,
    sensor_fault: Optional[Dict[str, Any]] = None,
    wind: Optional[Dict[str, Any]] = None,
    delay: int = 0,
    delta_mass: float = 0.0,
    out: Optional[str] = None,
    retune: bool = False,
) -> SimulationResult:
    """Runs test ``test`` (1-based) of the model's study, as ``crane simulate --model M
    --test K``; the run is the command line's (same arrays as its CSV, same summary). A run
    that diverges or never settles is returned with ``failure`` set (the command line's exit
    1); invalid options raise ``InputError``, a run that cannot be computed
    ``ComputationError``. ``delta_mass`` is ``--delta-mass``; with ``out`` (a folder) the
    command line's files of the run (CSV, figures, replay page) are written there; with
    ``retune=True`` the study's weights are first retuned to the crane (see ``retune``).
    """
    key = key_of(m)
    test = _positive_int("test", test)
    kw = dict(
        study=study, default_study=default_study, controller=controller, filter=filter,
        params=params, plant_params=plant_params, disturbance=disturbance,
        sensor_fault=sensor_fault, wind=wind, delay=delay, seed=seed,
    )
    if retune:
        kw = _retuned(key, kw)
    opts = run_options(delta_mass=delta_mass, **kw)
    raw = _crane._simulate(key, test, dict(opts, out=None if out is None else str(out)))
    mm = model(key)
    return SimulationResult(key, test, raw, mm.states, mm.input_names, opts)


simulate.__doc__ = (simulate.__doc__ or "") + _RUN_OPTIONS


class CompareResult:
    """Every law on every test (``crane compare``), as the command line computes it:
    ``tests``, one dict per test (``test``, ``description``, ``runs``: one dict per law with
    the numbers of ``compare.md``: ``settle_time`` (``None`` if a coordinate never settled),
    ``position_rmse``, ``peak_swing``, ``peak_input``, ``control_energy``, ``excess_energy``,
    ``limit_violations``, ``unlimited``, the Riccati counters, ``diverged`` (the sentence, or
    ``None``), ``effort_sweep`` (``(factor of r, excess energy, settle time)``), or ``error``
    for a run that could not be made); ``header`` the settings behind the runs."""

    def __init__(self, model_key: str, header: str, tests: List[Dict[str, Any]]):
        self.model = model_key
        self.header = header
        self.tests = tests

    def table(self) -> List[Dict[str, Any]]:
        """One row per run: test, law, settle time, RMSE, peak swing and input, verdict."""
        rows = []
        for t in self.tests:
            for r in t["runs"]:
                if r.get("error"):
                    rows.append({"test": t["test"], "law": r["law"], "verdict": "failed", "reason": r["error"]})
                    continue
                verdict = "diverged" if r["diverged"] else ("did not settle" if r["settle_time"] is None else "converged")
                rows.append({
                    "test": t["test"], "law": r["law"], "settle_time": r["settle_time"],
                    "position_rmse": r["position_rmse"], "peak_swing": r["peak_swing"],
                    "peak_input": r["peak_input"], "excess_energy": r["excess_energy"],
                    "verdict": verdict, "reason": r["diverged"] or "",
                })
        return rows

    def to_pandas(self):
        """``table()`` as a ``pandas.DataFrame``."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("CompareResult.to_pandas needs pandas: pip install pandas.") from None
        return pd.DataFrame(self.table())

    def _repr_html_(self) -> str:
        head = "<tr><th>test</th><th>law</th><th>settle time, s</th><th>verdict</th></tr>"
        body = "".join(
            f"<tr><td>{html.escape(r['test'])}</td><td>{html.escape(r['law'])}</td>"
            f"<td>{'-' if r.get('settle_time') is None else format(r['settle_time'], '.2f')}</td>"
            f"<td>{html.escape(r['verdict'])}</td></tr>"
            for r in self.table()
        )
        return f"<div><b>{html.escape(self.model)}: every law on every test</b><table>{head}{body}</table></div>"


LAWS = ("hinf", "paper", "lqr-step", "lqr", "shaped", "nmpc")
"""The control laws, in the order ``crane compare`` lists them."""


def _compare_chunk(key: str, opts: Dict[str, Any], jobs: List[tuple]) -> List[Dict[str, Any]]:
    """One chunk of a comparison's runs (module-level, so that executors can pickle it)."""
    return _crane._compare_runs(key, opts, jobs)


def compare(
    m: ModelLike,
    sweep: bool = False,
    out: Optional[str] = None,
    executor: Any = None,
    *,
    chunk_size: Optional[int] = None,
    retune: bool = False,
    **options: Any,
) -> CompareResult:
    """Every law on every test of the study (``crane compare``; ``sweep=True`` adds the
    effort sweep, every law again with ``r`` times 0.25, 0.5, 2 and 4). Without ``executor``
    the runs are made here (the sweep on every core); with any
    ``concurrent.futures.Executor`` (a ``ProcessPoolExecutor``, or ``dask.distributed``'s
    ``Client.get_executor()``) every run (a law on a test, with its factor of ``r``) is
    submitted, in chunks of ``chunk_size`` runs, and the gathered runs are put together as
    the serial comparison puts them: the result equals the serial one for the same seed. With
    ``out`` (a folder) the command line's files are written there too (``compare.md``, the
    figures and the replay page with every law's crane); ``out`` needs every run's
    trajectory, which the workers do not send back, so it is refused with an ``executor``
    (``InputError``). With ``retune=True`` every law runs with the study's weights retuned
    to the crane (see ``retune``), as ``crane compare --retune``."""
    key = key_of(m)
    opts = run_options(**(_retuned(key, options) if retune else options))
    if executor is None:
        header, tests = _crane._compare(key, opts, bool(sweep), None if out is None else str(out))
        return CompareResult(key, header, list(tests))
    if out is not None:
        raise InputError(
            "`out` cannot be combined with `executor`: the figures and replay pages of `out` "
            "need every run's trajectory, which the workers do not send back; run compare "
            "without an executor to write the files."
        )
    size = None if chunk_size is None else _positive_int("chunk-size", chunk_size)
    jobs = _crane._compare_plan(key, opts, bool(sweep))["jobs"]
    size = size or max(1, math.ceil(len(jobs) / 32))
    futures = [executor.submit(_compare_chunk, key, opts, jobs[a:a + size]) for a in range(0, len(jobs), size)]
    gathered: List[Dict[str, Any]] = []
    for f in futures:
        chunk = f.result()
        if not isinstance(chunk, list):
            raise InputError(
                f"invalid comparison runs: the executor returned a {type(chunk).__name__}, not a list of runs."
            )
        gathered.extend(chunk)
    header, tests = _crane._compare_assemble(key, opts, bool(sweep), gathered)
    return CompareResult(key, header, list(tests))


compare.__doc__ = (compare.__doc__ or "") + _RUN_OPTIONS


class MonteCarloResult:
    """``crane montecarlo``'s result: ``summary`` (its summary JSON as a dict) and ``runs``
    (one dict per run, in run order: ``run``, ``params`` in the model's order, ``converged``,
    ``diverged``, ``settle_time``, ``reason``)."""

    def __init__(self, model_key: str, summary: Dict[str, Any], runs: List[Dict[str, Any]], names):
        self.model = model_key
        self.summary = summary
        self.runs = runs
        self.parameter_names = list(names)

    @property
    def success_rate(self) -> float:
        return self.summary["success_rate"]

    def to_pandas(self):
        """One row per run, with a column per drawn plant parameter."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("MonteCarloResult.to_pandas needs pandas: pip install pandas.") from None
        rows = []
        for r in self.runs:
            row = {k: v for k, v in r.items() if k != "params"}
            row.update(dict(zip(self.parameter_names, r["params"])))
            rows.append(row)
        return pd.DataFrame(rows).set_index("run")

    def _repr_html_(self) -> str:
        return summary_html(f"{self.model} Monte Carlo", self.summary)

    def __repr__(self) -> str:
        s = self.summary
        return f"<crane.MonteCarloResult {self.model} test {s['test']}: {s['converged']}/{s['runs']} converged>"


def montecarlo_runs(
    m: ModelLike, start: int, stop: int, spread: float = 20.0, test: int = 1, **options: Any
) -> List[Dict[str, Any]]:
    """Monte Carlo runs ``start .. stop - 1``: each a pure function of the options, its index
    and the seed (run ``k`` here is run ``k`` of ``crane montecarlo``)."""
    return _crane._montecarlo_runs(
        key_of(m), _positive_int("test", test), float(spread), run_options(**options), int(start), int(stop)
    )


def _mc_chunk(key: str, test: int, spread: float, opts: Dict[str, Any], start: int, stop: int):
    """One chunk of runs (module-level, so that executors can pickle it)."""
    return _crane._montecarlo_runs(key, test, spread, opts, start, stop)


def montecarlo(
    m: ModelLike,
    runs: int = 100,
    spread: float = 20.0,
    test: int = 1,
    seed: int = 1,
    executor: Any = None,
    *,
    threads: Optional[int] = None,
    chunk_size: Optional[int] = None,
    **options: Any,
) -> MonteCarloResult:
    """``runs`` runs of test ``test`` with every plant parameter drawn within ``spread`` %
    of nominal (``crane montecarlo``). Without ``executor`` the runs go to ``threads``
    threads (default: every core); with any ``concurrent.futures.Executor`` (a
    ``ProcessPoolExecutor``, or ``dask.distributed``'s ``Client.get_executor()``) they are
    submitted in chunks of ``chunk_size`` runs. Either way the result equals the serial one
    for the same seed: a run depends on its index and the seed only."""
    key = key_of(m)
    runs = _positive_int("runs", runs, lo=0)
    test = _positive_int("test", test)
    try:
        spread = float(spread)
    except (TypeError, ValueError):
        raise InputError(f"--spread must be a percentage from 0 to 90, got {spread!r}.") from None
    _crane._check_montecarlo(runs, spread)
    opts = run_options(seed=seed, **options)
    names = [p.name for p in model(key).parameters]
    if executor is None:
        n = threads if threads is not None else (os.cpu_count() or 1)
        n = _positive_int("threads", n)
        summary, all_runs = _crane._montecarlo(key, test, runs, spread, n, opts)
    else:
        size = (
            max(1, math.ceil(runs / 32))
            if chunk_size is None
            else _positive_int("chunk-size", chunk_size)
        )
        futures = [
            executor.submit(_mc_chunk, key, test, spread, opts, a, min(a + size, runs))
            for a in range(0, runs, size)
        ]
        gathered = [r for f in futures for r in f.result()]
        summary, all_runs = _crane._montecarlo_summary(key, test, spread, opts, gathered)
    return MonteCarloResult(key, json.loads(summary), list(all_runs), names)


montecarlo.__doc__ = (montecarlo.__doc__ or "") + _RUN_OPTIONS


def retune(m: ModelLike, **options: Any) -> Dict[str, Any]:
    """``--retune`` (``crane tune --retune``): the study's weights retuned to the crane of
    ``params`` by closed-loop runs of every limited law (hinf, lqr-step, lqr, shaped, nmpc)
    on every test of the study, one candidate weight after another; each law keeps the first
    candidate with which it settles every test (else the one that settles most). Returns
    ``controller`` (the weights as a ``controller`` dict: ``q``, ``r``, ``rho_factor``, and
    ``by_law`` with the settings of each law whose weights differ), ``settled`` and ``runs``
    (of every law's runs with its chosen weights), ``failures`` (a sentence per run that does
    not settle) and ``tried`` (candidates run). ``simulate(..., retune=True)`` and ``compare(..., retune=True)`` lay these weights
    over the study's controller, as the command line's ``--retune`` does."""
    key = key_of(m)
    controller, settled, runs, failures, tried = _crane._retune(key, run_options(**options))
    return {
        "controller": json.loads(controller),
        "settled": settled,
        "runs": runs,
        "failures": list(failures),
        "tried": tried,
    }


def _retuned(key: str, options: Dict[str, Any]) -> Dict[str, Any]:
    """``options`` with the retuned weights laid over its controller (and its ``rho`` left to
    ``rho_factor``), as ``--retune`` lays them."""
    weights = retune(key, **options)["controller"]
    controller = dict(options.get("controller") or {})
    controller.pop("rho", None)
    controller.update(weights)
    return dict(options, controller=controller)


def tune(m: ModelLike, x: Any = None, u: Any = None, **options: Any) -> Dict[str, Any]:
    """``crane tune``: ``rho_min`` at an operating point (default: the setpoint of test 1
    and its equilibrium input) with the study's weights, and Bryson's weights there; the
    two controller sections for a study file as ``controller_section`` and
    ``bryson_section``."""
    mm = model(m)
    xs = None if x is None else vector("x", x, mm.nx)
    us = None if u is None else vector("u", u, mm.nu)
    return json.loads(_crane._tune(
        mm.key, run_options(**options),
        None if xs is None else xs.tolist(), None if us is None else us.tolist(),
    ))


tune.__doc__ = (tune.__doc__ or "") + _RUN_OPTIONS


class Controller:
    """The control loop of one test of a study, driven from Python as on a crane's own
    computer: each ``step(y)`` runs the filter's measurement update with ``y``, the control
    law at the estimate (against the test's reference at the loop's time, or ``setpoint``),
    and the filter's prediction with the input it returns; the time advances by ``ts``.

    ``Controller(model, study=None, test=1, controller=None, filter=None, params=None)``
    builds the law and filter of that study (the same as ``simulate`` runs); the first step
    starts the filter from the measurement (or the study's given initial estimate).
    """

    def __init__(
        self,
        m: ModelLike,
        study: Optional[str] = None,
        test: int = 1,
        controller: Optional[Dict[str, Any]] = None,
        filter: Optional[Dict[str, Any]] = None,
        params: Optional[Dict[str, float]] = None,
        *,
        default_study: bool = False,
    ):
        self.model: Model = model(m)
        opts = run_options(
            study=study, default_study=default_study, controller=controller,
            filter=filter, params=params,
        )
        self._loop = _crane.Loop(self.model.key, _positive_int("test", test), opts)
        self.x_hat: Optional[np.ndarray] = None
        """The estimate after the last measurement update."""
        self.x_d: Optional[np.ndarray] = None
        """The setpoint of the last step."""
        self.trace: Optional[float] = None
        """The law's value of the last step (the H-infinity laws' ``rho``), if it has one."""
        self.trace_name: Optional[str] = None
        """The name of ``trace``."""

    @property
    def rho(self) -> Optional[float]:
        """The attenuation level of the last step (the H-infinity laws), else ``None``."""
        return self.trace if self.trace_name == "rho" else None

    @property
    def t(self) -> float:
        """The time of the next step."""
        return self._loop.t

    @property
    def ts(self) -> float:
        """The sampling period, seconds."""
        return self._loop.ts

    def step(self, y: Any, setpoint: Any = None) -> np.ndarray:
        """One sampling instant: the measurement ``y`` (``ny`` entries, the model's
        ``outputs``) in, the input ``u`` (``nu``) to hold until the next sample out."""
        ys = vector("y", y, self.model.ny)
        sp = None if setpoint is None else vector("setpoint", setpoint, self.model.nx)
        out = self._loop.step(ys.tobytes(), None if sp is None else sp.tobytes())
        self.x_hat, self.x_d = from_pair(out["x_hat"]), from_pair(out["x_d"])
        self.trace, self.trace_name = out["trace"], out["trace_name"]
        return from_pair(out["u"])

    def reset(self) -> None:
        """Back to ``t = 0``; the next step starts the filter again."""
        self._loop.reset()
