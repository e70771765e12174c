"""Scene files: TOML, validated against a schema in which every key is documented.

A scene is read, overridden with ``--set section.key=value``, checked, and resolved
into plain values with every default filled in.  Unknown keys and impossible values are
rejected with a one-line `SceneError` naming the key and what is allowed.  The schema is
the single source of the key reference in ``inputs/README.md`` (`reference_markdown`).
"""

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key and the allowed values."""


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
    "density_xz": "fluid number density averaged over y in bins of output.profile_bin along x and z, x centred on "
                  "the liquid's centre of mass (sampled every output.field_every steps)",
    "solid_forces": "per solid NAME, force_NAME and force_NAME_conservative [3]: the force of the fluid on it "
                    "(pair forces, thermostat and reflections; pair conservative forces only)",
}

# observables that need a volume filled with fluid (meaningless with solids in the box)
_BULK_ONLY = ("pressure_tensor", "pressure_tensor_conservative", "potential_energy")
SOLID_GEOMETRIES = ("droplet", "bridge")
_WALL_KEYS = ("A_sw", "theta", "theta_bottom", "theta_top", "theta_of", "A_sw_bottom", "A_sw_top", "A_sw_of")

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
                    "'bridge' a liquid bridge between two pads",
                    choices=("bulk", "slab", "droplet", "bridge")),
        "density": Key("float", 6.05, "number density of the initial liquid", positive=True),
        "thickness": Key("float", None, "film thickness along z (slab only); 0 < thickness < Lz", optional=True, positive=True),
        "radius": Key("float", None, "droplet only: the liquid's cross-section is that of a circle of this radius "
                      "(it starts as a half cylinder of radius sqrt(2) R on the wall)", optional=True,
                      positive=True),
        "initial_angle": Key("float", 90.0, "droplet only: the liquid starts as a circular cap at this contact "
                             "angle (degrees) with the area of a circle of geometry.radius", low=5.0, high=175.0),
        "wall_thickness": Key("float", 1.0, "thickness of the solids' frozen wall particles; at least fluid.r_c",
                              positive=True),
        "L": Key("float", None, "bridge: pad length along x (the shear direction)", optional=True, positive=True),
        "h": Key("float", None, "bridge: gap between the pads at u = 0", optional=True, positive=True),
        "width": Key("float", None, "bridge, strip pads: width W along y, which must equal Ly (the strip is periodic "
                     "along y); may be left out", optional=True, positive=True),
        "pad": Key("str", "strip", "bridge: 'strip' (periodic along y, force per unit width) or 'square' (L x L)",
                   choices=("strip", "square")),
        "confinement": Key("str", "topographic", "bridge: 'topographic' (pads are blocks with vertical sides) or "
                           "'chemical' (flat plates: the pad region at theta, the rest at theta_of)",
                           choices=("topographic", "chemical")),
    },
    "wetting": {
        "A_sw": Key("float", None, "solid-fluid amplitude A_sw of the wall (droplet); give this or theta",
                    optional=True),
        "theta": Key("float", None, "contact angle of the wall in degrees (droplet), turned into A_sw by the "
                     "calibration table; give this or A_sw", optional=True, low=0.0, high=180.0),
        "calibration": Key("str", "default", "calibration table: a name in inputs/calibration/ or a path to a "
                           ".toml file"),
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
                    "(constant velocity after run.equilibration, samples binned by u) or 'none' (pads at rest)",
                    choices=("steps", "ramp", "none")),
        "du": Key("float", 0.25, "displacement step (steps), or the width of the u bins (ramp)", positive=True),
        "u_end": Key("float", None, "last displacement; give this or u_end_h", optional=True, low=0.0),
        "u_end_h": Key("float", None, "last displacement as a multiple of geometry.h", optional=True, low=0.0),
        "sweep": Key("str", "forward", "steps: 'forward' (0 to u_end) or 'return' (0 to u_end and back to 0 in the "
                     "same steps: the return branch measures the hysteresis, i.e. how far the run is from "
                     "quasi-static)", choices=("forward", "return")),
        "move_velocity": Key("float", 0.1, "steps: pad velocity while it moves by du", positive=True),
        "equilibration": Key("int", 1000, "steps: steps after each move before sampling (a multiple of "
                             "output.every)", low=0),
        "sampling": Key("int", 4000, "steps: sampled steps at each u (a multiple of output.every)", positive=True),
        "velocity": Key("float", 0.005, "ramp: pad velocity", positive=True),
        "gap": Key("str", "fixed", "'fixed': the gap stays h (the model's assumption); 'free' (steps only): after "
                   "each stage the top pad moves in z, during the next move, by shear.gap_compliance x (mean normal "
                   "force - shear.load), at most h/20, as the paper's Surface Evolver runs update h(u)",
                   choices=("fixed", "free")),
        "load": Key("float", 0.0, "free gap: the normal force on the top pad to reach (kT/r_c; > 0 pushes the "
                    "pads apart)"),
        "gap_compliance": Key("float", None, "free gap: gap change per unit of normal-force excess (r_c^2/kT); "
                              "default h^2 / (8 gamma L W), gamma = 7.5 (the default liquid's surface tension)",
                              optional=True, positive=True),
        "contact_layer": Key("float", 1.0, "thickness of the fluid layer next to each pad in which the contact "
                             "lines are measured", positive=True),
        "break_fraction": Key("float", 0.2, "the protocol stops when a pad's wet length falls below this fraction "
                              "of L (the bridge broke or left the pad)", low=0.0, high=1.0),
    },
    "run": {
        "steps": Key("int", None, "total number of time steps (equilibration included); for a bridge, the "
                     "protocol's length when left out (a smaller value stops the run early)", optional=True,
                     positive=True),
        "dt": Key("float", 0.01, "time step", positive=True),
        "seed": Key("int", 1, "random seed (initial state and thermostat)", low=0),
        "threads": Key("int", 0, "numba threads; 0: all cores", low=0),
        "integrator": Key("str", "shardlow", "'shardlow': velocity Verlet + exact pairwise thermostat sweep; "
                          "'mvv': Groot-Warren modified velocity Verlet (as LAMMPS fix mvv/dpd)",
                          choices=("shardlow", "mvv")),
        "lambda": Key("float", None, "Groot-Warren lambda, 0.5 when not given (mvv only: an error with shardlow)",
                      optional=True, low=0.0, high=1.0),
        "skin": Key("float", 0.3, "neighbour-list skin", positive=True),
        "equilibration": Key("int", 0, "steps before observables are sampled (and before the temperature "
                             "is checked)", low=0),
        "fidelity": Key("str", None, "bridge: a preset of the knobs that trade accuracy for time (see "
                        "inputs/README.md, 'Fidelity presets'); keys given explicitly override it", optional=True,
                        choices=("draft", "standard", "publication")),
        "temperature_tolerance": Key("float", 0.2, "with a thermostat, a run stops when the kinetic temperature "
                                     "leaves kT by more than this fraction", positive=True),
    },
    "output": {
        "every": Key("int", 10, "steps between observable samples", positive=True),
        "checkpoint": Key("int", 1000, "steps between flushes of the output (observables and a resumable state)",
                          positive=True),
        "observables": Key("list[str]", ["temperature", "pressure_tensor"], "what to sample",
                           choices=tuple(OBSERVABLES)),
        "profile_bin": Key("float", 0.5, "bin width of density_profile_z and density_xz", positive=True),
        "field_every": Key("int", 100, "steps between samples of density_xz (a multiple of output.every)",
                           positive=True),
    },
}


def _type_ok(kind, v):
    if kind == "float":
        return isinstance(v, (int, float)) and not isinstance(v, bool)
    if kind == "int":
        return isinstance(v, int) and not isinstance(v, bool)
    if kind == "bool":
        return isinstance(v, bool)
    if kind == "str":
        return isinstance(v, str)
    if kind == "list[float]":
        return isinstance(v, list) and all(_type_ok("float", x) for x in v)
    if kind == "list[str]":
        return isinstance(v, list) and all(isinstance(x, str) for x in v)
    if kind == "A":
        return _type_ok("float", v) or (isinstance(v, dict) and all(_type_ok("float", x) for x in v.values()))
    raise AssertionError(kind)


_KIND_WORDS = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "a string",
               "list[float]": "a list of numbers", "list[str]": "a list of strings",
               "A": "a number or a table of pair values"}


def _check_value(name, key, v):
    if not _type_ok(key.kind, v):
        raise SceneError(f"{name}: expected {_KIND_WORDS[key.kind]}, got {v!r}")
    values = v if isinstance(v, list) else list(v.values()) if isinstance(v, dict) else [v]
    if key.length is not None and len(values) != key.length:
        raise SceneError(f"{name}: expected {key.length} values, got {len(values)}")
    for x in values:
        if key.choices and x not in key.choices:
            raise SceneError(f"{name}: {x!r} is not one of {', '.join(map(repr, key.choices))}")
        if key.kind in ("float", "int", "list[float]", "A"):
            if not math.isfinite(x):
                raise SceneError(f"{name}: must be finite, got {x!r}")
            if key.kind == "int" and not abs(x) < 2 ** 62:
                raise SceneError(f"{name}: must be below 2**62, got {x!r}")
            if key.positive and not x > 0:
                raise SceneError(f"{name}: must be > 0, got {x!r}")
            if key.low is not None and not x >= key.low:
                raise SceneError(f"{name}: must be >= {key.low:g}, got {x!r}")
            if key.high is not None and not x <= key.high:
                raise SceneError(f"{name}: must be <= {key.high:g}, got {x!r}")


# a wall is given by A_sw or by theta: an override of one drops the other
_WALL_ALTERNATIVES = {"A_sw": "theta", "theta": "A_sw", "A_sw_bottom": "theta_bottom",
                      "theta_bottom": "A_sw_bottom", "A_sw_top": "theta_top", "theta_top": "A_sw_top",
                      "A_sw_of": "theta_of", "theta_of": "A_sw_of"}


def parse_override(text):
    """'section.key=value' -> (section, key, value); the value is read as TOML, else a string."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected KEY=VALUE, e.g. run.dt=0.005")
    dotted, raw = text.split("=", 1)
    parts = dotted.strip().split(".")
    if len(parts) != 2 or not all(parts):
        raise SceneError(f"--set {text!r}: the key must be section.key, e.g. run.dt")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return parts[0], parts[1], value


def load_text(path):
    path = Path(path)
    try:
        return path.read_text()
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except OSError as e:
        raise SceneError(f"{path}: cannot read: {e.strerror}") from None


def parse(text, origin="scene", overrides=()):
    """Parse TOML text, apply overrides, check and fill defaults; returns a nested dict."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{origin}: invalid TOML: {e}") from None
    for o in overrides:
        section, key, value = parse_override(o) if isinstance(o, str) else o
        raw.setdefault(section, {})
        if not isinstance(raw[section], dict):
            raise SceneError(f"{section}: must be a table")
        raw[section][key] = value
        if section == "wetting" and key in _WALL_ALTERNATIVES:  # A_sw replaces theta, and back
            raw[section].pop(_WALL_ALTERNATIVES[key], None)
    return resolve(raw)


# run.fidelity: the knob values of each preset (measured error and cost: README, "What
# accuracy costs"); a key given in the scene wins over its preset value
PRESETS = {
    "draft": {"shear": {"sampling": 1000, "equilibration": 200}, "run": {"dt": 0.02}},
    "standard": {"shear": {"sampling": 5000, "equilibration": 500}, "run": {"dt": 0.01}},
    "publication": {"shear": {"sampling": 15000, "equilibration": 1000}, "run": {"dt": 0.01}},
}


def _apply_preset(raw):
    run = raw.get("run")
    if not isinstance(run, dict) or run.get("fidelity") is None:
        return raw
    name = run["fidelity"]
    if name not in PRESETS:
        raise SceneError(f"run.fidelity: {name!r} is not one of {', '.join(map(repr, PRESETS))}")
    raw = copy.deepcopy(raw)
    for section, values in PRESETS[name].items():
        sec = raw.setdefault(section, {})
        if not isinstance(sec, dict):
            raise SceneError(f"{section}: must be a table [{section}]")
        for k, v in values.items():
            sec.setdefault(k, v)
    return raw


def resolve(raw):
    raw = _apply_preset(raw)
    scene = {}
    for section in raw:
        if section not in SCHEMA:
            raise SceneError(f"[{section}]: unknown section; known: {', '.join(SCHEMA)}")
        if not isinstance(raw[section], dict):
            raise SceneError(f"{section}: must be a table [{section}]")
    for section, keys in SCHEMA.items():
        given = raw.get(section, {})
        for k in given:
            if k not in keys:
                raise SceneError(f"{section}.{k}: unknown key; known in [{section}]: {', '.join(keys)}")
        out = {}
        for k, key in keys.items():
            name = f"{section}.{k}"
            if k in given:
                v = given[k]
                _check_value(name, key, v)
                out[k] = copy.deepcopy(v)
            elif key.default is None and not key.optional:
                raise SceneError(f"{name}: required key is missing")
            else:
                out[k] = copy.deepcopy(key.default)
        scene[section] = out
    _check_relations(scene)
    return scene


def pair_matrix(fluid, k="A"):
    """The matrix of a per-pair key (fluid.A by default), naming a missing or unknown pair."""
    species = fluid["species"]
    ns = len(species)
    A = fluid[k]
    if not isinstance(A, dict):
        return np.full((ns, ns), float(A))
    M = np.full((ns, ns), np.nan)
    for pair, value in A.items():
        names = pair.split("-")
        if len(names) != 2 or any(n not in species for n in names):
            raise SceneError(f"fluid.{k}: pair {pair!r} must be 'a-b' with a, b among {species}")
        a, b = (species.index(n) for n in names)
        if not np.isnan(M[a, b]) and M[a, b] != value:
            raise SceneError(f"fluid.{k}: pair {pair!r} given twice with different values")
        M[a, b] = M[b, a] = float(value)
    missing = [f"{species[a]}-{species[b]}" for a in range(ns) for b in range(a, ns) if np.isnan(M[a, b])]
    if missing:
        raise SceneError(f"fluid.{k}: missing pair(s) {', '.join(missing)}")
    return M


def _uniform_pair_value(fluid, k):
    """B and r_d must be one value for every species pair (Warren, PRE 68, 066702)."""
    if not isinstance(fluid[k], dict):
        return float(fluid[k])
    M = pair_matrix(fluid, k)
    species = fluid["species"]
    ref = M[0, 0]
    for a in range(len(species)):
        for b in range(a, len(species)):
            if M[a, b] != ref:
                raise SceneError(
                    f"fluid.{k}: must be the same for every species pair (otherwise the many-body force is not "
                    f"conservative): pair '{species[a]}-{species[b]}' has {M[a, b]:g}, "
                    f"'{species[0]}-{species[0]}' has {ref:g}")
    return float(ref)


def _check_relations(scene):
    fl, box, geo, run, out = (scene[s] for s in ("fluid", "box", "geometry", "run", "output"))
    if len(set(fl["species"])) != len(fl["species"]) or not fl["species"]:
        raise SceneError(f"fluid.species: names must be unique and at least one, got {fl['species']}")
    pair_matrix(fl)
    for k in ("B", "r_d"):
        fl[k] = _uniform_pair_value(fl, k)
    if fl["r_d"] > fl["r_c"]:
        raise SceneError(f"fluid.r_d: must be <= fluid.r_c ({fl['r_c']:g}), got {fl['r_d']:g}")
    rlist = fl["r_c"] + run["skin"]
    for d, axis in enumerate("xyz"):
        if box["size"][d] < 3 * rlist:
            raise SceneError(f"box.size: L{axis} = {box['size'][d]:g} is too small for the cutoff: "
                             f"needs >= 3 (r_c + run.skin) = {3 * rlist:g}")
    filled = float(np.prod(box["size"]))
    if geo["kind"] == "slab":
        t = geo["thickness"]
        if t is None:
            raise SceneError("geometry.thickness: required for geometry.kind = 'slab'")
        gap = 2 * rlist
        if t > box["size"][2] - gap:
            raise SceneError(f"geometry.thickness: must leave a vapour gap of at least 2 (r_c + run.skin) = {gap:g}: "
                             f"at most Lz - {gap:g} = {box['size'][2] - gap:g}, got {t:g}")
        filled *= t / box["size"][2]
    elif geo["thickness"] is not None:
        raise SceneError(f"geometry.thickness: only for geometry.kind = 'slab', not {geo['kind']!r}")
    if round(geo["density"] * filled) < 2:
        raise SceneError(f"geometry.density: {geo['density']:g} puts fewer than 2 particles in the box")
    if run["integrator"] == "mvv" and run["lambda"] is None:
        run["lambda"] = 0.5
    elif run["integrator"] != "mvv" and run["lambda"] is not None:
        raise SceneError(f"run.lambda: only used by run.integrator = 'mvv', not {run['integrator']!r}; leave it out")
    if run["steps"] is None and geo["kind"] != "bridge":
        raise SceneError("run.steps: required key is missing")
    if run["steps"] is not None and run["equilibration"] >= run["steps"]:
        raise SceneError(f"run.equilibration: must be < run.steps ({run['steps']}), got {run['equilibration']}")
    if "potential_energy" in out["observables"] and fl["B"] != 0 and fl["density_kernel"] == "lucy":
        raise SceneError("output.observables: potential_energy has no meaning with fluid.density_kernel = 'lucy' "
                         "(the LAMMPS force is not conservative); use 'warren'")
    if "density_profile_z" in out["observables"] and out["profile_bin"] > box["size"][2] / 4:
        raise SceneError(f"output.profile_bin: must be <= Lz/4 = {box['size'][2] / 4:g}")
    if out["field_every"] % out["every"]:
        raise SceneError(f"output.field_every: must be a multiple of output.every ({out['every']}), "
                         f"got {out['field_every']}")
    _check_solids(scene, rlist)


def _check_solids(scene, rlist):
    fl, box, geo, wet, out = (scene[s] for s in ("fluid", "box", "geometry", "wetting", "output"))
    kind = geo["kind"]
    if kind != "bridge":
        for k, v in scene["shear"].items():
            if k in ("u_end", "u_end_h") and v is not None:
                raise SceneError(f"shear.{k}: only for geometry.kind = 'bridge'")
        for k in ("L", "h", "width"):
            if geo[k] is not None:
                raise SceneError(f"geometry.{k}: only for geometry.kind = 'bridge'")
    if kind not in SOLID_GEOMETRIES:
        for k in _WALL_KEYS:
            if wet[k] is not None:
                raise SceneError(f"wetting.{k}: only for a geometry with solids ({', '.join(SOLID_GEOMETRIES)}), "
                                 f"not {kind!r}")
        for name in ("density_xz", "solid_forces"):
            if name in out["observables"]:
                raise SceneError(f"output.observables: {name} needs solids (geometry.kind droplet), not {kind!r}")
        return
    bad = [o for o in out["observables"] if o in _BULK_ONLY]
    if bad:
        raise SceneError(f"output.observables: {', '.join(bad)} need(s) a box filled with fluid; with solids use "
                         "temperature, kinetic_energy, momentum, density_xz, solid_forces")
    if geo["wall_thickness"] < fl["r_c"]:
        raise SceneError(f"geometry.wall_thickness: must be >= fluid.r_c = {fl['r_c']:g} (a thinner wall lets the "
                         f"fluid see through it), got {geo['wall_thickness']:g}")
    if out["checkpoint"] % out["every"]:
        raise SceneError(f"output.checkpoint: must be a multiple of output.every ({out['every']}) with solids, so "
                         f"that a resumed run samples the solids' forces as the straight run does")
    fl["solid_A"] = {}
    if kind == "droplet":
        if geo["radius"] is None:
            raise SceneError("geometry.radius: required for geometry.kind = 'droplet'")
        R, t = geo["radius"], geo["wall_thickness"]
        Lx, Ly, Lz = box["size"]
        if Lx < 2 * R + 2 * rlist:
            raise SceneError(f"geometry.radius: the droplet (2R = {2 * R:g}) needs Lx >= 2R + 2 (r_c + skin) = "
                             f"{2 * R + 2 * rlist:g}")
        th = math.radians(geo["initial_angle"])
        r = R * math.sqrt(math.pi / (th - math.sin(th) * math.cos(th)))
        width = 2 * (r if th >= math.pi / 2 else r * math.sin(th))
        height = r * (1 - math.cos(th))
        if Lx < width + 2 * rlist or Lz < t + height + 2 * rlist:
            raise SceneError(f"geometry.radius: the droplet starts as a cap {width:.3g} wide and {height:.3g} high "
                             f"(geometry.initial_angle = {geo['initial_angle']:g}), which needs Lx >= "
                             f"{width + 2 * rlist:.3g} and Lz >= {t + height + 2 * rlist:.3g}; got {Lx:g} x {Lz:g}")
        fl["solid_A"]["wall"] = wall_amplitude(scene, "A_sw", "theta")
    elif kind == "bridge":
        _check_bridge(scene, rlist)


def _check_bridge(scene, rlist):
    fl, box, geo, wet, sh, run, out = (scene[s] for s in ("fluid", "box", "geometry", "wetting", "shear", "run",
                                                           "output"))
    for k in ("L", "h"):
        if geo[k] is None:
            raise SceneError(f"geometry.{k}: required for geometry.kind = 'bridge'")
    L, h, t = geo["L"], geo["h"], geo["wall_thickness"]
    Lx, Ly, Lz = box["size"]
    if h < 2 * fl["r_c"]:
        raise SceneError(f"geometry.h: a gap of {h:g} is below the smallest the model resolves, 2 r_c = "
                         f"{2 * fl['r_c']:g} (the liquid would be all interface; the two pads would see each other)")
    if geo["pad"] == "strip":
        if geo["width"] is not None and abs(geo["width"] - Ly) > 1e-9:
            raise SceneError(f"geometry.width: a strip is periodic along y, so its width is Ly = {Ly:g}, got "
                             f"{geo['width']:g}")
    elif geo["width"] is not None:
        raise SceneError("geometry.width: only for geometry.pad = 'strip' (square pads are L x L)")
    for k in ("A_sw", "theta"):
        if wet[k] is not None:
            raise SceneError(f"wetting.{k}: a bridge has theta_bottom, theta_top (or A_sw_bottom, A_sw_top)")
    if sh["u_end"] is not None and sh["u_end_h"] is not None:
        raise SceneError("shear: give one of u_end and u_end_h")
    u_end = sh["u_end"] if sh["u_end"] is not None else (sh["u_end_h"] or 0.0) * h
    if sh["mode"] != "none" and u_end <= 0:
        raise SceneError("shear.u_end: give the last displacement (shear.u_end or shear.u_end_h), or "
                         "shear.mode = 'none'")
    if sh["mode"] == "none":
        u_end = 0.0
    sh["u_end_resolved"] = u_end
    if sh["gap"] == "free" and sh["mode"] != "steps":
        raise SceneError(f"shear.gap: 'free' needs shear.mode = 'steps' (the gap is updated between stages), "
                         f"not {sh['mode']!r}")
    if sh["sweep"] == "return" and sh["mode"] != "steps":
        raise SceneError(f"shear.sweep: 'return' needs shear.mode = 'steps', not {sh['mode']!r}")
    if sh["gap"] == "fixed":
        for k in ("gap_compliance",):
            if sh[k] is not None:
                raise SceneError(f"shear.{k}: only for shear.gap = 'free'")
    margin = 2 * rlist + 0.5 * h
    need_x = L + u_end + 2 * margin
    if Lx < need_x:
        raise SceneError(f"box.size: Lx = {Lx:g} is too short for the pads and the shear: needs >= L + u_end + "
                         f"2 (2 (r_c + skin) + h/2) = {need_x:g}")
    if geo["pad"] == "square" and Ly < L + 2 * margin:
        raise SceneError(f"box.size: Ly = {Ly:g} is too short for square pads: needs >= L + 2 (2 (r_c + skin) + h/2) = "
                         f"{L + 2 * margin:g}")
    need_z = h + 2 * t + 4 * rlist
    if Lz < need_z:
        raise SceneError(f"box.size: Lz = {Lz:g} is too short: needs >= h + 2 wall_thickness + 4 (r_c + skin) = "
                         f"{need_z:g}")
    if run["equilibration"] % out["every"]:
        raise SceneError(f"run.equilibration: must be a multiple of output.every ({out['every']}) for a bridge")
    for k in ("equilibration", "sampling"):
        if sh[k] % out["every"]:
            raise SceneError(f"shear.{k}: must be a multiple of output.every ({out['every']})")
    fl["solid_A"]["bottom"] = wall_amplitude(scene, "A_sw_bottom", "theta_bottom")
    fl["solid_A"]["top"] = wall_amplitude(scene, "A_sw_top", "theta_top")
    if geo["confinement"] == "chemical":
        fl["solid_A"]["bottom_of"] = fl["solid_A"]["top_of"] = wall_amplitude(scene, "A_sw_of", "theta_of")
    else:
        for k in ("A_sw_of", "theta_of"):
            if wet[k] is not None:
                raise SceneError(f"wetting.{k}: only for geometry.confinement = 'chemical'")


def wall_amplitude(scene, a_key, theta_key):
    """A_sw of a wall from wetting.<a_key> or, through the calibration table, wetting.<theta_key>."""
    from . import calibration

    wet = scene["wetting"]
    a, th = wet[a_key], wet[theta_key]
    if (a is None) == (th is None):
        raise SceneError(f"wetting: give exactly one of {a_key} and {theta_key}")
    if a is not None:
        return float(a)
    try:
        table = calibration.load(wet["calibration"])
        table.check_liquid(scene["fluid"])
        return table.a_sw(th)
    except calibration.CalibrationError as e:
        raise SceneError(f"wetting.{theta_key}: {e}") from None


def species_table(scene):
    """(names, A matrix) of the fluid's species followed by the solids' wall species; a
    wall species meets every fluid species with its A_sw and other walls with 0 (wall
    particles are never paired with each other)."""
    fl = scene["fluid"]
    names = list(fl["species"]) + list(fl.get("solid_A", {}))
    A = np.zeros((len(names), len(names)))
    nf = len(fl["species"])
    A[:nf, :nf] = pair_matrix(fl)
    for k, a in enumerate(fl.get("solid_A", {}).values()):
        A[:nf, nf + k] = A[nf + k, :nf] = a
    return names, A


def dumps(scene):
    """TOML text of a resolved scene (stored in the output, read back by `parse`)."""
    lines = []
    for section, values in scene.items():
        lines.append(f"[{section}]")
        for k, v in values.items():
            if v is None or (section, k) in (("fluid", "solid_A"), ("shear", "u_end_resolved")):  # derived
                continue
            lines.append(f"{k} = {_toml_value(v)}")
        lines.append("")
    return "\n".join(lines)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f'"{k}" = {_toml_value(x)}' for k, x in v.items()) + " }"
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
                default = f"`{_toml_value(key.default)}`"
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


if __name__ == "__main__":  # python -m dpdbridge.scene inputs/README.md
    import sys
    update_readme(sys.argv[1])
