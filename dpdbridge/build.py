"""Initial particle configurations from a scene's [geometry]."""

import numpy as np

from .forcefield import State


def _spatial_order(pos, cell):
    """Indices that sort particles by cell: neighbours sit close in memory."""
    c = np.floor(pos / cell).astype(np.int64)
    return np.lexsort((c[:, 2], c[:, 1], c[:, 0]))


def initial_state(scene, rng):
    """Random positions at geometry.density in the liquid region, Maxwell velocities at kT
    with zero total momentum.  Particles are stored in cell order for memory locality."""
    box = np.asarray(scene["box"]["size"], dtype=float)
    geo = scene["geometry"]
    lo = np.zeros(3)
    hi = box.copy()
    if geo["kind"] == "slab":
        t = geo["thickness"]
        lo[2] = 0.5 * (box[2] - t)
        hi[2] = 0.5 * (box[2] + t)
    n = int(round(geo["density"] * np.prod(hi - lo)))
    pos = lo + rng.random((n, 3)) * (hi - lo)
    pos = pos[_spatial_order(pos, scene["fluid"]["r_c"] + scene["run"]["skin"])]
    kT = scene["fluid"]["kT"]
    vel = rng.normal(scale=np.sqrt(kT), size=(n, 3))
    vel -= vel.mean(axis=0)
    species = np.zeros(n, dtype=np.int64)
    return State(pos=np.ascontiguousarray(pos), vel=vel, species=species, tag=np.arange(n, dtype=np.int64))
