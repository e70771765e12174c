"""`dpdbridge.analysis.slit` on synthetic slit runs with known answers.

`write_slit_run` builds a file in the engine's layout (/h5md, /parameters/scene, the time
series under /series) for a shipped slit scene: a Poiseuille flow profile of known
viscosity, body force and slip length (inputs/poiseuille.toml), and the pressure tensor
and top-wall force of films of known surface excess (inputs/slit.toml); with noise, and
with a transient before run.equilibration that the analysis must leave out.
"""

import math

import h5py
import numpy as np

import dpdbridge
import pytest

from dpdbridge import INPUTS, output, scene as scenes
from dpdbridge.analysis import slit
from dpdbridge.commands import cli
from dpdbridge.geometry import slit_geometry

from test_bridge_analysis import ar1, ar1_standard_error

ETA, SLIP = 5.0, 0.4             # the synthetic liquid's viscosity and the walls' slip length (r_c)


def _write(path, scene_text, series):
    with h5py.File(path, "w", libver="latest") as f:
        f.create_group("h5md").attrs["version"] = [1, 1]
        f.create_group("parameters").attrs["scene"] = scene_text
        for name, (steps, value) in series.items():
            g = f.create_group(f"{output.SERIES}/{name}")
            g["step"] = steps
            g["time"] = 0.01 * steps
            g["value"] = value


def poiseuille(scene, z, eta=ETA, slip=SLIP):
    """v_x(z) of a body-force-driven flow between the slit's faces with slip length
    `slip` at both: (rho g / 2 eta) (z - z_b + b)(z_t + b - z), zero outside the gap."""
    g = slit_geometry(scene)
    zb, zt = g["z_bottom"], g["z_top"]
    f = scene["geometry"]["density"] * scene["fluid"]["gravity"][0]
    v = f / (2 * eta) * (z - zb + slip) * (zt + slip - z)
    return np.where((z > zb) & (z < zt), v, 0.0)


def flow_profile(scene, steps, sigma, rng):
    """flow_profile_z samples [n, bins, 2] (density, x-momentum density): the liquid at
    its density in the gap with a layered first r_c at each face that sticks (v = 0:
    what the fit's margin must leave out), the Poiseuille profile elsewhere, the flow at
    a third of it before run.equilibration; white noise of `sigma` on both columns."""
    Lz = scene["box"]["size"][2]
    nb = int(round(Lz / scene["output"]["profile_bin"]))
    z = (np.arange(nb) + 0.5) * Lz / nb
    g = slit_geometry(scene)
    rho = np.where((z > g["z_bottom"]) & (z < g["z_top"]), scene["geometry"]["density"], 0.0)
    layer = (np.minimum(z - g["z_bottom"], g["z_top"] - z) < 1.0) & (rho > 0)
    rho = np.where(layer, 1.6 * rho, rho)
    v = np.where(layer, 0.0, poiseuille(scene, z))
    ramp = np.where(steps > scene["run"]["equilibration"], 1.0, 1.0 / 3.0)
    out = np.empty((steps.size, nb, 2))
    out[:, :, 0] = rho
    out[:, :, 1] = ramp[:, None] * rho * v
    if sigma:
        out += rng.normal(0.0, sigma, out.shape) * (rho > 0)[:, None]
    return z, out


def _scene_text(name, *sets):
    text = (INPUTS / name).read_text()
    return text, scenes.parse(text, overrides=list(sets))


def _steps(scene):
    return np.arange(scene["output"]["every"], scene["run"]["steps"] + 1, scene["output"]["every"])


def test_the_slip_length_and_the_flow_of_an_exact_poiseuille_profile_are_recovered_exactly():
    text, scene = _scene_text("poiseuille.toml")
    steps = _steps(scene)
    z, prof = flow_profile(scene, steps, 0.0, None)
    g = slit_geometry(scene)
    keep = steps > scene["run"]["equilibration"]
    gx = scene["fluid"]["gravity"][0]
    r = slit.slip_length(z, prof[keep], g["z_bottom"], g["z_top"], gx)
    assert r["slip_length"] == pytest.approx(SLIP, abs=1e-9)
    f = scene["geometry"]["density"] * gx
    assert r["v_max"] == pytest.approx(f / (2 * ETA) * (0.5 * g["h"] + SLIP) ** 2, rel=1e-9)
    # the parabola's curvature is the viscosity, whatever the slip
    assert r["viscosity"] == pytest.approx(ETA, rel=1e-9) and r["density"] == pytest.approx(f / gx, rel=1e-12)
    # a wall the liquid sticks to beyond its face (b < 0) is measured as such
    prof_stuck = prof.copy()
    prof_stuck[:, :, 1] = prof[:, :, 0] * poiseuille(scene, z, slip=-0.5)
    stuck = slit.slip_length(z, prof_stuck[keep], g["z_bottom"], g["z_top"], gx)
    assert stuck["slip_length"] == pytest.approx(-0.5, abs=1e-9) and stuck["viscosity"] == pytest.approx(ETA, rel=1e-9)


def test_a_slit_run_gives_back_the_slip_length_and_viscosity_within_its_noise(tmp_path):
    """poiseuille.toml's layout (h = 12, body force 0.01, bins of 0.25, 2,000 samples after
    the equilibration) with a momentum noise of 0.5 per bin and sample (about a real
    run's thermal noise): b and, from v_max = rho g (h/2 + b)^2 / (2 eta), eta come back
    within 4 of their standard errors, which are small (b to 0.1 r_c)."""
    text, scene = _scene_text("poiseuille.toml")
    steps = _steps(scene)
    z, prof = flow_profile(scene, steps, 0.5, np.random.default_rng(1))
    path = tmp_path / "poiseuille.h5"
    n = steps.size
    _write(path, text, {"flow_profile_z": (steps, prof),
                        "pressure_tensor_conservative": (steps, np.random.default_rng(2).normal(0, 1, (n, 6))),
                        "force_top_conservative": (steps, np.random.default_rng(3).normal(0, 1, (n, 3)))})
    r = slit.analyze(path)
    g = slit_geometry(scene)
    assert r["film"] == "fill" and r["samples"] == 2000 and r["h"] == g["h"]
    assert abs(r["slip_length"] - SLIP) < 4 * r["slip_length_err"], (r["slip_length"], r["slip_length_err"])
    assert 0 < r["slip_length_err"] < 0.1
    f = scene["geometry"]["density"] * scene["fluid"]["gravity"][0]
    eta = f * (0.5 * g["h"] + r["slip_length"]) ** 2 / (2 * r["v_max"])
    eta_err = 2 * eta * r["slip_length_err"] / (0.5 * g["h"] + r["slip_length"])
    assert abs(eta - ETA) < 4 * eta_err + 0.01 * ETA, (eta, eta_err)
    # and from the parabola's curvature, with its own block error
    assert abs(r["viscosity"] - ETA) < 4 * r["viscosity_err"] and 0 < r["viscosity_err"] < 0.05 * ETA
    res = dpdbridge.load(path)                   # and the Python API's result has them
    assert res.viscosity == r["viscosity"] and res.viscosity_err == r["viscosity_err"]
    # the profile it reports: v_x = momentum / density in the gap, None where no liquid is
    v = np.array([np.nan if x is None else x for x in r["flow_v_x"]])
    inner = (z > g["z_bottom"] + 1.0) & (z < g["z_top"] - 1.0)
    assert np.all(np.isnan(v[(z < g["z_bottom"]) | (z > g["z_top"])]))
    assert np.abs(v[inner] - poiseuille(scene, z)[inner]).max() < 5 * 0.5 / 6.05 / math.sqrt(2000)
    # dpdbridge analyze shows it
    assert cli.main(["analyze", str(path)]) == 0


def test_the_slip_length_error_is_the_scatter_of_its_estimate():
    """Over 24 noisy realisations of one flow, the block error of b is, on average, the
    standard deviation of b between realisations (within a factor 1.5)."""
    _, scene = _scene_text("poiseuille.toml", "run.steps=20000", "run.equilibration=0")
    steps = _steps(scene)
    g = slit_geometry(scene)
    rng = np.random.default_rng(7)
    bs, errs = [], []
    for _ in range(24):
        z, prof = flow_profile(scene, steps, 0.5, rng)
        r = slit.slip_length(z, prof, g["z_bottom"], g["z_top"], scene["fluid"]["gravity"][0])
        bs.append(r["slip_length"])
        errs.append(r["slip_length_err"])
    spread = np.std(bs, ddof=1)
    assert abs(np.mean(bs) - SLIP) < 4 * spread / math.sqrt(len(bs))
    assert 1 / 1.5 < np.mean(errs) / spread < 1.5, (np.mean(errs), spread)


def film_run(path, film, S, P_N=2e-5, phi=0.9, sigma=0.02, seed=0, A_sw=-60.0):
    """A film run of inputs/slit.toml whose surface excess is S: P_T = -S / Lz + AR(1)
    noise (P_xx and P_yy each), the top wall's normal force P_N Lx Ly + noise, a P_T off
    by 1 (and P_N by 0.5) before run.equilibration.  Returns the standard error of the
    mean of -Lz P_T over the kept samples (exact for the AR(1) noise)."""
    text = (INPUTS / "slit.toml").read_text().replace('film = "bottom"', f'film = "{film}"')
    text = text.replace("A_sw = -70.0", f"A_sw = {A_sw}")
    scene = scenes.parse(text)
    assert scene["geometry"]["film"] == film and scene["wetting"]["A_sw"] == A_sw
    Lx, Ly, Lz = scene["box"]["size"]
    steps = _steps(scene)
    n = steps.size
    rng = np.random.default_rng(seed)
    before = steps <= scene["run"]["equilibration"]
    p = rng.normal(0.0, 0.05, (n, 6))
    p[:, 0] = -S / Lz + ar1(n, phi, sigma, rng) + before * 1.0
    p[:, 1] = -S / Lz + ar1(n, phi, sigma, rng) + before * 1.0
    f = rng.normal(0.0, 0.5, (n, 3))
    f[:, 2] = (P_N + before * 0.5) * Lx * Ly + rng.normal(0.0, 0.5, n)
    _write(path, text, {"pressure_tensor_conservative": (steps, p), "force_top_conservative": (steps, f)})
    kept = int((~before).sum())
    # P_T = (P_xx + P_yy)/2 of two independent AR(1) series: sigma / sqrt(2) each
    return Lz * ar1_standard_error(kept, phi, sigma / math.sqrt(2)), kept, scene


def test_the_surface_excess_and_its_error_of_films_of_known_tension(tmp_path):
    """S = -Lz P_T of a film run comes back within 4 of its standard errors, the error is
    the true one of the correlated series (within 30 %), the transient before
    run.equilibration is left out, and S with the measured P_N is h P_N - Lz P_T."""
    S = 3.75
    se, kept, scene = film_run(tmp_path / "bottom.h5", "bottom", S)
    r = slit.analyze(tmp_path / "bottom.h5")
    assert r["samples"] == kept and r["film"] == "bottom"
    assert abs(r["surface_excess"] - S) < 4 * se, (r["surface_excess"], se)
    assert 0.7 < r["surface_excess_err"] / se < 1.3, (r["surface_excess_err"], se)
    assert r["P_N"] == pytest.approx(2e-5, abs=4 * r["P_N_err"])
    assert r["P_N_err"] == pytest.approx(0.5 / (12 * 12) / math.sqrt(kept), rel=0.3)
    assert r["surface_excess_measured_P_N"] == pytest.approx(scene["geometry"]["h"] * r["P_N"] + r["surface_excess"],
                                                             abs=1e-9)
    assert "surface excess S" in slit.format_summary(r)


@pytest.mark.parametrize("theta", [60.0, 120.0])
def test_the_young_route_turns_two_films_into_their_contact_angle(tmp_path, theta):
    """Films on the bottom wall (S = gamma_sl + gamma_lv) and on both (twice that) of a
    wall with gamma_sl = -gamma_lv cos theta (the dry wall's gamma_sv = 0): Young's
    equation gives theta back within its error, from the analysis of both files."""
    gamma = 7.5
    g_sl = -gamma * math.cos(math.radians(theta))
    film_run(tmp_path / "bottom.h5", "bottom", g_sl + gamma, seed=1)
    film_run(tmp_path / "both.h5", "both", 2 * (g_sl + gamma), seed=2)
    rb, r2 = slit.analyze(tmp_path / "bottom.h5"), slit.analyze(tmp_path / "both.h5")
    th, err, c, c_err = slit.young_angle(rb, r2, gamma, 0.08)
    assert abs(c - math.cos(math.radians(theta))) < 4 * c_err
    assert abs(th - theta) < 4 * err and 0 < err < 2.0, (th, err)


def test_a_film_run_needs_the_pressure_tensor_and_the_wall_force(tmp_path):
    text, scene = _scene_text("slit.toml")
    steps = _steps(scene)
    _write(tmp_path / "r.h5", text, {"pressure_tensor_conservative": (steps, np.zeros((steps.size, 6)))})
    with pytest.raises(ValueError, match="solid_forces"):
        slit.analyze(tmp_path / "r.h5")
