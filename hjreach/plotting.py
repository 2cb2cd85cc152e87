"""Pictures of reach sets: PNG files drawn with matplotlib's Agg canvas (no display needed).

* 2-D results: the set ``V <= level`` filled, its boundary drawn, and optionally the capture
  circle and the pursuer (position and heading) marked.
* 3-D results: slices of the set at chosen values of the third axis (default: ``0, pi/2,
  pi, 3 pi/2`` on an angle axis of period ``2 pi``, otherwise four evenly spaced values) and
  a shaded render of the closed isosurface from :func:`hjreach.mesh.isosurface`.

Axis labels are ``name (unit)``.  Names come from the ``state_names`` argument, else the
result's ``metadata["state_names"]``, else ``axis k``; units from the ``units`` argument,
else ``metadata["units"]`` (a list, or a dict keyed by state name), else ``rad`` for a
periodic axis of period ``2 pi`` and nothing otherwise.  The figure knows nothing of games:
the caller passes the capture radius and the pursuer's position and heading (for the games
in ``games/``, the pursuer sits at the origin of the pursuer's frame).

Slices between grid nodes are interpolated linearly along the third axis (wrapping on a
periodic axis).  Files are written atomically.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from .grid import Grid
from .result import Result, atomic_write
from .errors import InputError, InputTypeError

__all__ = ["plot_result", "plot_capture_region", "plot_slices", "default_slices", "slice_value",
           "axis_labels"]

SET_COLOR = "#d62728"
CIRCLE_COLOR = "#1f77b4"


# --------------------------------------------------------------------------- helpers


def _check_result(result, ndims, what):
    if not isinstance(result, Result):
        raise InputTypeError(f"result must be a hjreach.Result, got {type(result).__name__}")
    ndim = result.grid.ndim
    if ndim not in ndims:
        allowed = " or ".join(f"{n}-D" for n in ndims)
        raise InputError(f"{what} needs a {allowed} result, got a {ndim}-D result of shape "
                         f"{result.grid.shape}")
    value = np.asarray(result.value, dtype=np.float64)
    if not np.all(np.isfinite(value)):
        raise InputError("result value has non-finite entries (nan or inf); cannot plot it")
    return value


def _check_png(path):
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise InputError(f"figure path must end in .png, got {str(path)!r}")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"output folder {str(folder)!r} of {str(path)!r} does not exist")
    return path


def _check_number(name, value, positive=False):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value) or (positive and value <= 0):
        raise InputError(f"{name} must be a finite number{' > 0' if positive else ''}, got {value!r}")
    return value


def _check_pursuer(pursuer):
    """``(x, y, heading or None)`` from ``(x, y)`` or ``(x, y, heading_rad)``."""
    if pursuer is None:
        return None
    try:
        items = [float(v) for v in pursuer]
    except (TypeError, ValueError):
        raise InputTypeError(f"pursuer must be (x, y) or (x, y, heading_rad), got {pursuer!r}") from None
    if len(items) not in (2, 3) or not all(math.isfinite(v) for v in items):
        raise InputError(f"pursuer must be 2 or 3 finite numbers (x, y[, heading_rad]), got {pursuer!r}")
    return items[0], items[1], (items[2] if len(items) == 3 else None)


def _is_angle_axis(grid, k):
    return grid.periodic[k] and math.isclose(grid.hi[k] - grid.lo[k], 2 * math.pi, rel_tol=1e-9)


def _names_units(result, state_names=None, units=None):
    grid = result.grid
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    names = state_names if state_names is not None else meta.get("state_names")
    if names is None:
        names = [f"axis {k}" for k in range(grid.ndim)]
    names = [str(n) for n in names]
    if len(names) != grid.ndim:
        raise InputError(f"state_names must have {grid.ndim} entries, got {len(names)}: {names!r}")
    units = units if units is not None else meta.get("units")
    if isinstance(units, dict):
        units = [units.get(n) for n in names]
    if units is None:
        units = [None] * grid.ndim
    units = list(units)
    if len(units) != grid.ndim:
        raise InputError(f"units must have {grid.ndim} entries, got {len(units)}: {units!r}")
    units = [("rad" if u is None and _is_angle_axis(grid, k) else u) for k, u in enumerate(units)]
    return names, units


def axis_labels(result, state_names=None, units=None) -> list:
    """Axis labels ``"name (unit)"`` for ``result`` (see the module notes for the sources)."""
    names, units = _names_units(result, state_names, units)
    return [f"{n} ({u})" if u else n for n, u in zip(names, units)]


def default_slices(grid: Grid) -> tuple:
    """Default third-axis values for slices of a 3-D grid.

    ``0, pi/2, pi, 3 pi/2`` (brought into ``[lo, hi)``) for an angle axis of period
    ``2 pi``; otherwise four values evenly spaced over the axis, ends included.
    """
    if grid.ndim != 3:
        raise InputError(f"default_slices needs a 3-D grid, got {grid.ndim}-D")
    lo, hi = grid.lo[2], grid.hi[2]
    if _is_angle_axis(grid, 2):
        return tuple(sorted(lo + (a - lo) % (2 * math.pi) for a in
                            (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)))
    if grid.periodic[2]:
        return tuple(lo + (hi - lo) * i / 4 for i in range(4))
    return tuple(np.linspace(lo, hi, 4).tolist())


def slice_value(value, grid: Grid, at: float) -> np.ndarray:
    """The 2-D slice of a 3-D value array at third-axis coordinate ``at``.

    Linear interpolation between the two neighbouring node slices (wrapping on a periodic
    axis).  ``at`` outside a non-periodic axis raises ValueError.
    """
    value = grid.check_values(value)
    if grid.ndim != 3:
        raise InputError(f"slice_value needs a 3-D grid, got {grid.ndim}-D")
    at = _check_number("slice value", at)
    lo, dx, n = grid.lo[2], grid.spacing[2], grid.shape[2]
    u = (at - lo) / dx
    if grid.periodic[2]:
        u = u % n
        i0 = int(math.floor(u)) % n
        i1, t = (i0 + 1) % n, u - math.floor(u)
    else:
        if not (-1e-9 <= u <= n - 1 + 1e-9):
            raise InputError(f"slice value {at!r} is outside the third axis [{lo}, {grid.hi[2]}]")
        u = min(max(u, 0.0), n - 1.0)
        i0 = min(int(math.floor(u)), n - 2)
        i1, t = i0 + 1, u - i0
    return (1.0 - t) * value[:, :, i0] + t * value[:, :, i1]


def _angle_text(a):
    """``pi/2``-style text for multiples of pi/4, else the number."""
    q = a / (math.pi / 4)
    if abs(q - round(q)) < 1e-9:
        num, den = int(round(q)), 4
        g = math.gcd(num, den) or 1
        num, den = num // g, den // g
        if num == 0:
            return "0"
        top = "π" if abs(num) == 1 else f"{abs(num)}π"
        top = ("-" if num < 0 else "") + top
        return top if den == 1 else f"{top}/{den}"
    return f"{a:.3g}"


def _draw_set(ax, x, y, v, level):
    """Fill ``v <= level`` and draw its boundary on a 2-D axes."""
    vmin = float(v.min())
    if vmin <= level:
        ax.contourf(x, y, v.T, levels=[min(vmin, level) - 1.0, level], colors=[SET_COLOR], alpha=0.45)
        if vmin < level < float(v.max()):
            ax.contour(x, y, v.T, levels=[level], colors=["k"], linewidths=1.0)


def _draw_players(ax, grid, capture_radius, pursuer, capture_center, pursuer_label="pursuer"):
    handles = []
    if capture_radius is not None:
        centre = capture_center if capture_center is not None else (
            (pursuer[0], pursuer[1]) if pursuer is not None else (0.0, 0.0))
        ax.add_patch(Circle(centre, capture_radius, fill=False, color=CIRCLE_COLOR, lw=1.5, ls="--"))
        handles.append(Line2D([], [], color=CIRCLE_COLOR, ls="--", label=f"capture circle (r = {capture_radius:g})"))
    if pursuer is not None:
        px, py, heading = pursuer
        ax.plot([px], [py], marker="o", color="k", ms=5, zorder=5)
        if heading is not None:
            span = 0.08 * max(grid.hi[0] - grid.lo[0], grid.hi[1] - grid.lo[1])
            ax.annotate("", xy=(px + span * math.cos(heading), py + span * math.sin(heading)),
                        xytext=(px, py), arrowprops=dict(arrowstyle="-|>", color="k", lw=1.5), zorder=6)
        handles.append(Line2D([], [], marker="o", color="k", ls="", label=pursuer_label))
    return handles


def _frame(ax, grid, labels):
    ax.set_xlim(grid.lo[0], grid.hi[0])
    ax.set_ylim(grid.lo[1], grid.hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])


def _save(fig, path, dpi):
    return atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi), suffix=".png.tmp")


def _validate_common(path, capture_radius, pursuer, capture_center, level, dpi):
    path = _check_png(path)
    if capture_radius is not None:
        capture_radius = _check_number("capture_radius", capture_radius, positive=True)
    pursuer = _check_pursuer(pursuer)
    if capture_center is not None:
        c = _check_pursuer(capture_center)
        if c[2] is not None:
            raise InputError(f"capture_center must be (x, y), got {capture_center!r}")
        capture_center = c[:2]
    level = _check_number("level", level)
    dpi = _check_number("dpi", dpi, positive=True)
    return path, capture_radius, pursuer, capture_center, level, dpi


# --------------------------------------------------------------------------- figures


def plot_capture_region(result, path, *, capture_radius=None, pursuer=None, capture_center=None,
                        pursuer_label="pursuer", state_names=None, units=None, level=0.0, title=None,
                        dpi=120) -> Path:
    """PNG of a 2-D result: the set ``V <= level`` filled, with the capture circle and pursuer.

    Parameters
    ----------
    result : Result
        A 2-D result.
    path : path-like
        Output ``.png`` file.
    capture_radius : float, optional
        Radius (game units) of the capture circle to draw.
    pursuer : (x, y) or (x, y, heading_rad), optional
        Pursuer position (game units) and heading (radians from axis 0); marked by a dot
        and an arrow.
    capture_center : (x, y), optional
        Centre of the capture circle (default: the pursuer, else the origin).
    pursuer_label : str
        Legend text of the marked player (default "pursuer"; e.g. "evader" in a game
        written in the evader's frame).
    state_names, units : sequence of str, optional
        Axis names and units (default from the metadata; see the module notes).
    level : float
        Level of the set boundary (default 0).
    title : str, optional
    dpi : float

    Returns
    -------
    pathlib.Path
    """
    value = _check_result(result, (2,), "plot_capture_region")
    path, capture_radius, pursuer, capture_center, level, dpi = _validate_common(
        path, capture_radius, pursuer, capture_center, level, dpi)
    labels = axis_labels(result, state_names, units)
    grid = result.grid
    x, y = grid.axes
    fig = Figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(1, 1, 1)
    _draw_set(ax, x, y, value, level)
    handles = [Patch(color=SET_COLOR, alpha=0.45, label=f"set V ≤ {level:g}")]
    handles += _draw_players(ax, grid, capture_radius, pursuer, capture_center, str(pursuer_label))
    _frame(ax, grid, labels)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.85)
    ax.set_title(title if title is not None else _default_title(result))
    fig.tight_layout()
    return _save(fig, path, dpi)


def _default_title(result):
    meta = result.metadata if isinstance(result.metadata, dict) else {}
    game = meta.get("preset") or meta.get("game") or "reach set"
    times = np.asarray(result.times).ravel()
    when = f", time-to-go {float(times[-1]):g} s" if times.size else ""
    return f"{game}{when}"


def _shaded_faces(mesh, light=(0.4, -0.5, 0.75)):
    light = np.asarray(light) / np.linalg.norm(light)
    shade = 0.35 + 0.65 * np.clip(mesh.face_normals @ light, 0.0, 1.0)
    base = np.array([0.84, 0.15, 0.16])
    return np.column_stack([np.outer(shade, base), np.full(len(shade), 0.9)])


def plot_slices(result, path, *, slices=None, surface=True, capture_radius=None, pursuer=None,
                capture_center=None, pursuer_label="pursuer", state_names=None, units=None, level=0.0,
                title=None, dpi=110) -> Path:
    """PNG of a 3-D result: slices at values of the third axis and an isosurface render.

    Parameters
    ----------
    result : Result
        A 3-D result (axes 0 and 1 are drawn in each slice).
    path : path-like
        Output ``.png`` file.
    slices : sequence of float, optional
        Third-axis values (its units, e.g. radians); default :func:`default_slices`.  At most 9.
    surface : bool
        Add a 3-D render of the closed isosurface (default True).
    capture_radius, pursuer, capture_center, pursuer_label, state_names, units, level, title, dpi
        As for :func:`plot_capture_region`; the circle and pursuer are drawn in every slice.

    Returns
    -------
    pathlib.Path
    """
    value = _check_result(result, (3,), "plot_slices")
    path, capture_radius, pursuer, capture_center, level, dpi = _validate_common(
        path, capture_radius, pursuer, capture_center, level, dpi)
    grid = result.grid
    labels = axis_labels(result, state_names, units)
    if slices is None:
        slices = default_slices(grid)
    try:
        slices = [float(s) for s in np.atleast_1d(slices)]
    except (TypeError, ValueError):
        raise InputTypeError(f"slices must be a sequence of numbers, got {slices!r}") from None
    if not 1 <= len(slices) <= 9:
        raise InputError(f"slices must have 1 to 9 values, got {len(slices)}")
    planes = [slice_value(value, grid, s) for s in slices]       # validates each value

    ncols = 2 if len(slices) > 1 else 1
    nrows = int(math.ceil(len(slices) / ncols))
    extra = 1 if surface else 0
    fig = Figure(figsize=(4.2 * (ncols + 1.3 * extra), 3.9 * nrows), layout="constrained")
    gs = fig.add_gridspec(nrows, ncols + extra, width_ratios=[1.0] * ncols + [1.5] * extra)
    names, units = _names_units(result, state_names, units)
    for i, (at, plane) in enumerate(zip(slices, planes)):
        ax = fig.add_subplot(gs[i // ncols, i % ncols])
        x, y = grid.axes[0], grid.axes[1]
        _draw_set(ax, x, y, plane, level)
        handles = _draw_players(ax, grid, capture_radius, pursuer, capture_center, str(pursuer_label))
        _frame(ax, grid, labels)
        ax.grid(True, lw=0.3, alpha=0.5)
        text = _angle_text(at) if _is_angle_axis(grid, 2) else f"{at:.3g}"
        ax.set_title(f"{names[2]} = {text}" + (f" {units[2]}" if units[2] else ""), fontsize=10)
        if i == 0:
            handles = [Patch(color=SET_COLOR, alpha=0.45, label=f"V ≤ {level:g}")] + handles
            ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
    if surface:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        from .mesh import isosurface

        ax3 = fig.add_subplot(gs[:, ncols], projection="3d")
        mesh = isosurface(result, level=level)
        if len(mesh.faces):
            coll = Poly3DCollection(mesh.triangles, facecolors=_shaded_faces(mesh), edgecolors="none",
                                    linewidths=0.0)
            ax3.add_collection3d(coll)
        ax3.set_xlim(grid.lo[0], grid.hi[0])
        ax3.set_ylim(grid.lo[1], grid.hi[1])
        ax3.set_zlim(grid.lo[2], grid.hi[2])
        ax3.set_xlabel(labels[0])
        ax3.set_ylabel(labels[1])
        ax3.set_zlabel(labels[2])
        ax3.view_init(elev=22, azim=-60)
        ax3.set_box_aspect((1.0, 1.0, 0.9), zoom=0.85)      # room for the axis labels
        vol = float(mesh.volume) if len(mesh.faces) else 0.0
        ax3.set_title(f"isosurface V = {level:g} (volume {vol:.4g})", fontsize=10)
    fig.suptitle(title if title is not None else _default_title(result))
    return _save(fig, path, dpi)


def plot_result(result, path, **options) -> Path:
    """PNG of a 2-D or 3-D result: :func:`plot_capture_region` or :func:`plot_slices`.

    Keyword options are those of the function chosen (``slices`` and ``surface`` only for
    3-D); a 1-D or higher-dimensional result raises ValueError.
    """
    if not isinstance(result, Result):
        raise InputTypeError(f"result must be a hjreach.Result, got {type(result).__name__}")
    ndim = result.grid.ndim
    if ndim == 2:
        bad = sorted(set(options) & {"slices", "surface"})
        if bad:
            raise InputTypeError(f"option(s) {', '.join(bad)} apply to 3-D results only; this result is 2-D")
        return plot_capture_region(result, path, **options)
    if ndim == 3:
        return plot_slices(result, path, **options)
    raise InputError(f"plot_result draws 2-D or 3-D results, got a {ndim}-D result of shape {result.grid.shape}")
