"""The frozen wall particles of the particle-wall model: a periodic liquid sample,
equilibrated at the liquid's density, tiled into each solid's box and frozen, so that its
surface has no artificial layering; and the part of each wall particle's local density
that comes from the other wall particles, which never changes (solids are rigid and
never come within r_d of each other) and is computed once.
"""

import numpy as np

from . import kernels
from .forcefield import ForceField, State
from .integrators import Shardlow
from .lattice import lattice_fill, spatial_order
from .neighbours import NeighbourList
from .scene import BUILD_SKIN

# Wall particles are cut from a periodic liquid sample of about this period, equilibrated
# for this many steps from a lattice (a fresh lattice melts in a few dozen steps).
SAMPLE_PERIOD = 6.0
SAMPLE_STEPS = 300
# the sample's seed: the run's seed plus this (a sample of its own, reproducible)
SAMPLE_SEED_OFFSET = 7919


def tile(sample, period, lo, hi):
    """The images of a periodic sample [m, 3] (positions in [0, period)) that fall in [lo, hi)."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    n_lo = np.floor(lo / period).astype(int)
    n_hi = np.ceil(hi / period).astype(int)
    shifts = np.array(np.meshgrid(*[np.arange(a, b) for a, b in zip(n_lo, n_hi)], indexing="ij")).reshape(3, -1).T
    pts = (sample[None, :, :] + (shifts * period)[:, None, :]).reshape(-1, 3)
    keep = np.all((pts >= lo) & (pts < hi), axis=1)
    return pts[keep]


def sample_period(box, spans, rlist):
    """The sample's period [3]: about SAMPLE_PERIOD, dividing the box length along an axis
    a solid spans (so the tiled wall has no seam across the periodic boundary), and at
    least 3 list ranges (the sample's own periodic box)."""
    P = np.full(3, SAMPLE_PERIOD)
    for d in range(3):
        if spans[d]:
            P[d] = box[d] / max(1, int(round(box[d] / SAMPLE_PERIOD)))
    return np.maximum(P, 3 * rlist)


def liquid_sample(fluid, density, period, seed, dt, skin=BUILD_SKIN, steps=SAMPLE_STEPS):
    """Positions [m, 3] in [0, period) of the liquid `fluid` (a forcefield.Fluid of the
    liquid species alone) at number density `density` in a periodic box `period`, after
    `steps` Shardlow steps of at most dt = 0.01 from a jittered lattice."""
    rng = np.random.default_rng(seed)
    box = np.asarray(period, dtype=np.float64)
    periodic = np.array([True, True, True])
    n = int(round(density * np.prod(box)))
    pos = lattice_fill(np.zeros(3), box, n, rng)
    pos = pos[spatial_order(pos, fluid.r_c + skin)]
    vel = rng.normal(scale=np.sqrt(fluid.kT), size=(n, 3))
    vel -= vel.mean(axis=0)
    st = State(pos=np.ascontiguousarray(pos), vel=np.ascontiguousarray(vel), species=np.zeros(n, dtype=np.int64),
               tag=np.arange(n, dtype=np.int64))
    ff = ForceField(fluid, box, periodic, seed)
    nl = NeighbourList(box, periodic, fluid.r_c, skin, r_inner=fluid.r_d if fluid.many_body else None)
    integrator = Shardlow(ff, min(dt, 0.01))
    nl.update(st.pos)
    integrator.initial_forces(st, nl)
    for _ in range(steps):
        integrator.step(st, nl)
    return np.mod(st.pos, box)


def static_density(walls, fluid, box, periodic, skin):
    """The wall-wall part of each wall particle's local density: walls [m, 3] the wall
    particles' positions; returns [m]."""
    walls = np.ascontiguousarray(walls)
    nl = NeighbourList(box, periodic, fluid.r_c, skin, r_inner=fluid.r_d)
    nl.build(walls)
    half = np.where(periodic, 0.5 * np.asarray(box), np.inf)
    rho = np.empty(walls.shape[0])
    kernels.local_density(walls, nl, np.asarray(box, dtype=np.float64), half, fluid.r_d,
                          kernels.KERNELS[fluid.kernel], rho)
    return rho
