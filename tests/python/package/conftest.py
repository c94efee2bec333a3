"""Fixtures of the Python package's tests: the installed `isolator`
package, the `isolator` command it is compared with (ISOLATOR_CLI, else
target/release/isolator), and the independent numpy/scipy model one
folder up (reference_model.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(HERE.parent))


@pytest.fixture(scope="session")
def cli() -> str:
    exe = os.environ.get("ISOLATOR_CLI", str(ROOT / "target" / "release" / "isolator"))
    if not Path(exe).is_file():
        pytest.fail(f"the isolator command is not built at {exe} (cargo build --release -p isolator-cli)")
    return exe


@pytest.fixture(scope="session")
def run(cli):
    """run(*args) -> stdout of the isolator command, which must succeed."""

    def go(*args: str) -> str:
        out = subprocess.run([cli, *args], check=True, capture_output=True, text=True)
        return out.stdout

    return go


@pytest.fixture(scope="session")
def run_json(run):
    return lambda *args: json.loads(run(*args))


@pytest.fixture(scope="session")
def paper():
    import isolator

    return isolator.Isolator.preset("paper")


@pytest.fixture(scope="session")
def presets_dir() -> Path:
    return ROOT / "presets"
