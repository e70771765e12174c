"""The analyses' results as objects: what ``dpdbridge.load`` returns for a run file.

Each result is a frozen dataclass whose attributes are named, typed and documented, with
numpy arrays (read-only) for the per-u or per-sample data, in the manner of freud and
MDAnalysis.  ``to_dict()`` returns exactly the JSON-ready dict that ``dpdbridge analyze
--json`` prints (its keys are the analyses' own and stay as they are, for the scripts that
read them), and ``summary()`` the text that ``dpdbridge analyze`` prints.

Units throughout: lengths in r_c, times in tau, forces in kT/r_c, the surface tension
gamma in kT/r_c^2, angles in degrees; ``F`` of a bridge is F/(gamma W), dimensionless
(W: the length of contact line normal to the motion, the strip's width or the square pad's
side L).  A value that is missing or unbounded is nan in the attributes (None in
``to_dict()``); an optional block that does not apply is None.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

from dpdbridge.contact import CONTACT_LINES, PADS

from . import alignment, bridge, droplet, liquid, slit

T = TypeVar("T")


# ---------------------------------------------------------------------- helpers
def _num(x):
    """A float from a JSON value: nan for None."""
    return float("nan") if x is None else float(x)


def _arr(x, dtype=float):
    """A read-only array from a JSON list (None -> nan for floats)."""
    if dtype is float:
        a = np.array([np.nan if v is None else v for v in x], dtype=float)
    else:
        a = np.array(list(x), dtype=dtype)
    a.flags.writeable = False
    return a


def _path(p):
    return None if p is None else str(p)


def _opt_arr(x):
    return None if x is None else _arr(x)


def _optional(build):
    """A classmethod ``of(d, ...)`` building the object from its JSON part d, None for None."""
    def of(cls, d, *args):
        return None if d is None else build(cls, d, *args)
    of.__doc__ = build.__doc__
    return classmethod(of)


@dataclass(frozen=True, repr=False)
class _Result:
    """What every result has: its JSON dict (``to_dict``) and its text (``summary``)."""

    _data: dict = field(repr=False, compare=False)
    # the run's resolved scene (None when its file holds none that parses)
    scene: dict | None = field(default=None, repr=False, compare=False, kw_only=True)

    def to_dict(self) -> dict:
        """The JSON-ready dict of the analysis, exactly as ``dpdbridge analyze --json`` prints it."""
        return copy.deepcopy(self._data)

    def __repr__(self):
        return f"<{type(self).__name__} of {getattr(self, 'file', None) or '?'}>"


# ------------------------------------------------------------------ small parts
@dataclass(frozen=True)
class Pads(Generic[T]):
    """One value per pad: ``bottom`` (the fixed pad) and ``top`` (the displaced one)."""
    bottom: T
    top: T

    @_optional
    def of(cls, d, convert=_arr):
        return cls(*(convert(d[p]) for p in PADS))

    def __getitem__(self, pad):
        return getattr(self, pad)


@dataclass(frozen=True)
class ContactLines:
    """The four contact lines' x [r_c] per u-step, measured from the bottom pad's centre
    (the bottom pad spans [-L/2, L/2], the top pad [u - L/2, u + L/2]): each pad's rear
    (trailing, x < centre) and front line."""
    bottom_rear: np.ndarray
    bottom_front: np.ndarray
    top_rear: np.ndarray
    top_front: np.ndarray

    @_optional
    def of(cls, d):
        return cls(*(_arr(d[k]) for k in CONTACT_LINES))

    def __getitem__(self, key):
        return getattr(self, key)


@dataclass(frozen=True)
class Chi2:
    """A chi-square of the measured points against a reference: ``chi2`` = sum of
    ((measured - reference)/error)^2 over ``n`` points.  ``per_point`` = chi2/n is about 1
    where the reference holds within the run's error bars; ``sqrt(per_point)`` is the
    typical distance in error bars."""
    chi2: float
    n: int

    @property
    def per_point(self) -> float:
        return self.chi2 / self.n if self.n else float("nan")

    @_optional
    def of(cls, pair):
        return cls(_num(pair[0]), int(pair[1]))


@dataclass(frozen=True)
class Depinning:
    """The breakpoint fit of one pad's wet length against u (the paper's Fig. 4
    criterion): the plateau ``plateau`` [r_c] up to ``u`` [r_c], then a fall of slope
    ``slope``; ``drop`` the fitted fall at the largest u and ``threshold`` the fall it had
    to exceed.  ``u`` is nan when no fall is seen."""
    u: float
    plateau: float
    slope: float
    drop: float
    threshold: float

    @classmethod
    def of(cls, d):
        return cls(*(_num(d[k]) for k in ("u", "plateau", "slope", "drop", "threshold")))


@dataclass(frozen=True)
class Forces:
    """The lateral (x) force of the fluid on the pads per u-step, block-averaged over its
    samples, in kT/r_c, each with its standard error ``*_err``.  ``F`` is the estimator
    the comparison uses (``estimator``: 'conservative' on smooth walls, 'full' on particle
    walls): (F_top - F_bottom)/2 of those forces.  ``full``: that of the full forces (with
    the thermostat's and the reflections'); ``top``, ``bottom``: each pad's full force;
    ``conservative``, ``top_conservative``, ``bottom_conservative``: the conservative
    forces alone (None for runs that did not sample them).  ``block_converged``: whether
    F's block error had levelled off (False: that error bar is a lower bound).
    ``Fz_top``: the normal force on the top pad, by F's estimator."""
    estimator: str
    F: np.ndarray
    F_err: np.ndarray
    full: np.ndarray
    full_err: np.ndarray
    top: np.ndarray
    top_err: np.ndarray
    bottom: np.ndarray
    bottom_err: np.ndarray
    conservative: np.ndarray | None
    conservative_err: np.ndarray | None
    top_conservative: np.ndarray | None
    top_conservative_err: np.ndarray | None
    bottom_conservative: np.ndarray | None
    bottom_conservative_err: np.ndarray | None
    block_converged: np.ndarray
    Fz_top: np.ndarray
    Fz_top_err: np.ndarray

    @classmethod
    def of(cls, d):
        return cls(d["F_estimator"], _arr(d["F"]), _arr(d["F_err"]), _arr(d["F_full"]), _arr(d["F_full_err"]),
                   _arr(d["F_top"]), _arr(d["F_top_err"]), _arr(d["F_bottom"]), _arr(d["F_bottom_err"]),
                   *(_opt_arr(d[k]) for k in ("F_conservative", "F_conservative_err", "F_top_conservative",
                                              "F_top_conservative_err", "F_bottom_conservative",
                                              "F_bottom_conservative_err")),
                   _arr(d["F_block_converged"], bool), _arr(d["Fz_top"]), _arr(d["Fz_top_err"]))


@dataclass(frozen=True)
class SlideRate:
    """How fast a pad's receding line slides once the capillary statics has it off its
    edge, over u from ``u_from`` to ``to`` [r_c]: the fall of the pad's wet length per
    unit of u (1: the line slides with the pad), the statics' (``statics``) and the
    run's (``run`` +- ``run_err``, a weighted straight line through its ``n`` u-steps
    there; nan with fewer than 3)."""
    u_from: float
    to: float
    statics: float
    run: float
    run_err: float
    n: int

    @_optional
    def of(cls, d):
        return cls(_num(d["u_from"]), _num(d["to"]), _num(d["statics"]), _num(d["run"]),
                                          _num(d["run_err"]), int(d["n"]))


# --------------------------------------------------------------------- bridge
@dataclass(frozen=True)
class CapillaryStatics:
    """A strip bridge's exact capillary statics (`dpdbridge.analysis.capillary2d`) in the
    run's own protocol: circular menisci, the liquid's cross-section ``area`` [r_c^2] held
    (``area_from`` says how it was set), the pads' ``edge`` ('gibbs': Gibbs' criterion at
    a topographic pad's edges; else the angle a chemical step holds), rounded to
    ``edge_radius`` [r_c] (0: sharp), the gap ``gap``
    ('fixed' at h, or 'free' under the load ``load``, in units of gamma W).

    Per u-step of the run: ``F`` (F/(gamma W)), ``h`` (the gap), ``wet_fraction``
    (Pads), ``contact_lines``; on a finer grid of u, ``u_grid``, ``F_grid``, ``h_grid``,
    ``wet_fraction_grid``.  ``u_leaves_edge`` (Pads): where each pad's receding line
    leaves its edge (nan: not in range); ``u1``, ``u2`` the first and second of those.
    ``F_at_umax`` the statics' force at the model's u_max, ``rel_err_at_umax`` (+ err)
    the run's force there against it (measured/statics - 1); ``R3_mean`` (+ err) the run's
    mean F over the model's R3 u-steps against ``R3_mean_reference``, the statics' mean
    there; ``chi2`` the run's F against it over u <= u_max, ``chi2_gap`` its gap (free
    gap); ``slide_rate`` (Pads of SlideRate or None).  ``pads_filled_at_rest``: False when
    the run's liquid does not reach the pads' edges at u = 0 (the statics, built with its
    lines at the edges, then does not describe the run).  Arrays are None where the
    statics has no solution."""
    area: float
    area_from: str
    gap: str
    edge: str
    edge_radius: float
    load: float
    pads_filled_at_rest: bool
    F: np.ndarray | None
    h: np.ndarray | None
    u_grid: np.ndarray | None
    F_grid: np.ndarray | None
    h_grid: np.ndarray | None
    wet_fraction_grid: Pads | None
    wet_fraction: Pads | None
    contact_lines: ContactLines | None
    u_leaves_edge: Pads | None
    u1: float
    u2: float
    F_at_umax: float
    rel_err_at_umax: float
    rel_err_at_umax_err: float
    R3_mean: float
    R3_mean_err: float
    R3_mean_reference: float
    chi2: Chi2 | None
    chi2_gap: Chi2 | None
    slide_rate: Pads | None

    @_optional
    def of(cls, d):
        return cls(float(d["area"]), d["area_from"], d["gap"], d["edge"], float(d.get("edge_radius", 0.0)),
                   float(d["load_over_gammaL"]),
                   bool(d["pads_filled_at_rest"]), _opt_arr(d["F_over_gammaL"]), _opt_arr(d["h"]),
                   _opt_arr(d["u_grid"]), _opt_arr(d["F_grid"]), _opt_arr(d["h_grid"]),
                   Pads.of(d["wet_fraction_grid"]), Pads.of(d["wet_fraction"]),
                   ContactLines.of(d["contact_lines"]), Pads.of(d["u_leaves_edge"], _num),
                   *(_num(d[k]) for k in ("u1", "u2", "F_at_umax", "rel_err_at_umax", "rel_err_at_umax_err",
                                          "R3_mean", "R3_mean_err", "R3_mean_reference")),
                   Chi2.of(d["chi2"]), Chi2.of(d["chi2_gap"]), Pads.of(d["slide_rate"], SlideRate.of))


@dataclass(frozen=True)
class _Lines:
    """Per u-step, the contact lines and the pads' wet lengths: ``contact_lines`` (+
    ``_err``: ContactLines), ``wet_length`` [r_c] and ``wet_fraction`` (wet length / L),
    each Pads (+ ``_err``)."""
    contact_lines: ContactLines = field(kw_only=True)
    contact_lines_err: ContactLines = field(kw_only=True)
    wet_length: Pads = field(kw_only=True)
    wet_length_err: Pads = field(kw_only=True)
    wet_fraction: Pads = field(kw_only=True)
    wet_fraction_err: Pads = field(kw_only=True)

    @staticmethod
    def parts(d):
        """The keyword arguments of these fields from a JSON dict with those keys."""
        return {k: (ContactLines.of if k.startswith("contact") else Pads.of)(d[k])
                for k in ("contact_lines", "contact_lines_err", "wet_length", "wet_length_err", "wet_fraction",
                          "wet_fraction_err")}


@dataclass(frozen=True)
class ReturnBranch(_Lines):
    """The u-steps of a return sweep (shear.sweep = 'return') after the largest u: ``u``,
    ``F`` +- ``F_err`` (F/(gamma W)); ``hysteresis`` +- err: the return force minus the
    outbound one at the same u (nan where no outbound u-step matches), its largest size
    ``hysteresis_max``, its mean (+ err) and ``hysteresis_chi2`` (chi2 ~ n: no hysteresis
    resolved); the contact lines and wet lengths as in `BridgeResult`."""
    u: np.ndarray
    F: np.ndarray
    F_err: np.ndarray
    hysteresis: np.ndarray
    hysteresis_err: np.ndarray
    hysteresis_max: float
    hysteresis_mean: float
    hysteresis_mean_err: float
    hysteresis_chi2: Chi2 | None

    @_optional
    def of(cls, d):
        chi2 = None if d["hysteresis_chi2"] is None else Chi2(float(d["hysteresis_chi2"]), int(d["hysteresis_n"]))
        return cls(_arr(d["u"]), _arr(d["F_over_gammaL"]), _arr(d["F_over_gammaL_err"]), _arr(d["hysteresis"]),
                   _arr(d["hysteresis_err"]), _num(d["hysteresis_max"]), _num(d["hysteresis_mean"]),
                   _num(d["hysteresis_mean_err"]), chi2, **_Lines.parts(d))




@dataclass(frozen=True, repr=False)
class BridgeResult(_Result, _Lines):
    """A quasi-static bridge run against the analytic model (`dpdbridge.analysis.bridge`):
    one entry per u-step of the outbound sweep in every array.

    Run and liquid: ``file``; ``pad`` ('strip' or 'square'), ``confinement``
    ('topographic' or 'chemical'); ``L`` (pad length along x), ``h`` (gap at u = 0),
    ``W`` (the contact line's length normal to the motion: the strip's width, or L);
    ``theta_bottom``, ``theta_top``, ``theta_of`` [deg] (calibrated); ``surface_tension``
    gamma +- err [kT/r_c^2]; ``liquid_density``, ``contact_level`` (the density the
    contact lines are read at) [r_c^-3]; ``x_centre`` (the bottom pad's centre in box x);
    ``discard`` (steps dropped at the start of each sampling window).

    Per u-step: ``stage``, ``n_samples``; ``u`` [r_c], ``u_over_h``; ``F`` +- ``F_err``:
    the lateral restoring force on the top pad over gamma W (dimensionless; the error
    statistical only, gamma's error enters rel_err_at_umax_err); ``F_model`` (the model's,
    eqs. 2-17); ``F_lines`` (straight menisci through the measured lines); ``forces``
    (the raw forces and their estimators, kT/r_c); ``gap`` +- ``gap_err`` (h, or the free
    gap's), ``gap_mode`` ('fixed'/'free'), ``load``, ``gap_err_scatter``; ``regime_model``
    and ``regime_measured`` ('R1', 'R2', 'R3'); ``beyond_u_max`` (u past the model's
    u_max, eq. 12, outside the model); ``contact_lines`` (+ ``_err``), ``wet_length``
    [r_c] and ``wet_fraction`` (wet length / L), each Pads (+ ``_err``).

    Regime bounds: ``u1_measured``, ``u2_measured`` (where the first and second pad's wet
    length starts to fall; nan: not seen), ``first_depinned`` ('bottom', 'top' or None),
    ``depinning`` (Pads of Depinning); the model's ``u1_model`` = h cot theta_max,
    ``u2_model`` = h cot theta_min, ``u_max_model`` (eq. 12), ``umax_reached``.

    At u_max (the paper's Table I): ``F_at_umax`` +- err (the run's F there),
    ``F_model_at_umax``, ``rel_err_at_umax`` +- err (measured/model - 1; nan when u_max
    was not reached).  ``R3_plateau`` +- err: the mean F over the model's R3 u-steps
    (``R3_plateau_n`` of them, ``R3_plateau_n_beyond_u_max`` past u_max) against
    ``R3_plateau_model`` = -(cos theta_b + cos theta_t) (eq. 15); ``chi2_by_regime``
    ({regime: Chi2} of F against the model).

    ``capillary``: the strip's capillary statics (CapillaryStatics; None for square
    pads); ``return_branch``: a return sweep's u-steps (ReturnBranch or None); ``square``:
    square pads' wetted areas and contact lines x(y) per u-step from the frames
    (`dpdbridge.analysis.square.summary`; None for strips or a run without frames); ``notes``:
    what the analysis noticed; ``scene``: the run's resolved scene (None if its file
    holds none that parses).
    """
    file: str
    pad: str
    confinement: str
    L: float
    h: float
    W: float
    theta_bottom: float
    theta_top: float
    theta_of: float
    surface_tension: float
    surface_tension_err: float
    liquid_density: float
    contact_level: float
    x_centre: float
    discard: int
    stage: np.ndarray
    n_samples: np.ndarray
    u: np.ndarray
    u_over_h: np.ndarray
    F: np.ndarray
    F_err: np.ndarray
    F_model: np.ndarray
    F_lines: np.ndarray
    forces: Forces
    gap_mode: str
    load: float
    gap: np.ndarray
    gap_err: np.ndarray
    gap_err_scatter: float
    regime_model: tuple
    regime_measured: tuple
    beyond_u_max: np.ndarray
    depinning: Pads
    u1_measured: float
    u2_measured: float
    first_depinned: str | None
    u1_model: float
    u2_model: float
    u_max_model: float
    umax_reached: bool
    F_at_umax: float
    F_at_umax_err: float
    F_model_at_umax: float
    rel_err_at_umax: float
    rel_err_at_umax_err: float
    R3_plateau: float
    R3_plateau_err: float
    R3_plateau_model: float
    R3_plateau_n: int
    R3_plateau_n_beyond_u_max: int
    chi2_by_regime: dict
    capillary: CapillaryStatics | None
    return_branch: ReturnBranch | None
    square: dict | None
    notes: tuple

    @classmethod
    def from_dict(cls, d, scene=None):
        """The result of a :func:`dpdbridge.analysis.bridge.analyze` dict."""
        return cls(
            _data=copy.deepcopy(d), file=d["file"], pad=d["pad"], confinement=d["confinement"], L=float(d["L"]),
            h=float(d["h"]), W=float(d["length_normal"]), theta_bottom=float(d["theta_bottom"]),
            theta_top=float(d["theta_top"]), theta_of=_num(d["theta_of"]),
            surface_tension=float(d["surface_tension"]), surface_tension_err=float(d["surface_tension_err"]),
            liquid_density=_num(d["liquid_density"]), contact_level=float(d["contact_level"]),
            x_centre=float(d["x_centre"]), discard=int(d["discard"]), stage=_arr(d["stage"], int),
            n_samples=_arr(d["n_samples"], int), u=_arr(d["u"]), u_over_h=_arr(d["u_over_h"]),
            F=_arr(d["F_over_gammaL"]), F_err=_arr(d["F_over_gammaL_err"]), F_model=_arr(d["F_model"]),
            F_lines=_arr(d["F_lines_over_gammaL"]), forces=Forces.of(d), gap_mode=d["gap_mode"],
            load=float(d["load"]), gap=_arr(d["gap"]), gap_err=_arr(d["gap_err"]),
            gap_err_scatter=_num(d["gap_err_scatter"]), regime_model=tuple(d["regime_model"]),
            regime_measured=tuple(d["regime_measured"]), beyond_u_max=_arr(d["beyond_u_max"], bool),
            **_Lines.parts(d), depinning=Pads.of(d["depinning"], Depinning.of),
            u1_measured=_num(d["u1_measured"]), u2_measured=_num(d["u2_measured"]),
            first_depinned=d["first_depinned"], u1_model=_num(d["u1_model"]), u2_model=_num(d["u2_model"]),
            u_max_model=_num(d["u_max_model"]), umax_reached=bool(d["umax_reached"]),
            F_at_umax=_num(d["F_over_gammaL_at_umax"]), F_at_umax_err=_num(d["F_over_gammaL_at_umax_err"]),
            F_model_at_umax=_num(d["F_model_at_umax"]), rel_err_at_umax=_num(d["rel_err_at_umax"]),
            rel_err_at_umax_err=_num(d["rel_err_at_umax_err"]), R3_plateau=_num(d["R3_plateau"]),
            R3_plateau_err=_num(d["R3_plateau_err"]), R3_plateau_model=_num(d["R3_plateau_model"]),
            R3_plateau_n=int(d["R3_plateau_n"]), R3_plateau_n_beyond_u_max=int(d["R3_plateau_n_beyond_u_max"]),
            chi2_by_regime={k: Chi2.of(v) for k, v in d["chi2_by_regime"].items()},
            capillary=CapillaryStatics.of(d["capillary"]), return_branch=ReturnBranch.of(d["return"]),
            square=copy.deepcopy(d.get("square")), notes=tuple(d["notes"]), scene=scene)

    def summary(self) -> str:
        """The table that ``dpdbridge analyze`` prints."""
        return bridge.format_summary(self._data, scene=self.scene)

    def figures(self, outdir, snapshot_u=None) -> list:
        """Write the run's figures into outdir (`dpdbridge.analysis.bridge_figures.plot`);
        returns their paths."""
        from . import bridge_figures
        return bridge_figures.plot(self._data, outdir, snapshot_u)


# -------------------------------------------------------------------- droplet
@dataclass(frozen=True, repr=False)
class DropletResult(_Result):
    """The contact angle of a droplet run (`dpdbridge.analysis.droplet`): ``contact_angle``
    +- ``contact_angle_err`` [deg] of the circle fitted to the mean density's contour
    (err: the scatter of the angles of ``block_angles``, the fits to blocks of the run;
    nan with fewer than 4); ``film``: the liquid covers the whole wall (complete wetting,
    angle 0); ``converged``: whether the angle stopped drifting between the run's halves
    (``drift`` +- ``drift_se`` [deg]; None: unknown); ``A_sw`` the wall's amplitude and
    ``theta_requested`` the angle it was resolved from (nan when A_sw was given);
    ``base_width``, ``height``, ``radius`` [r_c] of the fitted cap, ``fit_points`` the
    contour points it used; ``liquid_density`` and the contour ``level`` [r_c^-3];
    ``exclude`` (the fit starts that far above the wall's face ``z_wall``);
    ``temperature`` [kT]; ``samples``, ``first_step``, ``last_step`` of the density
    fields used; ``file`` the run file."""
    samples: int
    first_step: int
    last_step: int
    A_sw: float
    theta_requested: float
    liquid_density: float
    level: float
    exclude: float
    z_wall: float
    converged: bool | None
    contact_angle: float
    contact_angle_err: float
    base_width: float
    height: float
    film: bool
    temperature: float
    radius: float
    fit_points: int
    block_angles: np.ndarray
    drift: float
    drift_se: float
    file: str | None = field(default=None, kw_only=True)

    @classmethod
    def from_dict(cls, d, scene=None, file=None):
        """The result of a :func:`dpdbridge.analysis.droplet.analyze` dict (of the run
        `file`)."""
        return cls(_data=copy.deepcopy(d), file=_path(file), samples=int(d["samples"]),
                   first_step=int(d["first_step"]),
                   last_step=int(d["last_step"]), A_sw=float(d["A_sw"]), theta_requested=_num(d["theta_requested"]),
                   liquid_density=_num(d["liquid_density"]), level=_num(d["level"]), exclude=float(d["exclude"]),
                   z_wall=float(d["z_wall"]), converged=d["converged"], contact_angle=_num(d["contact_angle"]),
                   contact_angle_err=_num(d["contact_angle_err"]), base_width=_num(d["base_width"]),
                   height=_num(d["height"]), film=bool(d["film"]), temperature=_num(d["temperature"]),
                   radius=_num(d.get("radius")), fit_points=int(d.get("fit_points", 0)),
                   block_angles=_arr(d.get("block_angles", [])), drift=_num(d.get("drift")),
                   drift_se=_num(d.get("drift_se")), scene=scene)

    def summary(self) -> str:
        return droplet.format_summary(self._data)


# --------------------------------------------------------------- released pad
@dataclass(frozen=True)
class OdeFit:
    """The damped ODE M u'' = F(u) - c u' from the release, with one F(u): the drag
    ``drag`` +- err fitted to the run's trajectory (mass/tau), the ODE's ``u`` at the run's
    times, its ``rms`` distance to the run [r_c], its half-swings ``swings`` ([n, 3]:
    start, half period [tau], largest |u|), ``period_small`` (twice the mean half-swing
    below u1), and the drag read off the force itself (``drag_from_force`` +- err);
    ``sweep``: the quasi-static run whose F(u) drove it (None for the model's and the
    statics')."""
    drag: float
    drag_err: float
    u: np.ndarray
    rms: float
    swings: np.ndarray
    period_small: float
    drag_from_force: float
    drag_from_force_err: float
    sweep: str | None

    @_optional
    def of(cls, d):
        return cls(_num(d["drag"]), _num(d["drag_err"]), _arr(d["u"]), _num(d["rms"]), _swings(d["swings"]),
                   _num(d["period_small"]), _num(d["drag_from_force"]), _num(d["drag_from_force_err"]),
                   d.get("sweep"))


def _swings(x):
    a = np.array([[np.nan if v is None else v for v in row] for row in x], dtype=float).reshape(-1, 3)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class ReleaseState:
    """The held bridge over the second half of its hold at u0 (``duration`` [tau]): the
    mean force on the pad ``force`` +- err (full) and ``force_conservative`` +- err
    [kT/r_c], against the model's ``force_model`` and the statics' ``force_capillary``
    (nan: none) F(u0); each pad's mean ``wet_length`` (Pads, r_c) and its drift
    ``wet_drift_per_100tau`` (Pads, r_c per 100 tau)."""
    duration: float
    force: float
    force_err: float
    force_conservative: float
    force_conservative_err: float
    force_model: float
    force_capillary: float
    wet_length: Pads
    wet_drift_per_100tau: Pads

    @_optional
    def of(cls, d):
        return cls(*(_num(d[k]) for k in ("duration", "force", "force_err", "force_conservative",
                                          "force_conservative_err", "force_model", "force_capillary")),
                   Pads(*map(float, d["wet_length"])), Pads(*map(float, d["wet_drift_per_100tau"])))


@dataclass(frozen=True, repr=False)
class ReleasedPadResult(_Result):
    """A released top pad's self-alignment (`dpdbridge.analysis.alignment`) against the
    quasi-static model: times from the release.

    Run: ``file``, the pad's ``mass``, ``L``, ``h``, ``width`` (the contact line's length
    normal to the motion), ``theta_bottom``, ``theta_top`` [deg], ``surface_tension``,
    the release offset ``u0``.  Per sample: ``t`` [tau], ``u`` [r_c], ``v`` [r_c/tau],
    ``F`` (the fluid's force on the pad, kT/r_c), ``wet_length`` (Pads), ``regime_measured``
    (from the contact lines) and ``regime_model`` (from |u| against ``u1_model``,
    ``u2_model``); ``regime_order`` and ``regime_order_model``: the regimes in the order
    they first appear.

    The constant-force part (both lines sliding, ``constant_force_duration`` [tau]):
    ``acceleration`` +- err against ``acceleration_model`` = F3/M (``F3`` = the R3 force
    gamma W (-(cos theta_b + cos theta_t)) toward u = 0), ``acceleration_capillary`` (the
    statics'), ``force_constant_over_mass`` +- err (the conservative force over M there);
    before the lines first re-pin (``depinned_duration``): ``acceleration_depinned`` +-
    err, its model and statics values, ``force_depinned_over_mass`` +- err.  The
    oscillation: ``period`` +- err and ``decay_time`` +- err of a damped cosine after the
    ``first_crossing`` of u = 0, against ``period_model`` = 2 pi sqrt(M/k1), ``k1`` = 2
    gamma W / h (eq. 13 at u = 0); ``swings`` ([n, 3]: start, half period, largest |u|),
    ``period_small`` +- err from ``period_small_swings`` half-swings below u1.  The ODE
    fits ``ode_model``, ``ode_capillary``, ``ode_measured`` (OdeFit or None),
    ``release`` (ReleaseState or None), and with a quasi-static sweep its stiffness
    ``k_quasi_static`` +- err and ``period_quasi_static`` +- err (nan without)."""
    file: str
    mass: float
    L: float
    h: float
    width: float
    theta_bottom: float
    theta_top: float
    surface_tension: float
    u0: float
    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    F: np.ndarray
    wet_length: Pads
    regime_measured: tuple
    regime_model: tuple
    regime_order: tuple
    regime_order_model: tuple
    constant_force_duration: float
    acceleration: float
    acceleration_err: float
    acceleration_model: float
    acceleration_capillary: float
    F3: float
    k1: float
    period: float
    period_err: float
    period_model: float
    swings: np.ndarray
    period_small: float
    period_small_err: float
    period_small_swings: int
    decay_time: float
    decay_time_err: float
    first_crossing: float
    u1_model: float
    u2_model: float
    depinned_duration: float
    acceleration_depinned: float
    acceleration_depinned_err: float
    acceleration_depinned_model: float
    acceleration_depinned_capillary: float
    force_depinned_over_mass: float
    force_depinned_over_mass_err: float
    force_constant_over_mass: float
    force_constant_over_mass_err: float
    ode_model: OdeFit
    ode_capillary: OdeFit | None
    ode_measured: OdeFit | None
    release: ReleaseState | None
    k_quasi_static: float
    k_quasi_static_err: float
    period_quasi_static: float
    period_quasi_static_err: float

    @classmethod
    def from_dict(cls, d, scene=None):
        """The result of a :func:`dpdbridge.analysis.alignment.analyze` dict."""
        floats = ("mass", "L", "h", "width", "theta_bottom", "theta_top", "surface_tension", "u0",
                  "constant_force_duration", "acceleration", "acceleration_err", "acceleration_model",
                  "acceleration_capillary", "F3", "k1", "period", "period_err", "period_model", "period_small",
                  "period_small_err", "decay_time", "decay_time_err", "first_crossing", "u1_model", "u2_model",
                  "depinned_duration", "acceleration_depinned", "acceleration_depinned_err",
                  "acceleration_depinned_model", "acceleration_depinned_capillary", "force_depinned_over_mass",
                  "force_depinned_over_mass_err", "force_constant_over_mass", "force_constant_over_mass_err",
                  "k_quasi_static", "k_quasi_static_err", "period_quasi_static", "period_quasi_static_err")
        return cls(_data=copy.deepcopy(d), file=d["file"], **{k: _num(d.get(k)) for k in floats},
                   t=_arr(d["t"]), u=_arr(d["u"]), v=_arr(d["v"]), F=_arr(d["F"]), wet_length=Pads.of(d["wet_length"]),
                   regime_measured=tuple(d["regime_measured"]), regime_model=tuple(d["regime_model"]),
                   regime_order=tuple(d["regime_order"]), regime_order_model=tuple(d["regime_order_model"]),
                   swings=_swings(d["swings"]), period_small_swings=int(d["period_small_swings"]),
                   ode_model=OdeFit.of(d["ode_model"]), ode_capillary=OdeFit.of(d.get("ode_capillary")),
                   ode_measured=OdeFit.of(d.get("ode_measured")), release=ReleaseState.of(d.get("release")),
                   scene=scene)

    def summary(self) -> str:
        return alignment.format_summary(self._data)

    def figure(self, path):
        """Write the trajectory figure (the paper's Fig. 6 analogue) to path; returns it."""
        return alignment.figure(self._data, path)


# ------------------------------------------------------------ bulk, slab, slit
@dataclass(frozen=True, repr=False)
class LiquidResult(_Result):
    """A bulk or slab run (`dpdbridge.analysis.liquid`), block-averaged, each value with
    its standard error ``*_err``: ``temperature`` [kT], ``pressure`` [kT/r_c^3],
    ``liquid_density`` [r_c^-3] (a bulk's: N/V), and for a slab ``vapour_density``,
    ``surface_tension`` [kT/r_c^2] (all pair forces in the virial) and
    ``surface_tension_conservative`` (conservative forces only), ``film_edges`` (the
    Gibbs dividing surfaces from the box centre, r_c).  ``kind`` ('bulk' or 'slab'),
    ``particles``, ``steps``, ``samples``, ``dt``, ``integrator``, ``density_kernel``,
    ``effects`` (the force terms it ran); ``unconverged_error_bars``: the quantities whose
    block error had not levelled off (their error bars are lower bounds)."""
    file: str
    kind: str
    particles: int
    steps: int
    samples: int
    dt: float
    integrator: str
    density_kernel: str
    effects: tuple
    temperature: float
    temperature_err: float
    pressure: float
    pressure_err: float
    liquid_density: float
    liquid_density_err: float
    vapour_density: float
    vapour_density_err: float
    surface_tension: float
    surface_tension_err: float
    surface_tension_conservative: float
    surface_tension_conservative_err: float
    film_edges: tuple
    unconverged_error_bars: tuple

    @classmethod
    def from_dict(cls, d, scene=None):
        """The result of a :func:`dpdbridge.analysis.liquid.analyze` dict."""
        floats = ("temperature", "temperature_err", "pressure", "pressure_err", "liquid_density",
                  "liquid_density_err", "vapour_density", "vapour_density_err", "surface_tension",
                  "surface_tension_err", "surface_tension_conservative", "surface_tension_conservative_err")
        return cls(_data=copy.deepcopy(d), file=d["file"], kind=d["kind"], particles=int(d["particles"]),
                   steps=int(d["steps"]), samples=int(d["samples"]), dt=float(d["dt"]), integrator=d["integrator"],
                   density_kernel=d["density_kernel"], effects=tuple(d["effects"]),
                   **{k: _num(d.get(k)) for k in floats}, film_edges=tuple(d.get("film_edges", ())),
                   unconverged_error_bars=tuple(d["unconverged_error_bars"]), scene=scene)

    def summary(self) -> str:
        return liquid.format_summary(self._data)


@dataclass(frozen=True, repr=False)
class SlitResult(_Result):
    """A slit run (`dpdbridge.analysis.slit`): the surface excess ``surface_excess`` +-
    err [kT/r_c^2] (S = -L_z P_T, taking the vapour's P_N = 0; ``converged``: its block
    error levelled off) and with the measured normal pressure
    (``surface_excess_measured_P_N`` +- err; ``P_N`` +- err, ``P_T`` [kT/r_c^3]), for the
    Young route; ``film`` ('fill', 'bottom' or 'both'), ``h``, ``thickness``, ``A_sw``,
    ``samples``.  A filled slit under gravity adds its flow profile (``flow_z``,
    ``flow_v_x``, ``flow_density``; None when not sampled) and the walls' slip length
    ``slip_length`` +- err [r_c] with the flow's ``v_max`` and the liquid's shear
    ``viscosity`` +- err [kT tau/r_c^3] from the parabola's curvature (nan without);
    ``file`` the run file."""
    film: str
    samples: int
    h: float
    thickness: float
    A_sw: float
    surface_excess: float
    surface_excess_err: float
    converged: bool
    surface_excess_measured_P_N: float
    surface_excess_measured_P_N_err: float
    P_N: float
    P_N_err: float
    P_T: float
    flow_z: np.ndarray | None
    flow_v_x: np.ndarray | None
    flow_density: np.ndarray | None
    slip_length: float
    slip_length_err: float
    v_max: float
    viscosity: float = float("nan")
    viscosity_err: float = float("nan")
    file: str | None = field(default=None, kw_only=True)

    @classmethod
    def from_dict(cls, d, scene=None, file=None):
        """The result of a :func:`dpdbridge.analysis.slit.analyze` dict (of the run `file`)."""
        return cls(_data=copy.deepcopy(d), file=_path(file), film=d["film"],
                   samples=int(d["samples"]), h=float(d["h"]),
                   thickness=_num(d["thickness"]), A_sw=_num(d["A_sw"]), surface_excess=float(d["surface_excess"]),
                   surface_excess_err=float(d["surface_excess_err"]), converged=bool(d["surface_excess_converged"]),
                   surface_excess_measured_P_N=float(d["surface_excess_measured_P_N"]),
                   surface_excess_measured_P_N_err=float(d["surface_excess_measured_P_N_err"]),
                   P_N=float(d["P_N"]), P_N_err=float(d["P_N_err"]), P_T=float(d["P_T"]),
                   flow_z=_opt_arr(d.get("flow_z")), flow_v_x=_opt_arr(d.get("flow_v_x")),
                   flow_density=_opt_arr(d.get("flow_density")), slip_length=_num(d.get("slip_length")),
                   slip_length_err=_num(d.get("slip_length_err")), v_max=_num(d.get("v_max")),
                   viscosity=_num(d.get("viscosity")), viscosity_err=_num(d.get("viscosity_err")), scene=scene)

    def summary(self) -> str:
        return slit.format_summary(self._data)


# the result class of each kind of run (dpdbridge.api.run_kind)
BY_KIND = {"bridge": BridgeResult, "released": ReleasedPadResult, "droplet": DropletResult, "slit": SlitResult,
           "bulk": LiquidResult, "slab": LiquidResult}

__all__ = ["BridgeResult", "CapillaryStatics", "ReturnBranch", "Forces", "ContactLines", "Pads", "Chi2",
           "Depinning", "SlideRate", "DropletResult", "ReleasedPadResult", "OdeFit", "ReleaseState",
           "LiquidResult", "SlitResult", "BY_KIND"]
