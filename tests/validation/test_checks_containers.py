"""The box's validation checks (barometric equilibrium, energy balance) pass at test
resolution, and their figure is drawn."""

import pytest

from granulargas.validation.checks import Settings
from granulargas.validation.checks_containers import CHECKS
from granulargas.validation.report import _figures

TINY = Settings.named("tiny")


@pytest.mark.parametrize("name", list(CHECKS))
def test_container_checks_pass_at_test_resolution(name, tmp_path):
    outcome = CHECKS[name](TINY)
    assert outcome.rows
    for row in outcome.rows:
        assert row.passes, row
        assert row.tolerance > 0 and row.citation
    if outcome.figure:
        made = _figures({name: outcome}, tmp_path)
        assert (tmp_path / made[name]).is_file()
