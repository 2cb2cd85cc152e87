""".mat export in the ToolboxLS / helperOC layout, loading such files back, and comparing
results: self-agreement, analytic offsets, coarser grids, bad input."""
import json
import math

import numpy as np
import pytest
import scipy.io

import hjreach
from hjreach.compare import compare_results
from hjreach.matlab import export_mat, load_mat, load_mat_result
from tests.paths import TOOLBOXLS_AIR3D_FIXTURES

TWO_PI = 2.0 * math.pi
FIXTURES = TOOLBOXLS_AIR3D_FIXTURES


def tube_result(n, m, radius=1.0, keep_all=False):
    """A disk of radius ``radius`` whose centre circles with the periodic angle."""
    grid = hjreach.Grid(lo=(-2.5, -2.5, 0.0), hi=(2.5, 2.5, TWO_PI), shape=(n, n, m),
                        periodic=(False, False, True))
    x, y, p = grid.coordinates()
    value = np.hypot(x - 0.8 * np.cos(p), y - 0.8 * np.sin(p)) - radius
    times = np.array([0.0, 0.5, 1.0]) if keep_all else np.array([1.0])
    values = np.stack([value + 0.5, value + 0.2, value]) if keep_all else None
    return hjreach.Result(grid=grid, value=value, times=times, values=values,
                          metadata={"game": "analytic-tube", "state_names": ["x", "y", "psi"]})


@pytest.fixture(scope="module")
def fine():
    return tube_result(41, 32)


# --------------------------------------------------------------------------- .mat


def test_mat_layout_loads_back_with_scipy(tmp_path):
    res = tube_result(21, 16, keep_all=True)
    path = export_mat(res, tmp_path / "r.mat")
    mat = scipy.io.loadmat(path)
    g = mat["g"][0, 0]
    grid = res.grid
    assert float(g["dim"].squeeze()) == 3
    assert np.array_equal(g["N"].ravel(), [21, 21, 16]) and g["N"].shape == (3, 1)
    assert np.array_equal(g["min"].ravel(), grid.lo)
    # ToolboxLS: max is the last node, also on the periodic axis (not 2 pi)
    assert np.allclose(g["max"].ravel(), [2.5, 2.5, TWO_PI * 15 / 16], rtol=1e-15)
    assert np.allclose(g["dx"].ravel(), [0.25, 0.25, TWO_PI / 16], rtol=1e-15)
    assert np.allclose((g["max"] - g["min"]).ravel() / (g["N"].ravel() - 1), g["dx"].ravel())
    vs = g["vs"]
    assert vs.shape == (3, 1)
    for k in range(3):
        assert vs[k, 0].shape == (grid.shape[k], 1)
        assert np.array_equal(vs[k, 0].ravel(), grid.axes[k])
    assert [str(b[0][0]) for b in g["bdry"]] == ["addGhostExtrapolate", "addGhostExtrapolate", "addGhostPeriodic"]
    # helperOC layout: time last, data0 the first time, tau a row
    assert mat["data"].shape == (21, 21, 16, 3)
    assert np.array_equal(mat["data"][..., -1], res.value)
    assert np.array_equal(mat["data0"], res.values[0])
    assert np.array_equal(mat["tau"], [[0.0, 0.5, 1.0]])
    assert json.loads(str(mat["metadata"][0]))["game"] == "analytic-tube"
    # only the final value
    export_mat(res, tmp_path / "last.mat", all_times=False)
    last = scipy.io.loadmat(tmp_path / "last.mat")
    assert np.array_equal(last["data"], res.value) and "data0" not in last
    assert np.array_equal(last["tau"], [[1.0]])


def test_mat_round_trip_to_grid_and_values(tmp_path):
    res = tube_result(21, 16, keep_all=True)
    export_mat(res, tmp_path / "r.mat")
    grid, value = load_mat(tmp_path / "r.mat")
    assert grid == res.grid
    assert np.array_equal(value, res.value)
    back = load_mat_result(tmp_path / "r.mat")
    assert np.array_equal(back.values, res.values) and np.array_equal(back.times, res.times)
    assert back.metadata["game"] == "analytic-tube"
    # 1-D and 2-D grids
    for g in (hjreach.Grid((0.0,), (1.0,), (7,)),
              hjreach.Grid((0.0, -1.0), (1.0, TWO_PI - 1.0), (5, 8), (False, True))):
        r = hjreach.Result(grid=g, value=np.arange(g.size, dtype=float).reshape(g.shape), times=np.array([1.0]))
        export_mat(r, tmp_path / "s.mat")
        g2, v2 = load_mat(tmp_path / "s.mat")
        assert g2 == g and np.array_equal(v2, r.value)


def test_toolboxls_style_grid_from_reference_data(tmp_path):
    """A grid struct built only from what ToolboxLS itself stores (min, max, N, function-handle
    names) in a file written by ToolboxLS under Octave: psi periodic with max = last node."""
    ref = scipy.io.loadmat(FIXTURES)
    bdry = np.empty((3, 1), dtype=object)
    bdry[:, 0] = ["addGhostExtrapolate", "addGhostExtrapolate", "addGhostPeriodic"]
    g = {"dim": 3.0, "min": ref["gmin"], "max": ref["gmax"], "N": ref["N"], "bdry": bdry}
    scipy.io.savemat(tmp_path / "tlbx.mat", {"g": g, "data": ref["phi0"]})
    grid, value = load_mat(tmp_path / "tlbx.mat")
    assert grid.periodic == (False, False, True)
    assert grid.shape == (13, 11, 12)
    assert grid.lo == (-6.0, -10.0, 0.0)
    assert grid.hi[:2] == (20.0, 10.0)
    assert grid.hi[2] == pytest.approx(TWO_PI, rel=1e-14)      # last node + dx = 2 pi
    assert np.allclose(grid.axes[0], ref["xs1"].ravel())
    assert np.array_equal(value, ref["phi0"])
    # a file whose bdry could not be read: periodic given by the caller
    scipy.io.savemat(tmp_path / "nob.mat", {"g": {k: g[k] for k in ("dim", "min", "max", "N")},
                                            "data": ref["phi0"]})
    assert load_mat(tmp_path / "nob.mat")[0].periodic == (False, False, False)
    assert load_mat(tmp_path / "nob.mat", periodic=(0, 0, 1))[0] == grid


def test_mat_bad_files(tmp_path):
    with pytest.raises(hjreach.ResultFileError, match="does not exist"):
        load_mat(tmp_path / "none.mat")
    (tmp_path / "junk.mat").write_bytes(b"not a mat file at all" * 10)
    with pytest.raises(hjreach.ResultFileError):
        load_mat(tmp_path / "junk.mat")
    scipy.io.savemat(tmp_path / "nog.mat", {"data": np.zeros((3, 3))})
    with pytest.raises(hjreach.ResultFileError, match="missing g"):
        load_mat(tmp_path / "nog.mat")
    scipy.io.savemat(tmp_path / "shape.mat", {"g": {"dim": 2.0, "min": [[0.0], [0.0]], "max": [[1.0], [1.0]],
                                                    "N": [[4.0], [5.0]]}, "data": np.zeros((4, 4))})
    with pytest.raises(hjreach.ResultFileError, match="shape"):
        load_mat(tmp_path / "shape.mat")
    res = tube_result(5, 4)
    with pytest.raises(ValueError, match=r"\.mat"):
        export_mat(res, tmp_path / "r.txt")
    with pytest.raises(ValueError, match="does not exist"):
        export_mat(res, tmp_path / "missing" / "r.mat")


# --------------------------------------------------------------------------- compare


def test_compare_with_itself(fine, tmp_path):
    c = compare_results(fine, fine)
    assert c.same_grid and not c.interpolated
    assert c.sign_agreement == 1.0 and c.nodes_only_a == c.nodes_only_b == 0
    assert c.volume_difference == 0.0 and c.relative_volume_difference == 0.0
    assert c.hausdorff == 0.0
    # through the .mat and .npz files
    export_mat(fine, tmp_path / "a.mat")
    fine.save(tmp_path / "a.npz")
    c2 = compare_results(tmp_path / "a.npz", tmp_path / "a.mat")
    assert c2.same_grid and c2.sign_agreement == 1.0 and c2.volume_difference == 0.0 and c2.hausdorff == 0.0
    d = c2.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["b_label"].endswith("a.mat") and d["sign_agreement"] == 1.0


def test_compare_with_a_coarser_grid(fine):
    coarse = tube_result(21, 16)
    c = compare_results(fine, coarse)
    assert c.interpolated and not c.same_grid and any("interpolated" in n for n in c.notes)
    assert c.nodes_outside_b == 0
    assert 0.97 < c.sign_agreement < 1.0
    assert 0.0 < abs(c.relative_volume_difference) < 0.05
    # same analytic set on both grids: the surfaces differ only by the interpolation error,
    # well under a coarse cell
    coarse_dx = max(coarse.grid.spacing[:2])
    assert 0.0 < c.hausdorff < 0.5 * coarse_dx
    assert "Hausdorff" in c.distance_method
    assert "sign agreement" in c.summary()


def test_compare_measures_an_analytic_offset():
    # disks of radius 1 and 1.1 (2-D) and balls of radius 1 and 1.1 (3-D): boundaries 0.1 apart
    g2 = hjreach.Grid(lo=(-2.0, -2.0), hi=(2.0, 2.0), shape=(121, 121))
    x, y = g2.coordinates()
    r = np.hypot(x, y)
    a = hjreach.Result(grid=g2, value=r - 1.0, times=np.array([1.0]))
    b = hjreach.Result(grid=g2, value=r - 1.1, times=np.array([1.0]))
    c = compare_results(a, b)
    assert c.hausdorff == pytest.approx(0.1, abs=0.002)
    assert c.volume_difference == pytest.approx(math.pi * (1.1 ** 2 - 1.0), rel=0.03)
    ring = np.count_nonzero((r > 1.0) & (r <= 1.1))
    assert c.nodes_only_b == ring and c.nodes_only_a == 0
    g3 = hjreach.Grid(lo=(-1.5,) * 3, hi=(1.5,) * 3, shape=(41,) * 3)
    x, y, z = g3.coordinates()
    r3 = np.sqrt(x * x + y * y + z * z)
    c3 = compare_results(hjreach.Result(grid=g3, value=r3 - 1.0, times=np.array([1.0])),
                         hjreach.Result(grid=g3, value=r3 - 1.1, times=np.array([1.0])))
    assert c3.hausdorff == pytest.approx(0.1, abs=0.005)
    assert c3.hausdorff_cells == pytest.approx(0.1 / g3.spacing[0], rel=0.05)


def test_compare_distance_wraps_the_periodic_axis():
    # a band around theta = 0, shifted by 0.2 rad across the seam: distance 0.2, not ~2 pi
    g = hjreach.Grid(lo=(0.0, 0.0), hi=(1.0, TWO_PI), shape=(11, 64), periodic=(False, True))
    _, th = g.coordinates()

    def band(c):
        return np.abs((th - c + math.pi) % TWO_PI - math.pi) - 0.5

    c = compare_results(hjreach.Result(grid=g, value=band(0.0), times=np.array([1.0])),
                        hjreach.Result(grid=g, value=band(0.2), times=np.array([1.0])))
    assert c.hausdorff == pytest.approx(0.2, abs=1e-9)


def test_compare_refuses_mismatches(fine, tmp_path):
    g2 = hjreach.Grid(lo=(0, 0), hi=(1, 1), shape=(5, 5))
    flat = hjreach.Result(grid=g2, value=np.zeros((5, 5)), times=np.array([1.0]))
    with pytest.raises(ValueError, match="3-D result with a 2-D"):
        compare_results(fine, flat)
    g3 = hjreach.Grid(lo=fine.grid.lo, hi=fine.grid.hi, shape=(9, 9, 8))
    with pytest.raises(ValueError, match="periodic"):
        compare_results(fine, hjreach.Result(grid=g3, value=np.zeros(g3.shape), times=np.array([1.0])))
    with pytest.raises(ValueError, match=r"\.npz or \.mat"):
        compare_results(fine, tmp_path / "b.csv")
    with pytest.raises(hjreach.ResultFileError):
        compare_results(fine, tmp_path / "missing.npz")


def test_compare_smaller_domain_is_reported(fine):
    g = hjreach.Grid(lo=(-2.0, -2.5, 0.0), hi=(2.5, 2.5, TWO_PI), shape=(37, 41, 32),
                     periodic=(False, False, True))
    x, y, p = g.coordinates()
    b = hjreach.Result(grid=g, value=np.hypot(x - 0.8 * np.cos(p), y - 0.8 * np.sin(p)) - 1.0,
                       times=np.array([1.0]))
    c = compare_results(fine, b)
    assert c.nodes_outside_b == 4 * 41 * 32                 # x = -2.5 .. -2.125 are outside B
    assert c.nodes_compared == fine.grid.size - c.nodes_outside_b
    assert c.sign_agreement > 0.999
