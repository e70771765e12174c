"""The scene schema: every key a scene file may hold, its type, default, bounds and meaning.

The single source of the key reference in ``inputs/README.md`` (`reference_markdown`;
``python -m dpdbridge.schema inputs/README.md`` rewrites it).
"""

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Key:
    kind: str          # "float", "int", "bool", "str", "list[float]", "list[str]", "A"
    default: object    # None: required (unless `optional`)
    doc: str
    choices: tuple = ()
    low: float | None = None      # inclusive lower bound
    high: float | None = None     # inclusive upper bound
    positive: bool = False        # strictly > 0
    optional: bool = False        # may be absent, with no default
    length: int | None = None     # for lists


OBSERVABLES = {
    "temperature": "kinetic temperature sum m (v - v_cm)^2 / (3N - 3)",
    "pressure_tensor": "P_xx, P_yy, P_zz, P_xy, P_xz, P_yz: kinetic plus pair virial (all pair forces) over V",
    "pressure_tensor_conservative": "the same with only the conservative pair forces in the virial",
    "potential_energy": "total potential energy (Warren kernel or B = 0 only)",
    "kinetic_energy": "sum m v^2 / 2",
    "momentum": "total momentum [3]",
    "density_profile_z": "number density in bins of output.profile_bin along z, centred on the liquid's centre of mass",
    "flow_profile_z": "fluid number density and x-momentum density in bins of output.profile_bin along z "
                      "(absolute z, [nbins, 2]): their ratio averaged over samples is the flow profile v_x(z)",
    "density_xz": "fluid number density averaged over y in bins of output.profile_bin along x and z, x centred on "
                  "the liquid's centre of mass (sampled every output.field_every steps)",
    "solid_forces": "per solid NAME, force_NAME and force_NAME_conservative [3]: the force of the fluid on it "
                    "(pair forces, thermostat and reflections; pair conservative forces only)",
}

SCHEMA = {
    "fluid": {
        "species": Key("list[str]", ["liquid"], "names of the particle species"),
        "A": Key("A", -40.0, "conservative amplitude A_ij (negative: attractive); one number for one "
                 "species, else a table {\"a-b\" = value} with every pair"),
        "B": Key("A", 25.0, "many-body repulsion B, one value for all pairs (a per-pair table is rejected "
                 "unless all its values agree); 0 gives plain DPD", low=0.0),
        "r_c": Key("float", 1.0, "cutoff of the A term", positive=True),
        "r_d": Key("A", 0.75, "cutoff of the many-body term and the density kernel, one value for all pairs; "
                   "0 < r_d <= r_c", positive=True),
        "gamma": Key("float", 4.5, "dissipative friction gamma; 0 switches the thermostat off (NVE)", low=0.0),
        "kT": Key("float", 1.0, "temperature; sigma^2 = 2 gamma kT", positive=True),
        "density_kernel": Key("str", "warren", "normalised weight of the local density", choices=("warren", "lucy")),
        "gravity": Key("list[float]", None, "body acceleration [gx, gy, gz]; absent: no gravity", optional=True, length=3),
    },
    "box": {
        "size": Key("list[float]", None, "box lengths [Lx, Ly, Lz], periodic", length=3),
    },
    "geometry": {
        "kind": Key("str", "bulk", "initial liquid: 'bulk' fills the box, 'slab' a film normal to z with two free "
                    "surfaces, 'droplet' a cylinder (axis along y, periodic) on a flat wall at the bottom of the box, "
                    "'bridge' a liquid bridge between two pads, 'slit' liquid between two flat walls (a gap h, "
                    "walls spanning x and y) filling it or as films on them (geometry.film)",
                    choices=("bulk", "slab", "droplet", "bridge", "slit")),
        "density": Key("float", 6.05, "number density of the initial liquid", positive=True),
        "thickness": Key("float", None, "film thickness along z: the slab's (0 < thickness < Lz), or a slit's "
                         "liquid in all (geometry.film 'bottom' or 'both')", optional=True, positive=True),
        "film": Key("str", "fill", "slit: 'fill' (the liquid fills the gap), 'bottom' (a film of geometry.thickness on "
                    "the bottom wall, the top wall dry) or 'both' (a film of half of it on each wall)",
                    choices=("fill", "bottom", "both")),
        "radius": Key("float", None, "droplet only: the liquid's cross-section is that of a circle of this radius "
                      "(it starts as a half cylinder of radius sqrt(2) R on the wall)", optional=True,
                      positive=True),
        "initial_angle": Key("float", 90.0, "droplet only: the liquid starts as a circular cap at this contact "
                             "angle (degrees) with the area of a circle of geometry.radius", low=5.0, high=175.0),
        "wall_thickness": Key("float", 1.0, "thickness of the solids' frozen wall particles; at least fluid.r_c",
                              positive=True),
        "L": Key("float", None, "bridge: pad length along x (the shear direction)", optional=True, positive=True),
        "fill": Key("float", 1.0, "bridge: particles of the initial liquid block L x h x W, as a multiple of "
                    "geometry.density x L h W.  The liquid next to an attracting wall is denser than the bulk, so "
                    "at 1.0 it does not reach the pads' edges (at 65-50 degrees, h = 4 on smooth walls it wets "
                    "0.94 of each pad: set 1.065); `dpdbridge analyze` reports the wet fractions at u = 0 and the "
                    "fill that would make them 1", low=0.5, high=2.0),
        "h": Key("float", None, "bridge: gap between the pads at u = 0; slit: gap between the walls", optional=True,
                 positive=True),
        "width": Key("float", None, "bridge, strip pads: width W along y, which must equal Ly (the strip is periodic "
                     "along y); may be left out", optional=True, positive=True),
        "pad": Key("str", "strip", "bridge: 'strip' (periodic along y, force per unit width) or 'square' (L x L)",
                   choices=("strip", "square")),
        "confinement": Key("str", "topographic", "bridge: 'topographic' (pads are blocks with vertical sides) or "
                           "'chemical' (flat plates: the pad region at theta, the rest at theta_of)",
                           choices=("topographic", "chemical")),
    },
    "walls": {
        "model": Key("str", "smooth", "the solids' model: 'smooth' (a uniform continuum of density walls.density "
                     "acting through the MDPD law integrated over its volume: an ideal solid, no contact-angle "
                     "hysteresis; specular reflection at its faces) or 'particles' (frozen liquid particles at the "
                     "liquid's density, bounce-back at the faces: a rough solid with hysteresis, for unpinning "
                     "studies)", choices=("smooth", "particles")),
        "density": Key("float", 2.0, "smooth walls: number density rho_w of the continuum (with A_sw it sets the "
                       "wettability; see docs/walls.md)", positive=True),
        "friction": Key("float", 10.0, "smooth walls: friction gamma_w of the wall on the fluid (a dissipative and "
                        "random force in the solid's frame, weighted by rho_w times the integral of w_c^2 over "
                        "the solid); the default gives no slip (slip length 0.30 +- 0.14 r_c in a Poiseuille flow, as "
                        "measured in docs/walls.md, 'Friction and slip'); 0: a perfectly slipping wall", low=0.0),
    },
    "wetting": {
        "A_sw": Key("float", None, "solid-fluid amplitude A_sw of the wall (droplet, or both walls of a slit); give "
                    "this or theta", optional=True),
        "theta": Key("float", None, "contact angle of the wall in degrees (droplet, slit), turned into A_sw by the "
                     "calibration table; give this or A_sw", optional=True, low=0.0, high=180.0),
        "calibration": Key("str", None, "calibration table: a name among the shipped tables "
                           "(inputs/calibration/NAME.toml) or a path to a .toml file; by default the table of the "
                           "scene's wall model, walls.model", optional=True),
        "theta_bottom": Key("float", None, "bridge: contact angle of the bottom pad (degrees), or give A_sw_bottom",
                            optional=True, low=0.0, high=180.0),
        "theta_top": Key("float", None, "bridge: contact angle of the top pad (degrees), or give A_sw_top",
                         optional=True, low=0.0, high=180.0),
        "theta_of": Key("float", None, "bridge, chemical confinement: contact angle of the plates around the pads "
                        "(degrees), or give A_sw_of", optional=True, low=0.0, high=180.0),
        "A_sw_bottom": Key("float", None, "bridge: A_sw of the bottom pad", optional=True),
        "A_sw_top": Key("float", None, "bridge: A_sw of the top pad", optional=True),
        "A_sw_of": Key("float", None, "bridge, chemical confinement: A_sw around the pads", optional=True),
    },
    "shear": {
        "mode": Key("str", "steps", "bridge: 'steps' (quasi-static steps of du: move, equilibrate, sample), 'ramp' "
                    "(constant velocity after run.equilibration, samples binned by u), 'none' (pads at rest) or "
                    "'released' (the top pad held at shear.u0 for run.equilibration steps, then a free rigid body: "
                    "the capillary self-alignment; [pad])", choices=("steps", "ramp", "none", "released")),
        "u0": Key("float", None, "released: the offset the top pad is held at and released from", optional=True,
                  positive=True),
        "approach_velocity": Key("float", None, "released: move the held pad from u = 0 to shear.u0 at this velocity "
                                 "at the start of run.equilibration (a quasi-static approach: the bridge is built "
                                 "aligned and its contact lines follow the pad, as in a sweep), then hold it there for "
                                 "the rest; left out: the pad is placed at u0 from the start", optional=True,
                                 positive=True),
        "du": Key("float", 0.25, "displacement step (steps), or the width of the u bins (ramp)", positive=True),
        "u_end": Key("float", None, "last displacement; give this or u_end_h", optional=True, low=0.0),
        "u_end_h": Key("float", None, "last displacement as a multiple of geometry.h", optional=True, low=0.0),
        "sweep": Key("str", "forward", "steps: 'forward' (0 to u_end) or 'return' (0 to u_end and back to 0 in the "
                     "same steps: the return branch measures the hysteresis, i.e. how far the run is from "
                     "quasi-static)", choices=("forward", "return")),
        "move_velocity": Key("float", 0.1, "steps: pad velocity while it moves by du", positive=True),
        "equilibration": Key("int", 1000, "steps: steps after each move before sampling (a multiple of "
                             "output.every)", low=0),
        "sampling": Key("int", 4000, "steps: sampled steps at each u (a multiple of output.every); with "
                        "shear.target_error, the least, and what each extension adds", positive=True),
        "target_error": Key("float", None, "steps: sample each u until the standard error of its mean lateral force "
                            "(kT/r_c; the F that `dpdbridge analyze` reports: (F_top - F_bottom)/2 along x, "
                            "conservative on smooth walls, full on particle walls; block-averaged, from a converged estimate) is at most this, "
                            "shear.sampling steps at a time, up to shear.sampling_max; left out: shear.sampling steps "
                            "at every u", optional=True, positive=True),
        "sampling_max": Key("int", None, "steps, with shear.target_error: the most sampled steps at one u (a "
                            "multiple of shear.sampling); default 8 x shear.sampling", optional=True, positive=True),
        "velocity": Key("float", 0.005, "ramp: pad velocity", positive=True),
        "gap": Key("str", "fixed", "'fixed': the gap stays h (the model's hypothesis); 'free': the top pad is a "
                   "rigid body along z from the first step (mass pad.mass or pad.density), under the fluid's normal "
                   "force and shear.load (pad.load when released), so that the gap follows the bridge's vertical "
                   "equilibrium as the paper's Surface Evolver runs update h(u); the liquid's squeeze flow damps it",
                   choices=("fixed", "free")),
        "load": Key("float", 0.0, "free gap, driven pad: the normal force of the fluid on the top pad in "
                    "equilibrium (kT/r_c; > 0 pushes the pads apart; 0: a weightless pad)"),
        "contact_layer": Key("float", 1.0, "thickness of the fluid layer next to each pad in which the contact "
                             "lines are measured", positive=True),
        "break_fraction": Key("float", 0.2, "the protocol stops when a pad's wet length falls below this fraction "
                              "of L (the bridge broke or left the pad)", low=0.0, high=1.0),
    },
    "pad": {
        "mass": Key("float", None, "the top pad's mass when it is a body (shear.mode = 'released', or shear.gap = "
                    "'free'; the liquid's particles have mass 1); give this or pad.density; with a free gap and "
                    "neither, the pad's box at geometry.density", optional=True, positive=True),
        "density": Key("float", None, "the top pad's mass per volume of its box (L x width x wall_thickness); give "
                       "this or pad.mass", optional=True, positive=True),
        "mass_z": Key("float", None, "the top pad's inertia along z with a free gap, when it is not pad.mass: a "
                      "heavy released pad whose gap follows the bridge's vertical equilibrium as fast as a light "
                      "one's (a chip's vertical motion is far stiffer and faster than its sliding); left out: "
                      "pad.mass", optional=True, positive=True),
        "load": Key("float", 0.0, "released top pad: a constant force pushing it towards the bottom pad (its "
                    "weight), along -z; acts with shear.gap = 'free'", low=0.0),
        "damping": Key("float", 0.0, "top pad that is a body: a drag on it, -damping x its velocity along its free "
                       "axes (e.g. a substrate's friction); 0: none", low=0.0),
    },
    "run": {
        "steps": Key("int", None, "total number of time steps (equilibration included); for a bridge, the "
                     "protocol's length when left out (a smaller value stops the run early; `dpdbridge check` and `run` warn "
                     "when it ends before the first u-step is complete, which leaves nothing to analyse)", optional=True,
                     positive=True),
        "dt": Key("float", 0.01, "time step", positive=True),
        "seed": Key("int", 1, "random seed (initial state and thermostat)", low=0),
        "threads": Key("int", 0, "numba threads; 0: a share of the cores, all of them unless other dpdbridge runs are on the machine", low=0),
        "integrator": Key("str", "shardlow", "'shardlow': velocity Verlet + exact pairwise thermostat sweep; "
                          "'mvv': Groot-Warren modified velocity Verlet (as LAMMPS fix mvv/dpd)",
                          choices=("shardlow", "mvv")),
        "lambda": Key("float", None, "Groot-Warren lambda, 0.5 when not given (mvv only: an error with shardlow)",
                      optional=True, low=0.0, high=1.0),
        "skin": Key("float", 0.2, "neighbour-list skin (a speed setting only: the list is rebuilt before two "
                    "particles it does not pair can have moved skin closer, so it always holds every pair "
                    "within r_c)", positive=True),
        "equilibration": Key("int", 0, "steps before observables are sampled (and before the temperature "
                             "is checked)", low=0),
        "fidelity": Key("str", None, "bridge: a preset of the knobs that trade accuracy for time (see "
                        "inputs/README.md, 'Fidelity presets'); written in the scene file it fills in the knobs the "
                        "file leaves out, given with --set it beats the file's knobs (only knobs also given with --set "
                        "beat it)", optional=True,
                        choices=("draft", "standard", "publication")),
        "temperature_tolerance": Key("float", 0.2, "with a thermostat, a run stops when the kinetic temperature "
                                     "leaves kT by more than this fraction", positive=True),
    },
    "output": {
        "every": Key("int", 10, "steps between observable samples", positive=True),
        "checkpoint": Key("int", 1000, "steps between flushes of the output (observables and a resumable state)",
                          positive=True),
        "frames_every": Key("int", None, "steps between frames (positions, velocities, forces, for export-xyz, "
                            "movies and MDAnalysis) when more often than the checkpoints, which are frames too; "
                            "must divide output.checkpoint; absent: a frame at each checkpoint only. A frame is not "
                            "a checkpoint: a run resumes from its last checkpoint", optional=True, positive=True),
        "observables": Key("list[str]", ["temperature", "pressure_tensor"], "what to sample",
                           choices=tuple(OBSERVABLES)),
        "profile_bin": Key("float", 0.5, "bin width of density_profile_z and density_xz", positive=True),
        "field_every": Key("int", 100, "steps between samples of density_xz (a multiple of output.every)",
                           positive=True),
    },
}


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f'"{k}" = {toml_value(x)}' for k, x in v.items()) + " }"
    raise TypeError(type(v))


def reference_markdown():
    """The key reference, generated from SCHEMA (kept in inputs/README.md)."""
    out = []
    for section, keys in SCHEMA.items():
        out.append(f"### `[{section}]`\n")
        out.append("| key | type | default | meaning |")
        out.append("|---|---|---|---|")
        for k, key in keys.items():
            if key.default is None:
                default = "optional" if key.optional else "**required**"
            else:
                default = f"`{toml_value(key.default)}`"
            allowed = ""
            if key.choices:
                allowed = " One of " + ", ".join(f"`{c}`" for c in key.choices) + "."
            out.append(f"| `{k}` | {key.kind} | {default} | {key.doc}.{allowed} |")
        out.append("")
    out.append("Observables (`output.observables`):\n")
    for name, doc in OBSERVABLES.items():
        out.append(f"- `{name}`: {doc}")
    return "\n".join(out) + "\n"


def update_readme(path):
    """Rewrite the key reference at the end of inputs/README.md from SCHEMA."""
    path = Path(path)
    text = path.read_text()
    head = text[:text.index("## Key reference\n")]
    path.write_text(head + "## Key reference\n\n" + reference_markdown())


if __name__ == "__main__":  # python -m dpdbridge.schema inputs/README.md
    import sys
    update_readme(sys.argv[1])
