"""The speed goals of issue 12 in one table, side by side with an external anchor code.

    python benchmarks/bench_speed.py [--quick] [--anchor /path/to/md2d] [--json out.json]

Rows (wall-clock on this machine; one process, one thread):

- EDMD, elastic periodic box, N = 10^4, 10^5, 10^6 (``--quick``: 10^4, 10^5), phi = 0.1, 0.4.
  *engine*: the bare event loop (:meth:`Engine.run_until`) after 20 collisions per disk of
  equilibration, compile excluded, best of 3 equal segments (other load only ever makes a
  segment slower). *run*: :func:`granulargas.simulate` as ``granulargas run`` calls it
  (placement, melt, sampling, series, summary), from the difference of two run lengths of one
  seed: runs of C and 2 C sampled collisions, C / (t_2C - t_C), so that start-up and compile
  cancel. *anchor*: the M coll/s the anchor binary prints for the same N, phi (best of its
  runs) and the ratio run / anchor. The anchor is a 2D port of F. Smallenburg's cell-list EDMD
  (Eur. Phys. J. E 45, 22 (2022)), kept outside this repository; it is given with
  ``--anchor`` and must print ``Mcoll_per_s``, ``Z`` and ``coll_rate_per_disk`` lines as
  /work/anchor/md2d.c does. Without it the anchor columns are blank.
- The same at N = 10^4, phi = 0.4 for rough disks (beta = 1, elastic, and beta = 0.5), a 1:2
  mixture (equal numbers, mass ~ area) and gravity (a W x H box, x periodic, thermal floor at
  T_w = 1, elastic top, g = 0.2, mean area fraction 0.4), each with its ratio to the smooth
  model. With beta = 0.5 and no heating the gas cools (T falls about 180-fold over the run),
  and a run samples every ``sample_dt`` of *time*, fixed when sampling starts: the frames per
  collision grow as the collisions slow down (8853 frames against 401 for beta = 1 over the
  same 10^6 collisions), so that row's run rate measures the sampling of a cooling gas, not the
  model; beta = 1 (rough, energy conserving) is the like-for-like row.
- Uniform heating: N = 10^4, phi = 0.05, eta = 0.8, a kick (std 0.1) to every disk every 0.1
  Enskog collision times (q ~ 11): M kicks/s of the run (difference of two run lengths) and of
  the kernel (the run's heatings / kernel seconds).
- Mean-field model, N = 10^4, q = 0.1, sampling on: the Maxwell and hard-disk kernels, timed by
  :func:`bench_meanfield.time_kernel`.
- The paper's systems: N = 350 in the circle under boundary heating (Fig. 2, phi = 0.02,
  eta = 0.6; Fig. 3, phi = 0.05, eta = 0.9), engine and run as above, and run / engine: a run
  stops the kernel for a series point every N/2 collisions, which at N = 350 is every 175.

The reduced pressure P/(nT) and the collision rate per disk of the runs are printed next to the
anchor's and Henderson's (Z = (1 + phi^2/8)/(1 - phi)^2; Enskog rate with Henderson's contact
value), as a check that both codes simulate the same system.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import bench_meanfield
from bench_engine import best_segment

import granulargas as gg
from granulargas._core import layout as L
from granulargas.api.engine import Engine, enskog_collision_rate, warm_up_compiler
from granulargas.api.params import SimulationParams

#: the EDMD goals of issue 12 (M coll/s of ``granulargas run``), keyed by (N, phi)
GOALS = {(10_000, 0.1): 1.2, (10_000, 0.4): 2.0, (1_000_000, 0.1): 0.3, (1_000_000, 0.4): 0.5}

EQUIL_PER_DISK = 20

#: sampled collisions C of the shorter of the two runs: max(RUN_COLLISIONS, N) (--run-collisions)
RUN_COLLISIONS = 500_000


def gravity_box(n: int, phi: float, g: float = 0.2) -> dict:
    """A box of width n / 10 whose height gives mean area fraction ``phi``, under gravity g.

    x periodic, a thermal floor at T_w = 1 and an elastic top. The column holds 10 pi disk
    areas per unit width whatever n; with g = 0.2 and T = 1 the barometric height is 5 radii,
    so the bottom is dense (phi ~ 0.65 from the hard-disk EOS) and the top dilute; at phi = 0.4
    the box is n pi / (0.4 n / 10) = 78.5 radii high.
    """
    width = n / 10.0
    height = n * math.pi / (phi * width)
    return dict(
        geometry="box",
        box=(width, height),
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -g),
    )


def models(n: int, phi: float) -> list[tuple[str, dict, dict]]:
    """(label, SimulationParams fields, extra fields only for the run) of the model rows."""
    return [
        ("smooth", dict(n=n, phi=phi), {}),
        ("rough beta=1", dict(n=n, phi=phi, beta=1.0), {}),
        ("rough beta=0.5", dict(n=n, phi=phi, beta=0.5), {}),
        ("mixture 1:2", dict(n=n, phi=phi, species=((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))), {}),
        ("gravity g=0.2", dict(n=n, **gravity_box(n, phi)), {}),
        # the same box and sides without gravity: the box kernel's own cost, apart from the field
        ("box, no gravity", dict(n=n, **_without_gravity(gravity_box(n, phi))), {}),
    ]


def _without_gravity(fields: dict) -> dict:
    return {k: v for k, v in fields.items() if k != "gravity"}


def engine_rate(fields: dict, seed: int = 1, segments: int = 3, per_segment: float = 2.0) -> dict:
    """Bare event loop: M coll/s and events per collision, best of ``segments`` segments.

    Each segment is ``per_segment`` collisions per disk (at least 2 * 10^5 collisions) after
    :data:`EQUIL_PER_DISK` collisions per disk; only the kernel's own seconds count.
    """
    p = SimulationParams(**{"eta": 1.0, **fields})
    e = Engine.create(p, np.random.default_rng(seed))
    e.run_until(collision_target=int(EQUIL_PER_DISK * p.n / 2))
    piece = max(200_000, int(per_segment * p.n / 2))
    secs, coll, events = best_segment(e, piece, segments)
    return {"engine_Mcoll_s": coll / secs / 1e6, "events_per_coll": events / coll}


def _timed_run(fields: dict, seed: int, **length) -> tuple[float, dict]:
    t0 = time.perf_counter()
    r = gg.simulate(seed=seed, **fields, **length)
    return time.perf_counter() - t0, r.summary()


def batched_rate(
    fields: dict, collisions: int, batches: int = 10, seed: int = 1, repeats: int = 3
) -> float:
    """A run task cut into ``batches`` blocks (``sweep.tasks._batched_edmd``, as the figure
    recipes run it), by collisions: M coll/s as in
    :func:`run_rate`, best of ``repeats``."""
    from granulargas.api.params import SimulationParams as P
    from granulargas.sweep.tasks import _batched_edmd

    def secs(c: int) -> float:
        t0 = time.perf_counter()
        _batched_edmd(P(**fields, collisions=c), seed, batches)
        return time.perf_counter() - t0

    t1 = t2 = math.inf
    for _ in range(repeats):
        t1, t2 = min(t1, secs(collisions)), min(t2, secs(2 * collisions))
    return collisions / (t2 - t1) / 1e6 if t2 > t1 else math.nan


def run_rate(fields: dict, collisions: int, seed: int = 1, repeats: int = 1) -> dict:
    """``granulargas.simulate`` end to end: C / (t(2C) - t(C)) for one seed, best of repeats.

    Both runs share their start-up (placement, melt, compile) exactly, since the seed is the
    same; what is left is the cost of C sampled collisions with everything a run does.
    The two runs are interleaved so that a change of load hits both alike.
    """
    t1 = t2 = math.inf
    summary: dict = {}
    for _ in range(repeats):
        a, _s1 = _timed_run(fields, seed, collisions=collisions)
        b, summary = _timed_run(fields, seed, collisions=2 * collisions)
        t1, t2 = min(t1, a), min(t2, b)
    out = {"run_Mcoll_s": collisions / (t2 - t1) / 1e6 if t2 > t1 else math.nan}
    out["run_summary"] = summary
    return out


_ANCHOR_KEYS = ("Mcoll_per_s", "events_per_coll", "Z", "coll_rate_per_disk", "ratio")


def anchor_rate(binary: str, n: int, phi: float, repeats: int) -> dict:
    """Best M coll/s of ``repeats`` runs of the anchor, and its physics numbers."""
    best: dict = {}
    for r in range(repeats):
        out = subprocess.run(
            [binary, str(n), str(phi), "-r", str(r + 1)], capture_output=True, text=True, check=True
        ).stdout
        vals = {}
        for key in _ANCHOR_KEYS:
            m = re.search(rf"\b{key} ([-+0-9.eE]+)", out)
            if m:
                vals[key] = float(m.group(1))
        if "Mcoll_per_s" not in vals:
            raise RuntimeError(f"anchor printed no Mcoll_per_s:\n{out}")
        if not best or vals["Mcoll_per_s"] > best["Mcoll_per_s"]:
            best = vals
    return best


def henderson_z(phi: float) -> float:
    return (1.0 + phi * phi / 8.0) / (1.0 - phi) ** 2


def _f(x, fmt=".2f") -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def _n(n: int) -> str:
    k = round(math.log10(n))
    return f"10^{k}" if 10**k == n else str(n)


def edmd_table(sizes, phis, anchor, quick) -> list[dict]:
    rows = []
    print(
        "| N | phi | engine M coll/s | run M coll/s | goal | anchor M coll/s | engine/anchor "
        "| run/anchor "
        "| ev/coll (ours, anchor) | Z run, anchor, Henderson | rate/Enskog run, anchor |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in sizes:
        for phi in phis:
            fields = dict(n=n, phi=phi)
            e = engine_rate(fields)
            big = n >= 1_000_000
            r = run_rate(fields, max(RUN_COLLISIONS, n), repeats=1 if big or quick else 2)
            s = r.pop("run_summary")
            a = anchor_rate(anchor, n, phi, 1 if big else 3) if anchor else {}
            temp = s["temperature"]
            enskog = enskog_collision_rate(phi / math.pi, 1.0, phi, temp)
            row = dict(n=n, phi=phi, **e, **r, goal=GOALS.get((n, phi)), anchor=a)
            row["Z_run"] = s.get("compressibility")
            row["rate_over_enskog_run"] = s["collision_rate"] / enskog
            row["ratio_run_anchor"] = r["run_Mcoll_s"] / a["Mcoll_per_s"] if a else None
            row["ratio_engine_anchor"] = e["engine_Mcoll_s"] / a["Mcoll_per_s"] if a else None
            rows.append(row)
            print(
                f"| {_n(n)} | {phi} | {e['engine_Mcoll_s']:.2f} "
                f"| {r['run_Mcoll_s']:.2f} | {_f(row['goal'], '.1f')} "
                f"| {_f(a.get('Mcoll_per_s'))} | {_f(row['ratio_engine_anchor'])} "
                f"| {_f(row['ratio_run_anchor'])} "
                f"| {e['events_per_coll']:.2f}, {_f(a.get('events_per_coll'))} "
                f"| {row['Z_run']:.4f}, {_f(a.get('Z'), '.4f')}, {henderson_z(phi):.4f} "
                f"| {row['rate_over_enskog_run']:.4f}, {_f(a.get('ratio'), '.4f')} |",
                flush=True,
            )
    return rows


def model_table(n: int, phi: float, quick: bool) -> list[dict]:
    rows = []
    print(
        f"\nmodels at N = {n}, phi = {phi} (eta = 1; beta = 0.5 still dissipates; "
        "gravity: the box's mean phi)\n"
    )
    print("| model | engine M coll/s | run M coll/s | engine / smooth | run / smooth | ev/coll |")
    print("|---|---|---|---|---|---|")
    base = None
    for label, fields, _ in models(n, phi):
        e = engine_rate(fields)
        r = run_rate(fields, max(RUN_COLLISIONS, n), repeats=1 if quick else 2)
        r.pop("run_summary")
        if base is None:
            base = (e["engine_Mcoll_s"], r["run_Mcoll_s"])
        row = dict(model=label, **e, **r)
        row["engine_ratio"] = e["engine_Mcoll_s"] / base[0]
        row["run_ratio"] = r["run_Mcoll_s"] / base[1]
        rows.append(row)
        print(
            f"| {label} | {e['engine_Mcoll_s']:.2f} | {r['run_Mcoll_s']:.2f} "
            f"| {row['engine_ratio']:.2f} | {row['run_ratio']:.2f} | {e['events_per_coll']:.2f} |",
            flush=True,
        )
    return rows


def heating_row(n: int = 10_000, quick: bool = False) -> dict:
    """Uniform heating, a kick to every disk every 0.1 Enskog collision times (q ~ 11).

    The Enskog time is taken at T = 0.7, near the steady temperature of these settings
    (as in bench_driven.py), so that dt is fixed before the run.
    """
    phi, temp = 0.05, 0.7
    tau = 1.0 / enskog_collision_rate(phi / math.pi, 1.0, phi, temp)
    fields = dict(n=n, phi=phi, eta=0.8, heating="uniform", dt=0.1 * tau, kick=0.1)
    c = max(RUN_COLLISIONS, 25 * n)
    t1 = t2 = math.inf
    for _ in range(1 if quick else 2):
        a, s1 = _timed_run(fields, 1, collisions=c)
        b, s2 = _timed_run(fields, 1, collisions=2 * c)
        t1, t2 = min(t1, a), min(t2, b)
    kicks = s2["heatings"] - s1["heatings"]
    row = dict(
        n=n,
        q=s2["q"],
        run_Mkicks_s=kicks / (t2 - t1) / 1e6,
        kernel_Mkicks_s=s2["heatings"] / s2["kernel_time_s"] / 1e6,
        run_Mcoll_s=c / (t2 - t1) / 1e6,
        steady_Mkicks_s=steady_kick_rate(fields, segments=2 if quick else 4),
    )
    print(f"\nuniform heating, N = {n}, phi = {phi}, eta = 0.8, dt = 0.1 tau_E, kick 0.1\n")
    print(
        "| q | run M kicks/s | kernel M kicks/s | kernel at steady state | run M coll/s "
        "| goal M kicks/s |"
    )
    print("|---|---|---|---|---|---|")
    print(
        f"| {row['q']:.2f} | {row['run_Mkicks_s']:.2f} | {row['kernel_Mkicks_s']:.2f} "
        f"| {row['steady_Mkicks_s']:.2f} | {row['run_Mcoll_s']:.2f} | 15 |",
        flush=True,
    )
    return row


def steady_kick_rate(fields: dict, seed: int = 3, segments: int = 4) -> float:
    """Kicks per kernel second at steady state: the engine alone, 30 collisions per disk of
    warm-up, then the best of ``segments`` segments of 10 collisions per disk (no sampling,
    no series: the cost of the heating and of the collisions between steps)."""
    p = SimulationParams(**fields)
    e = Engine.create(p, np.random.default_rng(seed))
    e.run_until(collision_target=30 * p.n)
    best = 0.0
    for _ in range(segments):
        k0, s0 = e.counter(L.C_KICKS), e.kernel_seconds
        e.run_until(collision_target=e.counter(L.C_COLLISIONS) + 10 * p.n)
        best = max(best, (e.counter(L.C_KICKS) - k0) / (e.kernel_seconds - s0) / 1e6)
    return best


#: the paper's systems of :func:`paper_rows`: (label, SimulationParams fields)
PAPER_SYSTEMS = (
    ("Fig. 2, boundary, eta = 0.6", dict(phi=0.02, eta=0.6)),
    ("Fig. 3, boundary, eta = 0.9", dict(phi=0.05, eta=0.9)),
)


def paper_rows(quick: bool) -> list[dict]:
    """N = 350 in the circle under boundary heating: engine, run and the run's share."""
    rows = []
    print("\nthe paper's systems, N = 350, circle, boundary heating\n")
    print("| system | engine M coll/s | run M coll/s | run / engine | batched task, 10 batches |")
    print("|---|---|---|---|---|")
    for label, extra in PAPER_SYSTEMS:
        fields = dict(n=350, geometry="circle", heating="boundary", **extra)
        e = engine_rate(fields)
        r = run_rate(fields, 200_000, repeats=1 if quick else 3)
        r.pop("run_summary")
        r["batched_Mcoll_s"] = batched_rate(fields, 200_000, repeats=1 if quick else 3)
        row = dict(system=label, **fields, **e, **r)
        rows.append(row)
        ratio = r["run_Mcoll_s"] / e["engine_Mcoll_s"]
        print(
            f"| {label} | {e['engine_Mcoll_s']:.3f} | {r['run_Mcoll_s']:.3f} | {ratio:.2f} "
            f"| {r['batched_Mcoll_s']:.3f} |",
            flush=True,
        )
    return rows


def meanfield_rows(quick: bool) -> list[dict]:
    """Maxwell and hard-disk kernels at N = 10^4, q = 0.1, sampling on (bench_meanfield)."""
    n, q = 10_000, 0.1
    bench_meanfield.time_kernel("maxwell", 10, 1.0, True, 10, 1)  # compile outside the timing
    rows = []
    print(f"\nmean-field model, N = {n}, q = {q}, eta = 0.8, sampling every N/2 collisions\n")
    print("| kernel | M coll/s | ns/coll | candidates/coll | goal M coll/s |")
    print("|---|---|---|---|---|")
    for kernel, coll, goal in (("maxwell", 4_000_000, 60), ("hard-disk", 1_000_000, 30)):
        ns_c, _ns_e, cand = bench_meanfield.time_kernel(
            kernel, n, q, True, coll // (4 if quick else 1), 3 if quick else 5
        )
        rows.append(dict(kernel=kernel, Mcoll_s=1e3 / ns_c, ns_per_coll=ns_c, candidates=cand))
        print(f"| {kernel} | {1e3 / ns_c:.1f} | {ns_c:.1f} | {cand:.2f} | {goal} |", flush=True)
    return rows


def main(argv=None) -> dict:
    global RUN_COLLISIONS
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 10^4 and 10^5 only, fewer repeats")
    ap.add_argument("--anchor", help="path of the anchor binary (md2d N phi ...)")
    ap.add_argument("--json", help="also write every number to this JSON file")
    ap.add_argument("--sizes", help="comma-separated N of the EDMD rows instead of the default")
    ap.add_argument(
        "--run-collisions", type=int, default=RUN_COLLISIONS, help="C of the two-length runs"
    )
    ap.add_argument("--model-n", type=int, default=10_000, help="N of the model/heating rows")
    a = ap.parse_args(argv)
    if a.anchor and not os.access(a.anchor, os.X_OK):
        ap.error(f"--anchor: {a.anchor} is not an executable file")
    RUN_COLLISIONS = a.run_collisions
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs, "
          f"load {load:.2f} at start, granulargas {gg.__version__}, wall-clock")  # fmt: skip
    t0 = time.perf_counter()
    warm_up_compiler()
    sizes = (10_000, 100_000) if a.quick else (10_000, 100_000, 1_000_000)
    if a.sizes:
        sizes = tuple(int(float(x)) for x in a.sizes.split(","))
    out = {"load_start": load}
    print("\nEDMD, elastic periodic box\n")
    out["edmd"] = edmd_table(sizes, (0.1, 0.4), a.anchor, a.quick)
    out["models"] = model_table(a.model_n, 0.4, a.quick)
    out["heating"] = heating_row(a.model_n, quick=a.quick)
    out["meanfield"] = meanfield_rows(a.quick)
    out["paper"] = paper_rows(a.quick)
    out["load_end"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    out["seconds"] = time.perf_counter() - t0
    print(f"\n# load {out['load_end']:.2f} at the end, {out['seconds']:.0f} s in all")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1, default=float))
    return out


if __name__ == "__main__":
    main()
