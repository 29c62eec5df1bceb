"""Shared fixtures of the Python suite: the repository root, the command-line binary, and a
helper running it (tests compare the module with `regiontrack` itself)."""
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def scene_path(name):
    return os.path.join(ROOT, "scenes", name)


@pytest.fixture(scope="session")
def binary():
    path = os.environ.get("REGIONTRACK_BINARY")
    for candidate in ("build/app/cli/regiontrack", "build/app/regiontrack"):
        if not path and os.path.isfile(os.path.join(ROOT, candidate)):
            path = os.path.join(ROOT, candidate)
    if not path or not os.path.isfile(path):
        pytest.skip("the regiontrack binary is not built (REGIONTRACK_BINARY)")
    return path


@pytest.fixture(scope="session")
def cli(binary):
    def run(*args):
        return subprocess.run([binary, *args], capture_output=True, text=True, cwd=ROOT)
    return run
