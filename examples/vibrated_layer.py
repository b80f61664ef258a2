"""A horizontal vibrated layer: a shallow bed of inelastic disks on a shaken plate.

A wide, shallow box (600 x 60 disk radii, periodic along x) holds N = 2000 disks (eta = 0.93)
that would form about six layers at rest; the floor vibrates as A sin(omega t) with A = 0.5,
omega = 3 (Gamma = A omega^2 / g = 4.5) under gravity g = 1 along -y. The plate pushes only
along y: the horizontal velocities v_x get their energy from collisions alone, so for v_x this
is a boundary-heated gas. The script samples every disk and prints q (plate hits per two pair
collisions), the kurtosis of v_x, the paper's apparent exponents and the exponent over
0.5 <= |c| <= 2.5 beside Rouyer and Menon's 1.52, and saves the distribution and the height
profiles to ``vibrated_layer.png``. The plate hits are more frequent per collision than in the
vertical cell (q ~ 0.04 against ~ 0.014) and the distribution is closer to a Gaussian.

Run with ``python examples/vibrated_layer.py`` (about 10 s). ``GRANULARGAS_EXAMPLE_SCALE=0.05``
scales the statistics down.
"""

import os

import numpy as np
from matplotlib.figure import Figure

import granulargas as gg
from granulargas.analysis import ApparentExponents, fit_exponent
from granulargas.analysis.exponents import RM_ALPHA

SCALE = float(os.environ.get("GRANULARGAS_EXAMPLE_SCALE", "1"))
if not SCALE > 0:
    raise SystemExit(f"GRANULARGAS_EXAMPLE_SCALE must be > 0, got {SCALE}")

AMPLITUDE, OMEGA, G = 0.5, 3.0, 1.0
result = gg.simulate(
    n=2000,
    geometry="box",
    box=(600.0, 60.0),
    walls="x=periodic,bottom=vibrating,top=elastic",
    gravity=(0.0, -G),
    amplitude=AMPLITUDE,
    frequency=OMEGA,
    eta=0.93,
    samples=max(20_000, round(1_000_000 * SCALE)),
    seed=1,
)
s = result.summary()
fit = ApparentExponents().compute(result)
rm = fit_exponent(result, 0.5, 2.5)

print(f"Gamma = {AMPLITUDE * OMEGA**2 / G:.4g}")
print(f"samples = {s['samples']}")
print(f"q = {s['q']:.4g}")
print(f"kurtosis = {s['kurtosis']:.4g}")
print(f"alpha1 = {fit.alpha1:.3f}")
print(f"alpha2 = {fit.alpha2:.3f}")
print(f"crossover = {fit.c_crossover:.3f}")
print(f"alpha_rm_range = {rm.alpha:.3f} +- {rm.alpha_err:.3f} (Rouyer-Menon: {RM_ALPHA})")

fig = Figure(figsize=(10, 4.5), layout="constrained")
ax, axp = fig.subplots(1, 2)
fit.plot(ax=ax, rouyer_menon=True)
ax.set_title(rf"horizontal layer, all disks: q = {s['q']:.3f}")
y = np.asarray(s["profile_centres"])
phi_y = np.asarray(s["profile_area_fraction"])
# temperatures only where the bins hold disks often enough to mean something
dense = phi_y > 2e-3
axp.plot(y, phi_y, "k.-", label="area fraction")
axp.set_xlabel("height y (disk radii)")
axp.set_ylabel("area fraction")
axt = axp.twinx()
axt.plot(y[dense], np.asarray(s["profile_temperature_x"])[dense], "r.-", label=r"$T_x$")
axt.plot(y[dense], np.asarray(s["profile_temperature_y"])[dense], "b.-", label=r"$T_y$")
axt.set_ylabel("temperature")
axt.legend(loc="upper right")
axp.set_title(rf"profiles, $\Gamma = {AMPLITUDE * OMEGA**2 / G:.3g}$")
fig.savefig("vibrated_layer.png", dpi=100)
print("figure = vibrated_layer.png")
