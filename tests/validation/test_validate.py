"""``granulargas validate``: every check passes at test resolution, the report is complete,
an interrupted run resumes, and a failing check is reported and sets the exit status."""

import json
import math

import pytest
from click.testing import CliRunner

from granulargas.cli.main import cli
from granulargas.validation import checks, registry
from granulargas.validation.checks import CHECKS, Outcome, Row, Settings
from granulargas.validation.report import run_validation, write_report

TINY = Settings.named("tiny")


@pytest.mark.parametrize("name", list(CHECKS))
def test_every_check_passes_at_test_resolution(name):
    outcome = CHECKS[name](TINY)
    assert outcome.rows
    for row in outcome.rows:
        assert row.passes, row
        assert row.tolerance > 0 and row.citation


def test_report_files_and_resume(tmp_path):
    out = run_validation(tmp_path, TINY, only=["conservation", "q_scaling"])
    data = write_report(out, tmp_path, TINY)
    saved = json.loads((tmp_path / "validation.json").read_text())
    assert saved["passed"] == data["passed"] == len(saved["checks"])
    for row in saved["checks"]:
        keys = {"check", "reference", "citation", "ours", "error", "tolerance", "passes"}
        assert keys <= set(row)
    assert (tmp_path / "validation_q_scaling.png").is_file()
    text = (tmp_path / "VALIDATION.md").read_text()
    assert "`energy_conservation`" in text and "![q_scaling]" in text
    # a second call reads the finished checks back instead of running them
    before = (tmp_path / "checks" / "q_scaling.json").stat().st_mtime_ns
    logged = []
    again = run_validation(tmp_path, TINY, only=["q_scaling"], log=logged.append)
    assert (tmp_path / "checks" / "q_scaling.json").stat().st_mtime_ns == before
    assert logged and "kept" in logged[0]
    assert again["q_scaling"].rows[0].ours == out["q_scaling"].rows[0].ours
    # other settings: computed anew
    other = Settings("tiny", TINY.replicas, TINY.scale, seed=TINY.seed + 1)
    logged.clear()
    run_validation(tmp_path, other, only=["conservation"], log=logged.append)
    assert "run" in logged[0]


def test_a_failing_check_is_reported_and_exits_1(tmp_path, monkeypatch):
    def bad(settings):
        return Outcome([Row("made_up", "a number", 1.0, "nobody", 2.0, 0.1, 0.3, "fails")])

    monkeypatch.setitem(registry.CHECKS, "made_up", bad)
    res = CliRunner().invoke(cli, ["validate", "-o", str(tmp_path), "--only", "made_up"])
    assert res.exit_code == 1, res.output
    assert "0 of 1 checks pass" in res.output
    text = (tmp_path / "VALIDATION.md").read_text()
    assert "**NO**" in text and "`made_up`" in text
    assert json.loads((tmp_path / "validation.json").read_text())["failed"] == 1


def test_bad_arguments_are_one_line_errors(tmp_path):
    res = CliRunner().invoke(cli, ["validate", "--quick", "--full", "-o", str(tmp_path)])
    assert res.exit_code == 2 and "exclude each other" in res.output
    res = CliRunner().invoke(cli, ["validate", "-o", str(tmp_path), "--only", "nonsense"])
    assert res.exit_code == 2 and "unknown check" in res.output
    assert "Traceback" not in res.output


def test_the_report_runs_every_topic_s_checks():
    from granulargas.validation import (
        checks_containers,
        checks_models,
        checks_particles,
        checks_vibration,
    )

    modules = (checks, checks_particles, checks_models, checks_containers, checks_vibration)
    names = [name for m in modules for name in m.CHECKS]
    assert list(registry.CHECKS) == names


def test_student_t_factor_has_three_sigma_coverage():
    from granulargas.validation.checks import TAIL, student_t_factor

    # nu = 1 (Cauchy) and nu = 2 have closed-form tails; many replicas give the normal's 3
    assert student_t_factor(2) == pytest.approx(math.tan(math.pi * (0.5 - TAIL)), rel=1e-9)
    p = 1.0 - 2.0 * TAIL  # nu = 2: P(T > k) = (1 - k / sqrt(k^2 + 2)) / 2
    assert student_t_factor(3) == pytest.approx(math.sqrt(2.0 * p * p / (1.0 - p * p)), rel=1e-9)
    assert student_t_factor(10_000) == pytest.approx(3.0, abs=2e-3)
    assert student_t_factor(4) > student_t_factor(8) > student_t_factor(12) > 3.0
