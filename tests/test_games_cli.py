"""``hjreach solve`` and ``hjreach presets``: a real run from a shell, and one-line errors."""
import json
import os
import subprocess
import sys

import pytest

import hjreach
from cli import main
from games.presets import PRESETS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_solve_from_a_shell(tmp_path):
    out = tmp_path / "hc.npz"
    proc = subprocess.run(
        [sys.executable, os.path.join(ROOT, "cli.py"), "solve", "hc-limited", "--grid", "41",
         "--domain=-0.6:0.6,-0.6:0.6", "--horizon", "0.5", "--scheme", "eno2", "--rk", "2",
         "--v2", "1.4", "--out", str(out)],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "wrote" in proc.stdout and "touches the domain boundary: none" in proc.stdout
    res = hjreach.Result.load(out)
    assert res.value.shape == (41, 41)
    meta = res.metadata
    assert meta["game"] == "homicidal-chauffeur" and meta["preset"] == "hc-limited"
    assert meta["parameters"]["v2"] == 1.4 and meta["scheme"] == "eno2"
    assert meta["horizon"] == 0.5 and meta["boundary_touch"] == []


def test_presets_lists_every_preset(capsys):
    assert main(["presets"]) == 0
    text = capsys.readouterr().out
    for name in PRESETS:
        assert name in text
    assert main(["presets", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["air3d"]["shape"] == [51, 40, 50] and data["air3d"]["parameters"]["frame"] == "evader"


@pytest.mark.parametrize("argv,word", [
    ([], "COMMAND"),
    (["solve", "air3d"], "--out"),
    (["solve", "air4d", "--out", "{tmp}/a.npz"], "air4d"),
    (["solve", "air3d", "--out", "{tmp}/a.txt"], ".npz"),
    (["solve", "air3d", "--out", "{tmp}/missing/a.npz"], "does not exist"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--v1", "-5"], "v1"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--R", "2"], "--R"),
    (["solve", "hc-limited", "--out", "{tmp}/a.npz", "--v2", "3"], "v2"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--grid", "21,x"], "--grid"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--grid", "21,21"], "shape"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--domain=0:1,0:1"], "lo"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--horizon", "0"], "horizon"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--scheme", "weno9"], "scheme"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--cfl", "1.5"], "cfl"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--times", "9"], "--times"),
    (["solve", "two-cars", "--out", "{tmp}/a.npz", "--R1", "1", "--w1-max", "2"], "not both"),
    (["solve", "air3d", "--out", "{tmp}/a.npz", "--frame", "world"], "frame"),
    (["fly"], "fly"),
])
def test_user_errors_give_one_line_and_status_2(argv, word, tmp_path, capsys):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hjreach: error:")
    assert word in err
    assert not list(tmp_path.iterdir())                        # nothing written
