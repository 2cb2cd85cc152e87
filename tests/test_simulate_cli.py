"""simulate: play the game from a user's state; trajectory file (CSV/JSON) and figure.

Checked against the set itself: a start well inside the tube is captured within the horizon,
one well outside is not; the file's first row is the given state and V(x0, T); the game
state in the file is the world poses mapped back into the game's frame."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import hjreach
from games.homicidal_chauffeur import HomicidalChauffeur
from games.trajectory import play_from_state

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def hc(tmp_path_factory):
    """hc-limited's game (a bounded capture region; the tube converges by 1.5 s)."""
    game = HomicidalChauffeur(v1=2.0, v2=1.5, R=1.3, l=0.24)
    grid = hjreach.Grid(lo=(-0.8, -0.8), hi=(0.8, 0.8), shape=(81, 81))
    res = hjreach.solve(grid, game, game.target(grid), 1.5, times=[0.5, 1.0, 1.5], keep="all",
                        metadata={"game": game.name, "parameters": game.parameters(), "preset": "hc-limited"})
    path = tmp_path_factory.mktemp("hc") / "hc.npz"
    res.save(path)
    return res, path


def test_inside_start_is_captured_and_outside_start_escapes(hc):
    res, _ = hc
    inside = play_from_state(res, [0.0, 0.3])           # in the cusp above the capture circle
    assert inside.summary["value0"] < 0 and inside.summary["captured"]
    assert inside.summary["capture_time_s"] <= 1.5
    assert inside.summary["play"]["policy"] == "time-dependent"
    outside = play_from_state(res, [0.6, 0.0], duration=3.0)
    assert outside.summary["value0"] > 0 and not outside.summary["captured"]
    c = inside.columns
    assert c["x_m"][0] == pytest.approx(0.0) and c["y_m"][0] == pytest.approx(0.3)
    assert c["value"][0] == pytest.approx(inside.summary["value0"])
    game = HomicidalChauffeur(v1=2.0, v2=1.5, R=1.3, l=0.24)
    back = np.asarray(game.to_game(np.column_stack([c["pursuer_x_m"], c["pursuer_y_m"], c["pursuer_heading_rad"]]),
                                   np.column_stack([c["evader_x_m"], c["evader_y_m"], c["evader_heading_rad"]])))
    assert np.allclose(back[:, 0], c["x_m"]) and np.allclose(back[:, 1], c["y_m"])
    assert np.allclose(c["distance_m"], np.hypot(c["x_m"], c["y_m"]))


def test_bad_states_refused(hc):
    res, _ = hc
    with pytest.raises(ValueError, match="2 finite numbers"):
        play_from_state(res, [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="outside the result's domain"):
        play_from_state(res, [2.0, 0.0])


def _hj(*args):
    return subprocess.run([sys.executable, "-m", "cli", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)


def test_cli_writes_trajectory_and_figure(hc, tmp_path):
    _, path = hc
    out, png = tmp_path / "run.csv", tmp_path / "run.png"
    r = _hj("simulate", path, "--state=0,0.3", "--out", out, "--plot", png)
    assert r.returncode == 0, r.stderr
    assert "captured at" in r.stdout and "play: time-dependent" in r.stdout
    rows = list(csv.DictReader(out.open()))
    assert float(rows[0]["x_m"]) == 0.0 and float(rows[0]["y_m"]) == pytest.approx(0.3)
    assert float(rows[-1]["distance_m"]) == pytest.approx(0.24, abs=0.02)     # ends at capture
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    j = _hj("simulate", path, "--state=0.6,0", "--out", tmp_path / "run.json", "--duration", "2", "--json")
    assert j.returncode == 0, j.stderr
    summary = json.loads(j.stdout)
    doc = json.loads((tmp_path / "run.json").read_text())
    assert summary["captured"] is False and doc["summary"]["captured"] is False
    assert len(doc["columns"]["t_s"]) == 201 and doc["columns"]["t_s"][-1] == pytest.approx(2.0)
    bad = _hj("simulate", path, "--state=0,0,0", "--out", tmp_path / "x.csv")
    assert bad.returncode == 2 and "state must be 2" in bad.stderr
    bad = _hj("simulate", path, "--state=0,0", "--out", tmp_path / "x.txt")
    assert bad.returncode == 2 and ".csv or .json" in bad.stderr
