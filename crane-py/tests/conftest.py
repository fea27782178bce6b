"""Shared fixtures: the command-line binary the package is compared with."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _binary():
    """The built `crane` binary: $CRANE_BIN, else target/{debug,release}/crane under
    $CARGO_TARGET_DIR or the repository; None to fall back to `cargo run`."""
    if os.environ.get("CRANE_BIN"):
        return [os.environ["CRANE_BIN"]]
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for profile in ("debug", "release"):
        exe = target / profile / "crane"
        if exe.is_file():
            return [str(exe)]
    return ["cargo", "run", "--quiet", "--bin", "crane", "--"]


class Cli:
    def __init__(self):
        self.cmd = _binary()

    def run(self, *args, check=True):
        p = subprocess.run(
            self.cmd + [str(a) for a in args], cwd=ROOT, capture_output=True, text=True
        )
        if check and p.returncode != 0:
            raise AssertionError(f"crane {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
        return p

    def json(self, *args):
        return json.loads(self.run(*args).stdout)


@pytest.fixture(scope="session")
def cli():
    return Cli()


@pytest.fixture(scope="session")
def process_pool():
    """A pool of two spawned processes, shared by the tests that distribute runs (a worker
    imports the package afresh, as on another machine)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as pool:
        yield pool


@pytest.fixture(scope="session")
def dask_client():
    """A dask.distributed client of a local cluster of two worker processes, shared likewise."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            yield client
