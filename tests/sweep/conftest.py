"""Fixtures of the sweep tests."""

import pytest

from tests.sweep.helpers import small_spec


@pytest.fixture(scope="session")
def serial_sweep(tmp_path_factory):
    """The small sweep, run once in this process: the reference of the back-end tests."""
    from granulargas.sweep import run_sweep

    out = tmp_path_factory.mktemp("serial")
    report = run_sweep(small_spec(), out, workers=1, progress=False)
    assert report.ok and report.ran == 8
    return out
