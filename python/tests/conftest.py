"""Shared fixtures: the `urplan` CLI binary the bindings are checked against."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli_path():
    env = os.environ.get("URPLAN_BIN")
    if env:
        return pathlib.Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "urplan"
        if p.exists():
            return p
    raise RuntimeError(
        "no urplan binary: set URPLAN_BIN or run `cargo build --bin urplan` (cargo xtask test does)"
    )


class Cli:
    def __init__(self, path):
        self.path = path

    def run(self, *args):
        """(exit code, stdout, stderr) of `urplan ARGS`."""
        p = subprocess.run([str(self.path), *map(str, args)], capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    def json(self, *args):
        rc, out, err = self.run(*args, "--json")
        assert rc == 0, err
        return json.loads(out)

    def error(self, *args):
        """The one-line error of a failing command, without the `urplan: ` prefix."""
        rc, _, err = self.run(*args)
        assert rc != 0
        line = err.strip().splitlines()[-1]
        assert line.startswith("urplan: "), err
        return line[len("urplan: "):]


@pytest.fixture(scope="session")
def cli():
    path = _cli_path()
    assert path.exists(), f"{path}: no such file"
    return Cli(path)


@pytest.fixture(scope="session")
def root():
    return ROOT
