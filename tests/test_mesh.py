"""Zero-level surfaces and contours: closing across periodic seams, capping at domain edges,
volumes against analytic sets, file formats and bad input."""
import csv
import json
import math
import os
import warnings

import numpy as np
import pytest
import trimesh
from scipy.integrate import quad

import hjreach
from hjreach import mesh as hm

TWO_PI = 2.0 * math.pi


def _wrap(a):
    return (a + math.pi) % TWO_PI - math.pi


def _segment(r, d):
    """Area of the part of a disk of radius r beyond a line at distance d from its centre."""
    if d >= r:
        return 0.0
    if d <= -r:
        return math.pi * r * r
    return r * r * math.acos(d / r) - d * math.sqrt(r * r - d * d)


# A ball of radius 1 centred at (0, 0, psi = 0): it straddles the periodic seam psi = 0 = 2 pi
# and is cut by the non-periodic edge x = 0.6.
BALL_R, BALL_CUT = 1.0, 0.6


def ball_value(x, y, p):
    return np.sqrt(x ** 2 + y ** 2 + _wrap(p) ** 2) - BALL_R


@pytest.fixture(scope="module")
def ball():
    grid = hjreach.Grid(lo=(-1.5, -1.5, 0.0), hi=(BALL_CUT, 1.5, TWO_PI), shape=(61, 61, 61),
                        periodic=(False, False, True))
    value = ball_value(*grid.coordinates())
    result = hjreach.Result(grid=grid, value=value, times=np.array([1.0]),
                            metadata={"state_names": ["x", "y", "psi"]})
    return result, hm.isosurface(result)


def _ball_volume():
    h = BALL_R - BALL_CUT                     # height of the cap cut off by x = 0.6
    return 4.0 / 3.0 * math.pi * BALL_R ** 3 - math.pi * h * h * (3 * BALL_R - h) / 3.0


def _face_area_where(mesh, axis, at):
    on = np.all(mesh.vertices[mesh.faces][:, :, axis] == at, axis=1)
    return float(mesh.area_faces[on].sum()), on


def test_ball_is_closed_and_encloses_the_analytic_volume(ball):
    result, mesh = ball
    assert mesh.is_watertight and mesh.is_winding_consistent
    exact = _ball_volume()
    assert mesh.volume > 0
    assert abs(mesh.volume / exact - 1) < 0.01
    # the node count, within 2 %; the count that halves boundary nodes, within 0.5 %
    assert abs(mesh.volume / result.volume() - 1) < 0.02
    assert abs(mesh.volume / hm.domain_node_measure(result) - 1) < 0.005


def test_ball_caps_lie_on_the_boundary_face_and_the_seam(ball):
    _, mesh = ball
    lo, hi = mesh.bounds
    assert hi[0] == BALL_CUT                  # cap exactly on the face x = hi
    assert lo[2] == 0.0 and hi[2] == TWO_PI   # the surface reaches both ends of the period
    cap_area, _ = _face_area_where(mesh, 0, BALL_CUT)
    assert cap_area == pytest.approx(math.pi * (BALL_R ** 2 - BALL_CUT ** 2), rel=0.02)
    # seam caps: the psi = 0 cross-section, a unit disk cut by x = 0.6, on both sides
    seam = math.pi - _segment(BALL_R, BALL_CUT)
    for at in (0.0, TWO_PI):
        area, _ = _face_area_where(mesh, 2, at)
        assert area == pytest.approx(seam, rel=0.02)
    # two pieces (one each side of the seam), each closed
    parts = mesh.split(only_watertight=False)
    assert len(parts) == 2 and all(p.is_watertight for p in parts)


def test_ball_normals_point_out_of_the_set(ball):
    result, mesh = ball
    _, on_cap = _face_area_where(mesh, 0, BALL_CUT)
    seam = np.all(np.isin(mesh.vertices[mesh.faces][:, :, 2], (0.0, TWO_PI)), axis=1)
    keep = ~on_cap & ~seam & (mesh.area_faces > 1e-12)
    c = mesh.triangles_center[keep]
    n = mesh.face_normals[keep]
    eps = 0.01
    out = ball_value(*(c + eps * n).T)
    inn = ball_value(*(c - eps * n).T)
    assert np.mean(out > inn) > 0.999
    # caps face outward too: +x on the x = hi face, -psi at psi = 0, +psi at psi = 2 pi
    assert np.all(mesh.face_normals[on_cap & (mesh.area_faces > 1e-12)][:, 0] > 0.999)


def test_moving_disk_tube_against_quadrature():
    # disk of radius r whose centre moves as x = a cos(psi); cut by the edge x = hi
    a, r, xhi = 0.8, 1.0, 1.3
    grid = hjreach.Grid(lo=(-2.0, -1.5, 0.0), hi=(xhi, 1.5, TWO_PI), shape=(61, 61, 30),
                        periodic=(False, False, True))
    x, y, p = grid.coordinates()
    value = np.hypot(x - a * np.cos(p), y) - r
    mesh = hm.isosurface(value, grid=grid)
    exact = quad(lambda s: math.pi * r * r - _segment(r, xhi - a * math.cos(s)), 0.0, TWO_PI,
                 limit=200)[0]
    assert mesh.is_watertight
    assert abs(mesh.volume / exact - 1) < 0.005
    assert len(mesh.split(only_watertight=False)) == 1          # joined across the seam


def test_whole_domain_set_gives_the_box():
    grid = hjreach.Grid(lo=(-1.0, 0.0, 0.0), hi=(2.0, 1.0, TWO_PI), shape=(7, 5, 8),
                        periodic=(False, False, True))
    mesh = hm.isosurface(-np.ones(grid.shape), grid=grid)
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(3.0 * 1.0 * TWO_PI, rel=1e-12)
    assert np.allclose(mesh.bounds, [grid.lo, grid.hi])


def test_empty_set_and_level():
    grid = hjreach.Grid(lo=(-2, -2, -2), hi=(2, 2, 2), shape=(41, 41, 41))
    x, y, z = grid.coordinates()
    value = np.sqrt(x * x + y * y + z * z) - 1.0
    assert len(hm.isosurface(value + 5.0, grid=grid).faces) == 0
    # the level 0.2 set is the ball of radius 1.2
    mesh = hm.isosurface(value, grid=grid, level=0.2)
    assert mesh.volume == pytest.approx(4.0 / 3.0 * math.pi * 1.2 ** 3, rel=0.01)


def test_air3d_mesh_matches_node_count():
    presets = pytest.importorskip("games.presets")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = presets.solve_preset("air3d", shape=(26, 20, 24))
    mesh = hm.isosurface(result)
    assert mesh.is_watertight and mesh.volume > 0
    assert abs(mesh.volume / result.volume() - 1) < 0.02


# --------------------------------------------------------------------------- files


@pytest.mark.parametrize("ext", [".stl", ".ply", ".obj", ".glb"])
def test_mesh_files_round_trip(ball, tmp_path, ext):
    result, mesh = ball
    path = tmp_path / f"set{ext}"
    summary = hm.export_zero_set(result, path)
    assert summary.kind == "surface" and summary.watertight
    assert summary.measure == pytest.approx(mesh.volume, rel=1e-12)
    assert {(c["axis"], c["side"]) for c in summary.caps} == {(0, "hi"), (2, "lo"), (2, "hi")}
    back = trimesh.load(path, force="mesh", process=False)
    assert len(back.faces) == len(mesh.faces)
    assert abs(back.volume) == pytest.approx(mesh.volume, rel=1e-5)
    assert os.listdir(tmp_path) == [path.name]                    # no temporary file left


def test_mesh_bad_extension_and_folder(ball, tmp_path):
    result, mesh = ball
    with pytest.raises(ValueError, match=r"one of \.stl, \.ply, \.obj, \.glb, got '\.xyz'"):
        hm.write_mesh(mesh, tmp_path / "set.xyz")
    with pytest.raises(ValueError, match=r"\.stl, \.ply, \.obj, \.glb"):
        hm.export_zero_set(result, tmp_path / "set.csv")
    with pytest.raises(ValueError, match="does not exist"):
        hm.write_mesh(mesh, tmp_path / "missing" / "set.stl")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("shape", [(9,), (5, 5, 5, 5)])
def test_mesher_refuses_other_dimensions(shape):
    grid = hjreach.Grid(lo=(0,) * len(shape), hi=(1,) * len(shape), shape=shape)
    with pytest.raises(ValueError, match="3-D"):
        hm.isosurface(np.zeros(shape) - 1, grid=grid)


def test_contours_refuse_3d(ball, tmp_path):
    result, _ = ball
    with pytest.raises(ValueError, match="2-D"):
        hm.zero_contours(result)
    with pytest.raises(TypeError, match="grid"):
        hm.isosurface(result.value)


# --------------------------------------------------------------------------- 2-D


def _result2(grid, value):
    return hjreach.Result(grid=grid, value=value, times=np.array([1.0]),
                          metadata={"state_names": ["x", "y"]})


def test_disk_contour_closed_at_the_domain_edge(tmp_path):
    grid = hjreach.Grid(lo=(-2.0, -2.0), hi=(0.5, 2.0), shape=(101, 161))
    x, y = grid.coordinates()
    res = _result2(grid, np.hypot(x, y) - 1.0)
    rings = hm.zero_contours(res)
    assert len(rings) == 1
    ring = rings[0]
    assert np.array_equal(ring[0], ring[-1])
    exact = math.pi - _segment(1.0, 0.5)
    assert hm.contour_area(rings) == pytest.approx(exact, rel=0.002)
    assert ring[:, 0].max() == 0.5                                  # closed along x = hi
    # CSV
    summary = hm.export_zero_set(res, tmp_path / "c.csv")
    assert summary.kind == "contour" and summary.contours == 1 and summary.watertight
    with open(tmp_path / "c.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["x", "y", "contour_id"]
    pts = np.array([[float(r["x"]), float(r["y"])] for r in rows])
    assert np.allclose(pts, ring)


def test_annulus_geojson_polygon_with_hole(tmp_path):
    grid = hjreach.Grid(lo=(-2.0, -2.0), hi=(2.0, 2.0), shape=(161, 161))
    x, y = grid.coordinates()
    rho = np.hypot(x, y)
    value = np.abs(rho - 1.0) - 0.4                 # 0.6 <= rho <= 1.4
    res = _result2(grid, value)
    rings = hm.zero_contours(res)
    assert len(rings) == 2
    assert hm.contour_area(rings) == pytest.approx(math.pi * (1.4 ** 2 - 0.6 ** 2), rel=0.003)
    hm.export_zero_set(res, tmp_path / "a.geojson")
    doc = json.loads((tmp_path / "a.geojson").read_text())
    geom = doc["features"][0]["geometry"]
    assert geom["type"] == "Polygon" and len(geom["coordinates"]) == 2   # outer ring + hole
    outer, hole = (np.array(r) for r in geom["coordinates"])
    assert hm._signed_area(outer) > 0 > hm._signed_area(hole)
    assert np.hypot(*outer.T).max() == pytest.approx(1.4, abs=0.01)
    assert doc["features"][0]["properties"]["state_names"] == ["x", "y"]


def test_two_islands_multipolygon_and_periodic_band(tmp_path):
    grid = hjreach.Grid(lo=(-3.0, -1.0), hi=(3.0, 1.0), shape=(121, 41))
    x, y = grid.coordinates()
    value = np.minimum(np.hypot(x - 1.5, y) - 0.5, np.hypot(x + 1.5, y) - 0.5)
    hm.export_zero_set(_result2(grid, value), tmp_path / "two.json")
    geom = json.loads((tmp_path / "two.json").read_text())["features"][0]["geometry"]
    assert geom["type"] == "MultiPolygon" and len(geom["coordinates"]) == 2
    # a band |theta - 0| <= 0.5 on a periodic angle axis crosses the seam: the wrapped
    # slice joins it into one region per side of the seam, cut at theta = lo and hi
    g = hjreach.Grid(lo=(0.0, 0.0), hi=(1.0, TWO_PI), shape=(21, 64), periodic=(False, True))
    _, th = g.coordinates()
    band = np.abs(_wrap(th)) - 0.5
    rings = hm.zero_contours(band, grid=g)
    assert len(rings) == 2
    assert hm.contour_area(rings) == pytest.approx(1.0 * 1.0, rel=1e-9)   # linear in theta


def test_2d_result_refused_by_mesh_formats(tmp_path):
    grid = hjreach.Grid(lo=(-1, -1), hi=(1, 1), shape=(11, 11))
    res = _result2(grid, np.zeros(grid.shape) - 1)
    with pytest.raises(ValueError, match=r"\.csv"):
        hm.export_zero_set(res, tmp_path / "c.stl")
    with pytest.raises(ValueError, match="3-D"):
        hm.isosurface(res)
