"""The outcome of a validation (:class:`ValidationReport`), as text and as a figure.

:func:`format_validation_table` prints one line per pursuer, :func:`format_validation` a
few lines for a terminal, :func:`plot_validation` draws the kept trajectories.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

import hjreach
from hjreach.errors import InputError, InputTypeError

__all__ = ["ValidationReport", "format_validation_table", "format_validation", "plot_validation",
           "stats", "by_predicted", "rate"]



@dataclass
class ValidationReport:
    """Outcome of :func:`validate_result`.

    Attributes
    ----------
    data : dict
        JSON-ready: ``pursuer``, ``settings``, ``inside``, ``outside`` (each with
        ``samples``, ``agree``, ``rate`` and details), ``named``, ``wall_time_s``.
    trajectories : list of (label, Simulation)
        A few simulations (and the misses) for :func:`plot_validation`.
    """

    data: dict
    trajectories: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return self.data

    @property
    def inside(self) -> dict:
        return self.data["inside"]

    @property
    def outside(self) -> dict:
        return self.data["outside"]


def stats(values):
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if v.size == 0:
        return None
    return dict(mean=float(v.mean()), median=float(np.median(v)), min=float(v.min()), max=float(v.max()))


def by_predicted(rows, horizon, tolerance):
    """Inside agreement grouped by the solver's hitting time (predicted capture time)."""
    edges = [0.0, 0.5, 1.0, 2.0, math.inf]
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = [r for r in rows if r[1] is not None and a <= r[1] < b]
        if not sel:
            continue
        ok = sum(1 for r in sel if r[0] is not None and r[0] <= horizon + tolerance)
        out.append(dict(predicted_from_s=a, predicted_to_s=None if math.isinf(b) else b,
                        samples=len(sel), agree=ok, rate=ok / len(sel)))
    return out


def rate(agree, n):
    return None if n == 0 else agree / n



def _pct(rate):
    return "-" if rate is None else f"{100 * rate:.1f}%"


def format_validation_table(reports) -> str:
    """One line per pursuer: agreement inside and outside, capture times, long escapes.

    ``reports``: mapping pursuer kind -> :class:`ValidationReport` (or its dict).
    """
    head = (f"{'pursuer':<15} {'inside captured':>16} {'rate':>7} {'t_cap median':>12} "
            f"{'outside escaped':>16} {'rate':>7} {'escaped long':>13}")
    lines = [head, "-" * len(head)]
    for kind, rep in reports.items():
        d = rep.to_dict() if isinstance(rep, ValidationReport) else rep
        i, o = d["inside"], d["outside"]
        tc = i.get("capture_time_s")
        lines.append(f"{kind:<15} {i['agree']:>7d} of {i['samples']:<6d} {_pct(i['rate']):>7} "
                     f"{'-' if not tc else format(tc['median'], '.2f') + ' s':>12} "
                     f"{o['agree']:>7d} of {o['samples']:<6d} {_pct(o['rate']):>7} "
                     f"{o['escaped_long']:>5d} ({o['long_duration_s']:g} s)")
    return "\n".join(lines)


def format_validation(report) -> str:
    """A few lines for a terminal: the table, the settings, misses and named starts."""
    d = report.to_dict() if isinstance(report, ValidationReport) else report
    s = d["settings"]
    p = d["pursuer"]
    lines = [f"validation of {d['result']} ({d['game']}) with the {p['kind']} pursuer "
             f"(v = {p['speed_mps']:g} m/s, turn bound {p['max_turn_rate_radps']:.4g} rad/s"
             + (f", mu = {p['friction']:g}" if p.get("friction") else "") + ")",
             f"  {s['samples']} samples per side, margin {s['margin']:g}, "
             f"band {'inf' if s['band'] is None else format(s['band'], 'g')}, "
             f"horizon {s['horizon_s']:g} s (+{s['tolerance_s']:.3g} s), runs to {s['long_duration_s']:g} s, "
             f"dt {s['dt_s']:g} s, seed {s['seed']}"]
    lines.append(format_validation_table({p["kind"]: d}))
    i = d["inside"]
    if i.get("capture_minus_predicted_s"):
        lag = i["capture_minus_predicted_s"]
        lines.append(f"  inside: simulated minus predicted capture time: median {lag['median']:+.3f} s, "
                     f"max {lag['max']:+.3f} s; captured later {i['captured_later']}, never {i['never_captured']}")
    if i.get("by_predicted_capture_time"):
        parts = [f"{b['predicted_from_s']:g}-"
                 f"{'' if b['predicted_to_s'] is None else format(b['predicted_to_s'], 'g')} s: "
                 f"{b['agree']}/{b['samples']}" for b in i["by_predicted_capture_time"]]
        lines.append("  inside agreement by predicted capture time: " + ", ".join(parts))
    for side in ("inside", "outside"):
        for m in d[side]["misses"][:5]:
            st = ", ".join(f"{x:.3f}" for x in m["state"])
            tc = "no capture" if m["capture_time_s"] is None else f"captured at {m['capture_time_s']:.2f} s"
            lines.append(f"  {side} miss at [{st}] (V = {m['value']:+.3f}): {tc}, "
                         f"closest {m['min_distance_m']:.3f} m")
    for row in d.get("named", []):
        v = "off the grid" if row["value"] is None else f"V = {row['value']:+.3f}"
        opt, pp = row["optimal"], row["pure_pursuit"]

        def outcome(r):
            return f"capture at {r['capture_time_s']:.2f} s" if r["captured"] else \
                f"escape (closest {r['min_distance_m']:.2f} m)"
        match = "" if row["parameters_match"] else " [the dissertation used other parameters]"
        lines.append(f"  {row['name']}: {v}; optimal play: {outcome(opt)}; pure pursuit: {outcome(pp)}; "
                     f"dissertation: {row['seed_outcome']}{match}")
    for n in d.get("notes", []):
        lines.append(f"  note: {n}")
    return "\n".join(lines)


def plot_validation(report, path, *, title=None, dpi=110):
    """PNG of the kept trajectories (world frame): inside samples, outside samples, misses.

    Solid lines are pursuers, dashed lines evaders; a circle of the capture radius marks each
    capture.  Written atomically.
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle
    from pathlib import Path

    if not isinstance(report, ValidationReport):
        raise InputTypeError(f"report must be a ValidationReport, got {type(report).__name__}")
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise InputError(f"figure path must end in .png, got {str(path)!r}")
    fig = Figure(figsize=(11, 5.2))
    groups = (("inside", "started inside the set"), ("outside", "started outside the set"))
    colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]
    for k, (side, text) in enumerate(groups):
        ax = fig.add_subplot(1, 2, k + 1)
        sims = [(lab, s) for lab, s in report.trajectories if lab.startswith(side)]
        for j, (label, sim) in enumerate(sims[:8]):
            c = "#d62728" if "miss" in label else colors[j % len(colors)]
            ax.plot(sim.pursuer[:, 0], sim.pursuer[:, 1], "-", color=c, lw=1.3)
            ax.plot(sim.evader[:, 0], sim.evader[:, 1], "--", color=c, lw=1.0)
            ax.plot(sim.pursuer[0, 0], sim.pursuer[0, 1], "o", color=c, ms=4)
            ax.plot(sim.evader[0, 0], sim.evader[0, 1], "s", color=c, ms=4)
            if sim.captured:
                ax.add_patch(Circle(sim.pursuer[-1, :2], sim.capture_radius, fill=False, color=c, lw=0.8))
        d = report.data[side]
        ax.set_title(f"{text}: {d['agree']} of {d['samples']} agree", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, lw=0.3, alpha=0.5)
        handles = [Line2D([], [], color="k", ls="-", label="pursuer"),
                   Line2D([], [], color="k", ls="--", label="evader")]
        if any("miss" in lab for lab, _ in sims[:8]):
            handles.append(Line2D([], [], color="#d62728", ls="-", label="disagreement"))
        ax.legend(handles=handles, fontsize=7, loc="best")
    p = report.data["pursuer"]
    fig.suptitle(title or f"{report.data['result']}: {p['kind']} pursuer vs optimal evader (world frame)")
    fig.tight_layout()
    return hjreach.atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi), suffix=".png.tmp")
