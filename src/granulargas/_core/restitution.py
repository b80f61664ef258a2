"""Velocity-dependent normal restitution: viscoelastic disks.

For viscoelastic spheres (Brilliantov, Spahn, Hertzsch and Pöschel, PRE 53, 5382 (1996)) the
normal restitution depends on the normal approach speed ``g_n`` only through
``x = delta * g_n**(1/5)``, and (Schwager and Pöschel, PRE 57, 650 (1998))

    eps(x) = 1 - C1 x + C2 x^2 - ...,   C1 = 1.15344, C2 = 0.79826.

That series diverges for x of order one, so ``eps`` is computed from the contact itself. In units
where the deformation ``xi`` and the time are scaled by the elastic (Hertz) scales of the
collision, the overlap ``u`` obeys

    u'' + x u^(1/2) u' + u^(3/2) = 0,   u(0) = 0,  u'(0) = 1,

and ``eps(x) = -u'(t_end)``. Normalisation: with the damping term written as ``(3/2) y u^(1/2)
u'`` (as in the brief of this model) the expansion is ``1 - 1.5 C1 y + 2.25 C2 y^2``, so ``x =
1.5 y``; the form above is the one whose expansion has C1 and C2 themselves (checked in
tests/core/test_restitution.py to the quoted digits).

End of contact: the collision ends when the overlap returns to zero, ``u(t_end) = 0`` (the
disks separate geometrically), not when the contact force ``u^(3/2) + x u^(1/2) u'`` first
vanishes (Schwager and Pöschel, PRE 78, 051304 (2008) discuss the difference). The ``u = 0``
condition is the one whose expansion gives C2 = 0.79826; the force-zero one gives a different
second coefficient (0.8135) and is not used.

Integration: with ``u = w^2`` and the time variable ``tau``, ``dt = w dtau``, the equations

    dw/dtau = v / 2,   dv/dtau = -w^2 (x v + w^2),   dt/dtau = w

have a polynomial right-hand side, so the square-root singularities at the start and the end of
the contact are gone and a Runge-Kutta method keeps its full order. The end is the zero of ``w``
(``dw/dtau = v/2 < 0`` there: a simple root), located by secant iteration on the last step.
Steps are controlled by step doubling (local error per step below ``_TOL``).

Table: ``eps`` is represented on ``[0, XMAX]`` by ``K`` Chebyshev series of degree ``D - 1``, one
per interval of width ``XMAX / K``, fitted at Chebyshev nodes; evaluated by Clenshaw's
recurrence (``D`` multiply-adds). The error against the ODE is about 1e-14 (tested at random
points; ``TABLE_ERROR_BOUND`` = 1e-12 is the bound the tests assert).

Large x: the contact becomes overdamped and ``eps(x) = A / x^5`` exactly in the limit (the
outgoing speed ``eps g_n`` tends to a constant times ``delta^-5``: the slow final creep is
self-similar). Numerically ``eps x^5`` is constant to 1e-12 relative from x = 10 up to x = 2e4
(tests/core/test_restitution.py), ``A = 5.158381704...``. Beyond ``XMAX`` the kernel returns
``A / x^5`` with ``A = eps(XMAX) XMAX^5`` from the ODE (stored after the coefficients), so
``eps`` is in ``[0, 1]`` for every x >= 0, never NaN, and tends to 0 for x -> inf.
"""

import math

import numba as nb
import numpy as np

#: Schwager & Pöschel (1998): the first two coefficients of eps(x) = 1 - C1 x + C2 x^2 - ...
C1 = 1.15344
C2 = 0.79826

#: End of the table; beyond it eps = A / x^5 (module docstring).
XMAX = 12.0
#: Chebyshev intervals over [0, XMAX] and coefficients per interval.
K = 48
D = 14
#: Length of the table array: the coefficients, then A.
TABLE_LEN = K * D + 1
#: Bound on |table - ODE| asserted by the tests (absolute; eps itself is in [0, 1]).
TABLE_ERROR_BOUND = 1e-12

_TOL = 1e-15  # local error target per step of the step-doubling integrator


@nb.njit(cache=True, inline="always")
def _rhs(w, v, x):
    w2 = w * w
    return 0.5 * v, -w2 * (x * v + w2), w


@nb.njit(cache=True, _nrt=False)
def _rk4(w, v, t, x, h):
    a1, b1, c1 = _rhs(w, v, x)
    a2, b2, c2 = _rhs(w + 0.5 * h * a1, v + 0.5 * h * b1, x)
    a3, b3, c3 = _rhs(w + 0.5 * h * a2, v + 0.5 * h * b2, x)
    a4, b4, c4 = _rhs(w + h * a3, v + h * b3, x)
    s = h / 6.0
    return (
        w + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        v + s * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
        t + s * (c1 + 2.0 * c2 + 2.0 * c3 + c4),
    )


@nb.njit(cache=True, _nrt=False)
def _rk4_double(w, v, t, x, h):
    """Two half steps, extrapolated with the full step (fifth order), and the error estimate."""
    w1, v1, t1 = _rk4(w, v, t, x, h)
    wh, vh, th = _rk4(w, v, t, x, 0.5 * h)
    w2, v2, t2 = _rk4(wh, vh, th, x, 0.5 * h)
    ew = (w2 - w1) / 15.0
    ev = (v2 - v1) / 15.0
    return w2 + ew, v2 + ev, t2 + (t2 - t1) / 15.0, max(abs(ew), abs(ev))


@nb.njit(cache=True, _nrt=False)
def contact(x):
    """Solve one viscoelastic contact: (eps, contact duration) for the damping ``x >= 0``.

    ``eps = -u'(t_end)`` at the return of the overlap to zero, and the duration ``t_end`` in the
    elastic time unit (module docstring). Returns (nan, nan) if the step control fails.
    """
    w = 0.0
    v = 1.0
    t = 0.0
    h = 1e-2
    for _ in range(10_000_000):
        wn, vn, tn, err = _rk4_double(w, v, t, x, h)
        if err > _TOL and h > 1e-12:
            h *= max(0.2, 0.9 * (_TOL / err) ** 0.2)
            continue
        if wn <= 0.0 and vn < 0.0:
            # the overlap closed within this step: secant on the step length, from the
            # accepted state (w > 0) to the step that crossed (w <= 0)
            a = 0.0
            fa = w
            b = h
            fb = wn
            vb = vn
            tb = tn
            for _it in range(60):
                if fb == fa:
                    break
                c = b - fb * (b - a) / (fb - fa)
                wc, vc, tcc, _e = _rk4_double(w, v, t, x, c)
                a, fa = b, fb
                b, fb, vb, tb = c, wc, vc, tcc
                if abs(fb) < 1e-17 or abs(b - a) < 1e-18:
                    break
            # the secant's end is at w = 0 to within 1e-17; v is flat to O(w) there
            return -vb, tb
        w, v, t = wn, vn, tn
        if err > 0.0:
            h *= min(4.0, 0.9 * (_TOL / err) ** 0.2)
        else:
            h *= 4.0
    return math.nan, math.nan


@nb.njit(cache=True)
def contact_eps(xs):
    """eps(x) of :func:`contact` for every x of ``xs`` (1D float64 array)."""
    out = np.empty(xs.shape[0])
    for k in range(xs.shape[0]):
        out[k] = contact(xs[k])[0]
    return out


def build_table(xmax: float = XMAX, k: int = K, d: int = D) -> np.ndarray:
    """Chebyshev coefficients of eps on ``k`` equal intervals of ``[0, xmax]``: (k * d + 1,).

    Row ``m`` (``[m * d, (m + 1) * d)``) holds the ``d`` coefficients of the interval
    ``[m h, (m + 1) h]``, ``h = xmax / k``, in the variable ``s = 2 (x - m h) / h - 1``; the last
    element is ``A = eps(xmax) xmax^5``, the large-x amplitude.
    """
    j = np.arange(d)
    nodes = np.cos(np.pi * (j + 0.5) / d)  # Chebyshev points of the first kind
    h = xmax / k
    xs = ((np.arange(k)[:, None] + 0.5 * (nodes[None, :] + 1.0)) * h).ravel()
    vals = contact_eps(xs).reshape(k, d)
    if not np.all(np.isfinite(vals)):
        raise RuntimeError("viscoelastic restitution: contact integration failed")
    # discrete Chebyshev transform at the first-kind nodes
    tmat = np.cos(np.pi * np.outer(j, j + 0.5) / d)  # T_j(node_l)
    coef = vals @ tmat.T * (2.0 / d)
    coef[:, 0] *= 0.5
    amp = contact(float(xmax))[0] * float(xmax) ** 5
    return np.ascontiguousarray(np.append(coef.ravel(), amp))


@nb.njit(cache=True, inline="always")
def eps_table(x, tab, off, xmax, k, d):
    """eps(x) from the table ``tab[off : off + k * d + 1]`` (see :func:`build_table`), x >= 0.

    ``A / x^5`` beyond ``xmax`` (module docstring).
    """
    if x >= xmax:
        x2 = x * x
        return tab[off + k * d] / (x2 * x2 * x)
    y = x * (k / xmax)
    m = int(y)
    if m >= k:  # rounding at x just below xmax
        m = k - 1
    s = 2.0 * (y - m) - 1.0
    base = off + m * d
    # Clenshaw: sum_j c_j T_j(s)
    b1 = 0.0
    b2 = 0.0
    s2 = 2.0 * s
    for jj in range(d - 1, 0, -1):
        b0 = tab[base + jj] + s2 * b1 - b2
        b2 = b1
        b1 = b0
    e = tab[base] + s * b1 - b2
    # the fit can overshoot [0, 1] by its error near x = 0 and x = xmax
    if e > 1.0:
        return 1.0
    if e < 0.0:
        return 0.0
    return e


@nb.njit(cache=True)
def eps_table_many(xs, tab, xmax, k, d):
    """:func:`eps_table` for every x of ``xs`` (tests and the mean-field model's checks)."""
    out = np.empty(xs.shape[0])
    for i in range(xs.shape[0]):
        out[i] = eps_table(xs[i], tab, 0, xmax, k, d)
    return out


__all__ = [
    "C1",
    "C2",
    "TABLE_ERROR_BOUND",
    "TABLE_LEN",
    "XMAX",
    "D",
    "K",
    "build_table",
    "contact",
    "contact_eps",
    "eps_table",
    "eps_table_many",
]
