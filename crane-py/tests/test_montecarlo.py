"""Monte Carlo: serial, through a ProcessPoolExecutor and through a dask.distributed
LocalCluster, all equal to each other and to the command line."""

import json

import pytest

import crane

ARGS = dict(runs=4, spread=20, test=2, seed=5)


@pytest.fixture(scope="module")
def serial():
    return crane.montecarlo("overhead", **ARGS)


def test_serial_equals_the_command_line(cli, serial, tmp_path):
    p = cli.run("montecarlo", "--model", "overhead", "--runs", ARGS["runs"], "--spread", ARGS["spread"],
                "--test", ARGS["test"], "--seed", ARGS["seed"], "--out", tmp_path)
    assert json.loads(p.stdout) == serial.summary
    assert serial.summary["runs"] == ARGS["runs"]
    assert [r["run"] for r in serial.runs] == list(range(ARGS["runs"]))
    # The drawn parameters differ from run to run, within the spread.
    nominal = {p.name: p.default for p in crane.model("overhead").parameters}
    names = serial.parameter_names
    assert serial.runs[0]["params"] != serial.runs[1]["params"]
    for r in serial.runs:
        for name, v in zip(names, r["params"]):
            assert abs(v - nominal[name]) <= 0.2 * abs(nominal[name]) + 1e-12
    frame = serial.to_pandas()
    assert list(frame.index) == list(range(ARGS["runs"])) and "L" in frame.columns


def test_per_run_function_equals_the_serial_run(serial):
    runs = crane.montecarlo_runs("overhead", 2, 4, spread=20, test=2, seed=5)
    assert runs == serial.runs[2:4]


def test_process_pool_equals_serial(serial, process_pool):
    parallel = crane.montecarlo("overhead", executor=process_pool, chunk_size=1, **ARGS)
    assert parallel.summary == serial.summary
    assert parallel.runs == serial.runs


def test_dask_local_cluster_equals_serial(serial, dask_client):
    result = crane.montecarlo("overhead", executor=dask_client.get_executor(), chunk_size=2, **ARGS)
    assert result.summary == serial.summary
    assert result.runs == serial.runs


def test_bad_arguments(cli):
    with pytest.raises(crane.InputError) as e:
        crane.montecarlo("overhead", runs=0)
    p = cli.run("montecarlo", "--model", "overhead", "--runs", 0, check=False)
    assert p.returncode == 2 and str(e.value) in p.stderr
    with pytest.raises(crane.InputError) as e:
        crane.montecarlo("overhead", runs=2, spread=95)
    assert "--spread must be a percentage from 0 to 90." == str(e.value)


def test_a_chunk_size_of_zero_is_refused_as_in_compare(process_pool):
    # None means the default chunking; 0 is no chunk size at all, as `compare` says too.
    with pytest.raises(crane.InputError) as e:
        crane.montecarlo("overhead", runs=2, executor=process_pool, chunk_size=0)
    assert str(e.value) == "--chunk-size must be an integer >= 1, got 0."
