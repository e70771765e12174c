"""Observables: each computed only when a scene asks for it, on sampling steps only.

An observable has a flat name (stored as /observables/<name> in the output), the shape of
one sample, and says whether it needs the pair virial, which the force pass then
accumulates on that step (and only then).
"""

import numpy as np


class Observable:
    name = ""
    needs_virial = False

    def shape(self, sim):
        return ()

    def sample(self, sim, virial):
        raise NotImplementedError


class Temperature(Observable):
    """Kinetic temperature of the motion relative to the centre of mass, over 3N - 3
    degrees of freedom (a flow of the whole liquid, as under gravity, is not heat)."""

    name = "temperature"

    def sample(self, sim, virial):
        v = sim.state.vel - sim.state.vel.mean(axis=0)
        return float(np.einsum("ij,ij->", v, v)) / (3 * v.shape[0] - 3)


class KineticEnergy(Observable):
    name = "kinetic_energy"

    def sample(self, sim, virial):
        v = sim.state.vel
        return 0.5 * float(np.einsum("ij,ij->", v, v))


class PotentialEnergy(Observable):
    name = "potential_energy"

    def sample(self, sim, virial):
        return sim.forcefield.potential_energy(sim.state, sim.neighbours)


class Momentum(Observable):
    name = "momentum"

    def shape(self, sim):
        return (3,)

    def sample(self, sim, virial):
        return sim.state.vel.sum(axis=0)


class PressureTensor(Observable):
    """P_ab = (sum_i v_a v_b + sum_pairs r_a F_b) / V, as xx, yy, zz, xy, xz, yz, with
    every pair force in the virial (as LAMMPS counts it)."""

    name = "pressure_tensor"
    needs_virial = True
    columns = slice(0, 12)

    def shape(self, sim):
        return (6,)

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


class DensityProfileZ(Observable):
    """Number density in bins along z, the liquid's centre of mass (circular mean, so that
    it is defined in a periodic box) moved to the box centre, so that a drifting film
    does not smear the profile."""

    name = "density_profile_z"

    def __init__(self, scene):
        Lz = scene["box"]["size"][2]
        self.nbins = max(1, int(round(Lz / scene["output"]["profile_bin"])))
        self.Lz = Lz
        self.bin_volume = scene["box"]["size"][0] * scene["box"]["size"][1] * Lz / self.nbins

    def shape(self, sim):
        return (self.nbins,)

    def sample(self, sim, virial):
        z = sim.state.pos[:, 2]
        phase = 2 * np.pi * z / self.Lz
        zc = np.arctan2(np.sin(phase).mean(), np.cos(phase).mean()) * self.Lz / (2 * np.pi)
        zr = np.mod(z - zc + 0.5 * self.Lz, self.Lz)
        counts = np.bincount(np.minimum((zr / self.Lz * self.nbins).astype(np.int64), self.nbins - 1),
                             minlength=self.nbins)
        return counts / self.bin_volume


def make_observables(scene):
    table = {"temperature": Temperature, "kinetic_energy": KineticEnergy, "potential_energy": PotentialEnergy,
             "momentum": Momentum, "pressure_tensor": PressureTensor,
             "pressure_tensor_conservative": PressureTensorConservative}
    out = []
    for name in scene["output"]["observables"]:
        out.append(DensityProfileZ(scene) if name == "density_profile_z" else table[name]())
    return out
