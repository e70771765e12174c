"""Write the scenes of Table I of Mastrangeli et al., "Modeling capillary forces for large
displacements", Microfluid. Nanofluid. 18, 695–708 (2015): python inputs/paper/make_scenes.py

Pairs theta_b-theta_t of Table I at AR = h/L = 1/40, 1/20, 1/10, strip pads (periodic
along y, W = 4 r_c), topographic confinement; the six pairs on square pads (L x L) at
AR 1/10, and the 65-50 pair on square pads at AR 1/20; table1.toml, the sweep of the 18
strip scenes, and table1_square.toml, the sweep of the six square ones at AR 1/10
(`dpdbridge sweep`).

Resolution: h = 4 r_c.  The liquid-vapour interface of the default liquid is about
1 r_c wide, so h = 4 r_c is the smallest gap whose meniscus is mostly liquid rather than
interface (h = 2 r_c is refused); the cost grows as L h W ~ h^2 / AR, so doubling h
costs 4x.  Lengths: L = h / AR = 160, 80, 40 r_c.  The shear runs to 1.2 u_max (eq. 12;
for theta = 0, where eq. 12 diverges, u_max = L/10, the fallback of dpdbridge.analysis.model) in
about 20 steps: du = h/16 at AR 1/10, h/8 at 1/20 and h/4 at 1/40 (a multiple of h/16),
so that the cost of a row grows with its particles, not also with its number of u-steps;
u1 and u2 (1.9 and 3.4 r_c for 65-50) are then resolved to du.

The gap is free (shear.gap = "free"): the top pad is weightless and follows the bridge's
vertical equilibrium, as the paper's Surface Evolver runs update h(u); the fixed gap (the
model's hypothesis 2) is `--set 'shear.gap="fixed"'`.

Fill: with the gap free, the liquid's volume sets the gap at rest.  The liquid next to an
attracting wall is denser than the bulk, so a block of geometry.density x L h W settles
below h; geometry.fill scales the particles so that the gap at rest is h.  FILL holds the
values measured per pair (a run at u = 0, AR 1/10: fill = 1 + (fill0 h - h(0)) / h from
the gap h(0) measured at fill0; the adsorbed excess scales with the pads' area, as the
volume does, so one AR serves all three).

The 0-0 row: with both pads fully wetting, a right-angled edge holds a line only up to 90
degrees (Gibbs), so the advancing sides of a sheared bridge would run over the pads' edges
at once and a free gap has no state.  The paper's runs confined the lines to the pads'
perimeters; here a chemical step does it: flat plates whose surroundings have no
attraction (A_sw_of = 0, a non-wetting surface near 180 degrees), which holds a line at
any angle from theta to about 180 degrees (the statics' 'held' edge).

Square pads sample 2,500 steps per u-step where strips sample 5,000 (the same u-steps,
equilibration and move velocity, so the pad's mean speed is 1.8 times the strips', and
the strips' force rises with that speed: docs/table1.md): the force of a square pad averages over L = 40 r_c of
contact line where a strip's averages over W = 4, so its relative error bar per u-step
is about half the strip's even at half the sampling (the coarse 65-50 square run,
1,500 steps per u-step: +-1.2 % at u_max, against +-2.5 % for the strip at 5,000), and
a row costs 2.8e9-3.0e9 particle-steps (65-10, whose sweep is the longest, 3.7e9): about
one CPU-hour at 1e-6 CPU-s per particle-step (at 5,000: 5.3e9 for 65-50).  `dpdbridge
bench --scene` puts the square at the bulk liquid's cost per particle-step, 64 % of it
the pair forces: no part of the scene is left to cut but the steps.

Square pads take the strips' fill: the adsorbed excess scales with the pads' area, as the
volume does; the lateral menisci of a square bridge (absent on a strip) are not in that
measurement, so a square run's gap at rest (`dpdbridge analyze`) says how far it holds.
"""

import math
from pathlib import Path

from dpdbridge.analysis import model

PAIRS = [(0, 0), (65, 10), (65, 35), (50, 50), (65, 50), (65, 80)]
ARS = {"1-40": 1 / 40, "1-20": 1 / 20, "1-10": 1 / 10}
H = 4.0
W = 4.0
RLIST = 1.3
# geometry.fill per pair, measured with the free gap (see the module docstring): the gap
# at rest h(0) of each AR 1/10 scene at fill 1.0 (20,000 steps, u = 0; 0-0: 3.661, 65-10:
# 3.698, 65-35: 3.726, 50-50: 3.705, 65-50: 3.732, 65-80: 3.803), fill = 1 + (h - h(0)) / h
FILL = {(0, 0): 1.085, (65, 10): 1.076, (65, 35): 1.068, (50, 50): 1.074, (65, 50): 1.067, (65, 80): 1.049}
# steps sampled per u-step: a square pad's force is the mean over L / W = 10 times a
# strip's width at AR 1/10, so half the strip's sampling leaves its relative error bar
# at about half the strip's, and brings a row within one CPU-hour (module docstring)
SAMPLING = {"strip": 5000, "square": 2500}
# pairs whose lines a chemical step to non-wetting surroundings holds (see above)
CHEMICAL = {(0, 0)}

TEMPLATE = """# Mastrangeli et al. (2015), Table I row {tb}-{tt}, AR = {ar_name}: {pad} pads L = {L:g}, h = {h:g} r_c
# (written by inputs/paper/make_scenes.py; see its docstring for the resolution).
# u_max (eq. 12) = {umax:.3g}; the shear goes to 1.2 u_max = {u_end:g}.
# About {n:,} particles and {steps:,} steps.

[box]
size = [{Lx:g}, {Ly:g}, 12.0]

[geometry]
kind = "bridge"
density = 6.05
L = {L:g}
h = {h:g}
pad = "{pad}"
confinement = "{confinement}"
fill = {fill:g}
wall_thickness = 1.0

[wetting]
theta_bottom = {tb:.1f}
theta_top = {tt:.1f}{around}

[shear]
mode = "steps"
gap = "free"
du = {du!r}
u_end = {u_end:g}
move_velocity = 0.1
equilibration = 500
sampling = {sampling}

[run]
dt = 0.01
seed = 1
equilibration = 2000

[output]
every = 10
checkpoint = 5000
frames_every = {frames_every}   # ten frames per u-step's sampling, for the menisci's shapes and angles
observables = ["temperature"]
"""


# the sweep of the strip scenes: one of them (inside the calibrated range) as its base,
# and in each run the keys in which the scenes differ
SWEEP_HEAD = """# Table I of Mastrangeli et al., Microfluid. Nanofluid. 18, 695 (2015): the six pairs
# theta_b-theta_t x AR = 1/40, 1/20, 1/10 on strip pads, one run per scene
# strip_PAIR_ARx-y.toml of this folder, with the same name (written by
# inputs/paper/make_scenes.py).
#   dpdbridge sweep inputs/paper/table1.toml --out table1
#   dpdbridge compare --sweep inputs/paper/table1.toml table1 --out table1.md

base = "{base}"
"""

SWEEP_RUN = """
[[runs]]
name = "{name}"
"wetting.theta_bottom" = {tb:.1f}
"wetting.theta_top" = {tt:.1f}
"geometry.L" = {L:.1f}
"geometry.fill" = {fill!r}
"box.size" = [{Lx:.1f}, {Ly:.1f}, 12.0]
"shear.du" = {du!r}
"shear.u_end" = {u_end!r}
"geometry.confinement" = "{confinement}"{around_run}
"""


def values(tb, tt, ar, pad="strip"):
    """What a scene's text is made of: its pair, lengths, box and shear steps."""
    L = H / ar
    umax = float(model.u_max(L, H, math.radians(tb), math.radians(tt)))
    u_end = round(1.2 * umax, 2)
    du = H / 16 * max(1, round(u_end / 20 / (H / 16)))
    margin = 2 * RLIST + 0.5 * H
    Lx = math.ceil(L + u_end + 2 * margin + 1)
    Ly = W if pad == "strip" else math.ceil(L + 2 * margin + 1)
    width = W if pad == "strip" else L
    n = int(6.05 * L * H * width * FILL.get((tb, tt), 1.0))
    stages = math.ceil(u_end / du)
    sampling = SAMPLING[pad]
    steps = 2000 + sampling + stages * (int(math.ceil(du / 0.1 / 0.01 / 10)) * 10 + 500 + sampling)
    chemical = (tb, tt) in CHEMICAL
    return dict(tb=tb, tt=tt, pad=pad, L=L, h=H, umax=umax, u_end=u_end, n=n, steps=steps, Lx=Lx, Ly=Ly, du=du,
                sampling=sampling, frames_every=sampling // 10,
                fill=FILL.get((tb, tt), 1.0), confinement="chemical" if chemical else "topographic",
                around="\nA_sw_of = 0.0   # non-wetting surroundings: the step holds the lines" if chemical else "")


def scene(tb, tt, ar_name, ar, pad="strip"):
    return TEMPLATE.format(ar_name=ar_name.replace("-", "/"), **values(tb, tt, ar, pad))


SQUARE_HEAD = """# Table I of Mastrangeli et al., Microfluid. Nanofluid. 18, 695 (2015) on its own
# geometry: the six pairs theta_b-theta_t on square pads at AR = 1/10 (L = 40, h = 4), one
# run per scene square_PAIR_AR1-10.toml of this folder, with the same name (written by
# inputs/paper/make_scenes.py).
#   dpdbridge sweep inputs/paper/table1_square.toml --out table1_square
#   dpdbridge compare --sweep inputs/paper/table1_square.toml table1_square --out table1_square.md

base = "{base}"
"""


def sweep_file(head, base, names, pad):
    runs = []
    for stem, tb, tt, _, ar in names:
        v = values(tb, tt, ar, pad)
        around = '\n"wetting.A_sw_of" = 0.0' if v["confinement"] == "chemical" else ""
        runs.append(SWEEP_RUN.format(name=stem, around_run=around, **v))
    return head.format(base=base) + "".join(runs)


def main():
    here = Path(__file__).parent
    names = [(f"strip_{tb}-{tt}_AR{name}", tb, tt, name, ar) for tb, tt in PAIRS for name, ar in ARS.items()]
    squares = [(f"square_{tb}-{tt}_AR1-10", tb, tt, "1-10", 1 / 10) for tb, tt in PAIRS]
    for stem, tb, tt, name, ar in names:
        (here / f"{stem}.toml").write_text(scene(tb, tt, name, ar))
    # one square row at AR 1/20 too (L = 80, about 165,000 particles), outside the sweep
    for stem, tb, tt, name, ar in squares + [("square_65-50_AR1-20", 65, 50, "1-20", 1 / 20)]:
        (here / f"{stem}.toml").write_text(scene(tb, tt, name, ar, pad="square"))
    (here / "table1.toml").write_text(sweep_file(SWEEP_HEAD, "strip_65-50_AR1-10.toml", names, "strip"))
    (here / "table1_square.toml").write_text(sweep_file(SQUARE_HEAD, "square_65-50_AR1-10.toml", squares, "square"))


if __name__ == "__main__":
    main()
