"""A Rouyer-Menon-like vertical cell: inelastic disks shaken from below against gravity.

Rouyer and Menon (PRL 85, 3676 (2000)) shook beads between two vertical plates and found the
horizontal velocity distribution P(v_x) ~ exp(-beta |c|^1.52) at every density in an observation
window half-way up. This script builds such a cell: N = 600 disks (eta = 0.93) in a box 120 x 400
(disk radii) with elastic side walls and ceiling, gravity g = 1 along -y, and a floor vibrating
as A sin(omega t) with A = 2, omega = 4 (Gamma = A omega^2 / g = 32). The velocities are sampled
in the band 40 < y <= 100 above the floor, where the packing fraction is moderate. It prints q
(plate hits per two pair collisions), the kurtosis of v_x, the paper's apparent exponents (alpha1
over 0.5 <= |c| <= 1.5, alpha2 over |c| >= 2, their crossover), the single apparent exponent
over 0.5 <= |c| <= 2.5 (the range of Rouyer and Menon's fit as the paper draws it) beside 1.52,
and saves the distribution and the height profiles to ``vibrated_cell.png``.

Run with ``python examples/vibrated_cell.py`` (about 15 s). ``GRANULARGAS_EXAMPLE_SCALE=0.05``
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

AMPLITUDE, OMEGA, G = 2.0, 4.0, 1.0
BAND = (40.0, 100.0)
result = gg.simulate(
    n=600,
    geometry="box",
    box=(120.0, 400.0),
    walls="left=elastic,right=elastic,bottom=vibrating,top=elastic",
    gravity=(0.0, -G),
    amplitude=AMPLITUDE,
    frequency=OMEGA,
    eta=0.93,
    band=BAND,
    samples=max(20_000, round(1_000_000 * SCALE)),
    seed=1,
)
s = result.summary()
fit = ApparentExponents().compute(result)
# one apparent exponent over the range Rouyer and Menon's line covers in the paper's Fig. 3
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
fit.plot(ax=ax, rouyer_menon=True)  # data, Gaussian, alpha1, alpha2 and the alpha = 1.52 fit
ax.set_title(rf"vertical cell, band {BAND[0]:g} < y $\leq$ {BAND[1]:g}: q = {s['q']:.3f}")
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
axp.axvspan(*BAND, color="0.9", zorder=-1)
axp.set_xlim(0, 200)
axt.legend(loc="upper right")
axp.set_title(rf"profiles, $\Gamma = {AMPLITUDE * OMEGA**2 / G:.3g}$, sampling band shaded")
fig.savefig("vibrated_cell.png", dpi=100)
print("figure = vibrated_cell.png")
