"""A real ``accrete serve`` for the client tests: started once per test session on a free
loopback port with a fresh SQLite file in a temporary directory, with a token, one worker
on one thread and fast heartbeats; stopped (SIGTERM) at the end.

The binary is ``$ACCRETE_BIN`` (``cargo test`` sets it through ``tests/e2e/python_client.rs``)
or else ``target/debug/accrete`` of this repository.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "src"))

from accrete_client import Client  # noqa: E402

TOKEN = "test-token-for-pytest"
REPO = pathlib.Path(__file__).resolve().parents[3]


def _binary() -> str:
    path = os.environ.get("ACCRETE_BIN") or str(REPO / "target" / "debug" / "accrete")
    if not os.access(path, os.X_OK):
        pytest.fail(f"no accrete binary at {path}: run `cargo build` or set ACCRETE_BIN", pytrace=False)
    return path


def start_server(db: pathlib.Path, port: int = 0):
    """Start `accrete serve` on 127.0.0.1:PORT (0: a free one) with the SQLite file `db`;
    returns the process and its URL once it listens."""
    args = [
        _binary(), "serve", "--bind", f"127.0.0.1:{port}", "--database-url", f"sqlite://{db}",
        "--workers", "1", "--threads-per-run", "1", "--token", TOKEN, "--node-id", "pytest",
        "--heartbeat-seconds", "0.2", "--poll-seconds", "0.2",
    ]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, text=True, env={**os.environ, "RUST_LOG": "warn"})
    line = proc.stdout.readline().strip()
    if not line.startswith("accrete service listening on http://"):
        stop_server(proc)
        pytest.fail(f"accrete serve did not start: {line!r} (exit {proc.poll()})", pytrace=False)
    return proc, line.rsplit(" ", 1)[-1]


def stop_server(proc: subprocess.Popen) -> None:
    """SIGTERM (running runs give their claims back), then wait for the exit."""
    proc.terminate()
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


@pytest.fixture(scope="session")
def server(tmp_path_factory):
    """URL of the running test server."""
    proc, url = start_server(tmp_path_factory.mktemp("accrete") / "accrete.db")
    try:
        yield url
    finally:
        stop_server(proc)


@pytest.fixture()
def client(server):
    with Client(server, token=TOKEN) as c:
        yield c
