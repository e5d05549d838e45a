"""Grain auger rig (§Grain auger test, Fig. 3) as triangle meshes, same
(points [m], triangles) convention as `geometry.meshes`.

Axis along +x at y = z = 0: x = 0 is the closed intake end, x = length the open
outlet. Angles are measured about +x from +y towards +z, so the top of the tube
is at pi/2. Flight and shaft form the rotating "screw"; the tube is open at the
top over the intake, where the hopper box stands on the opening's edges.
"""
import math
from pathlib import Path

import meshio
import numpy as np

from geometry import export as mesh_export
from geometry.meshes import merge, plate

KEYS = ("tube_inner_diameter_mm", "flight_diameter_mm", "shaft_diameter_mm",
        "pitch_mm", "length_mm", "intake_length_mm")
SMALLER_THAN = (("shaft_diameter_mm", "flight_diameter_mm"), ("flight_diameter_mm", "tube_inner_diameter_mm"),
                ("intake_length_mm", "length_mm"))
TUBE_SEGMENTS = 32                 # sides of the tube polygon; tube and hopper must share them
CONVEYING_SPIN_AXIS = (-1.0, 0.0, 0.0)   # right-hand spin axis that moves grain towards +x
OPENING_HALF_ANGLE_DEG = 60.0      # half width of the intake opening seen from the axis (build's default)
FEED_S = 0.02                      # [s] flood feed: hopper refill and bookkeeping interval (YADE and LIGGGHTS rigs)
SLAB_M = 0.04                      # [m] height of the hopper's top slab that each refill fills


def _polar(radius, angles, x):
    """Points at `radius` [m] and `angles` [rad] about the x axis, at x [m] (scalar or per angle)."""
    angles = np.asarray(angles, float)
    return np.column_stack([np.broadcast_to(x, angles.shape), radius * np.cos(angles), radius * np.sin(angles)])


def _ruled(a, b):
    """Strip between polylines a and b ((k + 1, 3) arrays [m], a[i] facing b[i]): two triangles per segment."""
    i = np.arange(len(a) - 1)
    j = i + len(a)
    tris = np.column_stack([i, i + 1, j + 1, i, j + 1, j]).reshape(-1, 3)
    return np.vstack([a, b]), tris


def _wall(radius, angles, x0, x1):
    """Polygonal wall along x through the ring vertices at `angles` [rad], from x0 to x1 [m]."""
    return _ruled(_polar(radius, angles, x0), _polar(radius, angles, x1))


def _up_to(bottom, height):
    """Vertical strip from polyline `bottom` [m] up to z = height [m]."""
    top = np.array(bottom, float)
    top[:, 2] = height
    return _ruled(bottom, top)


def _opening_arcs(opening_half_angle, n):
    """Vertex angles [rad] of the tube's n-gon as (open arc, closed arc), split exactly at pi/2 -+ half angle."""
    lo, hi = np.pi / 2 - opening_half_angle, np.pi / 2 + opening_half_angle
    n_open = min(max(round(n * opening_half_angle / np.pi), 1), n - 1)
    return np.linspace(lo, hi, n_open + 1), np.linspace(hi, lo + 2 * np.pi, n - n_open + 1)


def flight(r_in, r_out, pitch, x0, x1, segments_per_turn=24):
    """Right-handed helical flight from radius r_in to r_out [m], x advancing `pitch` [m] per turn from x0 to x1."""
    turns = (x1 - x0) / pitch
    theta = np.linspace(0, 2 * np.pi * turns, math.ceil(turns * segments_per_turn) + 1)
    x = x0 + pitch * theta / (2 * np.pi)
    return _ruled(_polar(r_in, theta, x), _polar(r_out, theta, x))


def shaft(radius, x0, x1, n=16):
    """Shaft: n-sided cylinder of `radius` [m] along x from x0 to x1 [m], no caps."""
    return _wall(radius, np.linspace(0, 2 * np.pi, n + 1), x0, x1)


def tube(radius, length, intake_length, opening_half_angle, n=TUBE_SEGMENTS):
    """Tube of `radius` [m] from x = 0 to `length` [m]: open within `opening_half_angle` [rad] of +z
    over x < intake_length [m], closed by a disc (fan around the axis) at x = 0, open at x = length."""
    top, rest = _opening_arcs(opening_half_angle, n)
    ring = np.concatenate([top, rest[1:]])
    cap_pts = np.vstack([_polar(radius, ring, 0.0), np.zeros(3)])
    k = np.arange(n)
    cap = cap_pts, np.column_stack([np.full(n, n + 1), k, k + 1])
    return merge(_wall(radius, rest, 0.0, intake_length), _wall(radius, ring, intake_length, length), cap)


def hopper(tube_radius, intake_length, opening_half_angle, height, n=TUBE_SEGMENTS):
    """Vertical hopper walls [m] on the intake opening's edges up to z = height: sides at
    y = -+ tube_radius sin(opening_half_angle), ends at x = 0 and intake_length standing on the tube's top arc."""
    top, _ = _opening_arcs(opening_half_angle, n)
    ends = [_polar(tube_radius, top, x) for x in (0.0, intake_length)]
    sides = [np.array([ends[0][i], ends[1][i]]) for i in (0, -1)]
    return merge(*(_up_to(edge, height) for edge in ends + sides))


def outlet_plate(x_center, z, size):
    """Steel plate under the outlet: one horizontal triangle covering `size` x `size` [m] around (x_center, 0, z)."""
    return plate((x_center, 0.0, z), size)


def _check(ok, message):
    """Raise ValueError(message) unless ok."""
    if not ok:
        raise ValueError(message)


def dimensions(rig):
    """The rig's *_mm dimensions in metres (key without `_mm`); ValueError naming the key if inconsistent."""
    for key in KEYS:
        _check(rig[key] > 0, f"rigs.auger.{key} = {rig[key]!r}: must be > 0")
    for small, big in SMALLER_THAN:
        _check(rig[small] < rig[big], f"rigs.auger.{small} = {rig[small]!r}: must be < {big} = {rig[big]!r}")
    return {key.removesuffix("_mm"): rig[key] / 1000 for key in KEYS}


def build(rig, opening_half_angle_deg=OPENING_HALF_ANGLE_DEG, hopper_height=0.15, plate_drop=None, plate_size=1.2,
          segments_per_turn=24):
    """Auger parts from the rigs.auger table: ({"screw", "tube", "hopper", "plate"}, info).

    opening_half_angle_deg: half width of the intake opening seen from the axis [deg];
    hopper_height: top of the hopper above the axis [m]; plate_drop: plate below the
    tube's bottom (the outlet's lower edge) [m], default rigs.auger.plate_drop_mm;
    plate_size: plate side [m]. Flight and shaft span the whole tube.
    """
    d = dimensions(rig)
    radius, r_flight, r_shaft = d["tube_inner_diameter"] / 2, d["flight_diameter"] / 2, d["shaft_diameter"] / 2
    length, pitch, intake = d["length"], d["pitch"], d["intake_length"]
    plate_drop = rig["plate_drop_mm"] / 1000 if plate_drop is None else plate_drop
    _check(0 < opening_half_angle_deg < 90, f"opening_half_angle_deg = {opening_half_angle_deg!r}: must be in (0, 90)")
    _check(hopper_height > radius, f"hopper_height = {hopper_height!r} m: must exceed the tube radius {radius} m")
    _check(plate_drop > 0, f"plate_drop = {plate_drop!r} m: must be > 0")
    half = math.radians(opening_half_angle_deg)
    plate_z = -radius - plate_drop
    parts = {
        "screw": merge(flight(r_shaft, r_flight, pitch, 0.0, length, segments_per_turn), shaft(r_shaft, 0.0, length)),
        "tube": tube(radius, length, intake, half),
        "hopper": hopper(radius, intake, half, hopper_height),
        "plate": outlet_plate(length, plate_z, plate_size),
    }
    info = {
        "flight_radius_m": (r_shaft, r_flight),
        "pitch_m": pitch,
        "length_m": length,
        "turns": length / pitch,
        "swept_volume_per_turn_m3": math.pi / 4 * (d["flight_diameter"] ** 2 - d["shaft_diameter"] ** 2) * pitch,
        "conveying_spin_axis": CONVEYING_SPIN_AXIS,
        "plate_z_m": plate_z,
        "facets": {name: len(tris) for name, (_, tris) in parts.items()},
    }
    return parts, info


def from_stl(path, scale=1.0):
    """(points [m], triangles) of a user's STL part; `scale` converts its units (1e-3 for mm)."""
    mesh = meshio.read(str(path))
    tris = mesh.cells_dict.get("triangle")
    if tris is None or len(tris) == 0:
        raise ValueError(f"{path}: no triangles in the mesh")
    return np.asarray(mesh.points, float) * scale, np.asarray(tris, int)


def export(parts, folder):
    """Write each part as auger_<name>.stl and .vtk in `folder`; return the paths."""
    paths = []
    for name, (points, triangles) in parts.items():
        for ext in ("stl", "vtk"):
            paths.append(Path(folder) / f"auger_{name}.{ext}")
            mesh_export.write_mesh(paths[-1], points, triangles)
    return paths
