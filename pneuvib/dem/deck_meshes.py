"""The deck's surfaces as triangles and ASCII STL: a plain plate, a square wire mesh, a wall.

Every surface is a list of triangles, each three (x, y, z) vertices [m]; :func:`stl` writes them
as an ASCII STL, the format DEM engines read meshes in.
"""

from __future__ import annotations

import math

Triangle = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


def rectangle(corner, edge_u, edge_v) -> list[Triangle]:
    """The two triangles of the parallelogram ``corner`` + a ``edge_u`` + b ``edge_v``, a, b in [0, 1]."""
    p0 = tuple(float(c) for c in corner)
    p1 = tuple(float(c + u) for c, u in zip(corner, edge_u))
    p2 = tuple(float(c + u + v) for c, u, v in zip(corner, edge_u, edge_v))
    p3 = tuple(float(c + v) for c, v in zip(corner, edge_v))
    return [(p0, p1, p2), (p0, p2, p3)]


def plate(x0: float, x1: float, y0: float, y1: float, z: float = 0.0, tile: float = math.inf) -> list[Triangle]:
    """A plain plate over [x0, x1] × [y0, y1] in the plane of height ``z``, in tiles no longer than
    ``tile`` along x (LIGGGHTS' insertion fails its overlap check beside triangles far larger than
    the particles)."""
    count = max(1, math.ceil((x1 - x0) / tile - 1e-9)) if math.isfinite(tile) else 1
    edges = [x0 + (x1 - x0) * k / count for k in range(count + 1)]
    return [t for a, b in zip(edges[:-1], edges[1:]) for t in rectangle((a, y0, z), (b - a, 0.0, 0.0), (0.0, y1 - y0, 0.0))]


def wire_mesh(x0: float, x1: float, y0: float, y1: float, aperture: float, wire: float, tile: float = math.inf) -> list[Triangle]:
    """A square mesh's wires over [x0, x1] × [y0, y1] (each a whole number of pitches w + c) in the
    plane z = 0: strips along x of width c at each pitch across (in tiles no longer than ``tile``),
    and between them strips across of width c at each pitch along, leaving w × w openings."""
    pitch = aperture + wire
    along, across = int(round((x1 - x0) / pitch)), int(round((y1 - y0) / pitch))
    triangles = []
    for j in range(across):
        y = y0 + j * pitch
        triangles += plate(x0, x1, y, y + wire, tile=tile)
        for i in range(along):
            triangles += plate(x0 + i * pitch, x0 + i * pitch + wire, y + wire, y + pitch)
    return triangles


def wall(x: float, y0: float, y1: float, z0: float, z1: float) -> list[Triangle]:
    """A wall across the deck at ``x``, over [y0, y1] and heights [z0, z1]."""
    return rectangle((x, y0, z0), (0.0, y1 - y0, 0.0), (0.0, 0.0, z1 - z0))


def stl(triangles: list[Triangle], name: str = "deck") -> str:
    """An ASCII STL of ``triangles`` (normals left to the reader: each is written as +z)."""
    lines = [f"solid {name}"]
    for triangle in triangles:
        lines += ["  facet normal 0 0 1", "    outer loop", *(f"      vertex {x!r} {y!r} {z!r}" for x, y, z in triangle)]
        lines += ["    endloop", "  endfacet"]
    return "\n".join(lines + [f"endsolid {name}", ""])
