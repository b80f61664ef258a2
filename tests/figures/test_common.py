"""The figures' runs: sweep tasks with batches, the cache and determinism of the runner."""

import numpy as np
import pytest

from granulargas.api.params import SimulationParams
from granulargas.figures.common import (
    Runner,
    Settings,
    edmd_spec,
    estimated_cost,
    fmt_pm,
)
from granulargas.figures.stats import curve_stats, leave_one_out
from granulargas.sweep.tasks import Task, execute, task_key


def _small(settings, seed=None, **kw):
    p = SimulationParams(
        n=40, phi=0.05, eta=0.8, geometry="circle", heating="boundary", collisions_per_disk=20, **kw
    )
    return edmd_spec(p, settings.replace(batches=4), seed=seed)


def test_key_depends_on_params_seed_and_batches(settings):
    a = _small(settings)
    assert a.key == _small(settings).key
    assert a.key != _small(settings, seed=settings.seed + 1).key
    assert a.key != _small(settings, kick=2.0).key
    assert a.key != Task.make("edmd", a.params, a.seed, batches=5).key
    assert a.file == f"runs/{a.label}-{a.key}.h5" and len(a.key) == 16
    # the label names the file but is not hashed; a batched run is not the plain run
    assert Task.make("edmd", a.params, a.seed, batches=4, label="other").key == a.key
    plain = Task.make("edmd", a.params, a.seed)
    assert plain.key == task_key("edmd", a.params, a.seed) != a.key
    assert plain.file == f"runs/{plain.key}.h5"
    assert Task.from_dict(a.to_dict()) == a and "batches" not in plain.to_dict()


def test_spec_validation():
    p = SimulationParams(n=10, phi=0.1)
    with pytest.raises(ValueError, match="model"):
        Task.make("md", p, 1)
    with pytest.raises(ValueError, match="batches"):
        Task.make("edmd", p, 1, batches=0)
    with pytest.raises(ValueError, match="settings"):
        Settings.named("huge")


def test_cache_and_batches(tmp_path, settings):
    spec = _small(settings)
    with Runner(tmp_path, workers=1) as r:
        res = r.run(spec)
        assert [label for label, _ in r.computed] == [spec.label]
    assert (tmp_path / spec.file).exists()
    with Runner(tmp_path, workers=1) as r2:  # a fresh runner loads, does not recompute
        again = r2.run([spec, spec])
        assert r2.computed == []
    np.testing.assert_array_equal(again[0].histogram.counts, res.histogram.counts)
    # the batches add up to the whole run, exactly
    s = res.series
    np.testing.assert_array_equal(s["batch_counts"].sum(axis=0), res.histogram.counts)
    assert s["batch_collisions"].sum() == res.scalars["collisions_sampled"]
    assert s["batch_heatings"].sum() == res.scalars["heatings_sampled"]
    assert len(leave_one_out(res)) == 4
    st = curve_stats(res)
    assert st["q"] == pytest.approx(res.scalars["q"])
    assert np.isfinite(st["q_err"]) and st["q_err"] > 0


def test_deterministic_by_seed(tiny_run, settings):
    """A run computed by a pool worker equals the same spec executed here."""
    from granulargas.figures import fig2
    from granulargas.io.hdf5 import load

    outdir, _ = tiny_run
    spec = fig2.boundary_spec(350, 0.02, 0.6, settings)
    pooled = load(outdir / spec.file)
    here = execute(spec)
    np.testing.assert_array_equal(pooled.histogram.counts, here.histogram.counts)
    assert pooled.scalars["collisions"] == here.scalars["collisions"]


def test_longest_first_and_format():
    s = Settings.quick()
    from granulargas.figures import fig2

    dilute = fig2.boundary_spec(800, 1.25e-4, 0.8, s)
    dense = fig2.boundary_spec(100, 0.4, 0.8, s)
    assert estimated_cost(dilute) > estimated_cost(dense)
    assert fmt_pm(1.23456, 0.012) == "1.235 ± 0.012"
    assert fmt_pm(float("nan")) == "n/a"
