"""Scene files: TOML read, overridden with ``--set section.key=value``, checked against
the schema (`dpdbridge.schema`) and its relations, with every default filled in.

`parse` is where a scene is resolved: the TOML tables (and the overrides and the
fidelity preset, which act on them) become a `Scene` of frozen sections, one per
section of the schema (`Fluid`, `Box`, `Geometry`, `Walls`, `Wetting`, `Shear`, `Pad`,
`Run`, `Output`), whose fields are generated from the schema's keys: ``scene.shear.du``.
A key that is a Python keyword takes an underscore (``run.lambda`` is
``scene.run.lambda_``); lists are tuples.  A section also reads as the table it was
resolved from (``scene["run"]["lambda"]``, `Section.items`): for code that has a key's
name in hand (`dumps`, messages) and for the readers of a stored scene's text.

Unknown keys and impossible values are rejected with a one-line `SceneError` naming the
key and what is allowed.  A parsed scene holds only what its file says (and the
defaults): values derived from it with the help of other files, such as a wall's A_sw
from its contact angle through a calibration table, are resolved once by
`dpdbridge.derived` and stored with the run.
"""

import copy
import dataclasses
import keyword
import math
import tomllib
from pathlib import Path

import numpy as np

from .errors import SceneError
from .schema import SCHEMA, toml_value


# observables that need a volume filled with fluid (meaningless with solids in the box)
_BULK_ONLY = ("pressure_tensor", "pressure_tensor_conservative", "potential_energy")
SOLID_GEOMETRIES = ("droplet", "bridge", "slit")
_WALL_KEYS = ("A_sw", "theta", "theta_bottom", "theta_top", "theta_of", "A_sw_bottom", "A_sw_top", "A_sw_of")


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


class Section:
    """One section of a resolved scene: a frozen dataclass whose fields are its schema's
    keys (`SECTIONS`), read as attributes, or by the key's name as in the TOML table."""

    def __getitem__(self, key):
        for f in dataclasses.fields(self):
            if f.metadata["key"] == key:
                return getattr(self, f.name)
        raise KeyError(key)

    def items(self):
        """(key, value) in the schema's order, the keys named as in the TOML table."""
        return [(f.metadata["key"], getattr(self, f.name)) for f in dataclasses.fields(self)]


_TYPES = {"float": float, "int": int, "bool": bool, "str": str, "list[float]": tuple[float, ...],
          "list[str]": tuple[str, ...], "A": float | dict}


def _section(name):
    """The frozen dataclass of SCHEMA[name]: a field per key, in the schema's order."""
    keys = SCHEMA[name]
    fields = [(k + "_" if keyword.iskeyword(k) else k,
               _TYPES[key.kind] if key.default is not None else _TYPES[key.kind] | None,
               dataclasses.field(metadata={"key": k})) for k, key in keys.items()]
    cls = dataclasses.make_dataclass(name.title(), fields, bases=(Section,), frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = f"The [{name}] section of a resolved scene (dpdbridge.schema.SCHEMA[{name!r}])."
    return cls


SECTIONS = {name: _section(name) for name in SCHEMA}
Fluid, Box, Geometry, Walls, Wetting, Shear, Pad, Run, Output = SECTIONS.values()


@dataclasses.dataclass(frozen=True)
class Scene:
    """A resolved scene (`parse`): its sections, each with every key of the schema, the
    defaults filled in and the relations between keys checked."""

    fluid: Fluid
    box: Box
    geometry: Geometry
    walls: Walls
    wetting: Wetting
    shear: Shear
    pad: Pad
    run: Run
    output: Output

    def __getitem__(self, name):
        if name not in SECTIONS:
            raise KeyError(name)
        return getattr(self, name)

    def items(self):
        """(section name, Section) in the schema's order."""
        return [(name, getattr(self, name)) for name in SECTIONS]


if [(f.name, f.type) for f in dataclasses.fields(Scene)] != list(SECTIONS.items()):
    raise AssertionError(f"Scene's fields are not the sections of the schema, {', '.join(SCHEMA)}")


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


def read_toml(path, error, missing):
    """The TOML file at `path` as a dict; `error` (an exception type) with the message
    `missing` when there is no such file, or naming the file when it is not TOML."""
    try:
        return tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise error(missing) from None
    except tomllib.TOMLDecodeError as e:
        raise error(f"{path}: invalid TOML: {e}") from None


def load_text(path):
    path = Path(path)
    try:
        return path.read_text()
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except OSError as e:
        raise SceneError(f"{path}: cannot read: {e.strerror}") from None


def parse(text, origin="scene", overrides=()):
    """Parse TOML text, apply overrides, check and fill defaults; returns the `Scene`.

    A fidelity preset (run.fidelity) given as an override beats the knobs the text
    writes, but not those given as overrides too; one the text writes fills in only the
    knobs the text leaves out (see `_apply_preset`)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{origin}: invalid TOML: {e}") from None
    overridden = set()
    for o in overrides:
        section, key, value = parse_override(o) if isinstance(o, str) else o
        raw.setdefault(section, {})
        if not isinstance(raw[section], dict):
            raise SceneError(f"{section}: must be a table")
        raw[section][key] = value
        overridden.add((section, key))
        if section == "wetting" and key in _WALL_ALTERNATIVES:  # A_sw replaces theta, and back
            raw[section].pop(_WALL_ALTERNATIVES[key], None)
    keep = overridden if ("run", "fidelity") in overridden else None
    return resolve(_apply_preset(raw, keep))


# run.fidelity: the knob values of each preset (measured error and cost: docs/accuracy.md)
PRESETS = {
    "draft": {"shear": {"sampling": 1000, "equilibration": 200}, "run": {"dt": 0.02}},
    "standard": {"shear": {"sampling": 5000, "equilibration": 500}, "run": {"dt": 0.01}},
    "publication": {"shear": {"sampling": 15000, "equilibration": 1000}, "run": {"dt": 0.01}},
}


def of_run(h5, path):
    """The resolved scene a run file stores (the text in /parameters' `scene`), its errors
    naming the file: `h5` an open run (`output.open_run`), `path` its name."""
    return parse(str(h5["parameters"].attrs["scene"]), origin=f"{path}:/parameters/scene")


def _apply_preset(raw, keep=None):
    """raw with run.fidelity's knobs filled in.  keep=None (the preset is the scene file's
    own): only the knobs the file leaves out, so the file's explicit keys win.  keep = the
    set of (section, key) given as overrides (the preset was asked for on the command
    line, where a user asking for a draft means a draft): every knob but those in keep."""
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
            if keep is None:
                sec.setdefault(k, v)
            elif (section, k) not in keep:
                sec[k] = v
    return raw


def _frozen(v):
    """A key's value as a section holds it: a list as a tuple, a table copied."""
    if isinstance(v, list):
        return tuple(v)
    return copy.deepcopy(v)


def resolve(raw):
    """The Scene of raw TOML tables (overrides and preset applied): every key checked
    against the schema, the defaults filled in, then the relations between keys."""
    sections = {}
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
        values = []
        for k, key in keys.items():
            name = f"{section}.{k}"
            if k in given:
                v = given[k]
                _check_value(name, key, v)
                values.append(_frozen(v))
            elif key.default is None and not key.optional:
                raise SceneError(f"{name}: required key is missing")
            else:
                values.append(_frozen(key.default))
        sections[section] = SECTIONS[section](*values)
    return _check_relations(_settled(Scene(**sections)))


def pair_matrix(fluid, k="A"):
    """The matrix of a per-pair key (fluid.A by default), naming a missing or unknown pair."""
    species = fluid.species
    ns = len(species)
    A = fluid[k]
    if not isinstance(A, dict):
        return np.full((ns, ns), float(A))
    M = np.full((ns, ns), np.nan)
    for pair, value in A.items():
        names = pair.split("-")
        if len(names) != 2 or any(n not in species for n in names):
            raise SceneError(f"fluid.{k}: pair {pair!r} must be 'a-b' with a, b among {list(species)}")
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
    species = fluid.species
    ref = M[0, 0]
    for a in range(len(species)):
        for b in range(a, len(species)):
            if M[a, b] != ref:
                raise SceneError(
                    f"fluid.{k}: must be the same for every species pair (otherwise the many-body force is not "
                    f"conservative): pair '{species[a]}-{species[b]}' has {M[a, b]:g}, "
                    f"'{species[0]}-{species[0]}' has {ref:g}")
    return float(ref)


def _settled(scene):
    """The scene with the values its keys leave open settled: fluid.B and fluid.r_d as one
    number (a per-pair table must agree on every pair), run.lambda 0.5 for mvv when not
    given.  The species and the pair tables are checked here."""
    fl, run = scene.fluid, scene.run
    if len(set(fl.species)) != len(fl.species) or not fl.species:
        raise SceneError(f"fluid.species: names must be unique and at least one, got {list(fl.species)}")
    pair_matrix(fl)
    fl = dataclasses.replace(fl, B=_uniform_pair_value(fl, "B"), r_d=_uniform_pair_value(fl, "r_d"))
    if run.integrator == "mvv" and run.lambda_ is None:
        run = dataclasses.replace(run, lambda_=0.5)
    return dataclasses.replace(scene, fluid=fl, run=run)


def _check_relations(scene):
    """The scene, when the relations between its keys hold; else a SceneError naming the key."""
    fl, box, geo, run, out = scene.fluid, scene.box, scene.geometry, scene.run, scene.output
    if fl.r_d > fl.r_c:
        raise SceneError(f"fluid.r_d: must be <= fluid.r_c ({fl.r_c:g}), got {fl.r_d:g}")
    rlist = fl.r_c + run.skin
    space = room(fl, run)
    for d, axis in enumerate("xyz"):
        if box.size[d] < 3 * rlist:
            raise SceneError(f"box.size: L{axis} = {box.size[d]:g} is too small for the cutoff: "
                             f"needs >= 3 (r_c + run.skin) = {3 * rlist:g}")
    filled = float(np.prod(box.size))
    if geo.kind == "slit":
        filled = 0.0 if geo.h is None else box.size[0] * box.size[1] * geo.h
    elif geo.kind == "slab":
        t = geo.thickness
        if t is None:
            raise SceneError("geometry.thickness: required for geometry.kind = 'slab'")
        gap = 2 * space
        if t > box.size[2] - gap:
            raise SceneError(f"geometry.thickness: must leave a vapour gap of at least 2 {ROOM} = {gap:g}: "
                             f"at most Lz - {gap:g} = {box.size[2] - gap:g}, got {t:g}")
        filled *= t / box.size[2]
    elif geo.thickness is not None and geo.kind != "slit":
        raise SceneError(f"geometry.thickness: only for geometry.kind = 'slab' or 'slit', not {geo.kind!r}")
    if round(geo.density * filled) < 2:
        raise SceneError(f"geometry.density: {geo.density:g} puts fewer than 2 particles in the box")
    if run.integrator != "mvv" and run.lambda_ is not None:
        raise SceneError(f"run.lambda: only used by run.integrator = 'mvv', not {run.integrator!r}; leave it out")
    if run.steps is None and geo.kind != "bridge":
        raise SceneError("run.steps: required key is missing")
    if run.steps is not None and run.equilibration >= run.steps:
        # said, not scaled: an equilibration changed behind the user's back would make the
        # stored scene disagree with the file they wrote
        every = out.every
        half = max(every, run.steps // 2 // every * every)
        raise SceneError(f"run.equilibration: must be < run.steps ({run.steps}), got {run.equilibration} (the "
                         f"run would end before its first sample): set run.steps above {run.equilibration} "
                         f"(--steps) or lower the equilibration, e.g. --set run.equilibration={half}")
    if "potential_energy" in out.observables and fl.B != 0 and fl.density_kernel == "lucy":
        raise SceneError("output.observables: potential_energy has no meaning with fluid.density_kernel = 'lucy' "
                         "(the LAMMPS force is not conservative); use 'warren'")
    if "density_profile_z" in out.observables and out.profile_bin > box.size[2] / 4:
        raise SceneError(f"output.profile_bin: must be <= Lz/4 = {box.size[2] / 4:g}")
    if out.frames_every is not None and out.checkpoint % out.frames_every:
        raise SceneError(f"output.frames_every: must divide output.checkpoint ({out.checkpoint}), so that frames "
                         f"come at even steps; got {out.frames_every}")
    if out.field_every % out.every:
        raise SceneError(f"output.field_every: must be a multiple of output.every ({out.every}), "
                         f"got {out.field_every}")
    _check_solids(scene, space)
    return scene


# The skin the solids are built with, whatever run.skin (a speed setting that must not
# change them): the room kept around solids, films and droplets is r_c + max(run.skin,
# BUILD_SKIN), so for any run.skin up to 0.3 the solids sit where a skin of 0.3 puts
# them; and the particle walls' liquid sample runs its list with it (wall_particles).
BUILD_SKIN = 0.3
ROOM = f"(r_c + max(run.skin, {BUILD_SKIN:g}))"


def room(fluid, run):
    """r_c + max(run.skin, BUILD_SKIN): the room kept around solids and films."""
    return fluid.r_c + max(run.skin, BUILD_SKIN)


def _check_solids(scene, space):
    fl, box, geo, wet, out = scene.fluid, scene.box, scene.geometry, scene.wetting, scene.output
    kind = geo.kind
    if kind != "slit" and geo.film != "fill":
        raise SceneError(f"geometry.film: only for geometry.kind = 'slit', not {kind!r}")
    if kind != "bridge":
        for k in ("u_end", "u_end_h"):
            if scene.shear[k] is not None:
                raise SceneError(f"shear.{k}: only for geometry.kind = 'bridge'")
        for k in ("L", "width") + (() if kind == "slit" else ("h",)):
            if geo[k] is not None:
                raise SceneError(f"geometry.{k}: only for geometry.kind = 'bridge'")
    if kind not in SOLID_GEOMETRIES:
        for k in _WALL_KEYS:
            if wet[k] is not None:
                raise SceneError(f"wetting.{k}: only for a geometry with solids ({', '.join(SOLID_GEOMETRIES)}), "
                                 f"not {kind!r}")
        for name in ("density_xz", "solid_forces"):
            if name in out.observables:
                raise SceneError(f"output.observables: {name} needs solids (geometry.kind droplet), not {kind!r}")
        return
    bad = [o for o in out.observables if o in _BULK_ONLY]
    if bad and scene.walls.model == "particles":
        raise SceneError(f"output.observables: {', '.join(bad)} need(s) a box filled with fluid (or smooth walls, "
                         "whose energy is a field); with particle walls use temperature, kinetic_energy, momentum, "
                         "density_xz, solid_forces")
    if geo.wall_thickness < fl.r_c:
        raise SceneError(f"geometry.wall_thickness: must be >= fluid.r_c = {fl.r_c:g} (a thinner wall lets the "
                         f"fluid see through it), got {geo.wall_thickness:g}")
    if out.checkpoint % out.every:
        raise SceneError(f"output.checkpoint: must be a multiple of output.every ({out.every}) with solids, so "
                         f"that a resumed run samples the solids' forces as the straight run does")
    if kind == "droplet":
        if geo.radius is None:
            raise SceneError("geometry.radius: required for geometry.kind = 'droplet'")
        R, t = geo.radius, geo.wall_thickness
        Lx, Ly, Lz = box.size
        if Lx < 2 * R + 2 * space:
            raise SceneError(f"geometry.radius: the droplet (2R = {2 * R:g}) needs Lx >= 2R + 2 {ROOM} = "
                             f"{2 * R + 2 * space:g}")
        th = math.radians(geo.initial_angle)
        r = R * math.sqrt(math.pi / (th - math.sin(th) * math.cos(th)))
        width = 2 * (r if th >= math.pi / 2 else r * math.sin(th))
        height = r * (1 - math.cos(th))
        if Lx < width + 2 * space or Lz < t + height + 2 * space:
            raise SceneError(f"geometry.radius: the droplet starts as a cap {width:.3g} wide and {height:.3g} high "
                             f"(geometry.initial_angle = {geo.initial_angle:g}), which needs Lx >= "
                             f"{width + 2 * space:.3g} and Lz >= {t + height + 2 * space:.3g}; got {Lx:g} x {Lz:g}")
        _one_of(wet, "A_sw", "theta")
    elif kind == "bridge":
        _check_bridge(scene, space)
    else:
        _check_slit(scene, space)


def _check_slit(scene, space):
    fl, box, geo, wet = scene.fluid, scene.box, scene.geometry, scene.wetting
    if geo.h is None:
        raise SceneError("geometry.h: required for geometry.kind = 'slit' (the gap between its walls)")
    h, t = geo.h, geo.wall_thickness
    if h < 2 * fl.r_c:
        raise SceneError(f"geometry.h: a gap of {h:g} is below 2 r_c = {2 * fl.r_c:g}: the walls would see each "
                         "other")
    need_z = h + 2 * t + 4 * space
    if box.size[2] < need_z:
        raise SceneError(f"box.size: Lz = {box.size[2]:g} is too short: needs >= h + 2 wall_thickness + 4 "
                         f"{ROOM} = {need_z:g}")
    if geo.film == "fill":
        if geo.thickness is not None:
            raise SceneError("geometry.thickness: a slit with geometry.film = 'fill' is filled; give a film "
                             "('bottom' or 'both') a thickness")
    elif geo.thickness is None or geo.thickness >= h:
        raise SceneError(f"geometry.thickness: a film ('{geo.film}') needs a thickness below the gap h = {h:g}")
    _one_of(wet, "A_sw", "theta")


def _check_bridge(scene, space):
    fl, box, geo, wet, sh, run, out = (scene.fluid, scene.box, scene.geometry, scene.wetting, scene.shear,
                                       scene.run, scene.output)
    for k in ("L", "h"):
        if geo[k] is None:
            raise SceneError(f"geometry.{k}: required for geometry.kind = 'bridge'")
    L, h, t = geo.L, geo.h, geo.wall_thickness
    Lx, Ly, Lz = box.size
    if h < 2 * fl.r_c:
        raise SceneError(f"geometry.h: a gap of {h:g} is below the smallest the model resolves, 2 r_c = "
                         f"{2 * fl.r_c:g} (the liquid would be all interface; the two pads would see each other)")
    if geo.pad == "strip":
        if geo.width is not None and abs(geo.width - Ly) > 1e-9:
            raise SceneError(f"geometry.width: a strip is periodic along y, so its width is Ly = {Ly:g}, got "
                             f"{geo.width:g}")
    elif geo.width is not None:
        raise SceneError("geometry.width: only for geometry.pad = 'strip' (square pads are L x L)")
    for k in ("A_sw", "theta"):
        if wet[k] is not None:
            raise SceneError(f"wetting.{k}: a bridge has theta_bottom, theta_top (or A_sw_bottom, A_sw_top)")
    if sh.u_end is not None and sh.u_end_h is not None:
        raise SceneError("shear: give one of u_end and u_end_h")
    released = sh.mode == "released"
    _check_released(scene, released)
    u_end = shear_u_end(sh, geo)
    if sh.mode not in ("none", "released") and u_end <= 0:
        raise SceneError("shear.u_end: give the last displacement (shear.u_end or shear.u_end_h), or "
                         "shear.mode = 'none'")
    if sh.sweep == "return" and sh.mode != "steps":
        raise SceneError(f"shear.sweep: 'return' needs shear.mode = 'steps', not {sh.mode!r}")
    if sh.load != 0.0 and (sh.gap != "free" or released):
        raise SceneError("shear.load: only for shear.gap = 'free' with a driven pad (a released pad has pad.load)")
    margin = 2 * space + 0.5 * h
    reach = 2 * u_end if released else u_end        # a released pad swings to -u0 as well
    need_x = L + reach + 2 * margin
    if Lx < need_x:
        what = "2 shear.u0" if released else "u_end"
        raise SceneError(f"box.size: Lx = {Lx:g} is too short for the pads and the shear: needs >= L + {what} + "
                         f"2 (2 {ROOM} + h/2) = {need_x:g}")
    if geo.pad == "square" and Ly < L + 2 * margin:
        raise SceneError(f"box.size: Ly = {Ly:g} is too short for square pads: needs >= L + 2 (2 {ROOM} + h/2) = "
                         f"{L + 2 * margin:g}")
    need_z = h + 2 * t + 4 * space
    if Lz < need_z:
        raise SceneError(f"box.size: Lz = {Lz:g} is too short: needs >= h + 2 wall_thickness + 4 {ROOM} = "
                         f"{need_z:g}")
    if run.equilibration % out.every:
        raise SceneError(f"run.equilibration: must be a multiple of output.every ({out.every}) for a bridge")
    for k in ("equilibration", "sampling"):
        if sh[k] % out.every:
            raise SceneError(f"shear.{k}: must be a multiple of output.every ({out.every})")
    if sh.target_error is None:
        if sh.sampling_max is not None:
            raise SceneError("shear.sampling_max: only with shear.target_error (adaptive sampling)")
    else:
        if sh.mode != "steps":
            raise SceneError(f"shear.target_error: needs shear.mode = 'steps' (a u-step that samples until its error "
                             f"bar is reached), not {sh.mode!r}")
        most = sh.sampling_max
        if most is not None and (most < sh.sampling or most % sh.sampling):
            raise SceneError(f"shear.sampling_max: must be a multiple of shear.sampling ({sh.sampling}) and at "
                             f"least it, got {most}")
    _one_of(wet, "A_sw_bottom", "theta_bottom")
    _one_of(wet, "A_sw_top", "theta_top")
    if geo.confinement == "chemical":
        _one_of(wet, "A_sw_of", "theta_of")
    else:
        for k in ("A_sw_of", "theta_of"):
            if wet[k] is not None:
                raise SceneError(f"wetting.{k}: only for geometry.confinement = 'chemical'")


def _check_released(scene, released):
    sh, pad = scene.shear, scene.pad
    body = released or sh.gap == "free"
    if not body:
        for k in ("mass", "density", "damping", "mass_z"):
            if pad[k]:
                raise SceneError(f"pad.{k}: only for a top pad that is a body (shear.mode = 'released' or shear.gap "
                                 f"= 'free')")
    if pad.mass is not None and pad.density is not None:
        raise SceneError("pad: give one of pad.mass and pad.density")
    if pad.mass_z is not None and sh.gap != "free":
        raise SceneError("pad.mass_z: only with shear.gap = 'free' (a held gap has no z inertia)")
    if not released:
        if pad.load:
            raise SceneError("pad.load: only for shear.mode = 'released' (a driven pad with a free gap has shear.load)")
        for k in ("u0", "approach_velocity"):
            if sh[k] is not None:
                raise SceneError(f"shear.{k}: only for shear.mode = 'released'")
        return
    if sh.u0 is None:
        raise SceneError("shear.u0: a released pad needs the offset it starts from")
    if (pad.mass is None) == (pad.density is None):
        raise SceneError("pad: give exactly one of pad.mass and pad.density for a released pad")
    if scene.run.steps is None:
        raise SceneError("run.steps: a released pad runs run.steps steps (held for run.equilibration of them)")
    for k in ("u_end", "u_end_h"):
        if sh[k] is not None:
            raise SceneError(f"shear.{k}: a released pad starts from shear.u0 and has no last displacement")
    v = sh.approach_velocity
    if v is not None:
        run = scene.run
        n = approach_steps(sh.u0, v, run.dt)
        if n > run.equilibration:
            raise SceneError(f"shear.approach_velocity: moving to u0 = {sh.u0:g} at {v:g} takes {n} steps, more than "
                             f"run.equilibration = {run.equilibration} (the pad is released at its end)")


def approach_steps(u0, v, dt):
    """The steps a held pad takes to move from u = 0 to u0 at velocity v."""
    return int(math.ceil(u0 / (v * dt) - 1e-9))


def _one_of(wet, a_key, theta_key):
    if (wet[a_key] is None) == (wet[theta_key] is None):
        raise SceneError(f"wetting: give exactly one of {a_key} and {theta_key}")


def shear_u_end(sh, geo):
    """The last displacement of a bridge's shear (sections shear and geometry):
    shear.u_end, or shear.u_end_h x h (a released pad's: shear.u0, where it starts); 0
    when the pads stay at rest (shear.mode = 'none') or for a scene that is no bridge."""
    if geo.kind != "bridge" or sh.mode == "none":
        return 0.0
    if sh.mode == "released":
        return sh.u0
    return sh.u_end if sh.u_end is not None else (sh.u_end_h or 0.0) * geo.h


def dumps(scene):
    """TOML text of a resolved scene (stored in the output, read back by `parse`)."""
    lines = []
    for section, values in scene.items():
        lines.append(f"[{section}]")
        for k, v in values.items():
            if v is not None:
                lines.append(f"{k} = {toml_value(v)}")
        lines.append("")
    return "\n".join(lines)
