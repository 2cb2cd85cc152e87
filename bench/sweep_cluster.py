"""Cluster check on this machine: ``dask scheduler`` plus two ``dask worker`` processes on localhost,
the same sweep run through ``hjreach sweep --scheduler ADDRESS`` and on a 2-worker LocalCluster,
and the two summaries compared column by column (parameters and measures must be identical;
only timings, workers and process ids may differ).

The workers get this checkout on ``PYTHONPATH`` (what a worker on another machine needs: hjreach
importable, the output folder at the same path, a writable kernel cache) and one numba thread.
Run from the repository root::

    python bench/sweep_cluster.py [--spec SPEC] [--keep DIR]
"""
from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TIMING = {"solve_s", "compile_s", "wall_s", "worker", "pid"}


def read(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(ROOT / "bench" / "sweep_small.toml"))
    ap.add_argument("--keep", help="keep the outputs in this folder")
    args = ap.parse_args(argv)
    work = Path(args.keep or tempfile.mkdtemp(prefix="hjreach-cluster-"))
    work.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="1", OMP_NUM_THREADS="1")
    sched_file = work / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen(["dask", "scheduler", "--scheduler-file", str(sched_file), "--port", "0",
                                       "--dashboard-address", ":0"], env=env, cwd=work,
                                      stdout=subprocess.DEVNULL, stderr=open(work / "scheduler.log", "w")))
        for _ in range(100):
            if sched_file.is_file() and sched_file.stat().st_size:
                break
            time.sleep(0.2)
        import json

        address = json.loads(sched_file.read_text())["address"]
        for k in range(2):
            procs.append(subprocess.Popen(["dask", "worker", address, "--nthreads", "1", "--nworkers", "1",
                                           "--dashboard-address", ":0"], env=env, cwd=ROOT,
                                          stdout=subprocess.DEVNULL, stderr=open(work / f"worker{k}.log", "w")))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
            print(f"scheduler {address} with workers {sorted(c.scheduler_info()['workers'])}", flush=True)
        outs = {}
        for label, extra in (("cluster", ["--scheduler", address]), ("local", ["--workers", "2"])):
            out = work / label
            shutil.rmtree(out, ignore_errors=True)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "cli", "sweep", args.spec, "--out", str(out), "--quiet",
                            "--no-plots", *extra], cwd=ROOT, env=env, check=True)
            print(f"{label}: {time.perf_counter() - t0:.1f} s", flush=True)
            outs[label] = read(out / "summary.csv")
        a, b = outs["cluster"], outs["local"]
        assert len(a) == len(b), (len(a), len(b))
        diffs = [(ra["case_id"], k, ra[k], rb.get(k)) for ra, rb in zip(a, b) for k in ra
                 if k not in TIMING and ra[k] != rb.get(k)]
        workers = sorted({r["worker"] for r in a})
        print(f"{len(a)} cases; cluster run used workers {workers}; differing non-timing cells: {len(diffs)}")
        for d in diffs[:10]:
            print("  ", d)
        return 0 if not diffs else 1
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
