"""Shared fixtures: the repository, the `amnav` binary the package is compared with, whether a
GPU adapter must be there (AMNAV_REQUIRE_GPU=1, as the Rust tests read it), and a live
one-node Slurm (AMNAV_REQUIRE_SLURM=1 makes its absence a failure)."""

import _thread
import contextlib
import os
import pathlib
import signal
import subprocess
import threading

import pytest

import amnav

# torch's compiler stack (triton, which torch.optim imports on its first use) carries an LLVM of
# its own: imported after Mesa's llvmpipe has been loaded (the OpenGL tests), it crashes the
# process; imported first, both work. So it is imported before any test runs.
try:
    import torch._dynamo  # noqa: F401
except ImportError:
    pass

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session", autouse=True)
def _sb3_logs_in_the_tests_folder(tmp_path_factory):
    # stable-baselines3's default logger makes a folder in the system's temporary folder on each
    # learn() (the SB3 tests, the guide's PPO example): the tests' go in their own.
    os.environ["SB3_LOGDIR"] = str(tmp_path_factory.mktemp("sb3-log"))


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


@pytest.fixture(scope="session")
def slurm(tmp_path_factory):
    """A live one-node Slurm for the session; SLURM_CONF points at it."""
    folder = tmp_path_factory.mktemp("slurm")
    started = subprocess.run(
        [str(REPO / "scripts" / "slurm-local"), "start", str(folder)], capture_output=True, text=True
    )
    if started.returncode != 0:
        reason = started.stderr.strip() or f"scripts/slurm-local exited {started.returncode}"
        if os.environ.get("AMNAV_REQUIRE_SLURM") == "1":
            pytest.fail(f"AMNAV_REQUIRE_SLURM=1 but no Slurm: {reason}")
        pytest.skip(f"skipped: {reason}")
    os.environ["SLURM_CONF"] = started.stdout.strip()
    yield folder
    subprocess.run([str(REPO / "scripts" / "slurm-local"), "stop", str(folder)], check=True)
    os.environ.pop("SLURM_CONF", None)


@pytest.fixture
def ctrl_c():
    """`with ctrl_c(0.5): ...` presses Ctrl-C in the main thread after 0.5 s, with Python's own
    SIGINT handler installed meanwhile, as in a terminal (a process started in the background of
    a non-interactive shell begins with SIGINT ignored, and then interrupt_main does nothing)."""

    @contextlib.contextmanager
    def after(seconds: float):
        previous = signal.signal(signal.SIGINT, signal.default_int_handler)
        timer = threading.Timer(seconds, _thread.interrupt_main)
        timer.start()
        try:
            yield
        finally:
            timer.cancel()
            signal.signal(signal.SIGINT, previous)

    return after
