"""Paths the tests share: the repository, the bundled clip and the `mouthpiece` CLI to compare
with (MOUTHPIECE_CLI, which tools/test-bindings.sh sets; else the workspace's release build)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
CLIP = ROOT / "fixtures" / "librivox" / "austen-0870.flac"


@pytest.fixture(scope="session")
def cli():
    path = pathlib.Path(os.environ.get("MOUTHPIECE_CLI", ROOT / "target" / "release" / "mouthpiece"))
    if not path.exists():
        pytest.fail(f"{path} is missing: build it with `cargo build --release -p mouthpiece`")

    def run(*args: str) -> str:
        return subprocess.run([str(path), *args], check=True, capture_output=True, text=True).stdout

    return run
