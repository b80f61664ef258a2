"""q-collapse: boundary-heated gases with the same q have the same velocity distribution.

Under boundary heating q = (wall kicks) / (2 pair collisions) is set by the number of
collisions a disk suffers between visits to the wall, and at low density it depends on N and
phi only through N phi (Fig. 4 of van Zon & MacKintosh, PRL 2004). Two systems with N phi = 8,
(N, phi) = (100, 0.08) and (400, 0.02), therefore share q and their distributions of
c = v_x / sigma_x collapse; a third one with N phi = 2 has a larger q and a visibly different,
more Gaussian distribution. The script prints the q and kurtosis of each system and the largest
difference between the curves in standard errors (``collapse_measure``), and saves the three
distributions, on a log scale and on the -ln(-ln P) axes, to ``q_collapse.png`` in the current
directory.

Run with ``python examples/q_collapse.py`` (about 20 s); ``GRANULARGAS_EXAMPLE_SCALE=0.05``
scales the statistics down.
"""

import os

import numpy as np
from matplotlib.figure import Figure

import granulargas as gg
from granulargas.analysis import VelocityDistribution, collapse_measure

SCALE = float(os.environ.get("GRANULARGAS_EXAMPLE_SCALE", "1"))
if not SCALE > 0:
    raise SystemExit(f"GRANULARGAS_EXAMPLE_SCALE must be > 0, got {SCALE}")
SAMPLES = max(20_000, round(1_000_000 * SCALE))

SYSTEMS = {"A": (100, 0.08), "B": (400, 0.02), "C": (100, 0.02)}  # (N, phi); A, B: N phi = 8
dists, q = {}, {}
for name, (n, phi) in SYSTEMS.items():
    result = gg.simulate(
        n=n, phi=phi, eta=0.8, geometry="circle", heating="boundary", samples=SAMPLES, seed=1
    )
    q[name] = result.summary()["q"]
    dists[name] = VelocityDistribution().compute(result)
    print(
        f"{name}: N = {n}, phi = {phi}, N phi = {n * phi:g}, "
        f"q = {q[name]:.4g}, kurtosis = {dists[name].kurtosis:.4g}"
    )

# Differences of ln P~ over 0.5 <= |c| <= 3 in units of their Poisson errors. Those ignore the
# correlation between successive samples of one disk, so curves that collapse can differ by 3-4
# "sigma" here instead of the 2 to 3.5 of independent samples; different q give far more.
same = collapse_measure([dists["A"], dists["B"]])
other = collapse_measure([dists["A"], dists["C"]])
print(f"q ratio A/B = {q['A'] / q['B']:.4f}")
print(f"same q (A, B): largest difference = {same.max_significance:.2f} sigma")
print(f"different q (A, C): largest difference = {other.max_significance:.2f} sigma")

# Left: P(c) on a log scale, where the tails differ most visibly; right: the paper's
# -ln(-ln P~) axes, on which a stretched exponential is a straight line.
fig = Figure(figsize=(10, 4.2), layout="constrained")
left, right = fig.subplots(1, 2)
for (name, (n, phi)), marker in zip(SYSTEMS.items(), "osv", strict=True):
    d = dists[name]
    label = rf"$N = {n}$, $\phi = {phi}$: $q = {q[name]:.3f}$"
    keep = d.counts > 0
    left.semilogy(d.c[keep], d.density[keep], marker, ms=3, mfc="none", label=label)
    right.plot(d.log_c, d.loglog, marker, ms=3, mfc="none", label=label)
c = np.linspace(-6, 6, 200)
left.semilogy(c, np.exp(-c * c / 2) / np.sqrt(2 * np.pi), "k-", lw=1, label="Gaussian")
left.set_ylim(1e-6, 1)
left.set_xlabel(r"$c = v_x/\sigma_x$")
left.set_ylabel(r"$P(c)$")
x = np.array(right.get_xlim())
right.plot(x, np.log(2) - 2 * x, "k-", lw=1, label="Gaussian")
right.set_xlabel(r"$\ln(v_x/\sigma_x)$")
right.set_ylabel(r"$-\ln[-\ln \tilde P]$")
left.legend(fontsize="small")
fig.suptitle(r"boundary heating, $\eta = 0.8$: equal $N\phi$, equal $q$, same distribution")
fig.savefig("q_collapse.png", dpi=90)
print("figure = q_collapse.png")
