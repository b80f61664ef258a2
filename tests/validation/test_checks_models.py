"""The checks of validation/checks_models.py pass at test resolution, with complete rows."""

import pytest

from granulargas.validation.checks import Settings
from granulargas.validation.checks_models import CHECKS, draw_xy

TINY = Settings.named("tiny")


@pytest.mark.parametrize("name", list(CHECKS))
def test_every_models_check_passes_at_test_resolution(name):
    outcome = CHECKS[name](TINY)
    assert outcome.rows
    for row in outcome.rows:
        assert row.passes, row
        assert row.tolerance > 0 and row.citation
    if outcome.figure is not None:
        from granulargas.figures.common import pyplot

        assert outcome.figure["kind"] == "xy"
        fig, ax = pyplot().subplots()
        draw_xy(outcome.figure, ax)
        assert ax.lines
        pyplot().close(fig)
