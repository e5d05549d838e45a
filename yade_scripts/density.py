"""Particle-density adjustment (§DEM material properties initialization: "the
DEM particle density values were adjusted to match the DEM initial bulk
density to the laboratory-measured initial bulk density"): the bucket's loose
fill only (same Bucket code as a run), recording the bulk density it reached.
`./study density` turns that into the adjusted particle density.
"""
from yade_scripts import scene
from yade_scripts.bucket import Bucket


class DensityFill(Bucket):
    """The bucket rig up to its loose fill."""

    def run(self):
        self.filled = self.loose_fill()

    def measure(self):
        return {**self.filled, "particle_density_kg_m3": self.p["density_kg_m3"]}

    def save(self, result):
        return scene.Rig.save(self, result)


if __name__ == "__main__":
    scene.main(DensityFill)
