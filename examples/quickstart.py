"""Quick start: a boundary-heated gas, its q, kurtosis and apparent exponents.

N = 350 inelastic disks (eta = 0.6) at area fraction 0.02 in a circular container, heated only
at the wall: the boundary-heated curve of Fig. 2 of van Zon & MacKintosh (PRL 2004). The script
prints q (heatings per collision of a disk), the kurtosis of v_x and the two apparent exponents,
and saves P(v) on the -ln(-ln P) axes to ``quickstart.png`` in the current directory, where a
stretched exponential exp(-beta |c|^alpha) is a straight line of slope -alpha.

Run with ``python examples/quickstart.py`` (about 10 s). ``GRANULARGAS_EXAMPLE_SCALE=0.05``
scales the statistics down (the tests run every example that way).
"""

import os

from matplotlib.figure import Figure

import granulargas as gg
from granulargas.analysis import ApparentExponents

SCALE = float(os.environ.get("GRANULARGAS_EXAMPLE_SCALE", "1"))
if not SCALE > 0:
    raise SystemExit(f"GRANULARGAS_EXAMPLE_SCALE must be > 0, got {SCALE}")

# The run length is given in velocity samples: one (v_x, v_y) per disk in the ring
# 0.4 < r <= 0.6 at each sampling instant, every half collision time after an automatic warm-up
# that lasts until the temperature stops drifting.
result = gg.simulate(
    n=350,
    phi=0.02,
    eta=0.6,
    geometry="circle",
    heating="boundary",
    samples=max(20_000, round(1_000_000 * SCALE)),
    seed=1,
)
summary = result.summary()

# alpha1 is fitted over 0.5 <= |c| <= 1.5, alpha2 over |c| >= 2, with c = v_x / sigma_x.
fit = ApparentExponents().compute(result)

print(f"samples = {summary['samples']}")
print(f"q = {summary['q']:.4g}")
print(f"kurtosis = {summary['kurtosis']:.4g}")
print(f"alpha1 = {fit.alpha1:.3f}")
print(f"alpha2 = {fit.alpha2:.3f}")
print(f"crossover = {fit.c_crossover:.3f}")

fig = Figure(figsize=(6, 4.5), layout="constrained")
ax = fig.subplots()
fit.plot(ax=ax)  # data, the Gaussian (slope -2) and both fitted lines
ax.set_title(rf"boundary heating, $\eta = 0.6$: $q = {summary['q']:.3f}$")
fig.savefig("quickstart.png", dpi=100)
print("figure = quickstart.png")
