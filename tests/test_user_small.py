"""Small user-facing points: repr(Result) is a summary, not the value array; compare says
when A and B are not the same problem (other frame, game or parameters)."""
import numpy as np

import hjreach
from hjreach.compare import compare_results


def _result(frame="pursuer", v1=2.0, game="two-cars"):
    grid = hjreach.Grid(lo=(-1, -1), hi=(1, 1), shape=(21, 21))
    x, y = grid.coordinates()
    return hjreach.Result(grid=grid, value=np.hypot(x, y) - 0.5, times=np.array([1.0]),
                          metadata={"game": game, "parameters": {"v1": v1, "frame": frame}})


def test_repr_is_a_summary():
    r = _result()
    text = repr(r)
    assert text.startswith("Result(two-cars, grid 21x21, time-to-go 1 s")
    assert "array" not in text and len(text) < 200
    assert f"{np.count_nonzero(r.value <= 0)} nodes in the set" in text


def test_compare_notes_other_frame_game_and_parameters():
    same = compare_results(_result(), _result())
    assert same.sign_agreement == 1.0 and not any("frame" in n for n in same.notes)
    other = compare_results(_result("pursuer"), _result("evader"))
    assert other.sign_agreement == 1.0                     # the numbers alone would mislead
    assert any("evader's frame" in n and "does not measure" in n for n in other.notes)
    assert any("frame" in line for line in other.summary().splitlines())
    params = compare_results(_result(v1=2.0), _result(v1=3.0))
    assert any("v1 2.0 vs 3.0" in n for n in params.notes)
    game = compare_results(_result(), _result(game="homicidal-chauffeur"))
    assert any("unlike things" in n for n in game.notes)


def test_output_cut_off_by_the_reader_is_not_an_error():
    """`hjreach presets --json | head`: the reader leaves early; no 'error: Broken pipe'."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    run = subprocess.run(f"{sys.executable} -m cli presets --json | true; echo $? ${{PIPESTATUS[0]}} >&2",
                         shell=True, executable="/bin/bash", cwd=root, capture_output=True, text=True, timeout=120)
    assert "error" not in run.stderr.lower()
    assert run.stderr.split()[-1] in ("0", "141")       # 141 when the write came after the reader left
