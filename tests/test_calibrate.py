"""`dpdbridge calibrate` end to end on a tiny table: two A_sw values, each a droplet
spreading from a steep cap and one retracting from a flat one, in a small box (a
cylinder of radius 3 on a 24 x 4 wall, about 700 particles, 3,000 steps: about 30
CPU-s for the four runs).

The table must read back (dpdbridge.calibration.load) as one the bridge scenes can use
(theta to A_sw and back, through wetting.calibration), the more attractive wall must wet
more (on each side: the same start, the same seed, only A_sw differs), each side's
angle must be the one its run shows, and the PNG must be drawn.
"""

import math
import shlex
import tomllib

import matplotlib
import matplotlib.image
import numpy as np
import pytest

from dpdbridge import INPUTS, calibration, derived, output, scene as scenes
from dpdbridge.analysis import droplet
from dpdbridge.commands import cli
from dpdbridge.errors import SceneError

A_SW = (-50.0, -30.0)           # about 78 and 140 degrees on the default smooth wall
SPREAD_FROM, RETRACT_FROM = 150.0, 70.0
SETS = ["box.size=[24.0, 4.0, 10.0]", "geometry.radius=3.0", "run.equilibration=1000",
        "output.checkpoint=1000", "output.field_every=20"]
ARGV = ["calibrate", "--A-sw", *map(str, A_SW), "--spread-from", str(SPREAD_FROM), "--retract-from",
        str(RETRACT_FROM), "--steps", "3000", "--jobs", "1", "--quiet", "--surface-tension", "7.5", "0.08",
        "--surface-tension-source", "a test"] + [x for s in SETS for x in ("--set", s)]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    folder = tmp_path_factory.mktemp("calibrate")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("DPDBRIDGE_JOBS_DIR", str(tmp_path_factory.mktemp("jobs")))
        argv = ARGV + ["--out", str(folder / "tiny.toml")]
        assert cli.main(argv) == 0
    return folder / "tiny.toml", argv


def _run(table_path, a, side):
    return table_path.with_name("tiny_runs") / f"A_sw_{a:+.2f}_{side}.h5"


def test_the_table_reads_back_with_its_liquid_walls_and_points(made):
    path, argv = made
    t = calibration.load(path)
    assert list(t.A_sw) == list(A_SW)
    assert np.all(np.diff(t.theta) > 0) and np.all(t.theta_err > 0)
    scene = scenes.parse((INPUTS / "droplet.toml").read_text(), overrides=SETS + ["wetting.A_sw=-40.0"])
    t.check_liquid(scene["fluid"])
    t.check_walls(scene["walls"])
    assert t.walls == {"model": "smooth", "density": 2.0}
    assert t.liquid["density"] == scene["geometry"]["density"]
    assert (t.surface_tension, t.surface_tension_err) == (7.5, 0.08)
    # the command that made it, as one could run it again
    assert shlex.split(t.command) == ["dpdbridge", *argv]
    raw = tomllib.loads(path.read_text())
    pts = raw["points"]
    assert raw["surface_tension"]["source"] == "a test"
    assert pts["method"] == ["droplet", "droplet"] and pts["runs"] == 4 and pts["steps_per_run"] == [3000]
    assert pts["runs_per_point"] == [1, 1] and pts["cpu_seconds_all_runs"] > 0


def test_the_more_attractive_wall_wets_more_on_each_side(made):
    """The same start and seed at both A_sw: the angles differ by A_sw alone, and the
    wall at -50 gives the lower angle from either side, by tens of degrees."""
    path, _ = made
    eq = 1000
    angle = {(a, side): droplet.analyze(_run(path, a, side), discard=eq)["contact_angle"]
             for a in A_SW for side in ("spreading", "retracting")}
    for side in ("spreading", "retracting"):
        assert angle[(A_SW[0], side)] + 30.0 < angle[(A_SW[1], side)], angle
    t = calibration.load(path)
    assert t.theta[0] + 30.0 < t.theta[1]


def test_each_side_of_the_table_is_the_angle_its_run_shows(made):
    """theta_advancing is the angle of the run that spread from the steep cap,
    theta_receding that of the one that retracted from the flat cap (nan where the run
    still drifted), and theta their mean."""
    path, _ = made
    pts = tomllib.loads(path.read_text())["points"]
    for k, a in enumerate(A_SW):
        sides = []
        for side, col, start in (("spreading", "theta_advancing", SPREAD_FROM),
                                 ("retracting", "theta_receding", RETRACT_FROM)):
            with output.open_run(_run(path, a, side)) as h5:
                ran = scenes.parse(h5["parameters"].attrs["scene"])
            assert (ran["wetting"]["A_sw"], ran["geometry"]["initial_angle"]) == (a, start)
            r = droplet.analyze(_run(path, a, side), discard=1000)
            if r["converged"] is False:
                assert math.isnan(pts[col][k])
            else:
                assert pts[col][k] == pytest.approx(r["contact_angle"], abs=0.006)
                assert pts[f"{col}_err"][k] == pytest.approx(r["contact_angle_err"], abs=0.006)
                sides.append(r["contact_angle"])
        assert sides, f"A_sw = {a}: neither side usable"
        assert pts["theta"][k] == pytest.approx(np.mean(sides), abs=0.006)


def test_a_bridge_scene_takes_its_angles_through_the_table(made):
    """wetting.calibration = the new table: a bridge's theta_bottom and theta_top become
    the table's A_sw (between the measured ones), whose angles are those thetas again;
    an angle outside the table is refused, naming the key."""
    path, _ = made
    t = calibration.load(path)
    lo, hi = t.theta_range
    for a in np.linspace(A_SW[0], A_SW[1], 7):
        assert t.a_sw(t.theta_of(a)) == pytest.approx(a, abs=1e-9)
    tb, tt = lo + 0.3 * (hi - lo), lo + 0.8 * (hi - lo)
    text = (INPUTS / "quickstart.toml").read_text()
    scene = scenes.parse(text, overrides=[f"wetting.calibration='{path}'", f"wetting.theta_bottom={tb}",
                                          f"wetting.theta_top={tt}"])
    d = derived.resolve(scene)
    walls = d.walls
    assert walls["bottom"].A_sw == pytest.approx(t.a_sw(tb)) and walls["top"].A_sw == pytest.approx(t.a_sw(tt))
    assert A_SW[0] < walls["bottom"].A_sw < walls["top"].A_sw < A_SW[1]
    assert t.theta_of(walls["bottom"].A_sw) == pytest.approx(tb, abs=1e-9)
    assert d.calibration["path"] == str(path) and d.calibration["surface_tension"] == 7.5
    with pytest.raises(SceneError, match="wetting.theta_top"):
        derived.resolve(scenes.parse(text, overrides=[f"wetting.calibration='{path}'", f"wetting.theta_bottom={tb}",
                                                      f"wetting.theta_top={hi + 5}"]))


def test_the_figure_is_drawn(made):
    path, _ = made
    png = path.with_suffix(".png")
    img = np.round(matplotlib.image.imread(png)[:, :, :3] * 255).astype(np.uint32)
    colours = np.unique((img[:, :, 0] << 16) | (img[:, :, 1] << 8) | img[:, :, 2]).size
    assert img.shape[0] > 300 and colours > 5


@pytest.mark.parametrize("angles,why", [
    ({-45.0: (100.0, True), -40.0: (95.0, True)}, "one point"),          # falls as A_sw weakens: pooled into one
    ({-45.0: (100.0, True), -40.0: (110.0, False)}, "1 usable point"),   # -40 still drifts on both sides
])
def test_a_table_of_fewer_than_two_points_is_refused_in_one_line(tmp_path, monkeypatch, capsys, angles, why):
    """Runs that leave fewer than two points (their angles pooled into one to keep the
    table monotone, or drifting) are a user's error to fix (run longer, space the A_sw
    values wider): one line, exit status 2, and no table that calibration.load refuses.
    The runs are faked: this is the command's bookkeeping, not its physics."""
    from dpdbridge.commands import calibrate

    def analyze(path, discard=0):
        a = float(path.name.split("_")[2])
        theta, converged = angles[a]
        return {"A_sw": a, "film": False, "contact_angle": theta, "contact_angle_err": 1.0, "converged": converged,
                "block_angles": [theta]}

    monkeypatch.setattr(calibrate, "run_jobs", lambda jobs, *args, **kwargs: {})
    monkeypatch.setattr(calibrate, "_analysis", analyze)     # each run's droplet analysis
    out = tmp_path / "t.toml"
    argv = ["calibrate", "--out", str(out), "--A-sw", *map(str, angles), "--quiet"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and why in err and "internal error" not in err, err
    assert not out.exists()


def test_a_base_table_keeps_its_points_except_where_new_runs_measure(tmp_path, monkeypatch, capsys):
    """--base: the shipped smooth table corrected at two A_sw values: the new runs' points
    replace one of its points and add one between two others, every other point is kept
    as it was, and the table records what it was based on.  The new angles lie between
    their neighbours', so that the table stays monotone whatever the shipped points are.
    The runs are faked (the command's bookkeeping, not its physics)."""
    from dpdbridge.commands import calibrate

    old = calibration.load("smooth")
    A, th = [float(x) for x in old.A_sw], [float(x) for x in old.theta]
    k = len(A) // 2                      # a point well inside the table, between two others
    a_replaced = A[k]
    a_added = round(0.5 * (A[k + 1] + A[k + 2]), 3)
    angles = {a_replaced: 0.5 * (th[k - 1] + th[k]) if th[k] - th[k - 1] > th[k + 1] - th[k] else
              0.5 * (th[k] + th[k + 1]),
              a_added: 0.5 * (th[k + 1] + th[k + 2])}

    def analyze(path, discard=0):
        a = min(angles, key=lambda x: abs(x - float(path.name.split("_")[2])))   # names carry 2 decimals
        return {"A_sw": a, "film": False, "contact_angle": angles[a], "contact_angle_err": 0.5, "converged": True,
                "block_angles": [angles[a]]}

    monkeypatch.setattr(calibrate, "run_jobs", lambda jobs, *args, **kwargs: {})
    monkeypatch.setattr(calibrate, "_analysis", analyze)
    monkeypatch.setattr(calibrate, "cost", lambda p: {"cpu_s": 1.0})
    monkeypatch.setattr(calibrate, "steps_done", lambda p: 100000)
    out = tmp_path / "t.toml"
    argv = ["calibrate", "--out", str(out), "--A-sw", repr(a_replaced), repr(a_added), "--base", "smooth", "--quiet"]
    assert cli.main(argv) == 0
    new = calibration.load(str(out))
    raw = tomllib.loads(out.read_text())["points"]
    assert raw["base_table"] == "smooth.toml" and raw["base_points_kept"] == old.A_sw.size - 1
    new_a = [round(float(x), 3) for x in new.A_sw]
    for a, t in zip(A, th):
        if a != a_replaced:
            assert new.theta[new_a.index(round(a, 3))] == pytest.approx(t, abs=0.006)
    assert new.theta[new_a.index(round(a_replaced, 3))] == pytest.approx(angles[a_replaced], abs=0.006)
    assert new.theta[new_a.index(a_added)] == pytest.approx(angles[a_added], abs=0.006)
    assert new.A_sw.size == old.A_sw.size + 1
    assert (new.surface_tension, new.surface_tension_err) == (old.surface_tension, old.surface_tension_err)
    argv = ["calibrate", "--out", str(tmp_path / "u.toml"), "--A-sw", "-60.0", "--base", "particles", "--quiet"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--base" in err and "walls" in err, err


def test_a_base_point_is_kept_and_said_where_the_new_runs_give_none(tmp_path, monkeypatch, capsys):
    """--base: runs at an A_sw that give no usable point (both still drifting) leave the
    base table's point there as it was, and the command says so."""
    from dpdbridge.commands import calibrate

    old = calibration.load("smooth")
    a = float(old.A_sw[len(old.A_sw) // 2])

    def analyze(path, discard=0):
        return {"A_sw": a, "film": False, "contact_angle": 30.0, "contact_angle_err": 0.5, "converged": False,
                "block_angles": [25.0, 30.0]}

    monkeypatch.setattr(calibrate, "run_jobs", lambda jobs, *args, **kwargs: {})
    monkeypatch.setattr(calibrate, "_analysis", analyze)
    monkeypatch.setattr(calibrate, "cost", lambda p: {"cpu_s": 1.0})
    monkeypatch.setattr(calibrate, "steps_done", lambda p: 100000)
    out = tmp_path / "t.toml"
    assert cli.main(["calibrate", "--out", str(out), "--A-sw", repr(a), "--base", "smooth"]) == 0
    err = capsys.readouterr().err
    assert "give no point" in err and "kept" in err, err
    new = calibration.load(str(out))
    assert np.allclose(new.A_sw, old.A_sw) and np.allclose(new.theta, old.theta, atol=0.006)
