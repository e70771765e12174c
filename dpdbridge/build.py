"""Initial particle configurations from a scene's [geometry]."""

import numpy as np

from .forcefield import State
from .solids import tile


def _spatial_order(pos, cell):
    """Indices that sort particles by cell: neighbours sit close in memory."""
    c = np.floor(pos / cell).astype(np.int64)
    return np.lexsort((c[:, 2], c[:, 1], c[:, 0]))


def lattice_fill(lo, hi, n, rng, jitter=0.1):
    """n points on a simple cubic lattice that fills the region [lo, hi) (sites taken at
    random where the lattice has more than n), each moved by a random fraction `jitter`
    of the spacing.  A random placement has overlaps whose energy turns into heat for
    hundreds of steps; a lattice at the liquid's density melts in a few dozen."""
    size = hi - lo
    spacing = (np.prod(size) / n) ** (1.0 / 3.0)
    counts = np.maximum(1, np.ceil(size / spacing - 1e-9).astype(np.int64))
    while np.prod(counts) < n:
        counts[np.argmax(size / counts)] += 1
    axes = [lo[d] + (np.arange(counts[d]) + 0.5) * size[d] / counts[d] for d in range(3)]
    sites = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    sites = sites[rng.choice(sites.shape[0], size=n, replace=False)]
    return sites + (rng.random((n, 3)) - 0.5) * jitter * size / counts


def _liquid_positions(scene, rng):
    """Lattice positions of the initial liquid, in cell order."""
    box = np.asarray(scene["box"]["size"], dtype=float)
    geo = scene["geometry"]
    lo = np.zeros(3)
    hi = box.copy()
    if geo["kind"] == "slab":
        t = geo["thickness"]
        lo[2] = 0.5 * (box[2] - t)
        hi[2] = 0.5 * (box[2] + t)
    elif geo["kind"] == "bridge":
        g = bridge_geometry(scene)
        lo = np.array([g["x_centre"] - 0.5 * g["L"], g["y_extent"][0], g["z_bottom"] + 0.05])
        hi = np.array([g["x_centre"] + 0.5 * g["L"], g["y_extent"][1], g["z_top"] - 0.05])
        n = int(round(geo["density"] * g["L"] * g["h"] * (g["y_extent"][1] - g["y_extent"][0])))
        pos = lattice_fill(lo, hi, n, rng)
        return pos[_spatial_order(pos, scene["fluid"]["r_c"] + scene["run"]["skin"])]
    elif geo["kind"] == "droplet":
        # a circular cap at geometry.initial_angle with the area of the circle of radius R
        # (by default a half cylinder, 90 degrees): a start near the final angle saves the
        # slow spreading (or beading) of the droplet
        t = geo["wall_thickness"]
        th = np.radians(geo["initial_angle"])
        r = geo["radius"] * np.sqrt(np.pi / (th - np.sin(th) * np.cos(th)))
        centre = np.array([0.5 * box[0], 0.0, t - r * np.cos(th)])
        half = r if th >= np.pi / 2 else r * np.sin(th)
        lo = np.array([centre[0] - half, 0.0, t + 0.05])
        hi = np.array([centre[0] + half, box[1], centre[2] + r])
        n = int(round(geo["density"] * np.prod(hi - lo)))
        pos = lattice_fill(lo, hi, n, rng)
        pos = pos[(pos[:, 0] - centre[0]) ** 2 + (pos[:, 2] - centre[2]) ** 2 < r * r]
        return pos[_spatial_order(pos, scene["fluid"]["r_c"] + scene["run"]["skin"])]
    n = int(round(geo["density"] * np.prod(hi - lo)))
    pos = lattice_fill(lo, hi, n, rng)
    return pos[_spatial_order(pos, scene["fluid"]["r_c"] + scene["run"]["skin"])]


def bridge_geometry(scene):
    """Where a bridge's pads are at u = 0: x_centre (bottom pad's centre), y_extent of the
    pads, z_bottom / z_top (the wetted faces), L, h, confinement, pad."""
    geo = scene["geometry"]
    box = np.asarray(scene["box"]["size"], dtype=float)
    L, h, t = geo["L"], geo["h"], geo["wall_thickness"]
    u_end = scene["shear"]["u_end_resolved"]
    rlist = scene["fluid"]["r_c"] + scene["run"]["skin"]
    x_centre = 0.5 * (box[0] - u_end)
    y_extent = (0.0, float(box[1])) if geo["pad"] == "strip" else (0.5 * (box[1] - L), 0.5 * (box[1] + L))
    z_bottom = 2 * rlist + t
    return {"x_centre": float(x_centre), "y_extent": y_extent, "z_bottom": float(z_bottom),
            "z_top": float(z_bottom + h), "L": L, "h": h, "t": t, "confinement": geo["confinement"],
            "pad": geo["pad"]}


def solid_bodies(scene):
    """The solids of a scene's geometry (no particles yet): [(Solid, species)], species a
    name or a function (name_pad, name_around, positions) -> names for chemical plates."""
    from .solids import Solid

    geo = scene["geometry"]
    box = np.asarray(scene["box"]["size"], dtype=float)
    if geo["kind"] == "droplet":
        t = geo["wall_thickness"]
        return [(Solid("wall", np.array([0.0, 0.0, 0.0]), np.array([box[0], box[1], t]),
                       np.array([True, True, False])), "wall")]
    if geo["kind"] != "bridge":
        return []
    g = bridge_geometry(scene)
    L, t = g["L"], g["t"]
    strip = g["pad"] == "strip"
    out = []
    for name, z0, z1 in (("bottom", g["z_bottom"] - t, g["z_bottom"]), ("top", g["z_top"], g["z_top"] + t)):
        if g["confinement"] == "topographic":
            lo = np.array([g["x_centre"] - 0.5 * L, g["y_extent"][0], z0])
            hi = np.array([g["x_centre"] + 0.5 * L, g["y_extent"][1], z1])
            out.append((Solid(name, lo, hi, np.array([False, strip, False])), name))
        else:
            lo = np.array([0.0, 0.0, z0])
            hi = np.array([box[0], box[1], z1])
            pad = (g["x_centre"] - 0.5 * L, g["x_centre"] + 0.5 * L, g["y_extent"])
            out.append((Solid(name, lo, hi, np.array([True, True, False])), (name, name + "_of", pad)))
    return out


def _species_of(spec, pts, names):
    if isinstance(spec, str):
        return np.full(pts.shape[0], names.index(spec), dtype=np.int64)
    inside_name, around_name, (x0, x1, (y0, y1)) = spec
    on_pad = (pts[:, 0] >= x0) & (pts[:, 0] < x1) & (pts[:, 1] >= y0) & (pts[:, 1] < y1)
    return np.where(on_pad, names.index(inside_name), names.index(around_name)).astype(np.int64)


# Wall particles are cut from a periodic liquid sample of about this period, equilibrated
# for this many steps from a lattice (a fresh lattice melts in a few dozen steps).
WALL_SAMPLE_PERIOD = 6.0
WALL_SAMPLE_STEPS = 300


def wall_sample(scene, spans):
    """An equilibrated periodic sample of the scene's liquid at geometry.density: (positions
    in [0, P), P [3]).  Along an axis that a solid spans, P divides the box length, so the
    tiled wall has no seam across the periodic boundary."""
    from . import scene as scenes
    from .simulation import Simulation

    box = np.asarray(scene["box"]["size"], dtype=float)
    rlist = scene["fluid"]["r_c"] + scene["run"]["skin"]
    P = np.full(3, WALL_SAMPLE_PERIOD)
    for d in range(3):
        if spans[d]:
            P[d] = box[d] / max(1, int(round(box[d] / WALL_SAMPLE_PERIOD)))
    P = np.maximum(P, 3 * rlist)
    fl = {k: v for k, v in scene["fluid"].items() if k != "solid_A" and v is not None}
    raw = {"fluid": fl, "box": {"size": [float(x) for x in P]},
           "geometry": {"kind": "bulk", "density": scene["geometry"]["density"]},
           "run": {"steps": WALL_SAMPLE_STEPS, "seed": scene["run"]["seed"] + 7919, "skin": scene["run"]["skin"],
                   "dt": min(scene["run"]["dt"], 0.01)},
           "output": {"observables": []}}
    sim = Simulation(scenes.resolve(raw))
    sim.advance(WALL_SAMPLE_STEPS)
    return np.mod(sim.state.pos, P), P


def initial_state(scene, rng):
    """Lattice positions at geometry.density in the liquid region, Maxwell velocities at kT
    with zero total momentum; then the wall particles of the solids, if any.  Particles are
    stored in cell order for memory locality.  Returns (State, [Solid])."""
    pos = _liquid_positions(scene, rng)
    n = pos.shape[0]
    kT = scene["fluid"]["kT"]
    vel = rng.normal(scale=np.sqrt(kT), size=(n, 3))
    vel -= vel.mean(axis=0)
    species = np.zeros(n, dtype=np.int64)
    bodies = solid_bodies(scene)
    solids = []
    if bodies:
        from .scene import species_table

        names = species_table(scene)[0]
        spans = np.any([b.spans for b, _ in bodies], axis=0)
        sample, P = wall_sample(scene, spans)
        parts, sp = [pos], [species]
        start = n
        cell = scene["fluid"]["r_c"] + scene["run"]["skin"]
        for body, name in bodies:
            w = tile(sample, P, body.lo, body.hi)
            w = w[_spatial_order(w, cell)]
            body.start, body.stop = start, start + w.shape[0]
            start = body.stop
            parts.append(w)
            sp.append(_species_of(name, w, names))
            solids.append(body)
        pos = np.concatenate(parts)
        species = np.concatenate(sp)
        vel = np.concatenate([vel, np.zeros((pos.shape[0] - n, 3))])
    return (State(pos=np.ascontiguousarray(pos), vel=np.ascontiguousarray(vel), species=species,
                  tag=np.arange(pos.shape[0], dtype=np.int64)), solids)
