"""One tiny reproduction (all five figures, two workers) shared by the figure tests.

The figure tests then call each figure module on the same output directory with a one-process
runner: every run is loaded from ``DIR/runs``, so each test checks the module's own numbers in
about a second.
"""

import os

import pytest

os.environ.setdefault("NUMBA_NUM_THREADS", "1")


@pytest.fixture(scope="session")
def settings():
    from granulargas.figures.common import Settings

    return Settings.tiny()


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory, settings):
    """(output directory, reproduce() output) of the whole tiny reproduction."""
    from granulargas.figures.reproduce import reproduce

    outdir = tmp_path_factory.mktemp("reproduction")
    out = reproduce(outdir, settings, workers=2)
    return outdir, out


@pytest.fixture
def runner(tiny_run):
    from granulargas.figures.common import Runner

    outdir, _ = tiny_run
    with Runner(outdir, workers=1) as r:
        yield r
