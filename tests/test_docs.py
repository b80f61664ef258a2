"""The documentation site builds strictly, and every example runs and produces what it claims.

The examples run as scripts (``__main__``) at reduced statistics
(``GRANULARGAS_EXAMPLE_SCALE``), each in its own empty directory; the checks are on what they
print and the figure they save. The site is built with ``mkdocs build --strict`` into a
temporary directory: any warning (a broken link or anchor, a page missing from the navigation,
a docstring griffe cannot parse) fails the test.
"""

from __future__ import annotations

import math
import re
import runpy
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
GALLERY = ROOT / "docs" / "gallery"
SCALE = "0.02"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def run_example(tmp_path, monkeypatch, capsys):
    """Run ``examples/NAME.py`` as ``__main__`` in an empty directory; return what it printed.

    In this process rather than a subprocess: the imports (Numba, matplotlib) are then paid
    once for all examples, which is most of their run time at reduced size.
    """

    def run(name: str) -> str:
        monkeypatch.setenv("GRANULARGAS_EXAMPLE_SCALE", SCALE)
        monkeypatch.chdir(tmp_path)
        capsys.readouterr()
        runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__")
        return capsys.readouterr().out

    return run


def numbers(text: str, key: str) -> list[float]:
    """Every value printed as ``key = value`` (in order)."""
    return [float(v) for v in re.findall(rf"\b{re.escape(key)} = ([-+0-9.eE]+|nan|inf)", text)]


def check_png(path: Path) -> None:
    """A real image of a plausible size was written (not an empty or truncated file)."""
    assert path.is_file(), f"{path.name} was not written"
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path.name} is not a PNG"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 300 and height >= 200, (width, height)
    assert len(data) > 10_000, f"{path.name} is nearly empty ({len(data)} bytes)"


def test_quickstart(run_example, tmp_path):
    out = run_example("quickstart")
    (q,), (kurtosis,) = numbers(out, "q"), numbers(out, "kurtosis")
    (alpha1,), (alpha2,) = numbers(out, "alpha1"), numbers(out, "alpha2")
    (samples,) = numbers(out, "samples")
    assert samples >= 20_000
    # Boundary heating at eta = 0.6: heated rarely (q ~ 0.07 in the full run), a fat tail.
    assert math.isfinite(q) and 0.02 < q < 0.2
    assert kurtosis > 4.5
    assert 1.0 < alpha1 < 2.2 and 0.5 < alpha2 < alpha1 - 0.2
    check_png(tmp_path / "quickstart.png")


def test_q_collapse(run_example, tmp_path):
    out = run_example("q_collapse")
    q = numbers(out, "q")
    kurtosis = numbers(out, "kurtosis")
    assert len(q) == 3 and all(math.isfinite(x) and x > 0 for x in q)
    # A and B share N phi = 8 and so q; C (N phi = 2) is heated more often and closer to Gaussian.
    assert abs(q[0] / q[1] - 1) < 0.05
    assert q[2] > 1.5 * max(q[0], q[1])
    assert abs(kurtosis[0] - kurtosis[1]) < 0.3 and kurtosis[2] < min(kurtosis[:2]) - 0.3
    same = float(re.search(r"same q \(A, B\): largest difference = ([0-9.]+)", out).group(1))
    other = float(re.search(r"different q \(A, C\): largest difference = ([0-9.]+)", out).group(1))
    assert same < other
    check_png(tmp_path / "q_collapse.png")


def test_model_vs_simulation(run_example, tmp_path):
    out = run_example("model_vs_simulation")
    q = numbers(out, "q")
    kurtosis = numbers(out, "kurtosis")
    assert len(q) == 2 and all(math.isfinite(x) and x > 0 for x in q)
    # The model runs at the simulation's q: realised to ~1 % with >= 2e5 collisions.
    assert abs(q[1] / q[0] - 1) < 0.05
    # Both are overpopulated at q ~ 0.08 and agree qualitatively (full size: 4.17 vs 4.29).
    assert all(k > 3.5 for k in kurtosis)
    assert abs(kurtosis[1] / kurtosis[0] - 1) < 0.2
    check_png(tmp_path / "model_vs_simulation.png")


def test_vibrated_cell(run_example, tmp_path):
    out = run_example("vibrated_cell")
    (gamma,), (q,), (kurtosis,) = numbers(out, "Gamma"), numbers(out, "q"), numbers(out, "kurtosis")
    (alpha1,), (alpha2,) = numbers(out, "alpha1"), numbers(out, "alpha2")
    (alpha_rm,) = numbers(out, "alpha_rm_range")
    assert gamma == 32
    # Shaken from below, the band is heated rarely (full size: q = 0.0135, kurtosis 3.55,
    # alpha1 1.96, alpha2 1.54; at this size 0.012, 4.8, 1.72, 1.20): overpopulated tails.
    assert 0.005 < q < 0.04
    assert kurtosis > 3.15
    assert alpha2 < alpha1 and 1.2 < alpha_rm < 2.1
    check_png(tmp_path / "vibrated_cell.png")


def test_vibrated_layer(run_example, tmp_path):
    out = run_example("vibrated_layer")
    (q,), (kurtosis,) = numbers(out, "q"), numbers(out, "kurtosis")
    (alpha1,), (alpha2,) = numbers(out, "alpha1"), numbers(out, "alpha2")
    # heated more often than the cell's band (full size: q = 0.044, kurtosis 3.35; here
    # 0.065, 3.43), nearer a Gaussian, with a weaker tail
    assert 0.02 < q < 0.12
    assert 2.9 < kurtosis < 3.9
    assert 1.4 < alpha2 < alpha1 + 0.1
    check_png(tmp_path / "vibrated_layer.png")


def test_every_example_is_tested_and_in_the_gallery():
    scripts = sorted(p.stem for p in EXAMPLES.glob("*.py"))
    tested = sorted(
        name.removeprefix("test_")
        for name in globals()
        if name.startswith("test_") and (EXAMPLES / f"{name[5:]}.py").exists()
    )
    assert scripts == tested, "every example needs a test here"
    page = (ROOT / "docs" / "examples.md").read_text()
    for name in scripts:
        assert f'--8<-- "examples/{name}.py"' in page, f"{name}.py is not on the gallery page"
        assert f"(gallery/{name}.png)" in page, f"{name}.png is not on the gallery page"
        check_png(GALLERY / f"{name}.png")


def test_docs_pins_are_in_the_test_extra():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    assert extras["docs"], "the docs extra is empty"
    assert all("==" in req for req in extras["docs"]), "docs dependencies must be pinned"
    missing = set(extras["docs"]) - set(extras["test"])
    assert not missing, f"CI installs .[test]; add {sorted(missing)} to the test extra"


def test_site_builds_strictly(tmp_path):
    site = tmp_path / "site"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "mkdocs",
            "build",
            "--strict",
            "--config-file",
            str(ROOT / "mkdocs.yml"),
            "--site-dir",
            str(site),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"mkdocs build --strict failed (pip install -e '.[test]'?):\n{log}"
    assert "WARNING" not in log, log
    for page in (
        "index.html",
        "getting-started/index.html",
        "concepts/index.html",
        "examples/index.html",
        "commands/index.html",
        "parameters/index.html",
        "api/index.html",
        "paper-figures/index.html",
        "reproduction/REPRODUCTION/index.html",
    ):
        assert (site / page).is_file(), f"{page} was not built"
    # Generated content is really there: every command, the API, the included example code.
    commands = (site / "commands" / "index.html").read_text()
    for command in ("run", "meanfield", "analyze", "sweep", "reproduce", "params"):
        assert f'id="granulargas-{command}"' in commands, f"granulargas {command} not documented"
    api = (site / "api" / "index.html").read_text()
    for obj in (
        "granulargas.simulate",
        "granulargas.SimulationParams",
        "granulargas.analysis.ApparentExponents",
        "granulargas.sweep.run_sweep",
    ):
        assert f'id="{obj}"' in api, f"{obj} not in the API reference"
    assert ":class:`" not in api, "a Sphinx role was left unconverted"
    # The Parameters section generated at import time (not in the source) is rendered.
    assert "Number of disks. Allowed: an integer &gt;= 2" in api
    examples = (site / "examples" / "index.html").read_text()
    assert "GRANULARGAS_EXAMPLE_SCALE" in examples and "ApparentExponents" in examples
    assert (site / "gallery" / "quickstart.png").is_file()
    assert not (site / "_ext").exists(), "the griffe extension was copied into the site"
