"""Particle-density adjustment (§DEM material properties initialization: "the
DEM particle density values were adjusted to match the DEM initial bulk
density to the laboratory-measured initial bulk density"): the bucket's loose
fill only (same Bucket code as a run), recording the bulk density it reached.
`./study density` turns that into the adjusted particle density.
"""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(sys.argv[0]).resolve().parents[1]))

from yade_scripts import scene  # noqa: E402
from yade_scripts.bucket import Bucket  # noqa: E402

RUN = scene.Run("bucket")
RUN.finish({**Bucket(RUN).loose_fill(), "particle_density_kg_m3": RUN.p["density_kg_m3"]})
