"""Signals in practice (issue 14): SIGINT at several moments of ``hjreach run`` and SIGTERM
while a 201^3 result is being saved.

    python -m bench.signals [--delays 0.1,0.3,0.5,1,5] [--grid 201]

For each delay: a folder holding an earlier, complete run (stand-in files and manifest) gets
``python -m cli run --out FOLDER --quiet`` and a SIGINT after the delay.  Reported: the exit
status (130 expected, or 0 if the run finished first), hidden or temporary files left
anywhere in the folder, and whether the folder still holds exactly the earlier run.

Then ``python -m cli solve air3d --grid N --horizon 0.05 --out big.npz`` (a few steps, so that
the run is mostly the save of the N^3 result) is watched until its temporary
``.big.npz.*.tmp`` file appears (the save has begun) and gets a SIGTERM: exit status 143
expected, no temporary file and no ``big.npz`` left.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _hidden(folder):
    return sorted(str(p.relative_to(folder)) for p in Path(folder).rglob("*")
                  if p.name.startswith(".") or p.name.endswith(".tmp"))


def sigint_run(delay, work):
    out = Path(work) / f"run-{delay}"
    out.mkdir()
    old = {"result.npz": b"earlier", "validation.json": b"{}", "set.png": b"png"}
    for name, data in old.items():
        (out / name).write_bytes(data)
    (out / "hjreach-run.json").write_text(json.dumps({"files": sorted(old)}))
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "cli", "run", "--out", str(out), "--quiet"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=600)
    names = sorted(p.name for p in out.iterdir())
    intact = names == sorted([*old, "hjreach-run.json"]) and all((out / n).read_bytes() == d for n, d in old.items())
    return dict(delay_s=delay, exit=proc.returncode, seconds=round(time.perf_counter() - t0, 2),
                leftovers=_hidden(out), earlier_run_intact=intact, stderr=err.strip().splitlines()[-1:] if err else [])


def sigterm_save(grid, work):
    out = Path(work) / "big.npz"
    # a short horizon: the solve takes a few steps and the save of the 201^3 result follows
    proc = subprocess.Popen([sys.executable, "-m", "cli", "solve", "air3d", "--grid", str(grid), "--horizon", "0.05",
                             "--out", str(out), "--quiet"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.perf_counter()
    seen = None
    while proc.poll() is None:
        tmp = [p for p in Path(work).iterdir() if p.name.startswith(".big.npz.") and p.name.endswith(".tmp")]
        if tmp:
            seen = tmp[0].name
            time.sleep(0.2)  # well inside the save
            proc.send_signal(signal.SIGTERM)
            break
        time.sleep(0.02)
    _, err = proc.communicate(timeout=600)
    return dict(grid=grid, exit=proc.returncode, seconds=round(time.perf_counter() - t0, 1), temp_file_seen=seen,
                leftovers=_hidden(work), result_written=out.exists(),
                stderr=err.strip().splitlines()[-1:] if err else [])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--delays", default="0.1,0.3,0.5,1,5")
    p.add_argument("--grid", type=int, default=201)
    p.add_argument("--skip-run", action="store_true", help="only the SIGTERM-during-save part")
    p.add_argument("--json", metavar="FILE")
    args = p.parse_args(argv)
    report = {"machine": f"{os.cpu_count()} cores (shared)", "sigint_run": [], "sigterm_save": None}
    with tempfile.TemporaryDirectory() as work:
        for d in [] if args.skip_run else [float(x) for x in args.delays.split(",")]:
            row = sigint_run(d, work)
            report["sigint_run"].append(row)
            print(json.dumps(row), flush=True)
        big = Path(work) / "big"
        big.mkdir()
        report["sigterm_save"] = sigterm_save(args.grid, big)
        print(json.dumps(report["sigterm_save"]), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
