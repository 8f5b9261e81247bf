"""Shared fixtures: the repository, the `amnav` binary the package is compared with, and
whether a GPU adapter must be there (AMNAV_REQUIRE_GPU=1, as the Rust tests read it)."""

import os
import pathlib
import subprocess

import pytest

import amnav

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def cli(repo):
    """Runs the `amnav` binary (AMNAV_BIN, or the release build), returning the process."""
    binary = os.environ.get("AMNAV_BIN", str(repo / "target" / "release" / "amnav"))
    if not os.path.exists(binary):
        pytest.fail(f"the amnav binary is not at {binary}: build it with cargo build --release, or set AMNAV_BIN")

    def call(*args, check=True):
        done = subprocess.run([binary, *map(str, args)], cwd=repo, capture_output=True, text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"amnav {' '.join(map(str, args))} failed ({done.returncode}): {done.stderr}")
        return done

    return call


@pytest.fixture(scope="session")
def gpu():
    """Skips a test without a GPU adapter, or fails it when AMNAV_REQUIRE_GPU=1."""
    found = amnav.adapters()
    if not found:
        if os.environ.get("AMNAV_REQUIRE_GPU") == "1":
            pytest.fail("AMNAV_REQUIRE_GPU=1 but no GPU adapter was found (install mesa-vulkan-drivers)")
        pytest.skip("no GPU adapter")
    return found[0]
