"""The models a sweep can run, resolved by name with a lazy import.

A task names its model (``"edmd"`` or ``"meanfield"``) instead of carrying a function, so that a
task is plain data (it goes into the manifest as JSON and over the wire to a Dask worker as a few
hundred bytes) and a worker imports only the model it runs.
"""

from __future__ import annotations

import importlib
import numbers
from typing import TYPE_CHECKING

import numpy as np

from granulargas.errors import ParameterError

if TYPE_CHECKING:
    from granulargas.api.meanfield import MeanFieldParams
    from granulargas.api.params import SimulationParams

__all__ = [
    "MODELS",
    "canonical_params",
    "make_params",
    "model_runner",
    "param_fields",
    "params_class",
]

#: model name -> (module, parameter class, run function). The run function is called as
#: ``run(params, seed=seed)`` and returns a :class:`granulargas.Result`.
MODELS = {
    "edmd": ("granulargas.api.simulate", "granulargas.api.params", "SimulationParams", "simulate"),
    "meanfield": (
        "granulargas.api.meanfield",
        "granulargas.api.meanfield",
        "MeanFieldParams",
        "meanfield",
    ),
}


def _check_model(model: str) -> tuple:
    try:
        return MODELS[model]
    except KeyError:
        allowed = ", ".join(repr(m) for m in MODELS)
        raise ParameterError(f"model must be one of {allowed}, got {model!r}") from None


def _import(module: str, model: str):
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ParameterError(
            f"model {model!r} is not available: cannot import {module} ({exc})"
        ) from exc


def params_class(model: str) -> type[SimulationParams] | type[MeanFieldParams]:
    """The frozen, validating parameter class of ``model``.

    Parameters
    ----------
    model : {"edmd", "meanfield"}

    Returns
    -------
    type
        :class:`granulargas.SimulationParams` or
        :class:`granulargas.api.meanfield.MeanFieldParams`.

    Raises
    ------
    ValueError
        If the model is unknown or its module cannot be imported.
    """
    _, module, cls, _ = _check_model(model)
    return getattr(_import(module, model), cls)


def model_runner(model: str):
    """The run function of ``model``: ``run(params, seed=...) -> Result``.

    Looked up at call time (not at import) so that a worker imports only what it runs.
    """
    module, _, _, func = _check_model(model)
    return getattr(_import(module, model), func)


def param_fields(model: str) -> dict:
    """The parameter declarations of ``model``, by name (:class:`granulargas.api.declare.Param`).

    They tell the sweep which names exist, which are integers (so that a range of ``n`` gives
    integers), and how a value written in the file is read (``ring = "0.4,0.6"``).
    """
    return dict(params_class(model).PARAMS)


def _plain(value):
    """JSON-able value: tuples to lists, NumPy scalars to Python scalars."""
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, bool | str | None):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


def canonical_params(params) -> dict:
    """Every init field of a parameter object, validated values, JSON-able, sorted by name.

    Defaults are included on purpose: the task hash then changes whenever the physics of a run
    would (a default changed between versions), so a sweep never reuses a file that another
    parameter set produced.
    """
    out = {name: _plain(getattr(params, name)) for name in type(params).PARAMS}
    return dict(sorted(out.items()))


def make_params(model: str, values: dict):
    """Construct (and so validate) the parameter object of ``model`` from ``values``.

    Raises
    ------
    ValueError
        From the parameter class, naming the parameter; or for an unknown name.
    """
    cls = params_class(model)
    unknown = sorted(set(values) - set(cls.PARAMS))
    if unknown:
        raise ParameterError(f"unknown {model} parameter(s): {', '.join(unknown)}")
    return cls(**values)
