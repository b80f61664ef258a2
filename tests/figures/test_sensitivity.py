"""``reproduce --sensitivity``: variations of the modelling choices, at test resolution.

One tiny reproduction of Fig. 2 with the wall-kick and fit-window variations of its statements
(a few seconds); the other groups are checked on the tasks they make (no runs).
"""

import json
import math

import pytest
from click.testing import CliRunner

from granulargas.api.engine import enskog_collision_rate
from granulargas.figures import fig2, fig4, sensitivity
from granulargas.figures.common import Runner
from granulargas.figures.sensitivity import (
    DEFAULT,
    FIT,
    TC,
    WALL,
    Outcome,
    Variation,
    VariedRunner,
    variations,
)

STATEMENTS = ("fig2:4", "fig2:6", "fig2:8")


@pytest.fixture(scope="module")
def study(tmp_path_factory, settings):
    from granulargas.figures.reproduce import reproduce

    outdir = tmp_path_factory.mktemp("sensitivity")
    out = reproduce(
        outdir,
        settings,
        workers=2,
        only=["fig2"],
        sensitivity={"groups": [WALL, FIT], "statements": list(STATEMENTS)},
    )
    return outdir, out


def _variation(group, name_part, settings):
    return next(v for v in variations(settings) if v.group == group and name_part in v.name)


def test_outputs_and_fields(study, settings):
    outdir, _ = study
    n_wall = sum(v.group == WALL for v in variations(settings))
    doc = json.loads((outdir / "sensitivity.json").read_text())
    entries = doc["entries"]
    assert {e["id"] for e in entries} == set(STATEMENTS)
    for e in entries:
        assert {"statement", "variation", "ours", "error", "agrees"} <= set(e)
        assert e["statement"] and isinstance(e["agrees"], bool)
        assert math.isfinite(e["ours"]) and e["error"] > 0
    # per statement: the default, the wall kicks and four alpha1 windows
    for sid in STATEMENTS:
        mine = [e for e in entries if e["id"] == sid]
        assert [e["default"] for e in mine].count(True) == 1
        assert {e["group"] for e in mine} == {"default", WALL, FIT}
        assert len(mine) == 1 + n_wall + 4
        assert (outdir / "sensitivity" / f"{sid.replace(':', '-')}.png").stat().st_size > 1000
    md = (outdir / "SENSITIVITY.md").read_text()
    assert "| # | Statement | Covered because | Verdict |" in md
    for sid in STATEMENTS:
        assert doc["verdicts"][sid] in md
        assert (
            doc["verdicts"][sid].split(":")[0] in ("robust agreement", "robust disagreement")
            or "agrees under" in doc["verdicts"][sid]
            or doc["verdicts"][sid].startswith("fragile agreement")
        )
    assert "[SENSITIVITY.md](SENSITIVITY.md)" in (outdir / "REPRODUCTION.md").read_text()


def test_default_entries_are_the_reproduction(study):
    """The default entry of a statement is the reproduction's own row and number."""
    outdir, _ = study
    rows = json.loads((outdir / "reproduction.json").read_text())
    checks = json.loads((outdir / "checks.json").read_text())["checks"]["fig2"]
    doc = json.loads((outdir / "sensitivity.json").read_text())
    for e in doc["entries"]:
        if not e["default"]:
            continue
        row = rows[e["number"] - 1]
        assert row["statement"] == e["statement"] and row["agrees"] == e["agrees"]
        key = {
            "fig2:4": "boundary eta=0.9",
            "fig2:6": "boundary eta=0.6",
            "fig2:8": "boundary eta=0.4",
        }[e["id"]]
        assert e["ours"] == checks[key]["alpha1"]
        assert e["error"] == checks[key]["alpha1_err"]


def test_fixed_wall_kick_reruns_the_boundary_runs(study, settings):
    outdir, out = study
    with Runner(outdir) as runner:
        v = _variation(WALL, "fixed", settings)
        base = fig2.boundary_spec(fig2.N, fig2.PHI, 0.6, settings)
        varied = VariedRunner(runner, v).map(base)
        assert varied.params["wall_kick"] == "fixed" and base.params["wall_kick"] == "halfnormal"
        assert (varied.seed, varied.batches) == (base.seed, base.batches)
        assert runner.path(varied).exists()  # run by the study, in the same cache
        res = runner.run(varied)
        assert res.params["wall_kick"] == "fixed"
    outs = [o for o in out["sensitivity"]["outcomes"] if o.statement.sid == "fig2:6"]
    e = next(o for o in outs if o.variation == v)
    d = next(o for o in outs if o.variation.default)
    assert e.value != d.value  # a different wall gives a different distribution


def test_refit_with_the_default_window_is_the_default(study, settings):
    """The fit-window path, given the reproduction's own window, returns its numbers."""
    outdir, _ = study
    checks = json.loads((outdir / "checks.json").read_text())["checks"]
    with Runner(outdir) as runner:
        v = Variation(FIT, "α1 over 0.5 ≤ |c| ≤ 1.5", window=("alpha1", 0.5, 1.5))
        c = sensitivity._fit_checks("fig2", checks, settings, runner, v)
    for key in ("boundary eta=0.9", "boundary eta=0.6", "boundary eta=0.4"):
        assert c[key]["alpha1"] == pytest.approx(checks["fig2"][key]["alpha1"], abs=1e-12)
        assert c[key]["alpha1_err"] == pytest.approx(checks["fig2"][key]["alpha1_err"], rel=1e-9)


def test_variation_tasks(settings):
    """TC in mean free times, the ring only on sampling runs, lengths, uniform untouched."""
    curve = fig2.boundary_spec(350, 0.05, 0.8, settings)
    q_only = fig4.inset_spec(350, 0.05, settings)
    uniform = fig2.calibration.pilot_spec(
        fig2.calibration.Calibration(350, 0.02, 0.8, 120.0), 0.007, 10.0, settings
    )
    vr = VariedRunner(None, _variation(TC, "1e-07", settings))
    p = curve.parameters()
    tau = 1.0 / enskog_collision_rate(p.n / p.box_area, p.radius, p.phi, p.temperature)
    assert vr.map(curve).params["tc"] == pytest.approx(1e-7 * tau, rel=1e-5)
    assert vr.map(uniform) is uniform
    ring = VariedRunner(None, _variation("sampling ring", "0.3", settings))
    assert tuple(ring.map(curve).params["ring"]) == (0.3, 0.5)
    assert ring.map(q_only) is q_only  # q does not depend on where velocities are sampled
    length = VariedRunner(None, _variation("run length", "0.5", settings))
    assert length.map(curve).params["samples"] == round(0.5 * curve.params["samples"])
    assert length.map(q_only).params["collisions_per_disk"] == pytest.approx(
        0.5 * q_only.params["collisions_per_disk"]
    )
    assert length.map(uniform) is uniform  # pilots calibrate dt; not a run length
    labels = {v.label for v in variations(settings)}
    assert len(labels) == len(variations(settings))  # every variation distinguishable
    thermal = VariedRunner(None, _variation(WALL, "thermal", settings)).map(curve)
    assert thermal.params["wall_kick"] == "thermal"
    assert thermal.params["wall_temperature"] == curve.params["kick"] ** 2
    thr = VariedRunner(None, _variation(TC, "below a normal speed of 0.01", settings)).map(curve)
    assert (thr.params["restitution"], thr.params["tc"]) == ("threshold", 0.0)
    assert thr.params["threshold_speed"] == pytest.approx(0.01 * curve.params["kick"])
    # a statement that depends on some runs only: the others stay at their default
    only = sensitivity._only([sensitivity.BY_ID["fig4:8"]], "fig4", ring.variation)
    panel_c = fig2.boundary_spec(100, 0.4, 0.8, settings)
    panel_a = fig2.boundary_spec(100, 1e-3, 0.8, settings)
    ring_c = VariedRunner(None, ring.variation, only)
    assert tuple(ring_c.map(panel_c).params["ring"]) == (0.3, 0.5)
    assert ring_c.map(panel_a) is panel_a
    with pytest.raises(ValueError, match="sensitivity group"):
        variations(settings, ["wall colour"])


def _outcome(default, agrees, consistent="yes (free)"):
    st = sensitivity.BY_ID["fig2:6"]
    v = DEFAULT if default else Variation(FIT, f"w{agrees}{consistent}", consistent=consistent)
    return Outcome(st, v, 1.0, 0.1, agrees)


def test_verdicts():
    st = sensitivity.BY_ID["fig2:6"]
    v = sensitivity.verdict
    assert v(st, [_outcome(True, False), _outcome(False, False)]).startswith("robust disagreement")
    assert v(st, [_outcome(True, True), _outcome(False, True)]).startswith("robust agreement")
    text = v(
        st, [_outcome(True, False), _outcome(False, True), _outcome(False, True, "no: not random")]
    )
    assert text.startswith("agrees under 2 of 2 variations")
    assert "consistent with the text" in text and "not the paper's text: not random" in text
    assert v(st, [_outcome(True, True), _outcome(False, False)]).startswith("fragile agreement")


def test_unknown_statement_and_cli_option(tmp_path):
    with pytest.raises(ValueError, match="unknown statement"):
        sensitivity._statement("fig9:1")
    from granulargas.cli.reproduce import reproduce_command

    res = CliRunner().invoke(reproduce_command, ["--help"])
    assert res.exit_code == 0 and "--sensitivity" in res.output
