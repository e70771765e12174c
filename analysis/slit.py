"""A slit run (geometry.kind = 'slit'): the liquid's surface excess between its two flat
walls, for the Young route of the contact-angle calibration, and its flow profile with
the walls' slip length.

For planar interfaces normal to z the sum of their tensions is

    S = int (P_N - P_T) dz = h P_N - L_z P_T,

P_T = (P_xx + P_yy)/2 from `pressure_tensor_conservative` (the fluid's kinetic and pair
virial over the box: the walls' fields have no tangential force, so the tangential
pressure has no wall part), integrated over the box, and P_N the normal pressure, uniform
in mechanical equilibrium.  Where the liquid meets its vapour (both film cases) P_N is the
vapour's pressure, about rho_v kT = 2e-5 for the default liquid (docs/liquid.md), so
`surface_excess` takes P_N = 0: S = -L_z P_T.  The normal force on the top wall measures
P_N too (`P_N`, and `surface_excess_measured_P_N` with it), but with a film on the top
wall its noise dominates S (at A_sw = -60, 40,000 steps: S_both = 2.11 +- 0.68 with it,
against an error of about 0.2 without); it is kept as a check that P_N is about 0.  A film on the bottom wall (geometry.film
= 'bottom', the top wall dry) holds gamma_sl + gamma_lv (+ a dry wall's 0); films on both
walls ('both') 2 (gamma_sl + gamma_lv).  With Young's equation
cos theta = (gamma_sv - gamma_sl) / gamma_lv, the dry wall against the vapour giving
gamma_sv = 0 in this measure,

    cos theta = 1 + (S_bottom - S_both) / gamma_lv,

and cos theta >= 1 is complete wetting (theta = 0).  Errors are block-averaged (each
run's S series) and those of the two runs and of gamma_lv combine.

Slip length (a slit filled with liquid driven by fluid.gravity along x: a Poiseuille
flow): a parabola is fitted to the mean v_x(z) more than FLOW_MARGIN from either face, on
each of `FLOW_BLOCKS` blocks of the samples; the slip length b is how far beyond a face
the parabola reaches zero (b = 0: no slip at the face; b < 0: a layer next to the face
does not flow), its error the blocks' scatter.  The viscosity is the same parabola's
curvature: v_x = (rho g / 2 eta) (z - z_0)(z_1 - z), so eta = -rho g / (2 c_2), c_2 its
z^2 coefficient, rho the liquid's mean number density over the fitted bins (particles of
mass 1) and g the body force per particle along x; its error the blocks' scatter.
"""

import math

import numpy as np

from dpdbridge import output, scene as scenes
from dpdbridge.geometry import slit_geometry

from .blocking import block_average

# r_c: the flow profile's parabola is fitted this far from the faces (the first layer is
# structured by the wall); blocks of the samples for its error
FLOW_MARGIN = 1.5
FLOW_BLOCKS = 8


def analyze(path, discard=0):
    """S (and its parts) of a slit run, block-averaged over the samples after its
    run.equilibration and `discard` more steps; the flow profile v_x(z) when it was
    sampled."""
    with output.open_run(path) as h5:
        scene = scenes.of_run(h5, path)
        if scene["geometry"]["kind"] != "slit":
            raise ValueError(f"{path}: not a slit run (geometry.kind = {scene['geometry']['kind']!r})")
        series = {}
        for name in ("pressure_tensor_conservative", "force_top_conservative", "flow_profile_z"):
            series[name] = output.read_observable(h5, name) if output.has_observable(h5, name) else None
    if series["pressure_tensor_conservative"] is None or series["force_top_conservative"] is None:
        raise ValueError(f"{path}: a slit's surface excess needs pressure_tensor_conservative and solid_forces "
                         "in output.observables")
    discard = scene["run"]["equilibration"] + discard
    geo = scene["geometry"]
    Lx, Ly, Lz = scene["box"]["size"]
    st, p = series["pressure_tensor_conservative"]
    st_f, f = series["force_top_conservative"]
    keep = st > discard
    if keep.sum() < 32:
        raise ValueError(f"{path}: fewer than 32 samples after step {discard}")
    if not np.array_equal(st, st_f):
        raise ValueError(f"{path}: the pressure tensor and the wall force are not sampled on the same steps")
    p_t = 0.5 * (p[keep, 0] + p[keep, 1])
    p_n = f[keep, 2] / (Lx * Ly)
    b = block_average(geo["h"] * p_n - Lz * p_t)
    bv = block_average(-Lz * p_t)
    bn = block_average(p_n)
    res = {"kind": "slit", "film": geo["film"], "samples": int(keep.sum()), "h": geo["h"],
           "thickness": geo["thickness"], "A_sw": scene["wetting"]["A_sw"],
           "surface_excess": bv.mean, "surface_excess_err": bv.err, "surface_excess_converged": bv.converged,
           "surface_excess_measured_P_N": b.mean, "surface_excess_measured_P_N_err": b.err,
           "P_N": bn.mean, "P_N_err": bn.err, "P_T": float(p_t.mean())}
    if series["flow_profile_z"] is not None:
        sf, prof = series["flow_profile_z"]
        prof = prof[sf > discard]
        m = prof.mean(axis=0)
        z = (np.arange(m.shape[0]) + 0.5) * Lz / m.shape[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            res["flow_v_x"] = [float(x) if np.isfinite(x) else None for x in m[:, 1] / m[:, 0]]
        res["flow_density"] = [float(x) for x in m[:, 0]]
        res["flow_z"] = [float(x) for x in z]
        if geo["film"] == "fill" and scene["fluid"]["gravity"] is not None:
            g = slit_geometry(scene)
            res.update(slip_length(z, prof, g["z_bottom"], g["z_top"], scene["fluid"]["gravity"][0]))
    return res


def slip_length(z, prof, z_bottom, z_top, g):
    """{slip_length, slip_length_err, v_max, viscosity, viscosity_err, density}: the
    Poiseuille parabola of the mean flow profile (prof [samples, bins, 2]: density and
    x-momentum density per bin) against the faces z_bottom and z_top, driven by the body
    force g per particle along x (see the module docstring)."""
    fit = (z > z_bottom + FLOW_MARGIN) & (z < z_top - FLOW_MARGIN)
    b, vmax, eta, rho = [], [], [], []
    for blk in np.array_split(np.arange(prof.shape[0]), FLOW_BLOCKS):
        m = prof[blk].mean(axis=0)
        v = m[fit, 1] / m[fit, 0]
        c = np.polyfit(z[fit], v, 2)
        lo, hi = np.sort(np.roots(c).real)
        b.append(0.5 * ((z_bottom - lo) + (hi - z_top)))
        vmax.append(np.polyval(c, 0.5 * (z_bottom + z_top)))
        rho.append(float(m[fit, 0].mean()))
        eta.append(-rho[-1] * g / (2.0 * c[0]))
    b, eta = np.array(b), np.array(eta)
    n = math.sqrt(b.size)
    return {"slip_length": float(b.mean()), "slip_length_err": float(b.std(ddof=1) / n),
            "v_max": float(np.mean(vmax)), "viscosity": float(eta.mean()), "viscosity_err": float(eta.std(ddof=1) / n),
            "density": float(np.mean(rho))}


def young_angle(bottom, both, gamma, gamma_err):
    """(theta, theta_err, cos theta, its error) from the surface excesses of a film on the
    bottom wall and films on both walls (`analyze` results, the same wall) and the
    liquid-vapour tension gamma +- gamma_err; theta = 0 (its error from the side of
    cos theta below 1) for complete wetting."""
    d = bottom["surface_excess"] - both["surface_excess"]
    d_err = math.hypot(bottom["surface_excess_err"], both["surface_excess_err"])
    c = 1.0 + d / gamma
    c_err = math.hypot(d_err / gamma, d * gamma_err / gamma ** 2)
    if c >= 1.0:
        lo = min(max(c - c_err, -1.0), 1.0)
        return 0.0, math.degrees(math.acos(lo)), c, c_err
    theta = math.degrees(math.acos(max(c, -1.0)))
    dtheta = math.degrees(c_err / math.sqrt(max(1.0 - c * c, 1e-12)))
    return theta, dtheta, c, c_err


def format_summary(r):
    lines = [f"slit run: film '{r['film']}' (thickness {r['thickness']}), gap h = {r['h']:g}, A_sw = {r['A_sw']}, "
             f"{r['samples']} samples",
             f"  surface excess S = int (P_N - P_T) dz = {r['surface_excess']:.4f} +- {r['surface_excess_err']:.4f} "
             f"(taking P_N = 0, the vapour's; P_T = {r['P_T']:.4g}; measured P_N = {r['P_N']:.3g} +- {r['P_N_err']:.2g})"]
    if not r["surface_excess_converged"]:
        lines.append("  note: the block error of S had not levelled off: run longer")
    if "slip_length" in r:
        lines.append(f"  Poiseuille flow: v_max = {r['v_max']:.4g}; slip length b = {r['slip_length']:.3f} +- "
                     f"{r['slip_length_err']:.3f} r_c beyond the walls' faces; viscosity eta = {r['viscosity']:.4g} +- "
                     f"{r['viscosity_err']:.2g} (liquid density {r['density']:.4g})")
    return "\n".join(lines)
