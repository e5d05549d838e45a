"""Rig geometry as triangle meshes: each builder returns (points [m] as an
(n, 3) array, triangles as an (m, 3) index array). Plain numpy; rig scripts turn
the triangles into YADE facets and `geometry.export` writes them for viewing.

Flat faces that kernels rest on are made of ONE triangle that covers the face
and runs past its open edges, so no triangle diagonal crosses the face: a
sphere on a diagonal touches two facets and gets two contacts, which doubles
its contact stiffness and damping. Only edges named
`exact` are at the face boundary.
"""
import numpy as np


def merge(*meshes):
    """One mesh from several (points re-indexed)."""
    pts, tris, n = [], [], 0
    for p, t in meshes:
        pts.append(np.asarray(p, float))
        tris.append(np.asarray(t, int) + n)
        n += len(p)
    return np.vstack(pts), np.vstack(tris)


def covering_triangle(origin, u, v, a, b):
    """One triangle covering the rectangle origin + s u + t v, s in [0, a], t in [0, b].

    Its edge t = 0 lies on the rectangle's edge (the exact edge); it overhangs
    the other three sides. u, v: orthonormal in-plane directions.
    """
    o, u, v = (np.asarray(x, float) for x in (origin, u, v))
    pts = np.array([o - a * u, o + 2 * a * u, o + 0.5 * a * u + 2 * b * v])
    return pts, np.array([[0, 1, 2]])


def rectangle(origin, u, v, a, b):
    """Two triangles exactly covering origin + s u + t v, s in [0, a], t in [0, b]."""
    o, u, v = (np.asarray(x, float) for x in (origin, u, v))
    pts = np.array([o, o + a * u, o + a * u + b * v, o + b * v])
    return pts, np.array([[0, 1, 2], [0, 2, 3]])


def plate(center, size):
    """Horizontal plate at z = center[2] of at least `size` x `size` around `center`, as one triangle."""
    c = np.asarray(center, float)
    return covering_triangle(c + (-size / 2, -size / 2, 0), (1, 0, 0), (0, 1, 0), size, size)


def disc_cover(center, radius):
    """One horizontal equilateral triangle whose inscribed circle has radius 1.05 x `radius`."""
    c = np.asarray(center, float)
    ang = np.pi / 2 + np.arange(3) * 2 * np.pi / 3
    R = 2 * 1.05 * radius
    pts = np.column_stack([c[0] + R * np.cos(ang), c[1] + R * np.sin(ang), np.full(3, c[2])])
    return pts, np.array([[0, 1, 2]])


def prism_side(center, radius, z0, height, n):
    """Vertical n-gon wall circumscribing a circle of `radius` from z0 up, one triangle per side.

    Each side's bottom edge is exact (on the floor); the triangle overhangs the
    side's other edges outside the prism, where no kernel can reach it.
    """
    c = np.asarray(center, float)
    half = np.pi / n
    rc = radius / np.cos(half)                         # corner radius of the circumscribed polygon
    meshes = []
    for k in range(n):
        a0, a1 = 2 * half * k - half, 2 * half * k + half
        p0 = c + (rc * np.cos(a0), rc * np.sin(a0), z0)
        p1 = c + (rc * np.cos(a1), rc * np.sin(a1), z0)
        w = np.linalg.norm(p1 - p0)
        meshes.append(covering_triangle(p0, (p1 - p0) / w, (0, 0, 1), w, height))
    return merge(*meshes)


def cylinder_exact(center, radius, z0, height, n):
    """Closed-edge vertical n-gon tube (two triangles per side), e.g. a handle or a rod."""
    c = np.asarray(center, float)
    ang = 2 * np.pi * np.arange(n + 1) / n
    meshes = []
    for k in range(n):
        p0 = c + (radius * np.cos(ang[k]), radius * np.sin(ang[k]), z0)
        p1 = c + (radius * np.cos(ang[k + 1]), radius * np.sin(ang[k + 1]), z0)
        w = np.linalg.norm(p1 - p0)
        meshes.append(rectangle(p0, (p1 - p0) / w, (0, 0, 1), w, height))
    return merge(*meshes)


def uv_sphere(center, radius, n=12):
    """Triangulated sphere (for viewing clump templates)."""
    th = np.linspace(0, np.pi, n + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    ring = np.array([[np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)] for t in th for p in ph])
    pts = np.vstack([[0, 0, 1], ring, [0, 0, -1]]) * radius + np.asarray(center, float)
    m, tris = 2 * n, []
    for j in range(m):
        tris.append([0, 1 + j, 1 + (j + 1) % m])
        tris.append([len(pts) - 1, 1 + (len(th) - 1) * m + (j + 1) % m, 1 + (len(th) - 1) * m + j])
    for i in range(len(th) - 1):
        for j in range(m):
            a, b = 1 + i * m + j, 1 + i * m + (j + 1) % m
            tris += [[a, a + m, b], [b, a + m, b + m]]
    return pts, np.array(tris)


def clump_mesh(spheres, n=12):
    """Union of triangulated spheres of a clump template ((k, 4) array [m])."""
    return merge(*[uv_sphere(s[:3], s[3], n) for s in np.asarray(spheres)])
