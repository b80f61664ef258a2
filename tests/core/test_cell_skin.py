"""The cells' skin under uniform heating of every disk (``F_SKIN``, see ``_core.cells``): a
disk changes cell only once it is the skin past a face, and every heating step rebins all
disks. It changes only the cell bookkeeping, so the trajectory must be the one without a
skin up to round-off, with far fewer crossings, and every disk must stay within the skin of
its cell."""

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas._core.cells import skin_width
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams

BINARY = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))


def _params(species=None, **kw):
    fields = dict(n=300, phi=0.1, eta=0.8, heating="uniform", dt=0.2, kick=0.2, species=species)
    fields.update(kw)
    return SimulationParams(**fields)


def _positions_now(e):
    """Every disk's raw position at the engine's time, unwrapped (the skin may take it past
    the box's edge)."""
    dt = e.time - e.pf[:, L.PF_TLOC]
    return e.pf[:, L.PF_X : L.PF_Y + 1] + e.pf[:, L.PF_VX : L.PF_VY + 1] * dt[:, None]


def test_skin_is_set_only_where_every_disk_is_kicked_in_the_periodic_box():
    p = _params()
    e = Engine.create(p, np.random.default_rng(1))
    w = e.fpar[L.F_CELL_W]
    assert e.fpar[L.F_SKIN] == skin_width(w, p.radius_max) > 0.0
    # non-adjacent cells stay farther apart than the largest contact distance
    assert w - 2.0 * e.fpar[L.F_SKIN] > 2.0 * p.radius_max
    for other in (
        _params(fraction=0.5),
        SimulationParams(n=300, phi=0.1, eta=0.8),
        SimulationParams(n=300, phi=0.1, eta=0.8, geometry="circle", heating="boundary"),
    ):
        assert Engine.create(other, np.random.default_rng(1)).fpar[L.F_SKIN] == 0.0


@pytest.mark.parametrize("species", [None, BINARY])
def test_every_disk_stays_within_the_skin_of_its_cell(species):
    e = Engine.create(_params(species), np.random.default_rng(2))
    w, skin, m = e.fpar[L.F_CELL_W], e.fpar[L.F_SKIN], e.ipar[L.I_M]
    strayed = 0.0
    for _ in range(20):
        # stops at collision targets fall between heating steps, where disks have strayed
        e.run_until(collision_target=e.counter(L.C_COLLISIONS) + 97)
        x = _positions_now(e)
        cx = e.pi[:, L.PI_CELL] % m
        cy = e.pi[:, L.PI_CELL] // m
        out_x = np.maximum(cx * w - x[:, 0], x[:, 0] - (cx + 1) * w)
        out_y = np.maximum(cy * w - x[:, 1], x[:, 1] - (cy + 1) * w)
        out = np.maximum(out_x, out_y)
        assert np.all(out <= skin + 1e-9), out.max()
        strayed = max(strayed, out.max())
        assert e.min_gap() > -1e-9
    # the skin is used: disks do stray past their faces (by up to about the skin)
    assert strayed > 0.3 * skin


@pytest.mark.parametrize("species", [None, BINARY])
def test_the_skin_changes_the_crossings_not_the_trajectory(species):
    """Same seed with and without the skin: over a short run (before round-off grows) the
    same collisions and kicks and the same positions to round-off; far fewer crossings."""
    p = _params(species)
    runs = []
    for skin in (True, False):
        e = Engine.create(p, np.random.default_rng(3))
        if not skin:
            e.fpar[L.F_SKIN] = 0.0
        e.run_until(t_stop=40 * p.dt)
        runs.append(e)
    a, b = runs
    for c in (L.C_COLLISIONS, L.C_KICKS, L.C_HEAT_STEPS):
        assert a.counter(c) == b.counter(c)
    assert a.counter(L.C_COLLISIONS) > 100
    d = a.positions() - b.positions()
    d -= p.length * np.round(d / p.length)
    assert np.max(np.abs(d)) < 1e-8
    np.testing.assert_allclose(a.velocities(), b.velocities(), rtol=0, atol=1e-8)
    assert a.counter(L.C_CROSSINGS) < 0.5 * b.counter(L.C_CROSSINGS)
