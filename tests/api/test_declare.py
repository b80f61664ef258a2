"""One declaration per parameter: the API, the CLI, TOML files and sweeps agree on every name,
default and range, because all four are generated from it."""

from pathlib import Path

import pytest

from granulargas.api.declare import Param
from granulargas.api.meanfield import MeanFieldParams
from granulargas.api.params import SimulationParams
from granulargas.cli.meanfield import meanfield_command
from granulargas.cli.params import build_params, parameter_tables, read_config
from granulargas.cli.run import run_command
from granulargas.errors import ParameterError
from granulargas.sweep.spec import SweepSpec

MODELS = {
    "edmd": (SimulationParams, run_command),
    "meanfield": (MeanFieldParams, meanfield_command),
}
CASES = [(m, name) for m, (cls, _) in MODELS.items() for name in cls.PARAMS]


def _context(model: str, p: Param) -> dict:
    """Other parameters a value of ``p`` needs to be valid (where it applies)."""
    ctx: dict = {}
    if model == "meanfield":
        # the particle models' parameters (the only ones with conditions)
        if "restitution" in p.applies:
            ctx["restitution"] = p.applies["restitution"][0]
        if p.name == "restitution":  # its valid value below is "viscoelastic"
            ctx["delta"] = 0.5
        if p.name == "inertia":
            ctx["beta"] = 0.5
        if p.name in ("kick_scaling", "eta_species"):  # they need particles of two species
            ctx["species"] = MIXTURE
        return ctx
    heating = p.applies.get("heating", ("none",))[0]
    geometry = p.applies.get("geometry", (None,))[0]
    if "kicked" in p.applies:  # uniform or boundary heating, or a kick side of the box
        heating = "uniform"
    if "kick_wall" in p.applies:  # boundary heating, or a kick side of the box
        heating = "boundary"
    if "thermal_wall" in p.applies:  # the circle's thermal wall, or a thermal side
        ctx.update(heating="boundary", geometry="circle", eta=0.8, wall_kick="thermal")
    if "inelastic_wall" in p.applies:
        ctx.update(geometry="box", walls="bottom=inelastic")
    if "vibrating_wall" in p.applies or "waveform" in p.applies:
        ctx.update(geometry="box", walls="bottom=vibrating", amplitude=0.1, frequency=1.0, eta=0.8)
    if "waveform" in p.applies:
        ctx["waveform"] = p.applies["waveform"][0]
    if geometry == "box":
        ctx["geometry"] = "box"
    if heating == "uniform" or p.name == "fraction":
        ctx.update(heating="uniform", geometry="periodic", eta=0.8, dt=0.1, n=200)
    elif heating == "boundary":
        ctx.update(heating="boundary", geometry="circle", eta=0.8)
    if geometry == "circle":
        ctx["geometry"] = "circle"
    if p.name == "heating":  # its valid value below is "boundary"
        ctx.update(geometry="circle", eta=0.8)
    if "wall_kick" in p.applies:
        ctx.update(
            heating="boundary", geometry="circle", eta=0.8, wall_kick=p.applies["wall_kick"][0]
        )
    if "restitution" in p.applies:
        ctx["restitution"] = p.applies["restitution"][0]
    if p.name == "restitution":  # its valid value below is "viscoelastic"
        ctx["delta"] = 0.5
    if p.name == "kick_scaling":  # 'momentum' needs disks of unequal mass
        ctx["species"] = MIXTURE
    if p.name == "eta_species":  # a matrix per species pair needs species
        ctx["species"] = MIXTURE
    if "polydispersity" in p.applies:  # the size distribution's parameters
        ctx["polydispersity"] = "lognormal"
    if p.name == "inertia":  # inertia matters for rough disks only
        ctx["beta"] = 0.5
    if p.name == "eta":
        ctx.pop("eta", None)
    if p.name == "dt":
        ctx.pop("dt", None)
    return ctx


#: Valid values of parameters that the generic rules below cannot make up.
SPECIAL_VALID = {
    "box": (300.0, 200.0),
    "band": (5.0, 10.0),
    "walls": "x=periodic,bottom=thermal,top=elastic",
    "amplitude": 0.5,
    "frequency": 2.0,
}
#: Invalid values of parameters without a range or of their own kind.
SPECIAL_INVALID = {"gravity": (float("nan"), 0.0), "walls": "x=no-such-kind"}
MIXTURE = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))


def _valid(p: Param):
    if p.name in SPECIAL_VALID:
        return SPECIAL_VALID[p.name]
    if p.kind == "species":
        return MIXTURE
    if p.kind == "matrix":
        return ((0.9, 0.8), (0.8, 0.7))
    if p.default is not None and p.kind != "choice":
        if p.kind == "pair":
            return (0.3, 0.5)
        if p.kind == "auto_float":
            return 2.5
        if p.kind == "int":
            return p.default + 1
        lo = p.lo if p.lo is not None else 0.0
        hi = p.hi if p.hi is not None else 2.0 * p.default + 1.0
        return 0.5 * (lo + min(hi, 2.0 * p.default + 1.0)) if p.default > lo else p.default
    if p.kind == "choice":
        return p.choices[-1]
    if p.kind == "int":
        return (p.lo or 0) + 3
    return (p.lo or 0.0) + 0.5


def _invalid(p: Param):
    if p.name in SPECIAL_INVALID:
        return SPECIAL_INVALID[p.name]
    if p.kind == "species":
        return ((0.5, 1.0, 1.0), (0.4, 2.0, 4.0))  # fractions sum to 0.9
    if p.kind == "matrix":
        return ((0.9, 0.8), (0.7, 0.7))  # not symmetric
    if p.kind == "choice":
        return "no-such-choice"
    if p.kind == "pair":
        return (-1.0, 0.5)
    if p.lo is not None:
        return p.lo - 1
    return p.hi * 10.0


def _cli_text(p: Param, value) -> str:
    if p.kind == "species":
        return ",".join(":".join(str(x) for x in rec) for rec in value)
    if p.kind == "matrix":
        return ";".join(",".join(str(x) for x in row) for row in value)
    if p.kind == "pair":
        return ",".join(str(v) for v in value)
    return str(value)


def _toml_text(p: Param, value) -> str:
    if p.kind == "species":  # an inline array of tables, the same value as [[species]] tables
        return (
            "["
            + ", ".join(f"{{fraction = {f!r}, radius = {r!r}, mass = {m!r}}}" for f, r, m in value)
            + "]"
        )
    if isinstance(value, str):
        return f'"{value}"'
    if p.kind == "matrix":
        return "[" + ", ".join("[" + ", ".join(repr(x) for x in row) + "]" for row in value) + "]"
    if isinstance(value, tuple):
        return "[" + ", ".join(repr(float(v)) for v in value) + "]"
    return repr(value)


def _via_api(model, values):
    cls, _ = MODELS[model]
    return cls(**values)


def _via_cli(model, values):
    cls, command = MODELS[model]
    args = []
    for name, value in values.items():
        p = cls.PARAMS[name]
        args += [p.option, _cli_text(p, value)]
    ctx = command.make_context(command.name, args)
    return build_params(cls, ctx.params)


def _via_toml(model, values, tmp_path: Path):
    cls, command = MODELS[model]
    path = tmp_path / "config.toml"
    lines = [
        f"{name.replace('_', '-')} = {_toml_text(cls.PARAMS[name], v)}"
        for name, v in values.items()
    ]
    path.write_text("\n".join(lines) + "\n")
    return build_params(cls, read_config(str(path), command))


def _via_sweep(model, values):
    fixed = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
    spec = SweepSpec.from_dict({"model": model, "root_seed": 1, "fixed": fixed})
    task = spec.tasks()[0]
    cls, _ = MODELS[model]
    return cls(**{k: cls.PARAMS[k].convert(v) for k, v in task.params.items()})


ENTRY_POINTS = ["api", "cli", "toml", "sweep"]


def _build(entry, model, values, tmp_path):
    if entry == "api":
        return _via_api(model, values)
    if entry == "cli":
        return _via_cli(model, values)
    if entry == "toml":
        return _via_toml(model, values, tmp_path)
    return _via_sweep(model, values)


@pytest.mark.parametrize("entry", ENTRY_POINTS)
@pytest.mark.parametrize("model,name", CASES)
def test_every_entry_point_accepts_the_same_values_and_refuses_the_same(
    entry, model, name, tmp_path
):
    cls, _ = MODELS[model]
    p = cls.PARAMS[name]
    ctx = _context(model, p)
    good = {**ctx, name: _valid(p)}
    built = _build(entry, model, good, tmp_path)
    assert getattr(built, name) == p.check(_valid(p))
    assert built == _via_api(model, good)  # all other parameters at the same defaults
    bad = {**ctx, name: _invalid(p)}
    with pytest.raises(ParameterError, match=name):
        _build(entry, model, bad, tmp_path)


@pytest.mark.parametrize("model", MODELS)
def test_defaults_are_the_declared_ones_everywhere(model, tmp_path):
    cls, command = MODELS[model]
    from_api = cls()
    for name, p in cls.PARAMS.items():
        assert getattr(from_api, name) == p.default, name
    # Nothing given on the command line, in a TOML file or in a sweep: the same object.
    assert _via_cli(model, {}) == from_api
    (tmp_path / "config.toml").write_text("")
    assert build_params(cls, read_config(str(tmp_path / "config.toml"), command)) == from_api
    assert _via_sweep(model, {}) == from_api


@pytest.mark.parametrize("model", MODELS)
def test_every_parameter_is_an_option_with_its_default_in_the_help(model):
    cls, command = MODELS[model]
    options = {o.name: o for o in command.params if o.name}
    for name, p in cls.PARAMS.items():
        assert name in options, name
        assert options[name].opts == [p.option]
        assert options[name].default is None  # "not given": the class applies the default
        assert f"[default: {p.default_text()}]" in options[name].help


def test_unknown_keys_are_refused_in_toml_and_sweeps(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("n = 10\nnot_a_parameter = 3\n")
    with pytest.raises(ParameterError, match="not_a_parameter"):
        read_config(str(path), run_command)
    with pytest.raises(ParameterError, match="not_a_parameter"):
        SweepSpec.from_dict({"root_seed": 0, "fixed": {"not_a_parameter": 1}})


def test_a_value_where_the_parameter_does_not_apply_is_refused_not_ignored():
    with pytest.raises(ParameterError, match="ring applies only with heating='boundary'"):
        SimulationParams(ring=(0.3, 0.5))
    with pytest.raises(ParameterError, match="dt applies only"):
        SimulationParams(dt=0.1)
    SimulationParams(ring=(0.4, 0.6))  # the default is fine anywhere


def test_value_checks():
    p = Param("k", "int", 1, "x", lo=0)
    assert p.check(3.0) == 3 and isinstance(p.check(3.0), int)
    for bad in (3.5, True, float("nan"), "3", -1):
        with pytest.raises(ParameterError, match="k must be an integer >= 0"):
            p.check(bad)
    f = Param("x", "float", 1.0, "x", lo=0.0, hi=1.0, lo_open=True)
    assert f.check(1) == 1.0 and isinstance(f.check(1), float)
    for bad in (0.0, 1.5, float("inf"), None):
        with pytest.raises(ParameterError, match=r"x must be in \(0, 1\]"):
            f.check(bad)
    ring = Param("ring", "pair", (0.4, 0.6), "r", lo=0.0)
    assert ring.check(ring.convert("0.1, 0.2")) == (0.1, 0.2)
    assert ring.check(ring.convert([0.1, 0.2])) == (0.1, 0.2)
    with pytest.raises(ParameterError, match="ring must be two numbers"):
        ring.convert("0.1")
    w = Param("warmup", "auto_float", "auto", "w", lo=0.0)
    assert w.check(w.convert("auto")) == "auto" and w.check(w.convert("2")) == 2.0


def test_docs_parameter_table_is_current():
    path = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"
    assert path.read_text() == parameter_tables(markdown=True), (
        "docs/parameters.md is stale: granulargas params --markdown > docs/parameters.md"
    )


def test_species_tables_in_toml_and_on_the_command_line(tmp_path):
    path = tmp_path / "mix.toml"
    path.write_text(
        "n = 20\n\n[[species]]\nfraction = 0.75\nradius = 1\nmass = 1\n\n"
        "[[species]]\nfraction = 0.25\nradius = 2.0\nmass = 4.0\n"
    )
    from_toml = build_params(SimulationParams, read_config(str(path), run_command))
    ctx = run_command.make_context(
        run_command.name, ["--n", "20", "--species", "0.75:1:1,0.25:2:4"]
    )
    from_cli = build_params(SimulationParams, ctx.params)
    assert from_toml == from_cli
    assert from_cli.species_counts == (15, 5)
    assert from_cli.species[1].mass == 4.0
    for bad, match in (
        ("0.5:1:1,0.5:2", "species"),
        ("0.5:1:1,0.5:-2:4", "species"),
        ("0.6:1:1,0.6:2:4", "sum to 1"),
    ):
        ctx = run_command.make_context(run_command.name, ["--species", bad])
        with pytest.raises(ParameterError, match=match):
            build_params(SimulationParams, ctx.params)
