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
        "kind": Key("str", "bulk", "initial liquid: 'bulk' fills the box, 'slab' a film normal to z with two free surfaces",
                    choices=("bulk", "slab")),
        "density": Key("float", 6.05, "number density of the initial liquid", positive=True),
        "thickness": Key("float", None, "film thickness along z (slab only); 0 < thickness < Lz", optional=True, positive=True),
    },
    "run": {
        "steps": Key("int", None, "total number of time steps (equilibration included)", positive=True),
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
        "temperature_tolerance": Key("float", 0.2, "with a thermostat, a run stops when the kinetic temperature "
                                     "leaves kT by more than this fraction", positive=True),
    },
    "output": {
        "every": Key("int", 10, "steps between observable samples", positive=True),
        "checkpoint": Key("int", 1000, "steps between flushes of the output (observables and a resumable state)",
                          positive=True),
        "observables": Key("list[str]", ["temperature", "pressure_tensor"], "what to sample",
                           choices=tuple(OBSERVABLES)),
        "profile_bin": Key("float", 0.5, "bin width of density_profile_z", positive=True),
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
    return resolve(raw)


def resolve(raw):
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
    if run["equilibration"] >= run["steps"]:
        raise SceneError(f"run.equilibration: must be < run.steps ({run['steps']}), got {run['equilibration']}")
    if "potential_energy" in out["observables"] and fl["B"] != 0 and fl["density_kernel"] == "lucy":
        raise SceneError("output.observables: potential_energy has no meaning with fluid.density_kernel = 'lucy' "
                         "(the LAMMPS force is not conservative); use 'warren'")
    if "density_profile_z" in out["observables"] and out["profile_bin"] > box["size"][2] / 4:
        raise SceneError(f"output.profile_bin: must be <= Lz/4 = {box['size'][2] / 4:g}")


def dumps(scene):
    """TOML text of a resolved scene (stored in the output, read back by `parse`)."""
    lines = []
    for section, values in scene.items():
        lines.append(f"[{section}]")
        for k, v in values.items():
            if v is None:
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
