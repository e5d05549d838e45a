"""Meshes of the two calibration rigs (§Bulk angle of repose, Fig. 2), from
the rig's config values (mm) to metres. Each returns {part: (points, triangles)}.

Bucket: x from the back wall (0) to the gate (length), y across the width,
floor at z = 0. Floor and walls are single covering triangles (see
geometry.meshes) whose only exact edges are the ones at the gate plane, so
grain leaves the box exactly at x = length.

Anchor: cylinder axis at x = y = 0, floor at z = 0; the anchor is a square
plate (side anchor_side_mm) a little above the floor with a wall of
anchor_wall_mm around its edge and a vertical tube (the handle) at its centre.
"""
import numpy as np

from geometry.meshes import covering_triangle, cylinder_exact, disc_cover, merge, prism_side, rectangle

ANCHOR_PLATE_Z = 0.5e-3      # [m] gap between the anchor plate and the cylinder floor
CYLINDER_SIDES = 48


def bucket(rig, wall_height):
    """{'box': floor + back + side walls, 'gate': front wall at x = length}.

    wall_height [m]: height of the walls (the filling column may exceed the box).
    """
    L, W = rig["length_mm"] * 1e-3, rig["width_mm"] * 1e-3
    box = merge(covering_triangle((L, 0, 0), (0, 1, 0), (-1, 0, 0), W, L),          # floor
                covering_triangle((0, 0, 0), (0, 1, 0), (0, 0, 1), W, wall_height),  # back wall
                covering_triangle((L, 0, 0), (0, 0, 1), (-1, 0, 0), wall_height, L),  # side y = 0
                covering_triangle((L, W, 0), (0, 0, 1), (-1, 0, 0), wall_height, L))  # side y = W
    gate = covering_triangle((L, 0, 0), (0, 1, 0), (0, 0, 1), W, wall_height)
    return {"box": box, "gate": gate}


def anchor(rig, wall_height, tube_height):
    """{'cylinder': floor + side wall, 'anchor': plate + rim walls + tube}."""
    R = rig["cylinder_diameter_mm"] * 0.5e-3
    S, h = rig["anchor_side_mm"] * 1e-3, rig["anchor_wall_mm"] * 1e-3
    cylinder = merge(disc_cover((0, 0, 0), R), prism_side((0, 0, 0), R, 0.0, wall_height, CYLINDER_SIDES))
    z, a = ANCHOR_PLATE_Z, S / 2
    corners = np.array([(-a, -a, z), (a, -a, z), (a, a, z), (-a, a, z)])
    rim = [rectangle(corners[k], (corners[(k + 1) % 4] - corners[k]) / S, (0, 0, 1), S, h) for k in range(4)]
    tube = cylinder_exact((0, 0, 0), rig["anchor_tube_diameter_mm"] * 0.5e-3, z, tube_height, 12)
    plate = rectangle(corners[0], (1, 0, 0), (0, 1, 0), S, S)
    return {"cylinder": cylinder, "anchor": merge(plate, *rim, tube)}
