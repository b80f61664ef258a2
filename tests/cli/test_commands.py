"""The command line: summaries, JSON keys, result files, errors without tracebacks."""

import json

import pytest
from click.testing import CliRunner

from granulargas.cli.main import cli

ENGINE_KEYS = {
    "n",
    "phi",
    "eta",
    "geometry",
    "radius",
    "box_area",
    "seed",
    "collisions",
    "wall_collisions",
    "events",
    "sim_time",
    "wall_time_s",
    "collisions_per_s",
    "temperature",
    "collision_rate",
    "pressure",
    "tc_events",
    "kinetic_energy_initial",
    "kinetic_energy_final",
}
HEATING_KEYS = {
    "heating",
    "q",
    "q_pair",
    "heatings",
    "sigma_x",
    "kurtosis",
    "a2",
    "samples",
    "warmup_time",
}


def _run(args):
    result = CliRunner().invoke(cli, args)
    return result.exit_code, result.output


def test_run_json_has_the_engine_keys():
    code, out = _run(
        [
            "run",
            "--geometry",
            "periodic",
            "--n",
            "100",
            "--phi",
            "0.1",
            "--eta",
            "1",
            "--collisions",
            "2000",
            "--seed",
            "3",
            "--json",
        ]
    )
    assert code == 0, out
    s = json.loads(out)
    assert ENGINE_KEYS <= set(s)
    assert "compressibility" in s
    assert s["collisions"] == 2000 and s["seed"] == 3 and s["n"] == 100
    assert s["kinetic_energy_final"] == pytest.approx(s["kinetic_energy_initial"], rel=1e-10)
    assert s["collision_rate"] == pytest.approx(2 * s["collisions"] / (100 * s["sim_time"]))


def test_run_boundary_heating_writes_a_result_file(tmp_path):
    out_file = tmp_path / "run.h5"
    code, out = _run(
        [
            "run",
            "--geometry",
            "circle",
            "--heating",
            "boundary",
            "--n",
            "60",
            "--phi",
            "0.05",
            "--eta",
            "0.8",
            "--collisions-per-disk",
            "40",
            "--seed",
            "1",
            "--json",
            "-o",
            str(out_file),
        ]
    )
    assert code == 0, out
    s = json.loads(out)
    assert (ENGINE_KEYS | HEATING_KEYS) <= set(s)
    assert s["output"] == str(out_file)
    assert s["q_pair"] == pytest.approx(2 * s["q"])
    code, out = _run(["analyze", str(out_file), "--json"])
    assert code == 0, out
    assert json.loads(out)["q"] == s["q"]


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--eta", "1.5"], "eta must be in [0, 1]"),
        (["--eta", "1", "--heating", "uniform", "--dt", "1"], "no steady state"),
        (["--n", "1"], "n must be an integer >= 2"),
        (["--phi", "0"], "phi must be in (0, 0.85]"),
        (["--phi", "0.84"], "phi=0.84 cannot be placed"),
        (["--collisions", "-5"], "collisions must be an integer >= 0"),
        (["--time", "-1"], "time must be a number >= 0"),
        (["--heating", "boundary"], "heating='boundary' needs geometry='circle'"),
        (["--heating", "uniform", "--dt", "-1"], "dt must be a number > 0"),
        (
            ["--geometry", "circle", "--heating", "boundary", "--ring", "0.5,1.5"],
            "r_out <= box_radius",
        ),
    ],
)
def test_bad_input_is_a_clear_error(args, needle):
    code, out = _run(["run", "--n", "50", "--phi", "0.1", "--eta", "0.8", *args])
    assert code == 2
    assert needle in out
    assert "Traceback" not in out


def test_unknown_geometry_is_refused():
    code, out = _run(["run", "--geometry", "hexagon"])
    assert code != 0 and "hexagon" in out


def test_config_file(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        'n = 80\nphi = 0.1\neta = 0.9\nheating = "uniform"\ndt = 0.5\ncollisions = 3000\nseed = 2\n'
    )
    code, out = _run(["run", str(cfg), "--json"])
    assert code == 0, out
    s = json.loads(out)
    assert s["n"] == 80 and s["heating"] == "uniform"
    cfg.write_text("n = 80\nbogus = 1\n")
    code, out = _run(["run", str(cfg)])
    assert code == 2 and "bogus" in out


def test_sigterm_then_resume_equals_uninterrupted_run(tmp_path):
    """A run killed with SIGTERM saves its checkpoint; --resume finishes it bit for bit."""
    import signal
    import subprocess
    import sys
    import time

    import numpy as np

    import granulargas as gg

    args = [
        "run",
        "--geometry",
        "circle",
        "--heating",
        "boundary",
        "--n",
        "200",
        "--phi",
        "0.05",
        "--eta",
        "0.8",
        "--collisions-per-disk",
        "8000",
        "--seed",
        "4",
    ]
    ckpt = tmp_path / "run.ckpt"
    cmd = [
        sys.executable,
        "-m",
        "granulargas",
        *args,
        "--checkpoint",
        str(ckpt),
        "--checkpoint-every",
        "0.2",
        "-o",
        str(tmp_path / "resumed.h5"),
        "--no-progress",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not ckpt.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)  # the first periodic checkpoint proves the run is under way
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip("the run finished before it could be interrupted")
    assert proc.returncode == 128 + signal.SIGTERM, err  # the shell convention, as sweeps
    assert b"checkpoint saved" in err and ckpt.exists()
    code, out = _run(
        [*args, "--checkpoint", str(ckpt), "--resume", "-o", str(tmp_path / "resumed.h5")]
    )
    assert code == 0, out
    code, out = _run([*args, "-o", str(tmp_path / "full.h5")])
    assert code == 0, out
    a, b = gg.load(tmp_path / "full.h5"), gg.load(tmp_path / "resumed.h5")
    np.testing.assert_array_equal(a.histogram.counts, b.histogram.counts)
    np.testing.assert_array_equal(a.state["velocities"], b.state["velocities"])
    assert a.scalars["collisions"] == b.scalars["collisions"]


def _one_line_error(code, out):
    assert code == 2, out
    assert "Traceback" not in out
    lines = out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out
    return lines[0]


@pytest.mark.parametrize(
    "args,needle",
    [
        (["run", "--n", "1000000000"], "GB of memory"),
        (["run", "--heating", "uniform", "--dt", "1e-300", "--eta", "0.8"], "heating steps"),
        (["run", "--collisions-per-disk", "1e300"], "pair collisions"),
        (["meanfield", "--n", "1000", "--collisions", "1000000000000000"], "GB of memory"),
        (["meanfield", "--n", "1000", "--q", "1e9"], "events"),
    ],
)
def test_infeasible_runs_are_refused_up_front(args, needle):
    """One line and exit status 2 at once, instead of a MemoryError or a run without end."""
    import time

    t0 = time.perf_counter()
    line = _one_line_error(*_run(args))
    assert needle in line
    assert time.perf_counter() - t0 < 2.0


def test_files_the_user_names_are_user_errors(tmp_path):
    line = _one_line_error(*_run(["analyze", str(tmp_path / "missing.h5")]))
    assert "no such result file" in line
    (tmp_path / "a_file").write_text("")
    line = _one_line_error(
        *_run(
            [
                "run",
                "--n",
                "30",
                "--phi",
                "0.1",
                "--collisions",
                "100",
                "-o",
                str(tmp_path / "a_file" / "run.h5"),
            ]
        )
    )
    assert "cannot write the result file" in line
    line = _one_line_error(*_run(["run", str(tmp_path / "missing.toml")]))
    assert "missing.toml" in line


def test_a_bug_is_not_a_user_error(monkeypatch):
    """An exception that is not the project's own keeps its traceback: exit status 1."""
    import granulargas.io.run

    def broken(*args, **kwargs):
        raise KeyError("a bug")

    monkeypatch.setattr(granulargas.io.run, "simulate", broken)
    result = CliRunner().invoke(cli, ["run", "--n", "30", "--phi", "0.1"])
    assert result.exit_code == 1
    assert isinstance(result.exception, KeyError)
    assert "error:" not in result.output


def test_a_bug_shows_its_traceback_on_the_command_line():
    import subprocess
    import sys

    code = (
        "import granulargas.analysis.summary as s, granulargas.cli.main as m\n"
        "def broken(*a, **k):\n    raise KeyError('a bug')\n"
        "s.summarize = broken\nm.main()\n"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            code,
            "run",
            "--n",
            "30",
            "--phi",
            "0.1",
            "--collisions",
            "100",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1, proc.stderr
    assert "Traceback (most recent call last)" in proc.stderr
    assert "KeyError: 'a bug'" in proc.stderr
