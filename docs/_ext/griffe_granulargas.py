"""Griffe extension for the API reference: the docstrings as Python sees them, roles as links.

Two things griffe's static reading of the sources does not do for this project:

* Parameter classes decorated with ``@declared`` (``SimulationParams``, ``MeanFieldParams``) get
  their ``Parameters`` section appended at import time, from the parameter declarations, and
  their fields' defaults are ``param(...)`` declarations in the source. The reference must show
  that section and the plain defaults, so both are taken from the imported class.
* The docstrings use Sphinx roles (``:class:`~granulargas.api.result.Result```), which Markdown
  would print literally. Each becomes an optional cross-reference: a link where the target is
  rendered on the site, plain code otherwise (external names, private modules).

Loaded by ``mkdocs.yml`` (``extensions`` of the mkdocstrings Python handler).
"""

from __future__ import annotations

import dataclasses
import html
import importlib
import inspect
import re

import griffe

_ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):`(~?)([^`<]+)`")


def _identifier(obj: griffe.Object, target: str) -> str:
    """Full dotted path of a role's target, resolved in the scope of the documented object."""
    head, _, rest = target.partition(".")
    try:
        full = obj.resolve(head)
    except (griffe.NameResolutionError, AttributeError, KeyError, ValueError):
        return target
    return f"{full}.{rest}" if rest else full


def _convert_roles(obj: griffe.Object, text: str) -> str:
    def link(match: re.Match) -> str:
        short, target = match.group(1) == "~", match.group(2).strip()
        title = target.rsplit(".", 1)[-1] if short else target
        ident = html.escape(_identifier(obj, target), quote=True)
        return f'<autoref identifier="{ident}" optional><code>{html.escape(title)}</code></autoref>'

    return _ROLE.sub(link, text)


def _use_runtime_class(cls: griffe.Class) -> None:
    runtime = getattr(importlib.import_module(cls.module.path), cls.name)
    if runtime.__doc__:
        cls.docstring.value = inspect.cleandoc(runtime.__doc__)
    defaults = {f.name: repr(f.default) for f in dataclasses.fields(runtime)}
    # Griffe builds the dataclass __init__ from the fields' values, in an extension that may run
    # before or after this one: set both.
    for name, default in defaults.items():
        if name in cls.members and not cls.members[name].is_alias:
            cls.members[name].value = default
    init = cls.members.get("__init__")
    if init is not None and not init.is_alias:
        for parameter in init.parameters:
            if parameter.name in defaults:
                parameter.default = defaults[parameter.name]


def _walk(obj: griffe.Object):
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _walk(member)


class GranularGasDocstrings(griffe.Extension):
    """Runtime docstrings of ``@declared`` classes; Sphinx roles as optional cross-references."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        for obj in _walk(pkg):
            if obj.docstring is None:
                continue
            if obj.is_class and any(str(d.value) == "declared" for d in obj.decorators):
                _use_runtime_class(obj)
            obj.docstring.value = _convert_roles(obj, obj.docstring.value)
