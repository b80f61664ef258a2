"""The particle-model checks of ``granulargas validate`` pass at test resolution, and the
mixture equation of state reduces to Henderson's for one species."""

import numpy as np
import pytest

from granulargas.analysis import theory
from granulargas.validation.checks import Settings
from granulargas.validation.checks_particles import (
    CHECKS,
    syl_compressibility,
    syl_contact_value,
)

TINY = Settings.named("tiny")


@pytest.mark.parametrize("name", list(CHECKS))
def test_every_particle_check_passes_at_test_resolution(name):
    outcome = CHECKS[name](TINY)
    assert outcome.rows
    for row in outcome.rows:
        assert row.passes, row
        assert row.tolerance > 0 and row.citation


@pytest.mark.parametrize("phi", [0.1, 0.3, 0.5])
def test_syl_reduces_to_henderson_for_equal_disks(phi):
    # two "species" of the same size are one species
    assert syl_compressibility(phi, [0.3, 0.7], [2.0, 2.0]) == pytest.approx(
        theory.henderson_compressibility(phi), rel=1e-12
    )
    g = syl_contact_value(phi, [1.0], [1.0])
    assert g[0, 0] == pytest.approx(theory.henderson_chi(phi), rel=1e-12)


def test_syl_contact_values_order_with_size():
    # big-big contacts are more likely than small-small ones at the same density
    g = syl_contact_value(0.4, [0.5, 0.5], [1.0, 2.0])
    assert g[1, 1] > g[0, 1] > g[0, 0] > 1.0
    assert np.allclose(g, g.T)
