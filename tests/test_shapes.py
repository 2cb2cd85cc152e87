"""Targets and obstacles as data (hjreach.shapes): each type's signed distance, axes by name,
set operations, a moving shape as a function of the time-to-go, and bad specs refused with
the key and what is allowed."""
import math

import numpy as np
import pytest

import hjreach
from hjreach.shapes import build_set, parse_inline

GRID = hjreach.Grid(lo=(-2.0, -2.0, 0.0), hi=(2.0, 2.0, 2 * math.pi), shape=(41, 41, 8),
                    periodic=(False, False, True))
NAMES = ("x", "y", "psi")


def test_cylinder_box_and_operations():
    x, y, p = GRID.coordinates()
    cyl = build_set({"type": "cylinder", "center": [0.5, 0], "radius": 0.4, "axes": ["x", "y"]}, GRID,
                    state_names=NAMES)
    assert np.allclose(cyl, np.hypot(x - 0.5, y) - 0.4)
    box = build_set(parse_inline('{type = "box", lo = [-1, -0.5], hi = [0, 0.5], axes = [0, 1]}'), GRID)
    inside = (x > -1) & (x < 0) & (np.abs(y) < 0.5)
    assert np.all(box[inside] < 0) and np.all(box[~inside & ((x < -1.05) | (x > 0.05))] > 0)
    both = build_set({"type": "union", "sets": [{"type": "cylinder", "center": [0.5, 0], "radius": 0.4,
                                                  "axes": ["x", "y"]},
                                                 {"type": "box", "lo": [-1, -0.5], "hi": [0, 0.5],
                                                  "axes": ["x", "y"]}]}, GRID, state_names=NAMES)
    assert np.array_equal(both, np.minimum(cyl, box))
    out = build_set({"type": "complement", "set": {"type": "game"}}, GRID, game_target=cyl)
    assert np.array_equal(out, -cyl)
    ball = build_set({"type": "ball", "center": [0, 0, math.pi], "radius": 1.0}, GRID)
    assert ball[20, 20, 4] == pytest.approx(-1.0)                       # the centre node


def test_moving_shape_is_a_function_of_time_to_go():
    spec = {"type": "cylinder", "center": [-1, 0], "radius": 0.3, "axes": ["x", "y"], "velocity": [0.5, 0]}
    moving = build_set(spec, GRID, state_names=NAMES, horizon=2.0)
    assert isinstance(moving, hjreach.TimeVarying)
    x, y, _ = GRID.coordinates()
    # real time t = T - tau: at the start (tau = T) at -1, at the end (tau = 0) at -1 + 0.5 * 2
    assert np.allclose(moving.at(2.0), np.hypot(x + 1, y) - 0.3)
    assert np.allclose(moving.at(0.0), np.hypot(x - 0.0, y) - 0.3)
    with pytest.raises(ValueError, match="horizon"):
        build_set(spec, GRID, state_names=NAMES)


@pytest.mark.parametrize("spec, match", [
    ({"type": "disc"}, "type must be one of"),
    ({"type": "ball", "center": [0, 0]}, "needs radius"),
    ({"type": "ball", "center": [0, 0], "radius": -1, "axes": ["x", "y"]}, "radius must be"),
    ({"type": "ball", "center": [0, 0], "radius": 1, "axes": ["x", "z"]}, "unknown axis 'z'"),
    ({"type": "box", "lo": [0, 0], "hi": [0, 1], "axes": ["x", "y"]}, "lo < hi"),
    ({"type": "box", "lo": [0, 0, 0], "hi": [1, 2], "axes": ["x", "y"]}, "lo must have 2"),
    ({"type": "ball", "center": [0, 0], "radius": 1, "axes": ["x", "y"], "colour": "red"}, "unknown key"),
    ({"type": "union", "sets": []}, "non-empty"),
    ({"type": "game"}, "not available"),
])
def test_bad_specs_are_refused(spec, match):
    with pytest.raises(ValueError, match=match):
        build_set(spec, GRID, state_names=NAMES, where="[target]")


def test_inline_text_errors():
    with pytest.raises(ValueError, match="inline table"):
        parse_inline("ball 0 0 1", "--target")
    with pytest.raises(ValueError, match="not a TOML inline table"):
        parse_inline("{type = ball}", "--target")
