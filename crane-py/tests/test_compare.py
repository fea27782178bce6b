"""compare through an executor: a ProcessPoolExecutor and a dask.distributed LocalCluster give
the serial comparison (every dict equal); bad runs from an executor and bad options raise
InputError."""

import pathlib
from concurrent.futures import Future

import pytest

import crane
from crane._arrays import run_options
from crane._runs import _compare_chunk

ROOT = pathlib.Path(__file__).resolve().parents[2]
KEY = "double-pendulum"
SEED = 3


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The double pendulum's study (every law runs on it) with its two tests cut to 6 s:
    some runs settle within it, some do not."""
    text = (ROOT / "model" / "double_pendulum.study.ron").read_text()
    assert text.count("duration: 30.0") == 2
    path = tmp_path_factory.mktemp("study") / "short.study.ron"
    path.write_text(text.replace("duration: 30.0", "duration: 6.0"))
    return str(path)


@pytest.fixture(scope="module")
def serial(study):
    return crane.compare(KEY, sweep=True, study=study, seed=SEED)


def test_serial_comparison_runs_every_law_and_factor(serial):
    assert [t["test"] for t in serial.tests] == ["test1", "test2"]
    for t in serial.tests:
        assert [r["law"] for r in t["runs"]] == list(crane.LAWS)
        for r in t["runs"]:
            assert r["error"] is None, r
            factors = [p[0] for p in r["effort_sweep"]]
            assert factors == [0.25, 0.5, 1.0, 2.0, 4.0], r["law"]
            # The factor 1 of the sweep is the run of the table.
            assert r["effort_sweep"][2][1] == r["excess_energy"]
    settles = [r["settle_time"] for t in serial.tests for r in t["runs"]]
    assert any(s is None for s in settles) and any(s is not None and 0 < s < 6 for s in settles)
    # The fixed-gain LQR's gain scales with 1/r: less effort beyond holding as r grows.
    lqr = next(r for r in serial.tests[0]["runs"] if r["law"] == "lqr")
    energies = [p[1] for p in lqr["effort_sweep"]]
    assert energies[-1] < energies[0], energies


def test_process_pool_equals_serial(study, serial, process_pool):
    parallel = crane.compare(KEY, sweep=True, executor=process_pool, chunk_size=4, study=study, seed=SEED)
    assert parallel.header == serial.header
    assert parallel.tests == serial.tests


def test_dask_local_cluster_equals_serial(study, serial, dask_client):
    # Without the sweep (the process pool above distributes the sweep's runs too): the same
    # runs as the serial comparison's, with no sweep points.
    result = crane.compare(KEY, executor=dask_client.get_executor(), study=study, seed=SEED)
    unswept = [
        dict(t, runs=[dict(r, effort_sweep=[]) for r in t["runs"]]) for t in serial.tests
    ]
    assert result.header == serial.header
    assert result.tests == unswept


class _Returning:
    """An executor whose every chunk comes back as `result` (no run is made)."""

    def __init__(self, result):
        self.result = result

    def submit(self, fn, *args):
        f = Future()
        f.set_result(self.result)
        return f


def test_bad_runs_from_an_executor_raise_input_error(study):
    opts = run_options(study=study, seed=SEED)
    one = _compare_chunk(KEY, opts, [(0, "lqr", 1.0)])[0]
    assert (one["test"], one["law"], one["factor"]) == (0, "lqr", 1.0)

    def fails(result, sentence):
        with pytest.raises(crane.InputError) as e:
            crane.compare(KEY, executor=_Returning(result), study=study, seed=SEED)
        assert str(e.value) == sentence

    fails([], "invalid comparison runs: 12 of the 12 runs are missing, the first the law `hinf` "
              "on test 1 with r x 1.")
    fails(None, "invalid comparison runs: the executor returned a NoneType, not a list of runs.")
    fails([one, one], "invalid comparison runs: the law `lqr` on test 1 (test1) with r x 1 is given twice.")
    fails([{**one, "factor": 2.0}],
          "invalid comparison runs: the law `lqr` on test 1 (test1) with r x 2 is not a run of this comparison.")
    fails([{**one, "settle_time": "soon"}],
          "invalid comparison runs: the `settle_time` of a run is not a number or None.")
    fails([{k: v for k, v in one.items() if k != "position_rmse"}],
          "invalid comparison runs: a run has no `position_rmse`.")
    fails([{**one, "law": "pid"}],
          "invalid comparison runs: unknown law `pid` (one of hinf, paper, lqr-step, lqr, shaped, nmpc).")
    fails(["run"], "invalid comparison runs: a run is not a dict.")


def test_bad_options_raise_input_error(study, tmp_path):
    pool = _Returning([])
    with pytest.raises(crane.InputError) as e:
        crane.compare(KEY, out=tmp_path, executor=pool, study=study)
    assert "`out` cannot be combined with `executor`" in str(e.value)
    assert not any(tmp_path.iterdir())
    with pytest.raises(crane.InputError) as e:
        crane.compare(KEY, executor=pool, chunk_size=0, study=study)
    assert str(e.value) == "--chunk-size must be an integer >= 1, got 0."
    # A bad study option is refused before any run, with the serial comparison's sentence.
    with pytest.raises(crane.InputError) as serial:
        crane.compare(KEY, study=study, controller={"r": -1.0})
    with pytest.raises(crane.InputError) as distributed:
        crane.compare(KEY, executor=pool, study=study, controller={"r": -1.0})
    assert str(distributed.value) == str(serial.value)
    # A run outside the study is an input error of the worker.
    with pytest.raises(crane.InputError) as e:
        _compare_chunk(KEY, run_options(study=study), [(2, "hinf", 1.0)])
    assert str(e.value) == "a comparison's test must be 1 to 2 for model `double-pendulum`, got 3."
