"""Reach-avoid from scenario files and options: the shipped file solves and validates, an
obstacle removes what lies behind it, options equal the file, dissipation and convergence
are honoured, bad tables are refused."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hjreach
from games.scenario_file import load_scenario_file

ROOT = Path(__file__).resolve().parents[1]
FILE = ROOT / "games" / "scenarios" / "reach_avoid.toml"


def _hj(*args):
    return subprocess.run([sys.executable, "-m", "cli", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)


def test_shipped_file_loads_with_its_obstacle():
    sf = load_scenario_file(FILE)
    sc = sf.scenario
    assert sc.dissipation == "local" and sc.convergence_tol == pytest.approx(1e-3)
    assert len(sc.obstacles) == 1 and sc.obstacles[0]["type"] == "box"
    _, obstacle = sc.sets()
    x, y = sc.grid.coordinates()
    assert np.all(obstacle[(np.abs(x) < 0.05) & (np.abs(y - 0.3) < 0.02)] < 0)
    assert np.all(obstacle[np.hypot(x, y) < 0.2] > 0)


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    d = tmp_path_factory.mktemp("ra")
    with_obstacle, without = d / "ra.npz", d / "free.npz"
    r = _hj("solve", "--scenario", FILE, "--grid", "61", "--out", with_obstacle, "--quiet", "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    r2 = _hj("solve", "hc-limited", "--grid", "61", "--domain=-0.8:0.8,-0.8:0.8", "--dissipation", "local",
             "--convergence-tol", "0.001", "--out", without, "--quiet")
    assert r2.returncode == 0, r2.stderr
    return summary, hjreach.Result.load(with_obstacle), hjreach.Result.load(without), with_obstacle, d


def test_obstacle_cuts_the_capture_region(solved):
    summary, ra, free, _, _ = solved
    assert summary["obstacles"] == 1 and summary["dissipation"] == "local"
    # the summary and the file agree on convergence (on this coarse grid the 1e-3 tolerance
    # may or may not be met by 1.5 s)
    assert summary["converged"] is ra.metadata["converged"]
    assert (summary["final_time_s"] < 1.5) is summary["converged"]
    assert ra.metadata["obstacle"] is True and ra.metadata["dissipation"] == "local"
    x, y = ra.grid.coordinates()
    in_box = (np.abs(x) <= 0.05) & (y >= 0.28) & (y <= 0.32)
    assert np.all(ra.value[in_box] > 0)                       # never in the set
    lost = (free.value <= 0) & (ra.value > 0)
    assert np.any(lost & (y > 0.24))                          # the cusp beyond the capture circle
    assert not np.any(lost & (np.hypot(x, y) < 0.2))          # the capture disc itself stays
    assert not np.any((ra.value <= 0) & (free.value > 0))     # an obstacle never adds states


def test_obstacle_option_equals_the_file(solved, tmp_path):
    _, ra, _, _, _ = solved
    out = tmp_path / "opt.npz"
    r = _hj("solve", "hc-limited", "--grid", "61", "--domain=-0.8:0.8,-0.8:0.8", "--horizon", "1.5",
            "--dissipation", "local", "--convergence-tol", "0.001",
            "--obstacle", '{type = "box", lo = [-0.06, 0.27], hi = [0.06, 0.33], axes = ["x", "y"]}',
            "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    assert np.allclose(hjreach.Result.load(out).value, ra.value)


def test_validate_counts_only_captures_before_the_obstacle(solved):
    _, _, _, path, _ = solved
    r = _hj("validate", path, "--samples", "12", "--margin", "0.01", "--band", "0.3", "--json", "--quiet")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert "captures_through_obstacle" in data["inside"] and "captures_through_obstacle" in data["outside"]
    assert any("reach-avoid" in n for n in data["notes"])
    assert data["inside"]["rate"] == 1.0 and data["outside"]["rate"] == 1.0


@pytest.mark.parametrize("text, match", [
    ('[[obstacles]]\ntype = "disc"\n', "type must be one of"),
    ('[[obstacles]]\ntype = "box"\nlo = [0, 0]\nhi = [1, 1]\naxes = ["x", "q"]\n', "unknown axis 'q'"),
    ('[target]\ntype = "ball"\ncenter = [0, 0]\n', "needs radius"),
    ('[solver]\ndissipation = "upwind"\n', "dissipation must be one of"),
    ('[solver]\nconvergence_tol = -1\n', "convergence_tol must be"),
])
def test_bad_tables_refused(tmp_path, text, match):
    f = tmp_path / "bad.toml"
    f.write_text('preset = "hc-limited"\n' + text)
    with pytest.raises(ValueError, match=match):
        load_scenario_file(f)


def test_bad_shape_option_is_one_line(tmp_path):
    r = _hj("solve", "hc-limited", "--obstacle", "box 1 2", "--out", tmp_path / "x.npz")
    assert r.returncode == 2 and "inline table" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_moving_obstacle_in_a_scenario_file_reaches_the_solver(tmp_path):
    from games.scenario import solve_scenario

    f = tmp_path / "moving.toml"
    f.write_text('preset = "hc-limited"\n[grid]\nshape = 41\n[solver]\nhorizon = 0.5\n'
                 '[[obstacles]]\ntype = "ball"\ncenter = [0.5, 0.0]\nradius = 0.1\naxes = ["x", "y"]\n'
                 'velocity = [-0.4, 0.0]\n')
    sc = load_scenario_file(f).scenario
    res = solve_scenario(sc, warn=False)
    assert res.metadata["moving_obstacle"] is True and res.metadata["moving_target"] is False
    assert res.metadata["scenario"]["obstacles"][0]["velocity"] == [-0.4, 0.0]
    x, y = res.grid.coordinates()
    # at the start of the game (time-to-go 0.5 s) the ball is centred at x = 0.5
    assert np.all(res.value[np.hypot(x - 0.5, y) < 0.08] > 0)
