"""Shared fixtures: the repository root and the `vdbench` binary whose
output the package must reproduce (VDBENCH_BIN, default
target/debug/vdbench: `cargo test --workspace` and `.ci/run` build it)."""
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Runs the binary in the repository root; returns the CompletedProcess."""
    path = os.environ.get("VDBENCH_BIN") or str(REPO / "target" / "debug" / "vdbench")
    if not os.path.exists(path):
        if os.environ.get("VDBENCH_BIN"):
            pytest.fail(f"VDBENCH_BIN={path} does not exist")
        pytest.skip(f"{path} not built (cargo build -p vdbench) and VDBENCH_BIN not set")

    def run(*args, check=True):
        p = subprocess.run([path, *map(str, args)], cwd=REPO, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"vdbench {' '.join(map(str, args))} exited {p.returncode}:\n"
                                 f"{p.stderr}")
        return p

    return run


@pytest.fixture(autouse=True)
def in_repo(monkeypatch):
    """Tests run in the repository root, as the CLI's examples do (external
    estimators' commands are relative to it)."""
    monkeypatch.chdir(REPO)


def close(a, b, tol=1e-12):
    """Equal numbers (NaN/None alike), recursively through dicts and lists."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), (a.keys(), b.keys())
        for k in a:
            close(a[k], b[k], tol)
        return
    if isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b)
        for x, y in zip(a, b):
            close(x, y, tol)
        return
    if isinstance(a, float) or isinstance(b, float):
        assert a is not None and b is not None, (a, b)
        assert abs(a - b) <= tol * max(1.0, abs(a)), (a, b)
        return
    assert a == b, (a, b)
