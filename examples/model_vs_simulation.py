"""Model vs simulation: the mean-field model at the q measured in a simulation.

The mean-field model of van Zon & MacKintosh (PRL 2004, Fig. 5) keeps only velocities: random
pairs collide by the same inelastic rule as the disks (with a random impact parameter) and
random particles receive Gaussian kicks, q_pair = 2 q kicks per pair collision. This script
simulates the boundary-heated gas of Fig. 5 (N = 400, phi = 0.0219, eta = 0.8), measures its q,
runs the model at that q and eta, and compares the two distributions: kurtosis and apparent
exponents are printed, and both curves on the -ln(-ln P) axes are saved to
``model_vs_simulation.png`` in the current directory. At this q (about 0.08) the model
reproduces the simulation qualitatively; ``docs/reproduction/REPRODUCTION.md`` has the numbers
of all three of the paper's q.

Run with ``python examples/model_vs_simulation.py`` (about 15 s);
``GRANULARGAS_EXAMPLE_SCALE=0.05`` scales the statistics down.
"""

import os

import numpy as np
from matplotlib.figure import Figure

import granulargas as gg
from granulargas.analysis import ApparentExponents

SCALE = float(os.environ.get("GRANULARGAS_EXAMPLE_SCALE", "1"))
if not SCALE > 0:
    raise SystemExit(f"GRANULARGAS_EXAMPLE_SCALE must be > 0, got {SCALE}")

sim = gg.simulate(
    n=400,
    phi=0.0219,
    eta=0.8,
    geometry="circle",
    heating="boundary",
    samples=max(20_000, round(1_000_000 * SCALE)),
    seed=1,
)
q = sim.summary()["q"]

# The model's q is per particle, like the simulation's: kicks / (2 pair collisions). Each
# sampling frame holds all n velocities, one frame per collision per particle.
n = 1000
model = gg.meanfield(n=n, eta=0.8, q=q, collisions=max(200_000, round(5_000_000 * SCALE)), seed=1)

fits = {}
for name, result in (("simulation", sim), ("model", model)):
    s = result.summary()
    fits[name] = ApparentExponents().compute(result)
    print(
        f"{name}: q = {s['q']:.4g}, samples = {s['samples']}, "
        f"kurtosis = {s['kurtosis']:.4g}, alpha1 = {fits[name].alpha1:.3f}, "
        f"alpha2 = {fits[name].alpha2:.3f}"
    )

fig = Figure(figsize=(6, 4.5), layout="constrained")
ax = fig.subplots()
for (name, fit), marker in zip(fits.items(), "os", strict=True):
    d = fit.distribution
    ax.plot(d.log_c, d.loglog, marker, ms=3, mfc="none", label=name)
x = np.array(ax.get_xlim())
ax.plot(x, np.log(2) - 2 * x, "k-", lw=1, label="Gaussian")
ax.set_xlabel(r"$\ln(v_x/\sigma_x)$")
ax.set_ylabel(r"$-\ln[-\ln \tilde P]$")
ax.set_title(rf"boundary heating vs mean-field model, $\eta = 0.8$, $q = {q:.3f}$")
ax.legend()
fig.savefig("model_vs_simulation.png", dpi=100)
print("figure = model_vs_simulation.png")
