"""Write meshes and particle snapshots with meshio (STL / VTK for ParaView)."""
from pathlib import Path

import meshio
import numpy as np


def write_mesh(path, points, triangles):
    """Triangle mesh to `path` (format from the suffix: .stl, .vtk, .vtu ...)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    mesh = meshio.Mesh(np.asarray(points, float), [("triangle", np.asarray(triangles, int))])
    kw = {"binary": False} if str(path).endswith(".stl") else {}
    meshio.write(str(path), mesh, **kw)


def write_spheres(path, centers, radii, **point_data):
    """Sphere centres as VTK vertices with a 'radius' [m] field (Glyph them in ParaView)."""
    centers = np.asarray(centers, float).reshape(-1, 3)
    data = {"radius": np.asarray(radii, float)}
    data.update({k: np.asarray(v, float) for k, v in point_data.items()})
    cells = [("vertex", np.arange(len(centers)).reshape(-1, 1))]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    meshio.write(str(path), meshio.Mesh(centers, cells, point_data=data))
