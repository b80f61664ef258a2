"""The vibrating-wall checks of ``granulargas validate`` pass at the tests' size."""

from granulargas.validation.checks import Settings
from granulargas.validation.checks_vibration import CHECKS


def test_vibration_checks_pass_tiny():
    for name, check in CHECKS.items():
        outcome = check(Settings.named("tiny"))
        assert outcome.rows, name
        for row in outcome.rows:
            assert row.passes, row.to_dict()
