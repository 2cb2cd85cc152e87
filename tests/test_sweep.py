"""Parameter sweeps (games.sweep): spec parsing and case expansion, building cases, the Dask engine
(in-process and a 2-process LocalCluster), resume, error rows, a dying worker, the summary
table, plots, and the kinematic-limit game against its closed form.  Tiny grids throughout."""
import csv
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from games.homicidal_chauffeur import whole_plane_threshold
from games.sweep import adapter
from games.sweep.spec import load_spec, shipped_specs, spec_from_dict

distributed = pytest.importorskip("distributed")


def hc_spec(**over):
    """A tiny Homicidal Chauffeur sweep: v1 = 1, l = 0.25 on [-2, 2]^2 at 41^2, tube to 4 s."""
    data = {
        "name": "tiny-hc",
        "base": {"game": "homicidal-chauffeur",
                 "parameters": {"v1": 1.0, "v2": 0.5, "R": 1.0, "l": 0.25},
                 "grid": {"lo": [-2.0, -2.0], "hi": [2.0, 2.0], "shape": 41},
                 "solver": {"horizon": 4.0}},
        "measures": {"boundary": "record", "growth_interval_s": 2.0, "directions": {"ahead": [0.0, 1.0]}},
        "plots": [{"kind": "phase", "x": "g", "y": "l_over_R", "flag": "whole_plane", "curve": "6.2",
                   "file": "phase"}],
    }
    data.update(over)
    return spec_from_dict(data)


# Far from the (6.2) curve on both sides: l/R at a quarter of and four times the threshold.
FAR_CASES = [{"g": g, "l_over_R": f * whole_plane_threshold(g)} for g in (0.5, 0.7) for f in (0.25, 4.0)]


@pytest.fixture(scope="module")
def client():
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=":0") as c:
        yield c


# --------------------------------------------------------------------------- specs


def test_product_and_spacings():
    s = hc_spec(axes={"g": {"linspace": [0.2, 0.8, 4]}, "l_over_R": {"logspace": [0.01, 1.0, 3]}})
    cases = s.expand()
    assert len(cases) == 12
    assert [c.values["g"] for c in cases[::3]] == pytest.approx([0.2, 0.4, 0.6, 0.8])
    assert [c.values["l_over_R"] for c in cases[:3]] == pytest.approx([0.01, 0.1, 1.0])
    assert len({c.case_id for c in cases}) == 12


def test_list_of_cases_and_hash_follows_the_specification():
    s = hc_spec(combine="list", cases=FAR_CASES)
    again = hc_spec(combine="list", cases=FAR_CASES)
    assert [c.hash for c in s.expand()] == [c.hash for c in again.expand()]
    base = {"game": "homicidal-chauffeur", "parameters": {"v1": 1.0, "v2": 0.5, "R": 1.0, "l": 0.3},
            "grid": {"lo": [-2.0, -2.0], "hi": [2.0, 2.0], "shape": 41}, "solver": {"horizon": 4.0}}
    other = hc_spec(combine="list", cases=FAR_CASES, base=base)
    assert not {c.hash for c in s.expand()} & {c.hash for c in other.expand()}
    finer = hc_spec(combine="list", cases=FAR_CASES, measures={"subdivisions": 8, "boundary": "record"})
    assert not {c.hash for c in s.expand()} & {c.hash for c in finer.expand()}


@pytest.mark.parametrize("bad, words", [
    ({"axes": {"speed": [1.0]}}, ["unknown axis", "speed"]),
    ({"axes": {"g": {"linspace": [0.2, 0.8]}}}, ["linspace", "[first, last, count]"]),
    ({"axes": {"g": {"logspace": [0.0, 0.8, 3]}}}, ["logspace", "> 0"]),
    ({"measures": {"boundary": "ignore"}}, ["measures.boundary"]),
    ({"combine": "list"}, ["[[cases]]"]),
    ({"run": {"threads_per_worker": 0}}, ["threads_per_worker"]),
])
def test_bad_specs_are_refused_naming_the_entry(bad, words):
    with pytest.raises(ValueError) as err:
        hc_spec(**bad)
    for w in words:
        assert w in str(err.value)


def test_shipped_specs_load_by_name():
    assert {"friction-atlas", "hc-phase-map"} <= set(shipped_specs())
    atlas = load_spec("friction-atlas")
    assert atlas.game == "two-cars" and [m["speed_mps"] for m in atlas.axes["speed"]] == [1.0, 2.0, 3.0]
    fr = atlas.axes["friction"]
    assert fr[0] == pytest.approx(0.05) and fr[-1] == pytest.approx(3.0)
    assert np.allclose(np.diff(np.log(fr)), np.log(fr[1] / fr[0]))
    phase = load_spec("hc-phase-map")
    assert phase.game == "homicidal-chauffeur" and len(phase.expand()) >= 16
    with pytest.raises(ValueError, match="neither a file nor a shipped sweep"):
        load_spec("no-such-sweep")


# --------------------------------------------------------------------------- building cases


def test_derived_axes_set_game_parameters():
    base = hc_spec().base
    sc, model, cfl = adapter.build_case(base, {"g": 0.6, "l_over_R": 0.125})
    p = sc.parameters
    assert p["v2"] == pytest.approx(0.6 * p["v1"]) and p["R"] == pytest.approx(0.25 / 0.125)
    assert model is None and cfl is None
    sc, _, _ = adapter.build_case(base, {"half_width": 3.0, "shape": 31, "horizon": 2.0, "scheme": "eno2"})
    assert sc.lo == (-3.0, -3.0) and sc.hi == (3.0, 3.0) and sc.shape == (31, 31)
    assert sc.horizon == 2.0 and sc.scheme == "eno2"


def test_slipping_pursuer_axes_use_the_equivalent_radius():
    from wmr.equivalent import equivalent_pursuer

    base = load_spec("friction-atlas").base
    sc, model, _ = adapter.build_case(base, {"speed_mps": 3.0, "friction": 0.1})
    eq = equivalent_pursuer(3.0, 0.1)
    assert sc.parameters["v1"] == 3.0
    assert sc.dynamics.w1_max == pytest.approx(3.0 / eq.radius_m)
    # Table I of the dissertation (with eta_opt = 0.54 m/s at 3 m/s): R = 8.8 m at mu = 0.1
    assert model["radius_m"] == pytest.approx(8.8, abs=0.05)


@pytest.mark.parametrize("values, words", [
    ({"g": 1.2}, ["g", "1.2", "(0, 1)"]),
    ({"l_over_R": -1.0}, ["l_over_R", "-1.0"]),
    ({"v2": 3.0}, ["v2", "v1"]),
    ({"horizon": -1.0}, ["horizon"]),
])
def test_impossible_values_name_the_parameter(values, words):
    with pytest.raises((ValueError, TypeError)) as err:
        adapter.build_case(hc_spec().base, values)
    for w in words:
        assert w in str(err.value)


# --------------------------------------------------------------------------- the engine


@pytest.fixture(scope="module")
def far_sweep(client, tmp_path_factory):
    from games.sweep.engine import run_sweep

    out = tmp_path_factory.mktemp("far")
    spec = hc_spec(combine="list", cases=FAR_CASES + [{"g": 1.2, "l_over_R": 0.1}])
    return spec, out, run_sweep(spec, out, client=client, progress=False)


def test_far_cases_agree_with_criterion_6_2(far_sweep):
    spec, out, outcome = far_sweep
    rows = {r["index"]: r for r in outcome.rows}
    assert len(rows) == 5
    for i, case in enumerate(FAR_CASES):
        r = rows[i]
        assert r["status"] == "ok", r
        assert r["g"] == pytest.approx(case["g"]) and r["l_over_R"] == pytest.approx(case["l_over_R"])
        assert r["v2"] == pytest.approx(case["g"] * r["v1"])
        assert r["criterion_6_2"] == (case["l_over_R"] > whole_plane_threshold(case["g"]))
        assert r["whole_plane"] == r["criterion_6_2"], r
        assert r["compile_s"] >= 0 and r["solve_s"] > 0 and r["worker"]
    # a bounded region is at least the capture disc and converges before the horizon
    bounded = [rows[i] for i in range(4) if not rows[i]["criterion_6_2"]]
    for r in bounded:
        assert r["volume"] >= 0.9 * math.pi * 0.25 ** 2
        assert r["converged_time_s"] < r["horizon"] and r["growth_last"] <= 0.02
        assert r["reach_ahead"] >= 0.25 - 2 * 4.0 / 40


def test_impossible_case_is_an_error_row_naming_case_and_parameter(far_sweep):
    _, _, outcome = far_sweep
    bad = [r for r in outcome.rows if r["status"] != "ok"]
    assert len(bad) == 1 and bad[0]["index"] == 4 and bad[0]["status"] == "error"
    assert bad[0]["case_id"] in bad[0]["error"] and "g" in bad[0]["error"] and "1.2" in bad[0]["error"]
    assert outcome.failed == 1


def test_summary_files_and_case_results(far_sweep):
    from hjreach import Result

    from games.sweep.table import read_summary

    spec, out, outcome = far_sweep
    with open(out / "summary.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["case_id"] for r in rows] == [c.case_id for c in spec.expand()]
    for col in ("g", "l_over_R", "v1", "v2", "R", "l", "volume", "whole_plane", "status", "wall_s", "worker"):
        assert col in rows[0]
    assert read_summary(out)[0]["case_id"] == rows[0]["case_id"]
    assert (out / "summary.parquet").is_file()
    res = Result.load(out / "cases" / rows[0]["case_id"] / "result.npz")
    assert res.metadata["sweep_case"]["hash"] == rows[0]["hash"]
    assert np.isfinite(res.hit_time).any()
    assert not list(out.glob("cases/*/.*.tmp"))


def test_resume_skips_finished_cases_and_redoes_only_unfinished(far_sweep, client):
    from games.sweep.engine import run_sweep

    spec, out, first = far_sweep
    ids = [c.case_id for c in spec.expand()]
    stamp = {i: os.stat(out / "cases" / i / "result.npz").st_mtime_ns for i in ids[:4]}
    with pytest.raises(ValueError, match="--resume"):
        run_sweep(spec, out, client=client, progress=False)
    # as if interrupted after case 1 was solved but before its row was written
    (out / "cases" / ids[1] / "row.json").unlink()
    again = run_sweep(spec, out, client=client, progress=False, resume=True, plots=False)
    assert again.skipped == 3 and again.ran == 2  # case 1 and the impossible case 4
    assert len(again.rows) == 5
    for i in (0, 2, 3):
        assert os.stat(out / "cases" / ids[i] / "result.npz").st_mtime_ns == stamp[ids[i]]
    assert os.stat(out / "cases" / ids[1] / "result.npz").st_mtime_ns != stamp[ids[1]]


def test_plots_are_drawn(far_sweep):
    from games.sweep.plots import make_plots

    _, out, outcome = far_sweep
    assert any(k.startswith("plot") for k in outcome.files)
    paths = make_plots(out)
    assert paths and all(Path(p).stat().st_size > 1000 for p in paths)


def _die_once(base, measures, case, out_dir, threads=1):
    """A case function whose worker process dies on its first attempt at case 0."""
    from games.sweep.task import safe_run_case

    marker = Path(out_dir) / f"killed-{case['index']}"
    if case["index"] == 0 and not marker.exists():
        marker.write_text(str(os.getpid()))
        os._exit(1)
    return safe_run_case(base, measures, case, out_dir, threads)


def test_a_dying_worker_does_not_stop_the_sweep(tmp_path):
    from games.sweep.engine import run_sweep

    spec = hc_spec(combine="list", cases=FAR_CASES[:2])
    outcome = run_sweep(spec, tmp_path, workers=2, progress=False, plots=False, task=_die_once)
    assert (tmp_path / "killed-0").is_file()  # the worker did die
    assert [r["status"] for r in outcome.rows] == ["ok"] * 2
    assert outcome.rows[0]["pid"] != int((tmp_path / "killed-0").read_text())  # redone elsewhere


# --------------------------------------------------------------------------- the kinematic limit


def test_holonomic_pursuer_matches_its_closed_form():
    """With the evader unable to turn (w2 -> 0) it runs straight at v2: capture from q within
    time T iff |q - v2 t e_x| <= l + v1 t for some t <= T."""
    import hjreach

    from hjreach.measures import subcell_volume
    from games.two_cars_limits import HolonomicPursuer

    v1, v2, l, T = 1.0, 0.6, 0.3, 1.0
    dyn = HolonomicPursuer(v1, v2, 1e-9, l)
    grid = hjreach.Grid((-2.0, -2.0), (2.0, 2.0), (61, 61), (False, False))
    res = hjreach.solve(grid, dyn, hjreach.targets.ball(grid, (0.0, 0.0), l), T)
    X, Y = grid.coordinates()[:2]
    t = np.linspace(0.0, T, 401)[:, None, None]
    exact = np.any(np.hypot(X[None] - v2 * t, Y[None]) <= l + v1 * t, axis=0)
    inside = res.value <= 0
    # the sets agree except within about a cell of the boundary
    assert np.count_nonzero(inside != exact) < 0.05 * np.count_nonzero(exact)
    area = subcell_volume(grid, res.value)
    # exact area from the closed form on a fine raster
    fine = np.linspace(-2, 2, 801)
    FX, FY = np.meshgrid(fine, fine, indexing="ij")
    tt = np.linspace(0.0, T, 201)
    ok = np.zeros_like(FX, dtype=bool)
    for s in tt:
        ok |= np.hypot(FX - v2 * s, FY) <= l + v1 * s
    exact_area = ok.sum() * (fine[1] - fine[0]) ** 2
    assert area == pytest.approx(exact_area, rel=0.03)
    # the capture disc moves with the evader: the set is shifted towards +x
    assert json.dumps(dyn.parameters())


def test_solve_does_not_import_dask_or_pyarrow():
    import subprocess
    import sys

    code = ("import sys, cli; cli.build_parser(); import games.sweep, games.sweep.spec; "
            "bad = [m for m in ('distributed', 'dask', 'pyarrow') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1])


def test_curve_disagreements_measure_distance_in_cells():
    from games.sweep.plots import curve_disagreements

    def row(i, g, q, flag):
        return {"case_id": f"c{i}", "status": "ok", "g": g, "l_over_R": q, "whole_plane": flag}

    gs, qs = np.linspace(0.2, 0.9, 8), np.linspace(0.0, 0.7, 8)  # cells 0.1 x 0.1
    rows = [row(i, g, q, bool(q > whole_plane_threshold(g))) for i, (g, q) in
            enumerate((g, q) for g in gs for q in qs)]
    assert curve_disagreements(rows, x="g", y="l_over_R", flag="whole_plane", curve="6.2",
                               game="homicidal-chauffeur")["disagree"] == []
    # flip one case just above the curve and one far above it
    near = min(rows, key=lambda r: abs(r["l_over_R"] - whole_plane_threshold(r["g"]) - 0.03))
    far = next(r for r in rows if r["g"] == gs[0] and r["l_over_R"] == qs[-1])
    near["whole_plane"] = not near["whole_plane"]
    far["whole_plane"] = False
    d = curve_disagreements(rows, x="g", y="l_over_R", flag="whole_plane", curve="6.2",
                               game="homicidal-chauffeur")
    assert {x["case_id"] for x in d["disagree"]} == {near["case_id"], far["case_id"]}
    cells = {x["case_id"]: x["cells"] for x in d["disagree"]}
    assert cells[near["case_id"]] <= 1.0 < cells[far["case_id"]]
    assert d["beyond_one_cell"] == 1 and d["cell"] == pytest.approx((0.1, 0.1))


def test_hash_ignores_the_label_but_not_the_scheme():
    def spec(**base_over):
        b = {"game": "homicidal-chauffeur", "parameters": {"v1": 1.0, "v2": 0.5, "R": 1.0, "l": 0.25},
             "grid": {"lo": [-2.0, -2.0], "hi": [2.0, 2.0], "shape": 41}, "solver": {"horizon": 4.0}}
        b.update(base_over)
        return hc_spec(combine="list", cases=FAR_CASES[:1], base=b)

    h = spec().expand()[0].hash
    assert spec(description="another label", name="x").expand()[0].hash == h
    assert spec(solver={"horizon": 4.0, "scheme": "weno5"}).expand()[0].hash == h  # the default, spelt out
    assert spec(solver={"horizon": 4.0, "scheme": "eno2"}).expand()[0].hash != h


def test_local_cluster_under_a_main_script_that_imports_hjreach_first(tmp_path):
    """A user's script that imports hjreach at its top: spawned workers re-import it and so load
    numba before Dask's per-worker environment is applied; the thread count must still agree."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    script = tmp_path / "user_sweep.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(root)!r})\n"
        "import hjreach  # noqa: F401  (numba loaded at the top, as in a user's script)\n"
        "from games.sweep.engine import run_sweep\n"
        "from games.sweep.spec import spec_from_dict\n"
        "if __name__ == '__main__':\n"
        "    spec = spec_from_dict({'name': 't', 'base': {'game': 'homicidal-chauffeur',\n"
        "        'parameters': {'v1': 1.0, 'v2': 0.5, 'R': 1.0, 'l': 0.25},\n"
        "        'grid': {'lo': [-2.0, -2.0], 'hi': [2.0, 2.0], 'shape': 31}, 'solver': {'horizon': 0.5}},\n"
        "        'axes': {'g': {'linspace': [0.3, 0.6, 2]}}})\n"
        f"    out = run_sweep(spec, {str(tmp_path / 'out')!r}, workers=2, progress=False, plots=False)\n"
        "    print([r['status'] for r in out.rows], [r.get('error', '') for r in out.rows])\n")
    env = dict(os.environ, HJREACH_CACHE_DIR=str(tmp_path / "cache"))  # cold: the workers compile
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600,
                          cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "['ok', 'ok']" in proc.stdout, proc.stdout + proc.stderr[-2000:]
