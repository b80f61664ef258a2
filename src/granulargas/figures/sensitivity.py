"""Which modelling choices move each disagreement with the paper (``reproduce --sensitivity``).

The paper leaves open choices that its companion paper fixes: the distribution of the wall
kick, the collapse remedy, how long it ran, where it fitted alpha1 and alpha2, which (N, phi)
gave its Fig. 5 curves. For every statement of the reproduction table that disagrees, and for
those that agree only narrowly (:data:`STATEMENTS`), :func:`run` reruns the statement's check
under each variation the text allows (:func:`variations`) and says whether it then agrees.

How a variation is applied, without a second cache or a second pool:

* *simulation choices* (wall kick, TC time, sampling ring, run length, warm-up) are a map from
  a figure's task to a varied task (``SimulationParams.replace``, same seed, the label tagged);
  :class:`VariedRunner` applies it to every task a figure recipe asks for and hands the result
  to the reproduction's own :class:`~granulargas.figures.common.Runner`. The figure's own
  ``compute`` then measures exactly what the reproduction measures (Fig. 5 re-chooses phi for
  its target q under the varied wall, as it should), and :mod:`granulargas.figures.table`'s
  row builders judge it with the reproduction's criteria.
* *analysis choices* (fit windows) refit the reproduction's own runs (loaded from the cache)
  with jackknife errors (:func:`granulargas.figures.stats.curve_stats`) and put the refitted
  number where the row builder reads it.
* *system choice at equal q* (Fig. 5) runs the Fig. 5 recipe at another N
  (``fig5.compute(..., n_boundary=N)``): phi is again chosen by measured q.

Every varied run uses the reproduction's seed (common random numbers: differences between
variations are not blurred by seed-to-seed noise more than necessary). A variation whose runs
fail (e.g. inelastic collapse when the TC remedy is switched too low) is recorded as failed,
with the error, rather than stopping the others.

Outputs (in the reproduction's directory): ``SENSITIVITY.md``, ``sensitivity.json`` (one entry
per statement and variation: ``statement``, ``variation``, ``ours``, ``error``, ``agrees`` and
context) and ``sensitivity/<id>.png``, one figure per statement: the measured quantity under
each variation, the paper's value and the acceptance band marked.
"""

from __future__ import annotations

import copy
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granulargas.analysis import fit_power_law
from granulargas.api.engine import enskog_collision_rate
from granulargas.errors import GranularGasError, ParameterError
from granulargas.figures import fig2, fig3, fig4, fig5, table
from granulargas.figures.common import Settings, pyplot, save_figure
from granulargas.figures.stats import curve_stats
from granulargas.sweep.store import atomic_write_text
from granulargas.sweep.tasks import Task

FIGURES = {"fig2": fig2, "fig3": fig3, "fig4": fig4, "fig5": fig5}
BUILDERS = {
    "fig2": table.rows_fig2,
    "fig3": table.rows_fig3,
    "fig4": table.rows_fig4,
    "fig5": table.rows_fig5,
}

#: Variation groups; a statement lists the ones that can move it.
WALL, TC, RING, FIT, LENGTH, WARMUP, SYSTEM = (
    "wall kick",
    "collapse remedy",
    "sampling ring",
    "fit window",
    "run length",
    "warm-up",
    "Fig. 5 system",
)
GROUPS = (WALL, TC, RING, FIT, LENGTH, WARMUP, SYSTEM)
#: Groups that apply to every boundary-heated distribution statement.
_BOUNDARY = (WALL, TC, RING, FIT, LENGTH, WARMUP)
#: q counts every disk, wherever it is: the sampling ring cannot move a q statement.
_Q = (WALL, TC, FIT, LENGTH, WARMUP)


# -- the statements -----------------------------------------------------------------------
def _val(d: dict, key: str) -> tuple[float, float]:
    return _num(d.get(key)), _num(d.get(f"{key}_err"))


def _num(x) -> float:
    return float(x) if isinstance(x, int | float) and x is not None else float("nan")


def _q_mean(p: dict) -> tuple[float, float]:
    errs = [_num(r.get("q_err")) for r in p["runs"]]
    err = math.sqrt(sum(e * e for e in errs)) / len(errs) if errs else float("nan")
    return p["q_mean"], err


def _q_spread(p: dict) -> tuple[float, float]:
    lo = min(p["runs"], key=lambda r: r["q"])
    hi = max(p["runs"], key=lambda r: r["q"])
    rel = math.hypot(_num(lo.get("q_err")) / lo["q"], _num(hi.get("q_err")) / hi["q"])
    return p["q_spread"], p["q_spread"] * rel


def _model_ratio(row: dict) -> tuple[float, float]:
    """Worst of the three model criteria, each divided by its tolerance (<= 1 agrees)."""
    s, m = row["simulation"], row["model"]
    parts = [
        (
            abs(m["kurtosis"] - s["kurtosis"]) / s["kurtosis"] / table.MODEL_K_TOL,
            math.hypot(_num(s.get("kurtosis_err")), _num(m.get("kurtosis_err")))
            / s["kurtosis"]
            / table.MODEL_K_TOL,
        ),
        (
            abs(m["alpha1"] - s["alpha1"]) / table.MODEL_ALPHA_TOL,
            math.hypot(_num(s.get("alpha1_err")), _num(m.get("alpha1_err")))
            / table.MODEL_ALPHA_TOL,
        ),
        (
            abs(m["alpha2"] - s["alpha2"]) / table.MODEL_ALPHA_TOL,
            math.hypot(_num(s.get("alpha2_err")), _num(m.get("alpha2_err")))
            / table.MODEL_ALPHA_TOL,
        ),
    ]
    return max(parts, key=lambda p: p[0] if math.isfinite(p[0]) else -1.0)


@dataclass(frozen=True)
class Statement:
    """A row of the reproduction table that the sensitivity study reruns.

    Attributes
    ----------
    sid : str
        ``"<figure>:<index>"``: the row's position in that figure's row builder
        (``table.rows_fig2`` ...), stable across variations (the statement's text is not: the
        Fig. 5 rows quote the measured q).
    quantity : str
        What the figure plots against the variations.
    extract : callable
        ``extract(figure_checks) -> (value, error)``.
    paper : float
        The paper's value of that quantity (marked on the figure).
    band : (float, float)
        The acceptance region of the row's criterion, without its 2 sigma allowance (shaded).
    groups : tuple of str
        The variation groups that can move this statement.
    why : str
        Why it is covered (disagrees, or how narrowly it agrees in the full reproduction).
    fit : str
        Which fit the "fit window" group varies: ``alpha1``, ``alpha2``, ``rm``, ``inset``,
        ``inset_dilute`` or ``model``.
    runs : callable, optional
        ``runs(params) -> bool``: the runs of the figure this statement depends on (a
        variation leaves the others at their default, loaded from the cache); None: all.
    """

    sid: str
    quantity: str
    extract: Callable[[dict], tuple[float, float]]
    paper: float
    band: tuple
    groups: tuple
    why: str
    fit: str = ""
    runs: Callable | None = field(default=None, compare=False)

    @property
    def figure(self) -> str:
        return self.sid.split(":")[0]

    @property
    def index(self) -> int:
        return int(self.sid.split(":")[1])


def _f3(i: int) -> str:
    return list(fig3.label(n, phi, eta) for n, phi, eta, _ in fig3.CURVES)[i]


def _panel(key: str):
    """The production runs of one Fig. 4 panel."""
    systems = set(fig4.PANELS[key][1])

    def runs(p) -> bool:
        return p.samples is not None and (p.n, p.phi) in systems

    return runs


_A1 = (2.0 - 0.25, 2.0 + 0.25)
_RM = (1.52 - table.ALPHA_TOL, 1.52 + table.ALPHA_TOL)

#: Disagreements of the full reproduction, and narrow agreements (margin under a third of the
#: tolerance, or a q within 1.5 of the factor allowed).
STATEMENTS = (
    Statement(
        "fig2:4",
        "α1 (boundary, η = 0.9)",
        lambda c: _val(c["boundary eta=0.9"], "alpha1"),
        2.0,
        (2.0 - table.GAUSS_ALPHA, 2.0 + table.GAUSS_ALPHA),
        _BOUNDARY,
        "narrow: |α1 − 2| = 0.147 against 0.15 + 2σ",
        "alpha1",
    ),
    Statement(
        "fig2:6",
        "α1 (boundary, η = 0.6)",
        lambda c: _val(c["boundary eta=0.6"], "alpha1"),
        2.0,
        _A1,
        _BOUNDARY,
        "disagrees",
        "alpha1",
    ),
    Statement(
        "fig2:8",
        "α1 (boundary, η = 0.4)",
        lambda c: _val(c["boundary eta=0.4"], "alpha1"),
        2.0,
        _A1,
        _BOUNDARY,
        "disagrees",
        "alpha1",
    ),
    Statement(
        "fig3:1",
        "α2 (N = 500, φ = 0.05, η = 0.9)",
        lambda c: _val(c[_f3(1)], "alpha2"),
        1.52,
        _RM,
        _BOUNDARY,
        "narrow: |α2 − 1.52| = 0.083 against 0.1 + 2σ",
        "alpha2",
    ),
    Statement(
        "fig3:2",
        "α2 (N = 350, φ = 0.25, η = 0.9)",
        lambda c: _val(c[_f3(3)], "alpha2"),
        1.52,
        _RM,
        _BOUNDARY,
        "disagrees",
        "alpha2",
    ),
    Statement(
        "fig3:3",
        "α over the RM range (N = 350, φ = 0.05, η = 0.9)",
        lambda c: _val(c[_f3(0)], "alpha_rm_range"),
        1.52,
        _RM,
        _BOUNDARY,
        "disagrees",
        "rm",
    ),
    Statement(
        "fig3:4",
        "α over the RM range (N = 500, φ = 0.05, η = 0.9)",
        lambda c: _val(c[_f3(1)], "alpha_rm_range"),
        1.52,
        _RM,
        _BOUNDARY,
        "disagrees",
        "rm",
    ),
    Statement(
        "fig3:5",
        "α over the RM range (N = 350, φ = 0.05, η = 0.8)",
        lambda c: _val(c[_f3(2)], "alpha_rm_range"),
        1.52,
        _RM,
        _BOUNDARY,
        "narrow: |α − 1.52| = 0.111 against 0.1 + 2σ",
        "rm",
    ),
    Statement(
        "fig4:0",
        "mean q, panel A",
        lambda c: _q_mean(c["panel A"]),
        1.3,
        (1.3 / table.Q_FACTOR, 1.3 * table.Q_FACTOR),
        (WALL, TC, LENGTH, WARMUP),
        "narrow: 0.75 × the paper's q (factor 1.5 allowed)",
        runs=_panel("A"),
    ),
    Statement(
        "fig4:3",
        "mean q, panel B",
        lambda c: _q_mean(c["panel B"]),
        0.13,
        (0.13 / table.Q_FACTOR, 0.13 * table.Q_FACTOR),
        (WALL, TC, LENGTH, WARMUP),
        "narrow: 0.67 × the paper's q (factor 1.5 allowed)",
        runs=_panel("B"),
    ),
    Statement(
        "fig4:6",
        "mean q, panel C",
        lambda c: _q_mean(c["panel C"]),
        0.013,
        (0.013 / table.Q_FACTOR, 0.013 * table.Q_FACTOR),
        (WALL, TC, LENGTH, WARMUP),
        "disagrees",
        runs=_panel("C"),
    ),
    Statement(
        "fig4:7",
        "max/min q, panel C",
        lambda c: _q_spread(c["panel C"]),
        1.0,
        (1.0, table.Q_EQUAL),
        (WALL, TC, LENGTH, WARMUP),
        "disagrees",
        runs=_panel("C"),
    ),
    Statement(
        "fig4:8",
        "largest collapse deviation / σ, panel C",
        lambda c: (c["panel C"]["collapse_max_significance"], float("nan")),
        0.0,
        (0.0, 3.8),
        (WALL, TC, RING, LENGTH, WARMUP),
        "disagrees",
        runs=_panel("C"),
    ),
    Statement(
        "fig4:9",
        "exponent of q(Nφ), all inset points",
        lambda c: _val(c["inset"], "exponent"),
        -0.5,
        (-0.5 - table.LAW_TOL, -0.5 + table.LAW_TOL),
        (WALL, TC, FIT, LENGTH, WARMUP),
        "disagrees",
        "inset",
    ),
    Statement(
        "fig4:10",
        "exponent of q(Nφ), N φ ≤ 10",
        lambda c: _val(c["inset"], "dilute_exponent"),
        -0.5,
        (-0.5 - table.LAW_TOL, -0.5 + table.LAW_TOL),
        (WALL, TC, FIT, LENGTH, WARMUP),
        "narrow: exponent −0.535 against −1/2 ± 0.05",
        "inset_dilute",
    ),
    Statement(
        "fig5:1",
        "worst model criterion / tolerance, q = 120",
        lambda c: _model_ratio(c["q=120"]),
        0.0,
        (0.0, 1.0),
        (FIT, LENGTH, WARMUP),
        "narrow: |Δα2| = 0.19 against 0.25",
        "model",
    ),
    Statement(
        "fig5:5",
        "worst model criterion / tolerance, q = 0.012",
        lambda c: _model_ratio(c["q=0.012"]),
        0.0,
        (0.0, 1.0),
        (*_BOUNDARY, SYSTEM),
        "disagrees",
        "model",
    ),
)
BY_ID = {s.sid: s for s in STATEMENTS}


# -- the variations -----------------------------------------------------------------------
@dataclass(frozen=True)
class Variation:
    """One modelling choice.

    Attributes
    ----------
    group : str
        One of :data:`GROUPS`.
    name : str
        Readable value, e.g. ``"fixed"`` or ``"0.3 < r ≤ 0.5"``.
    tag : str
        Appended to the labels of the varied runs (file names); ``""`` for the default.
    default : bool
        The reproduction's own choice (its rows are the reproduction table's).
    consistent : str
        Whether the choice is consistent with the paper's text, and why.
    changes : callable, optional
        ``changes(params, task) -> dict``: parameter changes of a run (empty: unchanged).
    window : tuple, optional
        A fit window: (c_min, c_max) of |c| (c_max None: to the last point), or (None, X):
        the inset points with N phi <= X.
    n_boundary : int, optional
        The N of the Fig. 5 boundary-heated systems.
    """

    group: str
    name: str
    tag: str = ""
    default: bool = False
    consistent: str = ""
    changes: Callable | None = field(default=None, compare=False)
    window: tuple | None = None
    n_boundary: int | None = None

    @property
    def label(self) -> str:
        return "the reproduction (defaults)" if self.default else f"{self.group}: {self.name}"

    @property
    def fit(self) -> tuple:
        """The fit window of a variation of the fit group."""
        if self.window is None:
            raise TypeError(f"{self.label} has no fit window")
        return self.window

    @property
    def system_n(self) -> int:
        """The N of the boundary-heated systems of a variation of the system group."""
        if self.n_boundary is None:
            raise TypeError(f"{self.label} has no n_boundary")
        return self.n_boundary


def _boundary(fn):
    """Changes only for boundary-heated event-driven runs."""

    def changes(p, task):
        return fn(p, task) if p.heating == "boundary" else {}

    return changes


def _curves_only(fn):
    """Changes only for the runs that sample distributions (not the runs that only measure q)."""

    def changes(p, task):
        return fn(p, task) if p.samples is not None else {}

    return changes


def _tc_changes(factor: float):
    def changes(p, task):
        rate = enskog_collision_rate(p.n / p.box_area, p.radius, p.phi, p.temperature)
        return {"tc": float(f"{factor / rate:.6g}")}

    return _boundary(changes)


def _length_changes(factor: float):
    def changes(p, task):
        if task.label.startswith("pilot-"):
            return {}  # the dt calibration of uniform heating is not a run length
        if p.samples is not None:
            return {"samples": round(p.samples * factor)}
        if p.collisions_per_disk is not None:
            return {"collisions_per_disk": float(f"{p.collisions_per_disk * factor:.6g}")}
        return {}

    return changes


#: Short answers to "is this choice consistent with the paper's text?" (the Notes of
#: SENSITIVITY.md quote the text).
_FREE = "yes: not stated"


def variations(settings: Settings, groups=None) -> list[Variation]:
    """The variations of each group, the reproduction's default first.

    Parameters
    ----------
    settings : Settings
        ``name == "full"`` adds intermediate TC decades.
    groups : iterable of str, optional
        Subset of :data:`GROUPS`.
    """
    groups = set(GROUPS if groups is None else groups)
    unknown = groups - set(GROUPS)
    if unknown:
        raise ParameterError(
            f"unknown sensitivity group(s) {', '.join(sorted(unknown))}; "
            f"choose from {', '.join(GROUPS)}"
        )
    out: list[Variation] = [DEFAULT]
    if WALL in groups:
        out += [
            Variation(
                WALL,
                "fixed (exactly kick)",
                "wall-fixed",
                consistent="no: the paper's kick is 'a random contribution'",
                changes=_boundary(lambda p, t: {"wall_kick": "fixed"}),
            ),
            Variation(
                WALL,
                "exponential, mean kick",
                "wall-exp",
                consistent="yes: a random contribution",
                changes=_boundary(lambda p, t: {"wall_kick": "exponential"}),
            ),
            # T_w = kick^2: only the shape of P(v / sigma) matters, and hard disks have no
            # velocity scale of their own, so T_w sets nothing but the units
            Variation(
                WALL,
                "thermal wall, T_w = kick²",
                "wall-thermal",
                consistent="no: the paper's wall is elastic plus a random normal kick, "
                "a thermal wall redraws the whole velocity",
                changes=_boundary(
                    lambda p, t: {"wall_kick": "thermal", "wall_temperature": p.kick**2}
                ),
            ),
        ]
    if TC in groups:  # the collapse remedy: the TC time, or a threshold restitution instead
        decades = (1e-7, 1e-6, 1e-4, 1e-3) if settings.name == "full" else (1e-7, 1e-3)
        out += [
            Variation(
                TC,
                f"tc = {f:g} mean free times",
                f"tc{f:g}",
                consistent="yes: no remedy stated",
                changes=_tc_changes(f),
            )
            for f in decades
        ]
        out += [
            Variation(
                TC,
                f"no TC; ε = 1 below a normal speed of {f:g} kick",
                f"thr{f:g}",
                consistent="yes: no remedy stated",
                changes=_boundary(
                    lambda p, t, f=f: {
                        "tc": 0.0,
                        "restitution": "threshold",
                        "threshold_speed": float(f"{f * p.kick:.6g}"),
                    }
                ),
            )
            for f in (1e-3, 1e-2)
        ]
    if RING in groups:
        out += [
            Variation(
                RING,
                f"{a:g} < r ≤ {b:g}",
                f"ring{a:g}-{b:g}",
                consistent="no: the paper samples 0.4 < r ≤ 0.6",
                changes=_boundary(_curves_only(lambda p, t, a=a, b=b: {"ring": (a, b)})),
            )
            for a, b in ((0.3, 0.5), (0.5, 0.7))
        ]
    if LENGTH in groups:
        factors = (0.5, 2.0) if settings.name == "full" else (0.5,)
        out += [
            Variation(LENGTH, f"× {f:g}", f"len{f:g}", consistent=_FREE, changes=_length_changes(f))
            for f in factors
        ]
    if WARMUP in groups:
        out.append(
            Variation(WARMUP, "3 × the automatic warm-up", "warm3", consistent=_FREE, changes=None)
        )
    if SYSTEM in groups:
        out += [
            Variation(SYSTEM, f"N = {n}", f"n{n}", consistent=_FREE, n_boundary=n)
            for n in (100, 200, 800)
        ]
    if FIT in groups:
        out += _fit_variations()
    return out


def _fit_variations() -> list[Variation]:
    why = _FREE
    out = []
    for lo, hi in ((0.2, 0.8), (0.3, 1.0), (0.5, 1.0), (0.5, 2.0)):
        out.append(
            Variation(
                FIT, f"α1 over {lo:g} ≤ |c| ≤ {hi:g}", window=("alpha1", lo, hi), consistent=why
            )
        )
    upper: tuple[tuple[float, float | None], ...] = (
        (1.5, None),
        (2.5, None),
        (3.0, None),
        (2.0, 4.0),
    )
    for c_lo, c_hi in upper:
        rng = f"{c_lo:g} ≤ |c|" + (f" ≤ {c_hi:g}" if c_hi else "")
        out.append(Variation(FIT, f"α2 over {rng}", window=("alpha2", c_lo, c_hi), consistent=why))
    for lo, hi in ((1.0, 2.0), (1.5, 2.5), (1.0, 3.0), (0.5, 2.5), (1.5, 3.5)):
        out.append(
            Variation(
                FIT,
                f"α over {lo:g} ≤ |c| ≤ {hi:g}",
                window=("rm", lo, hi),
                consistent="yes: the range is read from the figure",
            )
        )
    for x in (1.0, 3.0, 10.0, 30.0):
        out.append(
            Variation(
                FIT,
                f"q(Nφ) fit over the points with N φ ≤ {x:g}",
                window=("inset", x),
                consistent="yes: the inset's φ are not stated",
            )
        )
    for x in (3.0, 30.0):
        out.append(
            Variation(
                FIT, f"q(Nφ) fit over N φ ≤ {x:g}", window=("inset_dilute", x), consistent=why
            )
        )
    return out


#: The reproduction itself: every choice at its default.
DEFAULT = Variation(
    "default",
    "half-normal kick, tc = 1e-5 mean free times, ring 0.4–0.6, "
    "α1 over 0.5–1.5, α2 from |c| = 2, RM-range α over 1–2.5, the "
    "reproduction's run length, automatic warm-up, Fig. 5 at N = 400",
    default=True,
    consistent="yes",
)


def _applies(st: Statement, v: Variation) -> bool:
    if v.default:
        return True
    if v.group not in st.groups:
        return False
    if v.group != FIT:
        return True
    kind = v.fit[0]
    if st.fit == "model":
        return kind in ("alpha1", "alpha2")
    return kind == st.fit


# -- running the variations ---------------------------------------------------------------
class VariedRunner:
    """A figure runner that runs every task through a variation's parameter changes.

    ``run`` and ``prefetch`` map each task (``params.replace(**changes)``, same seed and
    batches, label tagged) and hand it to the reproduction's runner: one cache, one pool.
    """

    def __init__(self, runner, variation: Variation, only: Callable | None = None):
        self.runner = runner
        self.variation = variation
        self.only = only

    def map(self, task: Task) -> Task:
        v = self.variation
        if task.model != "edmd":
            return task
        p = task.parameters()
        if self.only is not None and not self.only(p):
            return task
        if v.group == WARMUP:
            if p.heating == "none" or p.samples is None:
                return task  # the runs that only measure q keep the automatic warm-up
            base = self.runner.run(task)
            changes = {"warmup": float(f"{3.0 * base.scalars['warmup_time']:.6g}")}
        else:
            changes = v.changes(p, task) if v.changes is not None else {}
        if not changes:
            return task
        return Task.make(
            "edmd",
            p.replace(**changes),
            task.seed,
            batches=task.batches,
            label=f"{task.label}-{v.tag}",
        )

    def run(self, tasks):
        if isinstance(tasks, Task):
            return self.runner.run(self.map(tasks))
        return self.runner.run([self.map(t) for t in tasks])

    def prefetch(self, tasks) -> None:
        self.runner.prefetch([self.map(t) for t in tasks])


def _only(statements, name: str, v: Variation):
    """Which runs of figure ``name`` the statements moved by ``v`` depend on (None: all)."""
    preds = [s.runs for s in statements if s.figure == name and _applies(s, v)]
    if not preds or any(p is None for p in preds):
        return None
    return lambda params: any(p(params) for p in preds)


def _sim_checks(name: str, settings: Settings, runner, v: Variation, only=None) -> dict:
    if v.group == SYSTEM:
        return fig5.compute(settings, runner, n_boundary=v.system_n).checks
    return FIGURES[name].compute(settings, VariedRunner(runner, v, only)).checks


def _fit_checks(name: str, base: dict, settings: Settings, runner, v: Variation) -> dict:
    """The figure's checks with one fit redone over ``v.window`` (jackknife errors)."""
    c = copy.deepcopy(base[name])
    kind = v.fit[0]
    if kind in ("inset", "inset_dilute"):
        ins = c["inset"]
        pts = ins["points"]
        x = np.array([p["n_phi"] for p in pts])
        q = np.array([p["q"] for p in pts])
        top = v.fit[1]
        sel = np.ones(x.size, bool) if top is None else x <= top
        f = fit_power_law(x[sel], q[sel])
        pre = "" if kind == "inset" else "dilute_"
        ins[pre + "exponent"], ins[pre + "exponent_err"] = f.exponent, f.exponent_err
        ins[pre + "prefactor"], ins[pre + "npoints"] = f.prefactor, f.npoints
        if kind == "inset_dilute":
            ins["dilute_max_n_phi"] = top
        return c
    lo, hi = v.fit[1], v.fit[2]

    def refit(res, d: dict, keys: tuple):
        st = curve_stats(res, extra_fits={"w": (lo, hi)})
        for k in keys:
            d[k], d[f"{k}_err"] = st["alpha_w"], st["alpha_w_err"]
        return st

    if name == "fig2":
        for eta in (0.9, 0.6, 0.4):
            res = runner.run(fig2.boundary_spec(fig2.N, fig2.PHI, eta, settings))
            refit(res, c[f"boundary eta={eta:g}"], ("alpha1",) if kind == "alpha1" else ("alpha2",))
    elif name == "fig3":
        for (n, phi, eta, _), res in zip(
            fig3.CURVES, runner.run(fig3.planned(settings)), strict=True
        ):
            d = c[fig3.label(n, phi, eta)]
            key = {"alpha1": "alpha1", "alpha2": "alpha2", "rm": "alpha_rm_range"}[kind]
            refit(res, d, (key,))
            if kind == "rm":
                d["fit_range"] = [lo, hi]
            if kind == "alpha2":
                d["alpha2_c_max"] = hi if hi else d["alpha2_c_max"]
    elif name == "fig5":
        uni = fig2.uniform_runs(settings, runner)[fig5.ETA][1]
        for row in c.values():
            s = row["simulation"]
            res = (
                uni
                if s["heating"] == "uniform"
                else runner.run(fig2.boundary_spec(s["n"], s["phi"], fig5.ETA, settings))
            )
            mres = runner.run(fig5.model_spec(s["q"], settings))
            for r, d in ((res, s), (mres, row["model"])):
                refit(r, d, (kind,))
    return c


@dataclass
class Outcome:
    """One statement under one variation."""

    statement: Statement
    variation: Variation
    value: float = float("nan")
    error: float = float("nan")
    agrees: bool | None = None
    row: dict | None = None
    failed: str = ""

    def to_dict(self, number: int | None) -> dict:
        r = self.row or {}
        return {
            "id": self.statement.sid,
            "number": number,
            "statement": r.get("statement", ""),
            "figure": r.get("figure", ""),
            "quantity": self.statement.quantity,
            "group": self.variation.group,
            "variation": self.variation.name,
            "default": self.variation.default,
            "ours": self.value,
            "error": self.error,
            "agrees": self.agrees,
            "paper": self.statement.paper,
            "paper_text": r.get("paper", ""),
            "ours_text": r.get("ours", ""),
            "criterion": r.get("criterion", ""),
            "consistent_with_text": self.variation.consistent,
            "failed": self.failed,
        }


def _outcome(st: Statement, v: Variation, checks: dict) -> Outcome:
    rows = BUILDERS[st.figure](checks[st.figure])
    row = rows[st.index]
    value, err = st.extract(checks[st.figure])
    return Outcome(st, v, float(value), float(err), bool(row["agrees"]), row)


def run(
    settings: Settings,
    outdir,
    runner,
    base_checks: dict,
    *,
    statements=None,
    groups=None,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Rerun the covered statements under every variation; write the report and figures.

    Parameters
    ----------
    settings : Settings
        The reproduction's statistics.
    outdir : path
        The reproduction's directory (its ``runs/`` cache is used).
    runner : Runner
        The reproduction's runner.
    base_checks : dict
        The reproduction's checks (``{"fig2": ..., ...}``); statements of figures not in it
        are skipped.
    statements : iterable of str, optional
        Subset of the ids in :data:`STATEMENTS`.
    groups : iterable of str, optional
        Subset of :data:`GROUPS`.
    log : callable, optional

    Returns
    -------
    dict
        ``outcomes`` (list of :class:`Outcome`), ``verdicts`` (id -> text), ``files``,
        ``seconds``.
    """
    log = log or (lambda line: None)
    t0 = time.perf_counter()
    n_computed = len(runner.computed)
    chosen = list(STATEMENTS) if statements is None else [_statement(s) for s in statements]
    chosen = [s for s in chosen if s.figure in base_checks]
    vs = variations(settings, groups)
    needed = {}  # variation -> figures whose checks it changes
    for v in vs:
        figs = sorted({s.figure for s in chosen if _applies(s, v)})
        if figs:
            needed[v] = figs
    sims = [v for v in needed if not v.default and v.group not in (FIT,)]
    # Everything the figures know in advance, for all variations at once: every worker busy.
    planned = []
    for v in sims:
        if v.group == SYSTEM:
            planned += [
                fig4.inset_spec(v.system_n, phi, settings) for phi in fig4.inset_phis(settings)
            ]
        elif v.group != WARMUP:
            for f in needed[v]:
                vr = VariedRunner(runner, v, _only(chosen, f, v))
                planned += [vr.map(t) for t in FIGURES[f].planned(settings)]
    log(
        f"sensitivity: {len(chosen)} statements, {len(needed)} variations, "
        f"{len(planned)} planned runs"
    )
    try:
        runner.prefetch(planned)
    except GranularGasError as exc:  # each variation reports its own failures below
        log(f"  some planned runs failed: {exc}")
    outcomes = []
    for v, figs in needed.items():
        log(f"  {v.label}")
        for f in figs:
            try:
                if v.default:
                    checks = base_checks
                elif v.group == FIT:
                    checks = {**base_checks, f: _fit_checks(f, base_checks, settings, runner, v)}
                else:
                    checks = {
                        **base_checks,
                        f: _sim_checks(f, settings, runner, v, _only(chosen, f, v)),
                    }
                err = ""
            except GranularGasError as exc:
                checks, err = None, str(exc).splitlines()[0]
                log(f"    failed: {err}")
            for st in chosen:
                if st.figure != f or not _applies(st, v):
                    continue
                outcomes.append(
                    Outcome(st, v, failed=err) if checks is None else _outcome(st, v, checks)
                )
    numbers = _numbers(base_checks)
    verdicts = {s.sid: verdict(s, [o for o in outcomes if o.statement is s]) for s in chosen}
    seconds = time.perf_counter() - t0
    computed = runner.computed[n_computed:]
    files = write(outcomes, verdicts, numbers, Path(outdir), settings, seconds, computed)
    return {
        "outcomes": outcomes,
        "verdicts": verdicts,
        "files": files,
        "seconds": seconds,
        "computed": computed,
    }


def _statement(sid: str) -> Statement:
    if sid not in BY_ID:
        raise ParameterError(f"unknown statement {sid!r}; choose from {', '.join(BY_ID)}")
    return BY_ID[sid]


def _numbers(checks: dict) -> dict:
    """Statement id -> its row number (#) in the reproduction table."""
    rows = table.build(checks)
    index = {r["statement"]: i for i, r in enumerate(rows, 1)}
    out = {}
    for s in STATEMENTS:
        if s.figure in checks:
            text = BUILDERS[s.figure](checks[s.figure])[s.index]["statement"]
            out[s.sid] = index.get(text)
    return out


def _choices(outs: list[Outcome]) -> str:
    """``group: value, value (consistent with the paper's text)``, grouped."""
    groups: dict = {}
    for o in outs:
        v = o.variation
        ok = v.consistent.startswith("yes")
        key = (v.group, ok, "" if ok else v.consistent.removeprefix("no: "))
        groups.setdefault(key, []).append(v.name)
    parts = []
    for (group, ok, why), names in groups.items():
        mark = "consistent with the text" if ok else f"not the paper's text: {why}"
        parts.append(f"{group} {', '.join(names)} ({mark})")
    return "; ".join(parts)


def verdict(st: Statement, outcomes: list[Outcome]) -> str:
    """One line: robust disagreement / agreement, or under which choices it flips."""
    base = [o for o in outcomes if o.variation.default and o.agrees is not None]
    base_ok = base[0].agrees if base else None
    done = [o for o in outcomes if not o.variation.default and o.agrees is not None]
    failed = [o for o in outcomes if o.failed]
    tail = (
        (f" ({len(failed)} variation(s) failed: {', '.join(o.variation.label for o in failed)})")
        if failed
        else ""
    )
    if base_ok is None:
        return "not measured" + tail
    flips = [o for o in done if o.agrees != base_ok]
    if not flips:
        kind = "robust agreement" if base_ok else "robust disagreement"
        return f"{kind}: none of the {len(done)} variations changes it" + tail
    if base_ok:
        return (
            f"fragile agreement: disagrees under {len(flips)} of {len(done)} variations: "
            f"{_choices(flips)}" + tail
        )
    return f"agrees under {len(flips)} of {len(done)} variations: {_choices(flips)}" + tail


def reason(st: Statement, outcomes: list[Outcome]) -> str:
    """Why the statement is covered, in this mode (its default row) and in the full one."""
    base = next((o for o in outcomes if o.variation.default and o.agrees is not None), None)
    if base is None:
        return st.why
    if not base.agrees:
        return "disagrees" + ("" if st.why == "disagrees" else f" (full reproduction: {st.why})")
    if st.why == "disagrees":
        return "agrees here; disagrees in the full reproduction"
    return f"agrees; {st.why} (full reproduction)"


# -- output -----------------------------------------------------------------------------------
def _fmt(value: float, err: float) -> str:
    from granulargas.figures.common import fmt_pm

    return fmt_pm(value, err if math.isfinite(err) and err > 0 else None)


def plot_statement(
    st: Statement, outcomes: list[Outcome], number, outdir: Path, settings: Settings
) -> list[Path]:
    """The measured quantity under each variation; the paper's value and the band marked."""
    plt = pyplot()
    outcomes = [o for o in outcomes if not o.failed]
    h = 1.3 + 0.22 * max(len(outcomes), 1)
    fig, ax = plt.subplots(figsize=(6.2, h))
    ys = np.arange(len(outcomes))[::-1]
    lo, hi = st.band
    ax.axvspan(lo, hi, color="0.9", zorder=0, label="criterion (without 2σ)")
    ax.axvline(st.paper, color="k", lw=1.0, label=f"paper ({st.paper:g})")
    for y, o in zip(ys, outcomes, strict=True):
        color = "tab:blue" if o.agrees else "tab:red"
        err = o.error if math.isfinite(o.error) else 0.0
        ax.errorbar(
            [o.value],
            [y],
            xerr=[err],
            fmt="o" if o.variation.default else "s",
            ms=4,
            color=color,
            mfc=color if o.agrees else "none",
            capsize=2,
        )
    ax.set_yticks(ys)
    ax.set_yticklabels([o.variation.label for o in outcomes], fontsize=6.5)
    ax.set_xlabel(st.quantity)
    import textwrap

    num = f"#{number} " if number else ""
    text = next((o.row["statement"] for o in outcomes if o.row), st.sid)
    ax.set_title(
        textwrap.fill(f"{num}({st.sid}) {text}", 95) + "\nfilled: agrees; open: "
        f"disagrees ({settings.name})",
        fontsize=7,
        loc="left",
    )
    ax.legend(loc="best", fontsize=6, frameon=False)
    fig.tight_layout()
    png = outdir / "sensitivity" / f"{st.sid.replace(':', '-')}.png"
    png.parent.mkdir(parents=True, exist_ok=True)
    return save_figure(fig, png.parent, png.stem, settings.dpi)[:1]


def _clean(x):
    return table._clean(x)


def write(
    outcomes: list[Outcome],
    verdicts: dict,
    numbers: dict,
    outdir: Path,
    settings: Settings,
    seconds: float,
    computed=(),
) -> list[str]:
    """``sensitivity.json``, ``SENSITIVITY.md`` and the figures.

    ``computed``: ``(label, seconds)`` of the runs this call computed (the rest were loaded).
    """
    outdir.mkdir(parents=True, exist_ok=True)
    files = []
    by: dict[str, list] = {}
    for o in outcomes:
        by.setdefault(o.statement.sid, []).append(o)
    for sid, os_ in by.items():
        for p in plot_statement(BY_ID[sid], os_, numbers.get(sid), outdir, settings):
            _drop_pdf(p)
            files.append(str(p))
    jpath = outdir / "sensitivity.json"
    atomic_write_text(
        jpath,
        json.dumps(
            _clean(
                {
                    "settings": settings.to_dict(),
                    "seconds": seconds,
                    "computed_runs": [{"label": k, "seconds": t} for k, t in computed],
                    "verdicts": verdicts,
                    "statements": {
                        sid: {
                            "number": numbers.get(sid),
                            "quantity": BY_ID[sid].quantity,
                            "paper": BY_ID[sid].paper,
                            "band": list(BY_ID[sid].band),
                            "covered_because": reason(BY_ID[sid], os_),
                            "verdict": verdicts.get(sid),
                        }
                        for sid, os_ in by.items()
                    },
                    "entries": [o.to_dict(numbers.get(o.statement.sid)) for o in outcomes],
                }
            ),
            indent=1,
            ensure_ascii=False,
        )
        + "\n",
    )
    files.append(str(jpath))
    mpath = outdir / "SENSITIVITY.md"
    atomic_write_text(
        mpath,
        _markdown(
            by, verdicts, numbers, settings, seconds, len(computed), sum(t for _, t in computed)
        ),
    )
    files.append(str(mpath))
    return files


def _summary(by: dict, verdicts: dict) -> str:
    """One sentence counting the kinds of verdict."""

    def count(prefix):
        return sum(1 for sid in by if verdicts.get(sid, "").startswith(prefix))

    agree_text = [
        sid
        for sid in by
        if verdicts.get(sid, "").startswith("agrees under")
        and "(consistent with the text)" in verdicts[sid]
    ]
    return (
        f"{len(by)} statements: {count('robust disagreement')} robust disagreements, "
        f"{count('agrees under')} disagreements that some choice turns into agreement "
        f"({len(agree_text)} of them under a choice consistent with the paper's text), "
        f"{count('robust agreement')} robust and {count('fragile agreement')} fragile "
        "agreements (this mode's default rows). The numbers # are those of "
        "REPRODUCTION.md."
    )


def _drop_pdf(png: Path) -> None:
    pdf = png.with_suffix(".pdf")
    if pdf.exists():
        pdf.unlink()


def _markdown(
    by: dict,
    verdicts: dict,
    numbers: dict,
    settings: Settings,
    seconds: float,
    n_computed: int = 0,
    run_seconds: float = 0.0,
) -> str:
    md = table._md
    lines = [
        "# Sensitivity of the reproduction to the modelling choices",
        "",
        f"Mode: **{settings.name}**; {seconds:.0f} s on top of the reproduction, "
        f"{n_computed} varied runs computed ({run_seconds:.0f} s of worker time), the others "
        "loaded from `runs/`. Made by "
        f"`granulargas reproduce --sensitivity --{settings.name}`; see "
        "`granulargas.figures.sensitivity`. The default row of each statement is this mode's "
        "reproduction; the numbers # are the rows of REPRODUCTION.md (the same in every "
        "mode).",
        "",
        "The paper leaves choices open (the companion paper PRE 72, 051301 fixes them). For "
        "each statement of [REPRODUCTION.md](REPRODUCTION.md) that disagrees, or agrees only "
        "narrowly, its check is rerun under each choice the text allows, with the "
        "reproduction's criterion and jackknife errors. Simulation choices rerun the "
        "statement's runs (same seeds); fit windows refit the reproduction's runs. The "
        "default reproduction is not changed by anything here.",
        "",
        "## Verdicts",
        "",
        _summary(by, verdicts),
        "",
        "| # | Statement | Covered because | Verdict |",
        "|---|---|---|---|",
    ]
    for sid, outs in by.items():
        st = BY_ID[sid]
        text = next((o.row["statement"] for o in outs if o.row), sid)
        lines.append(
            f"| {numbers.get(sid) or ''} | {md(text)} | {md(reason(st, outs))} | "
            f"{md(verdicts.get(sid, ''))} |"
        )
    lines += ["", "## Per statement", ""]
    for sid, outs in by.items():
        st = BY_ID[sid]
        text = next((o.row["statement"] for o in outs if o.row), sid)
        num = numbers.get(sid)
        lines += [
            f"### #{num or '?'} ({sid}) {text}",
            "",
            f"Paper: {next((o.row['paper'] for o in outs if o.row), '')}. Quantity: "
            f"{st.quantity}. **{verdicts.get(sid, '')}**",
            "",
            f"![{sid}](sensitivity/{sid.replace(':', '-')}.png)",
            "",
            "| Variation | Ours | Agrees | Consistent with the text |",
            "|---|---|---|---|",
        ]
        for o in outs:
            ours = f"failed: {o.failed}" if o.failed else _fmt(o.value, o.error)
            agrees = "—" if o.agrees is None else ("yes" if o.agrees else "**no**")
            lines.append(
                f"| {md(o.variation.label)} | {md(ours)} | {agrees} | "
                f"{md(o.variation.consistent)} |"
            )
        lines.append("")
    lines += [
        "## Notes",
        "",
        "- The paper's text on these choices: the wall collision is elastic and \"we "
        "add a random contribution to the velocity in the direction perpendicular to "
        'the boundary" (its distribution is in the companion paper); "we record the '
        "velocity distribution in a ring of radius 0.4 < r ≤ 0.6 ... The velocity "
        'distributions in the different rings varies only slightly"; "we allow the '
        'system to reach steady state before taking data". It names no collapse '
        "remedy, run length, fit window or Fig. 5 system, and draws the Rouyer-Menon "
        'line over "half the range used by Rouyer and Menon" (we read |c| ≤ 2.5). '
        'A variation marked "no" contradicts that text; one that makes a statement '
        "agree is then no evidence for the paper's number.",
        "- A variation that halves the run length also raises the statistical errors "
        "by √2; "
        "a narrow agreement that fails only there is a statistical, not a modelling, "
        "fragility.",
        "- TC time in units of the initial Enskog mean free time (the default's unit). "
        "The threshold variations switch the TC model off (tc = 0) and make every "
        "collision with a normal relative speed below the threshold elastic instead "
        "(a run that then collapses is listed as failed). The thermal wall draws the "
        "outgoing velocity from the flux-weighted Maxwellian at T_w = kick² (only the "
        "shape of P(v/σ) matters); q counts every one of its hits as a heating, as for "
        "the kicking wall. "
        "Run length multiplies the samples of each curve and the length of the runs "
        "that only measure q (not the uniform-heating dt calibration). The warm-up "
        "variation simulates three times the automatic warm-up of the same run before "
        "sampling. The sampling ring cannot move q (it counts every disk), so q "
        "statements are not rerun under it.",
        "- Fig. 5 system: the boundary-heated curves at another N, φ again chosen by "
        "measured q (from the Fig. 4 inset runs at that N and pilots).",
        "- Errors are jackknife errors over the batches of each run; the figures show "
        "the measured quantity (filled: agrees, open: disagrees), the paper's value "
        "(line) and the criterion's band without its 2σ allowance (shaded).",
    ]
    return "\n".join(lines) + "\n"
