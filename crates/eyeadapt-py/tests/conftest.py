"""Where the tests find the CLI and their files, as the Rust tests do (crates/eyeadapt-test-data/src/lib.rs): the full
data ``../shared/data`` beside the checkout when it is there, else the repository's corpus ``testdata/``;
``EYEADAPT_TEST_DATA`` chooses instead (``corpus``, or a folder laid out as the full data). ``EYEADAPT_BIN`` is the
``eyeadapt`` binary the results are compared with (``run-tests`` builds it)."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

WORKSPACE = pathlib.Path(__file__).resolve().parents[3]


def data_root() -> pathlib.Path:
    chosen = os.environ.get("EYEADAPT_TEST_DATA")
    if chosen == "corpus":
        return WORKSPACE / "testdata"
    if chosen:
        return pathlib.Path(chosen)
    shared = WORKSPACE.parent / "shared" / "data"
    return shared if shared.is_dir() else WORKSPACE / "testdata"


@pytest.fixture(scope="session")
def data() -> pathlib.Path:
    return data_root()


@pytest.fixture(scope="session")
def corpus() -> pathlib.Path:
    """The repository's corpus, whatever the data root (for its derived files, such as the short sequence)."""
    return WORKSPACE / "testdata"


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("EYEADAPT_BIN", WORKSPACE / "target" / "checked" / "eyeadapt"))
    if not path.exists():
        pytest.fail(f"{path}: no eyeadapt binary (run crates/eyeadapt-py/run-tests, which builds it)")
    return path


@pytest.fixture(scope="session")
def run_cli(cli):
    """Run the binary; fail the test with its stderr if it fails."""

    def run(*args: str) -> subprocess.CompletedProcess:
        done = subprocess.run([str(cli), *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done

    return run


def pytest_report_header(config):
    return f"eyeadapt test data: {data_root()}"
