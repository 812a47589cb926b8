"""Shared helpers for the furrow module's pytest suite.

Run through CTest (``ctest --test-dir BUILD -R python``), which sets PYTHONPATH to BUILD/python, FURROW_CLI
to the furrow executable and FURROW_TEST_SHARED_DIR to the shared/ folder; or by hand:

    PYTHONPATH=BUILD/python FURROW_CLI=BUILD/apps/furrow/furrow /usr/bin/python3 -m pytest python/tests
"""
import csv
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under FURROW_TESTS_NO_SKIP=1 (CTest sets it where the build requires the Python module, as
    scripts/test.sh does wherever pybind11 is installed) a skipped test is reported as failed: a suite
    that skips passes without having checked anything."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and os.environ.get("FURROW_TESTS_NO_SKIP") == "1" and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped, and this build does not allow skips (FURROW_TESTS_NO_SKIP=1): {report.longrepr}"


def shared_dir() -> pathlib.Path:
    """The shared/ folder: $FURROW_SHARED, else $FURROW_TEST_SHARED_DIR (set by CTest), else ../shared."""
    for var in ("FURROW_SHARED", "FURROW_TEST_SHARED_DIR"):
        if os.environ.get(var):
            return pathlib.Path(os.environ[var])
    return REPO.parent / "shared"


def reference_path(relative: str) -> pathlib.Path:
    """shared/reference/<relative>; fails the test loudly when it is missing."""
    p = shared_dir() / "reference" / relative
    if not p.exists():
        pytest.fail(f"missing {p}: point FURROW_SHARED at the shared/ folder with data/ and reference/")
    return p


def data_path(relative: str) -> pathlib.Path:
    """shared/data/<relative>; fails the test loudly when it is missing."""
    p = shared_dir() / "data" / relative
    if not p.exists():
        pytest.fail(f"missing {p}: point FURROW_SHARED at the shared/ folder with data/ and reference/")
    return p


def cli() -> str:
    exe = os.environ.get("FURROW_CLI")
    if not exe or not os.path.exists(exe):
        pytest.fail("FURROW_CLI must name the built furrow executable (CTest sets it)")
    return exe


def run_cli(*args):
    return subprocess.run([cli(), *map(str, args)], capture_output=True, text=True)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
