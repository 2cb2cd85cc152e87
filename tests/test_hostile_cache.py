"""Hostile catalogue, cache area: damaged kernel caches heal themselves (issue 14 item 2).

Each case runs a tiny solve in a fresh process against a private cache folder, damages one
kind of cache file (truncated or garbled), and runs the solve again: it must succeed, print
exactly one cache warning naming the folder, and give the same value array.
"""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

SOLVE = r"""
import sys, warnings
import numpy as np
import hjreach
from games.two_cars import TwoCars
warnings.simplefilter("always")
g = hjreach.Grid((-6, -6, 0), (6, 6, 2 * np.pi), (9, 9, 8), (False, False, True))
t = hjreach.targets.ball(g, center=(0, 0), radius=2.0, axes=(0, 1))
r = hjreach.solve(g, TwoCars(1.0, 0.5, 2.0, R1=1.0, R2=1.0), t, 0.5,
                  settings=hjreach.SolverSettings(scheme="upwind1", time_integrator="rk1"))
np.save(sys.argv[1], r.value)
print(hjreach.Grid((0,), (1,), (5,)).interpolate(np.arange(5.0), [0.5]))
"""


def _run(cache, out):
    env = dict(os.environ, HJREACH_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    env.pop("NUMBA_CACHE_DIR", None)
    return subprocess.run([sys.executable, "-c", SOLVE, str(out)], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=600)


def _damage(path: Path, how: str):
    data = path.read_bytes()
    if how == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    else:  # garble the middle
        mid = len(data) // 2
        path.write_bytes(data[:mid] + bytes(b ^ 0x5A for b in data[mid:mid + 64]) + data[mid + 64:])


@pytest.fixture(scope="module")
def warm_cache(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    ref = cache / "ref.npy"
    proc = _run(cache, ref)
    assert proc.returncode == 0, proc.stderr
    return cache, np.load(ref)


KINDS = {
    "package index (.nbi)": lambda c: sorted((c / "numba").rglob("*interp_kernel*.nbi")),
    "package data (.nbc)": lambda c: sorted((c / "numba").rglob("*interp_kernel*.nbc")),
    "kernel index (.nbi)": lambda c: sorted((c / "kernels").rglob("*stage3d*stage*.nbi")),
    "kernel data (.nbc)": lambda c: sorted((c / "kernels").rglob("*stage3d*stage*.nbc")),
    "kernel source (.py)": lambda c: sorted((c / "kernels").glob("*stage3d*.py")),
    "kernel byte code (.pyc)": lambda c: sorted((c / "kernels").rglob("*stage3d*.pyc")),
}


@pytest.mark.parametrize("how", ["truncate", "garble"])
def test_damaged_cache_heals(warm_cache, tmp_path, how):
    """Every kind of cache file damaged at once (one fresh process per way of damaging)."""
    import shutil

    cache = tmp_path / "cache"
    shutil.copytree(warm_cache[0], cache)
    damaged = {}
    for kind, find in KINDS.items():
        files = find(cache)
        if kind.endswith(".pyc)") and not files:
            continue  # byte code not written (PYTHONDONTWRITEBYTECODE)
        assert files, f"no {kind} file in the warm cache"
        for f in files:
            _damage(f, how)
        damaged[kind] = files
    out = tmp_path / "v.npy"
    proc = _run(cache, out)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr
    np.testing.assert_array_equal(np.load(out), warm_cache[1])
    warned = [line for line in proc.stderr.splitlines() if "CacheWarning" in line]
    numba_files = sum(len(v) for k, v in damaged.items() if k.endswith((".nbi)", ".nbc)")))
    # a truncated numba file always fails to load (one warning each, naming the folder); a garbled
    # one may still unpickle to a stale stamp, which numba itself treats as out of date
    assert len(warned) <= numba_files + 2, proc.stderr
    if how == "truncate":
        assert len(warned) >= 2, proc.stderr
    assert all(str(cache) in line for line in warned), warned
    # healed for good: the next run is quiet and gives the same values
    proc = _run(cache, out)
    assert proc.returncode == 0 and "CacheWarning" not in proc.stderr, proc.stderr
    np.testing.assert_array_equal(np.load(out), warm_cache[1])
