"""Zero level sets of results as surfaces (3-D) and contours (2-D), and their files.

The set is ``V <= level`` (``level = 0`` by default).  Both extractors see the value array
through the same two preparations, so that what they return is a *closed* boundary of the
part of the set that lies in the computational domain:

Periodic closing
    On a periodic axis of ``N`` nodes the first slice is appended after the last one, so
    the array covers the whole period ``[lo, hi]`` (``hi = lo + N dx``) and the surface
    joins across the seam instead of stopping one cell short of it.

Capping
    The array is padded on every side by one layer of values above ``level`` ("outside the
    domain is outside the set"), and after extraction every vertex is clipped back into the
    domain box ``[lo, hi]``.  Where the set reaches a non-periodic domain edge, the surface
    therefore closes with a flat cap lying exactly **on the boundary face** (``x = lo`` or
    ``x = hi``), covering the part of the face where the face's values are ``<= level``.
    A periodic axis is cut the same way at ``lo`` and ``hi`` (two congruent caps, one each
    side of the seam), so the mesh is a closed solid in R^3 whose volume is the set's
    measure over one period.

Note on volumes: the node count ``count(V <= 0) * cell volume`` (``Result.volume``) gives a
boundary node a whole cell, half of which lies outside the domain; a mesh capped on the
boundary face does not, so where the set touches a non-periodic edge the mesh volume is
smaller than the node count by about ``cap area x dx / 2``.  Seam caps cost nothing: a
periodic axis has no half cells.

Orientation: faces wind counter-clockwise seen from outside the set, so normals point out
of ``V <= level`` and the mesh volume is positive.  2-D rings follow the GeoJSON rule:
outer rings counter-clockwise in the ``(axis 0, axis 1)`` plane, holes clockwise.

Nodes whose value equals ``level`` exactly are moved inside by ``1e-7`` of the array's
largest ``|V - level|`` before extraction (they belong to the set and would otherwise give
zero-area triangles).

File formats: surfaces as STL, PLY, OBJ or GLB (trimesh, chosen by the extension),
contours as CSV (``x,y,contour_id``; columns are axis 0, axis 1, contour number) or GeoJSON
(a FeatureCollection with one Feature whose geometry is a Polygon or MultiPolygon in game
units).  Every file is written atomically (temporary file, then rename).
"""
from __future__ import annotations

import io
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import trimesh
from skimage import measure

from .grid import Grid
from .result import Result, atomic_write
from .result import json_default as _json_default
from .errors import InputError, InputTypeError, number

__all__ = [
    "MESH_FORMATS", "CONTOUR_FORMATS", "ZeroSetSummary",
    "isosurface", "zero_contours", "zero_level_points", "zero_level_simplices", "contour_area",
    "write_mesh", "write_contours", "export_zero_set", "mesh_volume_report", "domain_node_measure",
]

#: Surface file extensions and the trimesh file type written for each.
MESH_FORMATS = {".stl": "stl", ".ply": "ply", ".obj": "obj", ".glb": "glb"}
#: Contour file extensions and the format written for each.
CONTOUR_FORMATS = {".csv": "csv", ".geojson": "geojson", ".json": "geojson"}

_NUDGE = 1e-7


# --------------------------------------------------------------------------- inputs


def _value_and_grid(source, grid, ndim=None, what="result", hint=""):
    """``(value float64 array, Grid)`` from a Result or an array plus a grid."""
    if isinstance(source, Result):
        if grid is not None and grid != source.grid:
            raise InputError("grid must not be given with a Result (the result has its own grid)")
        value, grid = np.asarray(source.value), source.grid
    else:
        if grid is None:
            raise InputTypeError(f"{what} must be a Result, or a value array together with grid=Grid(...)")
        if not isinstance(grid, Grid):
            raise InputTypeError(f"grid must be a hjreach.Grid, got {type(grid).__name__}")
        value = grid.check_values(source, "value")
    if ndim is not None and value.ndim != ndim:
        raise InputError(f"{what} must be {ndim}-D, got a {value.ndim}-D result of shape "
                         f"{value.shape}{hint}")
    value = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(value)):
        raise InputError(f"{what} has non-finite values (nan or inf); cannot extract a level set")
    return value, grid


def _check_level(level):
    return number("level", level)


def _shifted(value, level):
    """``value - level`` with exact zeros moved just inside the set; and the scale."""
    v = value - level
    scale = float(np.max(np.abs(v))) if v.size else 0.0
    scale = scale if scale > 0.0 else 1.0
    v = np.where(v == 0.0, -_NUDGE * scale, v)
    return v, scale


def _wrap_periodic(v, grid):
    """Append the first slice after the last on every periodic axis."""
    for k in range(grid.ndim):
        if grid.periodic[k]:
            v = np.concatenate([v, np.take(v, [0], axis=k)], axis=k)
    return v


def _prepared(value, grid, level, cap=True):
    """Array ready for extraction and the game coordinates of its index 0 corner."""
    v, scale = _shifted(value, level)
    v = _wrap_periodic(v, grid)
    origin = np.array(grid.lo, dtype=np.float64)
    if cap:
        v = np.pad(v, 1, mode="constant", constant_values=scale)
        origin = origin - np.array(grid.spacing)
    return v, origin


def _clip_to_domain(points, grid):
    return np.clip(points, np.array(grid.lo), np.array(grid.hi))


def _caps(value, grid, level):
    """Domain faces on which the extracted boundary is closed by a cap."""
    caps = []
    inside = value <= level
    for k in range(grid.ndim):
        faces = (("lo", 0, grid.lo[k]), ("hi", -1, grid.hi[k]))
        if grid.periodic[k]:
            # The wrapped first slice stands at hi: both seam caps follow slice 0.
            faces = (("lo", 0, grid.lo[k]), ("hi", 0, grid.hi[k]))
        for side, index, at in faces:
            if np.any(np.take(inside, index, axis=k)):
                caps.append({"axis": k, "side": side, "at": float(at), "periodic_seam": bool(grid.periodic[k])})
    return caps


# --------------------------------------------------------------------------- surfaces


def isosurface(result, grid=None, *, level=0.0) -> trimesh.Trimesh:
    """Closed surface of the part of the set ``V <= level`` inside the domain.

    Marching cubes (``skimage.measure.marching_cubes``) on the value array wrapped across
    periodic axes and padded with an outside layer (see the module notes for where the caps
    lie).

    Parameters
    ----------
    result : Result or ndarray
        A 3-D result, or a 3-D value array given with ``grid``.
    grid : Grid, optional
        The grid of a value array (not given with a Result).
    level : float, optional
        Level of the set boundary, in units of V (default 0).

    Returns
    -------
    trimesh.Trimesh
        Vertices in game units (axis 0, 1, 2 of the grid); normals point out of the set and
        ``mesh.volume`` is positive.  An empty mesh if no node is in the set.
    """
    level = _check_level(level)
    value, grid = _value_and_grid(result, grid, ndim=3, what="isosurface: result",
                                  hint="; a 2-D result has contours (zero_contours)")
    if not np.any(value <= level):
        return trimesh.Trimesh(vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), dtype=np.int64))
    v, _ = _prepared(value, grid, level, cap=True)
    # Index coordinates (exact integers off the crossing axis), scaled in float64 like
    # Grid.axes so that in-plane vertices sit exactly on the grid's planes.
    index, faces, _, _ = measure.marching_cubes(v, 0.0, gradient_direction="descent",
                                                allow_degenerate=True)
    verts = np.array(grid.lo) + (index.astype(np.float64) - 1.0) * np.array(grid.spacing)
    verts = _clip_to_domain(verts, grid)
    # Marching cubes shares each edge crossing between the cubes around it, which makes the
    # surface closed; merging vertices by position could pinch it where a crossing lies
    # within rounding of a node, so the connectivity is kept as it comes.
    mesh = trimesh.Trimesh(vertices=verts, faces=faces.astype(np.int64), process=False)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def zero_level_simplices(result, grid=None, *, level=0.0):
    """The boundary of the set ``V <= level`` as a piecewise-linear complex, without caps.

    3-D: the marching-cubes triangles; 2-D: the contour segments; both on the value array
    wrapped across periodic axes but not padded, so that every vertex is an interpolated
    crossing of ``level`` on a grid edge (the boundary is open where it meets a
    non-periodic domain edge).  Other dimensions: the nodes of the set with at least one
    axis neighbour outside it (periodic axes wrap), and no simplices.

    Returns
    -------
    points : ndarray, shape (m, ndim)
        Game units; ``m = 0`` if the set has no boundary in the domain.
    simplices : ndarray of int, shape (s, 3) in 3-D, (s, 2) in 2-D, (0, 1) otherwise
        Rows of indices into ``points``.
    """
    level = _check_level(level)
    value, grid = _value_and_grid(result, grid)
    v, _ = _shifted(value, level)
    origin, spacing = np.array(grid.lo), np.array(grid.spacing)
    if grid.ndim in (2, 3):
        empty = (np.zeros((0, grid.ndim)), np.zeros((0, grid.ndim), dtype=np.int64))
        if not v.min() < 0.0 < v.max():
            return empty
        w = _wrap_periodic(v, grid)
        if grid.ndim == 3:
            index, faces, _, _ = measure.marching_cubes(w, 0.0, allow_degenerate=True)
            return origin + index.astype(np.float64) * spacing, faces.astype(np.int64)
        lines = measure.find_contours(w, 0.0)
        if not lines:
            return empty
        points, segments, start = [], [], 0
        for line in lines:
            m = len(line)
            points.append(line)
            segments.append(np.column_stack([np.arange(start, start + m - 1), np.arange(start + 1, start + m)]))
            start += m
        return origin + np.concatenate(points) * spacing, np.concatenate(segments).astype(np.int64)
    inside = v < 0.0
    edge = np.zeros_like(inside)
    for k in range(grid.ndim):
        for shift in (1, -1):
            nb = np.roll(inside, shift, axis=k)
            if not grid.periodic[k]:
                index = [slice(None)] * grid.ndim
                index[k] = 0 if shift == 1 else -1
                nb[tuple(index)] = inside[tuple(index)]
            edge |= inside & ~nb
    return origin + np.argwhere(edge) * spacing, np.zeros((0, 1), dtype=np.int64)


def zero_level_points(result, grid=None, *, level=0.0) -> np.ndarray:
    """The points of :func:`zero_level_simplices` (shape (m, ndim), game units)."""
    return zero_level_simplices(result, grid, level=level)[0]


# --------------------------------------------------------------------------- contours


def _signed_area(ring):
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def zero_contours(result, grid=None, *, level=0.0) -> list:
    """Closed contours bounding the part of the set ``V <= level`` inside the domain (2-D).

    ``skimage.measure.find_contours`` on the value array wrapped across periodic axes and
    padded with an outside layer; contours that meet a domain edge are closed along it.

    Parameters
    ----------
    result : Result or ndarray
        A 2-D result, or a 2-D value array given with ``grid``.
    grid : Grid, optional
    level : float, optional

    Returns
    -------
    list of ndarray, each of shape (m, 2)
        Closed rings (last point = first point) in game units.  Rings around the set are
        counter-clockwise, rings around holes clockwise, so the sum of their signed areas
        (:func:`contour_area`) is the set's area.
    """
    level = _check_level(level)
    value, grid = _value_and_grid(result, grid, ndim=2, what="zero_contours: result",
                                  hint="; a 3-D result has a surface (isosurface)")
    if not np.any(value <= level):
        return []
    v, origin = _prepared(value, grid, level, cap=True)
    rings = []
    for line in measure.find_contours(v, 0.0, positive_orientation="low"):
        ring = _clip_to_domain(line * np.array(grid.spacing) + origin, grid)
        if not np.array_equal(ring[0], ring[-1]):
            ring = np.vstack([ring, ring[:1]])
        if len(ring) >= 4 and _signed_area(ring) != 0.0:
            rings.append(ring)
    return rings


def contour_area(contours) -> float:
    """Area enclosed by rings from :func:`zero_contours` (holes subtract), game units^2."""
    return float(sum(_signed_area(np.asarray(r, dtype=np.float64)) for r in contours))


def _polygons(rings):
    """Group rings into polygons: each outer ring with the holes it contains."""
    from matplotlib.path import Path as MplPath

    outers = [r for r in rings if _signed_area(r) > 0]
    holes = [r for r in rings if _signed_area(r) < 0]
    outers.sort(key=_signed_area)                  # smallest first: a hole joins the tightest
    polygons = [[o] for o in outers]
    paths = [MplPath(o) for o in outers]
    for h in holes:
        probe = h[:-1].mean(axis=0) if len(h) > 1 else h[0]
        for poly, path in zip(polygons, paths):
            if path.contains_point(probe) or path.contains_point(h[0]):
                poly.append(h)
                break
    return polygons


def _geojson(rings, properties):
    polys = [[r.tolist() for r in poly] for poly in _polygons(rings)]
    if len(polys) == 1:
        geometry = {"type": "Polygon", "coordinates": polys[0]}
    else:
        geometry = {"type": "MultiPolygon", "coordinates": polys}
    return {"type": "FeatureCollection",
            "features": [{"type": "Feature", "geometry": geometry, "properties": properties}]}


# --------------------------------------------------------------------------- files


def _suffix(path, formats, what):
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in formats:
        raise InputError(f"{what} file extension must be one of {', '.join(formats)}, "
                         f"got {path.suffix or '(none)'!r} in {str(path)!r}")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"output folder {str(folder)!r} of {str(path)!r} does not exist")
    return path, formats[suffix]


def write_mesh(mesh: trimesh.Trimesh, path) -> Path:
    """Write ``mesh`` as STL, PLY, OBJ or GLB, chosen by the extension of ``path``.

    Atomic (temporary file, then rename).  Raises ValueError for any other extension.
    """
    path, file_type = _suffix(path, MESH_FORMATS, "mesh")
    if not isinstance(mesh, trimesh.Trimesh):
        raise InputTypeError(f"mesh must be a trimesh.Trimesh, got {type(mesh).__name__}")
    data = mesh.export(file_type=file_type)
    if isinstance(data, str):
        data = data.encode("utf-8")
    return atomic_write(path, lambda fh: fh.write(data))


def write_contours(contours, path, *, properties=None) -> Path:
    """Write rings from :func:`zero_contours` as CSV or GeoJSON, by extension.

    CSV: header ``x,y,contour_id``, one row per ring vertex (``x`` is axis 0, ``y`` axis 1,
    game units; rings are closed, so each repeats its first point last).  GeoJSON (``.geojson``
    or ``.json``): a FeatureCollection with one Feature, a Polygon or MultiPolygon (outer
    rings counter-clockwise, holes clockwise), ``properties`` stored with it.  Atomic.
    """
    path, fmt = _suffix(path, CONTOUR_FORMATS, "contour")
    rings = [np.asarray(r, dtype=np.float64) for r in contours]
    for i, r in enumerate(rings):
        if r.ndim != 2 or r.shape[1] != 2:
            raise InputError(f"contours[{i}] must have shape (m, 2), got {r.shape}")
    if fmt == "csv":
        buf = io.StringIO()
        buf.write("x,y,contour_id\n")
        for i, r in enumerate(rings):
            for x, y in r.tolist():
                buf.write(f"{x!r},{y!r},{i}\n")
        data = buf.getvalue().encode("utf-8")
    else:
        props = {"area": contour_area(rings), "contours": len(rings)}
        props.update(properties or {})
        data = json.dumps(_geojson(rings, props), default=_json_default).encode("utf-8")
    return atomic_write(path, lambda fh: fh.write(data))



@dataclass(frozen=True)
class ZeroSetSummary:
    """What :func:`export_zero_set` wrote.

    Attributes
    ----------
    path : str
    kind : {"surface", "contour"}
    measure : float
        Mesh volume (3-D) or ring area (2-D), game units^3 or ^2.
    grid_measure : float
        ``count(V <= level) * cell volume`` (:meth:`Result.volume`).
    domain_measure : float
        The same count with boundary nodes weighted 1/2 per non-periodic face
        (:func:`domain_node_measure`): the node-count figure for the capped mesh.
    watertight : bool
        Surface: trimesh's ``is_watertight``; contours: every ring closed.
    vertices, faces, contours : int
        Mesh sizes (``faces`` = 0 for contours), number of rings (0 for surfaces).
    caps : list of dict
        Domain faces closed by a cap: ``axis``, ``side``, ``at`` (coordinate), ``periodic_seam``.
    """

    path: str
    kind: str
    measure: float
    grid_measure: float
    domain_measure: float
    watertight: bool
    vertices: int
    faces: int
    contours: int
    caps: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)


def mesh_volume_report(mesh: trimesh.Trimesh) -> dict:
    """``{"volume", "watertight", "winding_consistent", "vertices", "faces"}`` of a mesh."""
    return {"volume": float(mesh.volume) if len(mesh.faces) else 0.0,
            "watertight": bool(mesh.is_watertight),
            "winding_consistent": bool(mesh.is_winding_consistent),
            "vertices": int(len(mesh.vertices)), "faces": int(len(mesh.faces))}


def export_zero_set(result: Result, path, *, level=0.0) -> ZeroSetSummary:
    """Write the boundary of ``result``'s set: a surface (3-D) or contours (2-D).

    The extension picks the format: :data:`MESH_FORMATS` for a 3-D result,
    :data:`CONTOUR_FORMATS` for a 2-D one; anything else (or a result of another
    dimension) is refused with ValueError before any work.

    Returns
    -------
    ZeroSetSummary
    """
    if not isinstance(result, Result):
        raise InputTypeError(f"result must be a hjreach.Result, got {type(result).__name__}")
    level = _check_level(level)
    from .narrow_band import require_sign_only

    require_sign_only(result, "export_zero_set", level)
    ndim = result.grid.ndim
    if ndim == 3:
        path, _ = _suffix(path, MESH_FORMATS, "mesh (3-D result)")
        mesh = isosurface(result, level=level)
        write_mesh(mesh, path)
        report = mesh_volume_report(mesh)
        return ZeroSetSummary(str(path), "surface", report["volume"], _grid_measure(result, level),
                              domain_node_measure(result, level=level),
                              report["watertight"], report["vertices"], report["faces"], 0,
                              _caps(np.asarray(result.value), result.grid, level))
    if ndim == 2:
        path, _ = _suffix(path, CONTOUR_FORMATS, "contour (2-D result)")
        rings = zero_contours(result, level=level)
        names = result.metadata.get("state_names") if isinstance(result.metadata, dict) else None
        props = {"level": level}
        if names:
            props["state_names"] = list(names)
        write_contours(rings, path, properties=props)
        return ZeroSetSummary(str(path), "contour", contour_area(rings), _grid_measure(result, level),
                              domain_node_measure(result, level=level),
                              all(np.array_equal(r[0], r[-1]) for r in rings),
                              int(sum(len(r) for r in rings)), 0, len(rings),
                              _caps(np.asarray(result.value), result.grid, level))
    raise InputError(f"result must be 2-D (contours) or 3-D (surface mesh), got a {ndim}-D result "
                     f"of shape {result.grid.shape}")


def _grid_measure(result, level):
    return float(np.count_nonzero(np.asarray(result.value) <= level)) * result.grid.cell_volume


def domain_node_measure(result, grid=None, *, level=0.0) -> float:
    """Node count of the set with nodes on non-periodic domain faces weighted 1/2 per face.

    ``count(V <= level) * cell volume`` gives each boundary node a whole cell, half of which
    lies outside the domain; this trapezoid-rule count keeps only the part inside and is the
    node-count figure that a capped :func:`isosurface` (or :func:`zero_contours`) volume
    should match.  Game units^ndim.
    """
    level = _check_level(level)
    value, grid = _value_and_grid(result, grid)
    weight = np.ones(grid.shape)
    for k in range(grid.ndim):
        if not grid.periodic[k]:
            w = np.ones(grid.shape[k])
            w[0] = w[-1] = 0.5
            shape = [1] * grid.ndim
            shape[k] = grid.shape[k]
            weight = weight * w.reshape(shape)
    return float(np.sum(weight[value <= level])) * grid.cell_volume
