"""The particle-model parameters that the engine and the mean-field model share, declared once.

:class:`~granulargas.api.params.SimulationParams` and
:class:`~granulargas.api.meanfield.MeanFieldParams` each take these fields from here (a
function per parameter, since a dataclass field belongs to one class), so that the restitution
law, its constants and the rough-disk parameters have one name, one range and one help text in
both models.
"""

from __future__ import annotations

from granulargas.api.declare import param

__all__ = [
    "RESTITUTIONS",
    "beta",
    "delta",
    "eta_species",
    "inertia",
    "restitution",
    "threshold_speed",
]

RESTITUTIONS = ("constant", "threshold", "viscoelastic")


def restitution():
    """The declaration of ``restitution``."""
    return param(
        "constant",
        "choice",
        "Restitution law: eta for every "
        "collision, or 'threshold': collisions whose normal relative "
        "speed is below threshold_speed are elastic, or 'viscoelastic': "
        "eps(delta g_n^(1/5)) of viscoelastic disks (Brilliantov et al. 1996), "
        "eta unused.",
        choices=RESTITUTIONS,
    )


def threshold_speed():
    """The declaration of ``threshold_speed``."""
    return param(
        None,
        "float",
        "Normal relative speed below which a collision is elastic (restitution='threshold').",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        unit="velocity",
        none_means="required with restitution='threshold'",
        applies={"restitution": ("threshold",)},
    )


def delta():
    """The declaration of ``delta``."""
    return param(
        None,
        "float",
        "Dissipative constant delta of viscoelastic restitution: eps = 1 - C1 x + C2 x^2 - ... "
        "with x = delta g_n^(1/5) (units velocity^(-1/5)); 0 is elastic.",
        lo=0.0,
        hi=1e100,
        none_means="required with restitution='viscoelastic'",
        applies={"restitution": ("viscoelastic",)},
    )


def beta():
    """The declaration of ``beta``."""
    return param(
        -1.0,
        "float",
        "Tangential restitution of rough disks: -1 smooth (no spin), +1 perfectly rough.",
        lo=-1.0,
        hi=1.0,
    )


def inertia():
    """The declaration of ``inertia``."""
    return param(
        0.5,
        "float",
        "Moment of inertia of a disk in units of m r^2 (kappa; 1/2 for a uniform disk).",
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )


def eta_species():
    """The declaration of ``eta_species``."""
    return param(
        None,
        "matrix",
        "Restitution per species pair: a symmetric S x S matrix (row and column in the order "
        "of species; CLI rows separated by ';', e.g. '0.9,0.8;0.8,0.7'; TOML a list of lists) "
        "that replaces eta (restitution 'constant'; 'threshold': above the threshold).",
        lo=0.0,
        hi=1.0,
        none_means="eta for every pair",
        applies={"restitution": ("constant", "threshold")},
    )
