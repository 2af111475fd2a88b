"""Shared fixtures of the `lagoon` package's tests (run by `tests/python_package.rs`, or
`.venv/bin/python -m pytest python/tests` after `scripts/setup.sh`)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def lagoon_bin() -> Path:
    """The `lagoon` binary: `LAGOON_BIN` (set by the Rust test that runs pytest), else the
    release build in cargo's target directory."""
    if "LAGOON_BIN" in os.environ:
        return Path(os.environ["LAGOON_BIN"])
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "release" / "lagoon"


@pytest.fixture(scope="session")
def lagoon_cli():
    """Runs the `lagoon` command; returns the completed process."""
    binary = lagoon_bin()
    if not binary.exists():
        pytest.fail(f"{binary} missing: run `cargo build --release` first (or set LAGOON_BIN)")

    def run(*args: str, check: bool = True) -> subprocess.CompletedProcess:
        done = subprocess.run([str(binary), *args], capture_output=True, text=True, cwd=REPO)
        if check and done.returncode != 0:
            raise AssertionError(f"lagoon {' '.join(args)} failed:\n{done.stderr}")
        return done

    return run
