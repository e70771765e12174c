"""The square-pad analysis (dpdbridge.analysis.square) on a small real run: L = 8 pads,
three u-steps with frames, about 20 CPU-s.  Its wetted areas and contact lines come
from the frames; against the per-sample layer profiles the engine writes (summed over
y), its rows must give the same pad-wide lines, and the figure must be drawn."""

import json

import matplotlib.image
import numpy as np
import pytest

from dpdbridge import output, scene as scenes, simulation
from dpdbridge.analysis import square
from dpdbridge.commands import cli
from dpdbridge.contact import pad_lines

from test_walls import BRIDGE

SQUARE = BRIDGE.replace("L = 12.0", "L = 8.0").replace("size = [24.0, 4.0, 11.0]", "size = [22.0, 17.0, 11.0]")
OVER = ["geometry.pad='square'", "shear.sampling=300", "output.frames_every=50", "shear.u_end=2.0"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("square") / "sq.h5"
    simulation.run(scenes.parse(SQUARE, overrides=OVER), path)
    return path


def test_the_wetted_areas_and_lines_of_each_u_step(run):
    rows = square.maps(run)
    assert [round(r["u"], 6) for r in rows] == [0.0, 1.0, 2.0]
    assert all(r["n_frames"] == 6 for r in rows)            # 300 sampled steps, a frame every 50
    with output.open_run(run) as h5:
        b = json.loads(h5["parameters"].attrs["bridge"])
        qs_wet = output.read_observable(h5, "qs_wet_length")[1]
        edges = np.asarray(b["x_edges"])
    for r, wl in zip(rows, qs_wet):
        # every pad is nearly all wet at these small u (its lines at its edges) ...
        assert np.all(r["wet_fraction"] > 0.7) and np.all(r["wet_fraction"] <= 1.0)
        assert r["wet_area"] == pytest.approx(r["wet_fraction"] * 64.0)
        # ... and the y-summed map read as one profile is the engine's own pad-wide reading
        # (its layer spans the whole box in y; the map only the pads' span: the same lines)
        rows_pads = slice(2, 6)           # 4 rows of 2 over the pads, 2 rows of margin on either side
        assert r["y_edges"][2] == -4.0 and r["y_edges"][6] == 4.0 and r["bottom"].shape[1] == 8
        lines, wet = pad_lines(r["bottom"][:, rows_pads].mean(axis=1), r["top"][:, rows_pads].mean(axis=1),
                               r["x_edges"], r["level"], 8.0, r["u"], "topographic")
        assert wet == pytest.approx(wl, abs=1.0)
        assert r["x_edges"] == pytest.approx(edges)
        # the lateral sides lie near the pads' edges (y = -+4), within 1.5 r_c
        lat = r["lateral"]
        assert np.all(np.abs(lat["left"] + 4.0) < 1.5) and np.all(np.abs(lat["right"] - 4.0) < 1.5)
        assert abs(lat["bulge_mid"]) < 1.5
        for name in square.LINES:
            assert r["lines"][name].shape == (4,)
    s = square.summary(rows)
    assert s["u"] == [r["u"] for r in rows] and len(s["lines"]["top_front"][0]) == 4 and len(s["y"]) == 4
    # us=: only the u-steps nearest the offsets asked, each the same as in the full read
    some = square.maps(run, us=[0.9, 2.4])
    assert [r["u"] for r in some] == [rows[1]["u"], rows[2]["u"]]
    for a, b in zip(some, rows[1:]):
        assert np.array_equal(a["bottom"], b["bottom"]) and np.array_equal(a["wet_area"], b["wet_area"])


def test_the_top_view_is_drawn_and_analyze_reports_the_square_block(run, tmp_path, capsys):
    png = square.top_view(square.maps(run), tmp_path / "top.png")
    img = matplotlib.image.imread(png)
    assert img.shape[0] > 300 and np.unique(img.reshape(-1, img.shape[-1]), axis=0).shape[0] > 20
    assert cli.main(["analyze", str(run), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["square"]["wet_fraction_top"][0] > 0.7 and len(out["square"]["u"]) == 3


def test_a_strip_run_is_refused_by_the_square_analysis(tmp_path):
    path = tmp_path / "strip.h5"
    simulation.run(scenes.parse(BRIDGE, overrides=["shear.u_end=1.0", "output.frames_every=100"]), path)
    with pytest.raises(ValueError, match="not square"):
        square.maps(path)
