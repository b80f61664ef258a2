"""The reproduction table: each quantitative statement of the paper beside what we measured.

:func:`build` turns the checks of the figures (``{"fig1": {...}, ...}``, as returned by each
module's ``make``) into rows ``{statement, paper, ours, criterion, agrees, figure, values}``;
:func:`write` stores them as ``reproduction.json`` and ``REPRODUCTION.md``.

Every row states its criterion. Errors are jackknife errors over the batches of a run
(:mod:`granulargas.figures.stats`); "2 sigma" means twice that. Where the paper's statement is
qualitative ("close to Gaussian", "good qualitative agreement") or gives a number without an
error, the criterion is a tolerance, stated in the row and chosen before looking at where our
numbers fall relative to it:

* close to Gaussian: ``|a2| <= 0.15`` (kurtosis within 15 % of 3) and
  ``|alpha1 - 2| <= 0.15 + 2 sigma``. For contrast, the crossover distributions have a2 ~ 1.
* a q quoted by the paper: within a factor 1.5 (the paper gives no error, and q depends on the
  distribution of the wall kicks, which it does not specify).
* an exponent quoted by the paper: within 0.1 + 2 sigma (0.1 is the typical shift of an apparent
  exponent when its fit range moves by half a sigma).
* the power law q ~ (N phi)^(-1/2): fitted exponent within 0.05 of -1/2 (or 2 sigma, if larger);
  the statistical error alone is also given.
* equal-q collapse: largest pairwise difference, in jackknife errors, below the 1 % Bonferroni
  threshold for the number of compared points (statistical).
* model against simulation ("good qualitative agreement"): kurtosis within 20 % and both
  apparent exponents within 0.25.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from granulargas.figures.common import fmt_pm
from granulargas.sweep.store import atomic_write_text

GAUSS_A2 = 0.15
GAUSS_ALPHA = 0.15
Q_FACTOR = 1.5
ALPHA_TOL = 0.1
LAW_TOL = 0.05
MODEL_K_TOL = 0.20
MODEL_ALPHA_TOL = 0.25
Q_EQUAL = 1.10
FIG5_Q_TOL = 0.10


def _f(x, digits=3):
    if x is None or not isinstance(x, int | float) or not math.isfinite(x):
        return "n/a"
    return f"{x:.{digits}g}"


def _finite(*xs) -> bool:
    return all(isinstance(x, int | float) and math.isfinite(x) for x in xs)


def _err(x) -> float:
    return x if _finite(x) else 0.0


def _row(figure, statement, paper, ours, criterion, agrees, **values) -> dict:
    return {
        "figure": figure,
        "statement": statement,
        "paper": paper,
        "ours": ours,
        "criterion": criterion,
        "agrees": bool(agrees),
        "values": values,
    }


def _gaussian(st: dict) -> tuple[bool, str]:
    a1, e1, a2, k = st["alpha1"], _err(st["alpha1_err"]), st["a2"], st["kurtosis"]
    ok = _finite(a1, a2) and abs(a2) <= GAUSS_A2 and abs(a1 - 2.0) <= GAUSS_ALPHA + 2 * e1
    ours = (
        f"α1 = {fmt_pm(a1, st['alpha1_err'])}, α2 = {fmt_pm(st['alpha2'], st['alpha2_err'])},"
        f" a2 = {fmt_pm(a2, st['a2_err'])}, kurtosis = {fmt_pm(k, st['kurtosis_err'])}"
        f" (q = {_f(st['q'])})"
    )
    return ok, ours


def _gauss_criterion() -> str:
    return (
        f"close to Gaussian: |a2| ≤ {GAUSS_A2} (kurtosis within {GAUSS_A2:.0%} of 3) and "
        f"|α1 − 2| ≤ {GAUSS_ALPHA} + 2σ"
    )


def rows_fig1(c: dict) -> list:
    return [
        _row(
            "Fig. 1",
            "Boundary heating, N = 350, φ = 0.05, η = 0.6: a liquid-like cluster forms",
            "cluster (snapshot)",
            f"cluster fraction {fmt_pm(c['cluster_fraction_mean'], c['cluster_fraction_err'])}"
            f" (mean over the second half; max {_f(c['cluster_fraction_max'])}; "
            f"{_f(c['snapshot_cluster_fraction'])} in the snapshot shown)",
            "mean cluster fraction (disks with ≥ 4 centres within 2.5 r) > 0.02 and > 3σ; "
            "a homogeneous gas at φ = 0.05 gives ~1e-5",
            c["cluster_fraction_mean"] > 0.02
            and c["cluster_fraction_mean"] > 3 * _err(c["cluster_fraction_err"]),
            **c,
        ),
        _row(
            "Fig. 1",
            "... and the cluster is stable",
            "stable cluster",
            f"dense region (≥ 5 centres within 4 r) holds ≥ 10 % of the disks in "
            f"{c['dense_persistence']:.0%} of {c['dense_snapshots']} snapshots of the second "
            f"half; the tight cluster (series) is present (> 0.05) "
            f"{c['cluster_present_fraction']:.0%} of the time",
            "dense region present in ≥ 80 % of the second-half snapshots",
            c["dense_persistence"] >= 0.8,
        ),
        _row(
            "Fig. 1",
            "No clusters under uniform heating (same N, φ, η)",
            "no clusters",
            f"cluster fraction {_f(c['uniform_cluster_fraction_mean'])} (max "
            f"{_f(c['uniform_cluster_fraction_max'])}) at q = {_f(c['uniform_q'])}",
            "mean cluster fraction < 0.01",
            c["uniform_cluster_fraction_mean"] < 0.01,
        ),
    ]


def rows_fig2(c: dict) -> list:
    out = []
    for eta in (0.8, 0.1):
        st = c[f"uniform eta={eta:g}"]
        ok, ours = _gaussian(st)
        out.append(
            _row(
                "Fig. 2",
                f"Uniform heating, η = {eta:g}: velocity distribution close "
                "to Gaussian (α1 ≈ 2, a2 ≈ 0, kurtosis ≈ 3)",
                "close to Gaussian",
                ours,
                _gauss_criterion(),
                ok,
                **st,
            )
        )
        out.append(
            _row(
                "Fig. 2",
                f"Uniform heating, η = {eta:g}: no clusters",
                "no clusters",
                f"cluster fraction {_f(st['cluster_fraction'])}",
                "mean cluster fraction < 0.01",
                st["cluster_fraction"] < 0.01,
            )
        )
    st = c["boundary eta=0.9"]
    ok, ours = _gaussian(st)
    out.append(
        _row(
            "Fig. 2",
            "Boundary heating, η = 0.9: Gaussian (nearly elastic case)",
            "Gaussian",
            ours,
            _gauss_criterion(),
            ok,
            **st,
        )
    )
    for eta in (0.6, 0.4):
        st = c[f"boundary eta={eta:g}"]
        a1, a2 = st["alpha1"], st["alpha2"]
        cross = _crossover(st) and st["a2"] > GAUSS_A2
        out.append(
            _row(
                "Fig. 2",
                f"Boundary heating, η = {eta:g}: crossover to a lower "
                "high-velocity exponent α2 < α1",
                "crossover",
                f"α1 = {fmt_pm(a1, st['alpha1_err'])}, α2 = "
                f"{fmt_pm(a2, st['alpha2_err'])}, a2 = {fmt_pm(st['a2'], st['a2_err'])}"
                f" (q = {_f(st['q'])})",
                f"α1 − α2 > 3σ and a2 > {GAUSS_A2}",
                cross,
                **st,
            )
        )
        ok1 = _finite(a1) and abs(a1 - 2.0) <= 0.25 + 2 * _err(st["alpha1_err"])
        out.append(
            _row(
                "Fig. 2",
                f"Boundary heating, η = {eta:g}: below the crossover the exponent is α1 ≈ 2",
                "α1 ≈ 2",
                f"α1 = {fmt_pm(a1, st['alpha1_err'])} "
                "(fit over 0.5 ≤ |c| ≤ 1.5; over 0.2 ≤ |c| ≤ 0.8: "
                f"{fmt_pm(st['alpha_core'], st['alpha_core_err'])})",
                "|α1 − 2| ≤ 0.25 + 2σ (α1 over 0.5 ≤ |c| ≤ 1.5)",
                ok1,
            )
        )
    return out


def _crossover(st: dict) -> bool:
    sig = math.hypot(_err(st["alpha1_err"]), _err(st["alpha2_err"]))
    return _finite(st["alpha1"], st["alpha2"]) and st["alpha1"] - st["alpha2"] > 3 * sig


def rows_alpha_range(checks: dict) -> list:
    """0.7 <~ alpha2 < 2 over the boundary-heating curves of Figs. 2-5 that have a crossover."""
    vals = []
    f2 = checks.get("fig2", {})
    for key in ("boundary eta=0.9", "boundary eta=0.6", "boundary eta=0.4"):
        if key in f2:
            vals.append((f"Fig. 2 {key}", f2[key]))
    for key, st in checks.get("fig3", {}).items():
        vals.append((f"Fig. 3 {key}", st))
    for key, p in checks.get("fig4", {}).items():
        if key.startswith("panel"):
            for r in p["runs"]:
                vals.append((f"Fig. 4 N={r['n']} phi={r['phi']:g}", r))
    for key, row in checks.get("fig5", {}).items():
        s = row["simulation"]
        if s["heating"] == "boundary":
            vals.append((f"Fig. 5 {key}", s))
    total = len(vals)
    found = [(k, st["alpha2"], st["alpha2_err"]) for k, st in vals if _crossover(st)]
    if not found:
        return []
    inside = all(a - 2 * _err(e) < 2.0 and a + 2 * _err(e) > 0.6 for _, a, e in found)
    lo = min(found, key=lambda v: v[1])
    hi = max(found, key=lambda v: v[1])
    spans = lo[1] <= 0.9 and hi[1] >= 1.5
    return [
        _row(
            "Figs. 2-5",
            "Boundary heating: as dissipation grows the high-velocity "
            "exponent takes any value in 0.7 ≲ α2 < 2",
            "0.7 ≲ α2 < 2",
            f"{len(found)} of {total} curves have a crossover (α1 − α2 > 3σ): α2 from "
            f"{fmt_pm(lo[1], lo[2])} ({lo[0]}) to {fmt_pm(hi[1], hi[2])} ({hi[0]})",
            "every crossover α2 within 2σ of [0.6, 2), the lowest ≤ 0.9 and the highest ≥ 1.5",
            inside and spans,
            curves=[{"curve": k, "alpha2": a, "alpha2_err": e} for k, a, e in found],
        )
    ]


def rows_fig3(c: dict) -> list:
    out = []
    for key, st in c.items():
        if st["eta"] != 0.9:
            continue  # Rouyer and Menon: eta ~ 0.9, 100 < N < 500, 0.05 < phi < 0.25
        a, e = st["alpha2"], st["alpha2_err"]
        ok = _finite(a) and abs(a - 1.52) <= ALPHA_TOL + 2 * _err(e)
        out.append(
            _row(
                "Fig. 3",
                f"Boundary heating at Rouyer-Menon parameters, {key}: "
                "high-velocity exponent α2 ≈ 1.5",
                "α2 ≈ 1.52",
                f"α2 = {fmt_pm(a, e)} (|c| ≥ 2, up to {_f(st['alpha2_c_max'])})",
                f"|α2 − 1.52| ≤ {ALPHA_TOL} + 2σ",
                ok,
                **st,
            )
        )
    for key, st in c.items():
        a, e = st["alpha_rm_range"], st["alpha_rm_range_err"]
        ok = _finite(a) and abs(a - 1.52) <= ALPHA_TOL + 2 * _err(e)
        lo, hi = st["fit_range"]
        out.append(
            _row(
                "Fig. 3",
                f"{key}: the Rouyer-Menon line (α = 1.52) coincides with the "
                f"tail over the range drawn ({lo:g} ≤ |c| ≤ {hi:g})",
                "slope 1.52",
                f"apparent exponent {fmt_pm(a, e)} over {lo:g} ≤ |c| ≤ {hi:g}; "
                f"α = 1.52 fit χ²/dof = {_f(st['rm_chi2_dof'])} (Poisson weights)",
                f"|α − 1.52| ≤ {ALPHA_TOL} + 2σ",
                ok,
            )
        )
    return out


def rows_fig4(c: dict) -> list:
    out = []
    for key in ("A", "B", "C"):
        p = c.get(f"panel {key}")
        if p is None:
            continue
        qs = ", ".join(f"{_f(r['q'])}" for r in p["runs"])
        ratio = p["q_mean"] / p["q_paper"]
        out.append(
            _row(
                "Fig. 4",
                f"Panel {key}: q = {p['q_paper']:g} for "
                + ", ".join(f"(N, φ) = ({r['n']}, {r['phi']:g})" for r in p["runs"]),
                f"q = {p['q_paper']:g}",
                f"q = {qs} (mean {_f(p['q_mean'])}, {_f(ratio)} × the paper's)",
                f"mean q within a factor {Q_FACTOR} of the paper's",
                1 / Q_FACTOR <= ratio <= Q_FACTOR,
                **{k: v for k, v in p.items()},
            )
        )
        out.append(
            _row(
                "Fig. 4",
                f"Panel {key}: the three (N, φ) have the same q",
                "same q",
                f"max/min = {_f(p['q_spread'])}",
                f"max/min q ≤ {Q_EQUAL}",
                p["q_spread"] <= Q_EQUAL,
            )
        )
        z, zc = p["collapse_max_significance"], p["collapse_threshold"]
        word = {"A": "excellent", "B": "excellent", "C": "reasonable"}[key]
        out.append(
            _row(
                "Fig. 4",
                f"Panel {key}: distributions with the same q collapse ({word} collapse)",
                f"{word} collapse",
                f"largest difference {_f(z)} σ (jackknife; "
                f"{_f(p['collapse_max_significance_poisson'])} σ with Poisson errors) "
                f"at |c| = {_f(p['collapse_c_at_max'])}, "
                f"{p['collapse_npoints']} points",
                f"max |Δ ln P̃| / σ < {_f(zc)} (1 % Bonferroni, 0.5 ≤ |c| ≤ 3)",
                _finite(z) and z < zc,
            )
        )
    ins = c.get("inset")
    if ins:
        for tag, k, e, npts, what in (
            ("", ins["exponent"], ins["exponent_err"], ins["npoints"], "all inset points"),
            (
                "dilute_",
                ins["dilute_exponent"],
                ins["dilute_exponent_err"],
                ins["dilute_npoints"],
                f"N φ ≤ {ins['dilute_max_n_phi']:g}",
            ),
        ):
            ok = _finite(k) and abs(k + 0.5) <= max(LAW_TOL, 2 * _err(e))
            stat = abs(k + 0.5) / e if _finite(k, e) and e > 0 else float("nan")
            out.append(
                _row(
                    "Fig. 4 inset",
                    f"q ∝ (Nφ)^(-1/2) ({what})",
                    "exponent −1/2",
                    f"exponent {fmt_pm(k, e)} ({npts} runs; {_f(stat, 2)} σ from "
                    f"−1/2), prefactor {_f(ins[tag + 'prefactor'])}",
                    f"|exponent + 1/2| ≤ max({LAW_TOL}, 2σ)",
                    ok,
                )
            )
    return out


def rows_fig5(c: dict) -> list:
    out = []
    for row in c.values():
        s, m = row["simulation"], row["model"]
        qp = row["q_paper"]
        okq = abs(s["q"] / qp - 1.0) <= FIG5_Q_TOL
        out.append(
            _row(
                "Fig. 5",
                f"Simulation at q = {qp:g}",
                f"q = {qp:g}",
                f"q = {fmt_pm(s['q'], s['q_err'])} ({s['heating']} heating, N = "
                f"{s['n']}, φ = {s['phi']:g})",
                f"within {FIG5_Q_TOL:.0%}",
                okq,
            )
        )
        dk = abs(m["kurtosis"] - s["kurtosis"]) / s["kurtosis"]
        d1 = abs(m["alpha1"] - s["alpha1"])
        d2 = abs(m["alpha2"] - s["alpha2"])
        ok = dk <= MODEL_K_TOL and d1 <= MODEL_ALPHA_TOL and d2 <= MODEL_ALPHA_TOL
        z, zc = row["collapse_max_significance"], row["collapse_threshold"]
        dist = "distinguishable" if _finite(z) and z > zc else "not distinguishable"
        out.append(
            _row(
                "Fig. 5",
                f"Mean-field model reproduces the simulation at q = {_f(s['q'])} "
                "(good qualitative agreement)",
                "good qualitative agreement",
                f"kurtosis {fmt_pm(s['kurtosis'], s['kurtosis_err'])} (sim) vs "
                f"{fmt_pm(m['kurtosis'], m['kurtosis_err'])} (model); α1 {_f(s['alpha1'])} vs "
                f"{_f(m['alpha1'])}; α2 {_f(s['alpha2'])} vs {_f(m['alpha2'])}; curves differ by "
                f"up to {_f(z)} σ ({dist} statistically)",
                f"kurtosis within {MODEL_K_TOL:.0%}, |Δα1| and |Δα2| ≤ {MODEL_ALPHA_TOL}",
                ok,
                simulation=s,
                model=m,
            )
        )
    return out


def build(checks: dict) -> list:
    """Rows of the reproduction table from the checks of the figures that were made."""
    rows = []
    if "fig1" in checks:
        rows += rows_fig1(checks["fig1"])
    if "fig2" in checks:
        rows += rows_fig2(checks["fig2"])
    if "fig3" in checks:
        rows += rows_fig3(checks["fig3"])
    rows += rows_alpha_range(checks)
    if "fig4" in checks:
        rows += rows_fig4(checks["fig4"])
    if "fig5" in checks:
        rows += rows_fig5(checks["fig5"])
    return rows


def _clean(x):
    """NaN/inf -> None (strict JSON), recursively."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def _md(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def write(rows: list, directory, header: dict, notes: list[str] | None = None) -> list[Path]:
    """Write ``reproduction.json`` (the rows) and ``REPRODUCTION.md`` into ``directory``.

    Parameters
    ----------
    rows : list of dict
        From :func:`build`.
    directory : path
    header : dict
        ``mode``, ``seconds``, ``settings``, ... shown at the top of the Markdown file.
    notes : list of str, optional
        Extra paragraphs (choices made, what disagrees).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    jpath = directory / "reproduction.json"
    atomic_write_text(jpath, json.dumps(_clean(rows), indent=1, ensure_ascii=False) + "\n")
    n_ok = sum(r["agrees"] for r in rows)
    lines = [
        "# Reproduction of van Zon & MacKintosh, PRL 93, 038001 (2004)",
        "",
        f"Mode: **{header.get('mode')}**; run time {header.get('seconds', float('nan')):.0f} s "
        f"on {header.get('workers')} worker(s); {header.get('computed', 0)} runs computed, "
        f"{header.get('cached', 0)} loaded from `runs/`. granulargas {header.get('version')}.",
        "",
        f"**{n_ok} of {len(rows)} statements agree.** Errors are jackknife errors over the "
        "batches of each run (they include the correlations between samples); criteria are "
        "stated per row (see `granulargas.figures.table` for the reasoning).",
        "",
        "| # | Figure | Statement | Paper | Ours | Criterion | Agrees |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(rows, 1):
        lines.append(
            f"| {i} | {_md(r['figure'])} | {_md(r['statement'])} | {_md(r['paper'])} "
            f"| {_md(r['ours'])} | {_md(r['criterion'])} | "
            f"{'yes' if r['agrees'] else '**no**'} |"
        )
    bad = [r for r in rows if not r["agrees"]]
    lines += ["", "## Where we disagree", ""]
    if bad:
        lines += [
            f"- {r['figure']}: {r['statement']} — paper: {r['paper']}; ours: {r['ours']}."
            for r in bad
        ]
    else:
        lines.append("Nowhere, at this resolution.")
    if notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    mpath = directory / "REPRODUCTION.md"
    atomic_write_text(mpath, "\n".join(lines) + "\n")
    return [jpath, mpath]
