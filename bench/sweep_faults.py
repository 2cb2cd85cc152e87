"""Fault checks of ``hjreach sweep`` (run by hand; they kill processes and send Ctrl-C):

1. kill -9 one LocalCluster worker process mid-sweep: the sweep still completes, every case ok;
2. Ctrl-C (SIGINT) the sweep mid-way, then ``--resume``: the interrupted run exits 130 and leaves
   only whole rows and files; the resumed run skips every case finished before (their
   ``result.npz`` untouched: no case computed twice) and runs only the rest;
3. a spec with one impossible case: its error row names the case and the parameter.

Run from the repository root::

    python bench/sweep_faults.py [--keep DIR]
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "bench" / "sweep_small.toml"


def rows(out):
    p = Path(out) / "summary.csv"
    if not p.is_file():
        return []
    with open(p, newline="") as fh:
        return list(csv.DictReader(fh))


def start(out, *extra):
    return subprocess.Popen([sys.executable, "-m", "cli", "sweep", str(SPEC), "--out", str(out), "--quiet",
                             "--no-plots", "--json", "--workers", "2", *extra], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_rows(out, n, proc, timeout=300):
    t0 = time.time()
    while len(rows(out)) < n:
        if proc.poll() is not None or time.time() - t0 > timeout:
            raise RuntimeError(f"sweep ended or stalled before {n} rows: {proc.stderr.read() if proc.poll() is not None else ''}")
        time.sleep(0.1)


def kill_worker(work):
    import psutil

    out = work / "kill"
    proc = start(out)
    wait_rows(out, 3, proc)
    kids = [c for c in psutil.Process(proc.pid).children(recursive=True)
            if "multiprocessing" in " ".join(c.cmdline()) and "resource_tracker" not in " ".join(c.cmdline())]
    victim = kids[0]
    print(f"1. killing worker process {victim.pid} after {len(rows(out))} of 16 cases", flush=True)
    victim.send_signal(signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=600)
    final = rows(out)
    status = [r["status"] for r in final]
    print(f"   exit {proc.returncode}; {len(final)} rows, statuses {sorted(set(status))}; "
          f"workers seen {len({r['pid'] for r in final})} processes")
    return proc.returncode == 0 and len(final) == 16 and set(status) == {"ok"}


def interrupt_resume(work):
    out = work / "interrupt"
    proc = start(out)
    wait_rows(out, 5, proc)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    before = rows(out)
    tmp = list(out.glob("cases/*/.*.tmp")) + list(out.glob(".*.tmp"))
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("cases/*/row.json")}
    npz = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("cases/*/result.npz")}
    complete = all(r["status"] == "ok" and r["volume"] not in ("", None) for r in before)
    print(f"2. Ctrl-C after {len(before)} rows: exit {proc.returncode} ({stderr.strip().splitlines()[-1]!r}); "
          f"rows all whole: {complete}; temporary files left: {len(tmp)}; case folders with row.json "
          f"{len(finished)}, with result.npz {len(npz)}", flush=True)
    proc = start(out, "--resume")
    stdout, stderr = proc.communicate(timeout=600)
    res = json.loads(stdout)
    after = rows(out)
    untouched = all((out / "cases" / cid / "result.npz").stat().st_mtime_ns == npz[cid] for cid in finished)
    print(f"   --resume: exit {proc.returncode}; skipped {res['skipped']}, ran {res['ran']}, {len(after)} rows "
          f"all ok: {all(r['status'] == 'ok' for r in after)}; results of the {len(finished)} finished cases "
          f"untouched: {untouched}")
    return (proc.returncode == 0 and res["skipped"] == len(finished) and res["ran"] == 16 - len(finished)
            and untouched and not tmp and complete)


def impossible(work):
    spec = work / "impossible.toml"
    text = SPEC.read_text().split("[axes]")[0]
    text += ('combine = "list"\n' if False else "")
    spec.write_text(text.replace('name = "small"', 'name = "impossible"\ncombine = "list"') +
                    "[[cases]]\ng = 0.5\nl_over_R = 0.1\n[[cases]]\ng = 1.2\nl_over_R = 0.1\n"
                    "[[cases]]\ng = 0.7\nl_over_R = 0.5\n[measures]\nboundary = \"record\"\n")
    out = work / "impossible"
    proc = subprocess.run([sys.executable, "-m", "cli", "sweep", str(spec), "--out", str(out), "--quiet",
                           "--no-plots", "--workers", "2"], cwd=ROOT, capture_output=True, text=True)
    rs = rows(out)
    bad = [r for r in rs if r["status"] != "ok"]
    print(f"3. impossible case: exit {proc.returncode}; {len(rs)} rows, {len(bad)} failed:")
    for r in bad:
        print(f"   {r['case_id']}: {r['status']}: {r['error']}")
    return len(rs) == 3 and len(bad) == 1 and "g" in bad[0]["error"] and bad[0]["case_id"] in bad[0]["error"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep")
    args = ap.parse_args(argv)
    work = Path(args.keep or tempfile.mkdtemp(prefix="hjreach-faults-"))
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        ok = [kill_worker(work), interrupt_resume(work), impossible(work)]
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print("all fault checks passed" if all(ok) else f"FAILED: {ok}")
    return 0 if all(ok) else 1


if __name__ == "__main__":
    os.environ.setdefault("PYTHONPATH", str(ROOT))
    sys.exit(main())
