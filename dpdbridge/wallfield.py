"""Integrals of a compact radial kernel over axis-aligned boxes ("smooth walls").

A smooth wall is a solid box filled with a uniform continuum.  A particle at r feels

.. math::

    I(r) = \\int_{box} f(|R - r| / s) \\, dR,      f(q) = 0 for q >= 1,

with s the kernel's support (any length unit; I is a length^3, its gradient a
length^2).  Two shapes on unit support, f(q) = sum_k c_k q^k:

* ``s2``:   f(q) = (1 - q)^2               (Warren's density kernel, unnormalised)
* ``lucy``: f(q) = (1 + 3q)(1 - q)^3 = 1 - 6q^2 + 8q^3 - 3q^4

Octant integral (unit support)

.. math::

    P(x, y, z) = \\int_0^x \\int_0^y \\int_0^z f(|R|) \\, dX dY dZ

is odd in each argument and constant beyond 1:
P(x, y, z) = sgn x sgn y sgn z P+(min(|x|, 1), min(|y|, 1), min(|z|, 1)), with P+ on
[0, 1]^3 symmetric under permutations.  By inclusion-exclusion over the 8 corners c of
the box, with u = (c - r) / s and sign(c) = prod_d (+1 at hi_d, -1 at lo_d),

.. math::

    I = s^3 \\sum_c sign(c) P(u),      \\nabla_r I = -s^2 \\sum_c sign(c) \\nabla P(u).

An axis along which the box is infinite has its corners at -1 and +1 (saturated).

Evaluating P+ (``octant``).  With Q(t) = P+(1, 1, t) and q = Q / Q(1), split
P+ = S + R, S(x, y, z) = Q(1) q(x) q(y) q(z): S equals P+ wherever two arguments are 1
and vanishes where one is 0, so R vanishes there with its gradient.  By the number of
arguments at 1:

* three: P+ = Q(1) = M / 8, M = int_ball f = 4 pi sum_k c_k / (k + 3) (2 pi / 15 for s2);
* two: P+(1, 1, t) = Q(t) = (pi / 2) T1(t), T1(t) = t G(1) - sum_k c_k t^(k+3) / ((k+2)(k+3)),
  where G(r) = sum_k c_k r^(k+2) / (k+2) is the antiderivative of f(r) r, so that the
  disc at height Z carries 2 pi (G(1) - G(Z)) (closed form, exact);
* one: S + bicubic Hermite interpolant of R(x, 1, z) on [0, 1]^2;
* none: S + tricubic Hermite interpolant of R on [0, 1]^3.

The tables hold at each node R and its derivatives R_x, R_y, R_z, R_xy, R_xz, R_yz,
R_xyz, from the exact quadrature below; the gradient returned is the analytic gradient
of the interpolated value, so a force derived from it is conservative.  The bicubic
table is the y = 1 face of the tricubic one, and R's node data are exactly zero on the
edges where the closed forms take over, so value and gradient are continuous (to
rounding) across every plane where an argument saturates; P+ = 0 where an argument is
0, so they are continuous across the planes where one changes sign.  On a uniform grid
of GRID cells per axis the interpolant is within 2.5e-9 (s2) and 1.0e-9 (lucy) of P+,
its gradient within 4e-7 and 6e-8.

Exact quadrature (table nodes only).  With polar coordinates (rho, psi) in the (Y, Z)
rectangle [0, y] x [0, z] and rho_max(psi) the distance to its far edge,

.. math::

    P_x = \\int_0^{\\pi/2} D(x, \\rho_{max}) d\\psi,
        D(x, \\rho) = G(\\min(\\sqrt{x^2 + \\rho^2}, 1)) - G(x),

    P = \\int_0^{\\pi/2} T(x, \\rho_{max}) d\\psi,
        T(x, \\rho) = \\int_0^x D(X, \\rho) dX
                   = \\sum_k \\frac{c_k}{k+2} J_{k+2}(u, \\rho) + (x - u) G(1)
                     - \\sum_k \\frac{c_k x^{k+3}}{(k+2)(k+3)},

u = min(x, sqrt(1 - rho^2)) (0 for rho >= 1), J_m(u, rho) = int_0^u (X^2 + rho^2)^(m/2) dX
in closed form (recurrence below).  P_xy = sum_k c_k J_k(min(z, sqrt(1 - x^2 - y^2)),
sqrt(x^2 + y^2)) and P_xyz = f(|(x, y, z)|).  The psi integral is split at the
rectangle's corner and where rho_max crosses sqrt(1 - x^2) and 1, so each piece is
analytic up to its ends, and done by Gauss-Legendre on intervals graded towards
rho_max = infinity (see ``_graded``): about 1e-15 absolute.
"""

import math

import numpy as np
from numba import njit

SHAPES = {"s2": 0, "lucy": 1}

# f(q) = sum_k c_k q^k, k = 0..4.
_COEFFS = (np.array([1.0, -2.0, 1.0, 0.0, 0.0]),
           np.array([1.0, 0.0, -6.0, 8.0, -3.0]))

# Cells per axis of both tables (7.5 MB for the tricubic one): the interpolant is within
# 2.5e-9 of P+ (1e-8 needs about 40; the error goes as GRID^-4, the gradient's as GRID^-3).
GRID = 48

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X = 0.5 * (_GL_X + 1.0)  # on [0, 1]
_GL_W = 0.5 * _GL_W

_HALF_PI = 0.5 * math.pi


# ---------------------------------------------------------------- exact quadrature

@njit(cache=True)
def _g(c, r):
    """G(r) = sum_k c_k r^(k+2) / (k+2), an antiderivative of f(r) r."""
    return r * r * (c[0] / 2 + r * (c[1] / 3 + r * (c[2] / 4 + r * (c[3] / 5 + r * c[4] / 6))))


@njit(cache=True)
def _t1(c, x):
    """T1(x) = int_0^x (G(1) - G(X)) dX: T(x, rho) for rho >= 1."""
    x3 = x * x * x
    return x * _g(c, 1.0) - x3 * (c[0] / 6 + x * (c[1] / 12 + x * (c[2] / 20 + x * (c[3] / 30
                                                                               + x * c[4] / 42))))


@njit(cache=True)
def _f(c, q):
    """The kernel f(q), zero for q >= 1."""
    if q >= 1.0:
        return 0.0
    return c[0] + q * (c[1] + q * (c[2] + q * (c[3] + q * c[4])))


@njit(cache=True)
def _jseq(u, rho):
    """J_m(u, rho) = int_0^u (X^2 + rho^2)^(m/2) dX for m = 0..6.

    d/dX [X (X^2 + rho^2)^(m/2)] = (m + 1)(X^2 + rho^2)^(m/2) - m rho^2 (X^2 + rho^2)^(m/2 - 1)
    gives J_m = (u (u^2 + rho^2)^(m/2) + m rho^2 J_(m-2)) / (m + 1), from J_0 = u and
    J_(-1) = asinh(u / rho); every term is positive, so the recurrence is stable.
    """
    r2 = rho * rho
    s2 = u * u + r2
    s = math.sqrt(s2)
    lg = r2 * math.asinh(u / rho) if rho > 0.0 else 0.0  # rho^2 J_(-1) -> 0 as rho -> 0
    j0 = u
    j1 = 0.5 * (u * s + lg)
    j2 = (u * s2 + 2 * r2 * j0) / 3
    j3 = (u * s2 * s + 3 * r2 * j1) / 4
    j4 = (u * s2 * s2 + 4 * r2 * j2) / 5
    j5 = (u * s2 * s2 * s + 5 * r2 * j3) / 6
    j6 = (u * s2 * s2 * s2 + 6 * r2 * j4) / 7
    return j0, j1, j2, j3, j4, j5, j6


@njit(cache=True)
def _integrand(c, kind, x, rho):
    """T(x, rho) (kind 0, for P) or D(x, rho) (kind 1, for P_x); see the module docstring."""
    if kind == 1:
        return _g(c, min(math.sqrt(x * x + rho * rho), 1.0)) - _g(c, x)
    u = min(x, math.sqrt(1.0 - rho * rho)) if rho < 1.0 else 0.0
    j = _jseq(u, rho)
    return (c[0] / 2 * j[2] + c[1] / 3 * j[3] + c[2] / 4 * j[4] + c[3] / 5 * j[5]
            + c[4] / 6 * j[6] - u * _g(c, 1.0) + _t1(c, x))


@njit(cache=True)
def _graded(c, kind, x, a, lo, hi, root):
    """int_lo^hi g(x, a / sin theta) d theta for 0 < lo <= hi <= pi/2, g = _integrand.

    g is analytic on [lo, hi] but rho = a / sin theta has a pole at theta = 0, and g's
    other singularities lie on the imaginary axis (sqrt(x^2 + rho^2) = 0) or at
    theta = +-asin(a) (rho = 1).  On intervals [t, 3t] every singularity within
    |theta| <= t is at least two half-lengths away, so Gauss-Legendre converges like
    3.7^(-2n): 16 points give ~1e-17 relative each, and an interval reaching down to
    theta ~ a needs only log_3(pi / 2a) of them.  root > 0 marks a square-root branch
    point of g at theta = root <= lo (u = sqrt(1 - rho^2) at rho = 1); the first interval
    is then integrated in tau = sqrt(theta - root), in which g is analytic.
    """
    total = 0.0
    first = True
    while lo < hi:
        top = min(hi, 3.0 * lo)
        if first and root > 0.0:
            t0 = math.sqrt(lo - root)
            dt = math.sqrt(top - root) - t0
            for q in range(_GL_X.size):
                tau = t0 + dt * _GL_X[q]
                rho = a / math.sin(root + tau * tau)
                total += _GL_W[q] * dt * 2.0 * tau * _integrand(c, kind, x, rho)
        else:
            for q in range(_GL_X.size):
                rho = a / math.sin(lo + (top - lo) * _GL_X[q])
                total += _GL_W[q] * (top - lo) * _integrand(c, kind, x, rho)
        lo = top
        first = False
    return total


@njit(cache=True)
def _edge(c, kind, x, a, b):
    """int_0^atan(b/a) g(x, a / cos psi) d psi, g = _integrand: the part of the polar
    integral over the rectangle [0, a] x [0, b] whose rays leave through the edge Y = a.

    In theta = pi/2 - psi the range is [atan(a/b), pi/2], rho = a / sin theta, split where
    rho = sqrt(1 - x^2) (u switches from x to sqrt(1 - rho^2); D becomes constant) and
    rho = 1 (T becomes constant, T1(x)).
    """
    if a <= 0.0 or b <= 0.0:
        return 0.0
    te = math.atan2(a, b)
    gsat = _t1(c, x) if kind == 0 else _g(c, 1.0) - _g(c, x)
    if a >= 1.0:
        return gsat * (_HALF_PI - te)
    r1 = math.sqrt(1.0 - x * x)
    t1 = max(math.asin(a / r1) if a < r1 else _HALF_PI, te)
    total = _graded(c, kind, x, a, t1, _HALF_PI, 0.0)
    if kind == 1:
        return total + gsat * (t1 - te)
    t2 = max(math.asin(a), te)
    total += _graded(c, kind, x, a, t2, t1, math.asin(a))
    return total + gsat * (t2 - te)


@njit(cache=True)
def _mixed(c, x, y, z):
    """P_xy(x, y, z) = int_0^z f(sqrt(x^2 + y^2 + Z^2)) dZ, in closed form."""
    a2 = x * x + y * y
    if a2 >= 1.0:
        return 0.0
    j = _jseq(min(z, math.sqrt(1.0 - a2)), math.sqrt(a2))
    return c[0] * j[0] + c[1] * j[1] + c[2] * j[2] + c[3] * j[3] + c[4] * j[4]


@njit(cache=True)
def _exact(c, x, y, z):
    """(P+, P+_x, P+_y, P+_z) at (x, y, z) in [0, 1]^3 by quadrature (~1e-15)."""
    return (_edge(c, 0, x, y, z) + _edge(c, 0, x, z, y),
            _edge(c, 1, x, y, z) + _edge(c, 1, x, z, y),
            _edge(c, 1, y, x, z) + _edge(c, 1, y, z, x),
            _edge(c, 1, z, x, y) + _edge(c, 1, z, y, x))


# ---------------------------------------------------------------- evaluation

# The evaluators only read arrays their caller holds.  With NRT on, numba wraps their
# branches in atomic incref/decref pairs of the table arrays that its refcount pruning
# does not remove, ~40 ns a call: more than a closed-form octant costs.
_EVAL = {"cache": True, "_nrt": False}


@njit(**_EVAL)
def _q(par, t):
    """q(t) and q'(t) (degree-7 polynomials, coefficients in par[0:8] and par[8:16])."""
    if t == 1.0:
        return 1.0, 0.0  # saturated: skip the polynomials
    v = par[7]
    d = par[15]
    for m in range(6, -1, -1):
        v = v * t + par[m]
        d = d * t + par[8 + m]
    return v, d


@njit(**_EVAL)
def _cell(u, n):
    """Cell index and local coordinate of u in [0, 1) on n cells."""
    v = u * n
    i = min(int(v), n - 1)
    return i, v - i


@njit(**_EVAL)
def _hermite(t):
    """Cubic Hermite basis on [0, 1], ordered (value at 0, slope at 0, value at 1, slope
    at 1), then the same four differentiated in t."""
    s = 1.0 - t
    return (s * s * (1.0 + 2.0 * t), t * s * s, t * t * (3.0 - 2.0 * t), t * t * (t - 1.0),
            -6.0 * t * s, s * (1.0 - 3.0 * t), 6.0 * t * s, t * (3.0 * t - 2.0))


@njit(**_EVAL)
def _vcol(bi, i, k, m, w0, w1, w2, w3):
    """Column i of bi contracted over v with weights w, at u-order m."""
    return bi[i, k, m] * w0 + bi[i, k, m + 2] * w1 + bi[i, k + 1, m] * w2 + bi[i, k + 1, m + 2] * w3


@njit(**_EVAL)
def _bicubic(bi, u, v):
    """Bicubic Hermite interpolant of R(u, 1, v) and its two partial derivatives."""
    n = bi.shape[0] - 1
    i, tu = _cell(u, n)
    k, tv = _cell(v, n)
    wu = _hermite(tu)
    wv = _hermite(tv)
    c0 = _vcol(bi, i, k, 0, wv[0], wv[1], wv[2], wv[3])
    c1 = _vcol(bi, i, k, 1, wv[0], wv[1], wv[2], wv[3])
    c2 = _vcol(bi, i + 1, k, 0, wv[0], wv[1], wv[2], wv[3])
    c3 = _vcol(bi, i + 1, k, 1, wv[0], wv[1], wv[2], wv[3])
    d0 = _vcol(bi, i, k, 0, wv[4], wv[5], wv[6], wv[7])
    d1 = _vcol(bi, i, k, 1, wv[4], wv[5], wv[6], wv[7])
    d2 = _vcol(bi, i + 1, k, 0, wv[4], wv[5], wv[6], wv[7])
    d3 = _vcol(bi, i + 1, k, 1, wv[4], wv[5], wv[6], wv[7])
    return (c0 * wu[0] + c1 * wu[1] + c2 * wu[2] + c3 * wu[3],
            (c0 * wu[4] + c1 * wu[5] + c2 * wu[6] + c3 * wu[7]) * n,
            (d0 * wu[0] + d1 * wu[1] + d2 * wu[2] + d3 * wu[3]) * n)


@njit(**_EVAL)
def _zcol(tri, i, j, k, m, w0, w1, w2, w3):
    """Column (i, j) of tri contracted over z with weights w, at x/y derivative mask m."""
    return (tri[i, j, k, m] * w0 + tri[i, j, k, m + 4] * w1 + tri[i, j, k + 1, m] * w2
            + tri[i, j, k + 1, m + 4] * w3)


@njit(**_EVAL)
def _yz(tri, i, j, k, ax, wy, wz):
    """tri at x-node i and x-order ax contracted over y and z: value, d/dy, d/dz (in t)."""
    c0 = _zcol(tri, i, j, k, ax, wz[0], wz[1], wz[2], wz[3])
    c1 = _zcol(tri, i, j, k, ax + 2, wz[0], wz[1], wz[2], wz[3])
    c2 = _zcol(tri, i, j + 1, k, ax, wz[0], wz[1], wz[2], wz[3])
    c3 = _zcol(tri, i, j + 1, k, ax + 2, wz[0], wz[1], wz[2], wz[3])
    d0 = _zcol(tri, i, j, k, ax, wz[4], wz[5], wz[6], wz[7])
    d1 = _zcol(tri, i, j, k, ax + 2, wz[4], wz[5], wz[6], wz[7])
    d2 = _zcol(tri, i, j + 1, k, ax, wz[4], wz[5], wz[6], wz[7])
    d3 = _zcol(tri, i, j + 1, k, ax + 2, wz[4], wz[5], wz[6], wz[7])
    return (c0 * wy[0] + c1 * wy[1] + c2 * wy[2] + c3 * wy[3],
            c0 * wy[4] + c1 * wy[5] + c2 * wy[6] + c3 * wy[7],
            d0 * wy[0] + d1 * wy[1] + d2 * wy[2] + d3 * wy[3])


@njit(**_EVAL)
def _tricubic(tri, x, y, z):
    """Tricubic Hermite interpolant of R and its gradient."""
    n = tri.shape[0] - 1
    i, tx = _cell(x, n)
    j, ty = _cell(y, n)
    k, tz = _cell(z, n)
    wx = _hermite(tx)
    wy = _hermite(ty)
    wz = _hermite(tz)
    s0, sy0, sz0 = _yz(tri, i, j, k, 0, wy, wz)
    s1, sy1, sz1 = _yz(tri, i, j, k, 1, wy, wz)
    s2, sy2, sz2 = _yz(tri, i + 1, j, k, 0, wy, wz)
    s3, sy3, sz3 = _yz(tri, i + 1, j, k, 1, wy, wz)
    return (s0 * wx[0] + s1 * wx[1] + s2 * wx[2] + s3 * wx[3],
            (s0 * wx[4] + s1 * wx[5] + s2 * wx[6] + s3 * wx[7]) * n,
            (sy0 * wx[0] + sy1 * wx[1] + sy2 * wx[2] + sy3 * wx[3]) * n,
            (sz0 * wx[0] + sz1 * wx[1] + sz2 * wx[2] + sz3 * wx[3]) * n)


@njit(**_EVAL)
def octant(tab, x, y, z):
    """(P, dP/dx, dP/dy, dP/dz) of the octant integral of f(|R|) on unit support,
    P(x, y, z) = int_0^x int_0^y int_0^z f, for any real x, y, z; ``tab`` from ``tables``.

    P = sx sy sz P+(|x|, |y|, |z|) clamped to 1, so dP/dx = sy sz P+_x (even in x), and
    P+ = Q(1) q(x) q(y) q(z) + R with R interpolated, zero where two arguments are 1.
    """
    par, bi, tri = tab
    sx = 1.0 if x >= 0.0 else -1.0
    sy = 1.0 if y >= 0.0 else -1.0
    sz = 1.0 if z >= 0.0 else -1.0
    ax = min(abs(x), 1.0)
    ay = min(abs(y), 1.0)
    az = min(abs(z), 1.0)
    if (ax == 0.0) + (ay == 0.0) + (az == 0.0) >= 2:
        return 0.0, 0.0, 0.0, 0.0  # the box has no volume and no face
    nsat = (ax == 1.0) + (ay == 1.0) + (az == 1.0)
    if nsat == 3:
        return sx * sy * sz * par[16], 0.0, 0.0, 0.0
    qx, dqx = _q(par, ax)
    qy, dqy = _q(par, ay)
    qz, dqz = _q(par, az)
    r = 0.0
    rx = 0.0
    ry = 0.0
    rz = 0.0
    if nsat == 0:
        r, rx, ry, rz = _tricubic(tri, ax, ay, az)
    elif nsat == 1:
        if ax == 1.0:
            r, ry, rz = _bicubic(bi, ay, az)
        elif ay == 1.0:
            r, rx, rz = _bicubic(bi, ax, az)
        else:
            r, rx, ry = _bicubic(bi, ax, ay)
    full = par[16]
    return (sx * sy * sz * (full * qx * qy * qz + r),
            sy * sz * (full * dqx * qy * qz + rx),
            sx * sz * (full * qx * dqy * qz + ry),
            sx * sy * (full * qx * qy * dqz + rz))


@njit(**_EVAL)
def _axis(p, lo, hi, spans, inv_s):
    """The corners of the box along one axis, relative to the particle in units of s:
    (n, u0, w0, u1, w1) for n corners at u with inclusion-exclusion weights w; n = 0 when
    the particle is beyond s from the slab [lo, hi), and one corner at 1 of weight 2 when
    the kernel's support lies within it (P(1) - P(-1) = 2 P(1))."""
    if spans:
        return 1, 1.0, 2.0, 0.0, 0.0
    a = (lo - p) * inv_s
    b = (hi - p) * inv_s
    if a >= 1.0 or b <= -1.0:
        return 0, 0.0, 0.0, 0.0, 0.0
    if a <= -1.0 and b >= 1.0:
        return 1, 1.0, 2.0, 0.0, 0.0
    return 2, b, 1.0, a, -1.0


@njit(**_EVAL)
def box_integral(tab, px, py, pz, lo, hi, spans, s):
    """(I, dI/dpx, dI/dpy, dI/dpz) for I = int_[lo, hi) f(|R - r| / s) dR, r = (px, py, pz).

    lo, hi: float64 [3] corners of the box; spans: bool [3], the box is infinite along
    that axis (lo, hi ignored there); s: the kernel's support.  The caller passes r in
    the periodic image nearest the box.  I is in length^3, the gradient in length^2:
    I = s^3 sum_c sign(c) P((c - r) / s), grad I = -s^2 sum_c sign(c) grad P((c - r) / s).
    """
    par, bi, tri = tab
    return box_integral_xyz(par, bi, tri, px, py, pz, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2],
                            spans[0], spans[1], spans[2], s)


@njit(**_EVAL)
def box_integral_xyz(par, bi, tri, px, py, pz, lo0, lo1, lo2, hi0, hi1, hi2, sp0, sp1, sp2, s):
    """`box_integral` for a caller's loop over particles: the tables (par, bi, tri) as
    three arrays and the box's corners and spans as scalars.  A tuple of arrays or an
    array view passed in a parallel loop compiled with NRT costs reference counting at
    every call (measured: 130 ns a call against 55 for a face point)."""
    tab = (par, bi, tri)
    inv_s = 1.0 / s
    nx, ux0, wx0, ux1, wx1 = _axis(px, lo0, hi0, sp0, inv_s)
    if nx == 0:
        return 0.0, 0.0, 0.0, 0.0
    ny, uy0, wy0, uy1, wy1 = _axis(py, lo1, hi1, sp1, inv_s)
    if ny == 0:
        return 0.0, 0.0, 0.0, 0.0
    nz, uz0, wz0, uz1, wz1 = _axis(pz, lo2, hi2, sp2, inv_s)
    if nz == 0:
        return 0.0, 0.0, 0.0, 0.0
    val = 0.0
    gx = 0.0
    gy = 0.0
    gz = 0.0
    for ix in range(nx):
        ux = ux0 if ix == 0 else ux1
        wx = wx0 if ix == 0 else wx1
        for iy in range(ny):
            uy = uy0 if iy == 0 else uy1
            wxy = wx * (wy0 if iy == 0 else wy1)
            for iz in range(nz):
                w = wxy * (wz0 if iz == 0 else wz1)
                p, dx, dy, dz = octant(tab, ux, uy, uz0 if iz == 0 else uz1)
                val += w * p
                gx += w * dx
                gy += w * dy
                gz += w * dz
    s2 = s * s
    return val * s2 * s, -gx * s2, -gy * s2, -gz * s2


# ---------------------------------------------------------------- tables

# Permutations of the axes: node (i0, i1, i2) of P+ is also node (i_p0, i_p1, i_p2).
_PERMS = np.array([[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]])


@njit(cache=True)
def _build(c, par, n):
    """Tricubic node data tri[i, j, k, m] of the remainder R = P+ - S at (i, j, k) / n:
    its derivative along the axes in the bit mask m (bit 0 x, bit 1 y, bit 2 z), times
    h^(number of axes), h = 1/n.  Computed at i <= j <= k and copied to the permuted
    nodes (P+ and S are symmetric)."""
    h = 1.0 / n
    full = par[16]  # Q(1)
    tri = np.empty((n + 1, n + 1, n + 1, 8))
    d = np.empty(8)
    node = np.empty(3, np.int64)
    for i in range(n + 1):
        for j in range(i, n + 1):
            for k in range(j, n + 1):
                x, y, z = i / n, j / n, k / n  # exactly 1 at the last node
                qx, dqx = _q(par, x)
                qy, dqy = _q(par, y)
                qz, dqz = _q(par, z)
                p, px, py, pz = _exact(c, x, y, z)
                d[0] = p - full * qx * qy * qz
                d[1] = h * (px - full * dqx * qy * qz)
                d[2] = h * (py - full * qx * dqy * qz)
                d[4] = h * (pz - full * qx * qy * dqz)
                d[3] = h * h * (_mixed(c, x, y, z) - full * dqx * dqy * qz)
                d[5] = h * h * (_mixed(c, x, z, y) - full * dqx * qy * dqz)
                d[6] = h * h * (_mixed(c, y, z, x) - full * qx * dqy * dqz)
                d[7] = h * h * h * (_f(c, math.sqrt(x * x + y * y + z * z)) - full * dqx * dqy * dqz)
                node[0], node[1], node[2] = i, j, k
                for q in range(6):
                    perm = _PERMS[q]
                    for m in range(8):
                        src = 0
                        for ax in range(3):
                            if (m >> ax) & 1:
                                src |= 1 << perm[ax]
                        tri[node[perm[0]], node[perm[1]], node[perm[2]], m] = d[src]
    return tri


_TABLES = {}


def tables(shape_name):
    """(par, bi, tri) for the kernel shape ``shape_name`` (a key of SHAPES), built on first
    use (~0.1 s) and kept for the process.

    par [17]: coefficients of q(t) = Q(t) / Q(1) (8, ascending powers), of q'(t) (8), and
    Q(1) = P+(1, 1, 1) = M / 8, where Q(t) = P+(1, 1, t) = (pi/2) T1(t).
    tri [n+1, n+1, n+1, 8]: node data of R = P+ - S on [0, 1]^3 (see _build), where
    S(x, y, z) = Q(1) q(x) q(y) q(z) equals P+ wherever two arguments are 1 and vanishes
    where one is 0.  R and its gradient vanish on those edges, so the interpolant meets
    the closed forms there exactly, with its gradient.
    bi [n+1, n+1, 4]: node data of R(x, 1, z) (value, h R_x, h R_z, h^2 R_xz), the y = 1
    face of tri.
    """
    if shape_name not in _TABLES:
        c = _COEFFS[SHAPES[shape_name]]
        k2 = np.arange(2, 7)
        t1 = np.zeros(8)  # T1(t) = t G(1) - sum_k c_k t^(k+3) / ((k+2)(k+3))
        t1[1] = np.sum(c / k2)
        t1[3:] = -c / (k2 * (k2 + 1))
        full = 0.5 * np.pi * np.sum(c / (k2 + 1))  # M / 8 = (pi/2) T1(1)
        q = 0.5 * np.pi * t1 / full
        dq = np.zeros(8)
        dq[:7] = q[1:] * np.arange(1, 8)
        par = np.concatenate([q, dq, [full]])
        tri = _build(c, par, GRID)
        bi = np.ascontiguousarray(tri[:, GRID, :, :][:, :, [0, 1, 4, 5]])
        _TABLES[shape_name] = (par, bi, tri)
    return _TABLES[shape_name]
