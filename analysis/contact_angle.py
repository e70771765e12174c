"""Contact angle of a quasi-2-D (cylindrical) droplet from its density field.

The droplet lies on a flat wall at z = z_wall and is periodic along y, so its y-averaged
number density rho(x, z) is what is measured.  The liquid-vapour interface is the
iso-density contour at `level` (half the liquid density by default); a circle is fitted
to the contour points higher than `exclude` above the wall (the first layers next to the
wall are structured and are left out), and the contact angle follows from where that
circle meets the wall plane:

    cos(theta) = (z_wall - z_c) / R

with (x_c, z_c) the centre and R the radius; theta < 90 deg when the centre lies below
the wall.  Lengths in r_c, angles in degrees.
"""

from dataclasses import dataclass

import contourpy
import numpy as np
from scipy.optimize import least_squares


@dataclass(frozen=True)
class CapFit:
    contact_angle: float   # degrees, measured through the liquid
    base_width: float      # chord of the circle at the wall plane
    height: float          # apex height above the wall
    x_c: float
    z_c: float
    radius: float
    points: int            # contour points used in the fit


def interface_points(x, z, rho, level):
    """Points of the iso-density contour rho = level; x [nx], z [nz] bin centres, rho [nx, nz]."""
    gen = contourpy.contour_generator(x, z, np.asarray(rho, dtype=float).T)
    lines = gen.lines(level)
    if not lines:
        return np.empty((0, 2))
    return np.concatenate(lines)


def fit_circle(points):
    """Least-squares circle through points [n, 2]: algebraic (Kasa) start, geometric refinement."""
    px, pz = points[:, 0], points[:, 1]
    M = np.column_stack([px, pz, np.ones_like(px)])
    b = -(px ** 2 + pz ** 2)
    D, E, F = np.linalg.lstsq(M, b, rcond=None)[0]
    xc, zc = -D / 2, -E / 2
    r = np.sqrt(max(xc ** 2 + zc ** 2 - F, 1e-12))
    res = least_squares(lambda p: np.hypot(px - p[0], pz - p[1]) - p[2], x0=[xc, zc, r])
    return res.x


def fit_cap(x, z, rho, z_wall, level, exclude=1.0):
    """Fit the droplet cap of one density field; see the module docstring."""
    pts = interface_points(x, z, rho, level)
    pts = pts[pts[:, 1] > z_wall + exclude]
    if pts.shape[0] < 5:
        raise ValueError(f"only {pts.shape[0]} interface points above z_wall + {exclude:g}: no droplet to fit "
                         "(a flat cap must rise well above the excluded layers)")
    xc, zc, R = fit_circle(pts)
    if (z_wall - zc) / R <= -1.0:
        raise ValueError("the fitted circle does not reach the wall: the droplet has lifted off it")
    c = np.clip((z_wall - zc) / R, -1.0, 1.0)
    theta = np.degrees(np.arccos(c))
    half = np.sqrt(max(R ** 2 - (z_wall - zc) ** 2, 0.0))
    return CapFit(float(theta), float(2 * half), float(zc + R - z_wall), float(xc), float(zc), float(R),
                  int(pts.shape[0]))
