"""Observables: each computed only when a scene asks for it, on sampling steps only.

An observable has a flat name (stored as /series/<name> in the output), the shape of
one sample, and says whether it needs the pair virial, which the force pass then
accumulates on that step (and only then).
"""

import numpy as np

XYZ = ("x", "y", "z")


class Observable:
    name = ""
    needs_virial = False
    dtype = np.float64

    def shape(self, sim):
        return ()

    def labels(self, sim):
        """Attributes of the stored values that say what their columns or bins are
        ("columns": a name per column; "bin_edges"...: the bins' edges)."""
        return {}

    def due(self, step):
        """Whether a sampling step samples this observable too."""
        return True

    def sample(self, sim, virial):
        raise NotImplementedError


class Temperature(Observable):
    """Kinetic temperature of the motion relative to the centre of mass, over 3N - 3
    degrees of freedom (a flow of the whole liquid, as under gravity, is not heat)."""

    name = "temperature"

    def sample(self, sim, virial):
        v = sim.state.vel[:sim.n_fluid]
        v = v - v.mean(axis=0)
        return float(np.einsum("ij,ij->", v, v)) / (3 * v.shape[0] - 3)


class KineticEnergy(Observable):
    name = "kinetic_energy"

    def sample(self, sim, virial):
        v = sim.state.vel[:sim.n_fluid]
        return 0.5 * float(np.einsum("ij,ij->", v, v))


class PotentialEnergy(Observable):
    name = "potential_energy"

    def sample(self, sim, virial):
        return sim.forcefield.potential_energy(sim.state, sim.neighbours)


class Momentum(Observable):
    name = "momentum"

    def shape(self, sim):
        return (3,)

    def labels(self, sim):
        return {"columns": list(XYZ)}

    def sample(self, sim, virial):
        return sim.state.vel[:sim.n_fluid].sum(axis=0)


class PressureTensor(Observable):
    """P_ab = (sum_i v_a v_b + sum_pairs r_a F_b) / V, as xx, yy, zz, xy, xz, yz, with
    every pair force in the virial (as LAMMPS counts it)."""

    name = "pressure_tensor"
    needs_virial = True
    columns = slice(0, 12)

    def shape(self, sim):
        return (6,)

    def labels(self, sim):
        return {"columns": ["xx", "yy", "zz", "xy", "xz", "yz"]}

    def sample(self, sim, virial):
        v = sim.state.vel
        kin = np.array([v[:, 0] @ v[:, 0], v[:, 1] @ v[:, 1], v[:, 2] @ v[:, 2],
                        v[:, 0] @ v[:, 1], v[:, 0] @ v[:, 2], v[:, 1] @ v[:, 2]])
        w = virial[:, self.columns].sum(axis=0)
        return (kin + w.reshape(-1, 6).sum(axis=0)) / sim.volume


class PressureTensorConservative(PressureTensor):
    """The same with only the conservative forces in the virial: the dissipative and
    random forces average to zero in equilibrium, but their time-step bias does not."""

    name = "pressure_tensor_conservative"
    columns = slice(0, 6)


def _centre_periodic(x, L):
    """Circular mean of x in a periodic interval of length L."""
    phase = 2 * np.pi * x / L
    return np.arctan2(np.sin(phase).mean(), np.cos(phase).mean()) * L / (2 * np.pi)


class DensityProfileZ(Observable):
    """Number density in bins along z, the liquid's centre of mass (circular mean, so that
    it is defined in a periodic box) moved to the box centre, so that a drifting film
    does not smear the profile."""

    name = "density_profile_z"

    def __init__(self, box, output):
        Lz = box.size[2]
        self.nbins = max(1, int(round(Lz / output.profile_bin)))
        self.Lz = Lz
        self.bin_volume = box.size[0] * box.size[1] * Lz / self.nbins

    def shape(self, sim):
        return (self.nbins,)

    def labels(self, sim):
        return {"bin_edges": np.arange(self.nbins + 1) * self.Lz / self.nbins,
                "bins": "z, the liquid's centre of mass moved to Lz/2"}

    def sample(self, sim, virial):
        z = sim.state.pos[:, 2]
        zc = _centre_periodic(z, self.Lz)
        zr = np.mod(z - zc + 0.5 * self.Lz, self.Lz)
        counts = np.bincount(np.minimum((zr / self.Lz * self.nbins).astype(np.int64), self.nbins - 1),
                             minlength=self.nbins)
        return counts / self.bin_volume


class FlowProfileZ(Observable):
    """Fluid number density and x-momentum density (unit masses) in bins along z at fixed
    positions (walls do not drift): [nbins, 2].  The mean of the second column over the
    mean of the first is the flow profile v_x(z), unbiased by bins that are sometimes
    empty."""

    name = "flow_profile_z"

    def __init__(self, box, output):
        Lx, Ly, Lz = box.size
        self.nbins = max(1, int(round(Lz / output.profile_bin)))
        self.Lz = Lz
        self.bin_volume = Lx * Ly * Lz / self.nbins

    def shape(self, sim):
        return (self.nbins, 2)

    def sample(self, sim, virial):
        p = sim.state.pos[:sim.n_fluid]
        k = np.minimum((p[:, 2] / self.Lz * self.nbins).astype(np.int64), self.nbins - 1)
        counts = np.bincount(k, minlength=self.nbins)
        momentum = np.bincount(k, weights=sim.state.vel[:sim.n_fluid, 0], minlength=self.nbins)
        return np.stack([counts, momentum], axis=1) / self.bin_volume


class DensityXZ(Observable):
    """Fluid number density averaged over y, in square bins over x and z, with the
    liquid's centre of mass along x moved to the box centre (a droplet diffuses along
    the wall).  Sampled every output.field_every steps (the sample's step is a multiple)."""

    name = "density_xz"

    def __init__(self, box, output):
        Lx, Ly, Lz = box.size
        b = output.profile_bin
        self.nx = max(1, int(round(Lx / b)))
        self.nz = max(1, int(round(Lz / b)))
        self.L = (Lx, Lz)
        self.bin_volume = Lx * Ly * Lz / (self.nx * self.nz)
        self.stride = output.field_every

    def shape(self, sim):
        return (self.nx, self.nz)

    def labels(self, sim):
        Lx, Lz = self.L
        return {"bin_edges_x": np.arange(self.nx + 1) * Lx / self.nx,
                "bin_edges_z": np.arange(self.nz + 1) * Lz / self.nz,
                "bins": "[x, z]: x with the liquid's centre of mass moved to Lx/2, z of the box"}

    def due(self, step):
        return step % self.stride == 0

    def sample(self, sim, virial):
        p = sim.state.pos[:sim.n_fluid]
        Lx, Lz = self.L
        xr = np.mod(p[:, 0] - _centre_periodic(p[:, 0], Lx) + 0.5 * Lx, Lx)
        ix = np.minimum((xr / Lx * self.nx).astype(np.int64), self.nx - 1)
        iz = np.minimum((p[:, 2] / Lz * self.nz).astype(np.int64), self.nz - 1)
        counts = np.bincount(ix * self.nz + iz, minlength=self.nx * self.nz).reshape(self.nx, self.nz)
        return counts / self.bin_volume


class SolidForce(Observable):
    """force_NAME, force_NAME_conservative or force_NAME_nonrandom [3]: the force of the
    fluid on solid NAME (see solids.Walls.forces; `kind` 'full', 'conservative' or
    'nonrandom'); all of a step come from one evaluation."""

    needs_impulse = True

    def __init__(self, solid, conservative, kind=None):
        self.solid = solid
        self.kind = kind or ("conservative" if conservative else "full")
        self.conservative = self.kind == "conservative"
        self.name = f"force_{solid}" + ("" if self.kind == "full" else f"_{self.kind}")

    def shape(self, sim):
        return (3,)

    def labels(self, sim):
        return {"columns": list(XYZ)}

    def sample(self, sim, virial):
        cache = getattr(sim, "_solid_forces", None)
        if cache is None or cache[0] != sim.state.step:
            cache = (sim.state.step, sim.walls.forces(sim.state, sim.neighbours, sim.forcefield, sim.integrator))
            sim._solid_forces = cache
        return getattr(cache[1][self.solid], self.kind)


def make_observables(output, box, solids=()):
    """The observables output.observables names (sections output and box; solids: the
    names of the scene's solids, whose forces solid_forces samples)."""
    table = {"temperature": Temperature, "kinetic_energy": KineticEnergy, "potential_energy": PotentialEnergy,
             "momentum": Momentum, "pressure_tensor": PressureTensor,
             "pressure_tensor_conservative": PressureTensorConservative}
    out = []
    for name in output.observables:
        if name == "density_profile_z":
            out.append(DensityProfileZ(box, output))
        elif name == "density_xz":
            out.append(DensityXZ(box, output))
        elif name == "flow_profile_z":
            out.append(FlowProfileZ(box, output))
        elif name == "solid_forces":
            for solid in solids:
                out += [SolidForce(solid, False), SolidForce(solid, True)]
        else:
            out.append(table[name]())
    return out
