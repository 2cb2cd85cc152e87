"""Figures of a sweep: a measure against one axis per value of another, and 2-D phase maps.

* :func:`plot_lines`: ``y`` (a measure such as ``volume``) against axis ``x``, one line per
  value of axis ``lines``; optionally a horizontal reference per line from ``limits.csv`` (the
  friction atlas' kinematic limit, :mod:`games.sweep.limits`).  Points whose set touched the
  domain edge are drawn hollow (their measure is clipped by the domain).
* :func:`plot_phase`: the cases over two axes (``x``, ``y``) coloured by a boolean measure
  (``flag``, e.g. ``whole_plane``), with an analytic curve over them (``curve = "6.2"``: the
  threshold ``l/R = sqrt(1 - g^2) + g asin(g) - 1`` of the dissertation's (6.2)); a case that
  disagrees with the curve is ringed.
* :func:`make_plots` draws the spec's ``[[plots]]`` (or, when it has none, a sensible default)
  from ``DIR/summary.*`` into ``DIR/<name>.png``; ``hjreach sweep-plot DIR`` calls it.
"""
from __future__ import annotations

from hjreach.errors import InputError

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["plot_lines", "plot_phase", "make_plots", "CURVES"]


def _threshold_62(g):
    g = np.asarray(g, dtype=float)
    return np.sqrt(1.0 - g ** 2) + g * np.arcsin(g) - 1.0


#: Analytic curves a phase map can draw: name -> (label, function of x giving y).
CURVES = {"6.2": ("(6.2): l/R = sqrt(1-g^2) + g asin(g) - 1", _threshold_62)}


def _num(v):
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_lines(rows, path, *, x, y, lines=None, logx=False, logy=False, limits=None, title=None):
    """Measure ``y`` against axis ``x``, one line per value of ``lines``; returns the path."""
    from hjreach import atomic_write

    plt = _figure()
    ok = [r for r in rows if r.get("status") == "ok" and math.isfinite(_num(r.get(y)))]
    if not ok:
        raise InputError(f"no finished case has a value of {y!r} to plot")
    groups = {}
    for r in ok:
        groups.setdefault(r.get(lines) if lines else None, []).append(r)
    fig, ax = plt.subplots(figsize=(9.0, 4.8))
    keys = sorted(groups, key=lambda k: (_num(k), str(k)))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    if len(keys) > len(colors):
        colors = [plt.get_cmap("viridis")(t) for t in np.linspace(0.0, 0.9, len(keys))]
    for i, key in enumerate(keys):
        rs = sorted(groups[key], key=lambda r: _num(r.get(x)))
        xs = np.array([_num(r.get(x)) for r in rs])
        ys = np.array([_num(r.get(y)) for r in rs])
        clipped = np.array([bool(r.get("boundary_touch")) for r in rs])
        c = colors[i % len(colors)]
        lab = f"{lines} = {key:g}" if lines and isinstance(key, (int, float)) else (f"{lines} = {key}" if lines else y)
        ax.plot(xs, ys, "-", color=c, label=lab)
        ax.plot(xs[~clipped], ys[~clipped], "o", color=c)
        if clipped.any():
            ax.plot(xs[clipped], ys[clipped], "o", mfc="white", color=c)
        for lim in limits or []:
            if lines and _num(lim.get(lines)) == _num(key) and math.isfinite(_num(lim.get(y))):
                touched = bool(lim.get("boundary_touch"))
                note = " (clipped by the domain)" if touched else ""
                ax.axhline(_num(lim.get(y)), color=c, ls="--", lw=1.2,
                           label=f"kinematic limit, {lines} = {key:g}{note}")
    if any(bool(r.get("boundary_touch")) for r in ok):
        ax.plot([], [], "o", mfc="white", color="gray", label="set touches the domain edge")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=120), suffix=".png.tmp")
    plt.close(fig)
    return path


def plot_phase(rows, path, *, x, y, flag, curve=None, title=None):
    """Cases over axes ``x`` and ``y`` coloured by the boolean ``flag``; returns the path."""
    from hjreach import atomic_write

    plt = _figure()
    ok = [r for r in rows if r.get("status") == "ok" and r.get(flag) is not None]
    if not ok:
        raise InputError(f"no finished case has a value of {flag!r} to plot")
    xs = np.array([_num(r.get(x)) for r in ok])
    ys = np.array([_num(r.get(y)) for r in ok])
    fl = np.array([r.get(flag) in (True, "True", 1) for r in ok])
    fig, ax = plt.subplots(figsize=(8.6, 5.0))
    ax.scatter(xs[fl], ys[fl], marker="s", s=60, c="tab:red", label=f"{flag}: yes")
    ax.scatter(xs[~fl], ys[~fl], marker="s", s=60, c="tab:blue", label=f"{flag}: no (bounded)")
    if curve:
        label, fn = CURVES[curve]
        gx = np.linspace(np.nanmin(xs), np.nanmax(xs), 200)
        ax.plot(gx, fn(gx), "k-", lw=1.5, label=label)
        pred = ys > fn(xs)
        bad = pred != fl
        if bad.any():
            ax.scatter(xs[bad], ys[bad], s=160, facecolors="none", edgecolors="k", lw=1.2,
                       label=f"disagrees with {curve} ({int(bad.sum())})")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=120), suffix=".png.tmp")
    plt.close(fig)
    return path


def _default_plots(spec, rows):
    axes = list(spec.get("axes") or {})
    if not axes:
        return []
    y = "volume"
    p = {"kind": "lines", "x": axes[0], "y": y}
    if len(axes) > 1:
        p["lines"] = axes[1]
    return [p]


def make_plots(out_dir) -> list:
    """Draw the plots of the sweep in ``out_dir`` (its spec's ``[[plots]]``); returns the paths."""
    from .limits import read_limits
    from .table import read_summary

    out = Path(out_dir)
    spec_path = out / "sweep.json"
    if not spec_path.is_file():
        raise InputError(f"{str(out)!r} holds no sweep (sweep.json)")
    spec = json.loads(spec_path.read_text())
    rows = read_summary(out)
    limits = read_limits(out)
    plots = spec.get("plots") or _default_plots(spec, rows)
    paths = []
    for p in plots:
        name = p.get("file") or (f"{p['kind']}-{p.get('y') or p.get('flag')}-vs-{p['x']}")
        title = p.get("title") or f"{spec.get('name', 'sweep')}: {spec.get('description', '')}"[:90]
        if p["kind"] == "lines":
            paths.append(plot_lines(rows, out / f"{name}.png", x=p["x"], y=p["y"], lines=p.get("lines"),
                                    logx=p.get("logx", False), logy=p.get("logy", False),
                                    limits=limits if p.get("limit") else None, title=title))
        else:
            paths.append(plot_phase(rows, out / f"{name}.png", x=p["x"], y=p["y"], flag=p["flag"],
                                    curve=p.get("curve"), title=title))
    return paths


def curve_disagreements(rows, *, x, y, flag, curve="6.2") -> dict:
    """Where a phase map's computed ``flag`` disagrees with the analytic ``curve``.

    The phase-map cell is the spacing of the distinct ``x`` and ``y`` values (the median
    step).  Each disagreeing case is reported with its distance to the curve in cells
    (Chebyshev: the largest of the two axis distances, minimised over the curve), so that
    "within one grid cell of the curve" is ``cells <= 1``.

    Returns
    -------
    dict
        ``cases`` (finished cases compared), ``disagree`` (list of ``case_id``, ``x``, ``y``,
        ``flag``, ``predicted``, ``cells``), ``cell`` (the two spacings) and
        ``beyond_one_cell`` (how many disagree farther than one cell).
    """
    _, fn = CURVES[curve]
    ok = [r for r in rows if r.get("status") == "ok" and r.get(flag) is not None]
    xs = np.array([_num(r.get(x)) for r in ok])
    ys = np.array([_num(r.get(y)) for r in ok])
    hx = float(np.median(np.diff(np.unique(xs)))) if len(np.unique(xs)) > 1 else 1.0
    hy = float(np.median(np.diff(np.unique(ys)))) if len(np.unique(ys)) > 1 else 1.0
    gx = np.linspace(xs.min() - 2 * hx, xs.max() + 2 * hx, 4001)
    gy = fn(np.clip(gx, 0.0, 1.0))
    out = []
    for r, xv, yv in zip(ok, xs, ys):
        computed = r.get(flag) in (True, "True", 1)
        predicted = bool(yv > fn(xv))
        if computed != predicted:
            cells = float(np.min(np.maximum(np.abs(gx - xv) / hx, np.abs(gy - yv) / hy)))
            out.append({"case_id": r["case_id"], x: float(xv), y: float(yv), flag: computed,
                        "predicted": predicted, "cells": cells})
    return {"cases": len(ok), "disagree": out, "cell": (hx, hy),
            "beyond_one_cell": sum(d["cells"] > 1.0 for d in out)}
