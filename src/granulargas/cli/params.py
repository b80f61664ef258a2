"""Command-line options and TOML files generated from the parameter declarations.

The options of ``granulargas run`` and ``granulargas meanfield`` are made here from the
:class:`~granulargas.api.declare.Param` declarations of the parameter classes, and a TOML
file given to either command accepts exactly the names of the command's options. Nothing about
a parameter (its name, type, default, range or help) is written in this module.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable

import click

from granulargas.api.declare import Param
from granulargas.errors import ParameterError

__all__ = ["build_params", "merge_values", "param_options", "read_config"]


def _click_type(p: Param):
    if p.kind == "int":
        return click.INT
    if p.kind == "float":
        return click.FLOAT
    # Choices, pairs and 'auto'-or-number are read by Param.convert and checked by the class,
    # so that a bad value gets the same message from the command line as from a file.
    return click.STRING


def _metavar(p: Param) -> str | None:
    if p.kind == "choice":
        return "[" + "|".join(p.choices) + "]"
    if p.kind == "pair":
        return "A,B"
    if p.kind == "species":
        return "F:R:M,F:R:M"
    if p.kind == "matrix":
        return "A,B;B,C"
    if p.kind == "auto_float":
        return "auto|FLOAT"
    if p.kind == "walls":
        return "SIDE=KIND,..."
    return None


def option_help(p: Param) -> str:
    """The help line of a parameter's option: meaning, allowed values, default."""
    text = p.help
    if p.kind != "choice":
        text += f" Allowed: {p.range_text()}."
    if p.applies:
        text += f" Only with {p.applies_text()}."
    return f"{text} [default: {p.default_text()}]"


def param_options(params: Iterable[Param]):
    """Decorator adding one click option per declared parameter, in declaration order.

    Every option defaults to ``None`` ("not given"), so that a value from a TOML file is used
    unless the option is given, and the parameter class applies its own default otherwise.
    """
    params = list(params)

    def decorate(func):
        for p in reversed(params):
            func = click.option(
                p.option,
                p.name,
                type=_click_type(p),
                default=None,
                metavar=_metavar(p),
                help=option_help(p),
            )(func)
        return func

    return decorate


def option_names(command: click.Command) -> set[str]:
    """Names of a command's options (as its function receives them)."""
    return {q.name for q in command.params if isinstance(q, click.Option) and q.name}


def read_config(path: str, command: click.Command) -> dict:
    """The values of a TOML file for ``command``: its keys are the command's option names.

    Keys may be written with ``-`` or ``_``. Unknown keys are refused, naming the allowed ones.
    """
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError(f"config file {path}: {exc}") from exc
    data = {k.replace("-", "_"): v for k, v in data.items()}
    allowed = option_names(command)
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(
            f"config file {path}: unknown key(s) {', '.join(unknown)} "
            f"(allowed: {', '.join(sorted(allowed))})"
        )
    return data


def merge_values(config: str | None, command: click.Command, options: dict) -> dict:
    """TOML values overridden by the options given on the command line (those not None)."""
    values = read_config(config, command) if config else {}
    values.update({k: v for k, v in options.items() if v is not None})
    return values


def build_params(cls, values: dict):
    """The parameter object of class ``cls`` from the values that name its parameters.

    A value of ``None`` means "not given" (an option left out), so the class's default applies.
    """
    given = {k: v for k, v in values.items() if k in cls.PARAMS and v is not None}
    return cls(**{k: cls.PARAMS[k].convert(v) for k, v in given.items()})


def check_flags(values: dict, names: Iterable[str]) -> None:
    """Refuse a flag whose value (from a TOML file) is not true or false."""
    for name in names:
        if name in values and not isinstance(values[name], bool):
            raise ParameterError(f"{name} must be true or false, got {values[name]!r}")


#: Title of each model's table.
_TITLES = {
    "edmd": "Event-driven simulation: `granulargas run`, `SimulationParams`, sweeps with "
    'model = "edmd"',
    "meanfield": "Mean-field model: `granulargas meanfield`, `MeanFieldParams`, sweeps with "
    'model = "meanfield"',
}

_DOC_HEADER = """# Parameters

Generated from the declarations in the parameter classes by `granulargas params --markdown`
(a test checks that this file is current). The same names are the options of the commands
(`--name-with-dashes`), the keys of a TOML configuration file and of a sweep file's `[fixed]`
and `[grid]` tables (`-` or `_`), and the keyword arguments of the Python API. A parameter
given a value other than its default where it does not apply ("applies to") is refused rather
than ignored. The seed is given separately: `--seed`, `seed=` (runs) or `seeds`/`root_seed`
(sweeps).

"""


def parameter_tables(model: str | None = None, markdown: bool = False) -> str:
    """The parameter tables of one model or both, as Markdown or as plain text."""
    from granulargas.api.declare import markdown_table
    from granulargas.sweep.models import params_class

    models = [model] if model else list(_TITLES)
    if markdown:
        tables = [markdown_table(params_class(m), _TITLES[m]) for m in models]
        return _DOC_HEADER + "\n".join(tables)
    lines = []
    for m in models:
        lines.append(_TITLES[m].replace("`", ""))
        for p in params_class(m).PARAMS.values():
            lines.append(f"  {p.option:<24} {option_help(p)}")
        lines.append("")
    return "\n".join(lines)
