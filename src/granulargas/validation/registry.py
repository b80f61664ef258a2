"""Every check of ``granulargas validate``, by name, in the order of the report.

Each topic keeps its checks in its own module with its own ``CHECKS``: the hard-disk gas, its
conservation laws, cooling, driving, the mean-field model and q in
:mod:`~granulargas.validation.checks`; mixtures and rough disks in
:mod:`~granulargas.validation.checks_particles`; restitution laws and the particle models'
kinetic theory in :mod:`~granulargas.validation.checks_models`; the box, its walls and gravity
in :mod:`~granulargas.validation.checks_containers`; the vibrating wall in
:mod:`~granulargas.validation.checks_vibration`. Adding a check is a function and an entry in
its module's dict.
"""

from __future__ import annotations

from collections.abc import Callable

from granulargas.validation import (
    checks,
    checks_containers,
    checks_models,
    checks_particles,
    checks_vibration,
)
from granulargas.validation.checks import Outcome, Settings

__all__ = ["CHECKS"]

CHECKS: dict[str, Callable[[Settings], Outcome]] = {}
for _module in (checks, checks_particles, checks_models, checks_containers, checks_vibration):
    for _name, _check in _module.CHECKS.items():
        if _name in CHECKS:
            raise RuntimeError(f"validation check {_name!r} is defined twice")
        CHECKS[_name] = _check
