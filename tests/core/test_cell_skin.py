"""The cells' skin (``F_SKIN``, see ``_core.cells``): a disk changes cell only once it is the
skin past a face, and under uniform heating of every disk each step rebins all disks. It
changes only the cell bookkeeping, so the trajectory must be the one without a skin up to
round-off, with fewer crossings, and every disk must stay within the skin of its cell."""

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
    if fields["heating"] != "uniform":
        del fields["dt"], fields["kick"]
    return SimulationParams(**fields)


def _positions_now(e):
    """Every disk's raw position at the engine's time, unwrapped (the skin may take it past
    the box's edge)."""
    dt = e.time - e.pf[:, L.PF_TLOC]
    return e.pf[:, L.PF_X : L.PF_Y + 1] + e.pf[:, L.PF_VX : L.PF_VY + 1] * dt[:, None]


@pytest.mark.parametrize(
    "kw",
    [
        {},
        dict(fraction=0.5),
        dict(heating="none"),
    ],
)
def test_skin_keeps_cells_that_are_not_adjacent_beyond_contact(kw):
    p = _params(**kw)
    e = Engine.create(p, np.random.default_rng(1))
    w = e.fpar[L.F_CELL_W]
    assert e.fpar[L.F_SKIN] == skin_width(w, p.radius_max) > 0.0
    assert w - 2.0 * e.fpar[L.F_SKIN] > 2.0 * p.radius_max


def test_the_box_and_the_circle_have_no_skin():
    for p in (
        SimulationParams(
            n=200, eta=0.8, geometry="box", box=(80.0, 60.0), walls="x=periodic,y=thermal"
        ),
        _params(geometry="circle", heating="boundary", phi=0.05),
    ):
        assert Engine.create(p, np.random.default_rng(1)).fpar[L.F_SKIN] == 0.0


@pytest.mark.parametrize("heating", ["uniform", "none"])
@pytest.mark.parametrize("species", [None, BINARY])
def test_every_disk_stays_within_the_skin_of_its_cell(species, heating):
    eta = 0.8 if heating == "uniform" else 1.0
    e = Engine.create(_params(species, heating=heating, eta=eta), np.random.default_rng(2))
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


@pytest.mark.parametrize(
    "kw,fewer",
    [
        (dict(), 0.5),
        (dict(species=BINARY), 0.5),
        (dict(heating="none", eta=1.0), 0.95),
        (dict(heating="none", eta=0.8, species=BINARY), 0.95),
    ],
)
def test_the_skin_changes_the_crossings_not_the_trajectory(kw, fewer):
    """Same seed with and without the skin: over a short run (before round-off grows) the
    same collisions and kicks and the same positions to round-off; fewer crossings (far fewer
    where every heating step rebins)."""
    p = _params(**kw)
    runs = []
    for skin in (True, False):
        e = Engine.create(p, np.random.default_rng(3))
        if not skin:
            e.fpar[L.F_SKIN] = 0.0
        e.run_until(collision_target=400)
        runs.append(e)
    a, b = runs
    for c in (L.C_COLLISIONS, L.C_KICKS, L.C_HEAT_STEPS):
        assert a.counter(c) == b.counter(c)
    assert a.counter(L.C_COLLISIONS) == 400
    d = a.positions() - b.positions()
    d -= p.length * np.round(d / p.length)
    assert np.max(np.abs(d)) < 1e-8
    np.testing.assert_allclose(a.velocities(), b.velocities(), rtol=0, atol=1e-8)
    assert a.time == pytest.approx(b.time, rel=1e-12)
    assert a.counter(L.C_CROSSINGS) < fewer * b.counter(L.C_CROSSINGS)


def test_face_offsets_are_the_cells_that_became_adjacent():
    """A crossing's rescan visits exactly the cells next to the new cell that were not next to
    the old one (set difference of the two 3 x 3 neighbourhoods), in the order s = -1, 0, 1
    along the face."""
    from granulargas._core.events import _face_offsets

    step = {0: (1, 0), 1: (-1, 0), 2: (0, 1), 3: (0, -1)}  # the face's outward direction
    around = {(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1)}
    for code, (sx, sy) in step.items():
        # offsets from the new cell; the old cell is at (-sx, -sy)
        was_adjacent = {(dx - sx, dy - sy) for dx, dy in around}
        new = around - was_adjacent
        fx, fy, gx, gy = _face_offsets(code)
        got = [(fx + s * gx, fy + s * gy) for s in (-1, 0, 1)]
        assert set(got) == new and len(got) == 3
        # ordered along the face by s, the coordinate that varies
        varying = [p[0] if sx == 0 else p[1] for p in got]
        assert varying == [-1, 0, 1]
