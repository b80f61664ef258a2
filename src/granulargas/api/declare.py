"""Declaring a parameter once: its name, type, default, range, unit, help and where it applies.

A parameter class is a frozen dataclass whose fields are made with :func:`param`. The
declaration in the field's metadata is the single source of everything else: validation and its
messages (:meth:`Param.check`), the command-line options (:func:`granulargas.cli.params.options`),
the keys a TOML file or a sweep may use and how their values are read (:meth:`Param.convert`),
and the parameter table of the documentation (:func:`markdown_table`). Adding a parameter is
one field; nothing else needs to be edited for it to be accepted, checked and documented
everywhere.

The layout follows HOOMD-blue's typed parameter dicts: a declaration is data, read by whoever
needs it, rather than code repeated in each front end.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import operator
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

from granulargas.errors import ParameterError

__all__ = ["KINDS", "Param", "Species", "declared", "markdown_table", "param", "params_of"]

#: The kinds of value a parameter can hold.
#:
#: ``int`` and ``float`` (with a range), ``choice`` (one of ``choices``), ``pair`` (two floats,
#: written ``"A,B"`` on the command line or ``[A, B]`` in TOML), ``auto_float`` (the word
#: ``"auto"`` or a float in the range), ``walls`` (a kind from ``choices`` for each side of a
#: box: ``"x=periodic,bottom=thermal,top=elastic"`` on the command line, a table
#: ``{x = "periodic", bottom = "thermal"}`` in TOML; held as the canonical text, see
#: :func:`canonical_walls`) and
#: ``species`` (a table of :class:`Species` records ``fraction, radius, mass``: written
#: ``"F:R:M,F:R:M"`` on the command line, ``[[species]]`` tables in TOML, a list of records or
#: dicts in Python).
KINDS = ("int", "float", "choice", "pair", "auto_float", "walls", "species", "matrix")

#: The keys of a ``walls`` value: the two sides of an axis together (x: left and right,
#: y: bottom and top) or one side.
WALL_KEYS = {"x": ("left", "right"), "y": ("bottom", "top")}
WALL_SIDES = ("left", "right", "bottom", "top")


def canonical_walls(name: str, value, kinds: tuple) -> str:
    """The canonical text of a ``walls`` value, every side given (missing sides: elastic).

    ``value`` is a mapping or its text ``"key=kind,key=kind"``; keys are ``x``/``y`` (both
    sides of the axis) or ``left``/``right``/``bottom``/``top``. ``periodic`` is a property of
    an axis, so it is given with ``x`` or ``y`` only. The result names an axis whose two sides
    are alike once (``x=periodic``) and each side otherwise, in the order x, y.

    Raises
    ------
    ParameterError
        Naming the parameter, for an unknown key or kind, a side given twice, or a lone
        periodic side.
    """
    allowed = f"keys x, y, left, right, bottom, top with kinds {', '.join(kinds)}"
    if isinstance(value, str):
        items = []
        for part in value.replace(";", ",").split(","):
            part = part.strip()
            if not part:
                continue
            key, sep, kind = part.partition("=")
            if not sep:
                raise ParameterError(f"{name} must be {allowed} (key=kind,...), got {value!r}")
            items.append((key.strip(), kind.strip().strip('"').strip("'")))
    elif isinstance(value, Mapping):
        items = [(str(k), v) for k, v in value.items()]
    else:
        raise ParameterError(f"{name} must be {allowed}, got {value!r}")
    sides: dict[str, str] = {}
    for key, kind in items:
        if not isinstance(kind, str) or kind not in kinds:
            raise ParameterError(
                f"{name}: side kind must be one of {', '.join(kinds)}, got {kind!r}"
            )
        targets: tuple[str, ...]
        if key in WALL_KEYS:
            targets = WALL_KEYS[key]
        elif key in WALL_SIDES:
            if kind == "periodic":
                raise ParameterError(
                    f"{name}: periodic is a pair of sides, give it with x or y, got {key}=periodic"
                )
            targets = (key,)
        else:
            raise ParameterError(f"{name}: unknown side {key!r} ({allowed})")
        for side in targets:
            if side in sides:
                raise ParameterError(f"{name}: side {side} given twice in {value!r}")
            sides[side] = kind
    parts = []
    for axis, (a, b) in WALL_KEYS.items():
        ka, kb = sides.get(a, "elastic"), sides.get(b, "elastic")
        if ka == kb == "periodic":
            parts.append(f"{axis}=periodic")
        else:
            parts += [f"{a}={ka}", f"{b}={kb}"]
    return ",".join(parts)


def walls_sides(text: str) -> dict[str, str]:
    """The kind of each side, ``{"left": ..., "right": ..., "bottom": ..., "top": ...}``, of a
    canonical ``walls`` text."""
    out = {}
    for part in text.split(","):
        key, _, kind = part.partition("=")
        for side in WALL_KEYS.get(key, (key,)):
            out[side] = kind
    return out


class Species(NamedTuple):
    """One species of a mixture: number fraction, radius (relative) and mass.

    In the periodic box the first species' radius is the length unit (the other radii scale
    with it); in the circle (R = 1) all radii are scaled together to give ``phi``.
    """

    fraction: float
    radius: float
    mass: float


#: Largest deviation of the sum of the species fractions from 1 that is accepted.
FRACTION_TOL = 1e-9


def _num(x: float | None) -> str:
    """A bound as people write it: 0.85, 1e6, 1e-7."""
    text = f"{x:g}"
    return text.replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


@dataclass(frozen=True)
class Param:
    """The declaration of one parameter.

    Parameters
    ----------
    name : str
        Python name; the command-line option is ``--name`` with ``_`` written ``-``; TOML and
        sweep files accept either spelling.
    kind : {"int", "float", "choice", "pair", "auto_float", "walls", "species", "matrix"}
    default
        The default value (``None``: see ``none_means``).
    help : str
        One sentence for the command line and the documentation.
    lo, hi : float, optional
        Allowed range (inclusive unless ``lo_open`` / ``hi_open``); ``None``: unbounded.
        Values must be finite in any case.
    lo_open, hi_open : bool
    choices : tuple of str
        For ``kind="choice"``.
    none_means : str, optional
        What ``None`` means; a parameter without it does not accept ``None``.
    unit : str
        The unit, for the documentation (``""``: dimensionless).
    applies : dict of str to tuple
        Where the parameter has an effect, as ``{other parameter: allowed values}``; a value
        other than the default is refused elsewhere (it would be silently ignored).
    """

    name: str
    kind: str
    default: Any
    help: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = ()
    none_means: str | None = None
    unit: str = ""
    applies: Mapping[str, tuple] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise TypeError(f"parameter {self.name}: kind must be one of {KINDS}")
        if (self.kind in ("choice", "walls")) != bool(self.choices):
            raise TypeError(f"parameter {self.name}: choices go with kind='choice' or 'walls'")

    # -- text ---------------------------------------------------------------------------------
    @property
    def option(self) -> str:
        """The command-line option, ``--name-with-dashes``."""
        return "--" + self.name.replace("_", "-")

    def range_text(self) -> str:
        """The allowed values in words, as the error messages and the docs give them."""
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "walls":
            return (
                "side=kind pairs (sides x, y, left, right, bottom, top; kinds "
                + ", ".join(self.choices)
                + ")"
            )
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        lo, hi = self.lo, self.hi
        if lo is None and hi is None:
            interval = "a finite number"
        elif hi is None:
            interval = f"{'>' if self.lo_open else '>='} {_num(lo)}"
        elif lo is None:
            interval = f"{'<' if self.hi_open else '<='} {_num(hi)}"
        else:
            interval = f"in {left}{_num(lo)}, {_num(hi)}{right}"
        if self.kind == "matrix":
            return f"a symmetric square matrix (rows of numbers {interval})"
        if self.kind == "species":
            return (
                "a table of species (fraction in (0, 1], radius > 0, mass > 0), "
                "fractions summing to 1"
            )
        if self.kind == "int":
            text = f"an integer {interval}"
        elif self.kind == "pair":
            text = (
                "two finite numbers" if interval == "a finite number" else f"two numbers {interval}"
            )
        elif self.kind == "auto_float":
            text = f"'auto' or a number {interval}"
        else:
            text = interval if interval.startswith("in ") else f"a number {interval}"
        return text

    def default_text(self) -> str:
        """The default in words (``None`` replaced by what it means)."""
        if self.default is None:
            return self.none_means or "none"
        if self.kind == "pair":
            return ",".join(f"{x:g}" for x in self.default)
        if self.kind == "species":
            return ",".join(":".join(f"{x:g}" for x in sp) for sp in self.default)
        if self.kind == "matrix":
            return ";".join(",".join(f"{x:g}" for x in row) for row in self.default)
        if isinstance(self.default, float):
            return _num(self.default)
        return str(self.default)

    def applies_text(self) -> str:
        """Where the parameter has an effect, e.g. ``heating = uniform``; ``""``: always."""
        return "; ".join(
            f"{key} = {' or '.join(str(v) for v in values)}" for key, values in self.applies.items()
        )

    # -- values -------------------------------------------------------------------------------
    def _fail(self, value) -> ParameterError:
        return ParameterError(f"{self.name} must be {self.range_text()}, got {value!r}")

    def _number(self, value, integer: bool):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise self._fail(value)
        if integer:
            if isinstance(value, numbers.Integral):
                value = operator.index(value)
            elif math.isfinite(value) and float(value).is_integer():
                value = int(float(value))
            else:
                raise self._fail(value)
        else:
            value = float(value)
        if math.isnan(value) or math.isinf(value):
            raise self._fail(value)
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            raise self._fail(value)
        if self.hi is not None and (value > self.hi or (self.hi_open and value == self.hi)):
            raise self._fail(value)
        return value

    def _species(self, value) -> tuple:
        if isinstance(value, (str, Mapping)) or not hasattr(value, "__len__") or not value:
            raise self._fail(value)
        out = []
        for rec in value:
            if isinstance(rec, Mapping):
                if set(rec) != {"fraction", "radius", "mass"}:
                    raise ParameterError(
                        f"{self.name}: each species needs exactly the keys fraction, radius, "
                        f"mass; got {sorted(rec)}"
                    )
                fields = (rec["fraction"], rec["radius"], rec["mass"])
            elif isinstance(rec, str) or not hasattr(rec, "__len__") or len(rec) != 3:
                raise self._fail(value)
            else:
                fields = tuple(rec)
            nums = []
            for x in fields:
                if isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(x):
                    raise self._fail(value)
                nums.append(float(x))
            f, r, m = nums
            if not (0.0 < f <= 1.0 and r > 0.0 and m > 0.0):
                raise self._fail(value)
            out.append(Species(f, r, m))
        total = math.fsum(sp.fraction for sp in out)
        if abs(total - 1.0) > FRACTION_TOL:
            raise ParameterError(
                f"{self.name}: the fractions must sum to 1, got {total:.12g} ({value!r})"
            )
        return tuple(out)

    def _matrix(self, value) -> tuple:
        # a symmetric square matrix: a pair's value does not depend on the order of the pair
        if isinstance(value, (str, Mapping)) or not hasattr(value, "__len__") or not value:
            raise self._fail(value)
        rows = []
        for row in value:
            if isinstance(row, (str, Mapping)) or not hasattr(row, "__len__"):
                raise self._fail(value)
            rows.append(tuple(self._number(x, False) for x in row))
        size = len(rows)
        if any(len(row) != size for row in rows):
            raise ParameterError(
                f"{self.name} must be a square matrix ({size} rows of {size} numbers), got "
                f"rows of lengths {[len(row) for row in rows]}"
            )
        for a in range(size):
            for b in range(a):
                if rows[a][b] != rows[b][a]:
                    raise ParameterError(
                        f"{self.name} must be symmetric (entry [{a}][{b}] = {rows[a][b]!r} "
                        f"differs from [{b}][{a}] = {rows[b][a]!r})"
                    )
        return tuple(rows)

    def check(self, value):
        """The validated value (ints as int, floats as float, pairs as tuples).

        Raises
        ------
        ParameterError
            Naming the parameter and its allowed values.
        """
        if value is None:
            if self.none_means is None:
                raise self._fail(value)
            return None
        if self.kind == "int":
            return self._number(value, True)
        if self.kind == "float":
            return self._number(value, False)
        if self.kind == "choice":
            if not isinstance(value, str) or value not in self.choices:
                raise self._fail(value)
            return value
        if self.kind == "auto_float":
            return "auto" if value == "auto" else self._number(value, False)
        if self.kind == "walls":
            return canonical_walls(self.name, value, self.choices)
        if self.kind == "species":
            return self._species(value)
        if self.kind == "matrix":
            return self._matrix(value)
        # pair
        if isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 2:
            raise self._fail(value)
        return tuple(self._number(v, False) for v in value)

    def convert(self, value):
        """A value as written on the command line or in a TOML/sweep file -> the Python value.

        Text is parsed (``"0.4,0.6"`` for a pair, ``"auto"`` or a number for ``auto_float``);
        other values pass through to :meth:`check`, which the parameter class calls.
        """
        if not isinstance(value, str):
            if self.kind == "species" and isinstance(value, list):
                return tuple(dict(v) if isinstance(v, Mapping) else tuple(v) for v in value)
            if self.kind == "matrix" and isinstance(value, list):
                return tuple(tuple(row) if isinstance(row, list) else row for row in value)
            return tuple(value) if self.kind == "pair" and isinstance(value, list) else value
        text = value.strip()
        if self.kind in ("choice", "walls"):
            return text
        if self.kind == "auto_float" and text == "auto":
            return "auto"
        try:
            if self.kind == "species":
                recs = [r.split(":") for r in text.split(",")]
                if any(len(r) != 3 for r in recs):
                    raise ValueError
                return tuple(tuple(float(x) for x in r) for r in recs)
            if self.kind == "matrix":
                # rows separated by ';', entries by ','
                return tuple(tuple(float(x) for x in row.split(",")) for row in text.split(";"))
            if self.kind == "pair":
                parts = text.replace(":", ",").split(",")
                if len(parts) != 2:
                    raise ValueError
                return tuple(float(x) for x in parts)
            return int(text) if self.kind == "int" else float(text)
        except ValueError:
            raise self._fail(value) from None


def param(default, kind: str, help: str, **spec) -> Any:
    """A dataclass field carrying its declaration (see :class:`Param` for the arguments)."""
    spec = dict(kind=kind, help=help, **spec)
    return dataclasses.field(default=default, metadata={"param": spec})


def declared(cls):
    """Class decorator: collect the :func:`param` declarations of a dataclass into ``PARAMS``.

    ``cls.PARAMS`` maps each field name to its :class:`Param`, in the order of the fields.
    Every init field must be declared.
    """
    out = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        spec = f.metadata.get("param")
        if spec is None:
            raise TypeError(f"{cls.__name__}.{f.name} is not declared with param()")
        out[f.name] = Param(name=f.name, default=f.default, **spec)
    cls.PARAMS = out
    cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n\n" + numpydoc_parameters(out) + "\n    "
    return cls


_DOC_TYPES = {
    "int": "int",
    "float": "float",
    "pair": "tuple of float",
    "auto_float": "'auto' or float",
    "walls": "str or dict",
    "species": "tuple of Species (or dicts)",
    "matrix": "tuple of tuples of float",
}


def numpydoc_parameters(params: Mapping[str, Param], indent: str = "    ") -> str:
    """The numpydoc ``Parameters`` section of a set of declarations."""
    lines = ["Parameters", "----------"]
    for p in params.values():
        if p.kind == "choice":
            kind = "{" + ", ".join(repr(c) for c in p.choices) + "}"
        else:
            kind = _DOC_TYPES[p.kind]
        if p.none_means is not None:
            kind += " or None"
        lines.append(f"{p.name} : {kind}")
        text = f"{p.help} Allowed: {p.range_text()}. Default: {p.default_text()}."
        if p.unit:
            text += f" Unit: {p.unit}."
        if p.applies:
            text += f" Applies with {p.applies_text()}."
        lines.append(indent + text)
    return "\n".join(indent + line for line in lines)


def params_of(cls) -> dict[str, Param]:
    """The declarations of a parameter class, by name."""
    return dict(cls.PARAMS)


def check_fields(obj) -> None:
    """Validate every declared field of a frozen parameter object in place."""
    params = type(obj).PARAMS
    for name, p in params.items():
        object.__setattr__(obj, name, p.check(getattr(obj, name)))
    for name, p in params.items():
        value = getattr(obj, name)
        if not p.applies or value == p.default:
            continue
        for key, allowed in p.applies.items():
            if getattr(obj, key) not in allowed:
                where = " or ".join(f"{key}={a!r}" for a in allowed)
                raise ParameterError(
                    f"{name} applies only with {where} (here {key}={getattr(obj, key)!r}), "
                    f"got {name}={value!r}: leave it out"
                )


def markdown_table(cls, title: str) -> str:
    """The parameter table of a parameter class, as Markdown."""
    lines = [
        f"### {title}",
        "",
        "| name | option | default | allowed | unit | applies to | meaning |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in cls.PARAMS.values():
        cells = [
            f"`{p.name}`",
            f"`{p.option}`",
            p.default_text(),
            p.range_text(),
            p.unit,
            p.applies_text() or "all",
            p.help,
        ]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"
