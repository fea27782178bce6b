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
