"""Shared fixtures: the CLI binary (the reference every answer is compared with)
and one two-worker Dask cluster for the grid tests."""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def cli_path() -> pathlib.Path:
    """$PLATOON_BIN, else target/release/platoon of cargo's target dir."""
    if os.environ.get("PLATOON_BIN"):
        return pathlib.Path(os.environ["PLATOON_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "platoon"


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI; returns (exit code, stdout, stderr)."""
    exe = cli_path()
    if not exe.is_file():
        pytest.fail(f"{exe}: no platoon binary; run `cargo build --release` or set PLATOON_BIN")

    def run(*args, cwd=None):
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, cwd=cwd)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """Runs the CLI with --format json and parses its stdout."""

    def run(*args):
        code, out, err = cli(*args, "--format", "json")
        assert out, f"no JSON from platoon {' '.join(map(str, args))}: {err}"
        return json.loads(out)

    return run


@pytest.fixture(scope="session")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0")
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def without(d, drop=("elapsed_ms", "replay", "trace", "files")):
    """A JSON document without the fields that differ between two runs of the
    same question (wall-clock times, the replay command's wording, the files written)."""
    if isinstance(d, dict):
        return {k: without(v, drop) for k, v in d.items() if k not in drop}
    if isinstance(d, list):
        return [without(v, drop) for v in d]
    return d
